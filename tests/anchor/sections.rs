//! Muscle sections: the tri-affine inverse round-trips on bent and twisted muscles, sections
//! join continuously, the section nearest the axis wins and the end sections extrapolate.

use crate::support::{arm, v3};
use glam::{DVec3, Vec3};
use sinew::anchor::rest_slice_frames;
use sinew::anchor::section::MuscleSections;
use sinew::body::{Body, Pose};
use sinew::cpu::forward_map::forward_map_vertex;
use sinew::layout::{SliceFrame, VertexAnchor};
use sinew::math::SplitMix64;
use sinew::model::{FrameInput, PackedMuscles};

/// Muscles of `arm()` bent at the elbow (and one twisted): frames at that pose.
fn bent_frames(body: &Body, packed: &PackedMuscles) -> Vec<SliceFrame> {
    let mut pose = Pose::rest(2);
    pose.angles[1] = Vec3::new(0.3, 0.2, 1.1);
    let input = FrameInput::new(body, &pose);
    let mut frames = vec![SliceFrame::default(); packed.slices.len()];
    sinew::cpu::slice_frames(
        &input.segment_world,
        &packed.muscles,
        &packed.slices,
        &mut frames,
    );
    frames
}

/// `F_k(s, t, u)` in f64 straight from the slice corners (the trilinear corner weights).
fn trilinear64(f0: &SliceFrame, f1: &SliceFrame, stu: Vec3) -> DVec3 {
    let (s, t, u) = (stu.x as f64, stu.y as f64, stu.z as f64);
    let w = [
        (1.0 - s) * (1.0 - t),
        (1.0 + s) * (1.0 - t),
        (1.0 - s) * (1.0 + t),
        (1.0 + s) * (1.0 + t),
    ];
    let wide = |c: [f32; 4]| DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64);
    let mut p = DVec3::ZERO;
    for ((c0, c1), w) in f0.corners.iter().zip(&f1.corners).zip(w) {
        p += (wide(*c0) * (1.0 - u) + wide(*c1) * u) * (w / 4.0);
    }
    p
}

#[test]
fn tri_affine_inverse_round_trips_inside_and_outside() {
    let body = arm();
    let packed = PackedMuscles::new(&body);
    let mut rng = SplitMix64(23);
    for frames in [
        rest_slice_frames(&body, &packed),
        bent_frames(&body, &packed),
    ] {
        for m in 0..body.muscles.len() {
            let g = packed.muscles[m];
            let mf = packed.frames_of(m, &frames);
            let length = packed.rest[m].rest_length;
            let sections = MuscleSections::new(mf, length);
            for k in 0..mf.len() - 1 {
                for trial in 0..200 {
                    let reach = if trial < 100 { 1.0 } else { 3.0 };
                    let stu = [
                        rng.range(-reach, reach),
                        rng.range(-reach, reach),
                        rng.range(0.0, 1.0),
                    ];
                    let x = v3(forward_map_vertex(
                        &[],
                        &frames,
                        &VertexAnchor::muscle(g.slice_base + k as u32, stu),
                    ));
                    let r = sections.solve_in(k, x);
                    assert!(
                        r.converged && r.error <= 1e-7 * length,
                        "muscle {m} section {k} stu {stu:?}: {r:?}"
                    );
                    // The residual, recomputed in f64 from the corners: the tolerance, plus the
                    // rounding of (s, t, u) to f32.
                    let back = trilinear64(&mf[k], &mf[k + 1], r.stu);
                    let residual = (back - x.as_dvec3()).length();
                    assert!(
                        residual <= 2e-7 * length as f64,
                        "muscle {m} section {k}: residual {residual:e}"
                    );
                    // Inside the muscle the map is one-to-one: the same parameters come back.
                    if reach == 1.0 {
                        let d = r.stu - Vec3::from(stu);
                        assert!(
                            d.abs().max_element() < 1e-4,
                            "muscle {m} section {k}: {stu:?} -> {}",
                            r.stu
                        );
                    }
                    // Through the f32 forward map, x comes back to f32 precision.
                    let a = VertexAnchor::muscle(g.slice_base + k as u32, r.stu.into());
                    let y = v3(forward_map_vertex(&[], &frames, &a));
                    assert!((y - x).length() <= 4e-6 * length + 1e-6, "{y} vs {x}");
                    // Locating over all sections keeps u in [0, 1], no farther off the axis.
                    let p = sections.locate(x).unwrap();
                    assert!((-1e-6..=1.0 + 1e-6).contains(&p.stu.z), "{p:?}");
                    if (-1e-6..=1.0 + 1e-6).contains(&r.stu.z) {
                        let radial = |v: Vec3| v.x * v.x + v.y * v.y;
                        assert!(
                            radial(p.stu) <= radial(r.stu) * (1.0 + 1e-6) + 1e-9,
                            "{p:?} vs {:?}",
                            r.stu
                        );
                    }
                    if reach == 1.0 && stu[2] > 0.01 && stu[2] < 0.99 {
                        assert_eq!(p.section, k, "stu {stu:?}");
                    }
                }
            }
        }
    }
}

#[test]
fn sections_join_continuously() {
    let body = arm();
    let packed = PackedMuscles::new(&body);
    let mut rng = SplitMix64(31);
    for frames in [
        rest_slice_frames(&body, &packed),
        bent_frames(&body, &packed),
    ] {
        for g in &packed.muscles {
            for k in 0..g.slice_count - 2 {
                for _ in 0..50 {
                    let (s, t) = (rng.range(-3.0, 3.0), rng.range(-3.0, 3.0));
                    let end = v3(forward_map_vertex(
                        &[],
                        &frames,
                        &VertexAnchor::muscle(g.slice_base + k, [s, t, 1.0]),
                    ));
                    let start = v3(forward_map_vertex(
                        &[],
                        &frames,
                        &VertexAnchor::muscle(g.slice_base + k + 1, [s, t, 0.0]),
                    ));
                    assert!(
                        (end - start).length() <= 1e-6,
                        "section {k} at ({s}, {t}): {end} vs {start}"
                    );
                }
            }
        }
    }
}

/// Slice frames by hand: slice k centered at `c(k)` with axes `x(k)`, `y(k)` and radii a, b.
fn frames_from(
    n: usize,
    c: impl Fn(usize) -> Vec3,
    x: impl Fn(usize) -> Vec3,
    y: impl Fn(usize) -> Vec3,
    a: f32,
    b: f32,
) -> Vec<SliceFrame> {
    (0..n)
        .map(|k| {
            let (c, x, y) = (c(k), x(k), y(k));
            let corner = |s: f32, t: f32| {
                let p = c + x * (a * s) + y * (b * t);
                [p.x, p.y, p.z, 1.0]
            };
            SliceFrame {
                center: [c.x, c.y, c.z, a],
                x_axis: [x.x, x.y, x.z, b],
                y_axis: [y.x, y.y, y.z, 1.0],
                corners: [
                    corner(-1.0, -1.0),
                    corner(1.0, -1.0),
                    corner(-1.0, 1.0),
                    corner(1.0, 1.0),
                ],
            }
        })
        .collect()
}

#[test]
fn the_section_nearest_the_axis_wins_and_ends_extrapolate() {
    // A tube bent round a circle of radius 1, 0.6 rad per section: a point inside the circle
    // is reached from its own side (small |s|) and, through the center, from the opposite side.
    let step = 0.6f32;
    let dir = |phi: f32| Vec3::new(phi.cos(), phi.sin(), 0.0);
    let frames = frames_from(
        8,
        |k| dir(step * k as f32),
        |k| dir(step * k as f32),
        |_| Vec3::Z,
        0.2,
        0.1,
    );
    let sections = MuscleSections::new(&frames, 1.0);
    let x = dir(1.5 * step) * 0.5 + Vec3::Z * 0.02;
    let far_side = sections.solve_in(6, x);
    assert!(
        far_side.converged && (0.0..=1.0).contains(&far_side.stu.z),
        "precondition: {far_side:?}"
    );
    assert!(far_side.stu.x < -7.0, "{far_side:?}");
    let p = sections.locate(x).unwrap();
    assert_eq!(p.section, 1, "{p:?}");
    // On the bisector: u = 1/2, where the chord between the slices' directions has length
    // cos(0.3), so (1 + 0.2 s) cos(0.3) = 0.5.
    let s_expect = (0.5 / (0.5 * step).cos() - 1.0) / 0.2;
    assert!(
        (p.stu - Vec3::new(s_expect, 0.2, 0.5)).length() < 1e-5,
        "{p:?}"
    );

    // A straight muscle along +Y: points past either end take the end section, u beyond [0, 1].
    let frames = frames_from(
        5,
        |k| Vec3::Y * k as f32 * 0.25,
        |_| Vec3::X,
        |_| Vec3::Z,
        0.1,
        0.05,
    );
    let sections = MuscleSections::new(&frames, 1.0);
    let past = sections.locate(Vec3::new(0.02, 1.3, 0.01)).unwrap();
    assert_eq!(past.section, 3);
    assert!(
        (past.stu - Vec3::new(0.2, 0.2, 2.2)).length() < 1e-5,
        "{past:?}"
    );
    let before = sections.locate(Vec3::new(-0.05, -0.1, 0.0)).unwrap();
    assert_eq!(before.section, 0);
    assert!(
        (before.stu - Vec3::new(-0.5, 0.0, -0.4)).length() < 1e-5,
        "{before:?}"
    );
}
