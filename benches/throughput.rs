//! Criterion benches for SPEC §9 B0–B3 and B5 (B4 is `benches/anchoring.rs`); `sinew bench`
//! runs the same measurements as one report with the ratios worked out.
//!
//! - `b0_stream`: STREAM copy and triad on all cores; throughput in bytes, so criterion prints
//!   the machine's GB/s beside the relaxation's effective GB/s below.
//! - `b1_relax/{cpu,gpu}/N`: relaxation of the horse midpoint-subdivided to about N vertices,
//!   `ITERATIONS` Jacobi iterations per sample; throughput in bytes moved
//!   (`sinew::bench::bytes_per_vertex_iteration`), so the GB/s criterion prints is the effective
//!   bandwidth. B5 (scaling) is the time per element across N.
//! - `b2_overhead`: on a ~2k-vertex skin, one submit with 1 vs 65 relax dispatches (the
//!   difference / 64 is the cost of a dispatch), and an empty submit.
//! - `b3_frame`: a whole frame of a ~2k-vertex random body (slice frames, forward map, 64
//!   iterations, normals) on the GPU with and without read-back, and on the CPU.
//!
//! GPU groups run when an adapter opens (`WGPU_BACKEND=vulkan WGPU_ADAPTER_NAME=llvmpipe` for
//! lavapipe). With `CI` set, every group shrinks to a smoke run on a small skin.
//!
//! `cargo bench --bench throughput`
#![expect(
    missing_docs,
    reason = "criterion_group! writes an undocumented `pub fn` per group"
)]

use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkGroup, Criterion, Throughput};
use sinew::anchor::build_model;
use sinew::bench::{bytes_per_vertex_iteration, meshes, relax_only_model, stream};
use sinew::gpu::{Engine, GpuContext, RelaxRun};
use sinew::model::SkinParams;
use sinew::testgen::{random_body, random_pose, RandomBodyOptions};

const ITERATIONS: u32 = 16;

fn smoke() -> bool {
    std::env::var_os("CI").is_some()
}

fn configure<M: criterion::measurement::Measurement>(g: &mut BenchmarkGroup<'_, M>) {
    g.sample_size(10);
    if smoke() {
        g.warm_up_time(Duration::from_millis(200));
        g.measurement_time(Duration::from_millis(500));
    } else {
        g.warm_up_time(Duration::from_secs(1));
        g.measurement_time(Duration::from_secs(4));
    }
}

fn gpu() -> Option<GpuContext> {
    match GpuContext::new() {
        Ok(c) => {
            eprintln!("B0 adapter: {}", c.summary());
            let l = c.limits();
            eprintln!(
                "B0 limits: max_storage_buffer_binding_size {}, max_compute_workgroups_per_dimension {}, max_compute_invocations_per_workgroup {}",
                l.max_storage_buffer_binding_size, l.max_compute_workgroups_per_dimension, l.max_compute_invocations_per_workgroup
            );
            Some(c)
        }
        Err(e) => {
            eprintln!("B0 adapter: none ({e}); GPU benches skipped");
            None
        }
    }
}

fn b0_stream(c: &mut Criterion) {
    let n = if smoke() {
        1 << 20
    } else {
        stream::STREAM_ELEMENTS
    };
    let a = vec![1.0f64; n];
    let b = vec![2.0f64; n];
    let mut cc = vec![0.0f64; n];
    let mut aa = a.clone();
    let mut g = c.benchmark_group("b0_stream");
    configure(&mut g);
    g.throughput(Throughput::Bytes(16 * n as u64));
    g.bench_function("copy", |bench| bench.iter(|| stream::copy(&a, &mut cc)));
    g.throughput(Throughput::Bytes(24 * n as u64));
    g.bench_function("triad", |bench| {
        bench.iter(|| stream::triad(&mut aa, &b, &cc, 3.0));
    });
    g.finish();
}

fn b1_relax(c: &mut Criterion) {
    let ctx = gpu();
    let sizes: &[usize] = if smoke() {
        &[16_000]
    } else {
        &[64_000, 256_000, 1_000_000]
    };
    let mut g = c.benchmark_group("b1_relax");
    configure(&mut g);
    for &target in sizes {
        let Some((skin, levels)) = meshes::horse_skin(target).expect("horse") else {
            eprintln!("b1_relax: the horse (data/horse/horse.obj or $SINEW_HORSE) was not found");
            return;
        };
        let model = relax_only_model(skin).expect("a relax-only model of the horse");
        let v = model.vertex_count();
        let anchors = meshes::displaced_anchors(&model.skin.positions);
        let bytes = bytes_per_vertex_iteration(&model);
        eprintln!("b1_relax: horse midpoint-subdivided {levels}x, {v} vertices, {bytes:.1} bytes per vertex-iteration");
        g.throughput(Throughput::Bytes(
            (bytes * v as f64 * ITERATIONS as f64) as u64,
        ));
        let mut x = anchors.clone();
        let mut scratch = Vec::new();
        g.bench_function(format!("cpu/{v}"), |bench| {
            bench.iter(|| {
                x.copy_from_slice(&anchors);
                sinew::cpu::relax(
                    &model.relax_params,
                    &anchors,
                    model.spring_offsets(),
                    &model.springs,
                    &mut x,
                    &mut scratch,
                    ITERATIONS,
                    u32::MAX,
                )
            });
        });
        if let Some(ctx) = &ctx {
            match Engine::new(ctx, &model) {
                Ok(mut engine) => {
                    g.bench_function(format!("gpu/{v}"), |bench| {
                        bench.iter(|| {
                            engine
                                .run_relax(&anchors, RelaxRun::exactly(ITERATIONS))
                                .expect("relax");
                            engine.wait().expect("wait");
                        });
                    });
                }
                Err(e) => eprintln!("b1_relax: gpu/{v} skipped: {e}"),
            }
        }
    }
    g.finish();
}

/// The ~2k-vertex body of B2 and B3 (the creature's polygonizer cannot go that small).
fn paper_model() -> (sinew::model::Model, sinew::model::FrameInput) {
    let (body, skin) = random_body(&RandomBodyOptions {
        seed: 3,
        target_vertices: 2_000,
        ..RandomBodyOptions::default()
    });
    let (model, _) =
        build_model(body, skin, SkinParams::default(), Default::default()).expect("anchoring");
    let input = model.frame_input(&random_pose(&model.body, 21, 0.8));
    (model, input)
}

fn b2_overhead(c: &mut Criterion) {
    let Some(ctx) = gpu() else { return };
    let (model, _) = paper_model();
    let mut engine = Engine::new(&ctx, &model).expect("engine");
    let anchors = model.rest_positions.clone();
    let mut g = c.benchmark_group("b2_overhead");
    configure(&mut g);
    for n in [1u32, 65] {
        g.bench_function(
            format!("relax_{n}_dispatches_{}_vertices", model.vertex_count()),
            |bench| {
                bench.iter(|| {
                    engine
                        .run_relax(&anchors, RelaxRun::exactly(n))
                        .expect("relax");
                    engine.wait().expect("wait");
                });
            },
        );
    }
    g.bench_function("empty_submit", |bench| {
        bench.iter(|| {
            let encoder = ctx.device.create_command_encoder(&Default::default());
            ctx.queue.submit([encoder.finish()]);
            ctx.device
                .poll(wgpu::PollType::wait_indefinitely())
                .expect("poll")
        });
    });
    g.finish();
}

fn b3_frame(c: &mut Criterion) {
    let ctx = gpu();
    let (model, input) = paper_model();
    let run = RelaxRun::exactly(64);
    let mut g = c.benchmark_group("b3_frame");
    configure(&mut g);
    let v = model.vertex_count();
    if let Some(ctx) = &ctx {
        let mut engine = Engine::new(ctx, &model).expect("engine");
        g.bench_function(format!("gpu_no_readback/{v}"), |bench| {
            bench.iter(|| {
                engine.frame_with(&input, run).expect("frame");
                engine.wait().expect("wait");
            });
        });
        g.bench_function(format!("gpu_readback/{v}"), |bench| {
            bench.iter(|| {
                engine.frame_with(&input, run).expect("frame");
                engine.read_back().expect("read back")
            });
        });
    }
    g.bench_function(format!("cpu/{v}"), |bench| {
        bench.iter(|| sinew::cpu::frame(&model, &input, Some(64)).expect("CPU frame"));
    });
    g.finish();
}

criterion_group!(benches, b0_stream, b1_relax, b2_overhead, b3_frame);
criterion_main!(benches);
