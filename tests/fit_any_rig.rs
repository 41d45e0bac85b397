//! `sinew fit` on rigs from other authors than the horse's (SPEC-free: what a user brings): the
//! wolf, the fox (joints stacked at one point, a coarse mesh) and the human (a biped, T-posed
//! arms, a hip joint with no bone of its own). Each fit has bones, stuffing and muscles across
//! the joints that bend far, says why it left out any joint that moves skin, and does not
//! depend on the armature's scale. The models are read from `../shared/data`.

use std::path::PathBuf;

use glam::{Affine3A, Vec3, Vec4};
use sinew::fit::fit_asset;
use sinew::import::{self, ChannelTarget, GltfAsset};

fn data(rel: &str) -> PathBuf {
    sinew::assets::path(rel)
}

const MODELS: [&str; 4] = [
    "horse/Horse.gltf",
    "wolf/Wolf.gltf",
    "fox/Fox.glb",
    "human/BaseCharacter.gltf",
];

#[test]
fn every_model_gets_bones_stuffing_and_muscles() {
    sinew::require_assets!();
    for m in MODELS {
        let asset = import::load_gltf(&data(m)).unwrap();
        let (rig, report) = fit_asset(&asset).unwrap_or_else(|e| panic!("{m}: {e}"));
        eprintln!(
            "{m}: {} bones, {} stuffing, {} muscles",
            report.bones, report.stuffing, report.muscles
        );
        assert!(report.bones >= 15, "{m}: {} bones", report.bones);
        assert!(report.stuffing >= 4, "{m}: {} stuffing", report.stuffing);
        assert!(report.muscles >= 24, "{m}: {} muscles", report.muscles);
        // Nothing that moves skin is dropped silently: every weighted joint has a bone or is
        // named in the report's skipped list, with a reason.
        let skeleton = asset.skeleton();
        let mut weight = vec![0.0f32; skeleton.len()];
        for v in 0..asset.positions.len() {
            for (k, w) in asset.influences.of(v) {
                weight[asset.skin_joints[k as usize]] += w;
            }
        }
        for (j, seg) in skeleton.segments.iter().enumerate() {
            if weight[j] <= 0.0 {
                continue;
            }
            let has_bone = rig.bones.iter().any(|b| b.segment == seg.name);
            let quoted = format!("\"{}\"", seg.name);
            let said = report
                .skipped
                .iter()
                .any(|s| s.item.contains(&quoted) && !s.reason.is_empty());
            assert!(
                has_bone || said,
                "{m}: joint {quoted} moves skin, has no bone and no reason"
            );
        }
    }
}

/// Muscles are named for the joint they cross; the joints that bend far must have them.
#[test]
fn muscles_cross_the_joints_that_bend_far() {
    sinew::require_assets!();
    let cases: [(&str, &[&str]); 3] = [
        (
            "human/BaseCharacter.gltf",
            // hips, knees, ankles (IK feet), shoulders, elbows, wrists
            &[
                "UpperLeg.L",
                "LowerLeg.L",
                "Foot.L",
                "UpperLeg.R",
                "LowerLeg.R",
                "Foot.R",
                "UpperArm.L",
                "LowerArm.L",
                "Fist.L",
                "UpperArm.R",
                "LowerArm.R",
                "Fist.R",
            ],
        ),
        (
            "fox/Fox.glb",
            &[
                "b_LeftLeg01_015",
                "b_LeftLeg02_016",
                "b_LeftFoot01_017",
                "b_RightLeg01_019",
                "b_RightLeg02_020",
                "b_RightFoot01_021",
                "b_LeftUpperArm_09",
                "b_LeftForeArm_010",
                "b_LeftHand_011",
                "b_RightUpperArm_06",
                "b_RightForeArm_07",
                "b_RightHand_08",
            ],
        ),
        (
            "wolf/Wolf.gltf",
            &[
                "BackUpperLeg.L",
                "BackLowerLeg.L",
                "FrontUpperLeg.L",
                "FrontLowerLeg.L",
                "BackUpperLeg.R",
                "BackLowerLeg.R",
                "FrontUpperLeg.R",
                "FrontLowerLeg.R",
            ],
        ),
    ];
    for (m, joints) in cases {
        let asset = import::load_gltf(&data(m)).unwrap();
        let (rig, _) = fit_asset(&asset).unwrap();
        for j in joints {
            for side in ["anterior", "posterior"] {
                let name = format!("{j}_{side}");
                assert!(
                    rig.muscles.iter().any(|mu| mu.name == name),
                    "{m}: no muscle {name}; muscles: {:?}",
                    rig.muscles.iter().map(|mu| &mu.name).collect::<Vec<_>>()
                );
            }
        }
    }
}

/// The fox with its hierarchy scaled as an FBX export scales it: node "root" by `s`, every
/// joint below it with its translations (rest and animated) in the scaled units (1/s), and the
/// inverse bind matrices to match. World positions, the skin and its LBS are unchanged.
fn scaled(asset: &GltfAsset, node: usize, s: f32) -> GltfAsset {
    let mut a = asset.clone();
    let below = |mut j: usize| loop {
        match a.joints[j].parent {
            Some(p) if p == node => return true,
            Some(p) => j = p,
            None => return false,
        }
    };
    let under: Vec<bool> = (0..a.joints.len()).map(below).collect();
    a.joints[node].rest.scale *= s;
    for (j, u) in under.iter().enumerate() {
        if *u {
            a.joints[j].rest.translation /= s;
        }
    }
    for (k, &j) in a.skin_joints.iter().enumerate() {
        if under[j] || j == node {
            a.inverse_bind[k] = Affine3A::from_scale(Vec3::splat(1.0 / s)) * a.inverse_bind[k];
        }
    }
    for clip in &mut a.clips {
        for c in &mut clip.channels {
            match c.target {
                ChannelTarget::Translation if under[c.joint] => {
                    for v in &mut c.values {
                        *v = Vec4::new(v.x / s, v.y / s, v.z / s, v.w);
                    }
                }
                ChannelTarget::Scale if c.joint == node => {
                    for v in &mut c.values {
                        *v = Vec4::new(v.x * s, v.y * s, v.z * s, v.w);
                    }
                }
                _ => {}
            }
        }
    }
    a
}

#[test]
fn the_armature_scale_is_baked_into_the_rest_pose() {
    sinew::require_assets!();
    let fox = import::load_gltf(&data("fox/Fox.glb")).unwrap();
    let root = fox.joints.iter().position(|j| j.name == "root").unwrap();
    let extent = fox.skin().extent();
    for s in [0.01f32, 0.0254] {
        let small = scaled(&fox, root, s);
        // The scaled file skins to the same place (LBS, an independent path).
        let t = 0.4;
        let (a, b) = (
            import::lbs::skin_clip(&fox, "Run", t).unwrap(),
            import::lbs::skin_clip(&small, "Run", t).unwrap(),
        );
        let lbs_gap = a
            .iter()
            .zip(&b)
            .map(|(p, q)| (*p - *q).length())
            .fold(0.0, f32::max);
        assert!(
            lbs_gap < 1e-4 * extent,
            "scale {s}: LBS differs by {lbs_gap}"
        );

        // The skeleton at rest and in the clip puts every joint where the unscaled one does.
        let (k0, k1) = (fox.skeleton(), small.skeleton());
        let (p0, _) = k0.forward_kinematics(&fox.pose_at("Run", t).unwrap());
        let (p1, _) = k1.forward_kinematics(&small.pose_at("Run", t).unwrap());
        for (i, (x, y)) in p0.iter().zip(&p1).enumerate() {
            let d = (Vec3::from(x.translation) - Vec3::from(y.translation)).length();
            assert!(d < 1e-4 * extent, "scale {s}: joint {i} is {d} off");
        }

        // And the fit builds the same anatomy.
        let (r0, f0) = fit_asset(&fox).unwrap();
        let (r1, f1) = fit_asset(&small).unwrap();
        assert_eq!(
            (f0.bones, f0.stuffing, f0.muscles),
            (f1.bones, f1.stuffing, f1.muscles),
            "scale {s}"
        );
        for (b0, b1) in r0.bones.iter().zip(&r1.bones) {
            let (e0, e1) = (
                b0.ellipsoid.as_ref().unwrap(),
                b1.ellipsoid.as_ref().unwrap(),
            );
            let d = (Vec3::from(e0.center) - Vec3::from(e1.center)).length();
            let dr = (Vec3::from(e0.radii) - Vec3::from(e1.radii))
                .abs()
                .max_element();
            assert!(
                d < 1e-3 * extent && dr < 1e-3 * extent,
                "{}: {d} {dr}",
                b0.name
            );
        }
    }
}
