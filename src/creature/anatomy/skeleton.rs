//! The skeleton: the 26 segments with their joints at the landmarks and their joint limits,
//! and the [`Builder`] that collects segments and ellipsoids given in world rest coordinates and
//! moves each ellipsoid into its segment's frame (every rest rotation is the identity, so that
//! is a translation by the segment's joint).

use glam::{Quat, Vec3};

use super::landmarks as lm;
use super::{front_leg_segments, hind_leg_segments, Side, TAIL_SEGMENTS};
use crate::body::{Body, Ellipsoid, Rigid, RigidShape, Segment, Skeleton, TissueKind};
use crate::math::radians;

/// Collects segments and ellipsoids in world rest coordinates and converts them into each
/// segment's frame.
pub(super) struct Builder {
    skeleton: Skeleton,
    /// World rest position of every segment's joint (its frame origin at rest).
    joint: Vec<Vec3>,
    bones: Vec<Rigid>,
    stuffing: Vec<Rigid>,
}

impl Builder {
    /// An empty builder, with no segments yet.
    pub(super) fn new() -> Self {
        Builder {
            skeleton: Skeleton::default(),
            joint: Vec::new(),
            bones: Vec::new(),
            stuffing: Vec::new(),
        }
    }

    /// The finished `Body`: bones first, then stuffing, and no muscles yet (they attach to the
    /// bones, so come after).
    pub(super) fn into_body(self) -> Body {
        let bone_count = self.bones.len();
        let mut rigids = self.bones;
        rigids.extend(self.stuffing);
        Body {
            skeleton: self.skeleton,
            rigids,
            bone_count,
            muscles: Vec::new(),
        }
    }

    fn segment(
        &mut self,
        name: &str,
        parent: Option<&str>,
        joint: Vec3,
        min_deg: [f32; 3],
        max_deg: [f32; 3],
    ) -> usize {
        let parent = parent.map(|p| self.index(p));
        let rest_translation = match parent {
            Some(p) => joint - self.joint[p],
            None => joint,
        };
        self.skeleton.segments.push(Segment {
            name: name.to_string(),
            parent,
            rest_translation,
            rest_rotation: Quat::IDENTITY,
            limits_min: radians(min_deg),
            limits_max: radians(max_deg),
        });
        self.joint.push(joint);
        self.skeleton.len() - 1
    }

    fn sided_segment(
        &mut self,
        name: &str,
        side: Side,
        parent: &str,
        joint: Vec3,
        min_deg: [f32; 3],
        max_deg: [f32; 3],
    ) {
        let (min, max) = side.limits(min_deg, max_deg);
        self.segment(name, Some(parent), side.place(joint), min, max);
    }

    fn index(&self, name: &str) -> usize {
        // Only called with names this module created just before: a miss is a bug here.
        self.skeleton
            .index_of(name)
            .unwrap_or_else(|| panic!("creature anatomy: no segment {name}"))
    }

    /// Adds an ellipsoid given in world rest coordinates to `segment`.
    fn ellipsoid(&mut self, name: &str, kind: TissueKind, segment: &str, world: Ellipsoid) {
        let s = self.index(segment);
        let local = Ellipsoid {
            center: world.center - self.joint[s],
            ..world
        };
        let rigid = Rigid {
            name: name.to_string(),
            kind,
            segment: s,
            shape: RigidShape::Ellipsoid(local),
        };
        match kind {
            TissueKind::Bone => self.bones.push(rigid),
            TissueKind::Stuffing => self.stuffing.push(rigid),
        }
    }

    pub(super) fn bone(&mut self, name: &str, segment: &str, world: Ellipsoid) {
        self.ellipsoid(name, TissueKind::Bone, segment, world);
    }

    pub(super) fn stuffing(&mut self, name: &str, segment: &str, world: Ellipsoid) {
        self.ellipsoid(name, TissueKind::Stuffing, segment, world);
    }
}

/// Joint limits, degrees `[X, Y, Z]`: X is sagittal bending (for a leg, positive swings the
/// far end backward), Y is yaw, Z roll / abduction. Plausible for a trotting horse.
mod limits {
    /// The pelvis.
    pub const PELVIS: ([f32; 3], [f32; 3]) = ([-15.0, -20.0, -15.0], [15.0, 20.0, 15.0]);
    /// Each of the spine segments and the chest.
    pub const SPINE: ([f32; 3], [f32; 3]) = ([-8.0, -8.0, -6.0], [8.0, 8.0, 6.0]);
    /// Each neck segment.
    pub const NECK: ([f32; 3], [f32; 3]) = ([-35.0, -35.0, -15.0], [35.0, 35.0, 15.0]);
    /// The head.
    pub const HEAD: ([f32; 3], [f32; 3]) = ([-40.0, -30.0, -20.0], [50.0, 30.0, 20.0]);
    /// Each tail segment.
    pub const TAIL: ([f32; 3], [f32; 3]) = ([-60.0, -45.0, -20.0], [40.0, 45.0, 20.0]);
    // Legs: the flexing direction differs per joint. Elbow and hock flex with the far end
    // moving forward (negative X); knee (carpus), stifle and fetlock flex backward (positive).
    /// Shoulder.
    pub const SHOULDER: ([f32; 3], [f32; 3]) = ([-45.0, -10.0, -15.0], [40.0, 10.0, 15.0]);
    /// Elbow: flexes forward.
    pub const ELBOW: ([f32; 3], [f32; 3]) = ([-70.0, -5.0, -5.0], [10.0, 5.0, 5.0]);
    /// Knee (carpus): flexes backward.
    pub const KNEE: ([f32; 3], [f32; 3]) = ([-5.0, -5.0, -5.0], [100.0, 5.0, 5.0]);
    /// Hip.
    pub const HIP: ([f32; 3], [f32; 3]) = ([-45.0, -10.0, -20.0], [40.0, 10.0, 15.0]);
    /// Stifle: flexes backward.
    pub const STIFLE: ([f32; 3], [f32; 3]) = ([-10.0, -5.0, -5.0], [75.0, 5.0, 5.0]);
    /// Hock: flexes forward.
    pub const HOCK: ([f32; 3], [f32; 3]) = ([-75.0, -5.0, -5.0], [10.0, 5.0, 5.0]);
    /// Front and hind fetlocks: flex backward.
    pub const FETLOCK: ([f32; 3], [f32; 3]) = ([-40.0, -5.0, -5.0], [80.0, 5.0, 5.0]);
}

/// Adds the trunk, neck, head and tail segments, parents first, so the legs have their chest
/// and pelvis to hang from.
pub(super) fn add_trunk_segments(b: &mut Builder) {
    let trunk = [
        ("pelvis", None, lm::PELVIS, limits::PELVIS),
        ("spine_1", Some("pelvis"), lm::SPINE_1, limits::SPINE),
        ("spine_2", Some("spine_1"), lm::SPINE_2, limits::SPINE),
        ("chest", Some("spine_2"), lm::CHEST, limits::SPINE),
        ("neck_1", Some("chest"), lm::NECK_1, limits::NECK),
        ("neck_2", Some("neck_1"), lm::NECK_2, limits::NECK),
        ("head", Some("neck_2"), lm::HEAD, limits::HEAD),
        (TAIL_SEGMENTS[0], Some("pelvis"), lm::TAIL_1, limits::TAIL),
        (
            TAIL_SEGMENTS[1],
            Some(TAIL_SEGMENTS[0]),
            lm::TAIL_2,
            limits::TAIL,
        ),
        (
            TAIL_SEGMENTS[2],
            Some(TAIL_SEGMENTS[1]),
            lm::TAIL_3,
            limits::TAIL,
        ),
    ];
    for (name, parent, joint, (min, max)) in trunk {
        b.segment(name, parent, joint, min, max);
    }
}

/// Adds the four segments of each leg, left side then right, front leg then hind, each
/// mirrored (position and limits) from the left-side landmarks.
pub(super) fn add_leg_segments(b: &mut Builder) {
    for side in Side::BOTH {
        let f = front_leg_segments(side);
        let h = hind_leg_segments(side);
        let legs = [
            (&f[0], "chest", lm::SHOULDER, limits::SHOULDER),
            (&f[1], f[0].as_str(), lm::ELBOW, limits::ELBOW),
            (&f[2], f[1].as_str(), lm::KNEE, limits::KNEE),
            (&f[3], f[2].as_str(), lm::FRONT_FETLOCK, limits::FETLOCK),
            (&h[0], "pelvis", lm::HIP, limits::HIP),
            (&h[1], h[0].as_str(), lm::STIFLE, limits::STIFLE),
            (&h[2], h[1].as_str(), lm::HOCK, limits::HOCK),
            (&h[3], h[2].as_str(), lm::HIND_FETLOCK, limits::FETLOCK),
        ];
        for (name, parent, joint, (min, max)) in legs {
            b.sided_segment(name, side, parent, joint, min, max);
        }
    }
}
