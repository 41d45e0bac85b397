//! Anchoring (SPEC §4): the one-time attachment of every skin vertex to the body, on the CPU,
//! at the rest pose. [`build_model`] (in `build`) anchors a skin and packs the `Model`: the
//! one way to make one.
//!
//! Each skin vertex `x` is attached to its nearest component, measured to the component's
//! surface: an ellipsoid's solid (0 inside, [`ellipsoid`]), a mesh bone's triangles, or a
//! muscle's drawn mesh at rest (both through a [`crate::bvh`]). The smallest distance wins and ties go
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

mod build;

mod components;
pub mod ellipsoid;
mod report;
mod restriction;
mod search;
pub mod section;

pub use build::{build_model, BuildOptions};
pub use report::{
    AnchorFailure, AnchorReport, Anchoring, ComponentReport, FarReport, Reanchored, FAR_FRACTION,
};
pub use restriction::BoneRestriction;

use glam::Vec3;

use crate::body::{Body, Pose};
use crate::error::{Error, Result};
use crate::layout::SliceFrame;
use crate::model::{FrameInput, PackedMuscles};

use components::Components;
use report::tally_results;
use search::anchor_vertices;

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::{
        Ellipsoid, MeshBone, Muscle, Rigid, RigidShape, Segment, Skeleton, TissueKind,
    };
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
