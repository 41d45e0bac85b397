//! The muscles: seven per side (three across the front leg's shoulder and elbow, four across
//! the hind leg's hip, stifle and hock), each written as rest world points on named bones
//! ([`MuscleSpec`], left side) and turned into parametric attachments on those bones, so the
//! rig stays valid if a bone is resized.

use glam::Vec3;

use super::Side;
use crate::body::{Body, Muscle, MuscleRest};

/// One muscle written with rest world points (left side): the centre of its two origins on
/// `origin_bone`, the centre of its two insertions on `insertion_bone`, and the half-spread
/// of each pair (which sets the slices' X direction: the muscle is widest across it).
struct MuscleSpec {
    name: &'static str,
    origin_bone: &'static str,
    origin: Vec3,
    origin_spread: Vec3,
    insertion_bone: &'static str,
    insertion: Vec3,
    insertion_spread: Vec3,
    belly_width: f32,
    thickness_ratio: f32,
}

fn add_muscle(body: &mut Body, side: Side, spec: &MuscleSpec) {
    let rest = body.skeleton.rest_world();
    let find = |body: &Body, bone: &str| {
        let name = format!("{bone}{}", side.suffix());
        body.bone_index(&name)
            .or_else(|| body.bone_index(bone))
            .unwrap_or_else(|| panic!("creature anatomy: no bone {bone}"))
    };
    let attach = |body: &Body, bone: usize, world: Vec3| {
        let r = &body.rigids[bone];
        let local = rest[r.segment].inverse().transform_point3(world);
        body.attachment(bone, r.local_transform().inverse().transform_point3(local))
    };
    let (ob, ib) = (
        find(body, spec.origin_bone),
        find(body, spec.insertion_bone),
    );
    let o = side.place(spec.origin);
    let i = side.place(spec.insertion);
    let (os, is) = (
        side.place(spec.origin_spread),
        side.place(spec.insertion_spread),
    );
    let origins = [attach(body, ob, o - os), attach(body, ob, o + os)];
    let insertions = [attach(body, ib, i - is), attach(body, ib, i + is)];
    let mut m = Muscle::new(
        &format!("{}{}", spec.name, side.suffix()),
        origins,
        insertions,
        spec.belly_width,
    );
    m.thickness_ratio = spec.thickness_ratio;
    // The fusiform profile narrows to the attachment spread at the end slices. Past a muscle's
    // end, a skin vertex anchored to it follows the end section *extrapolated*, and a narrowing
    // end section shrinks to zero width a little way out, where the inverse tri-affine map
    // blows up (huge s, t). So the end slices take the radii of their neighbours: the end
    // sections are straight cylinders, fusiform in between.
    let world = |a: &crate::body::Attachment| rest[a.segment].transform_point3(a.local);
    let profile = MuscleRest::compute(
        &m,
        world(&m.origins[0]),
        world(&m.origins[1]),
        world(&m.insertions[0]),
        world(&m.insertions[1]),
    );
    let n = m.slices;
    m.scale = vec![[1.0, 1.0]; n];
    let first = profile.a0[1] / profile.a0[0];
    let last = profile.a0[n - 2] / profile.a0[n - 1];
    m.scale[0] = [first, first];
    m.scale[n - 1] = [last, last];
    body.muscles.push(m);
}

/// Adds the muscles, left side then right, each side's front leg then hind leg, in the
/// order of their specs.
pub(super) fn add_muscles(body: &mut Body) {
    let front = front_leg_muscles();
    let hind = hind_leg_muscles();
    for side in Side::BOTH {
        for spec in front.iter().chain(&hind) {
            add_muscle(body, side, spec);
        }
    }
}

/// A half-spread across the body (X): the muscle is widest sideways.
fn lateral(s: f32) -> Vec3 {
    Vec3::new(s, 0.0, 0.0)
}

/// A half-spread in the sagittal plane (Z): the muscle is widest front-to-back.
fn sagittal(s: f32) -> Vec3 {
    Vec3::new(0.0, 0.0, s)
}

/// The front leg's muscles (left side): across the shoulder and the elbow.
fn front_leg_muscles() -> [MuscleSpec; 3] {
    [
        // Front leg. Across the shoulder, in front of the joint.
        MuscleSpec {
            name: "supraspinatus",
            origin_bone: "scapula",
            origin: Vec3::new(0.11, 0.86, 0.35),
            origin_spread: lateral(0.012),
            insertion_bone: "humerus",
            insertion: Vec3::new(0.12, 0.76, 0.44),
            insertion_spread: lateral(0.012),
            belly_width: 0.065,
            thickness_ratio: 0.7,
        },
        // Across shoulder and elbow, down the front of the arm: flexes the elbow.
        MuscleSpec {
            name: "biceps",
            origin_bone: "scapula",
            origin: Vec3::new(0.12, 0.77, 0.43),
            origin_spread: lateral(0.01),
            insertion_bone: "radius",
            insertion: Vec3::new(0.12, 0.52, 0.345),
            insertion_spread: lateral(0.008),
            belly_width: 0.07,
            thickness_ratio: 0.6,
        },
        // Behind the arm, from the scapula to the olecranon: extends the elbow.
        MuscleSpec {
            name: "triceps",
            origin_bone: "scapula",
            origin: Vec3::new(0.11, 0.84, 0.27),
            origin_spread: sagittal(0.015),
            insertion_bone: "radius",
            insertion: Vec3::new(0.12, 0.57, 0.265),
            insertion_spread: sagittal(0.01),
            belly_width: 0.11,
            thickness_ratio: 0.6,
        },
    ]
}

/// The hind leg's muscles (left side): across the hip, the stifle and the hock.
fn hind_leg_muscles() -> [MuscleSpec; 4] {
    [
        // Hind leg. From the croup to the greater trochanter: extends the hip.
        MuscleSpec {
            name: "gluteus",
            origin_bone: "pelvis_bone",
            origin: Vec3::new(0.07, 0.89, -0.27),
            origin_spread: lateral(0.02),
            insertion_bone: "femur",
            insertion: Vec3::new(0.13, 0.85, -0.43),
            insertion_spread: lateral(0.012),
            belly_width: 0.07,
            thickness_ratio: 0.6,
        },
        // From the pelvis in front of the hip down the front of the thigh to the tibia: flexes
        // the hip, extends the stifle (the rectus femoris head of the quadriceps).
        MuscleSpec {
            name: "quadriceps",
            origin_bone: "pelvis_bone",
            origin: Vec3::new(0.08, 0.80, -0.33),
            origin_spread: lateral(0.015),
            insertion_bone: "tibia",
            insertion: Vec3::new(0.13, 0.52, -0.265),
            insertion_spread: lateral(0.01),
            belly_width: 0.11,
            thickness_ratio: 0.6,
        },
        // From the point of the buttock behind the thigh to the tibia: across hip and stifle.
        MuscleSpec {
            name: "hamstring",
            origin_bone: "pelvis_bone",
            origin: Vec3::new(0.06, 0.80, -0.53),
            origin_spread: lateral(0.015),
            insertion_bone: "tibia",
            insertion: Vec3::new(0.13, 0.49, -0.35),
            insertion_spread: lateral(0.01),
            belly_width: 0.10,
            thickness_ratio: 0.6,
        },
        // Behind the gaskin, from the femur to the point of the hock: across stifle and hock.
        MuscleSpec {
            name: "gastrocnemius",
            origin_bone: "femur",
            origin: Vec3::new(0.13, 0.57, -0.32),
            origin_spread: lateral(0.01),
            insertion_bone: "calcaneus",
            insertion: Vec3::new(0.12, 0.38, -0.47),
            insertion_spread: lateral(0.006),
            belly_width: 0.04,
            thickness_ratio: 0.55,
        },
    ]
}
