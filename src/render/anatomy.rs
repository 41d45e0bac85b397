//! The anatomy as triangle meshes in world space, for pictures like the paper's figures.
//!
//! Every component becomes one part: an ellipsoid (bone or stuffing) is a UV sphere mapped
//! through `segment world * ellipsoid transform`; a mesh bone is its own triangles (its vertices
//! are stored in the segment frame); a muscle is its drawn mesh (`body::muscle::drawn_mesh`)
//! built from this frame's slice frames, so it bulges and thins with the joints.

use glam::{Affine3A, Vec3};

use crate::body::muscle::drawn_mesh;
use crate::body::{Body, RigidShape, TissueKind};
use crate::error::{Error, Result};
use crate::layout::SliceFrame;
use crate::model::{FrameInput, Model, PackedMuscles};

/// What a part is; it decides the part's colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PartKind {
    /// A bone (ellipsoid or mesh), drawn opaque in the palette's ivory bone colour.
    Bone,
    /// Generalized tissue (an ellipsoid), drawn opaque in the palette's stuffing colour.
    Stuffing,
    /// A muscle's drawn mesh for this frame's slice frames, drawn opaque in muscle red.
    Muscle,
    /// An unskinned mesh carried by a joint (`import::gltf::attachments`), drawn opaque in the skin's
    /// colour.
    Attachment,
}

/// One part: `(positions, triangles, kind)`, the triangles indexing the part's own positions.
pub type Part = (Vec<[f32; 3]>, Vec<[u32; 3]>, PartKind);

/// Triangle meshes of the anatomy, world space, one [`Part`] per component in the body's
/// component order (bones, stuffing, muscles).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AnatomyMeshes {
    /// The parts: `from_body` gives the body's component order, [`AnatomyMeshes::push`] appends.
    pub parts: Vec<Part>,
}

/// Tessellation of an ellipsoid: rings of latitude between the poles, and points per ring.
pub const ELLIPSOID_STACKS: usize = 14;
/// Points per ring of latitude of an ellipsoid's UV sphere (its longitudes).
pub const ELLIPSOID_SLICES: usize = 28;

impl AnatomyMeshes {
    /// The body's components in the pose given by `segment_world` (FK's output) and
    /// `slice_frames` (this frame's `slice_frames` pass, all muscles, as in `PackedMuscles`).
    /// The arrays must belong to `body` and `packed`; a mismatch is an error, not a panic.
    pub fn from_body(
        body: &Body,
        segment_world: &[Affine3A],
        slice_frames: &[SliceFrame],
        packed: &PackedMuscles,
    ) -> Result<AnatomyMeshes> {
        let here = "render: anatomy";
        if packed.muscles.len() != body.muscles.len() {
            return Err(Error::input(
                here,
                format!(
                    "{} packed muscles for a body of {}",
                    packed.muscles.len(),
                    body.muscles.len()
                ),
            ));
        }
        if slice_frames.len() < packed.slices.len() {
            return Err(Error::input(
                here,
                format!(
                    "{} slice frames for {} muscle slices",
                    slice_frames.len(),
                    packed.slices.len()
                ),
            ));
        }
        let (sphere, sphere_triangles) = uv_sphere(ELLIPSOID_STACKS, ELLIPSOID_SLICES);
        let mut out = AnatomyMeshes::default();
        for r in &body.rigids {
            let world = *segment_world.get(r.segment).ok_or_else(|| {
                Error::input(
                    format!("{here}: {}", r.name),
                    format!(
                        "segment {} but only {} segment transforms",
                        r.segment,
                        segment_world.len()
                    ),
                )
            })?;
            let kind = match r.kind {
                TissueKind::Bone => PartKind::Bone,
                TissueKind::Stuffing => PartKind::Stuffing,
            };
            match &r.shape {
                RigidShape::Ellipsoid(e) => {
                    let map = world * e.local_transform();
                    out.push_mapped(&sphere, &sphere_triangles, map, kind);
                }
                RigidShape::Mesh(m) => {
                    if let Some(t) = m
                        .triangles
                        .iter()
                        .flatten()
                        .find(|&&i| i as usize >= m.vertices.len())
                    {
                        return Err(Error::input(
                            format!("{here}: {}", r.name),
                            format!(
                                "triangle index {t} out of range ({} vertices)",
                                m.vertices.len()
                            ),
                        ));
                    }
                    out.push_mapped(&m.vertices, &m.triangles, world, kind);
                }
            }
        }
        for (mi, m) in body.muscles.iter().enumerate() {
            let g = &packed.muscles[mi];
            if (g.slice_base + g.slice_count) as usize > slice_frames.len() {
                return Err(Error::input(
                    format!("{here}: {}", m.name),
                    "its slices are past the end of the slice frames",
                ));
            }
            let (vertices, triangles) =
                drawn_mesh(packed.frames_of(mi, slice_frames), m.ring.max(3));
            out.parts.push((
                vertices.iter().map(|v| v.to_array()).collect(),
                triangles,
                PartKind::Muscle,
            ));
        }
        Ok(out)
    }

    /// The model's anatomy for one frame: FK's transforms from `input`, the muscles from this
    /// frame's `slice_frames` (the CPU frame's, or the engine's `read_slice_frames()`).
    pub fn from_frame(
        model: &Model,
        input: &FrameInput,
        slice_frames: &[SliceFrame],
    ) -> Result<AnatomyMeshes> {
        let world: Vec<Affine3A> = input.segment_world.iter().map(|a| a.to_affine()).collect();
        AnatomyMeshes::from_body(&model.body, &world, slice_frames, &model.packed)
    }

    /// Adds a part.
    pub fn push(&mut self, positions: Vec<[f32; 3]>, triangles: Vec<[u32; 3]>, kind: PartKind) {
        self.parts.push((positions, triangles, kind));
    }

    /// Adds `vertices` mapped through `map`. A mirroring map (negative determinant) would turn
    /// the triangles inside out, so their winding is flipped back.
    fn push_mapped(
        &mut self,
        vertices: &[Vec3],
        triangles: &[[u32; 3]],
        map: Affine3A,
        kind: PartKind,
    ) {
        let positions = vertices
            .iter()
            .map(|&v| map.transform_point3(v).to_array())
            .collect();
        let mirrored = map.matrix3.determinant() < 0.0;
        let triangles = triangles
            .iter()
            .map(|&[a, b, c]| if mirrored { [a, c, b] } else { [a, b, c] })
            .collect();
        self.parts.push((positions, triangles, kind));
    }

    /// Triangles of all parts together: what a picture of this anatomy draws.
    pub fn triangle_count(&self) -> usize {
        self.parts.iter().map(|p| p.1.len()).sum()
    }

    /// The bounding box of every part's vertices; `None` when there are none.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let points = self
            .parts
            .iter()
            .flat_map(|p| p.0.iter())
            .map(|&p| Vec3::from(p));
        points.fold(None, |acc, p| match acc {
            None => Some((p, p)),
            Some((lo, hi)) => Some((lo.min(p), hi.max(p))),
        })
    }
}

/// The unit sphere as `stacks` bands of latitude (>= 2) and `slices` points per ring (>= 3):
/// one vertex at each pole, triangles wound counter-clockwise seen from outside.
pub fn uv_sphere(stacks: usize, slices: usize) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let (stacks, slices) = (stacks.max(2), slices.max(3));
    let mut vertices = vec![Vec3::Y];
    for i in 1..stacks {
        let phi = std::f32::consts::PI * i as f32 / stacks as f32;
        for j in 0..slices {
            let theta = std::f32::consts::TAU * j as f32 / slices as f32;
            vertices.push(Vec3::new(
                phi.sin() * theta.cos(),
                phi.cos(),
                -phi.sin() * theta.sin(),
            ));
        }
    }
    vertices.push(-Vec3::Y);
    let south = (vertices.len() - 1) as u32;
    let ring = |i: usize, j: usize| (1 + (i - 1) * slices + j % slices) as u32;
    let mut triangles = Vec::with_capacity(2 * slices * (stacks - 1));
    for j in 0..slices {
        // theta runs counter-clockwise seen from +Y (x toward -z), so from outside the north
        // cap winds pole, j, j+1.
        triangles.push([0, ring(1, j), ring(1, j + 1)]);
        triangles.push([south, ring(stacks - 1, j + 1), ring(stacks - 1, j)]);
    }
    for i in 1..stacks - 1 {
        for j in 0..slices {
            triangles.push([ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)]);
            triangles.push([ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)]);
        }
    }
    (vertices, triangles)
}

/// Area-weighted vertex normals (the formula of the `normals` pass, scattered rather than
/// gathered), as `vec4` with w = 0; zero where a vertex touches no area.
pub fn vertex_normals(positions: &[[f32; 3]], triangles: &[[u32; 3]]) -> Vec<[f32; 4]> {
    let mut sum = vec![Vec3::ZERO; positions.len()];
    for t in triangles {
        let [a, b, c] = t.map(|i| Vec3::from(positions[i as usize]));
        let n = (b - a).cross(c - a);
        for &i in t {
            sum[i as usize] += n;
        }
    }
    sum.into_iter()
        .map(|n| {
            n.try_normalize()
                .unwrap_or(Vec3::ZERO)
                .extend(0.0)
                .to_array()
        })
        .collect()
}
