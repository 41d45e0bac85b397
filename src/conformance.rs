//! Conformance: every GPU pass against its CPU twin (`crate::cpu`), on the same inputs and the
//! same iteration counts, with the bounds of SPEC §8 (and `VOLUME_BOUND` for the volume
//! projection, when the model has one).
//!
//! Each pass is compared *alone*, from identical inputs, so that its bound measures that pass
//! and not the ones before it: forward_map gets the CPU's slice frames, relax the CPU's anchors,
//! normals the CPU's relaxed positions. The whole frame then runs each side's own chain from
//! the pose, which bounds how the passes' differences add up. Besides the bounds, a case checks
//! that the same frame twice on the GPU is bit-identical, and records the iterations each side
//! ran under the model's own (early-stopping) schedule.
//!
//! The whole-frame bound presumes well-conditioned anchors. A muscle anchor at `(s, t, u)`
//! moves by up to its amplification (`anchor::amplification`) times any change of its
//! section's corners, and the GPU's slice frames differ from the CPU's by an ulp or two (other
//! `sin`, `pow`, fused multiply-adds). The anchoring keeps amplification below
//! `anchor::MAX_AMPLIFICATION`; `CaseReport::amplification` says how far a case's anchors go,
//! so that a whole frame past its bound with every pass alone within its own can be told apart.

use crate::cpu;
use crate::error::Result;
use crate::gpu::{AdapterSummary, Engine, GpuContext, RelaxRun};
use crate::layout::SliceFrame;
use crate::model::{FrameInput, Model};

// SPEC §8: bounds on the largest absolute difference between the backends, as fractions of
// the skin's extent (normals: radians).
/// SPEC §8: the slice frames' corners, a fraction of the skin's extent.
pub const SLICE_FRAMES_BOUND: f64 = 1e-6;
/// SPEC §8: the virtual anchors `A`, a fraction of the skin's extent.
pub const FORWARD_MAP_BOUND: f64 = 2e-6;
/// SPEC §8: the relaxed positions from the same anchors, a fraction of the skin's extent.
pub const RELAX_BOUND: f64 = 1e-5;
/// SPEC §8: the angle between the backends' vertex normals, radians.
pub const NORMALS_BOUND_RAD: f64 = 1e-4;
/// SPEC §8: a whole frame's positions, a fraction of the skin's extent.
pub const WHOLE_FRAME_BOUND: f64 = 1e-5;
/// The volume projection (sinew's extension, not in SPEC §8): every vertex moves by `λ g_i`
/// with one `λ` from two sums of the whole skin in a fixed order on both sides, so the two
/// differ by the sums' rounding times the step.
pub const VOLUME_BOUND: f64 = 1e-5;
/// The contact steps (sinew's extension): each vertex's push is a function of its own
/// candidates on the same positions and normals, so the two sides differ by the rounding of
/// one push per step.
pub const CONTACT_BOUND: f64 = 1e-5;
/// Iterations of the relax and whole-frame comparisons.
pub const RELAX_ITERATIONS: u32 = 64;

/// A vertex normal is compared only where its triangles' summed cross product is at least this
/// fraction of the sum of their edge-length products `Σ |b-a| |c-a|`: below, the sum cancels,
/// the direction is decided by rounding, and no bound in radians means anything.
pub const NORMAL_MIN_AREA_RATIO: f64 = 0.05;

/// One pass of one case (or the worst case of a run).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PassReport {
    /// The pass: `slice_frames`, `forward_map`, `relax`, `volume`, `contact`, `normals` or
    /// `whole_frame`.
    pub name: String,
    /// Largest |GPU - CPU| over the compared values (skin units; normals: radians).
    pub max_abs_error: f64,
    /// The largest `max_abs_error` allowed: the pass's `*_BOUND` times the extent (normals:
    /// radians, unscaled).
    pub bound: f64,
    /// `max_abs_error <= bound`, false for a NaN error (in a run's worst: every case's ok).
    pub ok: bool,
    /// How many points (or normals) were compared.
    pub compared: usize,
}

impl PassReport {
    fn new(name: &str, bound: f64) -> PassReport {
        PassReport {
            name: name.to_string(),
            max_abs_error: 0.0,
            bound,
            ok: true,
            compared: 0,
        }
    }

    fn add(&mut self, error: f64, compared: usize) {
        // NaN counts as a failure, never as "no error".
        if error.is_nan() || error > self.max_abs_error {
            self.max_abs_error = error;
        }
        self.compared += compared;
        self.ok = !self.max_abs_error.is_nan() && self.max_abs_error <= self.bound;
    }
}

/// The iterations run under the model's schedule on each side for one frame.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ScheduleReport {
    /// Relaxation iterations the CPU reference ran before its early stop (or `iterations`).
    pub cpu_iterations: u32,
    /// Relaxation iterations the GPU ran under the same schedule (read back from the GPU).
    pub gpu_iterations: u32,
    /// The CPU's largest step at its last check, in skin units.
    pub cpu_residual: f32,
    /// The GPU's largest step at its last check, in skin units.
    pub gpu_residual: f32,
}

/// One model through several frames.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CaseReport {
    /// Set by the caller (`run_case` leaves it empty).
    pub name: String,
    /// The model's welded skin vertices.
    pub vertices: usize,
    /// Poses compared (each through every pass).
    pub frames: usize,
    /// The skin's rest bounding-box diagonal (skin units) that scales the bounds.
    pub extent: f64,
    /// The largest [`anchor_amplification`] over the model's anchors (1 when all are rigid).
    pub amplification: f64,
    /// Per pass, the largest error over all frames; volume and contact only where run.
    pub passes: Vec<PassReport>,
    /// The first frame run twice on the GPU gave the same bits.
    pub deterministic: bool,
    /// Per frame, the iterations and final step each side ran under the model's schedule
    /// (informative: not part of `ok`).
    pub schedule: Vec<ScheduleReport>,
    /// Every pass within its bound and the GPU deterministic.
    pub ok: bool,
}

/// A whole run: the adapter, every case, and per pass the worst case (largest error / bound).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ConformanceReport {
    /// The GPU adapter every case ran on.
    pub adapter: AdapterSummary,
    /// Each case's report, in the order run.
    pub cases: Vec<CaseReport>,
    /// Per pass name, the worst case's line (largest error / bound), with `compared` summed
    /// over all cases and `ok` only if every case's was.
    pub passes: Vec<PassReport>,
    /// Every case ok: what `sinew conformance`'s exit status follows.
    pub ok: bool,
}

impl ConformanceReport {
    /// Gathers `cases` run on `adapter` and works out each pass's worst case.
    pub fn new(adapter: AdapterSummary, cases: Vec<CaseReport>) -> ConformanceReport {
        let mut passes: Vec<PassReport> = Vec::new();
        for case in &cases {
            for p in &case.passes {
                match passes.iter_mut().find(|q| q.name == p.name) {
                    None => passes.push(p.clone()),
                    Some(q) => {
                        let worse = p.max_abs_error.is_nan()
                            || p.max_abs_error / p.bound > q.max_abs_error / q.bound;
                        let compared = q.compared + p.compared;
                        let ok = q.ok && p.ok;
                        if worse {
                            *q = p.clone();
                        }
                        q.compared = compared;
                        q.ok = ok;
                    }
                }
            }
        }
        let ok = cases.iter().all(|c| c.ok);
        ConformanceReport {
            adapter,
            cases,
            passes,
            ok,
        }
    }
}

/// Runs every pass of `model` for every input on the GPU and on the CPU and compares them.
pub fn run_case(ctx: &GpuContext, model: &Model, inputs: &[FrameInput]) -> Result<CaseReport> {
    let extent = model.skin.extent() as f64;
    let mut engine = Engine::new(ctx, model)?;
    let mut passes = CasePasses::new(extent);
    let mut schedule = Vec::with_capacity(inputs.len());
    let mut deterministic = true;
    let v = model.vertex_count();

    for (f, input) in inputs.iter().enumerate() {
        let frames_cpu = compare_slice_frames(&mut engine, model, input, &mut passes.slice_frames)?;
        let anchors_cpu = compare_forward_map(
            &mut engine,
            model,
            input,
            &frames_cpu,
            &mut passes.forward_map,
        )?;
        let mut positions_cpu = compare_relax(&mut engine, model, &anchors_cpu, &mut passes.relax)?;
        compare_volume_and_contact(
            &mut engine,
            model,
            &anchors_cpu,
            &mut positions_cpu,
            &mut passes,
        )?;
        compare_normals(&mut engine, model, &positions_cpu, &mut passes.normals)?;
        let same = compare_whole_frame(
            &mut engine,
            model,
            input,
            &positions_cpu,
            f == 0,
            &mut passes.whole,
        )?;
        if let Some(same) = same {
            deterministic = same;
        }
        schedule.push(compare_schedule(&mut engine, model, &anchors_cpu)?);
    }

    let passes = passes.into_list(model);
    let ok = deterministic && passes.iter().all(|p| p.ok);
    let amplification = model
        .anchors
        .iter()
        .map(anchor_amplification)
        .fold(1.0, f64::max);
    Ok(CaseReport {
        name: String::new(),
        vertices: v,
        frames: inputs.len(),
        extent,
        amplification,
        passes,
        deterministic,
        schedule,
        ok,
    })
}

/// The passes of one case as they accumulate over its frames.
struct CasePasses {
    slice_frames: PassReport,
    forward_map: PassReport,
    relax: PassReport,
    normals: PassReport,
    whole: PassReport,
    volume: PassReport,
    contact: PassReport,
}

impl CasePasses {
    /// Every pass with no error yet, its bound scaled by the skin's `extent` (normals: radians).
    fn new(extent: f64) -> CasePasses {
        CasePasses {
            slice_frames: PassReport::new("slice_frames", SLICE_FRAMES_BOUND * extent),
            forward_map: PassReport::new("forward_map", FORWARD_MAP_BOUND * extent),
            relax: PassReport::new("relax", RELAX_BOUND * extent),
            normals: PassReport::new("normals", NORMALS_BOUND_RAD),
            whole: PassReport::new("whole_frame", WHOLE_FRAME_BOUND * extent),
            volume: PassReport::new("volume", VOLUME_BOUND * extent),
            contact: PassReport::new("contact", CONTACT_BOUND * extent),
        }
    }

    /// The passes in report order, volume and contact only where the model runs them.
    fn into_list(self, model: &Model) -> Vec<PassReport> {
        let mut passes = vec![
            self.slice_frames,
            self.forward_map,
            self.relax,
            self.normals,
            self.whole,
        ];
        if model.contact_steps() > 0 {
            passes.insert(3, self.contact);
        }
        if model.params.volume_projections > 0 {
            passes.insert(3, self.volume);
        }
        passes
    }
}

/// Compares slice_frames from the same segment transforms; returns the CPU's slice frames.
fn compare_slice_frames(
    engine: &mut Engine,
    model: &Model,
    input: &FrameInput,
    report: &mut PassReport,
) -> Result<Vec<SliceFrame>> {
    let p = &model.packed;
    let mut frames_cpu = vec![SliceFrame::default(); p.slices.len()];
    cpu::slice_frames(&input.segment_world, &p.muscles, &p.slices, &mut frames_cpu);
    engine.run_slice_frames(input)?;
    let frames_gpu = engine.read_slice_frames()?;
    report.add(
        slice_frame_error(&frames_cpu, &frames_gpu),
        5 * frames_cpu.len(),
    );
    Ok(frames_cpu)
}

/// Compares forward_map from the CPU's slice frames; returns the CPU's anchors.
fn compare_forward_map(
    engine: &mut Engine,
    model: &Model,
    input: &FrameInput,
    frames_cpu: &[SliceFrame],
    report: &mut PassReport,
) -> Result<Vec<[f32; 4]>> {
    let v = model.vertex_count();
    let mut anchors_cpu = vec![[0.0f32; 4]; v];
    cpu::model_forward_map(model, input, frames_cpu, &mut anchors_cpu);
    engine.run_forward_map(input, Some(frames_cpu))?;
    report.add(max_point_error(&anchors_cpu, &engine.read_anchors()?), v);
    Ok(anchors_cpu)
}

/// Compares relax, exactly `RELAX_ITERATIONS` from the CPU's anchors; returns the CPU's
/// relaxed positions.
fn compare_relax(
    engine: &mut Engine,
    model: &Model,
    anchors_cpu: &[[f32; 4]],
    report: &mut PassReport,
) -> Result<Vec<[f32; 4]>> {
    let positions_cpu = relax_exactly(model, anchors_cpu, RELAX_ITERATIONS);
    engine.run_relax(anchors_cpu, RelaxRun::exactly(RELAX_ITERATIONS))?;
    report.add(
        max_point_error(&positions_cpu, &engine.read_back()?.positions),
        model.vertex_count(),
    );
    Ok(positions_cpu)
}

/// Compares the volume projection and the contact steps (those the model has), moving
/// `positions_cpu` on as a frame does.
fn compare_volume_and_contact(
    engine: &mut Engine,
    model: &Model,
    anchors_cpu: &[[f32; 4]],
    positions_cpu: &mut [[f32; 4]],
    passes: &mut CasePasses,
) -> Result<()> {
    let v = model.vertex_count();
    // The volume projection (when the model has one), of the CPU's relaxed positions.
    if model.params.volume_projections > 0 {
        let relaxed = positions_cpu.to_vec();
        cpu::volume::project_model_volume(model, anchors_cpu, positions_cpu);
        engine.run_volume(&relaxed, anchors_cpu)?;
        passes.volume.add(
            max_point_error(positions_cpu, &engine.read_back()?.positions),
            v,
        );
    }

    // The contact steps (when the model has them), of the CPU's projected positions; then
    // the projections again on the CPU side, as a frame runs them.
    if model.contact_steps() > 0 {
        let before = positions_cpu.to_vec();
        cpu::contact::resolve_contact(model, positions_cpu);
        engine.run_contact(&before)?;
        passes.contact.add(
            max_point_error(positions_cpu, &engine.read_back()?.positions),
            v,
        );
        cpu::volume::project_model_volume(model, anchors_cpu, positions_cpu);
    }
    Ok(())
}

/// Compares normals of the CPU's relaxed (and, with the volume term, projected) positions.
fn compare_normals(
    engine: &mut Engine,
    model: &Model,
    positions_cpu: &[[f32; 4]],
    report: &mut PassReport,
) -> Result<()> {
    let mut normals_cpu = vec![[0.0f32; 4]; model.vertex_count()];
    let skin = &model.skin;
    cpu::normals(
        positions_cpu,
        &skin.triangles,
        &skin.triangle_offsets,
        &skin.vertex_triangles,
        &mut normals_cpu,
    );
    engine.run_normals(positions_cpu)?;
    let (angle, compared) = normal_error(
        model,
        positions_cpu,
        &normals_cpu,
        &engine.read_back()?.normals,
    );
    report.add(angle, compared);
    Ok(())
}

/// Compares the whole frame, each side its own chain from the pose; on the `first` frame, also
/// runs it twice on the GPU and returns whether the two gave the same bits.
fn compare_whole_frame(
    engine: &mut Engine,
    model: &Model,
    input: &FrameInput,
    positions_cpu: &[[f32; 4]],
    first: bool,
    report: &mut PassReport,
) -> Result<Option<bool>> {
    // The CPU's chain is the one the passes above ran (its relax started from its own
    // anchors).
    engine.frame_with(input, RelaxRun::exactly(RELAX_ITERATIONS))?;
    let gpu = engine.read_back()?;
    report.add(
        max_point_error(positions_cpu, &gpu.positions),
        model.vertex_count(),
    );
    if !first {
        return Ok(None);
    }
    engine.frame_with(input, RelaxRun::exactly(RELAX_ITERATIONS))?;
    let again = engine.read_back()?;
    Ok(Some(
        bytemuck::cast_slice::<_, u8>(&gpu.positions)
            == bytemuck::cast_slice::<_, u8>(&again.positions)
            && bytemuck::cast_slice::<_, u8>(&gpu.normals)
                == bytemuck::cast_slice::<_, u8>(&again.normals),
    ))
}

/// Runs the model's own schedule, early stop included, on each side from the same anchors.
fn compare_schedule(
    engine: &mut Engine,
    model: &Model,
    anchors_cpu: &[[f32; 4]],
) -> Result<ScheduleReport> {
    let mut x = anchors_cpu.to_vec();
    let outcome = cpu::relax(
        &model.relax_params,
        anchors_cpu,
        model.spring_offsets(),
        &model.springs,
        &mut x,
        &mut Vec::new(),
        model.params.iterations,
        model.params.check_every,
    );
    engine.run_relax(anchors_cpu, engine.schedule())?;
    let gpu = engine.read_back()?;
    Ok(ScheduleReport {
        cpu_iterations: outcome.iterations,
        gpu_iterations: gpu.relax.iterations,
        cpu_residual: outcome.residual,
        gpu_residual: gpu.relax.residual,
    })
}

/// How much an anchor's world position can move per unit move of the corners it depends on:
/// `anchor::amplification` for a muscle anchor, 1 for a rigid one.
pub fn anchor_amplification(anchor: &crate::layout::VertexAnchor) -> f64 {
    if anchor.is_muscle() {
        crate::anchor::amplification(anchor.q) as f64
    } else {
        1.0
    }
}

/// The CPU reference's relaxation with no early stop: exactly `iterations` steps from `x = A`.
pub fn relax_exactly(model: &Model, anchors: &[[f32; 4]], iterations: u32) -> Vec<[f32; 4]> {
    let mut params = model.relax_params;
    // No step is below a negative threshold.
    params.step_threshold = -1.0;
    let mut x = anchors.to_vec();
    cpu::relax(
        &params,
        anchors,
        model.spring_offsets(),
        &model.springs,
        &mut x,
        &mut Vec::new(),
        iterations,
        model.params.check_every,
    );
    x
}

/// Largest distance between corresponding points (xyz), in f64. NaN anywhere gives NaN.
pub fn max_point_error(a: &[[f32; 4]], b: &[[f32; 4]]) -> f64 {
    if a.len() != b.len() {
        return f64::NAN;
    }
    a.iter()
        .zip(b)
        .map(|(p, q)| point_distance(p, q))
        .fold(0.0, nan_max)
}

fn point_distance(p: &[f32; 4], q: &[f32; 4]) -> f64 {
    (0..3)
        .map(|k| (p[k] as f64 - q[k] as f64).powi(2))
        .sum::<f64>()
        .sqrt()
}

fn nan_max(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// Largest distance over slice centers and corners.
fn slice_frame_error(a: &[SliceFrame], b: &[SliceFrame]) -> f64 {
    if a.len() != b.len() {
        return f64::NAN;
    }
    a.iter()
        .zip(b)
        .map(|(p, q)| {
            (0..4)
                .map(|c| point_distance(&p.corners[c], &q.corners[c]))
                .fold(point_distance(&p.center, &q.center), nan_max)
        })
        .fold(0.0, nan_max)
}

/// Largest angle (radians) between CPU and GPU normals over the non-degenerate vertices (see
/// [`NORMAL_MIN_AREA_RATIO`]), and how many those were.
pub fn normal_error(
    model: &Model,
    positions: &[[f32; 4]],
    cpu: &[[f32; 4]],
    gpu: &[[f32; 4]],
) -> (f64, usize) {
    if cpu.len() != gpu.len() || cpu.len() != positions.len() {
        return (f64::NAN, 0);
    }
    let skin = &model.skin;
    let p = |i: u32| {
        glam::DVec3::new(
            positions[i as usize][0] as f64,
            positions[i as usize][1] as f64,
            positions[i as usize][2] as f64,
        )
    };
    let mut worst = 0.0f64;
    let mut compared = 0;
    for i in 0..positions.len() {
        let mut sum = glam::DVec3::ZERO;
        let mut scale = 0.0f64;
        for &t in &skin.vertex_triangles
            [skin.triangle_offsets[i] as usize..skin.triangle_offsets[i + 1] as usize]
        {
            let [a, b, c] = skin.triangles[t as usize].map(p);
            sum += (b - a).cross(c - a);
            scale += (b - a).length() * (c - a).length();
        }
        if scale <= 0.0 || sum.length() < NORMAL_MIN_AREA_RATIO * scale {
            continue;
        }
        let n = |a: &[f32; 4]| glam::DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64);
        let (a, b) = (n(&cpu[i]), n(&gpu[i]));
        let angle = a.cross(b).length().atan2(a.dot(b));
        worst = nan_max(worst, angle);
        compared += 1;
    }
    (worst, compared)
}
