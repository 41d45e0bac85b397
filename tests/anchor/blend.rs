//! Blending across seams: weights, partners that move differently (checked against brute
//! force on the arm), and continuity where the nearest component changes.

use crate::support::{brute_distances, setup, two_bones_and_fat, v3};
use glam::Vec3;
use sinew::anchor::rest_slice_frames;
use sinew::body::Pose;
use sinew::cpu::forward_map::forward_map_vertex;
use sinew::layout::VertexAnchor;
use sinew::model::{FrameInput, PackedMuscles};

/// Blending across seams: the weight is ½ (1 - (d2 - d1) / band), partners move differently,
/// the rest pose gives the skin back, and the anchors no longer jump where the nearest
/// component changes.
#[test]
fn blended_anchors_are_continuous_across_a_seam() {
    use sinew::anchor::{anchor_skin_with, AnchorOptions};
    use sinew::cpu::forward_map::blended_anchor;
    // Spheres on segments a (at 0) and b (at x = 1, bending about z); stuffing on a beside
    // bone a, which moves with it and so is never a partner of bone a.
    let body = two_bones_and_fat(Vec3::new(-0.05, 0.3, 0.0), false);
    let packed = PackedMuscles::new(&body);
    let frames = rest_slice_frames(&body, &packed);
    let band = 0.2;
    let eps = 1e-4;
    // On the seam's two sides, a little off it, farther off, and beyond the band.
    let xs = [0.5 - eps, 0.5 + eps, 0.45, 0.3];
    let points: Vec<Vec3> = xs.iter().map(|&x| Vec3::new(x, 0.0, 0.2)).collect();
    let options = AnchorOptions {
        bones: None,
        blend_band: band,
    };
    let a = anchor_skin_with(&body, &packed, &frames, &points, options).unwrap();
    let dist = |p: Vec3, c: Vec3| (p - c).length() - 0.1;
    for (i, p) in points.iter().enumerate() {
        let (da, db) = (dist(*p, Vec3::ZERO), dist(*p, Vec3::X));
        let want = 0.5 * (1.0 - (da - db).abs() / band).clamp(0.0, 1.0);
        assert!(
            (a.blend_weights[i] - want).abs() < 1e-5,
            "vertex {i}: weight {} want {want}",
            a.blend_weights[i]
        );
        // The partner is the other bone.
        if want > 0.0 {
            let partner = a.blend_anchors[i].index();
            assert_eq!(partner, 1 - a.component[i], "vertex {i}");
        } else {
            assert_eq!(a.blend_anchors[i], a.anchors[i]);
        }
    }
    assert_eq!(a.component[..2], [0, 1]);
    assert_eq!(
        a.blend_weights[3], 0.0,
        "0.4 farther than its nearest: beyond the band"
    );

    let at = |pose: &Pose, i: usize| {
        let input = FrameInput::new(&body, pose);
        Vec3::from(blended_anchor(
            &input.component_world,
            &frames,
            &a.anchors[i],
            &a.blend_anchors[i],
            a.blend_weights[i],
        ))
    };
    // At rest the blend gives every vertex back.
    let rest = Pose::rest(2);
    for (i, p) in points.iter().enumerate() {
        assert!((at(&rest, i) - *p).length() < 1e-6, "vertex {i}");
    }
    // Bend b by 60°: the two sides of the seam stay together (the jump is of the order of
    // their distance, 2e-4), where nearest-only anchors would be 0.2 apart.
    let mut bent = Pose::rest(2);
    bent.angles[1] = Vec3::new(0.0, 0.0, 60f32.to_radians());
    let jump = (at(&bent, 0) - at(&bent, 1)).length();
    let unblended = {
        let input = FrameInput::new(&body, &bent);
        let f = |i: usize| {
            v3(forward_map_vertex(
                &input.component_world,
                &frames,
                &a.anchors[i],
            ))
        };
        (f(0) - f(1)).length()
    };
    assert!(jump < 1e-3, "blended jump {jump}");
    assert!(unblended > 0.15, "unblended jump {unblended}");
}

/// A blend partner moves differently from the nearest component: with stuffing on segment a
/// nearest, bone a (on a too, and nearer than bone b) is passed over for bone b.
#[test]
fn the_blend_partner_is_on_another_segment() {
    use sinew::anchor::{anchor_skin_with, AnchorOptions};
    let body = two_bones_and_fat(Vec3::new(0.45, 0.0, 0.45), false);
    let packed = PackedMuscles::new(&body);
    let frames = rest_slice_frames(&body, &packed);
    let p = Vec3::new(0.45, 0.0, 0.25);
    let band = 0.5;
    let options = AnchorOptions {
        bones: None,
        blend_band: band,
    };
    let a = anchor_skin_with(&body, &packed, &frames, &[p], options).unwrap();
    let d_fat = 0.1f32;
    let d_a = p.length() - 0.1;
    let d_b = (p - Vec3::X).length() - 0.1;
    assert!(
        d_fat < d_a && d_a + 0.05 < d_b,
        "fat, then bone a, then bone b"
    );
    assert_eq!(a.component, [2], "the stuffing is nearest");
    assert_eq!(
        a.blend_anchors[0].index(),
        1,
        "bone b, not the nearer bone a"
    );
    let want = 0.5 * (1.0 - (d_b - d_fat) / band);
    assert!(
        (a.blend_weights[0] - want).abs() < 1e-5,
        "{} vs {want}",
        a.blend_weights[0]
    );
}

/// Blend partners on the arm, against brute force: the partner of a blending vertex is the
/// nearest component that moves differently from its own (rigid components on one segment move
/// together) but for muscles passed over (ill-conditioned anchors), its weight is
/// ½ (1 - (d2 - d1) / band), and a vertex with a rigid such component well inside the band
/// blends.
#[test]
fn blend_partners_are_the_brute_force_nearest_differently_moving_components() {
    use sinew::anchor::{anchor_skin_with, AnchorOptions};
    let s = setup();
    let band = 0.05 * s.extent;
    let options = AnchorOptions {
        bones: None,
        blend_band: band,
    };
    let a = anchor_skin_with(&s.body, &s.packed, &s.frames, &s.points, options).unwrap();
    // Blending changes no vertex's own anchor.
    assert_eq!(a.anchors, s.anchoring.anchors);
    let rigid = s.body.rigids.len();
    let component_of = |anchor: &VertexAnchor| {
        if anchor.is_muscle() {
            rigid + s.packed.slices[anchor.index() as usize].muscle as usize
        } else {
            anchor.index() as usize
        }
    };
    let together = |p: usize, q: usize| {
        p == q || (p < rigid && q < rigid && s.body.rigids[p].segment == s.body.rigids[q].segment)
    };
    let tol = 1e-5 * s.extent as f64;
    let (mut blended, mut checked) = (0, 0);
    for (i, &x) in s.points.iter().enumerate() {
        if s.anchoring.report.reanchored.iter().any(|r| r.vertex == i) {
            continue; // re-anchored vertices do not blend
        }
        let d = brute_distances(&s.body, &s.rest, &s.frames, &s.packed, x);
        let c = a.component[i] as usize;
        let d1 = d[c];
        let (c2, d2) = d.iter().enumerate().filter(|&(k, _)| !together(c, k)).fold(
            (usize::MAX, f64::INFINITY),
            |b, (k, &dk)| if dk < b.1 { (k, dk) } else { b },
        );
        let w = a.blend_weights[i];
        if w > 0.0 {
            blended += 1;
            let partner = component_of(&a.blend_anchors[i]);
            assert!(
                !together(c, partner),
                "vertex {i}: partner {partner} moves with {c}"
            );
            // Only muscles (passed over) may be nearer than the partner.
            for (k, &dk) in d.iter().enumerate() {
                if !together(c, k) && dk < d[partner] - tol {
                    assert!(
                        k >= rigid,
                        "vertex {i}: rigid {k} at {dk} nearer than partner {partner} at {}",
                        d[partner]
                    );
                }
            }
            let want = 0.5 * (1.0 - (d[partner] - d1) / band as f64);
            assert!(
                (w as f64 - want).abs() < 1e-4,
                "vertex {i}: weight {w} vs {want}"
            );
        } else if d2 - d1 < 0.5 * band as f64 {
            // Well inside the band but no blend: every candidate there was a muscle.
            checked += 1;
            for (k, &dk) in d.iter().enumerate() {
                if !together(c, k) && dk - d1 < 0.5 * band as f64 - tol {
                    assert!(
                        k >= rigid,
                        "vertex {i}: rigid {k} inside the band refused ({c2})"
                    );
                }
            }
        }
    }
    assert!(blended > 50, "{blended} vertices blend");
    eprintln!("{blended} blended; {checked} had only ill-conditioned muscles inside the band");
}
