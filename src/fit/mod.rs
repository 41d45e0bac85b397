//! `sinew fit`: an editable rig with an anatomy fitted inside a rigged glTF skin.
//!
//! Schneider & Wilhelms built their horse by hand (§5 of the paper: lay the hierarchy out over
//! pictures of the skin, add bones, muscles and stuffing interactively, then fine-tune them to
//! fit inside the skin), and name "inflating" muscles toward the overlying skin as future work.
//! A rigged glTF already carries the first step, a hierarchy placed inside the skin; this
//! module does the rest automatically and writes it all down as a rig file (SPEC §6) to edit:
//!
//! - **Segments** are the glTF joints, with their names and parents, at the *bind pose* (the
//!   pose the skin is stored in, `GltfAsset::skeleton`): `rest` is the bind-pose local
//!   transform, its rotation as XYZ Euler degrees (the report gives the round trip's error).
//!   Limits are ±180° on every axis: a glTF rig has none, and the clip's angles, relative to
//!   the bind pose, are XYZ Euler angles within ±180°, so nothing it does is clamped. Tighten
//!   them in the file.
//! - **The skin and the clip** stay in the glTF: `"skin": { "gltf": ... }` and
//!   `"animation": { "gltf": ..., "clip": ... }`, relative to the rig file. The rig loader
//!   samples the clip at the rig's `fps` (set to the clip's own key rate where it has one).
//! - **Bones** ([`shapes`]): an ellipsoid along every joint that moves skin, from the joint to
//!   the joint that continues its chain ([`joints`]), sized to the skin around it. Joints that
//!   move no skin (no vertex has weight on them: the armature node, IK pole targets) are kept
//!   as segments but get no component; the report lists them. Short side branches (ears)
//!   get a bone on every joint too, so that the clip's ear motion is kept: with bones held
//!   only by the skin their joints move (`skin.bones_by_weights`) and anchors blended across
//!   the seams, the two faces of a thin ear no longer cross as it bends (the horse's Gallop
//!   has as few crossings with three ear bones a side as with one; the tip is too thin for
//!   one inside the margin, and its skin goes to the bone before it).
//! - **Stuffing**: one ellipsoid per spine joint, fitted to the skin that joint dominates and
//!   named for its place between the limbs: rump, barrel, chest, neck, head (repeated names
//!   numbered: neck_1, neck_2, ...; "trunk" up to a lone girdle).
//! - **Muscles**: on each limb (a left/right branch of the spine whose chain is long enough to
//!   be a leg) a front and a back muscle across every joint of the leg, from the bone before it
//!   in the leg's chain to the joint's own: hip, stifle and hock, shoulder and knee on the horse.
//!   A sideways connector (the horse's "shoulder" segments run across the body from the spine
//!   to the top of the leg) holds the muscles of the joint below it but gets none across its
//!   own. Bellies are inflated toward the overlying skin. An IK rig's foot, parented to the
//!   armature rather than to the leg, continues its leg ([`joints`]): the leg's last bone aims
//!   at it, and the muscles go on across it (the horse's fetlocks and pasterns), so that the
//!   skin there is carried by muscles spanning both bones rather than split between them.
//!
//! `fit_asset` runs these as phases, in this order (`phases`): the skin to fit inside; the
//! segments, whose skeleton the joints are read at; then a `Fit` over that skin and those
//! joints (with each joint's bone axis and the chains they form), one method per phase: limbs,
//! bones, stuffing, the body so far, muscles, and the rig file with its report. Each phase
//! takes the earlier phases' results it needs and returns its own.
//!
//! Nothing sticks out at rest: every ellipsoid's sampled surface and every vertex of every
//! drawn muscle is inside the skin by a margin (the winding-number test of [`surface`]); the
//! rig is loaded back from what will be written and checked again before the file is written.

pub mod joints;
mod phases;
pub mod shapes;
pub mod surface;
mod write;

use std::path::{Path, PathBuf};
use std::time::Instant;

use glam::Vec3;
use serde::Serialize;

pub use surface::SkinSurface;

use crate::body::muscle::drawn_mesh;
use crate::body::{Body, Muscle, Rigid, RigidShape, Segment, Skeleton, TissueKind};
use crate::error::{Error, Result};
use crate::import::{load_gltf, Clip, GltfAsset};
use crate::math::{euler_deg_from_quat, quat_from_euler_deg, v3};
use crate::model::PackedMuscles;
use crate::rig::schema::*;
use joints::Joints;
use phases::{fit_segments, Fit, FitSkin};
use shapes::ELLIPSOID_SAMPLES;

/// Every tested point must be inside the skin by this fraction of the skin's extent.
pub const MARGIN_FRACTION: f32 = 1e-3;
/// A branch of the spine is a limb (and gets muscles) when its bones add up to this fraction
/// of the skin's extent: legs do, ears and the horse's hoof controllers do not.
pub const LIMB_FRACTION: f32 = 0.15;
/// A bone more aligned than this with the left-right axis is a sideways connector.
const SIDEWAYS: f32 = 0.7;
/// The anchor stiffness the fit writes (`skin_params.anchor_stiffness`). The fitted anatomy
/// fills the skin closely (bellies inflated to most of the clearance), so its anchors are
/// already near the skin, and holding the skin to them twice as hard as the springs' unit
/// keeps the shape the anatomy preserves: on the horse's Gallop at the worst frame (measured
/// before `blend_band`), volume -8.29 % at 1 and -7.90 % at 2 (LBS -8.24 %), self-intersecting
/// pairs 7 and 3; at 3 and 4 the seam at the throat stretched further (largest edge strain 1.5
/// and 1.7 against 1.3).
pub const ANCHOR_STIFFNESS: f32 = 2.0;
/// The fit's `skin_params.blend_band`, as a fraction of the skin's extent: anchors blend
/// across the seams between components (`anchor`). On the horse's Gallop (extent 7.6) it takes
/// the largest edge strain from 0.92-1.31 to 0.65-0.76 and self-intersecting pairs over the 8
/// frames from 33 to 22, at about the same volume; at twice the band the worst frame loses as much
/// volume as LBS.
pub const BLEND_BAND_FRACTION: f32 = 0.025;
/// What the fit writes for `skin.bones_by_weights`: a bone holds only skin its joint moves at
/// all. (Without it the skin under the horse's tail, weighted to the rump and hips only, went
/// to the tail's bones, the nearest, and tore from the rump as the tail swung: strain 1.6.)
pub const BONES_BY_WEIGHTS: f32 = 0.0;
/// What the fit writes for `skin_params.volume_projections`: the skin is held at its rest
/// volume (`cpu::volume`). Three projections restore it to f32 rounding on every dev clip
/// (horse, wolf, fox, human: from LBS-like losses of 3-11 % to below 0.01 %).
pub const VOLUME_PROJECTIONS: u32 = 3;
/// What the fit writes for `skin_params.volume_locality`, as a fraction of the skin's extent:
/// the volume comes back where the springs moved skin off its anchors (a folding hip, a
/// bending shoulder), not over skin the anatomy carries rigidly (`cpu::volume` has the
/// measurements: fewer crossings on the human and the wolf, and local).
pub const VOLUME_LOCALITY_FRACTION: f32 = 0.0005;
/// What the fit writes for `skin_params.volume_clearance`, as a fraction of the skin's
/// extent: skin within 1 % of the extent of other skin takes no volume correction, from 3 %
/// on the full one (`cpu::volume`). Measured with `LBS_BLEND` on the eight dev clips
/// (`examples/compare_all.rs`, most crossings beyond the bind pose, sinew / LBS): 0.02 gave
/// horse 5 / 26 and 2 / 6, wolf 90 / 87 and 10 / 9, fox 48 / 77 and 19 / 32, human 216 / 220
/// and 92 / 129 (with the linear locality factor and 256 candidates a vertex; with the squared factor and
/// 64, `skin::clearance::MAX_CANDIDATES`, wolf Gallop 96 and human Walk 218);
/// 0.03 and 0.05 more on the wolf (98, 104), 0 (plain) 131 and 29.
pub const VOLUME_CLEARANCE_FRACTION: f32 = 0.02;
/// What the fit writes for `skin_params.lbs_blend` (`Model::set_lbs_blend`): skin whose
/// weights are shared half and half between two joints goes halfway to the glTF's own LBS.
/// It takes the largest edge strain below LBS's on the wolf's Gallop (1.16 -> 0.73, LBS 1.09)
/// and the human's clips (1.30 -> 0.85 and 0.99 -> 0.78, LBS 0.95 and 0.98); 1.5 and 2 gave
/// fewer crossings on the wolf (95, 84) but more on the horse and the human (228, 229 against
/// LBS's 220) and, at 2, more strain than LBS on 6 of the human's 8 Walk frames.
pub const LBS_BLEND: f32 = 1.0;
/// What the fit writes for `skin_params.lbs_blend_gap`, as a fraction of the skin's extent:
/// skin within 5 % of the extent of other skin at rest goes toward the glTF's LBS by
/// `1 − gap / (5 % of the extent)` at least (`Model::set_lbs_blend`). Measured on the eight dev
/// clips with contact (CPU reference, `SINEW_TIGHT`-style sweep in `examples/solve_probe.rs`,
/// most crossings sinew / LBS; frames with more strain than LBS): at 3 %, 4 %, 5 %, 6 %, 7 %
/// every clip's crossings stay below LBS's (the wolf's Walk 8, 6, 4, 4, 6 against 9; its Gallop
/// 72–80 against 87; the human's Walk 202–213 against 220, Run 75–96 against 129), while the
/// human's Walk has one frame of more strain than LBS at 3, 4 and 6 % and none at 5 and 7 %:
/// on that clip the strain bar holds at this value, not with a margin. Without it (contact
/// on): the wolf's Walk 10 against 9 and one such human frame.
pub const LBS_BLEND_GAP_FRACTION: f32 = 0.05;
/// What the fit writes for `skin_params.contact_steps` (`cpu::contact`).
pub const CONTACT_STEPS: u32 = 2;
/// What the fit writes for `skin_params.contact_thickness`, as a fraction of the skin's
/// extent: skin that was farther apart at rest keeps 0.5 % of the extent between its sheets,
/// skin within 5 % at rest keeps its side and its rest gap (`cpu::contact`). Measured on the eight dev clips (CPU reference, `examples/solve_probe.rs`,
/// most crossings beyond the bind pose sinew / LBS at 8 frames, before `lbs_blend_gap`):
/// without contact horse 5 / 26 and 2 / 6, wolf 96 / 87 and 10 / 9, fox 48 / 77 and 19 / 32,
/// human 218 / 220 and 92 / 129; with 2 steps wolf Gallop 84, fox 35 and 18, human Walk 211
/// and Run 100, the rest unchanged. Before the pairs' facing filter
/// (`skin::contact::SAME_FACING_COS`): 3 and 4 steps gave the wolf's Gallop 87 and 74, 0.25 %
/// /// and 1 % thickness 87 and 81 (2 steps at 0.5 %: 82). With the pairs found at rest (the 64
/// nearest within 10 % of the extent): wolf Gallop 75, human Walk 213; found every step by the
/// hash over every triangle (as now): 39 and 145, the other six clips unchanged
/// (`examples/compare_all.rs`). README has the table with every term.
pub const CONTACT_THICKNESS_FRACTION: f32 = 0.005;
/// Joint limits written for every segment, degrees.
pub const LIMIT_DEG: f32 = 180.0;

/// What `fit_gltf` built and what it left out.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FitReport {
    /// The glTF fitted, as given on the command line (`fit_asset`: the asset's `source`).
    pub gltf: String,
    /// The rig file written, as given; empty from `fit_asset`, which writes none.
    pub rig: String,
    /// The clip the rig's animation plays; `None` when no clip was asked for.
    pub clip: Option<String>,
    /// The rig's frame rate (keys are sampled at it), when there is a clip.
    pub fps: Option<f32>,
    /// Welded skin vertices (distinct positions: the spring network's vertices).
    pub skin_vertices: usize,
    /// Triangles of the skinned mesh, over welded vertices.
    pub skin_triangles: usize,
    /// Diagonal of the skin's rest bounding box, skin units; the fit's sizes are fractions of it.
    pub extent: f32,
    /// The least clearance any tested point must have (`MARGIN_FRACTION` x extent).
    pub margin: f32,
    /// Segments written: one per glTF joint, including joints that got no component.
    pub segments: usize,
    /// Bones written (`bones` in the rig file).
    pub bones: usize,
    /// Stuffing ellipsoids written, one per spine joint that got one.
    pub stuffing: usize,
    /// Muscles written, front and back across the joints of every limb.
    pub muscles: usize,
    /// Largest angle between a joint's bind rotation and the rotation its XYZ degrees in the
    /// rig file give back, degrees.
    pub rest_rotation_round_trip_deg: f32,
    /// Per component, in the rig's component order (bones, stuffing, muscles).
    pub components: Vec<ComponentFit>,
    /// Chain ends continued by a detached joint (an IK foot), `[chain end, joint]` by name.
    pub continued: Vec<[String; 2]>,
    /// What was not built (joints that move no skin, bones or muscles that did not fit), why.
    pub skipped: Vec<Skipped>,
    /// The glTF loader's warnings, then the fit's own (an open skin, no limbs found).
    pub warnings: Vec<String>,
    /// Wall-clock time of the whole `fit_gltf`, load and check included, seconds; 0 from
    /// `fit_asset`.
    pub seconds: f64,
}

impl FitReport {
    /// A few lines for a terminal: what was built, the tightest fit, and what was skipped.
    pub fn summary(&self) -> String {
        let tightest = self
            .components
            .iter()
            .min_by(|a, b| a.min_clearance.total_cmp(&b.min_clearance))
            .map(|c| {
                format!(
                    "; tightest: {} \"{}\", {:.4} inside the skin",
                    c.kind, c.name, c.min_clearance
                )
            })
            .unwrap_or_default();
        let mut text = format!(
            "fitted {} segments: {} bones, {} stuffing, {} muscles in {:.2} s{tightest}\n",
            self.segments, self.bones, self.stuffing, self.muscles, self.seconds
        );
        for [end, joint] in &self.continued {
            text.push_str(&format!(
                "  continued \"{end}\" through \"{joint}\" (a joint hanging off the trunk where its bone ends, an IK foot): muscles cross it\n"
            ));
        }
        for s in &self.skipped {
            text.push_str(&format!("  skipped {}: {}\n", s.item, s.reason));
        }
        for w in &self.warnings {
            text.push_str(&format!("  warning: {w}\n"));
        }
        text
    }
}

/// One fitted component.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ComponentFit {
    /// The component's name as written in the rig file.
    pub name: String,
    /// `bone`, `stuffing` or `muscle`.
    pub kind: String,
    /// The segment it moves with (a muscle: its insertion's).
    pub segment: String,
    /// Muscles: the origin and insertion bones.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bones: Option<[String; 2]>,
    /// The smallest distance from its sampled surface (a muscle: its drawn vertices) to the
    /// skin, at rest, positive inside; at least `margin`.
    pub min_clearance: f32,
}

/// Something the fit did not build, and why.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Skipped {
    /// What was left out, e.g. `segment "Tail"`, `bone of "Ear_L"`, `muscles across "Knee"`.
    pub item: String,
    /// Why, in a sentence for the terminal and the report.
    pub reason: String,
}

/// Fits an anatomy inside the skinned mesh of the glTF file at `path` and writes it as a rig
/// file at `out_rig`, with the skin (and the clip `clip`, when given) referenced from the glTF
/// relative to the rig file. The rig is loaded back and checked before it is written; the file
/// is written whole or not at all.
pub fn fit_gltf(path: &Path, clip: Option<&str>, out_rig: &Path) -> Result<FitReport> {
    let started = Instant::now();
    let asset = load_gltf(path)?;
    let clip = match clip {
        Some(name) => Some(asset.clip(name)?),
        None => None,
    };
    let out_dir = match out_rig.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    std::fs::create_dir_all(out_dir).map_err(|e| Error::io(out_dir, e))?;
    let reference = relative_reference(out_dir, path)?;

    let (mut rig, mut report) = fit_asset(&asset)?;
    rig.skin = SkinDef {
        obj: None,
        gltf: Some(reference.clone()),
        bones_by_weights: Some(BONES_BY_WEIGHTS),
    };
    if let Some(clip) = clip {
        let fps = clip_fps(clip);
        report.fps = Some(fps);
        rig.animation = Some(AnimationDef {
            fps,
            interpolation: InterpolationDef::Linear,
            looping: false,
            keys: None,
            gltf: Some(reference),
            clip: Some(clip.name.clone()),
        });
    }
    report.gltf = path.display().to_string();
    report.rig = out_rig.display().to_string();
    report.clip = clip.map(|c| c.name.clone());

    // What will be written must load, and what it loads must sit inside the skin.
    let loaded = crate::rig::build_rig(rig.clone(), out_rig)?;
    let skin = loaded.skin();
    let surface = SkinSurface::new(&skin.positions, &skin.triangles);
    let clearances = component_clearances(&loaded.body, &surface, ELLIPSOID_SAMPLES);
    if clearances.len() != report.components.len() {
        return Err(Error::Runtime(format!(
            "fit: the rig loaded back has {} components, {} were fitted",
            clearances.len(),
            report.components.len()
        )));
    }
    for (c, fit) in clearances.iter().zip(&mut report.components) {
        // The loaded body is the fitted one up to the file's rounding of Euler degrees.
        if *c < 0.5 * report.margin {
            return Err(Error::Runtime(format!(
                "fit: {} \"{}\" loaded back reaches within {c} of the skin (fitted: {})",
                fit.kind, fit.name, fit.min_clearance
            )));
        }
        fit.min_clearance = *c;
    }
    crate::rig::save_rig(out_rig, &rig)?;
    report.seconds = started.elapsed().as_secs_f64();
    Ok(report)
}

/// The fitted rig (without skin or animation references) and its report, from a loaded asset.
///
/// The phases, in order: the skin to fit inside (`FitSkin::new`, an error when it has no
/// triangles); the segments of the glTF's joints and the skeleton they give (`fit_segments`);
/// the joints at that skeleton (`Joints::new`); then a `Fit` over them, which finds each
/// joint's bone axis, continued through a detached joint where one continues a chain end, and
/// runs the rest as its methods: the limbs (`find_limbs`), a bone inside the skin along each
/// axis (`fit_bones`), stuffing along the spine (`fit_stuffing`), the body so far
/// (`assemble_body`), muscles across the joints of every limb (`fit_muscles`), and the rig
/// file with its report (`write_rig`).
pub fn fit_asset(asset: &GltfAsset) -> Result<(RigFile, FitReport)> {
    let skin = FitSkin::new(asset)?;
    let (segments, skeleton) = fit_segments(asset);
    let joints = Joints::new(asset, &skeleton, &skin.mesh.positions, skin.extent);
    let mut fit = Fit::new(asset, &skin, &joints);
    let limbs = fit.find_limbs();
    let bones = fit.fit_bones();
    let stuffing = fit.fit_stuffing(&limbs);
    let body = fit.assemble_body(skeleton, &bones, &stuffing);
    let muscles = fit.fit_muscles(&body, &limbs, &bones);
    Ok(fit.write_rig(segments, &body, &muscles))
}

/// Per component of `body` (bones, stuffing, muscles), the smallest clearance to the skin at
/// rest of `samples` points on its surface (an ellipsoid) or of its drawn mesh's vertices (a
/// muscle), positive inside.
pub fn component_clearances(body: &Body, surface: &SkinSurface, samples: usize) -> Vec<f32> {
    let rest_world = body.skeleton.rest_world();
    let unit = surface::sphere_points(samples);
    let mut out = Vec::with_capacity(body.component_count());
    for r in &body.rigids {
        let t = rest_world[r.segment] * r.local_transform();
        let pts: Vec<Vec3> = match &r.shape {
            RigidShape::Ellipsoid(_) => unit.iter().map(|&u| t.transform_point3(u)).collect(),
            RigidShape::Mesh(m) => m
                .vertices
                .iter()
                .map(|&v| rest_world[r.segment].transform_point3(v))
                .collect(),
        };
        out.push(surface.min_clearance(&pts, f32::NEG_INFINITY));
    }
    let packed = PackedMuscles::new(body);
    let frames = crate::anchor::rest_slice_frames(body, &packed);
    for (m, muscle) in body.muscles.iter().enumerate() {
        let (vertices, _) = drawn_mesh(packed.frames_of(m, &frames), muscle.ring);
        out.push(surface.min_clearance(&vertices, f32::NEG_INFINITY));
    }
    out
}

/// The angle of the rotation between `a` and `b`, radians, in f64 from chord lengths
/// (`Quat::angle_between` takes an f32 `acos` of a dot product near 1, which cannot resolve
/// angles below ~0.04°). Unit quaternions a half-angle `φ` apart have chords
/// `|a - b| = 2 sin(φ/2)` and `|a + b| = 2 cos(φ/2)`, and the rotation between them turns by `2φ`.
fn rotation_angle(a: glam::Quat, b: glam::Quat) -> f64 {
    let (a, b) = (a.as_dquat(), b.as_dquat());
    let b = if a.dot(b) < 0.0 { -b } else { b };
    4.0 * glam::DVec4::from(a - b)
        .length()
        .atan2(glam::DVec4::from(a + b).length())
}

/// The rig's frame rate for a clip: the common key rate of its channels when they sit on one
/// (24, 25, 30, 48, 50 or 60 per second), so that every glTF key is a rig frame; else 30.
pub fn clip_fps(clip: &Clip) -> f32 {
    const RATES: [f32; 6] = [24.0, 25.0, 30.0, 48.0, 50.0, 60.0];
    RATES
        .into_iter()
        .find(|&f| {
            clip.channels.iter().flat_map(|c| &c.times).all(|&t| {
                let k = t as f64 * f as f64;
                (k - k.round()).abs() < 1e-3
            })
        })
        .unwrap_or(30.0)
}

/// `target` as a path relative to the directory `from` (both must exist), as the rig file
/// writes it.
fn relative_reference(from: &Path, target: &Path) -> Result<String> {
    let from = from.canonicalize().map_err(|e| Error::io(from, e))?;
    let to = target.canonicalize().map_err(|e| Error::read(target, e))?;
    let common = from
        .components()
        .zip(to.components())
        .take_while(|(a, b)| a == b)
        .count();
    let rel: PathBuf = if common == 0 {
        to.clone()
    } else {
        let mut rel = PathBuf::new();
        for _ in from.components().skip(common) {
            rel.push("..");
        }
        for c in to.components().skip(common) {
            rel.push(c);
        }
        rel
    };
    rel.to_str().map(str::to_string).ok_or_else(|| {
        Error::input(
            target.display().to_string(),
            "the path is not valid UTF-8, which a rig file cannot name",
        )
    })
}

#[cfg(test)]
mod tests {
    use super::phases::{number_repeats, spine_role};
    use super::*;

    #[test]
    fn spine_roles_between_the_girdles() {
        // A horse-like spine: root, pelvis (hind legs), two trunk joints, chest (front legs),
        // two neck joints, head.
        let roles: Vec<&str> = (0..8).map(|i| spine_role(i, Some(1), Some(4), 7)).collect();
        assert_eq!(
            roles,
            ["rump", "rump", "barrel", "barrel", "chest", "neck", "neck", "head"]
        );
        // One girdle (a biped's pelvis): trunk below, neck above.
        let roles: Vec<&str> = (0..4).map(|i| spine_role(i, Some(1), Some(1), 3)).collect();
        assert_eq!(roles, ["trunk", "trunk", "neck", "head"]);
        assert_eq!(
            number_repeats(&["rump", "neck", "neck", "head"]),
            ["rump", "neck_1", "neck_2", "head"]
        );
    }

    #[test]
    fn references_are_relative_to_the_rig_directory() {
        let base = std::env::temp_dir().join(format!("sinew-fit-rel-{}", std::process::id()));
        let (a, b) = (base.join("x/rigs"), base.join("y/data"));
        std::fs::create_dir_all(&a).unwrap();
        std::fs::create_dir_all(&b).unwrap();
        std::fs::write(b.join("h.gltf"), b"{}").unwrap();
        assert_eq!(
            relative_reference(&a, &b.join("h.gltf")).unwrap(),
            "../../y/data/h.gltf"
        );
        assert_eq!(relative_reference(&b, &b.join("h.gltf")).unwrap(), "h.gltf");
        assert!(matches!(
            relative_reference(&a, &b.join("none.gltf")),
            Err(Error::Read { .. })
        ));
        let _ = std::fs::remove_dir_all(&base);
    }

    #[test]
    fn the_frame_rate_follows_the_keys() {
        let clip = |times: Vec<f32>| Clip {
            name: "c".into(),
            channels: vec![crate::import::Channel {
                joint: 0,
                target: crate::import::ChannelTarget::Translation,
                interpolation: crate::import::Interpolation::Linear,
                values: vec![glam::Vec4::ZERO; times.len()],
                times,
            }],
            start: 0.0,
            end: 1.0,
        };
        assert_eq!(
            clip_fps(&clip((0..19).map(|k| k as f32 / 30.0).collect())),
            30.0
        );
        assert_eq!(clip_fps(&clip(vec![0.0, 0.125, 0.5])), 24.0);
        assert_eq!(clip_fps(&clip(vec![0.0, 0.02, 0.04])), 50.0);
        assert_eq!(clip_fps(&clip(vec![0.0, 0.013, 0.5])), 30.0);
    }

    #[test]
    fn rotation_angle_resolves_small_angles() {
        // 1e-4 rad: below what an f32 `acos` near 1 resolves (~3.5e-4), well above the f32
        // rounding of the quaternions' components (~1e-7).
        let a = glam::Quat::from_rotation_y(0.3);
        let b = a * glam::Quat::from_rotation_x(1e-4);
        assert!(
            (rotation_angle(a, b) - 1e-4).abs() < 1e-6,
            "{}",
            rotation_angle(a, b)
        );
        assert!(
            (rotation_angle(a, -b) - 1e-4).abs() < 1e-6,
            "q and -q are one rotation"
        );
    }
}
