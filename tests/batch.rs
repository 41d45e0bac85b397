//! Many poses per submit (`Engine::frames`, `sinew deform --batch N`): every pose of a batch is
//! the frame `Engine::frame_with` gives for it alone, bit for bit, whether the batch is one
//! submit or split by the read-back budget; and the batched `deform` writes the same files.
//!
//! GPU tests: they FAIL, never skip, when no adapter is found (run with
//! `WGPU_BACKEND=vulkan WGPU_ADAPTER_NAME=llvmpipe` on a machine without a GPU).

use sinew::anchor::build_model;
use sinew::gpu::{Engine, EngineOptions, GpuContext, RelaxRun};
use sinew::model::{FrameInput, Model, SkinParams};
use sinew::testgen::{random_body, random_pose, RandomBodyOptions};

fn ctx() -> GpuContext {
    GpuContext::new().unwrap_or_else(|e| panic!("GPU tests need an adapter: {e}"))
}

/// A random body with muscles and stuffing, the volume term on, early stop on.
fn model() -> Model {
    let (body, skin) = random_body(&RandomBodyOptions {
        seed: 7,
        target_vertices: 3000,
        ..RandomBodyOptions::default()
    });
    let params = SkinParams {
        iterations: 48,
        check_every: 8,
        volume_projections: 2,
        ..SkinParams::default()
    };
    build_model(body, skin, params, Default::default())
        .unwrap()
        .0
}

/// Poses of different strength, so that the early stop ends them after different counts.
fn poses(model: &Model, count: usize) -> Vec<FrameInput> {
    (0..count)
        .map(|k| {
            model.frame_input(&random_pose(
                &model.body,
                100 + k as u64,
                [0.0, 0.3, 1.2][k % 3],
            ))
        })
        .collect()
}

fn bits(v: &[[f32; 4]]) -> Vec<[u32; 4]> {
    v.iter().map(|p| p.map(f32::to_bits)).collect()
}

#[test]
fn every_pose_of_a_batch_is_its_frame_alone_bit_for_bit() {
    let ctx = ctx();
    let model = model();
    let inputs = poses(&model, 7);
    let mut single = Engine::new(&ctx, &model).unwrap();
    let alone: Vec<_> = inputs
        .iter()
        .map(|input| {
            single.frame(input).unwrap();
            let frame = single.read_back().unwrap();
            // The one mapping of a frame holds what the per-buffer reads find.
            assert!(bits(&frame.anchors) == bits(&single.read_anchors().unwrap()));
            assert!(frame.slice_frames == single.read_slice_frames().unwrap());
            frame
        })
        .collect();
    let iterations: Vec<u32> = alone.iter().map(|a| a.relax.iterations).collect();
    assert!(
        iterations.iter().any(|&n| n != iterations[0]),
        "the poses stop after different iteration counts: {iterations:?}"
    );

    // One submit, and the same batch split into submits of two poses (48 bytes per vertex and
    // pose read back, plus the slice frames and the control state).
    let slice_bytes = std::mem::size_of::<sinew::layout::SliceFrame>() * model.packed.slices.len();
    let pose_bytes = 48 * model.vertex_count() as u64 + slice_bytes as u64 + 48;
    for (budget, what) in [(None, "one submit"), (Some(2 * pose_bytes), "split by two")] {
        let mut batched = Engine::with_options(
            &ctx,
            &model,
            &EngineOptions {
                readback_budget_bytes: budget,
                ..EngineOptions::default()
            },
        )
        .unwrap();
        let frames = batched.frames(&inputs).unwrap();
        assert_eq!(frames.len(), inputs.len(), "{what}");
        for (k, (f, r)) in frames.iter().zip(&alone).enumerate() {
            assert_eq!(f.relax.iterations, r.relax.iterations, "{what}: pose {k}");
            assert_eq!(f.relax.converged, r.relax.converged, "{what}: pose {k}");
            assert_eq!(
                f.relax.residual.to_bits(),
                r.relax.residual.to_bits(),
                "{what}: pose {k}"
            );
            for (name, batch, own) in [
                ("positions", &f.positions, &r.positions),
                ("normals", &f.normals, &r.normals),
                ("anchors", &f.anchors, &r.anchors),
            ] {
                assert!(bits(batch) == bits(own), "{what}: pose {k} {name}");
            }
            assert!(
                !f.slice_frames.is_empty()
                    && bytemuck::cast_slice::<_, u32>(&f.slice_frames)
                        == bytemuck::cast_slice::<_, u32>(&r.slice_frames),
                "{what}: pose {k} slice frames"
            );
            assert_eq!(f.pass_ms, None, "{what}: no pass times in a batch");
        }
    }

    // A fixed schedule too, and against the CPU reference.
    let run = RelaxRun::exactly(16);
    let frames = single.frames_with(&inputs[..3], run).unwrap();
    let mut exact = model.clone();
    exact.relax_params.step_threshold = 0.0;
    for (k, (f, input)) in frames.iter().zip(&inputs).enumerate() {
        let cpu = sinew::cpu::frame(&exact, input, Some(16)).expect("CPU frame");
        assert_eq!(f.relax.iterations, 16);
        let worst = sinew::conformance::max_point_error(&f.positions, &cpu.positions);
        let extent = model.skin.extent() as f64;
        assert!(
            worst <= 1e-5 * extent,
            "pose {k}: batch vs CPU {worst} (extent {extent})"
        );
    }
}

#[test]
fn a_bad_pose_in_a_batch_is_named() {
    let ctx = ctx();
    let model = model();
    let mut inputs = poses(&model, 3);
    inputs[2].segment_world.pop();
    let mut engine = Engine::new(&ctx, &model).unwrap();
    let e = engine.frames(&inputs).unwrap_err().to_string();
    assert!(
        e.contains("batch pose 2") && e.contains("segments"),
        "the error names the pose and what is wrong: {e}"
    );
}

/// `sinew deform --batch 3` on the GPU writes the same frame files as one frame per submit
/// (7 frames: two full batches and a last one of one pose), and `--batch 0` is refused.
#[test]
fn deform_batch_writes_the_same_frames() {
    let rig = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/rig/example.json");
    let dir = std::env::temp_dir().join(format!("sinew-batch-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let run = |batch: &str, out: &std::path::Path| {
        std::process::Command::new(env!("CARGO_BIN_EXE_sinew"))
            .args([
                "deform",
                rig.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ])
            .args(["--frames", "0..7", "--backend", "gpu", "--batch", batch])
            .output()
            .unwrap()
    };
    let (one, three) = (dir.join("one"), dir.join("three"));
    for (batch, out) in [("1", &one), ("3", &three)] {
        let o = run(batch, out);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    for k in 0..7 {
        let name = format!("frames/{k:04}.obj");
        let a = std::fs::read(one.join(&name)).unwrap();
        let b = std::fs::read(three.join(&name)).unwrap();
        assert!(a == b, "{name} differs between --batch 1 and --batch 3");
    }
    assert!(!one.join("frames/0007.obj").exists());
    let o = run("0", &dir.join("zero"));
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--batch"));
    let _ = std::fs::remove_dir_all(&dir);
}
