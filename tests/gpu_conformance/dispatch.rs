//! How the engine lays out its work, with no change to the frames: no history between
//! frames, the 2D dispatch grid, springs split over several bindings, and several relax
//! iterations per dispatch.

use sinew::conformance::{self, max_point_error};
use sinew::cpu;
use sinew::gpu::{BufferLimits, Engine, EngineOptions, RelaxRun};
use sinew::model::{FrameInput, SkinParams};

use crate::{ctx, poses, random_model};

/// No history between frames: A, B, A gives the first A's bits again; and so does a new engine.
#[test]
fn frames_are_independent_and_bit_identical() {
    let model = random_model(101, 3000, SkinParams::default());
    let inputs = poses(&model, 101, 2);
    let mut engine = Engine::new(ctx(), &model).unwrap();
    let run = |engine: &mut Engine, input: &FrameInput| {
        engine.frame(input).unwrap();
        engine.read_back().unwrap()
    };
    let a = run(&mut engine, &inputs[0]);
    let b = run(&mut engine, &inputs[1]);
    let a2 = run(&mut engine, &inputs[0]);
    let a3 = run(&mut Engine::new(ctx(), &model).unwrap(), &inputs[0]);
    assert_ne!(a.positions, b.positions);
    for other in [&a2, &a3] {
        assert_eq!(
            bytemuck::cast_slice::<_, u32>(&a.positions),
            bytemuck::cast_slice::<_, u32>(&other.positions)
        );
        assert_eq!(
            bytemuck::cast_slice::<_, u32>(&a.normals),
            bytemuck::cast_slice::<_, u32>(&other.normals)
        );
        assert_eq!(
            (a.relax.iterations, a.relax.residual.to_bits()),
            (other.relax.iterations, other.relax.residual.to_bits())
        );
    }
}

/// With at most 8 workgroups per dimension the per-vertex passes run on a 2D grid.
#[test]
fn two_dimensional_dispatch_grid() {
    let model = random_model(111, 1500, SkinParams::default());
    let options = EngineOptions {
        max_workgroups_per_dimension: Some(8),
        ..EngineOptions::default()
    };
    let inputs = poses(&model, 111, 1);
    let mut engine = Engine::with_options(ctx(), &model, &options).unwrap();
    let (x, y) = engine.vertex_grid();
    assert!(
        x == 8 && y > 1 && (x * y * sinew::layout::WORKGROUP_SIZE) as usize >= model.vertex_count(),
        "grid {x} x {y}"
    );
    engine
        .frame_with(&inputs[0], RelaxRun::exactly(conformance::RELAX_ITERATIONS))
        .unwrap();
    let got = engine.read_back().unwrap();
    let mut plain = Engine::new(ctx(), &model).unwrap();
    plain
        .frame_with(&inputs[0], RelaxRun::exactly(conformance::RELAX_ITERATIONS))
        .unwrap();
    let want = plain.read_back().unwrap();
    assert_eq!(
        (&got.positions, &got.normals, got.relax.iterations),
        (&want.positions, &want.normals, want.relax.iterations),
        "the same bits on either grid"
    );
    // And early stop (whose finalize grid the control pass writes) on the 2D grid.
    let params = SkinParams {
        tolerance: 1e-3,
        check_every: 3,
        ..SkinParams::default()
    };
    let model = random_model(111, 1500, params);
    let mut engine = Engine::with_options(ctx(), &model, &options).unwrap();
    let want = cpu::frame(&model, &inputs[0], None).expect("CPU frame");
    engine.run_relax(&want.anchors, engine.schedule()).unwrap();
    let got = engine.read_back().unwrap();
    assert!(
        got.relax.converged && got.relax.iterations < model.params.iterations,
        "{}",
        got.relax.iterations
    );
    assert_eq!(got.relax.iterations, want.relax.iterations);
    assert!(
        max_point_error(&got.positions, &want.positions)
            <= conformance::RELAX_BOUND * model.skin.extent() as f64
    );
}

/// Springs past one storage binding (issue 14 point 3): with a binding limit that holds every
/// other buffer but not the springs, they are split into several buffers, each iteration
/// dispatches once per chunk, and every frame is the unchunked engine's bit for bit (also with
/// an early stop, and with the 2D dispatch grid).
#[test]
fn springs_past_one_binding_are_split_and_change_nothing() {
    let model = random_model(122, 3000, SkinParams::default());
    let v = model.vertex_count() as u64;
    let others = [
        16 * v,
        12 * model.skin.triangles.len() as u64,
        4 * model.skin.vertex_triangles.len() as u64,
        48 * model.body.rigids.len() as u64,
    ];
    let limit = others.into_iter().max().unwrap().next_multiple_of(256);
    let spring_bytes = 12 * sinew::cpu::relax::SpringBlocks::entries(model.spring_offsets()) as u64;
    assert!(
        spring_bytes > 2 * limit,
        "{spring_bytes} bytes of springs, limit {limit}"
    );
    let inputs = poses(&model, 122, 2);
    for max_workgroups in [None, Some(8)] {
        let options = |limits| EngineOptions {
            limits,
            max_workgroups_per_dimension: max_workgroups,
            ..EngineOptions::default()
        };
        let mut whole = Engine::with_options(ctx(), &model, &options(None)).unwrap();
        let small = BufferLimits {
            max_storage_buffer_binding_size: limit,
            max_buffer_size: 1 << 30,
        };
        let mut split = Engine::with_options(ctx(), &model, &options(Some(small))).unwrap();
        assert_eq!(whole.spring_chunk_count(), 1);
        let chunks = split.spring_chunk_count();
        assert!(
            chunks as u64 >= spring_bytes.div_ceil(limit),
            "{chunks} chunks for {spring_bytes} bytes in bindings of {limit}"
        );
        for input in &inputs {
            for run in [RelaxRun::exactly(9), whole.schedule()] {
                whole.frame_with(input, run).unwrap();
                split.frame_with(input, run).unwrap();
                let (a, b) = (whole.read_back().unwrap(), split.read_back().unwrap());
                assert_eq!(a.positions, b.positions, "{chunks} chunks, {run:?}");
                assert_eq!(
                    (a.relax.iterations, a.relax.residual),
                    (b.relax.iterations, b.relax.residual)
                );
            }
        }
        eprintln!("springs: {spring_bytes} bytes in {chunks} buffers of at most {limit}; frames equal bit for bit");
    }
}

/// Several iterations per dispatch (`relax_patch.wgsl`) give the frames of one iteration per
/// dispatch and of the CPU reference within the relax bound, on skins of one patch (all 64
/// iterations in one dispatch; the paper's size fits one patch on lavapipe's 32 KiB) and on
/// skins of many patches (three per dispatch), with the model's early-stopping schedule and
/// with exactly 64 iterations, and with the per-vertex passes on a 2D dispatch grid.
#[test]
fn several_iterations_per_dispatch_are_the_plain_iterations() {
    for (seed, vertices, max_workgroups) in [
        (141u64, 400usize, None),
        (142, 2000, None),
        (144, 9000, None),
        (143, 16000, Some(16)),
    ] {
        let model = random_model(seed, vertices, SkinParams::default());
        let bound = conformance::RELAX_BOUND * model.skin.extent() as f64;
        let options = |patches| EngineOptions {
            relax_patches: Some(patches),
            max_workgroups_per_dimension: max_workgroups,
            ..EngineOptions::default()
        };
        let mut plain = Engine::with_options(ctx(), &model, &options(false)).unwrap();
        let mut patched = Engine::with_options(ctx(), &model, &options(true)).unwrap();
        let capacity = sinew::gpu::pipelines::Pipelines::patch_capacity(&ctx().device);
        let whole = model.vertex_count() <= capacity;
        for run in [RelaxRun::exactly(64), patched.schedule()] {
            let (patches, dispatches) = patched.relax_patches(&run);
            assert!(patches >= 1, "seed {seed}: a patch plan");
            assert_eq!(whole, patches == 1);
            let (none, plain_dispatches) = plain.relax_patches(&run);
            assert_eq!(none, 0);
            assert_eq!(plain_dispatches.len(), run.iterations as usize);
            let k = dispatches.iter().map(|d| d.count).max().unwrap_or(0);
            if run == RelaxRun::exactly(64) {
                // A one-patch skin: all 64 iterations in one dispatch that measures its step.
                if whole {
                    assert_eq!(dispatches.len(), 1, "seed {seed}");
                    assert!(dispatches[0].step && dispatches[0].count == 64);
                } else {
                    assert_eq!(k, 3, "seed {seed}: iterations per dispatch");
                }
            }
            for input in &poses(&model, seed, 2) {
                plain.frame_with(input, run).unwrap();
                patched.frame_with(input, run).unwrap();
                let (a, b) = (plain.read_back().unwrap(), patched.read_back().unwrap());
                let err = max_point_error(&a.positions, &b.positions);
                assert!(
                    err <= bound,
                    "seed {seed} {run:?}: patched vs plain {err:e}"
                );
                assert_eq!(
                    a.relax.iterations, b.relax.iterations,
                    "seed {seed} {run:?}"
                );
                // The step measured inside the patch is the residual pass's, bit for bit.
                assert_eq!(
                    a.relax.residual.to_bits(),
                    b.relax.residual.to_bits(),
                    "seed {seed} {run:?}"
                );
                assert_eq!(a.relax.converged, b.relax.converged);
                eprintln!("seed {seed}, {patches} patches, {k} iterations per dispatch, {run:?}: patched vs plain {err:.2e} (bound {bound:.2e})");
                if run == RelaxRun::exactly(64) {
                    let cpu = cpu::frame(&model, input, Some(64))
                        .expect("CPU frame")
                        .positions;
                    let err = max_point_error(&cpu, &b.positions);
                    assert!(err <= bound, "seed {seed}: patched vs CPU {err:e}");
                }
            }
        }
    }
}
