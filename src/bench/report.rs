//! What `sinew bench` reports (SPEC §9): the report's types, written as JSON by `--report`,
//! the scaling and target checks computed from the measured rows, and the printed table.

use serde::Serialize;

use crate::gpu::AdapterSummary;

/// `sinew bench --report FILE`. Field names follow SPEC §9.
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    pub date_utc: String,
    pub machine: Machine,
    /// `null` when there is no adapter (then every `gpu_*` figure is `null` too).
    pub adapter: Option<AdapterSummary>,
    pub adapter_error: Option<String>,
    pub stream_copy_gbs: f64,
    pub stream_triad_gbs: f64,
    pub stream_elements: usize,
    /// How `bytes_per_vertex_iteration` is counted.
    pub bytes_note: String,
    pub workgroup_size: u32,
    pub trusted_shaders: bool,
    /// The CPU reference's relax update (`cpu::relax::BlockKernel`): "avx2" or "portable".
    pub cpu_kernel: String,
    pub overhead: Option<Overhead>,
    /// B3 at the paper's size: a seeded random body (`testgen::random_body`, seed 3).
    pub paper_frame: Option<FrameTimes>,
    pub sizes: Vec<SizeReport>,
    /// B4 against the number of components, on one creature skin.
    pub anchoring_by_components: Vec<AnchoringByComponents>,
    pub scaling: Vec<Scaling>,
    pub targets: Vec<Target>,
}

/// B4: anchoring the same skin against subsets of the creature's anatomy.
#[derive(Clone, Debug, Serialize)]
pub struct AnchoringByComponents {
    pub anatomy: String,
    pub components: usize,
    pub vertices: usize,
    pub anchoring_s: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct Machine {
    pub cpu: String,
    pub threads: usize,
    /// `/proc/loadavg` before and after: a busy machine is said so.
    pub load_before: String,
    pub load_after: String,
}

/// B2.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Overhead {
    pub vertices: usize,
    /// Extra time per relax dispatch inside one pass (the kernel on `vertices` included).
    pub dispatch_us: f64,
    /// An empty submit and a wait for it.
    pub submit_us: f64,
}

/// B3 at one size.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct FrameTimes {
    pub vertices: usize,
    pub iterations: u32,
    pub frame_ms_gpu: Option<f64>,
    pub frame_ms_gpu_readback: Option<f64>,
    /// Poses per submit of the batched figure (`Engine::frames`; 0: not measured).
    pub batch_poses: usize,
    /// A whole frame with read-back, per pose, when `batch_poses` poses go in one submit.
    pub frame_ms_gpu_batched_readback: Option<f64>,
    /// Whether the engine's default relaxes several iterations per dispatch on this adapter
    /// (`gpu::RelaxPatchMode`; off on CPU adapters).
    pub relax_patches_default: bool,
    /// The frame with read-back with patches the other way from the default (paper-size
    /// frame only; `None` elsewhere or without a plan).
    pub frame_ms_gpu_readback_other_patches: Option<f64>,
    pub frame_ms_cpu: f64,
}

/// One size on one skin.
#[derive(Clone, Debug, Serialize)]
pub struct SizeReport {
    /// The size asked for (`--sizes`).
    pub size: String,
    /// "horse, midpoint-subdivided N times" or "creature, resolution N".
    pub source: String,
    pub vertices: usize,
    pub springs: usize,
    pub iterations: u32,
    pub bytes_per_vertex_iteration: f64,
    pub cpu_vertex_iterations_per_s: f64,
    pub gpu_vertex_iterations_per_s: Option<f64>,
    pub cpu_effective_gbs: f64,
    pub gpu_effective_gbs: Option<f64>,
    pub cpu_over_stream: f64,
    pub gpu_over_stream: Option<f64>,
    pub gpu_over_cpu: Option<f64>,
    pub cpu_ns_per_vertex_iteration: f64,
    pub gpu_ns_per_vertex_iteration: Option<f64>,
    /// Why the GPU figures are missing, when they are (no adapter, a binding too small).
    pub gpu_note: Option<String>,
    pub frame_ms_gpu: Option<f64>,
    pub frame_ms_gpu_readback: Option<f64>,
    pub frame_ms_cpu: Option<f64>,
    /// `try_build_model` (anchoring and packing): the creature against its own anatomy, the
    /// subdivided horse against the anatomy fitted inside `Horse.gltf` (`null` without it).
    pub anchoring_s: Option<f64>,
    pub build_s: f64,
}

/// B5 for one skin and backend: ns per vertex-iteration from the smallest size to the largest.
#[derive(Clone, Debug, Serialize)]
pub struct Scaling {
    pub source: String,
    pub backend: String,
    pub vertices: Vec<usize>,
    pub ns_per_vertex_iteration: Vec<f64>,
    /// Largest |t / t_smallest - 1|.
    pub max_deviation: f64,
}

/// One target of issue 6 and what this run measured.
#[derive(Clone, Debug, Serialize)]
pub struct Target {
    pub name: String,
    pub goal: String,
    pub measured: Option<f64>,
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
