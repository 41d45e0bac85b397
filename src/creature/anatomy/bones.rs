//! The bones: ellipsoids laid [`along`] the segments, from a joint toward the next, one per
//! segment plus the scapulae and the points of the hocks. The midline's bones are given as they
//! are; each leg's are given for the left side and mirrored ([`place_ellipsoid`]) to the right.

use glam::{Mat3, Quat, Vec3};

use super::landmarks as lm;
use super::skeleton::Builder;
use super::{front_leg_segments, hind_leg_segments, Side};
use crate::body::Ellipsoid;

/// An ellipsoid laid along the segment `a -> b` (world rest positions), covering the fraction
/// `t0..t1` of it (below 0 or above 1 reaches past the joints), with cross radii `lateral`
/// (world X) and `across` (in the sagittal plane).
pub fn along(a: Vec3, b: Vec3, t0: f32, t1: f32, lateral: f32, across: f32) -> Ellipsoid {
    let p = a + (b - a) * t0;
    let q = a + (b - a) * t1;
    Ellipsoid {
        center: (p + q) * 0.5,
        rotation: along_rotation(b - a),
        radii: Vec3::new(lateral, across, (q - p).length() * 0.5),
    }
}

/// The rotation whose Z axis is `d`, whose X axis is world X made perpendicular to `d`, and
/// Y = Z × X: for a leg bone pointing down, Y points forward; for a spine bone, up.
pub fn along_rotation(d: Vec3) -> Quat {
    let z = d.normalize();
    let x = (Vec3::X - z * z.dot(Vec3::X)).normalize();
    let y = z.cross(x);
    Quat::from_mat3(&Mat3::from_cols(x, y, z)).normalize()
}

/// Mirrors an ellipsoid given for the left side.
pub(super) fn place_ellipsoid(side: Side, e: Ellipsoid) -> Ellipsoid {
    match side {
        Side::Left => e,
        Side::Right => {
            // Mirroring X -> -X maps the ellipsoid {c + R S u : |u| = 1} to {F c + F R S u}.
            // With F = diag(-1, 1, 1), F R S u = (F R F) S (F u), and F u runs over the unit
            // sphere too: the mirror image is the ellipsoid with rotation F R F (still a proper
            // rotation, det +1) and the same radii.
            let m = Mat3::from_quat(e.rotation);
            let f = Mat3::from_diagonal(Vec3::new(-1.0, 1.0, 1.0));
            let mirrored = f * m * f;
            Ellipsoid {
                center: side.place(e.center),
                rotation: Quat::from_mat3(&mirrored).normalize(),
                radii: e.radii,
            }
        }
    }
}

/// A bone laid `along` a segment: (name, segment, along from, to, fraction t0..t1, lateral and
/// across radii).
type AlongBone<'a> = (&'a str, &'a str, Vec3, Vec3, f32, f32, f32, f32);

/// Adds bones given in world rest coordinates, as they are (the midline's bones).
fn add_bones(b: &mut Builder, bones: &[AlongBone]) {
    for &(name, segment, from, to, t0, t1, lateral, across) in bones {
        b.bone(name, segment, along(from, to, t0, t1, lateral, across));
    }
}

/// Adds bones given for the left side, mirrored to `side` and named with its suffix.
fn add_sided_bones(b: &mut Builder, side: Side, bones: &[AlongBone]) {
    let s = side.suffix();
    for &(name, segment, from, to, t0, t1, lateral, across) in bones {
        let e = place_ellipsoid(side, along(from, to, t0, t1, lateral, across));
        b.bone(&format!("{name}{s}"), segment, e);
    }
}

/// Adds the bones along the pelvis, spine, neck and head: the trunk's stiff core, which the
/// stuffing and the leg muscles hang from.
pub(super) fn add_spine_bones(b: &mut Builder) {
    let ilium = Vec3::new(0.0, 0.90, -0.28);
    let ischium = Vec3::new(0.0, 0.80, -0.53);
    let bones: [AlongBone; 7] = [
        (
            "pelvis_bone",
            "pelvis",
            ilium,
            ischium,
            0.0,
            1.0,
            0.10,
            0.07,
        ),
        (
            "lumbar",
            "spine_1",
            lm::SPINE_1,
            lm::SPINE_2,
            0.05,
            0.95,
            0.035,
            0.035,
        ),
        (
            "thoracic",
            "spine_2",
            lm::SPINE_2,
            lm::CHEST,
            0.05,
            0.95,
            0.035,
            0.035,
        ),
        (
            "withers",
            "chest",
            lm::CHEST,
            lm::NECK_1,
            0.05,
            0.95,
            0.03,
            0.045,
        ),
        (
            "cervical_1",
            "neck_1",
            lm::NECK_1,
            lm::NECK_2,
            0.05,
            0.95,
            0.035,
            0.035,
        ),
        (
            "cervical_2",
            "neck_2",
            lm::NECK_2,
            lm::HEAD,
            0.05,
            0.95,
            0.03,
            0.03,
        ),
        (
            "skull",
            "head",
            lm::HEAD,
            lm::MUZZLE,
            0.0,
            0.92,
            0.045,
            0.05,
        ),
    ];
    add_bones(b, &bones);
}

/// Adds the three tail bones, one per tail segment, narrowing toward the tip.
pub(super) fn add_tail_bones(b: &mut Builder) {
    let bones: [AlongBone; 3] = [
        (
            "tail_bone_1",
            "tail_1",
            lm::TAIL_1,
            lm::TAIL_2,
            0.05,
            0.95,
            0.025,
            0.025,
        ),
        (
            "tail_bone_2",
            "tail_2",
            lm::TAIL_2,
            lm::TAIL_3,
            0.05,
            0.95,
            0.02,
            0.02,
        ),
        (
            "tail_bone_3",
            "tail_3",
            lm::TAIL_3,
            lm::TAIL_END,
            0.05,
            0.95,
            0.016,
            0.016,
        ),
    ];
    add_bones(b, &bones);
}

/// Adds each leg's bones, left side then right, front leg then hind, mirrored from the left.
pub(super) fn add_leg_bones(b: &mut Builder) {
    for side in Side::BOTH {
        add_front_leg_bones(b, side);
        add_hind_leg_bones(b, side);
    }
}

/// Adds one front leg's bones, scapula to pastern: the scapula rides on the chest, the rest one
/// per leg segment.
fn add_front_leg_bones(b: &mut Builder, side: Side) {
    let f = front_leg_segments(side);
    let scapula_top = Vec3::new(0.09, 0.94, 0.25);
    let bones: [AlongBone; 5] = [
        (
            "scapula",
            "chest",
            scapula_top,
            lm::SHOULDER,
            0.0,
            0.9,
            0.015,
            0.05,
        ),
        (
            "humerus",
            &f[0],
            lm::SHOULDER,
            lm::ELBOW,
            -0.05,
            0.92,
            0.03,
            0.03,
        ),
        // Reaches above the elbow: the olecranon, where the triceps inserts.
        (
            "radius",
            &f[1],
            lm::ELBOW,
            lm::KNEE,
            -0.12,
            0.94,
            0.025,
            0.032,
        ),
        (
            "front_cannon",
            &f[2],
            lm::KNEE,
            lm::FRONT_FETLOCK,
            0.06,
            0.94,
            0.018,
            0.018,
        ),
        (
            "front_pastern",
            &f[3],
            lm::FRONT_FETLOCK,
            lm::FRONT_HOOF,
            0.08,
            0.8,
            0.02,
            0.02,
        ),
    ];
    add_sided_bones(b, side, &bones);
}

/// Adds one hind leg's bones, femur to pastern, plus the point of the hock (calcaneus), where
/// the gastrocnemius inserts.
fn add_hind_leg_bones(b: &mut Builder, side: Side) {
    let h = hind_leg_segments(side);
    // The point of the hock (calcaneus) rides on the hind cannon's segment.
    let calcaneus = (
        lm::HOCK + Vec3::new(0.0, -0.01, -0.02),
        lm::HOCK + Vec3::new(0.0, 0.07, -0.06),
    );
    let bones: [AlongBone; 5] = [
        // Reaches above the hip: the greater trochanter, where the gluteus inserts.
        (
            "femur",
            &h[0],
            lm::HIP,
            lm::STIFLE,
            -0.2,
            0.92,
            0.035,
            0.035,
        ),
        (
            "tibia",
            &h[1],
            lm::STIFLE,
            lm::HOCK,
            0.05,
            0.94,
            0.028,
            0.028,
        ),
        (
            "calcaneus",
            &h[2],
            calcaneus.0,
            calcaneus.1,
            0.0,
            1.0,
            0.015,
            0.018,
        ),
        (
            "hind_cannon",
            &h[2],
            lm::HOCK,
            lm::HIND_FETLOCK,
            0.06,
            0.94,
            0.018,
            0.018,
        ),
        (
            "hind_pastern",
            &h[3],
            lm::HIND_FETLOCK,
            lm::HIND_HOOF,
            0.08,
            0.8,
            0.02,
            0.02,
        ),
    ];
    add_sided_bones(b, side, &bones);
}
