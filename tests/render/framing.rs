//! Camera framing: a box's corners and a point cloud sit inside the depth range, the widest
//! one exactly at the margin, the subject centered.

use glam::Vec3;
use sinew::render::Camera;

#[test]
fn framing_fits_every_corner_with_the_margin_and_no_more() {
    let boxes = [
        (Vec3::new(-1.0, 0.0, -2.0), Vec3::new(1.0, 1.5, 2.5)),
        (Vec3::new(10.0, 10.0, 10.0), Vec3::new(10.2, 10.1, 13.0)),
        (Vec3::new(-0.01, -0.01, -0.01), Vec3::new(0.01, 0.01, 0.01)),
    ];
    let dirs = [
        Camera::THREE_QUARTER,
        Vec3::X,
        Vec3::Y,
        Vec3::new(0.0, 0.0, -1.0),
        Vec3::new(-1.0, 2.0, 0.3),
    ];
    for (lo, hi) in boxes {
        for dir in dirs {
            for aspect in [4.0 / 3.0, 1.0, 0.5, 2.5] {
                let cam = Camera::framing(lo, hi, dir, aspect);
                let vp = cam.view_projection(aspect);
                let mut widest: f32 = 0.0;
                for i in 0..8 {
                    let p = Vec3::new(
                        if i & 1 == 0 { lo.x } else { hi.x },
                        if i & 2 == 0 { lo.y } else { hi.y },
                        if i & 4 == 0 { lo.z } else { hi.z },
                    );
                    let clip = vp * p.extend(1.0);
                    let ndc = clip.truncate() / clip.w;
                    assert!(
                        clip.w > 0.0 && ndc.z > 0.0 && ndc.z < 1.0,
                        "{lo} {hi} {dir} {aspect}: corner {p} outside the depth range ({ndc})"
                    );
                    widest = widest.max(ndc.x.abs()).max(ndc.y.abs());
                }
                // The binding corner sits exactly at the margin; none is outside it.
                assert!(
                    (widest - Camera::FILL).abs() < 2e-4,
                    "{lo} {hi} {dir} {aspect}: widest corner at {widest}"
                );
            }
        }
    }
    // Garbage in: a sane camera out.
    let cam = Camera::framing(Vec3::splat(f32::NAN), Vec3::ONE, Vec3::ZERO, 0.0);
    assert!(cam.eye.is_finite() && cam.near > 0.0 && cam.far > cam.near);
}

#[test]
fn framing_points_centers_the_subject_and_touches_the_margin() {
    let mut rng = sinew::math::SplitMix64(7);
    // An elongated, off-center cloud (a creature-like shape: long in z, low in y).
    let points: Vec<Vec3> = (0..2000)
        .map(|_| Vec3::new(3.0, 1.0, 0.5) + rng.in_unit_ball() * Vec3::new(0.4, 0.6, 1.5))
        .collect();
    for dir in [Camera::THREE_QUARTER, Vec3::X, Vec3::new(-0.3, 1.0, 0.2)] {
        for aspect in [4.0 / 3.0, 0.6] {
            let cam = Camera::framing_points(&points, dir, aspect);
            let vp = cam.view_projection(aspect);
            let (mut x, mut y) = ((f32::MAX, f32::MIN), (f32::MAX, f32::MIN));
            for p in &points {
                let c = vp * p.extend(1.0);
                let n = c.truncate() / c.w;
                assert!(c.w > 0.0 && n.z > 0.0 && n.z < 1.0);
                x = (x.0.min(n.x), x.1.max(n.x));
                y = (y.0.min(n.y), y.1.max(n.y));
            }
            let widest = [-x.0, x.1, -y.0, y.1].into_iter().fold(f32::MIN, f32::max);
            eprintln!(
                "framing {dir} {aspect}: x [{:.4}, {:.4}] y [{:.4}, {:.4}]",
                x.0, x.1, y.0, y.1
            );
            assert!(
                (widest - Camera::FILL).abs() < 2e-4,
                "widest point at {widest}"
            );
            // Centered: the margins on opposite sides balance.
            assert!(
                (x.0 + x.1).abs() < 0.01 && (y.0 + y.1).abs() < 0.01,
                "x {x:?} y {y:?}"
            );
        }
    }
}
