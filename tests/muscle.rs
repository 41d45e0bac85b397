//! Muscle shape: slice frames, volume preservation and the tri-affine map, on a hand-built leg
//! whose knee bends. Truth is analytic: the radii law of SPEC §3 and exact volumes.

mod common;

use glam::{Quat, Vec3};
use sinew::body::muscle::{drawn_mesh, enclosed_volume};
use sinew::body::{Body, Ellipsoid, Muscle, Pose, Rigid, RigidShape, TissueKind, TriAffine};
use sinew::cpu::slice_frames;
use sinew::layout::SliceFrame;
use sinew::math::SplitMix64;
use sinew::model::{FrameInput, PackedMuscles};

/// Thigh (segment 0) hanging down from the origin, shank (segment 1) below the knee at y = -1.
/// A muscle runs from the front of the femur to the top of the tibia, across the knee.
fn leg(twist: bool, gamma: f32) -> Body {
    let skeleton = common::thigh_and_shank();
    let bone = |name: &str, segment, center: Vec3| Rigid {
        name: name.into(),
        kind: TissueKind::Bone,
        segment,
        shape: RigidShape::Ellipsoid(Ellipsoid {
            center,
            rotation: Quat::IDENTITY,
            radii: Vec3::new(0.08, 0.5, 0.08),
        }),
    };
    let mut body = Body {
        skeleton,
        rigids: vec![
            bone("femur", 0, Vec3::new(0.0, -0.5, 0.0)),
            bone("tibia", 1, Vec3::new(0.0, -0.5, 0.0)),
        ],
        bone_count: 2,
        muscles: vec![],
    };
    let o = [
        body.attachment(0, Vec3::new(0.5, 0.6, 0.5)),
        body.attachment(0, Vec3::new(0.5, 0.6, -0.5)),
    ];
    let i = [
        body.attachment(1, Vec3::new(0.6, 0.5, 0.4)),
        body.attachment(1, Vec3::new(0.6, 0.5, -0.4)),
    ];
    let mut m = Muscle::new("quad", o, i, 0.2);
    m.volume_exponent = gamma;
    if twist {
        m.twist = (0..m.slices).map(|k| 0.15 * k as f32).collect();
        m.offset = (0..m.slices)
            .map(|k| Vec3::new(0.01 * k as f32, -0.005 * k as f32, 0.0))
            .collect();
        m.scale = (0..m.slices)
            .map(|k| [1.0 + 0.05 * k as f32, 1.0 - 0.03 * k as f32])
            .collect();
    }
    body.muscles.push(m);
    body
}

fn frames_at(body: &Body, packed: &PackedMuscles, knee: f32) -> Vec<SliceFrame> {
    let mut pose = Pose::rest(2);
    pose.angles[1] = Vec3::new(knee, 0.0, 0.0);
    let input = FrameInput::new(body, &pose);
    let mut out = vec![SliceFrame::default(); packed.slices.len()];
    slice_frames(
        &input.segment_world,
        &packed.muscles,
        &packed.slices,
        &mut out,
    );
    out
}

fn v(a: [f32; 4]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

#[test]
fn interior_radii_follow_the_volume_law_and_ends_keep_rest_radii() {
    for gamma in [1.0f32, 0.5, 2.0, 0.0] {
        let body = leg(false, gamma);
        let packed = PackedMuscles::new(&body);
        let rest = &packed.rest[0];
        let n = body.muscles[0].slices;
        for knee in [0.0f32, 0.4, 0.9, -0.5, 1.4] {
            let f = frames_at(&body, &packed, knee);
            let length = f[0].y_axis[3];
            // Independent length: distance of the attachment midpoints, recomputed from FK.
            let mut pose = Pose::rest(2);
            pose.angles[1] = Vec3::new(knee, 0.0, 0.0);
            let (w, _) = body.skeleton.forward_kinematics(&pose);
            let m = &body.muscles[0];
            let p = |a: &sinew::body::Attachment| w[a.segment].transform_point3(a.local);
            let l = ((p(&m.insertions[0]) + p(&m.insertions[1])) * 0.5
                - (p(&m.origins[0]) + p(&m.origins[1])) * 0.5)
                .length();
            assert!((l - length).abs() < 1e-6 * l);
            let sigma = (rest.rest_length / l).powf(gamma / 2.0);
            for (k, fk) in f.iter().enumerate().take(n) {
                let expect = if k == 0 || k == n - 1 { 1.0 } else { sigma };
                assert!(
                    (fk.center[3] - expect * rest.a0[k]).abs() <= 2e-6 * rest.a0[k],
                    "a_{k} γ={gamma} knee={knee}"
                );
                assert!(
                    (fk.x_axis[3] - expect * rest.b0[k]).abs() <= 2e-6 * rest.b0[k],
                    "b_{k}"
                );
            }
        }
    }
}

#[test]
fn rest_profile_is_fusiform() {
    let body = leg(false, 1.0);
    let packed = PackedMuscles::new(&body);
    let r = &packed.rest[0];
    let m = &body.muscles[0];
    let rw = body.skeleton.rest_world();
    let p = |a: &sinew::body::Attachment| rw[a.segment].transform_point3(a.local);
    let e0 = (p(&m.origins[1]) - p(&m.origins[0])).length() / 2.0;
    let e1 = (p(&m.insertions[1]) - p(&m.insertions[0])).length() / 2.0;
    assert!((r.a0[0] - e0).abs() < 1e-6 && (r.a0[7] - e1).abs() < 1e-6);
    for k in 0..8 {
        let u = k as f32 / 7.0;
        let base = e0 + (e1 - e0) * u;
        let a = base + (0.1 - base) * (std::f32::consts::PI * u).sin();
        assert!((r.a0[k] - a).abs() < 1e-6, "a0_{k}");
        assert!((r.b0[k] - 0.6 * a).abs() < 1e-6);
    }
}

#[test]
fn frames_are_orthonormal_and_corners_on_the_frame() {
    let body = leg(true, 1.0);
    let packed = PackedMuscles::new(&body);
    for knee in [0.0f32, 0.7, 1.3] {
        let f = frames_at(&body, &packed, knee);
        for s in &f {
            let (x, y) = (v(s.x_axis), v(s.y_axis));
            assert!((x.length() - 1.0).abs() < 1e-5 && (y.length() - 1.0).abs() < 1e-5);
            assert!(x.dot(y).abs() < 1e-5);
            let z = x.cross(y);
            let c = v(s.center);
            let (a, b) = (s.center[3], s.x_axis[3]);
            let expect = [
                c - x * a - y * b,
                c + x * a - y * b,
                c - x * a + y * b,
                c + x * a + y * b,
            ];
            for (got, want) in s.corners.iter().zip(expect) {
                assert!((v(*got) - want).length() < 1e-5);
            }
            // All slices share the axis direction.
            assert!((z - v(f[0].x_axis).cross(v(f[0].y_axis))).length() < 1e-5);
        }
    }
}

/// Volume of the drawn muscle between interior slices k and k+1, closed by flat caps.
fn section_volume(frames: &[SliceFrame], k: usize, ring: usize) -> f64 {
    let (vs, ts) = drawn_mesh(&frames[k..k + 2], ring);
    enclosed_volume(&vs, &ts)
}

#[test]
fn interior_section_volume_is_kept_as_the_knee_flexes() {
    let body = leg(false, 1.0);
    let packed = PackedMuscles::new(&body);
    let rest = frames_at(&body, &packed, 0.0);
    let ring = body.muscles[0].ring;
    for knee in [0.8f32, 1.3, 1.8, -1.0] {
        let f = frames_at(&body, &packed, knee);
        let stretch = f[0].y_axis[3] / rest[0].y_axis[3];
        assert!(
            (stretch - 1.0).abs() > 0.01,
            "the pose must change the length ({stretch})"
        );
        for k in 1..6 {
            let v0 = section_volume(&rest, k, ring);
            let v1 = section_volume(&f, k, ring);
            assert!(v0 > 0.0, "outward winding");
            assert!(
                ((v1 - v0) / v0).abs() < 0.01,
                "section {k} knee {knee}: {v0} -> {v1}"
            );
        }
    }
    // And with γ = 0 it is not kept: the check above can fail.
    let body0 = leg(false, 0.0);
    let packed0 = PackedMuscles::new(&body0);
    let r0 = frames_at(&body0, &packed0, 0.0);
    let f0 = frames_at(&body0, &packed0, 1.3);
    let (a, b) = (section_volume(&r0, 3, ring), section_volume(&f0, 3, ring));
    assert!(
        ((b - a) / a).abs() > 0.05,
        "γ=0 must change the volume: {a} -> {b}"
    );
}

#[test]
fn tri_affine_inverse_round_trips_and_sections_join() {
    let mut rng = SplitMix64(7);
    for (twist, knee) in [(false, 0.0f32), (true, 0.0), (true, 1.1), (false, -0.6)] {
        let body = leg(twist, 1.0);
        let packed = PackedMuscles::new(&body);
        let f = frames_at(&body, &packed, knee);
        for k in 0..f.len() - 1 {
            let map = TriAffine::from_frames(&f[k], &f[k + 1]);
            for _ in 0..200 {
                let stu = Vec3::new(
                    rng.range(-3.0, 3.0),
                    rng.range(-3.0, 3.0),
                    rng.range(-0.5, 1.5),
                );
                let x = map.eval(stu);
                let inv = map.inverse(x, Vec3::new(0.0, 0.0, 0.5), 1e-7 * f[0].y_axis[3], 20);
                assert!(inv.converged, "k={k} stu={stu} err={}", inv.error);
                assert!(
                    (map.eval(inv.stu) - x).length() < 1e-5,
                    "forward(inverse(x)) = x"
                );
            }
            if k + 1 < f.len() - 1 {
                let next = TriAffine::from_frames(&f[k + 1], &f[k + 2]);
                for _ in 0..50 {
                    let (s, t) = (rng.range(-2.0, 2.0), rng.range(-2.0, 2.0));
                    let a = map.eval(Vec3::new(s, t, 1.0));
                    let b = next.eval(Vec3::new(s, t, 0.0));
                    assert!((a - b).length() < 1e-6, "C0 across slice {}", k + 1);
                }
            }
        }
    }
}

#[test]
fn tri_affine_jacobian_matches_finite_differences_on_general_corners() {
    let mut rng = SplitMix64(11);
    for _ in 0..50 {
        let mut corners = [[Vec3::ZERO; 4]; 2];
        for (s, slice) in corners.iter_mut().enumerate() {
            for (c, corner) in slice.iter_mut().enumerate() {
                let base = Vec3::new(
                    if c & 1 == 1 { 1.0 } else { -1.0 },
                    if c & 2 == 2 { 1.0 } else { -1.0 },
                    s as f32 * 2.0,
                );
                *corner = base + rng.in_unit_ball() * 0.4;
            }
        }
        let map = TriAffine { corners };
        let p = Vec3::new(
            rng.range(-1.5, 1.5),
            rng.range(-1.5, 1.5),
            rng.range(-0.5, 1.5),
        );
        let j = map.jacobian(p);
        let h = 1e-3;
        for axis in 0..3 {
            let mut d = Vec3::ZERO;
            d[axis] = h;
            let fd = (map.eval(p + d) - map.eval(p - d)) / (2.0 * h);
            assert!((fd - j.col(axis)).length() < 1e-3, "column {axis}");
        }
        // General (non-parallelogram) corners still invert.
        let x = map.eval(p);
        let inv = map.inverse(x, Vec3::new(0.0, 0.0, 0.5), 1e-6, 30);
        assert!(inv.converged && (map.eval(inv.stu) - x).length() < 1e-5);
    }
}
