//! Shared fixtures: the test arm (two segments, ellipsoid and mesh bones, stuffing, two
//! muscles), skin points around it, brute-force distances to every component, and small
//! sphere bodies.

use glam::{Affine3A, Quat, Vec3};
use sinew::anchor::ellipsoid::nearest_on_axis_aligned;
use sinew::anchor::{anchor_skin, rest_slice_frames, Anchoring};
use sinew::body::muscle::drawn_mesh;
use sinew::body::{
    Body, Ellipsoid, MeshBone, Muscle, Pose, Rigid, RigidShape, Segment, Skeleton, TissueKind,
};
use sinew::bvh::closest_point_on_triangle;
use sinew::layout::SliceFrame;
use sinew::math::SplitMix64;
use sinew::model::{FrameInput, PackedMuscles};

pub(crate) fn v3(a: [f32; 4]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

/// A small UV sphere (rings x segments) scaled and moved: a closed triangle mesh.
pub(crate) fn uv_sphere(
    rings: usize,
    segs: usize,
    center: Vec3,
    radii: Vec3,
) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let mut v = vec![center + Vec3::new(0.0, radii.y, 0.0)];
    for i in 1..rings {
        let th = std::f32::consts::PI * i as f32 / rings as f32;
        for j in 0..segs {
            let ph = std::f32::consts::TAU * j as f32 / segs as f32;
            v.push(center + Vec3::new(th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin()) * radii);
        }
    }
    v.push(center - Vec3::new(0.0, radii.y, 0.0));
    let ring = |i: usize, j: usize| (1 + (i - 1) * segs + j % segs) as u32;
    let last = (v.len() - 1) as u32;
    let mut t = Vec::new();
    for j in 0..segs {
        t.push([0, ring(1, j + 1), ring(1, j)]);
        t.push([last, ring(rings - 1, j), ring(rings - 1, j + 1)]);
    }
    for i in 1..rings - 1 {
        for j in 0..segs {
            t.push([ring(i, j), ring(i, j + 1), ring(i + 1, j)]);
            t.push([ring(i, j + 1), ring(i + 1, j + 1), ring(i + 1, j)]);
        }
    }
    (v, t)
}

pub(crate) fn segment(name: &str, parent: Option<usize>, t: Vec3, r: Quat) -> Segment {
    Segment {
        name: name.into(),
        parent,
        rest_translation: t,
        rest_rotation: r,
        limits_min: Vec3::splat(-2.0),
        limits_max: Vec3::splat(2.0),
    }
}

pub(crate) fn ellipsoid(
    name: &str,
    kind: TissueKind,
    segment: usize,
    center: Vec3,
    rotation: Quat,
    radii: Vec3,
) -> Rigid {
    Rigid {
        name: name.into(),
        kind,
        segment,
        shape: RigidShape::Ellipsoid(Ellipsoid {
            center,
            rotation,
            radii,
        }),
    }
}

/// An arm: upper and lower segments (the lower turned a little at rest), two long ellipsoid
/// bones, a mesh bone for the hand, two identical pieces of stuffing (the second can only ever
/// tie with the first), and two muscles across the elbow, one of them twisted.
pub(crate) fn arm() -> Body {
    let segments = vec![
        segment("upper", None, Vec3::new(0.0, 0.2, 0.0), Quat::IDENTITY),
        segment(
            "lower",
            Some(0),
            Vec3::new(0.0, -1.0, 0.0),
            Quat::from_rotation_z(0.15),
        ),
    ];
    let (hand_v, hand_t) = uv_sphere(
        6,
        10,
        Vec3::new(0.0, -1.05, 0.0),
        Vec3::new(0.1, 0.12, 0.05),
    );
    let rigids = vec![
        ellipsoid(
            "humerus",
            TissueKind::Bone,
            0,
            Vec3::new(0.0, -0.5, 0.0),
            Quat::IDENTITY,
            Vec3::new(0.08, 0.45, 0.08),
        ),
        ellipsoid(
            "ulna",
            TissueKind::Bone,
            1,
            Vec3::new(0.0, -0.5, 0.0),
            Quat::from_rotation_x(0.1),
            Vec3::new(0.06, 0.45, 0.07),
        ),
        Rigid {
            name: "hand".into(),
            kind: TissueKind::Bone,
            segment: 1,
            shape: RigidShape::Mesh(MeshBone::new(hand_v, hand_t)),
        },
        ellipsoid(
            "fat",
            TissueKind::Stuffing,
            0,
            Vec3::new(0.1, -0.3, 0.05),
            Quat::from_rotation_y(0.4),
            Vec3::new(0.1, 0.2, 0.12),
        ),
        ellipsoid(
            "fat_twin",
            TissueKind::Stuffing,
            0,
            Vec3::new(0.1, -0.3, 0.05),
            Quat::from_rotation_y(0.4),
            Vec3::new(0.1, 0.2, 0.12),
        ),
    ];
    let mut body = Body {
        skeleton: Skeleton { segments },
        rigids,
        bone_count: 3,
        muscles: Vec::new(),
    };
    let biceps = Muscle::new(
        "biceps",
        [
            body.attachment(0, Vec3::new(1.0, 0.5, 0.3)),
            body.attachment(0, Vec3::new(1.0, 0.5, -0.3)),
        ],
        [
            body.attachment(1, Vec3::new(1.0, 0.8, 0.3)),
            body.attachment(1, Vec3::new(1.0, 0.8, -0.3)),
        ],
        0.16,
    );
    let mut triceps = Muscle::new(
        "triceps",
        [
            body.attachment(0, Vec3::new(-1.0, 0.6, 0.2)),
            body.attachment(0, Vec3::new(-1.0, 0.6, -0.2)),
        ],
        [
            body.attachment(1, Vec3::new(-1.0, 0.9, 0.2)),
            body.attachment(1, Vec3::new(-1.0, 0.9, -0.2)),
        ],
        0.14,
    );
    triceps.twist = (0..triceps.slices).map(|k| 0.25 * k as f32).collect();
    body.muscles = vec![biceps, triceps];
    body
}

/// Skin-like points: a lat-long ellipsoid around the arm plus random points near it.
fn skin_points(rng: &mut SplitMix64) -> Vec<Vec3> {
    let mut p = Vec::new();
    for i in 0..=30 {
        for j in 0..40 {
            let th = std::f32::consts::PI * i as f32 / 30.0;
            let ph = std::f32::consts::TAU * j as f32 / 40.0;
            p.push(
                Vec3::new(0.0, -0.75, 0.0)
                    + Vec3::new(
                        0.22 * th.sin() * ph.cos(),
                        1.05 * th.cos(),
                        0.2 * th.sin() * ph.sin(),
                    ),
            );
        }
    }
    for _ in 0..3000 {
        p.push(Vec3::new(0.0, -0.75, 0.0) + rng.in_unit_ball() * Vec3::new(0.3, 1.1, 0.3));
    }
    p
}

/// Distances from `x` to every component by brute force: ellipsoids in their own frame (the
/// solid), mesh bones and muscles by scanning every triangle.
pub(crate) fn brute_distances(
    body: &Body,
    input: &FrameInput,
    frames: &[SliceFrame],
    packed: &PackedMuscles,
    x: Vec3,
) -> Vec<f64> {
    let mut d = Vec::new();
    for r in &body.rigids {
        let seg = input.segment_world[r.segment].to_affine();
        match &r.shape {
            RigidShape::Ellipsoid(e) => {
                let frame = seg * Affine3A::from_rotation_translation(e.rotation, e.center);
                let local = frame.inverse().transform_point3(x).as_dvec3();
                let radii = e.radii.as_dvec3();
                d.push(if (local / radii).length_squared() <= 1.0 {
                    0.0
                } else {
                    (nearest_on_axis_aligned(radii, local) - local).length()
                });
            }
            RigidShape::Mesh(m) => {
                let w: Vec<Vec3> = m
                    .vertices
                    .iter()
                    .map(|v| seg.transform_point3(*v))
                    .collect();
                d.push(triangle_scan(&w, &m.triangles, x));
            }
        }
    }
    for (m, muscle) in body.muscles.iter().enumerate() {
        let (w, t) = drawn_mesh(packed.frames_of(m, frames), muscle.ring);
        d.push(triangle_scan(&w, &t, x));
    }
    d
}

fn triangle_scan(v: &[Vec3], t: &[[u32; 3]], x: Vec3) -> f64 {
    t.iter()
        .map(|tr| {
            let [a, b, c] = tr.map(|i| v[i as usize]);
            (closest_point_on_triangle(x, a, b, c) - x).length() as f64
        })
        .fold(f64::INFINITY, f64::min)
}

pub(crate) struct Setup {
    pub(crate) body: Body,
    pub(crate) packed: PackedMuscles,
    pub(crate) frames: Vec<SliceFrame>,
    pub(crate) rest: FrameInput,
    pub(crate) points: Vec<Vec3>,
    pub(crate) anchoring: Anchoring,
    pub(crate) extent: f32,
}

pub(crate) fn setup() -> Setup {
    let body = arm();
    let packed = PackedMuscles::new(&body);
    let frames = rest_slice_frames(&body, &packed);
    let rest = FrameInput::new(&body, &Pose::rest(body.skeleton.len()));
    let mut rng = SplitMix64(17);
    let points = skin_points(&mut rng);
    let anchoring = anchor_skin(&body, &packed, &frames, &points).unwrap();
    let (lo, hi) = points.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(l, h), p| (l.min(*p), h.max(*p)),
    );
    Setup {
        body,
        packed,
        frames,
        rest,
        points,
        anchoring,
        extent: (hi - lo).length(),
    }
}

/// Spheres of radius 0.1: bone_a on segment a (at 0), bone_b on segment b (at x = 1), and
/// stuffing fat_a on segment a at `fat`; with `third_segment`, a segment c (at y = 1) with no
/// component.
pub(crate) fn two_bones_and_fat(fat: Vec3, third_segment: bool) -> Body {
    let mut segments = vec![
        segment("a", None, Vec3::ZERO, Quat::IDENTITY),
        segment("b", Some(0), Vec3::X, Quat::IDENTITY),
    ];
    if third_segment {
        segments.push(segment("c", Some(0), Vec3::Y, Quat::IDENTITY));
    }
    let sphere = |name: &str, kind, seg: usize, center: Vec3| {
        ellipsoid(name, kind, seg, center, Quat::IDENTITY, Vec3::splat(0.1))
    };
    Body {
        skeleton: Skeleton { segments },
        rigids: vec![
            sphere("bone_a", TissueKind::Bone, 0, Vec3::ZERO),
            sphere("bone_b", TissueKind::Bone, 1, Vec3::ZERO),
            sphere("fat_a", TissueKind::Stuffing, 0, fat),
        ],
        bone_count: 2,
        muscles: vec![],
    }
}
