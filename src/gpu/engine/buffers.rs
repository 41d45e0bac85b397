//! Every buffer an engine binds: the model's static data uploaded once, the per-frame inputs
//! (segment and component transforms) and outputs (anchors, positions, normals), the
//! relaxation's scratch and control state, and the volume and contact terms' working space.
//! Their sizes were checked against the device's limits first (`plan::BufferPlan`); a term
//! that is off gets one-element stand-ins, so every bind group stays valid without holding a
//! skin-sized buffer.

use wgpu::util::DeviceExt;

use super::chunks;
use super::plan::{BufferLimits, BufferPlan};
use crate::error::Result;
use crate::gpu::schedule::{ControlGpu, RelaxRun, ARGS_SLOT_BYTES};
use crate::layout::Affine34;
use crate::model::Model;

/// The engine's buffers, by the name its passes give them.
pub(super) struct Buffers {
    pub(super) segments: wgpu::Buffer,
    pub(super) components: wgpu::Buffer,
    pub(super) muscles: wgpu::Buffer,
    pub(super) slices: wgpu::Buffer,
    pub(super) frames: wgpu::Buffer,
    pub(super) vertex_anchors: wgpu::Buffer,
    pub(super) anchor_weights: wgpu::Buffer,
    pub(super) blend_anchors: wgpu::Buffer,
    pub(super) blend_weights: wgpu::Buffer,
    pub(super) lbs_influences: wgpu::Buffer,
    pub(super) lbs_local: wgpu::Buffer,
    pub(super) anchors: wgpu::Buffer,
    pub(super) positions: wgpu::Buffer,
    /// The relaxation's ping-pong partner of `positions`.
    pub(super) scratch: wgpu::Buffer,
    pub(super) normals: wgpu::Buffer,
    pub(super) spring_blocks: wgpu::Buffer,
    /// The springs, one buffer per chunk (`chunks`: at most one storage binding each).
    pub(super) springs: Vec<wgpu::Buffer>,
    /// Per spring chunk, its `RelaxChunk` uniform.
    pub(super) chunk_uniforms: Vec<wgpu::Buffer>,
    pub(super) triangles: wgpu::Buffer,
    pub(super) triangle_offsets: wgpu::Buffer,
    pub(super) vertex_triangles: wgpu::Buffer,
    pub(super) relax_params: wgpu::Buffer,
    pub(super) control: wgpu::Buffer,
    pub(super) args: wgpu::Buffer,
    pub(super) volume_params: wgpu::Buffer,
    pub(super) gradient: wgpu::Buffer,
    pub(super) partials: wgpu::Buffer,
    pub(super) lambda: wgpu::Buffer,
    pub(super) clearance_offsets: wgpu::Buffer,
    pub(super) clearance_triangles: wgpu::Buffer,
    pub(super) clearance: wgpu::Buffer,
    pub(super) contact_params: wgpu::Buffer,
    pub(super) contact_offsets: wgpu::Buffer,
    pub(super) contact_entries: wgpu::Buffer,
    pub(super) contact_max_push: wgpu::Buffer,
    pub(super) contact_push: wgpu::Buffer,
    pub(super) unit_step: wgpu::Buffer,
    /// Vertices of the largest spring chunk (the relax dispatch grid covers it).
    pub(super) largest_chunk: u32,
    /// Whether the frame measures the skin's clearance before the volume projections.
    pub(super) clearance_on: bool,
}

impl Buffers {
    /// Creates and fills every buffer for `model`. `grid` is the per-vertex passes' workgroup
    /// grid (the volume term's partial sums have one slot per workgroup).
    pub(super) fn new(
        device: &wgpu::Device,
        model: &Model,
        plan: &BufferPlan,
        limits: &BufferLimits,
        schedule: &RelaxRun,
        grid: (u32, u32),
    ) -> Result<Buffers> {
        let v = model.vertex_count() as u64;
        use wgpu::BufferUsages as U;
        let init = |label: &str, contents: &[u8], usage: U| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage,
            })
        };
        let empty = |label: &str, size: u64, usage: U| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage,
                mapped_at_creation: false,
            })
        };

        let storage_in = U::STORAGE | U::COPY_DST;
        let segments = init(
            "segments",
            bytemuck::cast_slice(&Model::padded(
                &vec![Affine34::IDENTITY; model.body.skeleton.len()],
                Affine34::IDENTITY,
            )),
            storage_in,
        );
        let components = init(
            "components",
            bytemuck::cast_slice(&Model::padded(
                &vec![Affine34::IDENTITY; model.body.rigids.len()],
                Affine34::IDENTITY,
            )),
            storage_in,
        );
        let muscles = init(
            "muscles",
            bytemuck::cast_slice(&Model::padded(
                &model.packed.muscles,
                bytemuck::Zeroable::zeroed(),
            )),
            storage_in,
        );
        let slices = init(
            "slices",
            bytemuck::cast_slice(&Model::padded(
                &model.packed.slices,
                bytemuck::Zeroable::zeroed(),
            )),
            storage_in,
        );
        let frames = empty(
            "slice frames",
            plan.frames,
            U::STORAGE | U::COPY_SRC | U::COPY_DST,
        );
        let vertex_anchors = init(
            "vertex anchors",
            bytemuck::cast_slice(&model.anchors),
            storage_in,
        );
        let anchor_weights = init(
            "anchor weights",
            bytemuck::cast_slice(&Model::padded(&model.anchor_weights, 1.0f32)),
            storage_in,
        );
        let blend_anchors = init(
            "blend anchors",
            bytemuck::cast_slice(&model.blend_anchors),
            storage_in,
        );
        let blend_weights = init(
            "blend weights",
            bytemuck::cast_slice(&Model::padded(&model.blend_weights, 0.0f32)),
            storage_in,
        );
        // One dummy entry each when the model does not blend toward LBS (the shader then
        // skips every vertex past the first, and the first's weights are zero).
        let lbs_influences = init(
            "lbs influences",
            bytemuck::cast_slice(&Model::padded(
                &model.lbs_influences,
                bytemuck::Zeroable::zeroed(),
            )),
            storage_in,
        );
        let lbs_local = init(
            "lbs local points",
            bytemuck::cast_slice(if model.lbs_local.is_empty() {
                &[[0.0f32; 4]; 4][..]
            } else {
                &model.lbs_local[..]
            }),
            storage_in,
        );
        let anchors = empty("anchors", 16 * v, U::STORAGE | U::COPY_SRC | U::COPY_DST);
        let positions = empty(
            "positions",
            16 * v,
            U::STORAGE | U::VERTEX | U::COPY_SRC | U::COPY_DST,
        );
        let scratch = empty("relax scratch", 16 * v, U::STORAGE);
        let normals = empty("normals", 16 * v, U::STORAGE | U::VERTEX | U::COPY_SRC);
        // The springs slot-major in blocks of `cpu::relax::LANES` vertices (relax.wgsl), in
        // as many buffers as the binding limit asks for (`chunks`).
        let (blocks, blocked) =
            crate::cpu::relax::SpringBlocks::new(&model.spring_offsets, &model.springs)
                .gpu_layout();
        let spring_blocks = init(
            "spring blocks",
            bytemuck::cast_slice(&Model::padded(&blocks, [0u32; 2])),
            storage_in,
        );
        let spring_limit = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size);
        let spring_chunks = chunks::spring_chunks(&blocks, spring_limit)?;
        let chunk_params: Vec<_> = spring_chunks
            .iter()
            .map(|c| chunks::chunk_params(&blocks, c, v as u32))
            .collect();
        let largest_chunk = chunk_params
            .iter()
            .map(|c| c.vertex_end.saturating_sub(c.first_vertex))
            .max()
            .unwrap_or(0);
        let springs: Vec<wgpu::Buffer> = spring_chunks
            .iter()
            .map(|c| {
                init(
                    "springs",
                    bytemuck::cast_slice(&Model::padded(
                        chunks::chunk_springs(&blocks, &blocked, c),
                        bytemuck::Zeroable::zeroed(),
                    )),
                    storage_in,
                )
            })
            .collect();
        let chunk_uniforms: Vec<wgpu::Buffer> = chunk_params
            .iter()
            .map(|c| init("relax chunk", bytemuck::bytes_of(c), U::UNIFORM))
            .collect();
        let triangles = init(
            "triangles",
            bytemuck::cast_slice(&Model::padded(&model.skin.triangles, [0u32; 3])),
            storage_in,
        );
        let triangle_offsets = init(
            "triangle offsets",
            bytemuck::cast_slice(&model.skin.triangle_offsets),
            storage_in,
        );
        let vertex_triangles = init(
            "vertex triangles",
            bytemuck::cast_slice(&Model::padded(&model.skin.vertex_triangles, 0u32)),
            storage_in,
        );
        let relax_params = init(
            "relax params",
            bytemuck::bytes_of(&model.relax_params),
            U::UNIFORM | U::COPY_DST,
        );
        let control = empty(
            "control",
            std::mem::size_of::<ControlGpu>() as u64,
            U::STORAGE | U::COPY_SRC | U::COPY_DST,
        );
        let args_slots = schedule.slot_count();
        let args = empty(
            "indirect args",
            args_slots * ARGS_SLOT_BYTES,
            U::STORAGE | U::INDIRECT | U::COPY_DST,
        );

        let volume_params = init(
            "volume params",
            bytemuck::bytes_of(&crate::layout::VolumeParams {
                partial_count: grid.0 * grid.1,
                ..model.volume_params
            }),
            U::UNIFORM,
        );
        // Off, the passes are never recorded: one-element stand-ins keep the bind groups valid
        // without holding a skin-sized buffer.
        let volume_on = model.params.volume_projections > 0;
        let gradient = empty(
            "volume gradient",
            if volume_on { 16 * v } else { 16 },
            U::STORAGE,
        );
        let partials = empty(
            "volume partials",
            if volume_on {
                8 * (grid.0 as u64 * grid.1 as u64)
            } else {
                8
            },
            U::STORAGE,
        );
        let lambda = empty("volume lambda", 16, U::STORAGE);
        // One dummy entry each without clearance (volume_params.clearance is then 0).
        let clearance_offsets = init(
            "clearance offsets",
            bytemuck::cast_slice(&Model::padded(&model.clearance_offsets, 0u32)),
            storage_in,
        );
        let clearance_triangles = init(
            "clearance triangles",
            bytemuck::cast_slice(&Model::padded(&model.clearance_triangles, 0u32)),
            storage_in,
        );
        let clearance_on = volume_on && model.volume_params.clearance > 0.0;
        let clearance = empty(
            "clearance factors",
            if clearance_on { 4 * v } else { 4 },
            U::STORAGE,
        );
        // Contact: off, one-element stand-ins as for the volume term.
        let contact_on = model.contact_steps() > 0;
        let contact_params = init(
            "contact params",
            bytemuck::bytes_of(&model.contact_params),
            U::UNIFORM,
        );
        let contact_offsets = init(
            "contact offsets",
            bytemuck::cast_slice(&Model::padded(&model.contact_offsets, 0u32)),
            storage_in,
        );
        let contact_entries = init(
            "contact entries",
            bytemuck::cast_slice(&Model::padded(&model.contact_entries, [0u32; 2])),
            storage_in,
        );
        let contact_max_push = init(
            "contact max push",
            bytemuck::cast_slice(&Model::padded(&model.contact_max_push, 0.0f32)),
            storage_in,
        );
        let contact_push = empty(
            "contact push",
            if contact_on { 16 * v } else { 16 },
            U::STORAGE,
        );
        let unit_step = init(
            "contact unit step",
            bytemuck::cast_slice(&crate::cpu::contact::UNIT_STEP),
            U::STORAGE,
        );
        Ok(Buffers {
            segments,
            components,
            muscles,
            slices,
            frames,
            vertex_anchors,
            anchor_weights,
            blend_anchors,
            blend_weights,
            lbs_influences,
            lbs_local,
            anchors,
            positions,
            scratch,
            normals,
            spring_blocks,
            springs,
            chunk_uniforms,
            triangles,
            triangle_offsets,
            vertex_triangles,
            relax_params,
            control,
            args,
            volume_params,
            gradient,
            partials,
            lambda,
            clearance_offsets,
            clearance_triangles,
            clearance,
            contact_params,
            contact_offsets,
            contact_entries,
            contact_max_push,
            contact_push,
            unit_step,
            largest_chunk,
            clearance_on,
        })
    }
}
