//! `sinew fit` on the rigged Quaternius horse (`../shared/data/horse/Horse.gltf`): the rig it
//! writes loads, its anatomy sits inside the skin, its skeleton and animation reproduce the
//! glTF's, and it anchors the whole skin. Also the errors a user can run into.
//!
//! Independent truths: "inside" is checked twice, by the winding number of `fit::surface` and
//! by ray parity written here (majority of three rays), on denser samples than the fitter used;
//! the skeleton and the animation are compared with `GltfAsset::skeleton` / `pose_at` FK, which
//! `tests/gltf_import.rs` checks against the glTF's own node transforms.

mod common;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use glam::{Affine3A, DVec3, Vec3};
use rayon::prelude::*;
use sinew::body::muscle::drawn_mesh;
use sinew::body::{Body, RigidShape};
use sinew::fit::{self, FitReport, SkinSurface};
use sinew::import::{self, GltfAsset};
use sinew::rig::{self, Rig};
use sinew::skin::Skin;
use sinew::Error;

fn horse_path() -> PathBuf {
    sinew::assets::path("horse/Horse.gltf")
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sinew-fit-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The horse fitted once with the Gallop, shared by the tests: (rig path, report).
fn gallop_fit() -> &'static (PathBuf, FitReport) {
    static FIT: OnceLock<(PathBuf, FitReport)> = OnceLock::new();
    FIT.get_or_init(|| {
        let out = temp_dir("gallop").join("rigs").join("horse.rig.json");
        let report = fit::fit_gltf(&horse_path(), Some("Gallop"), &out).expect("the horse fits");
        (out, report)
    })
}

fn loaded() -> Rig {
    rig::load_rig(&gallop_fit().0).expect("the fitted rig loads")
}

fn asset() -> GltfAsset {
    import::load_gltf(&horse_path()).expect("Horse.gltf loads")
}

/// Largest absolute difference of two affine maps (matrix entries and translation).
fn affine_diff(a: &Affine3A, b: &Affine3A) -> f32 {
    let m = (a.matrix3 - b.matrix3)
        .to_cols_array()
        .iter()
        .fold(0.0f32, |x, v| x.max(v.abs()));
    m.max((a.translation - b.translation).abs().max_element())
}

/// Ray parity written independently of `fit::surface`: crossings of three fixed, unrelated
/// rays with every triangle (f64), majority vote, so one ray grazing an edge cannot decide.
fn inside_by_parity(positions: &[Vec3], triangles: &[[u32; 3]], p: Vec3) -> bool {
    let dirs = [
        DVec3::new(0.5377, 0.8226, -0.1845).normalize(),
        DVec3::new(-0.3188, 0.1117, 0.9412).normalize(),
        DVec3::new(0.7715, -0.5239, 0.3611).normalize(),
    ];
    let o = p.as_dvec3();
    let votes = dirs
        .iter()
        .filter(|&&d| {
            let mut crossings = 0;
            for t in triangles {
                let [a, b, c] = t.map(|i| positions[i as usize].as_dvec3());
                let (e1, e2) = (b - a, c - a);
                let h = d.cross(e2);
                let det = e1.dot(h);
                if det.abs() < 1e-14 {
                    continue;
                }
                let s = o - a;
                let u = s.dot(h) / det;
                let q = s.cross(e1);
                let v = d.dot(q) / det;
                let t = e2.dot(q) / det;
                if u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t > 0.0 {
                    crossings += 1;
                }
            }
            crossings % 2 == 1
        })
        .count();
    votes >= 2
}

/// Every component's test points at rest: `n` points spread over each ellipsoid's surface
/// plus its six axis tips, and every vertex of every drawn muscle. (name, points)
fn component_points(body: &Body, n: usize) -> Vec<(String, Vec<Vec3>)> {
    let world = body.skeleton.rest_world();
    let golden = std::f32::consts::PI * (3.0 - 5f32.sqrt());
    let mut unit: Vec<Vec3> = (0..n)
        .map(|i| {
            let z = 1.0 - (2 * i + 1) as f32 / n as f32;
            let r = (1.0 - z * z).sqrt();
            let phi = golden * i as f32 + 0.5; // a lattice other than the fitter's
            Vec3::new(r * phi.cos(), r * phi.sin(), z)
        })
        .collect();
    unit.extend([Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z]);
    let mut out = Vec::new();
    for r in &body.rigids {
        let t = world[r.segment] * r.local_transform();
        out.push((
            r.name.clone(),
            unit.iter().map(|&u| t.transform_point3(u)).collect(),
        ));
    }
    let packed = sinew::model::PackedMuscles::new(body);
    let frames = sinew::anchor::rest_slice_frames(body, &packed);
    for (m, muscle) in body.muscles.iter().enumerate() {
        let (v, _) = drawn_mesh(packed.frames_of(m, &frames), muscle.ring);
        out.push((muscle.name.clone(), v));
    }
    out
}

/// The fitted rig, loaded once and shared by the tests that only read it.
fn gallop_rig() -> &'static Rig {
    static RIG: OnceLock<Rig> = OnceLock::new();
    RIG.get_or_init(loaded)
}

/// Horse.gltf, loaded once and shared by the tests that only read it.
fn horse_asset() -> &'static GltfAsset {
    static ASSET: OnceLock<GltfAsset> = OnceLock::new();
    ASSET.get_or_init(asset)
}

/// Segments are the glTF joints, and the component counts are the file's and a real anatomy's.
#[test]
fn the_fitted_rig_loads_with_the_gltf_joints() {
    sinew::require_assets!();
    let (_, report) = gallop_fit();
    print!("{}", report.summary());
    println!(
        "fit: {} segments, {} bones, {} stuffing, {} muscles in {:.3} s; skipped {}",
        report.segments,
        report.bones,
        report.stuffing,
        report.muscles,
        report.seconds,
        report.skipped.len()
    );
    let (rig, a) = (gallop_rig(), horse_asset());

    // Segments are the glTF joints, by name and parent, in the same order.
    assert_eq!(report.segments, a.joints.len());
    assert_eq!(rig.body.skeleton.len(), a.joints.len());
    for (s, j) in rig.body.skeleton.segments.iter().zip(&a.joints) {
        assert_eq!(s.name, j.name);
        assert_eq!(s.parent, j.parent);
    }
    // Counts match the file, and the anatomy is a real one: a bone on nearly every joint that
    // moves skin, stuffing along the spine, muscles on the four legs.
    assert_eq!(rig.body.bones().len(), report.bones);
    assert_eq!(rig.body.rigids.len() - rig.body.bone_count, report.stuffing);
    assert_eq!(rig.body.muscles.len(), report.muscles);
    assert!(report.bones >= 36, "{}", report.bones);
    assert!(report.stuffing >= 6, "{}", report.stuffing);
    assert!(report.muscles >= 24, "{}", report.muscles);
}

/// Every ear joint but the tip has a bone; the tip has one too or the report says why not.
#[test]
fn the_ears_keep_the_clips_motion() {
    sinew::require_assets!();
    let (_, report) = gallop_fit();
    let rig = gallop_rig();
    // The ears keep the clip's motion: a bone on every joint of each ear chain but the tip,
    // which is too thin for one inside the margin; the report says so, and its skin goes to
    // the bone before it (`bones_by_weights`).
    for side in ["L", "R"] {
        for k in 1..=3 {
            let bone = format!("Ear{k}.{side}_bone");
            assert!(rig.body.bone_index(&bone).is_some(), "no {bone}");
        }
        let tip = format!("\"Ear4.{side}\"");
        assert!(
            rig.body.bone_index(&format!("Ear4.{side}_bone")).is_some()
                || report
                    .skipped
                    .iter()
                    .any(|k| k.item.contains(&tip) && k.reason.contains("skin")),
            "{tip}: neither a bone nor a reason"
        );
    }
}

/// The IK feet continue the legs: reported, crossed by muscles, aimed at by the legs' bones.
#[test]
fn the_ik_feet_continue_the_legs() {
    sinew::require_assets!();
    let (_, report) = gallop_fit();
    let rig = gallop_rig();
    // The IK feet (parented to the armature, not to the leg) continue the legs: the report
    // says so, each leg's last bone aims at its IK joint, and muscles cross from it to the IK
    // foot and below.
    let mut continued = report.continued.clone();
    continued.sort();
    assert_eq!(
        continued,
        [
            ["BackLowerLeg.L", "IKBackLeg.L"],
            ["BackLowerLeg.R", "IKBackLeg.R"],
            ["FrontLowerLeg.L", "IKFrontLeg.L"],
            ["FrontLowerLeg.R", "IKFrontLeg.R"],
        ]
        .map(|p| p.map(String::from))
    );
    for (leg, ik, toe) in [
        ("BackLowerLeg", "IKBackLeg", "FFB"),
        ("FrontLowerLeg", "IKFrontLeg", "FF"),
    ] {
        for side in ["L", "R"] {
            assert_muscles_cross_to_the_ik_foot(rig, [leg, ik, toe], side);
            assert_the_leg_bone_aims_at_the_ik_joint(rig, leg, ik, side);
        }
    }
}

/// Muscles run from the leg's bone to the IK foot's, and from the IK foot's to the toe's.
fn assert_muscles_cross_to_the_ik_foot(rig: &Rig, [leg, ik, toe]: [&str; 3], side: &str) {
    for (from, to) in [(leg, ik), (ik, toe)] {
        for part in ["anterior", "posterior"] {
            let name = format!("{to}.{side}_{part}");
            let m = rig
                .body
                .muscles
                .iter()
                .find(|m| m.name == name)
                .unwrap_or_else(|| panic!("no muscle {name}"));
            let bone_name = |a: &sinew::body::Attachment| rig.body.rigids[a.bone].name.clone();
            assert_eq!(bone_name(&m.origins[0]), format!("{from}.{side}_bone"));
            assert_eq!(bone_name(&m.insertions[0]), format!("{to}.{side}_bone"));
        }
    }
}

/// The leg's bone lies along the line from its joint to the IK joint.
fn assert_the_leg_bone_aims_at_the_ik_joint(rig: &Rig, leg: &str, ik: &str, side: &str) {
    let rest_world = rig.body.skeleton.rest_world();
    let b = &rig.body.rigids[rig.body.bone_index(&format!("{leg}.{side}_bone")).unwrap()];
    let seg = rig
        .body
        .skeleton
        .index_of(&format!("{leg}.{side}"))
        .unwrap();
    let ik_seg = rig.body.skeleton.index_of(&format!("{ik}.{side}")).unwrap();
    let (head, ik_head): (Vec3, Vec3) = (
        rest_world[seg].translation.into(),
        rest_world[ik_seg].translation.into(),
    );
    let world = rest_world[seg] * b.local_transform();
    let long_axis: Vec3 = {
        let RigidShape::Ellipsoid(e) = &b.shape else {
            panic!("ellipsoid")
        };
        let k = if e.radii.x >= e.radii.y && e.radii.x >= e.radii.z {
            Vec3::X
        } else if e.radii.y >= e.radii.z {
            Vec3::Y
        } else {
            Vec3::Z
        };
        world.transform_vector3(k).normalize()
    };
    let toward = (ik_head - head).normalize();
    assert!(
        long_axis.dot(toward).abs() > 0.999,
        "{leg}.{side}: bone along {long_axis}, IK joint toward {toward}"
    );
}

/// Stuffing on the rump, barrel, chest, head and neck; the file's degrees give the bind back.
#[test]
fn the_stuffing_is_there_and_the_rest_rotations_round_trip() {
    sinew::require_assets!();
    let (_, report) = gallop_fit();
    let rig = gallop_rig();
    for role in ["rump", "barrel", "chest", "head"] {
        assert!(
            rig.body.rigids.iter().any(|r| r.name == role),
            "no {role} stuffing"
        );
    }
    assert!(rig.body.rigids.iter().any(|r| r.name.starts_with("neck")));
    // The XYZ degrees in the file give back the bind rotations.
    assert!(
        report.rest_rotation_round_trip_deg < 1e-3,
        "{}",
        report.rest_rotation_round_trip_deg
    );
}

/// Joints that move no skin are segments without components, and are listed.
#[test]
fn joints_that_move_no_skin_hold_nothing_and_are_reported() {
    sinew::require_assets!();
    let (_, report) = gallop_fit();
    let (rig, a) = (gallop_rig(), horse_asset());
    let unweighted = unweighted_joints(a);
    assert_eq!(
        unweighted,
        [
            "AnimalArmature",
            "Body",
            "PoleTargetBack.L",
            "PoleTarget.L",
            "PoleTargetBack.R",
            "PoleTarget.R"
        ]
    );
    for name in &unweighted {
        let s = rig.body.skeleton.index_of(name).unwrap();
        assert!(
            rig.body.rigids.iter().all(|r| r.segment != s),
            "{name} holds a component"
        );
        assert!(
            report.skipped.iter().any(|k| k.item.contains(name)),
            "{name} not reported"
        );
    }
}

/// The names of the glTF joints that no vertex has a positive weight on, in joint order.
fn unweighted_joints(a: &GltfAsset) -> Vec<&str> {
    let weighted: Vec<bool> = (0..a.joints.len())
        .map(|j| {
            a.skin_joints.iter().position(|&s| s == j).is_some_and(|k| {
                (0..a.positions.len()).any(|v| {
                    a.influences
                        .of(v)
                        .any(|(jj, w)| jj as usize == k && w > 0.0)
                })
            })
        })
        .collect();
    a.joints
        .iter()
        .zip(&weighted)
        .filter(|(_, w)| !**w)
        .map(|(j, _)| j.name.as_str())
        .collect()
}

/// The skin is the glTF's welded mesh, and the skin and clip are referenced relative to the rig.
#[test]
fn the_skin_is_the_gltf_mesh_referenced_relative_to_the_rig() {
    sinew::require_assets!();
    let (path, _) = gallop_fit();
    let (rig, a) = (gallop_rig(), horse_asset());
    // The skin is the glTF's welded mesh in its order, with its texture seams.
    assert_eq!(rig.skin_mesh.positions, a.positions);
    assert_eq!(rig.skin_mesh.triangles, a.triangles);
    assert!(
        a.source_texcoords.is_none() && rig.skin_mesh.texcoords.is_empty(),
        "the horse has no TEXCOORD_0"
    );
    // ...referenced relative to the rig file.
    let reference = rig.source.skin.gltf.as_deref().unwrap();
    assert!(Path::new(reference).is_relative(), "{reference}");
    assert_eq!(
        path.parent()
            .unwrap()
            .join(reference)
            .canonicalize()
            .unwrap(),
        horse_path().canonicalize().unwrap()
    );
    let anim = rig.source.animation.as_ref().unwrap();
    assert_eq!(
        (anim.gltf.as_deref(), anim.clip.as_deref()),
        (Some(reference), Some("Gallop"))
    );
}

/// Every component point is inside the skin by both tests, and clear of it by the margin.
#[test]
fn nothing_sticks_out() {
    sinew::require_assets!();
    let (_, report) = gallop_fit();
    let rig = gallop_rig();
    // Nothing sticks out: every point inside by the winding number, confirmed by ray parity,
    // and no nearer to the skin than the report says (the report's clearances are of coarser
    // samples, so a denser one may find a hair less).
    let skin = rig.skin();
    let surface = SkinSurface::new(&skin.positions, &skin.triangles);
    let points = component_points(&rig.body, 600);
    assert_eq!(points.len(), report.components.len());
    let mut tested = 0;
    for ((name, pts), c) in points.iter().zip(&report.components) {
        assert_eq!(name, &c.name);
        assert!(
            c.min_clearance >= report.margin,
            "{name}: {} < margin {}",
            c.min_clearance,
            report.margin
        );
        let outside = points_not_inside(&surface, &skin, pts, report.margin);
        assert!(outside.is_empty(), "{name}: {outside:?}");
        tested += pts.len();
    }
    println!("{tested} points inside the skin");
    assert_parity_finds_points_outside(&surface, &skin);
}

/// Describes each of `pts` outside by either test, or within 0.9 `margin` of the skin.
fn points_not_inside(surface: &SkinSurface, skin: &Skin, pts: &[Vec3], margin: f32) -> Vec<String> {
    // (Points in parallel: three rays over every triangle for every point add up.)
    pts.par_iter()
        .filter_map(|&p| {
            let d = surface.distance(p);
            if !surface.contains(p) {
                Some(format!("{p} is outside the skin"))
            } else if !inside_by_parity(&skin.positions, &skin.triangles, p) {
                Some(format!("{p} is outside by ray parity"))
            } else if d < 0.9 * margin {
                Some(format!("{p} is {d} from the skin"))
            } else {
                None
            }
        })
        .collect()
}

/// The ray-parity check is not vacuous: points outside are found outside.
fn assert_parity_finds_points_outside(surface: &SkinSurface, skin: &Skin) {
    let (lo, hi) = sinew::skin::bounding_box(&skin.positions).unwrap();
    for p in [
        hi + Vec3::splat(0.1),
        Vec3::new(0.0, 0.5, 0.0),
        Vec3::new(0.0, 4.5, 0.0),
        (lo + hi) * 0.5 - Vec3::Y * 2.0,
    ] {
        assert!(
            !surface.contains(p) && !inside_by_parity(&skin.positions, &skin.triangles, p),
            "{p}"
        );
    }
}

/// Fast: well under a few seconds in release (about 0.2 s when measured).
#[test]
fn the_fit_is_fast() {
    sinew::require_assets!();
    let (_, report) = gallop_fit();
    if !cfg!(debug_assertions) {
        assert!(report.seconds < 3.0, "fit took {} s", report.seconds);
    }
}

#[test]
fn the_rest_skeleton_is_the_gltf_bind_pose() {
    sinew::require_assets!();
    let rig = loaded();
    let want = asset().skeleton().rest_world();
    let got = rig.body.skeleton.rest_world();
    let worst = got
        .iter()
        .zip(&want)
        .map(|(g, w)| affine_diff(g, w))
        .fold(0.0f32, f32::max);
    println!("rest FK vs GltfAsset::skeleton: {worst:.2e}");
    assert!(worst <= 1e-5, "{worst}");
    // Nonzero rest rotations were carried (the comparison is not of identities).
    assert!(
        rig.body
            .skeleton
            .segments
            .iter()
            .filter(|s| s.rest_rotation.w.abs() < 0.99)
            .count()
            > 20
    );
}

#[test]
fn the_animation_plays_the_gallop() {
    sinew::require_assets!();
    let rig = loaded();
    let a = asset();
    let skeleton = a.skeleton();
    let extent = rig.skin().extent();
    let anim = &rig.animation;
    let duration = a.clip_duration("Gallop").unwrap();
    // The clip's keys are 1/30 s apart: so are the rig's frames, from 0 to the clip's end.
    assert_eq!(anim.fps, 30.0);
    assert_eq!(anim.frame_count(), 19);
    assert!((anim.keys.last().unwrap().time - duration).abs() < 1e-6);
    let n = rig.body.skeleton.len();
    let mut worst = 0.0f32;
    let mut moved = 0.0f32;
    for k in [0, 3, 7, 10, 14, 18] {
        let t = anim.frame_time(k);
        let (got, clamps) = rig.body.skeleton.forward_kinematics(&anim.sample(n, t));
        assert!(clamps.is_empty(), "frame {k}: {clamps:?}");
        let (want, _) = skeleton.forward_kinematics(&a.pose_at("Gallop", t).unwrap());
        for (g, w) in got.iter().zip(&want) {
            worst = worst.max(affine_diff(g, w));
        }
        let rest = skeleton.rest_world();
        moved = moved.max(
            want.iter()
                .zip(&rest)
                .map(|(w, r)| (w.translation - r.translation).length())
                .fold(0.0, f32::max),
        );
    }
    println!(
        "Gallop FK, rig vs pose_at: {:.2e} x extent (joints move up to {moved:.3})",
        worst / extent
    );
    assert!(worst <= 1e-4 * extent, "{worst}");
    assert!(
        moved > 0.2,
        "the clip hardly moves ({moved}): the comparison would be empty"
    );
}

#[test]
fn the_fitted_rig_anchors_the_whole_skin() {
    sinew::require_assets!();
    let rig = loaded();
    let skin = rig.skin();
    let vertices = skin.vertex_count();
    let extent = skin.extent();
    let t = std::time::Instant::now();
    let rig_skin = rig.skin();
    let rig_options = rig.build_options(&rig_skin);
    let (model, report) =
        sinew::anchor::build_model(rig.body.clone(), rig_skin, rig.params.clone(), rig_options)
            .unwrap();
    println!(
        "anchoring: {:?}, {} reanchored off muscles",
        t.elapsed(),
        report.reanchored.len()
    );
    // `skin.bones_by_weights`: a bone holds only skin that its joint (or a joint with no bone
    // of its own below it) moves. The skin under the tail, weighted to the rump and hips only,
    // is nearest to the tail's bones and must not go to them.
    assert_eq!(
        rig.source.skin.bones_by_weights,
        Some(fit::BONES_BY_WEIGHTS)
    );
    assert_eq!(
        model.skin.positions, skin.positions,
        "no reordering at this size"
    );
    assert!(
        skin.source_to_vertex
            .iter()
            .enumerate()
            .all(|(i, &v)| i == v as usize),
        "the glTF skin is already welded: asset vertex i is model vertex i"
    );
    let a = asset();
    let segments = &model.body.skeleton.segments;
    let has_bone: Vec<bool> = (0..segments.len())
        .map(|s| model.body.bones().iter().any(|b| b.segment == s))
        .collect();
    let bone_above = |mut s: usize| loop {
        if has_bone[s] {
            return Some(s);
        }
        s = segments[s].parent?;
    };
    let mut on_bones = 0;
    // Both the anchor and, where the vertex blends, its blend partner hold the vertex.
    let holders = model.anchors.iter().enumerate().chain(
        model
            .blend_anchors
            .iter()
            .enumerate()
            .filter(|&(v, _)| model.blend_weights[v] > 0.0),
    );
    for (v, anchor) in holders {
        let c = anchor.index() as usize;
        if anchor.is_muscle() || c >= model.body.bone_count {
            continue;
        }
        on_bones += 1;
        let bone_segment = model.body.rigids[c].segment;
        let moved_by: Vec<usize> = a
            .influences
            .of(v)
            .filter(|&(_, w)| w > 0.0)
            .filter_map(|(k, _)| {
                let name = &a.joints[a.skin_joints[k as usize]].name;
                model.body.skeleton.index_of(name).and_then(bone_above)
            })
            .collect();
        assert!(
            moved_by.contains(&bone_segment),
            "vertex {v} on {} whose joint does not move it ({moved_by:?})",
            model.body.rigids[c].name
        );
    }
    assert!(on_bones > 100, "{on_bones}");
    assert_eq!(report.vertices, vertices);
    assert_eq!(model.anchors.len(), vertices);
    assert_eq!(
        report.components.iter().map(|c| c.vertices).sum::<usize>(),
        vertices
    );
    assert!(report.failures.is_empty(), "{:?}", report.failures);
    let worst = report
        .components
        .iter()
        .map(|c| c.max_distance)
        .fold(0.0f32, f32::max);
    println!(
        "largest anchor distance {worst:.3} = {:.3} x extent",
        worst / extent
    );
    assert!(worst < 0.2 * extent, "{worst}");
    assert_eq!(report.far.count, 0);
    let muscles: Vec<_> = report
        .components
        .iter()
        .filter(|c| c.kind.as_str() == "muscle")
        .collect();
    let held: usize = muscles.iter().map(|c| c.vertices).sum();
    println!("muscles hold {held} of {vertices} vertices");
    assert!(held >= vertices / 20, "{held}");
    assert!(muscles.iter().filter(|c| c.vertices > 0).count() >= muscles.len() / 2);
}

#[test]
fn a_fit_without_a_clip_has_no_animation() {
    sinew::require_assets!();
    let out = temp_dir("noclip").join("horse.json");
    let report = fit::fit_gltf(&horse_path(), None, &out).unwrap();
    assert_eq!((report.clip.as_deref(), report.fps), (None, None));
    let rig = rig::load_rig(&out).unwrap();
    assert!(rig.source.animation.is_none());
    assert!(rig.animation.keys.is_empty());
    assert_eq!(
        rig.body.component_count(),
        report.bones + report.stuffing + report.muscles
    );
    let _ = std::fs::remove_dir_all(out.parent().unwrap());
}

#[test]
fn errors_name_the_file_and_the_clips() {
    sinew::require_assets!();
    // A missing glTF.
    let out = temp_dir("errors").join("horse.json");
    let e = fit::fit_gltf(Path::new("no/such/Horse.gltf"), Some("Gallop"), &out).unwrap_err();
    assert!(matches!(e, Error::Read { .. }), "{e:?}");
    assert!(e.to_string().contains("no/such/Horse.gltf"), "{e}");
    assert_eq!(e.exit_code(), 2, "a missing input is bad input (SPEC §7)");
    // A clip that does not exist: bad input, and the message lists the ones there are.
    let e = fit::fit_gltf(&horse_path(), Some("Canter"), &out).unwrap_err();
    assert!(matches!(e, Error::Input { .. }), "{e:?}");
    let msg = e.to_string();
    for want in ["Canter", "Gallop", "Walk", "Idle", "Attack_Kick"] {
        assert!(msg.contains(want), "{msg}");
    }
    assert_eq!(e.exit_code(), 2);
    assert!(!out.exists(), "no rig is written on error");

    // The rig loader's glTF branch: a missing skin file and a missing clip name the item.
    let (rig_path, _) = gallop_fit();
    let mut file = rig::load_rig(rig_path).unwrap().source;
    file.animation.as_mut().unwrap().clip = Some("Trot".into());
    let e = rig::build_rig(file.clone(), rig_path)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("animation.clip") && e.contains("Trot") && e.contains("Gallop"),
        "{e}"
    );
    file.animation.as_mut().unwrap().clip = Some("Gallop".into());
    file.animation.as_mut().unwrap().fps = 1e9;
    let e = rig::build_rig(file.clone(), rig_path)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("animation.fps") && e.contains("0.6 s") && e.contains("at most 100000"),
        "{e}"
    );
    file.animation.as_mut().unwrap().fps = 30.0;
    file.animation.as_mut().unwrap().clip = None;
    let e = rig::build_rig(file.clone(), rig_path)
        .unwrap_err()
        .to_string();
    assert!(e.contains("animation.clip") && e.contains("Gallop"), "{e}");
    file.skin.gltf = Some("missing.gltf".into());
    let e = rig::build_rig(file, rig_path).unwrap_err().to_string();
    assert!(e.contains("skin.gltf") && e.contains("missing.gltf"), "{e}");
}

#[test]
fn a_textured_gltf_skin_keeps_its_seams() {
    sinew::require_assets!();
    // The horse with a TEXCOORD_0 on every primitive (the x, y of its normals, read through a
    // strided view), so that welded vertices on hard edges carry several coordinates.
    let j = common::horse_with_normal_texcoords(
        serde_json::from_slice(&std::fs::read(horse_path()).unwrap()).unwrap(),
    );
    let dir = temp_dir("uv");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("uv.gltf"), serde_json::to_vec(&j).unwrap()).unwrap();
    let rig_text = r#"{ "format": "sinew-rig", "version": 1, "skin": { "gltf": "uv.gltf" },
        "segments": [ { "name": "root" } ],
        "bones": [ { "name": "b", "segment": "root", "ellipsoid": { "center": [0, 2.5, 0], "radii": [0.3, 0.3, 1] } } ] }"#;
    std::fs::write(dir.join("rig.json"), rig_text).unwrap();
    let rig = rig::load_rig(&dir.join("rig.json")).unwrap();
    let a = import::load_gltf(&dir.join("uv.gltf")).unwrap();
    let uv = a.source_texcoords.as_ref().unwrap();
    let mesh = &rig.skin_mesh;
    assert_eq!(mesh.positions, a.positions);
    assert_eq!(mesh.triangles.len(), a.source_triangles.len());
    // Every corner: the welded vertex of its source vertex, with that source vertex's own
    // texture coordinates (not its welded vertex's first occurrence's).
    let mut seam_corners = 0;
    for (t, src) in a.source_triangles.iter().enumerate() {
        for (c, &s) in src.iter().enumerate() {
            let s = s as usize;
            assert_eq!(mesh.triangles[t][c], a.source_to_vertex[s]);
            assert_eq!(mesh.texcoords[mesh.texcoord_indices[t][c] as usize], uv[s]);
            if a.texcoords.as_ref().unwrap()[a.source_to_vertex[s] as usize] != uv[s] {
                seam_corners += 1;
            }
        }
    }
    assert!(seam_corners > 0, "the test skin has no seams");
    let _ = std::fs::remove_dir_all(&dir);
}
