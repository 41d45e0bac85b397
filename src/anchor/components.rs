//! [`Components`]: every component of a body placed once at the rest pose, in world space,
//! ready for distance queries and for writing a point in the component's parameters. An
//! ellipsoid is kept as a placed solid, a mesh bone and a muscle's drawn mesh as a triangle
//! BVH. Each has a world box, padded by a few ulps, whose distance bounds the distance to the
//! component from below (the search prunes on it); each rigid one keeps the f64 inverse of the
//! exact f32 map `forward_map` applies, so that its anchors give back the rest skin.

use glam::{Affine3A, DAffine3, DVec3, Vec3};

use crate::body::{Body, Muscle, Pose, RigidShape};
use crate::error::{Error, Result};
use crate::layout::{SliceFrame, VertexAnchor};
use crate::model::{FrameInput, PackedMuscles};

use super::ellipsoid::{to_f64, PlacedEllipsoid};
use super::section::MuscleSections;
use crate::bvh::TriangleBvh;

/// One component's geometry at rest, in world space.
pub(super) enum Shape {
    Ellipsoid(PlacedEllipsoid),
    Mesh(TriangleBvh),
    Muscle {
        mesh: TriangleBvh,
        sections: MuscleSections,
        slice_base: u32,
        origin_bone: usize,
    },
}

/// Every component prepared for distance queries, with its world box at rest.
pub(super) struct Components {
    pub(super) shapes: Vec<Shape>,
    /// Components `0..rigid_count` are rigid, the rest muscles.
    pub(super) rigid_count: usize,
    /// Per muscle, the rigid components on the segments of its origin and insertion points.
    pub(super) muscle_rigids: Vec<Vec<usize>>,
    /// Per component, its segment when it is a bone (what a
    /// [`BoneRestriction`](super::BoneRestriction) names).
    pub(super) bone_segment: Vec<Option<u32>>,
    /// Per rigid component, its segment.
    pub(super) rigid_segment: Vec<usize>,
    pub(super) lo: Vec<Vec3>,
    pub(super) hi: Vec<Vec3>,
    /// Per rigid component: world -> its parameters, the inverse of exactly the f32 map that
    /// `forward_map` applies (`FrameInput::component_world`), in f64.
    pub(super) to_params: Vec<DAffine3>,
}

/// Box distances count as this much smaller (squared) than computed, so that rounding can
/// never prune the component that is truly nearest.
pub(super) const BOX_SLACK: f32 = 1.0 - 1e-5;

impl Components {
    /// Checks and places every component at rest, with its padded box and parameter map.
    pub(super) fn new(
        body: &Body,
        packed: &PackedMuscles,
        rest_frames: &[SliceFrame],
    ) -> Result<Components> {
        let input = FrameInput::new(body, &Pose::rest(body.skeleton.len()));
        let mut shapes = Vec::with_capacity(body.component_count());
        let mut boxes = Vec::with_capacity(body.component_count());
        for (c, r) in body.rigids.iter().enumerate() {
            let seg = input.segment_world[r.segment].to_affine();
            let place = format!("{} \"{}\"", body.component_kind(c).as_str(), r.name);
            let (shape, bounds) = Self::place_rigid(&place, &seg, &r.shape)?;
            boxes.push(bounds);
            shapes.push(shape);
        }
        for (m, muscle) in body.muscles.iter().enumerate() {
            let (shape, bounds) = Self::place_muscle(packed, rest_frames, m, muscle)?;
            boxes.push(bounds);
            shapes.push(shape);
        }
        let (lo, hi) = Self::padded_boxes(&boxes);
        let to_params = input
            .component_world
            .iter()
            .map(|a| to_f64(&a.to_affine()).inverse())
            .collect();
        let muscle_rigids = Self::muscle_rigids(body);
        let bone_segment = (0..body.component_count())
            .map(|c| (c < body.bone_count).then(|| body.rigids[c].segment as u32))
            .collect();
        Ok(Components {
            rigid_count: body.rigids.len(),
            muscle_rigids,
            bone_segment,
            rigid_segment: body.rigids.iter().map(|r| r.segment).collect(),
            shapes,
            lo,
            hi,
            to_params,
        })
    }

    /// Checks one rigid component's shape and places it in world space, with its world box.
    fn place_rigid(
        place: &str,
        seg: &Affine3A,
        shape: &RigidShape,
    ) -> Result<(Shape, (Vec3, Vec3))> {
        match shape {
            RigidShape::Ellipsoid(e) => {
                if !(e.radii.cmpgt(Vec3::ZERO).all()
                    && e.radii.is_finite()
                    && e.center.is_finite()
                    && e.rotation.is_finite())
                {
                    return Err(Error::input(
                        format!("{place}.ellipsoid"),
                        format!("radii must be positive and finite (radii {})", e.radii),
                    ));
                }
                let pe = PlacedEllipsoid::new(seg, e);
                let (lo, hi) = pe.world_bounds();
                Ok((Shape::Ellipsoid(pe), (lo.as_vec3(), hi.as_vec3())))
            }
            RigidShape::Mesh(m) => {
                if m.triangles.is_empty() {
                    return Err(Error::input(format!("{place}.mesh"), "has no triangles"));
                }
                if let Some(t) = m
                    .triangles
                    .iter()
                    .position(|t| t.iter().any(|&i| i as usize >= m.vertices.len()))
                {
                    return Err(Error::input(
                        format!("{place}.mesh"),
                        format!(
                            "triangle {t} uses a vertex out of range ({} vertices)",
                            m.vertices.len()
                        ),
                    ));
                }
                let world: Vec<Vec3> = m
                    .vertices
                    .iter()
                    .map(|v| seg.transform_point3(*v))
                    .collect();
                if world.iter().any(|v| !v.is_finite()) {
                    return Err(Error::input(
                        format!("{place}.mesh"),
                        "has a vertex that is not finite",
                    ));
                }
                let bvh = TriangleBvh::new(&world, &m.triangles);
                let bounds = bvh.bounds().unwrap_or_default();
                Ok((Shape::Mesh(bvh), bounds))
            }
        }
    }

    /// Checks muscle `m`'s rest shape and builds its drawn mesh and sections, with its world box.
    fn place_muscle(
        packed: &PackedMuscles,
        rest_frames: &[SliceFrame],
        m: usize,
        muscle: &Muscle,
    ) -> Result<(Shape, (Vec3, Vec3))> {
        let frames = packed.frames_of(m, rest_frames);
        let finite = frames.iter().all(|f| {
            f.corners
                .iter()
                .chain([&f.center, &f.x_axis, &f.y_axis])
                .all(|v| v.iter().all(|x| x.is_finite()))
        });
        if !finite || packed.rest[m].rest_length <= 0.0 {
            return Err(Error::input(
                format!("muscle \"{}\"", muscle.name),
                "its rest shape is degenerate: the origins' and insertions' midpoints coincide",
            ));
        }
        let (vertices, triangles) = crate::body::muscle::drawn_mesh(frames, muscle.ring);
        let mesh = TriangleBvh::new(&vertices, &triangles);
        let bounds = mesh.bounds().unwrap_or_default();
        let shape = Shape::Muscle {
            mesh,
            sections: MuscleSections::new(frames, packed.rest[m].rest_length),
            slice_base: packed.muscles[m].slice_base,
            origin_bone: muscle.origins[0].bone,
        };
        Ok((shape, bounds))
    }

    /// The world boxes, each padded by a few ulps, as lower and upper corners.
    fn padded_boxes(boxes: &[(Vec3, Vec3)]) -> (Vec<Vec3>, Vec<Vec3>) {
        // Pad each box by a few ulps of its coordinates: the box and the distances are rounded
        // separately.
        boxes
            .iter()
            .map(|&(lo, hi)| {
                let pad =
                    8.0 * f32::EPSILON * lo.abs().max(hi.abs()).max_element() + f32::MIN_POSITIVE;
                (lo - Vec3::splat(pad), hi + Vec3::splat(pad))
            })
            .unzip()
    }

    /// Per muscle, the rigid components on the segments of its origin and insertion points.
    fn muscle_rigids(body: &Body) -> Vec<Vec<usize>> {
        body.muscles
            .iter()
            .map(|m| {
                // The segments of the bones it is attached to (validate_body checked them).
                let ends: Vec<usize> = m
                    .origins
                    .iter()
                    .chain(&m.insertions)
                    .map(|a| body.rigids[a.bone].segment)
                    .collect();
                (0..body.rigids.len())
                    .filter(|&r| ends.contains(&body.rigids[r].segment))
                    .collect()
            })
            .collect()
    }

    /// The number of components: rigid ones, then muscles.
    pub(super) fn len(&self) -> usize {
        self.shapes.len()
    }

    /// The first origin bone of muscle `c` (its fallback when the solve fails); `c` itself when
    /// rigid.
    pub(super) fn origin_bone(&self, c: usize) -> usize {
        match &self.shapes[c] {
            Shape::Muscle { origin_bone, .. } => *origin_bone,
            _ => c,
        }
    }

    /// Distance from `x` to component `c` and the nearest point, or `None` when it is farther
    /// than `bound` (a distance equal to `bound` is returned).
    pub(super) fn query(&self, c: usize, x: Vec3, bound: f32) -> Option<(f32, DVec3)> {
        match &self.shapes[c] {
            Shape::Ellipsoid(e) => {
                let (p, d) = e.nearest_on_solid(x.as_dvec3());
                let d = d as f32;
                (d <= bound).then_some((d, p))
            }
            Shape::Mesh(bvh) | Shape::Muscle { mesh: bvh, .. } => bvh
                .nearest_within(x, bound)
                .map(|h| (h.distance, h.point.as_dvec3())),
        }
    }

    /// `point` (world) in the parameters of component `c`: rigid parameters, or the muscle's
    /// section and `(s, t, u)`. `Err` (muscles only) carries the smallest residual when no
    /// section converged.
    pub(super) fn parameters(
        &self,
        c: usize,
        point: DVec3,
    ) -> std::result::Result<VertexAnchor, f32> {
        match &self.shapes[c] {
            Shape::Muscle {
                sections,
                slice_base,
                ..
            } => match sections.locate(point.as_vec3()) {
                Ok(sp) => Ok(VertexAnchor::muscle(
                    slice_base + sp.section as u32,
                    sp.stu.into(),
                )),
                Err(e) => Err(e),
            },
            _ => Ok(self.rigid_parameters(c, point)),
        }
    }

    /// `point` (world) in the parameters of rigid component `c`, as its virtual anchor.
    pub(super) fn rigid_parameters(&self, c: usize, point: DVec3) -> VertexAnchor {
        VertexAnchor::rigid(
            c as u32,
            self.to_params[c].transform_point3(point).as_vec3().into(),
        )
    }

    /// Whether components `a` and `b` carry skin the same way: rigid ones on one segment.
    pub(super) fn move_together(&self, a: usize, b: usize) -> bool {
        a == b
            || (a < self.rigid_count
                && b < self.rigid_count
                && self.rigid_segment[a] == self.rigid_segment[b])
    }
}
