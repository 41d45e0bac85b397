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

use glam::{Mat3, Quat, Vec3};

use crate::body::{
    Body, Ellipsoid, Muscle, MuscleRest, Rigid, RigidShape, Segment, Skeleton, TissueKind,
};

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

use landmarks as lm;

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

/// Collects segments and ellipsoids in world rest coordinates and converts them into each
/// segment's frame.
struct Builder {
    skeleton: Skeleton,
    /// World rest position of every segment's joint (its frame origin at rest).
    joint: Vec<Vec3>,
    bones: Vec<Rigid>,
    stuffing: Vec<Rigid>,
}

fn rad(deg: [f32; 3]) -> Vec3 {
    Vec3::from(deg) * (std::f32::consts::PI / 180.0)
}

impl Builder {
    /// An empty builder, with no segments yet.
    fn new() -> Self {
        Builder {
            skeleton: Skeleton::default(),
            joint: Vec::new(),
            bones: Vec::new(),
            stuffing: Vec::new(),
        }
    }

    /// The finished `Body`: bones first, then stuffing, and no muscles yet (they attach to the
    /// bones, so come after).
    fn into_body(self) -> Body {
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
            limits_min: rad(min_deg),
            limits_max: rad(max_deg),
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

    fn bone(&mut self, name: &str, segment: &str, world: Ellipsoid) {
        self.ellipsoid(name, TissueKind::Bone, segment, world);
    }

    fn stuffing(&mut self, name: &str, segment: &str, world: Ellipsoid) {
        self.ellipsoid(name, TissueKind::Stuffing, segment, world);
    }
}

/// Mirrors an ellipsoid given for the left side.
fn place_ellipsoid(side: Side, e: Ellipsoid) -> Ellipsoid {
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

/// The whole body: 26 segments (pelvis as root; two spine segments and the chest; two neck
/// segments and the head; three tail segments; four per leg), ellipsoid bones along each of
/// them (plus scapulae and the points of the hocks), stuffing in the barrel, chest, neck and
/// haunches, and muscles: three per front leg, four per hind leg.
pub fn body() -> Body {
    let mut b = Builder::new();
    // Segments, parents first.
    add_trunk_segments(&mut b);
    add_leg_segments(&mut b);
    // Bones, then stuffing: `Body::rigids` holds the bones first.
    add_spine_bones(&mut b);
    add_tail_bones(&mut b);
    add_leg_bones(&mut b);
    add_stuffing(&mut b);
    let mut body = b.into_body();
    // Muscles last: they attach to the bones, so need them in place.
    add_muscles(&mut body);
    body
}

/// Adds the trunk, neck, head and tail segments, parents first, so the legs have their chest
/// and pelvis to hang from.
fn add_trunk_segments(b: &mut Builder) {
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
fn add_leg_segments(b: &mut Builder) {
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
fn add_spine_bones(b: &mut Builder) {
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
fn add_tail_bones(b: &mut Builder) {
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
fn add_leg_bones(b: &mut Builder) {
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

/// Adds the stuffing: generalized tissue that fills the trunk and neck (barrel, chest, neck,
/// haunches) so the skin there has something between it and the bones.
fn add_stuffing(b: &mut Builder) {
    let axis = |c: Vec3, r: Vec3| Ellipsoid {
        center: c,
        rotation: Quat::IDENTITY,
        radii: r,
    };
    b.stuffing(
        "belly",
        "spine_1",
        axis(Vec3::new(0.0, 0.70, -0.10), Vec3::new(0.13, 0.14, 0.28)),
    );
    b.stuffing(
        "chest_tissue",
        "chest",
        axis(Vec3::new(0.0, 0.74, 0.28), Vec3::new(0.11, 0.13, 0.13)),
    );
    b.stuffing(
        "neck_tissue",
        "neck_1",
        along(
            Vec3::new(0.0, 0.93, 0.44),
            Vec3::new(0.0, 1.08, 0.59),
            0.0,
            1.0,
            0.06,
            0.06,
        ),
    );
    for side in Side::BOTH {
        let e = place_ellipsoid(
            side,
            axis(Vec3::new(0.08, 0.74, -0.42), Vec3::new(0.06, 0.10, 0.11)),
        );
        b.stuffing(&format!("haunch{}", side.suffix()), "pelvis", e);
    }
}

/// Adds the muscles, left side then right, each side's front leg then hind leg, in the
/// order of their specs.
fn add_muscles(body: &mut Body) {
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
