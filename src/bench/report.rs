//! What `sinew bench` reports (SPEC §9): the report's types, written as JSON by `--report`,
//! the scaling and target checks computed from the measured rows, and the printed table.

use serde::Serialize;

use crate::gpu::AdapterSummary;

/// `sinew bench --report FILE`. Field names follow SPEC §9.
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    /// When the report was assembled (end of the run), UTC, `YYYY-MM-DD HH:MM:SS`.
    pub date_utc: String,
    /// CPU model, thread count and load average before and after the run.
    pub machine: Machine,
    /// `null` when there is no adapter (then every `gpu_*` figure is `null` too).
    pub adapter: Option<AdapterSummary>,
    /// Why no adapter could be opened (`GpuContext::new`'s error); `null` when one was.
    pub adapter_error: Option<String>,
    /// B0: this machine's STREAM copy bandwidth, GB/s (1e9 bytes/s), measured in this run.
    pub stream_copy_gbs: f64,
    /// B0: STREAM triad bandwidth, GB/s: the denominator of every `*_over_stream` figure.
    pub stream_triad_gbs: f64,
    /// `f64` elements in each of STREAM's three arrays.
    pub stream_elements: usize,
    /// How `bytes_per_vertex_iteration` is counted.
    pub bytes_note: String,
    /// Invocations per workgroup of the GPU's per-vertex and per-slice passes.
    pub workgroup_size: u32,
    /// Whether the shaders ran without wgpu's runtime bounds checks (`gpu::TRUSTED_SHADERS`).
    pub trusted_shaders: bool,
    /// The CPU reference's relax update (`cpu::relax::BlockKernel`): "avx2" or "portable".
    pub cpu_kernel: String,
    /// B2 on the paper-size random body; `null` without an adapter.
    pub overhead: Option<Overhead>,
    /// B3 at the paper's size: a seeded random body (`testgen::random_body`, seed 3).
    pub paper_frame: Option<FrameTimes>,
    /// B1 (with B3, B4) rows: per `--sizes` entry a horse row (when found) and a creature row.
    pub sizes: Vec<SizeReport>,
    /// B4 against the number of components, on one creature skin.
    pub anchoring_by_components: Vec<AnchoringByComponents>,
    /// B5, per skin and backend that has at least two sizes measured.
    pub scaling: Vec<Scaling>,
    /// The performance targets, each with this run's figure and whether it is met.
    pub targets: Vec<Target>,
}

/// B4: anchoring the same skin against subsets of the creature's anatomy.
#[derive(Clone, Debug, Serialize)]
pub struct AnchoringByComponents {
    /// The subset: `bones`, `bones + stuffing` or `bones + stuffing + muscles`.
    pub anatomy: String,
    /// Components (bones, stuffing and muscles together) in that subset.
    pub components: usize,
    /// Skin vertices anchored: the same creature skin (resolution 250k) in every row.
    pub vertices: usize,
    /// Wall time of `anchor::build_model` (anchoring and packing), in seconds.
    pub anchoring_s: f64,
}

/// The machine the benchmark ran on, as the report's `machine`.
#[derive(Clone, Debug, Serialize)]
pub struct Machine {
    /// CPU model name from `/proc/cpuinfo` (`unknown` when unreadable).
    pub cpu: String,
    /// Threads in rayon's pool, which the CPU reference's figures used.
    pub threads: usize,
    /// `/proc/loadavg` before and after: a busy machine is said so.
    pub load_before: String,
    /// The 1, 5 and 15 minute load averages after the run (`unknown` without `/proc/loadavg`).
    pub load_after: String,
}

/// B2.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Overhead {
    /// Skin vertices of the small mesh timed (the paper-size random body, about 2k).
    pub vertices: usize,
    /// Extra time per relax dispatch inside one pass (the kernel on `vertices` included).
    pub dispatch_us: f64,
    /// An empty submit and a wait for it.
    pub submit_us: f64,
}

/// B3 at one size.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct FrameTimes {
    /// Skin vertices of the model timed.
    pub vertices: usize,
    /// Relax iterations per frame, run exactly (no early stop on convergence).
    pub iterations: u32,
    /// Best whole GPU frame, submitted and waited for, no read-back, in ms; `null` without an
    /// adapter or when the skin exceeds its limits.
    pub frame_ms_gpu: Option<f64>,
    /// The same frame with its results (`frame::Frame`: slice frames, anchors, positions,
    /// normals, the relaxation's outcome) read back to the host in one mapping, in ms.
    pub frame_ms_gpu_readback: Option<f64>,
    /// Poses per submit of the batched figure (`Engine::frames`; 0: not measured).
    pub batch_poses: usize,
    /// A whole frame with read-back, per pose, when `batch_poses` poses go in one submit.
    pub frame_ms_gpu_batched_readback: Option<f64>,
    /// Whether the engine's default relaxes several iterations per dispatch on this adapter
    /// (`gpu::relax_patches_default_for`; off on CPU adapters).
    pub relax_patches_default: bool,
    /// The frame with read-back with patches the other way from the default (paper-size
    /// frame only; `None` elsewhere or without a plan).
    pub frame_ms_gpu_readback_other_patches: Option<f64>,
    /// Best whole frame on the CPU reference (all cores), in ms.
    pub frame_ms_cpu: f64,
}

/// One size on one skin.
#[derive(Clone, Debug, Serialize)]
pub struct SizeReport {
    /// The size asked for (`--sizes`).
    pub size: String,
    /// "horse, midpoint-subdivided N times" or "creature, resolution N".
    pub source: String,
    /// Welded skin vertices actually built (near, not exactly, the size asked for).
    pub vertices: usize,
    /// Entries of the CSR spring list: each mesh edge once per end vertex.
    pub springs: usize,
    /// Relax iterations per timed relaxation (`--iterations`), run exactly.
    pub iterations: u32,
    /// Bytes one vertex-iteration of relax moves, counted from the layout (see `bytes_note`).
    pub bytes_per_vertex_iteration: f64,
    /// B1: CPU reference relax throughput, vertex-iterations per second (best of repeats).
    pub cpu_vertex_iterations_per_s: f64,
    /// B1: GPU relax throughput, vertex-iterations per second; `null` as `gpu_note` says.
    pub gpu_vertex_iterations_per_s: Option<f64>,
    /// `bytes_per_vertex_iteration` × the CPU rate, in GB/s.
    pub cpu_effective_gbs: f64,
    /// `bytes_per_vertex_iteration` × the GPU rate, in GB/s.
    pub gpu_effective_gbs: Option<f64>,
    /// `cpu_effective_gbs` / STREAM triad GB/s (1.0: at this machine's measured bandwidth).
    pub cpu_over_stream: f64,
    /// `gpu_effective_gbs` / STREAM triad GB/s (the CPU's memory bandwidth, not the GPU's).
    pub gpu_over_stream: Option<f64>,
    /// GPU / CPU relax throughput (above 1: the GPU is faster).
    pub gpu_over_cpu: Option<f64>,
    /// 1e9 / CPU rate: nanoseconds per vertex-iteration (what B5 compares across sizes).
    pub cpu_ns_per_vertex_iteration: f64,
    /// 1e9 / GPU rate: nanoseconds per vertex-iteration.
    pub gpu_ns_per_vertex_iteration: Option<f64>,
    /// Why the GPU figures are missing, when they are (no adapter, a binding too small).
    pub gpu_note: Option<String>,
    /// B3: best whole GPU frame without read-back, ms; `null` except on creature rows of
    /// `--frame-sizes` with an adapter.
    pub frame_ms_gpu: Option<f64>,
    /// B3: the same whole GPU frame with read-back, ms (`null` as `frame_ms_gpu`).
    pub frame_ms_gpu_readback: Option<f64>,
    /// B3: best whole frame on the CPU reference, ms; creature rows of `--frame-sizes` only.
    pub frame_ms_cpu: Option<f64>,
    /// `anchor::build_model` (anchoring and packing): the creature against its own anatomy, the
    /// subdivided horse against the anatomy fitted inside `Horse.gltf` (`null` without it).
    pub anchoring_s: Option<f64>,
    /// Seconds to make the row's skin and model (subdividing or polygonizing, any anchoring).
    pub build_s: f64,
}

/// B5 for one skin and backend: ns per vertex-iteration from the smallest size to the largest.
#[derive(Clone, Debug, Serialize)]
pub struct Scaling {
    /// Which skin's rows: `horse` or `creature`.
    pub source: String,
    /// `cpu` or `gpu`.
    pub backend: String,
    /// Vertex counts of the rows measured, in `--sizes` order.
    pub vertices: Vec<usize>,
    /// Nanoseconds per vertex-iteration at each of `vertices`.
    pub ns_per_vertex_iteration: Vec<f64>,
    /// Largest |t / t_smallest - 1|.
    pub max_deviation: f64,
}

/// One target of issue 6 and what this run measured.
#[derive(Clone, Debug, Serialize)]
pub struct Target {
    /// What is measured, on which skin and size, with its unit where it has one.
    pub name: String,
    /// The bound as text, e.g. `>= 0.6` or `< 5`.
    pub goal: String,
    /// This run's figure; `null` when it was not measured (e.g. no adapter).
    pub measured: Option<f64>,
    /// Whether `measured` is within `goal`; `null` when not measured.
    pub met: Option<bool>,
}

/// The scaling lines, the targets and the load average, on stdout.
pub(super) fn print_summary(report: &BenchReport) {
    println!();
    for sc in &report.scaling {
        println!(
            "B5 scaling {:<8} {:<4} ns/vertex-iteration {:?}  max deviation {:.1} %",
            sc.source,
            sc.backend,
            sc.ns_per_vertex_iteration
                .iter()
                .map(|x| (x * 100.0).round() / 100.0)
                .collect::<Vec<_>>(),
            100.0 * sc.max_deviation
        );
    }
    println!();
    for t in &report.targets {
        let met = match t.met {
            Some(true) => "met",
            Some(false) => "NOT met",
            None => "not measured",
        };
        println!(
            "{:<58} {:<16} measured {:>10}  {met}",
            t.name,
            t.goal,
            fmt_opt(t.measured)
        );
    }
    println!(
        "load average: before {}, after {}",
        report.machine.load_before, report.machine.load_after
    );
}

/// B5 per skin and backend over the sizes run.
pub(super) fn scaling(rows: &[SizeReport]) -> Vec<Scaling> {
    let mut out = Vec::new();
    for source in ["horse", "creature"] {
        let mine: Vec<&SizeReport> = rows
            .iter()
            .filter(|r| r.source.starts_with(source))
            .collect();
        if mine.len() < 2 {
            continue;
        }
        let per_backend: [(&str, Vec<Option<f64>>); 2] = [
            (
                "cpu",
                mine.iter()
                    .map(|r| Some(r.cpu_ns_per_vertex_iteration))
                    .collect(),
            ),
            (
                "gpu",
                mine.iter().map(|r| r.gpu_ns_per_vertex_iteration).collect(),
            ),
        ];
        for (backend, ns) in per_backend {
            let pairs: Vec<(usize, f64)> = mine
                .iter()
                .zip(&ns)
                .filter_map(|(r, t)| t.map(|t| (r.vertices, t)))
                .collect();
            if pairs.len() < 2 {
                continue;
            }
            let t0 = pairs.iter().min_by_key(|p| p.0).expect("two or more").1;
            let max_deviation = pairs
                .iter()
                .map(|p| (p.1 / t0 - 1.0).abs())
                .fold(0.0, f64::max);
            out.push(Scaling {
                source: source.into(),
                backend: backend.into(),
                vertices: pairs.iter().map(|p| p.0).collect(),
                ns_per_vertex_iteration: pairs.iter().map(|p| p.1).collect(),
                max_deviation,
            });
        }
    }
    out
}

/// The row of `source` nearest to a million vertices (in ratio), if any is within 2x of it.
pub(super) fn near_million<'a>(rows: &'a [SizeReport], source: &str) -> Option<&'a SizeReport> {
    rows.iter()
        .filter(|r| r.source.starts_with(source))
        .map(|r| (r, (r.vertices as f64 / 1e6).ln().abs()))
        .filter(|(_, d)| *d < 2f64.ln())
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(r, _)| r)
}

pub(super) fn targets(rows: &[SizeReport], triad: f64, paper: &FrameTimes) -> Vec<Target> {
    let mut out = Vec::new();
    let target =
        |name: String, goal: &str, measured: Option<f64>, ok: &dyn Fn(f64) -> bool| Target {
            name,
            goal: goal.into(),
            measured,
            met: measured.map(ok),
        };
    for source in ["horse", "creature"] {
        let Some(r) = near_million(rows, source) else {
            continue;
        };
        out.push(target(
            format!(
                "CPU relax effective / STREAM triad ({source}, {} v)",
                r.vertices
            ),
            ">= 0.60",
            Some(r.cpu_effective_gbs / triad),
            &|x| x >= 0.6,
        ));
        out.push(target(
            format!("GPU / CPU relax throughput ({source}, {} v)", r.vertices),
            ">= 0.6",
            r.gpu_over_cpu,
            &|x| x >= 0.6,
        ));
    }
    for sc in scaling(rows) {
        out.push(target(
            format!(
                "scaling {} {} ({}..{} v), max deviation",
                sc.source,
                sc.backend,
                sc.vertices[0],
                sc.vertices[sc.vertices.len() - 1]
            ),
            "<= 0.25",
            Some(sc.max_deviation),
            &|x| x <= 0.25,
        ));
    }
    if let Some(r) = near_million(rows, "creature") {
        out.push(target(
            format!("anchoring, creature {} v (s)", r.vertices),
            "< 10",
            r.anchoring_s,
            &|x| x < 10.0,
        ));
    }
    out.push(target(
        format!(
            "whole frame, {} v x {} iterations, GPU (ms)",
            paper.vertices, paper.iterations
        ),
        "< 5",
        paper.frame_ms_gpu,
        &|x| x < 5.0,
    ));
    out
}

pub(super) fn print_row(r: &SizeReport) {
    println!(
        "{:>5} {:<34} {:>8} v  CPU {:>7.2} Mvi/s {:>6.2} GB/s ({:>4.0} % STREAM)  GPU {:>7} Mvi/s  GPU/CPU {:>5}  frame GPU {:>8} ms  anchoring {:>6} s",
        r.size,
        r.source,
        r.vertices,
        r.cpu_vertex_iterations_per_s / 1e6,
        r.cpu_effective_gbs,
        100.0 * r.cpu_over_stream,
        fmt_opt(r.gpu_vertex_iterations_per_s.map(|x| x / 1e6)),
        fmt_opt(r.gpu_over_cpu),
        fmt_opt(r.frame_ms_gpu),
        fmt_opt(r.anchoring_s),
    );
    if let Some(n) = &r.gpu_note {
        println!("      GPU: {n}");
    }
}

pub(super) fn fmt_opt(x: Option<f64>) -> String {
    x.map_or("-".to_string(), |x| format!("{x:.3}"))
}
