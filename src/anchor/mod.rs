//! Anchoring (SPEC §4): the one-time attachment of every skin vertex to the body, on the CPU,
//! at the rest pose.
//!
//! Each skin vertex `x` is attached to its nearest component, measured to the component's
//! surface: an ellipsoid's solid (0 inside, [`ellipsoid`]), a mesh bone's triangles, or a
//! muscle's drawn mesh at rest (both through a [`bvh`]). The smallest distance wins and ties go
//! to the lower component index, in the global order of `Body` (bones, stuffing, muscles).
//!
//! The vertex then gets its *virtual anchor*: its own rest position written in the component's
//! parameters, so that the forward map of any later pose carries it along with the component.
//! For a rigid component those are `inverse(segment world * local transform) * x` (unit-sphere
//! parameters for an ellipsoid, box parameters for a mesh bone); for a muscle, a section `k`
//! and `(s, t, u)` with `F_k(s, t, u) = x` ([`section`]). At the rest pose the forward map gives
//! back the rest skin exactly, up to f32 rounding.
//!
//! A muscle anchor far outside its muscle can be ill-conditioned: past a thin end, or beside a
//! slice whose radius is tiny against the vertex's distance, `(s, t, u)` reach the hundreds,
//! and the forward map then multiplies every rounding error in the corners (and every change
//! of the muscle's shape) by that much. Such a vertex is anchored instead to the nearest rigid
//! component on the muscle's own segments (those of its origin and insertion points: the bones
//! it spans, and stuffing there) that may hold it (see below; when none may, the nearest rigid
//! component that may), and listed in the report ([`MAX_AMPLIFICATION`]). The skin over
//! a muscle moves with the bones the muscle spans; the nearest rigid component of the whole
//! body can be across a joint (trunk stuffing beside a thigh muscle), and skin anchored there
//! tears away from its neighbours on the muscle when the joint bends.

//! A rig may say which bones each vertex may follow ([`BoneRestriction`]): a skin that comes
//! with an artist's skin weights (glTF) says which joints move each vertex, and a bone must not
//! take skin its joint does not move at all merely because it is nearest (the skin under a
//! horse's tail is nearer to the tail's bones than to anything else, but moves with the rump).
//! Stuffing and muscles, the soft tissue under the skin, stay open to every vertex; where a
//! vertex may use no component at all, it uses any.
//!
//! **Blending across seams** (an extension, `skin_params.blend_band`, off at 0): where two
//! components that move differently meet, nearest-component anchoring puts neighbouring skin
//! vertices on different maps, and the skin shears along the line where the nearest changes
//! (a crease or a tear as the joint bends). With a band `b`, a vertex whose second-nearest such
//! component is at `d2 < d1 + b` also gets a virtual anchor on it and a blend weight
//! `β = ½ (1 - (d2 - d1) / b)`; the forward map gives `A = A1 + β (A2 - A1)`. On the line
//! where the two are equally near both sides blend half and half of the same two maps, so the
//! anchors no longer jump there. At rest both maps give the vertex back, so the blend does too.
//! A candidate whose anchor would be ill-conditioned (a muscle's, see below) is passed over for
//! the next. Where three components meet, the partner changes along a line, where the anchors
//! still jump by β times the difference of the two partners' maps.
//!
//! Anchoring is the only step that is O(vertices x components). Each component has a world box
//! at rest; a vertex evaluates the component with the nearest box first and then only those
//! whose box is no farther than the best distance found, nearest box first. Vertices run in
//! parallel and each result depends only on that vertex, so the output is the same for any
//! thread count.

pub mod bvh;
pub mod ellipsoid;
pub mod section;

use glam::{Affine3A, DAffine3, DVec3, Vec3};
use rayon::prelude::*;
use serde::{Serialize, Serializer};

use crate::body::{Body, ComponentKind, Muscle, Pose, RigidShape};
use crate::error::{Error, Result};
use crate::layout::{SliceFrame, VertexAnchor};
use crate::model::{Blends, FrameInput, Model, PackedMuscles, SkinParams};
use crate::skin::Skin;

use bvh::{box_distance_squared, TriangleBvh};
use ellipsoid::{to_f64, PlacedEllipsoid};
use section::MuscleSections;

/// A vertex farther than this fraction of the skin's extent from every component is "far":
/// most likely a skin part with no anatomy under it.
pub const FAR_FRACTION: f32 = 0.1;

/// The largest amplification accepted for a muscle anchor: the sum of the absolute trilinear
/// weights of its eight corners, `max(1,|s|) max(1,|t|) (|1-u| + |u|)`, which is 1 inside the
/// muscle and bounds how much corner rounding (or muscle deformation) the anchor magnifies.
/// Skin lying up to a few radii off a muscle stays well below it.
pub const MAX_AMPLIFICATION: f32 = 32.0;

/// The amplification of a muscle anchor's `(s, t, u)`; see [`MAX_AMPLIFICATION`].
pub fn amplification(stu: [f32; 3]) -> f32 {
    let [s, t, u] = stu;
    s.abs().max(1.0) * t.abs().max(1.0) * ((1.0 - u).abs() + u.abs())
}

/// Per skin vertex, the segments whose bones may hold it (stuffing and muscles may hold any
/// vertex), as CSR: `offsets[v]..offsets[v + 1]` into `segments`. An empty list allows every
/// bone; a list of segments without bones (`u32::MAX`, say) allows none.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BoneRestriction {
    pub offsets: Vec<u32>,
    pub segments: Vec<u32>,
}

impl BoneRestriction {
    /// From one list of segments per vertex.
    pub fn from_lists(lists: &[Vec<u32>]) -> BoneRestriction {
        let mut r = BoneRestriction {
            offsets: Vec::with_capacity(lists.len() + 1),
            segments: Vec::new(),
        };
        r.offsets.push(0);
        for l in lists {
            r.segments.extend_from_slice(l);
            r.offsets.push(r.segments.len() as u32);
        }
        r
    }

    /// The number of vertices it has lists for.
    pub fn vertex_count(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// The segments whose bones may hold vertex `v` (empty: every bone).
    pub fn of(&self, v: usize) -> &[u32] {
        &self.segments[self.offsets[v] as usize..self.offsets[v + 1] as usize]
    }
}

/// The anchors of a skin and what anchoring found.
#[derive(Clone, Debug, PartialEq)]
pub struct Anchoring {
    /// Per vertex, its virtual anchor: what the forward map reads.
    pub anchors: Vec<VertexAnchor>,
    /// Per vertex, its *anchor*: the nearest point of its nearest component, in that
    /// component's parameters, encoded like a virtual anchor (so `cpu::forward_map` of these
    /// gives the anchor points at any pose, for display). For an ellipsoid that contains the
    /// vertex the nearest point of the solid is the vertex itself.
    pub surface: Vec<VertexAnchor>,
    /// Per vertex, the virtual anchor on its blend partner and the weight of that one (0: no
    /// partner, and the entry repeats `anchors`). See the module docs.
    pub blend_anchors: Vec<VertexAnchor>,
    pub blend_weights: Vec<f32>,
    /// Per vertex, its nearest component and the distance to it.
    pub component: Vec<u32>,
    pub distance: Vec<f32>,
    pub report: AnchorReport,
}

/// The `sinew anchor` report (SPEC §7).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AnchorReport {
    pub vertices: usize,
    /// Per component in the global order: vertices it holds and their largest distance.
    pub components: Vec<ComponentReport>,
    /// Vertices whose tri-affine solve failed, with the fallback used.
    pub failures: Vec<AnchorFailure>,
    /// Vertices nearest to a muscle whose anchor there would be ill-conditioned, anchored to
    /// a rigid component of the muscle's instead.
    pub reanchored: Vec<Reanchored>,
    pub far: FarReport,
    /// Vertices that blend toward a second component across a seam (`blend_band`).
    pub blended: usize,
}

/// One component's line of the report: its name and kind, the vertices it holds, how far.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ComponentReport {
    pub name: String,
    #[serde(serialize_with = "kind_name")]
    pub kind: ComponentKind,
    /// Vertices whose nearest component this is (including those listed in `failures` and
    /// `reanchored`, whose anchors are on a rigid component instead).
    pub vertices: usize,
    /// The largest distance from one of them to this component (0 without vertices).
    pub max_distance: f32,
}

/// A vertex nearest to a muscle whose `F_k(s, t, u) = x` converged in no section.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AnchorFailure {
    pub vertex: usize,
    /// The muscle's component index.
    pub component: usize,
    /// The smallest residual `|F_k(s, t, u) - x|` reached, in skin units.
    pub error: f32,
    /// What the vertex was anchored to instead.
    pub fallback: String,
}

/// A vertex whose muscle anchor would amplify rounding by more than [`MAX_AMPLIFICATION`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Reanchored {
    pub vertex: usize,
    /// The muscle's component index, and the amplification its anchor would have had.
    pub muscle: usize,
    pub amplification: f32,
    /// The rigid component that holds the vertex instead: the nearest of those on the muscle's
    /// origin and insertion segments that may hold it (any rigid one that may, when none of
    /// those may).
    pub component: usize,
}

/// Vertices far from every component.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FarReport {
    /// `FAR_FRACTION` x the skin's extent.
    pub threshold: f32,
    /// Vertices farther than `threshold` from every component.
    pub count: usize,
    /// The largest nearest-component distance over all vertices, and its (lowest) vertex.
    pub worst_distance: f32,
    pub worst_vertex: Option<usize>,
}

fn kind_name<S: Serializer>(kind: &ComponentKind, s: S) -> std::result::Result<S::Ok, S::Error> {
    s.serialize_str(kind.as_str())
}

/// The muscles' slice frames at the rest pose (`cpu::slice_frames` of the rest `FrameInput`).
pub fn rest_slice_frames(body: &Body, packed: &PackedMuscles) -> Vec<SliceFrame> {
    let input = FrameInput::new(body, &Pose::rest(body.skeleton.len()));
    let mut frames = vec![SliceFrame::default(); packed.slices.len()];
    crate::cpu::slice_frames(
        &input.segment_world,
        &packed.muscles,
        &packed.slices,
        &mut frames,
    );
    frames
}

/// Packs the muscles, anchors `skin.positions` at the rest pose and builds the `Model`.
///
/// # Panics
/// When the body cannot anchor the skin (see [`anchor_skin`]); bodies from user input go
/// through [`try_build_model`].
pub fn build_model(body: Body, skin: Skin, params: SkinParams) -> (Model, AnchorReport) {
    try_build_model(body, skin, params).unwrap_or_else(|e| panic!("anchoring failed: {e}"))
}

/// [`build_model`] with errors: a body with bad indices, no components, degenerate shapes, or
/// a skin with non-finite positions.
pub fn try_build_model(
    body: Body,
    skin: Skin,
    params: SkinParams,
) -> Result<(Model, AnchorReport)> {
    try_build_model_restricted(body, skin, params, None)
}

/// [`try_build_model`] with the bones each vertex may follow ([`BoneRestriction`], in the
/// skin's welded vertex order).
pub fn try_build_model_restricted(
    body: Body,
    skin: Skin,
    params: SkinParams,
    bones: Option<&BoneRestriction>,
) -> Result<(Model, AnchorReport)> {
    validate_body(&body)?;
    let packed = PackedMuscles::new(&body);
    let frames = rest_slice_frames(&body, &packed);
    let options = AnchorOptions {
        bones,
        blend_band: params.blend_band,
    };
    let anchoring = anchor_skin_with(&body, &packed, &frames, &skin.positions, options)?;
    let blends = Blends {
        anchors: anchoring.blend_anchors,
        weights: anchoring.blend_weights,
    };
    let model = Model::with_blends(body, skin, params, packed, anchoring.anchors, blends);
    Ok((model, anchoring.report))
}

/// Checks the indices that FK, muscle packing and anchoring follow, so that none of them can
/// index out of bounds on a hand-built or badly loaded body.
pub fn validate_body(body: &Body) -> Result<()> {
    let n = body.skeleton.len();
    for (i, s) in body.skeleton.segments.iter().enumerate() {
        if let Some(p) = s.parent {
            if p >= i {
                return Err(Error::input(
                    format!("segment \"{}\".parent", s.name),
                    "a parent must come before its children",
                ));
            }
        }
    }
    if body.bone_count > body.rigids.len() {
        return Err(Error::input(
            "body",
            format!(
                "bone_count {} exceeds the {} rigid components",
                body.bone_count,
                body.rigids.len()
            ),
        ));
    }
    for (c, r) in body.rigids.iter().enumerate() {
        let kind = body.component_kind(c).as_str();
        if r.segment >= n {
            return Err(Error::input(
                format!("{kind} \"{}\".segment", r.name),
                format!("segment index {} out of range ({n} segments)", r.segment),
            ));
        }
    }
    for m in &body.muscles {
        if m.slices < 2 {
            return Err(Error::input(
                format!("muscle \"{}\".slices", m.name),
                "needs at least 2 slices",
            ));
        }
        if m.ring < 3 {
            return Err(Error::input(
                format!("muscle \"{}\".ring", m.name),
                "needs at least 3 vertices per ring",
            ));
        }
        for (field, a) in [
            ("origins[0]", &m.origins[0]),
            ("origins[1]", &m.origins[1]),
            ("insertions[0]", &m.insertions[0]),
            ("insertions[1]", &m.insertions[1]),
        ] {
            if a.bone >= body.bone_count || a.segment >= n {
                return Err(Error::input(
                    format!("muscle \"{}\".{field}.bone", m.name),
                    "not a bone of this body",
                ));
            }
        }
    }
    Ok(())
}

/// Anchors every skin vertex (`positions`, welded order) to its nearest component at rest.
/// `packed` must be `PackedMuscles::new(body)` and `rest_frames` its [`rest_slice_frames`].
pub fn anchor_skin(
    body: &Body,
    packed: &PackedMuscles,
    rest_frames: &[SliceFrame],
    positions: &[Vec3],
) -> Result<Anchoring> {
    anchor_skin_with(
        body,
        packed,
        rest_frames,
        positions,
        AnchorOptions::default(),
    )
}

/// What [`anchor_skin_with`] may do beyond SPEC §4.
#[derive(Clone, Copy, Debug, Default)]
pub struct AnchorOptions<'a> {
    /// The bones each vertex may follow ([`BoneRestriction`]); `None`: any.
    pub bones: Option<&'a BoneRestriction>,
    /// Blending across seams (module docs); 0: off.
    pub blend_band: f32,
}

/// [`anchor_skin`] with [`AnchorOptions`].
pub fn anchor_skin_with(
    body: &Body,
    packed: &PackedMuscles,
    rest_frames: &[SliceFrame],
    positions: &[Vec3],
    options: AnchorOptions,
) -> Result<Anchoring> {
    validate_anchor_inputs(body, packed, rest_frames, positions, options)?;
    let components = Components::new(body, packed, rest_frames)?;
    let results = anchor_vertices(&components, positions, options);
    let (report_components, failures, reanchored, far) =
        tally_results(body, &components, positions, &results);

    Ok(Anchoring {
        anchors: results.iter().map(|r| r.anchor).collect(),
        blend_anchors: results
            .iter()
            .map(|r| r.blend.map_or(r.anchor, |b| b.0))
            .collect(),
        blend_weights: results
            .iter()
            .map(|r| r.blend.map_or(0.0, |b| b.1))
            .collect(),
        surface: results.iter().map(|r| r.surface).collect(),
        component: results.iter().map(|r| r.component).collect(),
        distance: results.iter().map(|r| r.distance).collect(),
        report: AnchorReport {
            vertices: positions.len(),
            components: report_components,
            failures,
            reanchored,
            far,
            blended: results.iter().filter(|r| r.blend.is_some()).count(),
        },
    })
}

/// Checks the body, the options and the inputs' sizes and values before anchoring.
fn validate_anchor_inputs(
    body: &Body,
    packed: &PackedMuscles,
    rest_frames: &[SliceFrame],
    positions: &[Vec3],
    options: AnchorOptions,
) -> Result<()> {
    let bones = options.bones;
    validate_body(body)?;
    if !(options.blend_band.is_finite() && options.blend_band >= 0.0) {
        return Err(Error::Runtime(format!(
            "anchoring: blend band {} is not 0 or a positive length",
            options.blend_band
        )));
    }
    if let Some(r) = bones {
        let offsets_ok = r.offsets.first() == Some(&0)
            && r.offsets.windows(2).all(|w| w[0] <= w[1])
            && r.offsets.last().map(|&o| o as usize) == Some(r.segments.len());
        if !offsets_ok {
            return Err(Error::Runtime(
                "anchoring: a bone restriction's offsets do not index its segments (CSR)".into(),
            ));
        }
        if r.vertex_count() != positions.len() {
            return Err(Error::Runtime(format!(
                "anchoring: a bone restriction for {} vertices on a skin of {}",
                r.vertex_count(),
                positions.len()
            )));
        }
    }
    if packed.muscles.len() != body.muscles.len() || rest_frames.len() != packed.slices.len() {
        return Err(Error::Runtime(format!(
            "anchoring: {} packed muscles and {} rest slice frames for a body of {} muscles and {} slices",
            packed.muscles.len(),
            rest_frames.len(),
            body.muscles.len(),
            packed.slices.len()
        )));
    }
    if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
        return Err(Error::input(
            format!("skin vertex {i}"),
            format!("position {} is not finite", positions[i]),
        ));
    }
    if body.component_count() == 0 && !positions.is_empty() {
        return Err(Error::input(
            "body",
            "has no bones, stuffing or muscles to anchor the skin to",
        ));
    }
    Ok(())
}

/// Anchors each vertex to its components, in parallel, in vertex order.
fn anchor_vertices(
    components: &Components,
    positions: &[Vec3],
    options: AnchorOptions,
) -> Vec<VertexResult> {
    let bones = options.bones;
    positions
        .par_iter()
        .enumerate()
        .with_min_len(512)
        .map_init(
            || Vec::with_capacity(components.len()),
            |scratch, (v, &x)| {
                let allowed = bones.map_or(&[][..], |r| r.of(v));
                components.anchor_vertex(x, allowed, options.blend_band, scratch)
            },
        )
        .collect()
}

/// Tallies the per-vertex results into the report's per-component, failure, re-anchoring and
/// far-vertex entries, in vertex order.
fn tally_results(
    body: &Body,
    components: &Components,
    positions: &[Vec3],
    results: &[VertexResult],
) -> (
    Vec<ComponentReport>,
    Vec<AnchorFailure>,
    Vec<Reanchored>,
    FarReport,
) {
    let mut report_components: Vec<ComponentReport> = (0..body.component_count())
        .map(|c| ComponentReport {
            name: body.component_name(c).to_string(),
            kind: body.component_kind(c),
            vertices: 0,
            max_distance: 0.0,
        })
        .collect();
    let mut failures = Vec::new();
    let mut reanchored = Vec::new();
    let extent = crate::skin::bounding_box(positions)
        .map(|(lo, hi)| (hi - lo).length())
        .unwrap_or(0.0);
    let mut far = FarReport {
        threshold: FAR_FRACTION * extent,
        count: 0,
        worst_distance: 0.0,
        worst_vertex: None,
    };
    for (i, r) in results.iter().enumerate() {
        let c = &mut report_components[r.component as usize];
        c.vertices += 1;
        c.max_distance = c.max_distance.max(r.distance);
        if r.distance > far.threshold {
            far.count += 1;
        }
        if far.worst_vertex.is_none() || r.distance > far.worst_distance {
            far.worst_distance = r.distance;
            far.worst_vertex = Some(i);
        }
        if let Some((amplification, component)) = r.reanchored {
            reanchored.push(Reanchored {
                vertex: i,
                muscle: r.component as usize,
                amplification,
                component: component as usize,
            });
        }
        if let Some(error) = r.failure {
            let bone = components.origin_bone(r.component as usize);
            failures.push(AnchorFailure {
                vertex: i,
                component: r.component as usize,
                error,
                fallback: format!(
                    "rigid on bone \"{}\" (component {bone}), the first origin bone of muscle \"{}\"",
                    body.component_name(bone),
                    body.component_name(r.component as usize)
                ),
            });
        }
    }

    (report_components, failures, reanchored, far)
}

/// What anchoring decides for one vertex.
#[derive(Clone, Copy, Debug)]
struct VertexResult {
    anchor: VertexAnchor,
    surface: VertexAnchor,
    component: u32,
    distance: f32,
    /// The smallest residual when the muscle solve failed (the anchor is then the fallback).
    failure: Option<f32>,
    /// The amplification of a rejected muscle anchor, and the rigid component used instead.
    reanchored: Option<(f32, u32)>,
    /// The blend partner's virtual anchor and its weight.
    blend: Option<(VertexAnchor, f32)>,
}

/// One component's geometry at rest, in world space.
enum Shape {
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
struct Components {
    shapes: Vec<Shape>,
    /// Components `0..rigid_count` are rigid, the rest muscles.
    rigid_count: usize,
    /// Per muscle, the rigid components on the segments of its origin and insertion points.
    muscle_rigids: Vec<Vec<usize>>,
    /// Per component, its segment when it is a bone (what a [`BoneRestriction`] names).
    bone_segment: Vec<Option<u32>>,
    /// Per rigid component, its segment.
    rigid_segment: Vec<usize>,
    lo: Vec<Vec3>,
    hi: Vec<Vec3>,
    /// Per rigid component: world -> its parameters, the inverse of exactly the f32 map that
    /// `forward_map` applies (`FrameInput::component_world`), in f64.
    to_params: Vec<DAffine3>,
}

/// Box distances count as this much smaller (squared) than computed, so that rounding can
/// never prune the component that is truly nearest.
const BOX_SLACK: f32 = 1.0 - 1e-5;

impl Components {
    /// Checks and places every component at rest, with its padded box and parameter map.
    fn new(body: &Body, packed: &PackedMuscles, rest_frames: &[SliceFrame]) -> Result<Components> {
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

    fn len(&self) -> usize {
        self.shapes.len()
    }

    fn origin_bone(&self, c: usize) -> usize {
        match &self.shapes[c] {
            Shape::Muscle { origin_bone, .. } => *origin_bone,
            _ => c,
        }
    }

    /// Distance from `x` to component `c` and the nearest point, or `None` when it is farther
    /// than `bound` (a distance equal to `bound` is returned).
    fn query(&self, c: usize, x: Vec3, bound: f32) -> Option<(f32, DVec3)> {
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

    /// The nearest component to `x` (ties to the lower index), its distance and nearest point,
    /// among the components `allowed` may use (see [`Self::may_hold`]), or among all when it
    /// may use none. `scratch` is reused between vertices.
    fn nearest(
        &self,
        x: Vec3,
        allowed: &[u32],
        scratch: &mut Vec<(f32, u32)>,
    ) -> (usize, f32, DVec3) {
        let allowed = self.effective(allowed);
        scratch.clear();
        let mut first = (f32::INFINITY, 0u32);
        for c in (0..self.len()).filter(|&c| self.may_hold(c, allowed)) {
            let lb2 = box_distance_squared(x, self.lo[c], self.hi[c]) * BOX_SLACK;
            scratch.push((lb2, c as u32));
            if lb2 < first.0 {
                first = (lb2, c as u32);
            }
        }
        // The nearest box first: it sets a tight bound for the rest.
        let mut best_c = first.1 as usize;
        let (mut best_d, mut best_p) = self
            .query(best_c, x, f32::INFINITY)
            .unwrap_or((f32::INFINITY, x.as_dvec3()));
        let bound2 = best_d * best_d;
        scratch.retain(|&(lb2, c)| lb2 <= bound2 && c != first.1);
        scratch.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for &(lb2, c) in scratch.iter() {
            if lb2 > best_d * best_d {
                break;
            }
            let c = c as usize;
            if let Some((d, p)) = self.query(c, x, best_d) {
                if d < best_d || (d == best_d && c < best_c) {
                    (best_c, best_d, best_p) = (c, d, p);
                }
            }
        }
        (best_c, best_d, best_p)
    }

    /// `allowed`, or no restriction (`&[]`) when it allows no component at all.
    fn effective<'a>(&self, allowed: &'a [u32]) -> &'a [u32] {
        if (0..self.len()).any(|c| self.may_hold(c, allowed)) {
            allowed
        } else {
            &[]
        }
    }

    /// Whether component `c` may hold a vertex whose bones are restricted to the segments
    /// `allowed` (empty: any bone). Stuffing and muscles may hold any vertex.
    fn may_hold(&self, c: usize, allowed: &[u32]) -> bool {
        match self.bone_segment[c] {
            Some(s) => allowed.is_empty() || allowed.contains(&s),
            None => true,
        }
    }

    /// The nearest to `x` of `candidates` (at least one; ties to the earlier).
    fn nearest_of(&self, x: Vec3, candidates: &[usize]) -> Option<usize> {
        let mut best = (f32::INFINITY, *candidates.first()?);
        for &c in candidates {
            if let Some((d, _)) = self.query(c, x, best.0) {
                if d < best.0 {
                    best = (d, c);
                }
            }
        }
        Some(best.1)
    }

    /// `point` (world) in the parameters of component `c`: rigid parameters, or the muscle's
    /// section and `(s, t, u)`. `Err` (muscles only) carries the smallest residual when no
    /// section converged.
    fn parameters(&self, c: usize, point: DVec3) -> std::result::Result<VertexAnchor, f32> {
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

    fn rigid_parameters(&self, c: usize, point: DVec3) -> VertexAnchor {
        VertexAnchor::rigid(
            c as u32,
            self.to_params[c].transform_point3(point).as_vec3().into(),
        )
    }

    /// Whether components `a` and `b` carry skin the same way: rigid ones on one segment.
    fn move_together(&self, a: usize, b: usize) -> bool {
        a == b
            || (a < self.rigid_count
                && b < self.rigid_count
                && self.rigid_segment[a] == self.rigid_segment[b])
    }

    /// The blend partner of a vertex at `x` whose nearest component is `c` at `d1` (module
    /// docs): the nearest component with a well-conditioned anchor that moves differently from
    /// `c`, may hold the vertex, and is nearer than `d1 + band`; and its weight.
    fn blend_partner(
        &self,
        x: Vec3,
        c: usize,
        d1: f32,
        allowed: &[u32],
        band: f32,
    ) -> Option<(VertexAnchor, f32)> {
        if band.is_nan() || band <= 0.0 {
            return None;
        }
        let bound = d1 + band;
        // Every candidate within the band, nearest first (ties to the lower index).
        let mut candidates: Vec<(f32, usize)> = (0..self.len())
            .filter(|&c2| !self.move_together(c, c2) && self.may_hold(c2, allowed))
            .filter(|&c2| {
                box_distance_squared(x, self.lo[c2], self.hi[c2]) * BOX_SLACK <= bound * bound
            })
            .filter_map(|c2| self.query(c2, x, bound).map(|(d, _)| (d, c2)))
            .collect();
        candidates.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        // The nearest whose anchor is well-conditioned (a muscle's may not be).
        candidates.into_iter().find_map(|(d2, c2)| {
            let weight = 0.5 * (1.0 - (d2 - d1).max(0.0) / band).clamp(0.0, 1.0);
            if weight.is_nan() || weight <= 0.0 {
                return None;
            }
            match self.parameters(c2, x.as_dvec3()) {
                Ok(a) if a.is_muscle() && amplification(a.q) > MAX_AMPLIFICATION => None,
                Ok(a) => Some((a, weight)),
                Err(_) => None,
            }
        })
    }

    fn anchor_vertex(
        &self,
        x: Vec3,
        allowed: &[u32],
        blend_band: f32,
        scratch: &mut Vec<(f32, u32)>,
    ) -> VertexResult {
        // The same restriction for the nearest component, re-anchoring and the blend partner.
        let allowed = self.effective(allowed);
        let (c, distance, nearest) = self.nearest(x, allowed, scratch);
        let xd = x.as_dvec3();
        let fallback = |p: DVec3| self.rigid_parameters(self.origin_bone(c), p);
        let (anchor, failure, reanchored) = match self.parameters(c, xd) {
            Ok(a) if a.is_muscle() && amplification(a.q) > MAX_AMPLIFICATION => {
                // The muscle's own rigid components that may hold the vertex; else any rigid
                // one that may; else its own all the same; else its first origin bone (a
                // muscle hangs between bones, so its own list holds at least those).
                let own = &self.muscle_rigids[c - self.rigid_count];
                let may: Vec<usize> = own
                    .iter()
                    .copied()
                    .filter(|&r| self.may_hold(r, allowed))
                    .collect();
                let may = if may.is_empty() {
                    (0..self.rigid_count)
                        .filter(|&r| self.may_hold(r, allowed))
                        .collect()
                } else {
                    may
                };
                let r = self
                    .nearest_of(x, if may.is_empty() { own } else { &may })
                    .unwrap_or_else(|| self.origin_bone(c));
                (
                    self.rigid_parameters(r, xd),
                    None,
                    Some((amplification(a.q), r as u32)),
                )
            }
            Ok(a) => (a, None, None),
            Err(e) => (fallback(xd), Some(e), None),
        };
        let surface = self
            .parameters(c, nearest)
            .unwrap_or_else(|_| fallback(nearest));
        // Only a vertex that kept its nearest component's anchor blends.
        let blend = if reanchored.is_none() && failure.is_none() {
            self.blend_partner(x, c, distance, allowed, blend_band)
        } else {
            None
        };
        VertexResult {
            blend,
            anchor,
            surface,
            component: c as u32,
            distance,
            failure,
            reanchored,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::{Ellipsoid, MeshBone, Muscle, Rigid, Segment, Skeleton, TissueKind};
    use crate::math::SplitMix64;
    use glam::Quat;

    /// A chain of segments with ellipsoids, a mesh bone and muscles, crowded together so that
    /// many boxes overlap.
    fn body(rng: &mut SplitMix64) -> Body {
        let mut segments = Vec::new();
        for i in 0..4 {
            segments.push(Segment {
                name: format!("s{i}"),
                parent: if i == 0 { None } else { Some(i - 1) },
                rest_translation: if i == 0 {
                    Vec3::ZERO
                } else {
                    Vec3::new(0.0, -0.6, 0.1)
                },
                rest_rotation: Quat::from_rotation_z(0.2 * i as f32),
                limits_min: Vec3::splat(-1.0),
                limits_max: Vec3::splat(1.0),
            });
        }
        let mut rigids = Vec::new();
        for i in 0..12 {
            rigids.push(Rigid {
                name: format!("e{i}"),
                kind: if i < 8 {
                    TissueKind::Bone
                } else {
                    TissueKind::Stuffing
                },
                segment: i % 4,
                shape: RigidShape::Ellipsoid(Ellipsoid {
                    center: rng.in_unit_ball() * 0.3,
                    rotation: Quat::from_euler(
                        glam::EulerRot::XYZ,
                        rng.range(-3.0, 3.0),
                        rng.range(-3.0, 3.0),
                        rng.range(-3.0, 3.0),
                    ),
                    radii: Vec3::new(
                        rng.range(0.03, 0.3),
                        rng.range(0.03, 0.3),
                        rng.range(0.03, 0.3),
                    ),
                }),
            });
        }
        // A mesh bone (an octahedron) among the bones, before the stuffing.
        let (oct, tris) = crate::testgen::octahedron();
        let oct = oct
            .into_iter()
            .map(|v| v * 0.15 + Vec3::new(0.1, -0.1, 0.0))
            .collect();
        rigids.insert(
            8,
            Rigid {
                name: "mesh".into(),
                kind: TissueKind::Bone,
                segment: 2,
                shape: RigidShape::Mesh(MeshBone::new(oct, tris)),
            },
        );
        let mut body = Body {
            skeleton: Skeleton { segments },
            rigids,
            bone_count: 9,
            muscles: Vec::new(),
        };
        for (a, b) in [(0usize, 1usize), (1, 2), (2, 3), (4, 6)] {
            let o = [
                body.attachment(a, Vec3::new(1.0, 0.0, 0.3)),
                body.attachment(a, Vec3::new(1.0, 0.0, -0.3)),
            ];
            let i = [
                body.attachment(b, Vec3::new(-1.0, 0.2, 0.3)),
                body.attachment(b, Vec3::new(-1.0, 0.2, -0.3)),
            ];
            body.muscles
                .push(Muscle::new(&format!("m{a}{b}"), o, i, 0.12));
        }
        body
    }

    /// The pruned search picks exactly what evaluating every component would.
    #[test]
    fn pruning_matches_exhaustive_search() {
        let mut rng = SplitMix64(3);
        let body = body(&mut rng);
        let packed = PackedMuscles::new(&body);
        let frames = rest_slice_frames(&body, &packed);
        let comps = Components::new(&body, &packed, &frames).unwrap();
        let mut scratch = Vec::new();
        let mut pruned_work = 0usize;
        for _ in 0..4000 {
            let x = rng.in_unit_ball() * 1.5 + Vec3::new(0.0, -0.8, 0.0);
            let (c, d, _) = comps.nearest(x, &[], &mut scratch);
            let mut best = (usize::MAX, f32::INFINITY);
            for k in 0..comps.len() {
                let (dk, _) = comps.query(k, x, f32::INFINITY).unwrap();
                if dk < best.1 {
                    best = (k, dk);
                }
            }
            assert_eq!((c, d), best, "at {x}");
            pruned_work += scratch.len();
        }
        // The boxes do prune: far fewer candidates than components on average.
        assert!(
            (pruned_work as f32 / 4000.0) < comps.len() as f32 * 0.5,
            "{pruned_work}"
        );
    }

    #[test]
    fn errors_name_the_item() {
        let mut rng = SplitMix64(3);
        let mut b = body(&mut rng);
        let packed = PackedMuscles::new(&b);
        let frames = rest_slice_frames(&b, &packed);
        let e = anchor_skin(&b, &packed, &frames, &[Vec3::new(f32::NAN, 0.0, 0.0)]).unwrap_err();
        assert!(e.to_string().contains("skin vertex 0"), "{e}");
        if let RigidShape::Ellipsoid(el) = &mut b.rigids[3].shape {
            el.radii.y = 0.0;
        }
        let e = anchor_skin(&b, &packed, &frames, &[Vec3::ZERO]).unwrap_err();
        assert!(e.to_string().contains("bone \"e3\".ellipsoid"), "{e}");
        b.rigids[2].segment = 99;
        let e = validate_body(&b).unwrap_err();
        assert!(e.to_string().contains("bone \"e2\".segment"), "{e}");
        let empty = Body::default();
        let e = anchor_skin(&empty, &PackedMuscles::new(&empty), &[], &[Vec3::ZERO]).unwrap_err();
        assert!(e.to_string().contains("no bones"), "{e}");
        assert_eq!(e.exit_code(), 2);
    }
}
