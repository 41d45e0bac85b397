//! When the plain nearest component does not hold a vertex: a flat muscle falls back to its
//! origin bone, skin beside a needle-thin muscle end goes to a bone the muscle spans, and a
//! `BoneRestriction` limits which bones may hold which vertices.

use crate::support::{arm, ellipsoid, segment, two_bones_and_fat, v3};
use glam::{Quat, Vec3};
use sinew::anchor::{amplification, anchor_skin, rest_slice_frames};
use sinew::body::{Body, Muscle, Pose, Skeleton, TissueKind};
use sinew::cpu::forward_map::forward_map_vertex;
use sinew::model::{FrameInput, PackedMuscles};

#[test]
fn a_flat_muscle_falls_back_to_its_origin_bone() {
    let mut body = arm();
    // Zero thickness: every section's map is singular across the muscle, so Newton cannot run.
    body.muscles[0].scale = vec![[1.0, 0.0]; body.muscles[0].slices];
    let packed = PackedMuscles::new(&body);
    let frames = rest_slice_frames(&body, &packed);
    let mid = &packed.frames_of(0, &frames)[3];
    let x = v3(mid.center) + v3(mid.y_axis) * 0.002 + v3(mid.x_axis) * 0.01;
    let a = anchor_skin(&body, &packed, &frames, &[x]).unwrap();
    assert_eq!(a.component[0], 5, "the flat muscle is nearest");
    let f = &a.report.failures;
    assert_eq!(f.len(), 1, "{f:?}");
    assert_eq!((f[0].vertex, f[0].component), (0, 5));
    assert!(
        f[0].error > 0.0 && f[0].fallback.contains("humerus"),
        "{f:?}"
    );
    assert_eq!(a.anchors[0].code, 0, "rigid on bone 0, the origin bone");
    let rest = FrameInput::new(&body, &Pose::rest(2));
    let p = v3(forward_map_vertex(
        &rest.component_world,
        &frames,
        &a.anchors[0],
    ));
    assert!((p - x).length() < 1e-6, "{p} vs {x}");
}

#[test]
fn skin_beside_a_needle_thin_muscle_end_goes_to_the_nearest_bone_the_muscle_spans() {
    // Two small spheres 1 apart on two segments; a muscle from floating points off the first
    // to points off the second that are only 0.0004 apart, so its last slice is a needle.
    // A third sphere on a third segment lies nearer to the skin beside the needle than either
    // end bone: the skin must still go to the muscle's own bone (b), not across to c.
    let segments = vec![
        segment("a", None, Vec3::ZERO, Quat::IDENTITY),
        segment("b", Some(0), Vec3::X, Quat::IDENTITY),
        segment("c", Some(0), Vec3::new(0.8, 0.15, 0.0), Quat::IDENTITY),
    ];
    let sphere = |name: &str, seg: usize| {
        ellipsoid(
            name,
            TissueKind::Bone,
            seg,
            Vec3::ZERO,
            Quat::IDENTITY,
            Vec3::splat(0.05),
        )
    };
    let mut body = Body {
        skeleton: Skeleton { segments },
        rigids: vec![sphere("a", 0), sphere("b", 1), sphere("c", 2)],
        bone_count: 3,
        muscles: vec![],
    };
    let o = [
        body.attachment(0, Vec3::new(4.0, 0.0, 0.2)),
        body.attachment(0, Vec3::new(4.0, 0.0, -0.2)),
    ];
    let i = [
        body.attachment(1, Vec3::new(-4.0, 0.0, 0.004)),
        body.attachment(1, Vec3::new(-4.0, 0.0, -0.004)),
    ];
    body.muscles.push(Muscle::new("needle", o, i, 0.1));
    let packed = PackedMuscles::new(&body);
    let frames = rest_slice_frames(&body, &packed);
    // Beside the needle, just before its end, and beside its fat belly.
    let points = [Vec3::new(0.7995, 0.02, 0.0), Vec3::new(0.5, 0.04, 0.0)];
    let a = anchor_skin(&body, &packed, &frames, &points).unwrap();
    assert_eq!(a.component, [3, 3], "the muscle is nearest to both");
    // Sphere c is the nearest rigid component to the skin beside the needle (0.08 against
    // 0.15 to b), but the muscle does not span its segment.
    let to_sphere = |c: Vec3| (points[0] - c).length() - 0.05;
    assert!(to_sphere(Vec3::new(0.8, 0.15, 0.0)) < 0.6 * to_sphere(Vec3::X));
    let r = &a.report.reanchored;
    assert_eq!(r.len(), 1, "{r:?}");
    assert_eq!((r[0].vertex, r[0].muscle, r[0].component), (0, 3, 1));
    // t = 0.02 / b, b = 0.6 x the radius there (about 3.3e-4): about 100.
    assert!(
        r[0].amplification > 60.0 && r[0].amplification < 200.0,
        "{r:?}"
    );
    assert_eq!(a.anchors[0].code, 1, "rigid on sphere b");
    assert!(
        a.anchors[1].is_muscle() && amplification(a.anchors[1].q) < 4.0,
        "{:?}",
        a.anchors[1]
    );
    let rest = FrameInput::new(&body, &Pose::rest(3));
    for (anchor, x) in a.anchors.iter().zip(&points) {
        assert!(
            (v3(forward_map_vertex(&rest.component_world, &frames, anchor)) - *x).length() < 1e-6
        );
    }
    assert!(a.report.failures.is_empty());
}

/// `BoneRestriction`: a bone holds only the vertices it is allowed; stuffing holds any; a vertex
/// that may use nothing uses the nearest of everything.
#[test]
fn bones_hold_only_the_skin_they_are_allowed() {
    use sinew::anchor::{anchor_skin_with, AnchorOptions, BoneRestriction};
    let restricted = |body: &Body, packed, frames, points: &[Vec3], r| {
        anchor_skin_with(
            body,
            packed,
            frames,
            points,
            AnchorOptions {
                bones: Some(r),
                blend_band: 0.0,
            },
        )
    };
    // Bones on segments a (at 0) and b (at x = 1), stuffing on a at x = 3; segment c has none.
    let body = two_bones_and_fat(Vec3::new(3.0, 0.0, 0.0), true);
    let packed = PackedMuscles::new(&body);
    let frames = rest_slice_frames(&body, &packed);
    // Nearest bone_a (0.2 away); bone_b 0.6 away; the stuffing 2.6 away.
    let near_a = Vec3::new(0.3, 0.0, 0.0);
    // Nearest the stuffing (0.2), then bone_b (1.6), then bone_a (2.6).
    let near_fat = Vec3::new(2.7, 0.0, 0.0);
    let points = [near_a, near_a, near_a, near_fat, near_fat];
    let lists = [
        vec![],  // any bone: bone_a
        vec![1], // only b's bone: bone_b
        vec![2], // only c's, which has no bone: the stuffing, the nearest it may use
        vec![1], // stuffing is always open: the stuffing
        vec![0], // a's bone is allowed but farther than the stuffing: the stuffing
    ];
    let r = BoneRestriction::from_lists(&lists);
    let a = restricted(&body, &packed, &frames, &points, &r).unwrap();
    assert_eq!(a.component, [0, 1, 2, 2, 2]);
    for (i, d) in [0.2f32, 0.6, 2.6, 0.2, 0.2].iter().enumerate() {
        assert!(
            (a.distance[i] - d).abs() < 1e-5,
            "vertex {i}: {}",
            a.distance[i]
        );
    }
    // Without the stuffing, a vertex allowed only c's (absent) bone may use nothing: it falls
    // back to the nearest of all.
    let mut bones_only = body.clone();
    bones_only.rigids.pop();
    let packed = PackedMuscles::new(&bones_only);
    let frames = rest_slice_frames(&bones_only, &packed);
    let r = BoneRestriction::from_lists(&[vec![2], vec![1]]);
    let a = restricted(&bones_only, &packed, &frames, &[near_a, near_a], &r).unwrap();
    assert_eq!(a.component, [0, 1]);
    // A restriction for another skin is refused, not indexed out of bounds.
    let r = BoneRestriction::from_lists(&[vec![1]]);
    let e = restricted(&bones_only, &packed, &frames, &[near_a, near_a], &r);
    assert!(e
        .unwrap_err()
        .to_string()
        .contains("1 vertices on a skin of 2"));
}
