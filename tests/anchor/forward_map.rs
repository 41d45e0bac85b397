//! Anchors through the forward map: the rest pose gives the skin back, and rigid anchors move
//! rigidly with their segment.

use crate::support::{setup, v3};
use glam::Vec3;
use sinew::anchor::{amplification, MAX_AMPLIFICATION};
use sinew::body::Pose;
use sinew::cpu::forward_map::forward_map_vertex;
use sinew::layout::{SliceFrame, VertexAnchor};
use sinew::model::FrameInput;

#[test]
fn rest_pose_forward_map_gives_back_the_skin() {
    let s = setup();
    let a = &s.anchoring;
    let tol = 1e-6 * s.extent;
    let mut muscle_vertices = 0;
    let mut reanchored = 0;
    for (i, (anchor, x)) in a.anchors.iter().zip(&s.points).enumerate() {
        let p = v3(forward_map_vertex(
            &s.rest.component_world,
            &s.frames,
            anchor,
        ));
        assert!(
            (p - *x).length() <= tol,
            "vertex {i} ({anchor:?}): {p} vs {x}"
        );
        let c = a.component[i] as usize;
        if !anchor.is_muscle() && c >= s.body.rigids.len() {
            // Nearest to a muscle but held by a rigid component: only when reported.
            let r = a
                .report
                .reanchored
                .iter()
                .find(|r| r.vertex == i)
                .expect("reported");
            assert_eq!((r.muscle, r.component), (c, anchor.index() as usize));
            assert!(r.amplification > MAX_AMPLIFICATION);
            reanchored += 1;
        } else if c >= s.body.rigids.len() {
            // A muscle anchor names one of its muscle's sections (not its last slice), and is
            // well-conditioned.
            let g = &s.packed.muscles[c - s.body.rigids.len()];
            assert!(anchor.is_muscle());
            assert!(
                (g.slice_base..g.slice_base + g.slice_count - 1).contains(&anchor.index()),
                "{anchor:?}"
            );
            assert!(amplification(anchor.q) <= MAX_AMPLIFICATION, "{anchor:?}");
            muscle_vertices += 1;
        } else {
            assert_eq!(
                *anchor,
                VertexAnchor {
                    q: anchor.q,
                    code: c as u32
                }
            );
        }
        // The anchor point (nearest point of the component) is at the reported distance.
        let q = v3(forward_map_vertex(
            &s.rest.component_world,
            &s.frames,
            &a.surface[i],
        ));
        assert!(
            ((q - *x).length() - a.distance[i]).abs() <= 2.0 * tol,
            "vertex {i}: anchor point {q} at {} not {}",
            (q - *x).length(),
            a.distance[i]
        );
    }
    assert!(muscle_vertices > 100, "{muscle_vertices}");
    assert_eq!(reanchored, a.report.reanchored.len());
    eprintln!("{muscle_vertices} muscle anchors, {reanchored} reanchored");
}

#[test]
fn rigid_anchors_move_rigidly_with_their_segment() {
    let s = setup();
    let mut pose = Pose::rest(2);
    pose.angles[0] = Vec3::new(0.2, -0.3, 0.1);
    pose.angles[1] = Vec3::new(0.0, 0.4, -0.9);
    pose.translations[0] = Vec3::new(0.5, 0.1, -0.2);
    let posed = FrameInput::new(&s.body, &pose);
    let mut frames = vec![SliceFrame::default(); s.packed.slices.len()];
    sinew::cpu::slice_frames(
        &posed.segment_world,
        &s.packed.muscles,
        &s.packed.slices,
        &mut frames,
    );
    for (i, anchor) in s.anchoring.anchors.iter().enumerate() {
        if anchor.is_muscle() {
            continue;
        }
        let seg = s.body.rigids[anchor.index() as usize].segment;
        let motion =
            posed.segment_world[seg].to_affine() * s.rest.segment_world[seg].to_affine().inverse();
        let expect = motion.transform_point3(s.points[i]);
        let p = v3(forward_map_vertex(&posed.component_world, &frames, anchor));
        assert!(
            (p - expect).length() <= 4e-6 * s.extent,
            "vertex {i}: {p} vs {expect}"
        );
    }
}
