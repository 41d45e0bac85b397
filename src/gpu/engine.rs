//! The engine: one model's buffers on the device and the frame loop of SPEC §5.
//!
//! Everything static (muscles, slices, virtual anchors, springs, triangles) is uploaded once
//! when the engine is built, together with every bind group it will ever use. A frame uploads
//! only the segment and component transforms and the relaxation's initial control state, then
//! records, in ONE submit:
//!
//! 1. `slice_frames` (skipped when there are no muscles),
//! 2. `forward_map` (anchors `A`),
//! 3. `relax`: `iterations` indirect dispatches ping-ponging between the output buffer and a
//!    scratch buffer (the first reads `A` directly, since relaxation starts at `x = A`), each
//!    check followed by `residual` and `control` (see [`super::schedule`]), then `finalize`,
//!    which copies the scratch buffer into the output when an early stop left the result there,
//! 4. when the model holds the skin's volume (`volume_projections` > 0), `volume_clearance`
//!    once when it has a clearance, then that many rounds of `volume_gradient`,
//!    `volume_lambda` and `volume_apply` on the output (`cpu::volume`),
//! 5. with skin–skin contact (`contact_steps` > 0), that many rounds of `normals`, the hash
//!    of the triangles (`contact_bounds`, `contact_count`, `contact_scan_*`,
//!    `contact_scatter`), `contact` and `volume_apply` (the push added with λ = 1,
//!    `cpu::contact`), then step 4 again,
//! 6. `normals` (its timestamps cover the volume and contact rounds too).
//!
//! The positions and normals end in two fixed buffers (`VERTEX | STORAGE | COPY_SRC`,
//! `vec4<f32>` per welded vertex: `Float32x4`, stride 16) that a renderer on the same device
//! can bind directly; [`Engine::read_back`] is a separate, optional step. The `run_*` methods
//! run one pass alone from given inputs, for the conformance suite.

use crate::error::{Error, Result};
use crate::layout::{SliceFrame, VertexAnchor};
use crate::model::{FrameInput, Model};

use super::context::GpuContext;
use super::pipelines::{PipelineId, Pipelines};
use super::schedule::{RelaxDispatch, RelaxRun, ARGS_SLOT_BYTES};
use crate::layout::WORKGROUP_SIZE;

mod batch;
mod buffers;
mod chunks;
mod groups;
mod plan;
mod readback;
mod record;
pub use batch::READBACK_BUDGET_BYTES;
use buffers::Buffers;
use groups::{pair_index, BindGroups, Side};
pub use plan::BufferLimits;
use plan::{check_binding, BufferPlan};

/// Options for [`Engine::with_options`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EngineOptions {
    /// Limits tighter than the device's (e.g. to test the refusal path, or to leave room for a
    /// renderer). The device's own limits always apply as well.
    pub limits: Option<BufferLimits>,
    /// A smaller `max_compute_workgroups_per_dimension` than the device's, so that tests can
    /// reach the 2D dispatch grid with a small skin.
    pub max_workgroups_per_dimension: Option<u32>,
    /// The most bytes one [`Engine::frames`] submit reads back (default
    /// [`READBACK_BUDGET_BYTES`]); larger batches are split into several submits.
    pub readback_budget_bytes: Option<u64>,
    /// Several relax iterations per dispatch, each workgroup iterating one patch of the skin
    /// in workgroup memory (`cpu::relax::patches`): `Some(true)` on, `Some(false)` off,
    /// `None` the default for the adapter, [`relax_patches_default_for`].
    pub relax_patches: Option<bool>,
}

/// Whether an engine relaxes several iterations per dispatch by default: on for every
/// adapter but a CPU one (lavapipe): there a workgroup's memory is ordinary memory and the
/// halo's repeated updates cost more than the dispatches they save (benches/RESULTS.md); on a
/// GPU they save the device-memory round trips of all but every third (or, on a skin of one
/// patch, every last) iteration. `SINEW_RELAX_PATCHES` = `on` / `off` overrides it (to
/// measure both).
pub fn relax_patches_default_for(device_type: wgpu::DeviceType) -> bool {
    match std::env::var("SINEW_RELAX_PATCHES").as_deref() {
        Ok("on") => true,
        Ok("off") => false,
        _ => device_type != wgpu::DeviceType::Cpu,
    }
}

/// Which passes one submit records.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Stages {
    slice_frames: bool,
    forward_map: bool,
    relax: bool,
    volume: bool,
    contact: bool,
    normals: bool,
}

impl Stages {
    const ALL: Stages = Stages {
        slice_frames: true,
        forward_map: true,
        relax: true,
        volume: true,
        contact: true,
        normals: true,
    };
    const NONE: Stages = Stages {
        slice_frames: false,
        forward_map: false,
        relax: false,
        volume: false,
        contact: false,
        normals: false,
    };
}

/// Timestamp queries, two per pass (begin, end), when the device has them.
struct Timestamps {
    query_set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    period_ns: f64,
}

const PASS_COUNT: u32 = 4;
const TIMESTAMP_BYTES: u64 = 8 * 2 * PASS_COUNT as u64;

impl Timestamps {
    fn new(ctx: &GpuContext) -> Timestamps {
        Timestamps {
            query_set: ctx.device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("pass timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: 2 * PASS_COUNT,
            }),
            resolve: ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("timestamp resolve"),
                size: TIMESTAMP_BYTES,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            period_ns: ctx.queue.get_timestamp_period() as f64,
        }
    }
}

/// The workgroup grids of the passes that run one invocation per element.
struct VertexGrids {
    /// Per skin vertex.
    grid: (u32, u32),
    /// Per muscle slice.
    slice_grid: (u32, u32),
    /// The contact's per triangle and per hash chunk (a one-workgroup stand-in when off).
    triangle_grid: (u32, u32),
    chunk_grid: (u32, u32),
}

impl VertexGrids {
    fn new(model: &Model, max_workgroups: u32) -> Result<VertexGrids> {
        let contact_grid = |count: u32, what: &str| {
            if model.contact_steps() > 0 {
                workgroup_grid(count.max(1), max_workgroups, what)
            } else {
                Ok((1, 1))
            }
        };
        Ok(VertexGrids {
            grid: workgroup_grid(model.vertex_count() as u32, max_workgroups, "skin vertices")?,
            slice_grid: workgroup_grid(
                model.packed.slices.len() as u32,
                max_workgroups,
                "muscle slices",
            )?,
            triangle_grid: contact_grid(model.contact_params.triangle_count, "skin triangles")?,
            chunk_grid: contact_grid(model.contact_params.chunk_count, "contact hash chunks")?,
        })
    }
}

/// One model on one device. See the module docs.
pub struct Engine {
    device: wgpu::Device,
    /// The context's lost-device record (checked before every submit and read-back).
    lost: std::sync::Arc<std::sync::Mutex<Option<String>>>,
    queue: wgpu::Queue,
    pipelines: Pipelines,
    limits: BufferLimits,

    vertex_count: u32,
    slice_count: u32,
    segment_count: usize,
    component_count: usize,
    /// Workgroup grid of the per-vertex passes and of slice_frames.
    grid: (u32, u32),
    slice_grid: (u32, u32),
    /// Workgroup grid of one relax dispatch: the largest spring chunk's vertices.
    relax_grid: (u32, u32),
    /// Workgroup grid of one patched relax dispatch (one workgroup per patch; (0, 0) without).
    patch_grid: (u32, u32),
    schedule: RelaxRun,

    args_slots: u64,
    /// How many volume rounds a frame runs, and whether it measures the clearance first.
    volume_projections: u32,
    volume_clearance: bool,
    /// How many contact steps a frame runs.
    contact_steps: u32,
    /// Workgroup grids of the contact's per-triangle passes and of its scan's chunks.
    triangle_grid: (u32, u32),
    chunk_grid: (u32, u32),
    buffers: Buffers,
    groups: BindGroups,

    timestamps: Option<Timestamps>,
    staging: Option<wgpu::Buffer>,
    /// True when the last submit was a whole frame (so the timestamps describe one).
    last_was_frame: bool,
    /// See [`EngineOptions::readback_budget_bytes`].
    readback_budget: u64,
}

impl Engine {
    /// Uploads `model` to the context's device.
    pub fn new(ctx: &GpuContext, model: &Model) -> Result<Engine> {
        Engine::with_options(ctx, model, &EngineOptions::default())
    }

    /// Uploads `model` to the context's device with `options` (limits, grid, read-back
    /// budget, relax patches); the model is validated first (`Model::validate`).
    pub fn with_options(
        ctx: &GpuContext,
        model: &Model,
        options: &EngineOptions,
    ) -> Result<Engine> {
        let device_limits = ctx.device.limits();
        let mut limits = BufferLimits::of(&device_limits);
        if let Some(l) = options.limits {
            limits = limits.min(l);
        }
        model.validate()?;

        let v = model.vertex_count() as u64;
        let schedule = RelaxRun::schedule(&model.params);
        let plan = BufferPlan::new(model, &schedule);
        plan.check(&limits)?;

        let max_workgroups = options
            .max_workgroups_per_dimension
            .map_or(device_limits.max_compute_workgroups_per_dimension, |m| {
                m.clamp(1, device_limits.max_compute_workgroups_per_dimension)
            });
        let VertexGrids {
            grid,
            slice_grid,
            triangle_grid,
            chunk_grid,
        } = VertexGrids::new(model, max_workgroups)?;

        let device = ctx.device.clone();
        let scope = ErrorScope::push(&device);
        let pipelines = Pipelines::new(&device)?;
        let relax_patches = options
            .relax_patches
            .unwrap_or_else(|| relax_patches_default_for(ctx.info.device_type));
        let buffers = Buffers::new(
            &device,
            model,
            &plan,
            &limits,
            &schedule,
            grid,
            relax_patches,
        )?;
        let patch_grid = match &buffers.relax.patches {
            // One workgroup per patch.
            Some(p) => workgroup_grid(
                p.patch_count.saturating_mul(WORKGROUP_SIZE),
                max_workgroups,
                "relax patches",
            )?,
            None => (0, 0),
        };
        let relax_grid =
            workgroup_grid(buffers.relax.largest_chunk, max_workgroups, "skin vertices")?;
        let groups = BindGroups::new(&device, &pipelines, &buffers);
        let timestamps = ctx.has_timestamps().then(|| Timestamps::new(ctx));
        scope.pop("creating the GPU engine's buffers and pipelines")?;

        Ok(Engine {
            device,
            lost: ctx.lost.clone(),
            queue: ctx.queue.clone(),
            pipelines,
            limits,
            vertex_count: v as u32,
            slice_count: model.packed.slices.len() as u32,
            segment_count: model.body.skeleton.len(),
            component_count: model.body.rigids.len(),
            grid,
            slice_grid,
            relax_grid,
            patch_grid,
            schedule,
            args_slots: schedule.slot_count(),
            volume_projections: model.params.volume_projections,
            volume_clearance: buffers.volume.clearance_on,
            contact_steps: model.contact_steps(),
            triangle_grid,
            chunk_grid,
            buffers,
            groups,
            readback_budget: options
                .readback_budget_bytes
                .unwrap_or(READBACK_BUDGET_BYTES)
                .max(1),
            timestamps,
            staging: None,
            last_was_frame: false,
        })
    }

    /// Welded skin vertices.
    pub fn vertex_count(&self) -> usize {
        self.vertex_count as usize
    }

    /// The output positions: `vec4<f32>` (w = 1) per welded vertex, usable as a vertex buffer.
    pub fn positions_buffer(&self) -> &wgpu::Buffer {
        &self.buffers.skin.positions
    }

    /// The output normals: `vec4<f32>` (w = 0) per welded vertex, usable as a vertex buffer.
    pub fn normals_buffer(&self) -> &wgpu::Buffer {
        &self.buffers.skin.normals
    }

    /// How many buffers the springs were split into (`chunks`: 1 unless they exceed one
    /// storage binding); each relax iteration dispatches once per buffer.
    pub fn spring_chunk_count(&self) -> usize {
        self.groups.relax.len()
    }

    /// Patches of the relaxation's plan of several iterations per dispatch (0 when it is off,
    /// or the skin has no plan that fits), and the dispatches `run` records
    /// (`RelaxRun::dispatches`).
    pub fn relax_patches(&self, run: &RelaxRun) -> (u32, Vec<RelaxDispatch>) {
        let count = self
            .buffers
            .relax
            .patches
            .as_ref()
            .map_or(0, |p| p.patch_count);
        (count, self.relax_dispatches(run))
    }

    /// The limits this engine checked its buffers against.
    pub fn limits(&self) -> BufferLimits {
        self.limits
    }

    /// The relaxation schedule of the model (rig `skin_params`).
    pub fn schedule(&self) -> RelaxRun {
        self.schedule
    }

    /// One whole frame with the model's relaxation schedule, in one submit.
    pub fn frame(&mut self, input: &FrameInput) -> Result<()> {
        self.frame_with(input, self.schedule)
    }

    /// One whole frame with the given relaxation (e.g. `RelaxRun::exactly(64)`).
    pub fn frame_with(&mut self, input: &FrameInput, run: RelaxRun) -> Result<()> {
        self.upload_transforms(input)?;
        self.submit(Stages::ALL, run)
    }

    /// slice_frames alone, from this input's segment transforms.
    pub fn run_slice_frames(&mut self, input: &FrameInput) -> Result<()> {
        self.upload_transforms(input)?;
        self.submit(
            Stages {
                slice_frames: true,
                ..Stages::NONE
            },
            RelaxRun::exactly(0),
        )
    }

    /// forward_map alone, from this input's component transforms and either the given slice
    /// frames (one per slice) or those already on the device.
    pub fn run_forward_map(
        &mut self,
        input: &FrameInput,
        frames: Option<&[SliceFrame]>,
    ) -> Result<()> {
        self.upload_transforms(input)?;
        if let Some(f) = frames {
            if f.len() != self.slice_count as usize {
                return Err(Error::input(
                    "slice frames",
                    format!(
                        "{} given, the model has {} slices",
                        f.len(),
                        self.slice_count
                    ),
                ));
            }
            if !f.is_empty() {
                self.queue
                    .write_buffer(&self.buffers.anatomy.frames, 0, bytemuck::cast_slice(f));
            }
        }
        self.submit(
            Stages {
                forward_map: true,
                ..Stages::NONE
            },
            RelaxRun::exactly(0),
        )
    }

    /// relax alone (with its checks and finalize), starting from `x = anchors`, one per vertex.
    pub fn run_relax(&mut self, anchors: &[[f32; 4]], run: RelaxRun) -> Result<()> {
        self.upload_per_vertex("anchors", &self.buffers.skin.anchors, anchors)?;
        self.submit(
            Stages {
                relax: true,
                ..Stages::NONE
            },
            run,
        )
    }

    /// normals alone, of the given positions, one per vertex.
    pub fn run_normals(&mut self, positions: &[[f32; 4]]) -> Result<()> {
        self.upload_per_vertex("positions", &self.buffers.skin.positions, positions)?;
        self.submit(
            Stages {
                normals: true,
                ..Stages::NONE
            },
            RelaxRun::exactly(0),
        )
    }

    /// The volume projection alone (`volume_projections` rounds), of the given positions with
    /// the given virtual anchors (for the correction's weights), one each per vertex; the
    /// result is read back as the positions.
    pub fn run_volume(&mut self, positions: &[[f32; 4]], anchors: &[[f32; 4]]) -> Result<()> {
        self.check_vertex_array("anchors", anchors.len())?;
        self.upload_per_vertex("positions", &self.buffers.skin.positions, positions)?;
        self.upload_per_vertex("anchors", &self.buffers.skin.anchors, anchors)?;
        self.submit(
            Stages {
                volume: true,
                ..Stages::NONE
            },
            RelaxRun::exactly(0),
        )
    }

    /// The contact steps alone (`cpu::contact::resolve_contact`), of the given positions, into
    /// the output buffer (read it back with [`Engine::read_back`]).
    pub fn run_contact(&mut self, positions: &[[f32; 4]]) -> Result<()> {
        self.upload_per_vertex("positions", &self.buffers.skin.positions, positions)?;
        self.submit(
            Stages {
                contact: true,
                ..Stages::NONE
            },
            RelaxRun::exactly(0),
        )
    }

    /// Writes `data`, one point per vertex (`what` names it in the error otherwise), to `target`.
    fn upload_per_vertex(
        &self,
        what: &str,
        target: &wgpu::Buffer,
        data: &[[f32; 4]],
    ) -> Result<()> {
        self.check_vertex_array(what, data.len())?;
        self.queue
            .write_buffer(target, 0, bytemuck::cast_slice(data));
        Ok(())
    }

    fn check_vertex_array(&self, what: &str, len: usize) -> Result<()> {
        if len != self.vertex_count as usize {
            return Err(Error::input(
                what,
                format!("{len} given, the skin has {} vertices", self.vertex_count),
            ));
        }
        Ok(())
    }

    fn upload_transforms(&mut self, input: &FrameInput) -> Result<()> {
        self.check_transforms(input)?;
        if !input.segment_world.is_empty() {
            self.queue.write_buffer(
                &self.buffers.anatomy.segments,
                0,
                bytemuck::cast_slice(&input.segment_world),
            );
        }
        if !input.component_world.is_empty() {
            self.queue.write_buffer(
                &self.buffers.anatomy.components,
                0,
                bytemuck::cast_slice(&input.component_world),
            );
        }
        Ok(())
    }

    /// One transform per segment and per rigid component, as the engine was built for: the
    /// check `Model::check_input` makes for the CPU reference, with the same error.
    fn check_transforms(&self, input: &FrameInput) -> Result<()> {
        crate::model::check_transform_counts(input, self.segment_count, self.component_count)
    }

    /// Grows the indirect-arguments buffer (and the one bind group that holds it) when a run
    /// needs more slots than any before it. Not per frame: only when the capacity grows.
    fn ensure_args(&mut self, run: &RelaxRun) -> Result<()> {
        let slots = run.slot_count();
        if slots <= self.args_slots {
            return Ok(());
        }
        let slots = slots.max(2 * self.args_slots);
        let size = slots * ARGS_SLOT_BYTES;
        check_binding(
            &self.limits,
            "indirect dispatch arguments",
            size,
            "ask for fewer relax iterations per frame",
        )?;
        let scope = ErrorScope::push(&self.device);
        self.buffers.relax.args = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("indirect args"),
            size,
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::INDIRECT
                | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        self.groups.control = self.pipelines.bind_group(
            &self.device,
            PipelineId::Control,
            "control",
            &[
                &self.buffers.relax.relax_params,
                &self.buffers.relax.control,
                &self.buffers.relax.args,
            ],
        );
        scope.pop("growing the indirect-arguments buffer")?;
        self.args_slots = slots;
        Ok(())
    }

    /// Records the chosen passes and submits them once.
    fn submit(&mut self, stages: Stages, run: RelaxRun) -> Result<()> {
        // A non-blocking poll runs a pending device-lost callback, if any.
        let _ = self.device.poll(wgpu::PollType::Poll);
        super::context::check_lost(&self.lost)?;
        if stages.relax {
            self.ensure_args(&run)?;
            let args = self.relax_args(&run);
            self.queue
                .write_buffer(&self.buffers.relax.args, 0, bytemuck::cast_slice(&args));
            self.queue.write_buffer(
                &self.buffers.relax.control,
                0,
                bytemuck::bytes_of(&run.initial_control(self.grid)),
            );
        }
        let scope = ErrorScope::push(&self.device);
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("sinew frame"),
            });
        let timed = stages == Stages::ALL && self.timestamps.is_some();
        self.record(&mut encoder, stages, &run, timed);
        if timed {
            let t = self.timestamps.as_ref().expect("timed implies timestamps");
            encoder.resolve_query_set(&t.query_set, 0..2 * PASS_COUNT, &t.resolve, 0);
        }
        self.queue.submit([encoder.finish()]);
        scope.pop("recording or submitting a frame")?;
        self.last_was_frame = stages == Stages::ALL;
        Ok(())
    }

    /// The workgroup grid of the per-vertex passes (x, y).
    pub fn vertex_grid(&self) -> (u32, u32) {
        self.grid
    }
}

/// Validation and out-of-memory errors of a block of device calls, as `Error::Gpu` rather
/// than wgpu's default (a panic in the uncaptured-error handler).
struct ErrorScope {
    validation: wgpu::ErrorScopeGuard,
    memory: wgpu::ErrorScopeGuard,
}

impl ErrorScope {
    fn push(device: &wgpu::Device) -> ErrorScope {
        let memory = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
        ErrorScope { validation, memory }
    }

    /// Pops both scopes (innermost first) and reports the first error.
    fn pop(self, what: &str) -> Result<()> {
        let validation = pollster::block_on(self.validation.pop());
        let memory = pollster::block_on(self.memory.pop());
        match validation.or(memory) {
            Some(e) => Err(Error::Gpu(format!("{what}: {e}"))),
            None => Ok(()),
        }
    }
}

/// Workgroups for `count` invocations: a row when it fits one dimension, else a 2D grid.
fn workgroup_grid(count: u32, max_per_dimension: u32, what: &str) -> Result<(u32, u32)> {
    let groups = count.div_ceil(WORKGROUP_SIZE);
    if groups <= max_per_dimension {
        return Ok((groups, 1));
    }
    let x = max_per_dimension;
    let y = groups.div_ceil(x);
    if y > max_per_dimension {
        return Err(Error::Limit {
            what: format!("{count} {what}"),
            needed: groups as u64,
            limit: "max_compute_workgroups_per_dimension (squared)",
            available: max_per_dimension as u64 * max_per_dimension as u64,
            advice: "split the skin into smaller parts".into(),
        });
    }
    Ok((x, y))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_is_a_row_until_it_must_wrap() {
        assert_eq!(workgroup_grid(1, 65535, "v").unwrap(), (1, 1));
        assert_eq!(workgroup_grid(64 * 65535, 65535, "v").unwrap(), (65535, 1));
        let (x, y) = workgroup_grid(64 * 65535 + 1, 65535, "v").unwrap();
        assert_eq!((x, y), (65535, 2));
        // A small limit wraps into rows that cover every invocation.
        let (x, y) = workgroup_grid(1000, 4, "v").unwrap();
        assert!(x * y * WORKGROUP_SIZE >= 1000 && x <= 4 && y <= 4);
        assert!(matches!(
            workgroup_grid(10_000, 4, "v"),
            Err(Error::Limit { .. })
        ));
    }

    #[test]
    fn every_relax_pair_has_a_bind_group() {
        // The ping-pong only ever uses these pairs: A -> either, then alternating.
        for n in 1..6u32 {
            let run = RelaxRun::exactly(n);
            let mut src = Side::Anchors;
            for it in 1..=n {
                let dst = if run.writes_output(it) {
                    Side::Output
                } else {
                    Side::Scratch
                };
                assert_ne!(src, dst);
                let _ = pair_index(src, dst);
                src = dst;
            }
            assert_eq!(src, Side::Output, "the last iteration writes the output");
        }
    }
}
