//! Times the relaxation alone on the paper-size skin (`testgen::random_body` seed 3, ~2k
//! vertices) on the GPU, for 1 and for 129 iterations (best of 15 each); the difference over
//! 128 is one relax dispatch. benches/RESULTS.md used it, with `shaders/relax.wgsl` cut down by
//! hand, to find where lavapipe's time goes. `SINEW_RELAX_PATCHES=on` times the patched
//! relaxation instead.
//!
//! `WGPU_BACKEND=vulkan WGPU_ADAPTER_NAME=llvmpipe cargo run --release --example relax_probe`
use sinew::anchor::build_model;
use sinew::gpu::{Engine, GpuContext, RelaxRun};
use sinew::model::SkinParams;
use std::time::Instant;

fn main() {
    let (body, skin) = sinew::testgen::random_body(&sinew::testgen::RandomBodyOptions {
        seed: 3,
        target_vertices: 2000,
        ..Default::default()
    });
    let (model, _) = build_model(body, skin, SkinParams::default(), Default::default()).unwrap();
    let ctx = GpuContext::new().unwrap();
    println!(
        "max_compute_workgroup_storage_size {}",
        ctx.limits().max_compute_workgroup_storage_size
    );
    let mut engine = Engine::new(&ctx, &model).unwrap();
    let anchors = model.rest_positions.clone();
    for n in [1u32, 129] {
        let mut best = f64::MAX;
        for _ in 0..15 {
            let t = Instant::now();
            engine.run_relax(&anchors, RelaxRun::exactly(n)).unwrap();
            engine.wait().unwrap();
            best = best.min(t.elapsed().as_secs_f64());
        }
        println!("{n} iterations: {:.3} ms", best * 1e3);
    }
}
