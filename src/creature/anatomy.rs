//! The creature's anatomy: a pony-sized quadruped, about 1 unit tall at the withers, standing on
//! the ground plane `y = 0`, facing +Z, left side toward +X.
//!
//! Everything is laid out from a handful of *landmarks*, the rest-pose world positions of the
//! joints. Every segment's rest rotation is the identity, so at rest each segment frame is the
//! world frame moved to its joint, and joint angles keep one meaning across the body:
//! X bends in the sagittal plane (positive swings a leg's far end backward, tips the neck and
//! head down), Y turns about the vertical (yaw, sideways sway), Z rolls / abducts.
//!
//! Bones are ellipsoids laid *along* a segment, from its joint toward the next one, with local
//! axes X = lateral, Y = across the bone in the sagittal plane, Z = along the bone (`at.z = -1`
//! the near end, `+1` the far end). Muscles are written as rest world points on named bones and
//! turned into parametric attachments (SPEC §2.3), so the rig stays valid if a bone is resized.
//!
//! This file holds the landmarks, the sides and the names other modules use, and [`body`], which
//! assembles the rest: `skeleton` (segments, joint limits, and the builder that turns world
//! rest coordinates into segment frames), `bones`, `stuffing` and `muscles`.

mod bones;
mod muscles;
mod skeleton;
mod stuffing;

use glam::Vec3;

use crate::body::Body;

pub use bones::{along, along_rotation};

/// Rest-pose world positions of the joints (and of the ends of the chains), left side for
/// the legs. Shared with the skin, which is modelled around the same skeleton.
pub mod landmarks {
    use glam::Vec3;

    /// Pelvis: the root segment's joint.
    pub const PELVIS: Vec3 = Vec3::new(0.0, 0.84, -0.36);
    /// Joint of `spine_1` (lumbar), on the pelvis.
    pub const SPINE_1: Vec3 = Vec3::new(0.0, 0.87, -0.14);
    /// Joint of `spine_2` (thoracic), on `spine_1`.
    pub const SPINE_2: Vec3 = Vec3::new(0.0, 0.89, 0.06);
    /// Joint of the chest (withers), on `spine_2`.
    pub const CHEST: Vec3 = Vec3::new(0.0, 0.91, 0.24);
    /// Joint of `neck_1`, on the chest.
    pub const NECK_1: Vec3 = Vec3::new(0.0, 0.95, 0.40);
    /// Joint of `neck_2`, on `neck_1`.
    pub const NECK_2: Vec3 = Vec3::new(0.0, 1.08, 0.54);
    /// Joint of the head (poll), on `neck_2`.
    pub const HEAD: Vec3 = Vec3::new(0.0, 1.21, 0.67);
    /// Tip of the skull (no joint).
    pub const MUZZLE: Vec3 = Vec3::new(0.0, 1.02, 0.88);
    /// Joint of `tail_1`, the dock, on the pelvis.
    pub const TAIL_1: Vec3 = Vec3::new(0.0, 0.86, -0.56);
    /// Joint of `tail_2`, on `tail_1`.
    pub const TAIL_2: Vec3 = Vec3::new(0.0, 0.77, -0.65);
    /// Joint of `tail_3`, on `tail_2`.
    pub const TAIL_3: Vec3 = Vec3::new(0.0, 0.65, -0.70);
    /// Tip of the tail bones (no joint).
    pub const TAIL_END: Vec3 = Vec3::new(0.0, 0.53, -0.72);

    // Front leg, left side (mirror X for the right).
    /// Shoulder joint, on the chest.
    pub const SHOULDER: Vec3 = Vec3::new(0.12, 0.74, 0.40);
    /// Elbow joint.
    pub const ELBOW: Vec3 = Vec3::new(0.12, 0.55, 0.31);
    /// Knee (carpus) joint.
    pub const KNEE: Vec3 = Vec3::new(0.12, 0.30, 0.33);
    /// Front fetlock joint.
    pub const FRONT_FETLOCK: Vec3 = Vec3::new(0.12, 0.10, 0.34);
    /// Where the front hoof meets the ground (no joint).
    pub const FRONT_HOOF: Vec3 = Vec3::new(0.12, 0.0, 0.37);

    // Hind leg, left side.
    /// Hip joint, on the pelvis.
    pub const HIP: Vec3 = Vec3::new(0.11, 0.79, -0.42);
    /// Stifle joint.
    pub const STIFLE: Vec3 = Vec3::new(0.13, 0.55, -0.30);
    /// Hock joint.
    pub const HOCK: Vec3 = Vec3::new(0.12, 0.32, -0.44);
    /// Hind fetlock joint.
    pub const HIND_FETLOCK: Vec3 = Vec3::new(0.12, 0.10, -0.42);
    /// Where the hind hoof meets the ground (no joint).
    pub const HIND_HOOF: Vec3 = Vec3::new(0.12, 0.0, -0.39);
}

/// Left (+X) or right (-X).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// The +X side.
    Left,
    /// The -X side.
    Right,
}

impl Side {
    /// Both sides, left first: the order segments, bones and muscles are built in.
    pub const BOTH: [Side; 2] = [Side::Left, Side::Right];

    /// Name suffix: `_l` or `_r`.
    pub fn suffix(self) -> &'static str {
        match self {
            Side::Left => "_l",
            Side::Right => "_r",
        }
    }

    /// A left-side point moved to this side.
    pub fn place(self, p: Vec3) -> Vec3 {
        match self {
            Side::Left => p,
            Side::Right => Vec3::new(-p.x, p.y, p.z),
        }
    }

    /// Mirrors joint limits given for the left side: the Y (yaw) and Z (roll) rotations change
    /// sign under the mirror X -> -X, the X rotation (sagittal bending) does not.
    fn limits(self, min: [f32; 3], max: [f32; 3]) -> ([f32; 3], [f32; 3]) {
        match self {
            Side::Left => (min, max),
            Side::Right => ([min[0], -max[1], -max[2]], [max[0], -min[1], -min[2]]),
        }
    }
}

/// Names of the segments of one leg, from the body outward, each named after the joint it
/// turns about: `[shoulder|hip, elbow|stifle, knee|hock, fetlock]`.
pub fn front_leg_segments(side: Side) -> [String; 4] {
    ["shoulder", "elbow", "knee", "front_fetlock"].map(|j| format!("{j}{}", side.suffix()))
}

/// See `front_leg_segments`.
pub fn hind_leg_segments(side: Side) -> [String; 4] {
    ["hip", "stifle", "hock", "hind_fetlock"].map(|j| format!("{j}{}", side.suffix()))
}

/// The tail's segments, from the pelvis outward.
pub const TAIL_SEGMENTS: [&str; 3] = ["tail_1", "tail_2", "tail_3"];

/// The whole body: 26 segments (pelvis as root; two spine segments and the chest; two neck
/// segments and the head; three tail segments; four per leg), ellipsoid bones along each of
/// them (plus scapulae and the points of the hocks), stuffing in the barrel, chest, neck and
/// haunches, and muscles: three per front leg, four per hind leg.
pub fn body() -> Body {
    let mut b = skeleton::Builder::new();
    // Segments, parents first.
    skeleton::add_trunk_segments(&mut b);
    skeleton::add_leg_segments(&mut b);
    // Bones, then stuffing: `Body::rigids` holds the bones first.
    bones::add_spine_bones(&mut b);
    bones::add_tail_bones(&mut b);
    bones::add_leg_bones(&mut b);
    stuffing::add_stuffing(&mut b);
    let mut body = b.into_body();
    // Muscles last: they attach to the bones, so need them in place.
    muscles::add_muscles(&mut body);
    body
}
