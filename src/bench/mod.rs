//! `sinew bench` (SPEC §9): how fast the deformer runs on this machine, as ratios measured in
//! one run.
//!
//! Absolute times on a shared machine drift (`../shared/ENVIRONMENT.md`: up to 2x between
//! runs), so every figure that matters is a ratio of two things measured minutes apart in the
//! same process:
//!
//! - B0: the adapter, and STREAM copy/triad bandwidth ([`stream`]), the denominator of
//!   "how close to the machine's limit";
//! - B1: relaxation throughput, vertex-iterations per second, on the CPU reference (all cores)
//!   and on the GPU, at each size; effective GB/s = bytes per vertex-iteration x rate, with the
//!   bytes counted from the actual layout ([`bytes_per_vertex_iteration`]);
//! - B2: µs per dispatch and per submit, on a tiny mesh;
//! - B3: a whole frame (slice frames, forward map, N iterations, normals), with and without
//!   read-back, at the paper's size (~2k vertices) and at each creature size;
//! - B4: anchoring time (`anchor::build_model`) at each creature size;
//! - B5: scaling, the time per vertex-iteration from the smallest size to the largest.
//!
//! Each size runs on two skins ([`meshes`]): the horse subdivided (relaxation only: the horse
//! has no anatomy here, so its anchors are a smooth displacement of its rest shape) and the
//! built-in creature polygonized at that resolution (everything, from a trot pose). Every
//! timing is the best of several repetitions after one warm-up.

pub mod meshes;
mod report;
pub mod stream;

use report::{fmt_opt, print_row, print_summary, scaling, targets};
pub use report::{
    AnchoringByComponents, BenchReport, FrameTimes, Machine, Overhead, Scaling, SizeReport, Target,
};

use std::path::Path;
use std::time::Instant;

use crate::anchor::{build_model, BuildOptions};
use crate::creature::Creature;
use crate::error::{Error, Result};
use crate::gpu::{relax_patches_default_for, Engine, EngineOptions, GpuContext, RelaxRun};
use crate::layout::VertexAnchor;
use crate::model::{FrameInput, Model, SkinParams};
use crate::skin::Skin;

/// Vertex-iterations each CPU or GPU throughput measurement aims to cover (repetitions are
/// chosen to reach it, between [`MIN_REPEATS`] and [`MAX_REPEATS`]).
const WORK_PER_MEASUREMENT: f64 = 48e6;
const MIN_REPEATS: u32 = 2;
const MAX_REPEATS: u32 = 10;
/// Repetitions of the small, fast measurements (B2, B3 at the paper's size).
const SMALL_REPEATS: u32 = 30;
/// Poses per submit of the batched paper-size frame (B3).
const PAPER_BATCH: usize = 16;

/// The paper's skin size (Schneider & Wilhelms' horse had about this many vertices).
const PAPER_VERTICES: usize = 2_000;

/// Anchors one creature skin (`resolution` vertices) against bones only, bones and stuffing,
/// and the whole anatomy.
fn anchoring_by_components(resolution: usize) -> Result<Vec<AnchoringByComponents>> {
    let c = Creature::try_new(resolution)?;
    let mut out = Vec::new();
    for (name, stuffing, muscles) in [
        ("bones", false, false),
        ("bones + stuffing", true, false),
        ("bones + stuffing + muscles", true, true),
    ] {
        let mut body = c.body.clone();
        if !stuffing {
            body.rigids.truncate(body.bone_count);
        }
        if !muscles {
            body.muscles.clear();
        }
        let components = body.component_count();
        let vertices = c.skin.vertex_count();
        let started = Instant::now();
        build_model(
            body,
            c.skin.clone(),
            c.params.clone(),
            BuildOptions::default(),
        )?;
        out.push(AnchoringByComponents {
            anatomy: name.into(),
            components,
            vertices,
            anchoring_s: started.elapsed().as_secs_f64(),
        });
        eprintln!(
            "B4: {vertices} vertices against {components} components ({name}): {:.3} s",
            out.last().expect("pushed").anchoring_s
        );
    }
    Ok(out)
}

/// Parses `64k,256k,1m,4m` (suffixes k = 1e3, m = 1e6, case-insensitive; plain numbers too).
pub fn parse_sizes(text: &str) -> Result<Vec<(String, usize)>> {
    let mut out = Vec::new();
    for part in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let lower = part.to_ascii_lowercase();
        let (digits, mul) = match lower.as_bytes().last() {
            Some(b'k') => (&lower[..lower.len() - 1], 1_000.0),
            Some(b'm') => (&lower[..lower.len() - 1], 1_000_000.0),
            _ => (&lower[..], 1.0),
        };
        let n: f64 = digits.parse().map_err(|_| {
            Error::input("--sizes", format!("{part:?} is not a size like 64k or 1m"))
        })?;
        let v = (n * mul).round();
        if !(v >= 1_000.0 && v <= crate::creature::MAX_RESOLUTION as f64) {
            return Err(Error::input(
                "--sizes",
                format!(
                    "{part} is outside [1k, {}]",
                    crate::creature::MAX_RESOLUTION
                ),
            ));
        }
        out.push((part.to_string(), v as usize));
    }
    if out.is_empty() {
        return Err(Error::input("--sizes", "no size given"));
    }
    Ok(out)
}

/// Bytes one vertex-iteration of relax must move, counted from the layout: `x_i`, `A_i` and
/// `x_i'` (16 each), one CSR offset (4; `offsets[i+1]` is the next vertex's `offsets[i]`), and
/// the vertex's springs (12 each). A neighbour's `x_j` is counted once, as part of the `x`
/// stream (it is reused from cache when the vertex order is local); the write-allocate read of
/// `x_i'` is not counted, as STREAM does not count it.
pub fn bytes_per_vertex_iteration(model: &Model) -> f64 {
    let v = model.vertex_count().max(1) as f64;
    let springs = model.springs.len() as f64 * std::mem::size_of::<crate::layout::Spring>() as f64;
    16.0 + 16.0 + 4.0 + 16.0 + springs / v
}

const BYTES_NOTE: &str = "per vertex-iteration: x_i 16 + A_i 16 + x_i' 16 + CSR offset 4 + 12 per spring (neighbour u32, rest length f32, stiffness f32); neighbours' x_j counted once as part of the x stream (cache reuse), no write-allocate (as STREAM)";

/// Runs the benchmarks and prints a table; writes the report when asked. `frame_sizes`: the
/// sizes whose creature rows time whole frames (each must be one of `sizes`; `None`: all).
pub fn run(
    sizes: &str,
    frame_sizes: Option<&str>,
    iterations: u32,
    report: Option<&Path>,
    force: bool,
) -> Result<()> {
    let sizes = parse_sizes(sizes)?;
    let frame_sizes = parse_frame_sizes(&sizes, frame_sizes)?;
    if iterations == 0 {
        return Err(Error::input("--iterations", "must be at least 1"));
    }
    if let Some(path) = report {
        crate::io::refuse_existing(path, force)?;
    }
    let load_before = loadavg();
    let threads = rayon::current_num_threads();
    eprintln!("sinew bench: {threads} threads, load {load_before}");

    // B0.
    let (ctx, adapter_error) = match GpuContext::new() {
        Ok(c) => (Some(c), None),
        Err(e) => {
            eprintln!("sinew bench: no GPU adapter, CPU figures only ({e})");
            (None, Some(e.to_string()))
        }
    };
    if let Some(c) = &ctx {
        eprintln!("adapter: {}", c.summary());
    }
    let s = stream::measure(stream::STREAM_ELEMENTS, 5);
    eprintln!(
        "STREAM copy {:.2} GB/s, triad {:.2} GB/s; CPU relax update: {}",
        s.copy_gbs,
        s.triad_gbs,
        crate::cpu::relax::BlockKernel::best().name()
    );

    let (overhead, paper) = paper_size(ctx.as_ref())?;
    let rows = size_rows(ctx.as_ref(), &sizes, &frame_sizes, iterations, s.triad_gbs)?;
    let by_components = anchoring_by_components(250_000)?;
    let scaling = scaling(&rows);
    let targets = targets(&rows, s.triad_gbs, &paper);
    let load_after = loadavg();
    let report_data = BenchReport {
        date_utc: utc_now(),
        machine: Machine {
            cpu: cpu_name(),
            threads,
            load_before,
            load_after,
        },
        adapter: ctx.as_ref().map(|c| c.summary()),
        adapter_error,
        stream_copy_gbs: s.copy_gbs,
        stream_triad_gbs: s.triad_gbs,
        stream_elements: s.elements,
        bytes_note: BYTES_NOTE.into(),
        workgroup_size: crate::layout::WORKGROUP_SIZE,
        trusted_shaders: crate::gpu::TRUSTED_SHADERS,
        cpu_kernel: crate::cpu::relax::BlockKernel::best().name().into(),
        overhead,
        paper_frame: Some(paper),
        sizes: rows,
        anchoring_by_components: by_components,
        scaling,
        targets,
    };
    print_summary(&report_data);
    if let Some(path) = report {
        let text = serde_json::to_string_pretty(&report_data)
            .map_err(|e| Error::Runtime(format!("bench report: {e}")))?;
        crate::io::write_atomic(path, text.as_bytes(), force)?;
    }
    Ok(())
}

/// `--frame-sizes` as vertex counts, each one of `sizes` (`None`: all of them).
fn parse_frame_sizes(sizes: &[(String, usize)], text: Option<&str>) -> Result<Vec<usize>> {
    let Some(text) = text else {
        return Ok(sizes.iter().map(|(_, n)| *n).collect());
    };
    let wanted = parse_sizes(text)?;
    for (label, n) in &wanted {
        if !sizes.iter().any(|(_, m)| m == n) {
            return Err(Error::input(
                "--frame-sizes",
                format!("{label} is not one of --sizes; list only sizes that --sizes has"),
            ));
        }
    }
    Ok(wanted.into_iter().map(|(_, n)| n).collect())
}

/// B2 and B3 at the paper's size, printed. The creature's polygonizer cannot go below ~6k
/// vertices (its thinnest parts), so the paper-size skin is a seeded random body with muscles
/// and stuffing (as in conformance).
fn paper_size(ctx: Option<&GpuContext>) -> Result<(Option<Overhead>, FrameTimes)> {
    let (small_body, small_skin) =
        crate::testgen::random_body(&crate::testgen::RandomBodyOptions {
            seed: 3,
            target_vertices: PAPER_VERTICES,
            ..crate::testgen::RandomBodyOptions::default()
        });
    let (small_model, _) = build_model(
        small_body,
        small_skin,
        SkinParams::default(),
        BuildOptions::default(),
    )?;
    let small_input =
        small_model.frame_input(&crate::testgen::random_pose(&small_model.body, 21, 0.8));
    let overhead = match ctx {
        Some(c) => Some(overhead(c, &small_model)?),
        None => None,
    };
    let mut paper = frame_times(
        ctx,
        &small_model,
        &small_input,
        64,
        SMALL_REPEATS,
        PAPER_BATCH,
    )?;
    if let Some(c) = ctx {
        paper.frame_ms_gpu_readback_other_patches =
            other_patches_ms(c, &small_model, &small_input, 64, SMALL_REPEATS)?;
    }
    if let Some(o) = &overhead {
        eprintln!(
            "B2: {:.1} µs per dispatch ({} vertices), {:.1} µs per submit",
            o.dispatch_us, o.vertices, o.submit_us
        );
    }
    eprintln!(
        "B3: paper-size frame ({} vertices, 64 iterations): GPU {} ms, with read-back {} ms, {} ms per pose with read-back in batches of {}, with read-back and relax patches {} {} ms; CPU {:.3} ms",
        paper.vertices,
        fmt_opt(paper.frame_ms_gpu),
        fmt_opt(paper.frame_ms_gpu_readback),
        fmt_opt(paper.frame_ms_gpu_batched_readback),
        paper.batch_poses,
        if paper.relax_patches_default { "off" } else { "on" },
        fmt_opt(paper.frame_ms_gpu_readback_other_patches),
        paper.frame_ms_cpu
    );
    Ok((overhead, paper))
}

/// B1 (and B3, B4) at every size: the subdivided horse where it is found, and the creature;
/// each row printed as it is measured.
fn size_rows(
    ctx: Option<&GpuContext>,
    sizes: &[(String, usize)],
    frame_sizes: &[usize],
    iterations: u32,
    triad_gbs: f64,
) -> Result<Vec<SizeReport>> {
    let mut rows = Vec::new();
    let horse = meshes::horse_path();
    let horse_mesh = match &horse {
        Some(p) => Some(meshes::load_horse(p)?),
        None => {
            eprintln!("sinew bench: the horse (data/horse/horse.obj or $SINEW_HORSE) was not found; creature only");
            None
        }
    };
    let horse_anatomy = horse.as_deref().and_then(horse_anatomy);
    for (label, n) in sizes {
        if let Some((p, t)) = &horse_mesh {
            rows.push(horse_row(
                ctx,
                label,
                *n,
                (p, t),
                horse_anatomy.as_ref(),
                iterations,
                triad_gbs,
            )?);
            print_row(rows.last().expect("pushed"));
        }
        rows.push(creature_row(
            ctx,
            label,
            *n,
            iterations,
            triad_gbs,
            frame_sizes.contains(n),
        )?);
        print_row(rows.last().expect("pushed"));
    }
    Ok(rows)
}

/// The anatomy `sinew fit` builds inside the horse's glTF (`Horse.gltf` beside `horse.obj`,
/// the same bind pose), fitted for the glTF's first clip; `None` (with a note) without it.
fn horse_anatomy(obj: &Path) -> Option<Model> {
    let gltf = obj.with_file_name("Horse.gltf");
    let fitted = crate::import::gltf::load_gltf(&gltf).and_then(|asset| {
        let clip = asset
            .clips
            .first()
            .map(|c| c.name.clone())
            .unwrap_or_default();
        crate::compare::fit_model(&gltf, &clip)
    });
    match fitted {
        Ok(f) => Some(f.model),
        Err(e) => {
            eprintln!("sinew bench: no anatomy for the horse rows' anchoring time ({e})");
            None
        }
    }
}

/// The horse subdivided to about `n` vertices, relaxation only (see the module docs); its
/// anchoring time against the anatomy fitted inside the horse's glTF, when there is one.
fn horse_row(
    ctx: Option<&GpuContext>,
    label: &str,
    n: usize,
    (positions, triangles): (&[glam::Vec3], &[[u32; 3]]),
    anatomy: Option<&Model>,
    iterations: u32,
    triad_gbs: f64,
) -> Result<SizeReport> {
    let started = Instant::now();
    let levels = meshes::levels_for(positions.len(), n);
    let (mut p, mut t) = (positions.to_vec(), triangles.to_vec());
    for _ in 0..levels {
        (p, t) = meshes::subdivide_midpoint(&p, &t);
    }
    let skin = Skin::new(&p, &t);
    drop((p, t));
    let anchoring_s = match anatomy {
        Some(fitted) => {
            let built = Instant::now();
            let anchored = build_model(
                fitted.body.clone(),
                skin.clone(),
                fitted.params.clone(),
                BuildOptions::default(),
            )?;
            drop(anchored);
            Some(built.elapsed().as_secs_f64())
        }
        None => None,
    };
    let model = relax_only_model(skin)?;
    let anchors = meshes::displaced_anchors(&model.skin.positions);
    let build_s = started.elapsed().as_secs_f64();
    let source = format!("horse, midpoint-subdivided {levels}x");
    let mut row = throughput_row(ctx, label, source, &model, &anchors, iterations, triad_gbs)?;
    row.build_s = build_s;
    row.anchoring_s = anchoring_s;
    Ok(row)
}

/// The creature at resolution `n`: anchoring, relaxation and whole frames from a trot pose.
fn creature_row(
    ctx: Option<&GpuContext>,
    label: &str,
    n: usize,
    iterations: u32,
    triad_gbs: f64,
    frames: bool,
) -> Result<SizeReport> {
    let started = Instant::now();
    let c = Creature::try_new(n)?;
    let animation = c.animation.clone();
    let built = Instant::now();
    let (model, _) = build_model(c.body, c.skin, c.params, BuildOptions::default())?;
    let anchoring_s = built.elapsed().as_secs_f64();
    let build_s = started.elapsed().as_secs_f64();
    let input = mid_stride_input(&model, &animation);
    let anchors = cpu_anchors(&model, &input);
    let mut row = throughput_row(
        ctx,
        label,
        format!("creature, resolution {n}"),
        &model,
        &anchors,
        iterations,
        triad_gbs,
    )?;
    row.anchoring_s = Some(anchoring_s);
    row.build_s = build_s;
    if frames {
        let repeats = repeats_for(model.vertex_count(), iterations).min(4);
        let f = frame_times(ctx, &model, &input, iterations, repeats, 0)?;
        row.frame_ms_gpu = f.frame_ms_gpu;
        row.frame_ms_gpu_readback = f.frame_ms_gpu_readback;
        row.frame_ms_cpu = Some(f.frame_ms_cpu);
    }
    Ok(row)
}

/// A model for relaxation alone: the creature's anatomy with every vertex nominally anchored
/// to its first component (the forward map is not measured; relax gets its anchors directly).
pub fn relax_only_model(skin: Skin) -> Result<Model> {
    let anchors = vec![VertexAnchor::rigid(0, [0.0; 3]); skin.vertex_count()];
    let options = BuildOptions {
        anchors: Some(anchors),
        ..BuildOptions::default()
    };
    let body = crate::creature::anatomy::body();
    Ok(build_model(body, skin, SkinParams::default(), options)?.0)
}

/// B1 at one size: CPU and GPU relaxation throughput from the same anchors.
fn throughput_row(
    ctx: Option<&GpuContext>,
    label: &str,
    source: String,
    model: &Model,
    anchors: &[[f32; 4]],
    iterations: u32,
    triad_gbs: f64,
) -> Result<SizeReport> {
    let v = model.vertex_count();
    let repeats = repeats_for(v, iterations);
    let cpu_s = cpu_relax_seconds(model, anchors, iterations, repeats);
    let work = v as f64 * iterations as f64;
    let cpu_rate = work / cpu_s;
    let (gpu_rate, gpu_note) = match ctx {
        None => (None, Some("no GPU adapter".to_string())),
        Some(c) => match Engine::new(c, model) {
            Ok(mut engine) => (
                Some(work / gpu_relax_seconds(&mut engine, anchors, iterations, repeats)?),
                None,
            ),
            Err(e @ Error::Limit { .. }) => (None, Some(format!("does not fit this adapter: {e}"))),
            Err(e) => return Err(e),
        },
    };
    let bytes = bytes_per_vertex_iteration(model);
    let gbs = |rate: f64| bytes * rate / 1e9;
    Ok(SizeReport {
        size: label.to_string(),
        source,
        vertices: v,
        springs: model.springs.len(),
        iterations,
        bytes_per_vertex_iteration: bytes,
        cpu_vertex_iterations_per_s: cpu_rate,
        gpu_vertex_iterations_per_s: gpu_rate,
        cpu_effective_gbs: gbs(cpu_rate),
        gpu_effective_gbs: gpu_rate.map(gbs),
        cpu_over_stream: gbs(cpu_rate) / triad_gbs,
        gpu_over_stream: gpu_rate.map(|r| gbs(r) / triad_gbs),
        gpu_over_cpu: gpu_rate.map(|r| r / cpu_rate),
        cpu_ns_per_vertex_iteration: 1e9 / cpu_rate,
        gpu_ns_per_vertex_iteration: gpu_rate.map(|r| 1e9 / r),
        gpu_note,
        frame_ms_gpu: None,
        frame_ms_gpu_readback: None,
        frame_ms_cpu: None,
        anchoring_s: None,
        build_s: 0.0,
    })
}

fn repeats_for(vertices: usize, iterations: u32) -> u32 {
    let runs = (WORK_PER_MEASUREMENT / (vertices as f64 * iterations as f64)).ceil();
    (runs as u32).clamp(MIN_REPEATS, MAX_REPEATS)
}

/// Best time of `repeats` CPU relaxations of exactly `iterations` iterations from `x = A`.
fn cpu_relax_seconds(model: &Model, anchors: &[[f32; 4]], iterations: u32, repeats: u32) -> f64 {
    let mut x = anchors.to_vec();
    let mut scratch = Vec::new();
    let mut best = f64::INFINITY;
    // One warm-up (page faults of the scratch buffer, thread pool start), then the repeats.
    for r in 0..=repeats {
        x.copy_from_slice(anchors);
        let t = Instant::now();
        // check_every = MAX: the only check is after the last iteration, so none stops early.
        let out = crate::cpu::relax(
            &model.relax_params,
            anchors,
            model.spring_offsets(),
            &model.springs,
            &mut x,
            &mut scratch,
            iterations,
            u32::MAX,
        );
        let s = t.elapsed().as_secs_f64();
        debug_assert_eq!(out.iterations, iterations);
        if r > 0 {
            best = best.min(s);
        }
    }
    std::hint::black_box(&x);
    best
}

/// Best time of `repeats` GPU relaxations (one submit each, waited for; no read-back).
fn gpu_relax_seconds(
    engine: &mut Engine,
    anchors: &[[f32; 4]],
    iterations: u32,
    repeats: u32,
) -> Result<f64> {
    let mut best = f64::INFINITY;
    for r in 0..=repeats {
        let t = Instant::now();
        engine.run_relax(anchors, RelaxRun::exactly(iterations))?;
        engine.wait()?;
        let s = t.elapsed().as_secs_f64();
        if r > 0 {
            best = best.min(s);
        }
    }
    Ok(best)
}

/// B3: a whole frame, best of `repeats`, on the GPU (with and without read-back, and per pose
/// in batches of `batch` poses per submit when `batch` > 0) and on the CPU.
fn frame_times(
    ctx: Option<&GpuContext>,
    model: &Model,
    input: &FrameInput,
    iterations: u32,
    repeats: u32,
    batch: usize,
) -> Result<FrameTimes> {
    let run = RelaxRun::exactly(iterations);
    let (mut gpu, mut gpu_rb, mut gpu_batched) = (None, None, None);
    let patches_default = ctx.is_some_and(|c| relax_patches_default_for(c.info.device_type));
    if let Some(c) = ctx {
        match Engine::new(c, model) {
            Ok(mut engine) => {
                gpu = Some(best_ms(repeats, || {
                    engine.frame_with(input, run)?;
                    engine.wait()
                })?);
                gpu_rb = Some(best_ms(repeats, || {
                    engine.frame_with(input, run)?;
                    engine.read_back().map(|_| ())
                })?);
                if batch > 0 {
                    let poses = vec![input.clone(); batch];
                    let ms = best_ms(repeats, || engine.frames_with(&poses, run).map(|_| ()))?;
                    gpu_batched = Some(ms / batch as f64);
                }
            }
            Err(Error::Limit { .. }) => {}
            Err(e) => return Err(e),
        }
    }
    // Checked once here, so the times are of the frame alone (as the GPU's, whose engine
    // validated the model when it was built).
    model.validate()?;
    model.check_input(input)?;
    let cpu = best_ms(repeats, || {
        std::hint::black_box(crate::cpu::frame_checked(model, input, Some(iterations)));
        Ok(())
    })?;
    Ok(FrameTimes {
        vertices: model.vertex_count(),
        iterations,
        frame_ms_gpu: gpu,
        frame_ms_gpu_readback: gpu_rb,
        batch_poses: batch,
        frame_ms_gpu_batched_readback: gpu_batched,
        relax_patches_default: patches_default,
        frame_ms_gpu_readback_other_patches: None,
        frame_ms_cpu: cpu,
    })
}

/// A whole frame with read-back, best of `repeats`, with the relax patches the other way
/// from the adapter's default (`None` when that way is on and the skin has no patch plan).
fn other_patches_ms(
    ctx: &GpuContext,
    model: &Model,
    input: &FrameInput,
    iterations: u32,
    repeats: u32,
) -> Result<Option<f64>> {
    let run = RelaxRun::exactly(iterations);
    let patches_default = relax_patches_default_for(ctx.info.device_type);
    let options = EngineOptions {
        relax_patches: Some(!patches_default),
        ..EngineOptions::default()
    };
    let mut engine = Engine::with_options(ctx, model, &options)?;
    if !patches_default && engine.relax_patches(&run).0 == 0 {
        return Ok(None);
    }
    Ok(Some(best_ms(repeats, || {
        engine.frame_with(input, run)?;
        engine.read_back().map(|_| ())
    })?))
}

/// Best of `repeats` runs of `f` after one warm-up, in milliseconds.
fn best_ms(repeats: u32, mut f: impl FnMut() -> Result<()>) -> Result<f64> {
    f()?;
    let mut best = f64::INFINITY;
    for _ in 0..repeats.max(1) {
        let t = Instant::now();
        f()?;
        best = best.min(t.elapsed().as_secs_f64());
    }
    Ok(best * 1e3)
}

/// B2: on a tiny mesh, the slope of a relaxation's time in its dispatch count, and an empty
/// submit.
fn overhead(ctx: &GpuContext, model: &Model) -> Result<Overhead> {
    let mut engine = Engine::new(ctx, model)?;
    let anchors = model.rest_positions.clone();
    let (few, many) = (1u32, 129u32);
    let mut time = |n: u32| {
        best_ms(SMALL_REPEATS, || {
            engine.run_relax(&anchors, RelaxRun::exactly(n))?;
            engine.wait()
        })
    };
    let t_few = time(few)?;
    let t_many = time(many)?;
    let submit = best_ms(SMALL_REPEATS, || {
        let encoder = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("empty"),
            });
        ctx.queue.submit([encoder.finish()]);
        ctx.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| Error::Gpu(format!("waiting for the device: {e}")))
    })?;
    Ok(Overhead {
        vertices: model.vertex_count(),
        dispatch_us: 1e3 * (t_many - t_few) / (many - few) as f64,
        submit_us: 1e3 * submit,
    })
}

/// A pose from the middle of the trot: legs bent, so that springs and muscles do real work.
fn mid_stride_input(model: &Model, animation: &crate::animation::Animation) -> FrameInput {
    let k = animation.frame_count() / 3;
    model.frame_input(&animation.sample_frame(model.body.skeleton.len(), k))
}

/// The CPU's anchors `A` of a frame (slice frames, then the forward map).
fn cpu_anchors(model: &Model, input: &FrameInput) -> Vec<[f32; 4]> {
    let mut frames = vec![crate::layout::SliceFrame::default(); model.packed.slices.len()];
    let mut anchors = vec![[0.0f32; 4]; model.vertex_count()];
    crate::cpu::virtual_anchors(model, input, &mut frames, &mut anchors);
    anchors
}

fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

fn cpu_name() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into())
}

/// The current UTC time as `YYYY-MM-DD HH:MM:SS` (days-to-civil, Howard Hinnant's algorithm).
fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs()) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + if m <= 2 { 1 } else { 0 };
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02}:{:02}",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_with_suffixes_and_refuse_nonsense() {
        let s = parse_sizes("64k, 256K,1m,4M,5000").unwrap();
        let n: Vec<usize> = s.iter().map(|x| x.1).collect();
        assert_eq!(n, vec![64_000, 256_000, 1_000_000, 4_000_000, 5_000]);
        assert_eq!(s[1].0, "256K");
        assert!(parse_sizes("").is_err());
        assert!(parse_sizes("12q").is_err());
        assert!(parse_sizes("10").is_err());
        assert!(parse_sizes("1e9").is_err());
    }

    #[test]
    fn utc_date_is_well_formed_and_recent() {
        let d = utc_now();
        assert_eq!(d.len(), 19);
        let year: i32 = d[..4].parse().unwrap();
        assert!((2024..2100).contains(&year), "{d}");
    }
}
