//! Single passes held to their own meaning: the forward map is the trilinear blend of the
//! corners, relaxation really moves the skin, early stop matches the CPU on both ping-pong
//! parities, the rest pose is a fixed point, and zero iterations return the anchors.

use sinew::body::Pose;
use sinew::conformance::{self, max_point_error};
use sinew::cpu;
use sinew::gpu::{Engine, RelaxRun};
use sinew::model::SkinParams;
use sinew::testgen::{random_body, RandomBodyOptions};

use crate::{ctx, default_model, poses, random_model};

/// The tri-affine evaluation (rewritten around the slice's mean for precision) is the same map
/// as blending the eight corners with trilinear weights, evaluated here in f64.
#[test]
fn forward_map_is_the_trilinear_blend_of_the_corners() {
    let model = random_model(51, 1500, SkinParams::default());
    let input = &poses(&model, 51, 1)[0];
    let p = &model.packed;
    let mut frames = vec![Default::default(); p.slices.len()];
    cpu::slice_frames(&input.segment_world, &p.muscles, &p.slices, &mut frames);
    let mut engine = Engine::new(ctx(), &model).unwrap();
    engine.run_forward_map(input, Some(&frames)).unwrap();
    let gpu = engine.read_anchors().unwrap();
    let mut muscle_anchors = 0;
    for (i, a) in model
        .anchors
        .iter()
        .enumerate()
        .filter(|(_, a)| a.is_muscle())
    {
        let k = a.index() as usize;
        let [s, t, u] = a.q.map(|x| x as f64);
        let w = [
            (1.0 - s) * (1.0 - t),
            (1.0 + s) * (1.0 - t),
            (1.0 - s) * (1.0 + t),
            (1.0 + s) * (1.0 + t),
        ]
        .map(|x| x / 4.0);
        let corner = |f: usize, c: usize, d: usize| frames[f].corners[c][d] as f64;
        let truth: Vec<f64> = (0..3)
            .map(|d| {
                (0..4)
                    .map(|c| w[c] * ((1.0 - u) * corner(k, c, d) + u * corner(k + 1, c, d)))
                    .sum()
            })
            .collect();
        // f32 evaluation of a map whose weights reach |s t| / 4: the error scales with them.
        let tol = 1e-6 * (1.0 + s.abs() * t.abs() + s.abs() + t.abs()) * (1.0 + u.abs());
        for d in 0..3 {
            assert!(
                (gpu[i][d] as f64 - truth[d]).abs() <= tol,
                "vertex {i} axis {d}: {} vs {} (q {:?})",
                gpu[i][d],
                truth[d],
                a.q
            );
        }
        muscle_anchors += 1;
    }
    assert!(muscle_anchors > 50, "{muscle_anchors} muscle anchors");
}

#[test]
fn relax_really_moves_the_skin() {
    // The relax comparison is only meaningful if relaxation does work: from posed anchors the
    // springs move vertices by far more than the conformance bound.
    let model = random_model(61, 3000, SkinParams::default());
    let input = &poses(&model, 61, 1)[0];
    let out = cpu::frame(&model, input, Some(64)).expect("CPU frame");
    let moved = max_point_error(&out.anchors, &out.positions);
    let bound = conformance::RELAX_BOUND * model.skin.extent() as f64;
    assert!(
        moved > 100.0 * bound,
        "relaxation moved at most {moved}, bound {bound}"
    );
    let mut engine = Engine::new(ctx(), &model).unwrap();
    engine.frame_with(input, RelaxRun::exactly(64)).unwrap();
    let gpu = engine.read_back().unwrap();
    assert_eq!(gpu.relax.iterations, 64);
    assert!(!gpu.relax.converged);
    assert!(max_point_error(&gpu.positions, &out.positions) <= bound);
}

/// The convergence check on the GPU stops where the CPU stops, on both ping-pong parities (an
/// early stop on the odd one leaves the result in the scratch buffer until finalize copies it).
/// Both sides relax from the same anchors; a whole frame then stops with a consistent result.
#[test]
fn early_stop_matches_the_cpu_on_both_parities() {
    let mut seen_odd = false;
    let mut seen_even = false;
    for (seed, tolerance, check_every, iterations) in [
        (71u64, 1e-3f32, 3u32, 63u32),
        (72, 1e-3, 8, 64),
        (73, 3e-3, 5, 61),
        (74, 1e-2, 1, 40),
        (75, 1e-4, 7, 64),
    ] {
        let params = SkinParams {
            tolerance,
            check_every,
            iterations,
            ..SkinParams::default()
        };
        let model = random_model(seed, 2500, params);
        let input = &poses(&model, seed, 1)[0];
        let extent = model.skin.extent() as f64;
        let want = cpu::frame(&model, input, None).expect("CPU frame");
        let mut engine = Engine::new(ctx(), &model).unwrap();
        engine.run_relax(&want.anchors, engine.schedule()).unwrap();
        let got = engine.read_back().unwrap();
        assert_eq!(
            (got.relax.iterations, got.relax.converged),
            (want.relax.iterations, want.relax.converged),
            "seed {seed}"
        );
        // A step is the difference of two iterates, each within the relax bound of the CPU's.
        let step_bound = 2.0 * conformance::RELAX_BOUND * extent;
        assert!(
            ((got.relax.residual - want.relax.residual) as f64).abs() <= step_bound,
            "seed {seed}: residual {} vs {}",
            got.relax.residual,
            want.relax.residual
        );
        let err = max_point_error(&got.positions, &want.positions);
        assert!(
            err <= conformance::RELAX_BOUND * extent,
            "seed {seed}: {err}"
        );
        if got.relax.converged && got.relax.iterations < iterations {
            if (iterations - got.relax.iterations) % 2 == 1 {
                seen_odd = true;
            } else {
                seen_even = true;
            }
        }
        eprintln!(
            "seed {seed}: stopped after {} of {iterations} (converged {})",
            got.relax.iterations, got.relax.converged
        );

        // A whole frame under the same schedule: its normals are those of its final positions
        // (not of a buffer another iteration left behind), and its positions are the relaxation
        // of its own anchors for the iterations it reports.
        engine.frame(input).unwrap();
        let frame = engine.read_back().unwrap();
        assert!(frame.relax.iterations <= iterations && frame.relax.iterations > 0);
        let mut nn = vec![[0.0f32; 4]; model.vertex_count()];
        let s = &model.skin;
        cpu::normals(
            &frame.positions,
            &s.triangles,
            &s.triangle_offsets,
            &s.vertex_triangles,
            &mut nn,
        );
        let (angle, compared) =
            conformance::normal_error(&model, &frame.positions, &nn, &frame.normals);
        assert!(
            angle <= conformance::NORMALS_BOUND_RAD && compared > model.vertex_count() / 2,
            "seed {seed}: normals off by {angle} rad"
        );
        let anchors = engine.read_anchors().unwrap();
        let again = conformance::relax_exactly(&model, &anchors, frame.relax.iterations);
        assert!(
            max_point_error(&again, &frame.positions) <= conformance::RELAX_BOUND * extent,
            "seed {seed}"
        );
    }
    assert!(
        seen_odd && seen_even,
        "both parities of an early stop were exercised (odd {seen_odd}, even {seen_even})"
    );
}

/// SPEC §5.4: at the rest pose (prestretch 0) the rest skin is a fixed point.
#[test]
fn rest_pose_is_a_fixed_point() {
    // Bones and stuffing: the output equals the input skin to float precision.
    let (body, skin) = random_body(&RandomBodyOptions {
        seed: 81,
        target_vertices: 4000,
        muscles: false,
        ..RandomBodyOptions::default()
    });
    let model = default_model(body, skin);
    let input = model.frame_input(&Pose::rest(model.body.skeleton.len()));
    let mut engine = Engine::new(ctx(), &model).unwrap();
    engine.frame(&input).unwrap();
    let got = engine.read_back().unwrap();
    let extent = model.skin.extent() as f64;
    let moved = max_point_error(&got.positions, &model.rest_positions);
    assert!(
        moved <= 1e-6 * extent,
        "the rest pose moved the skin by {moved} (extent {extent})"
    );
    let want = cpu::frame(&model, &input, None).expect("CPU frame");
    eprintln!(
        "rest pose: GPU {} iterations (residual {:e}), CPU {} ({:e}), threshold {:e}",
        got.relax.iterations,
        got.relax.residual,
        want.relax.iterations,
        want.relax.residual,
        model.relax_params.step_threshold
    );
    assert_eq!(
        (got.relax.iterations, got.relax.converged),
        (want.relax.iterations, want.relax.converged)
    );

    // With muscles: relaxation adds nothing beyond where the anchors themselves land.
    let model = random_model(82, 4000, SkinParams::default());
    let extent = model.skin.extent() as f64;
    let input = model.frame_input(&Pose::rest(model.body.skeleton.len()));
    let mut engine = Engine::new(ctx(), &model).unwrap();
    engine.frame(&input).unwrap();
    let got = engine.read_back().unwrap();
    let anchors_off = max_point_error(&engine.read_anchors().unwrap(), &model.rest_positions);
    let moved = max_point_error(&got.positions, &model.rest_positions);
    assert!(
        moved <= anchors_off + 1e-6 * extent,
        "moved {moved}; the anchors are {anchors_off} off the rest skin"
    );
}

#[test]
fn zero_iterations_return_the_anchors() {
    let model = random_model(91, 1000, SkinParams::default());
    let input = &poses(&model, 91, 1)[0];
    let mut engine = Engine::new(ctx(), &model).unwrap();
    engine.frame_with(input, RelaxRun::exactly(0)).unwrap();
    let got = engine.read_back().unwrap();
    let anchors = engine.read_anchors().unwrap();
    assert_eq!(got.positions, anchors);
    assert_eq!((got.relax.iterations, got.relax.residual), (0, 0.0));
    // ... and those are the forward map of the GPU's own slice frames.
    let frames = engine.read_slice_frames().unwrap();
    let mut want = vec![[0.0f32; 4]; model.vertex_count()];
    cpu::model_forward_map(&model, input, &frames, &mut want);
    assert!(
        max_point_error(&anchors, &want)
            <= conformance::FORWARD_MAP_BOUND * model.skin.extent() as f64
    );
}
