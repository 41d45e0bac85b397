//! Every buffer an engine binds: the model's static data uploaded once, the per-frame inputs
//! (segment and component transforms) and outputs (anchors, positions, normals), the
//! relaxation's scratch and control state, and the volume and contact terms' working space,
//! made in one function per group. Their sizes were checked against the device's limits first
//! (`plan::BufferPlan`); a term that is off gets one-element stand-ins, so every bind group
//! stays valid without holding a skin-sized buffer.

use wgpu::util::DeviceExt;
use wgpu::BufferUsages as U;

use super::chunks;
use super::plan::{BufferLimits, BufferPlan};
use crate::error::Result;
use crate::gpu::schedule::{ControlGpu, RelaxRun, ARGS_SLOT_BYTES};
use crate::layout::{Affine34, PatchParams, Spring};
use crate::model::Model;

/// Static data the passes read, and the frame's transforms (written by `queue.write_buffer`).
const STORAGE_IN: U = U::STORAGE.union(U::COPY_DST);

/// The engine's buffers, by group.
pub(super) struct Buffers {
    pub(super) anatomy: AnatomyBuffers,
    pub(super) skin: SkinBuffers,
    pub(super) relax: RelaxBuffers,
    pub(super) volume: VolumeBuffers,
    pub(super) contact: ContactBuffers,
}

/// What `slice_frames` and `forward_map` read: the frame's segment and component transforms,
/// the muscles and their slices (and the slice frames they make), each vertex's anchor and
/// blends.
pub(super) struct AnatomyBuffers {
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
}

/// The skin's per-vertex outputs (anchors `A`, positions, normals, the relaxation's scratch)
/// and its triangles.
pub(super) struct SkinBuffers {
    pub(super) anchors: wgpu::Buffer,
    pub(super) positions: wgpu::Buffer,
    /// The relaxation's ping-pong partner of `positions`.
    pub(super) scratch: wgpu::Buffer,
    pub(super) normals: wgpu::Buffer,
    pub(super) triangles: wgpu::Buffer,
    pub(super) triangle_offsets: wgpu::Buffer,
    pub(super) vertex_triangles: wgpu::Buffer,
}

/// The relaxation: springs, its parameters, and the convergence control with its indirect
/// dispatch arguments (`gpu::schedule`).
pub(super) struct RelaxBuffers {
    pub(super) spring_blocks: wgpu::Buffer,
    /// The springs, one buffer per chunk (`chunks`: at most one storage binding each).
    pub(super) springs: Vec<wgpu::Buffer>,
    /// Per spring chunk, its `RelaxChunk` uniform.
    pub(super) chunk_uniforms: Vec<wgpu::Buffer>,
    pub(super) relax_params: wgpu::Buffer,
    pub(super) control: wgpu::Buffer,
    pub(super) args: wgpu::Buffer,
    /// Vertices of the largest spring chunk (the relax dispatch grid covers it).
    pub(super) largest_chunk: u32,
    /// The patch plan of several iterations per dispatch, where it is on and fits.
    pub(super) patches: Option<PatchBuffers>,
}

/// A [`crate::cpu::relax::RelaxPatches`] plan on the device (`relax_patch.wgsl`).
pub(super) struct PatchBuffers {
    pub(super) table: wgpu::Buffer,
    pub(super) local_vertex: wgpu::Buffer,
    pub(super) local_offsets: wgpu::Buffer,
    pub(super) local_springs: wgpu::Buffer,
    /// `PatchParams`, rewritten with each run's iteration counts: `[0]` for the dispatch that
    /// starts from the anchors, `[1]` for the others.
    pub(super) params: [wgpu::Buffer; 2],
    /// True when one patch holds the whole skin (`RelaxPatches::whole`).
    pub(super) whole: bool,
    pub(super) patch_count: u32,
    pub(super) rings: u32,
    pub(super) max_iterations: u32,
}

/// The volume term's working space and its clearance candidates (`cpu::volume`).
pub(super) struct VolumeBuffers {
    pub(super) volume_params: wgpu::Buffer,
    pub(super) gradient: wgpu::Buffer,
    pub(super) partials: wgpu::Buffer,
    pub(super) lambda: wgpu::Buffer,
    pub(super) clearance_offsets: wgpu::Buffer,
    pub(super) clearance_triangles: wgpu::Buffer,
    pub(super) clearance: wgpu::Buffer,
    /// Whether the frame measures the skin's clearance before the projections.
    pub(super) clearance_on: bool,
}

/// The contact term's rest data, its per-step hash of the triangles and its pushes
/// (`cpu::contact`; the arrays of `cpu::contact::ContactGrid`).
pub(super) struct ContactBuffers {
    pub(super) contact_params: wgpu::Buffer,
    pub(super) rest: wgpu::Buffer,
    pub(super) rest_normals: wgpu::Buffer,
    pub(super) bounds: wgpu::Buffer,
    pub(super) table: wgpu::Buffer,
    pub(super) chunk_sums: wgpu::Buffer,
    pub(super) starts: wgpu::Buffer,
    pub(super) keys: wgpu::Buffer,
    pub(super) cell_corners: wgpu::Buffer,
    pub(super) cell_planes: wgpu::Buffer,
    pub(super) contact_push: wgpu::Buffer,
    pub(super) unit_step: wgpu::Buffer,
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
        relax_patches: bool,
    ) -> Result<Buffers> {
        let up = Upload {
            device,
            vertices: model.vertex_count() as u64,
        };
        Ok(Buffers {
            anatomy: anatomy(&up, model, plan),
            skin: skin(&up, model),
            relax: relax(&up, model, limits, schedule, relax_patches)?,
            volume: volume(&up, model, grid),
            contact: contact(&up, model),
        })
    }
}

/// Creates buffers on one device for a skin of `vertices` vertices.
struct Upload<'d> {
    device: &'d wgpu::Device,
    vertices: u64,
}

impl Upload<'_> {
    /// A buffer holding `contents`.
    fn init(&self, label: &str, contents: &[u8], usage: U) -> wgpu::Buffer {
        self.device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage,
            })
    }

    /// A buffer of `size` bytes the passes fill.
    fn empty(&self, label: &str, size: u64, usage: U) -> wgpu::Buffer {
        self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size,
            usage,
            mapped_at_creation: false,
        })
    }
}

/// The anatomy and anchors, uploaded; transforms at identity until the first frame.
fn anatomy(up: &Upload, model: &Model, plan: &BufferPlan) -> AnatomyBuffers {
    let segments = up.init(
        "segments",
        bytemuck::cast_slice(&Model::padded(
            &vec![Affine34::IDENTITY; model.body.skeleton.len()],
            Affine34::IDENTITY,
        )),
        STORAGE_IN,
    );
    let components = up.init(
        "components",
        bytemuck::cast_slice(&Model::padded(
            &vec![Affine34::IDENTITY; model.body.rigids.len()],
            Affine34::IDENTITY,
        )),
        STORAGE_IN,
    );
    let muscles = up.init(
        "muscles",
        bytemuck::cast_slice(&Model::padded(
            &model.packed.muscles,
            bytemuck::Zeroable::zeroed(),
        )),
        STORAGE_IN,
    );
    let slices = up.init(
        "slices",
        bytemuck::cast_slice(&Model::padded(
            &model.packed.slices,
            bytemuck::Zeroable::zeroed(),
        )),
        STORAGE_IN,
    );
    let frames = up.empty(
        "slice frames",
        plan.frames,
        U::STORAGE | U::COPY_SRC | U::COPY_DST,
    );
    let vertex_anchors = up.init(
        "vertex anchors",
        bytemuck::cast_slice(&model.anchors),
        STORAGE_IN,
    );
    let anchor_weights = up.init(
        "anchor weights",
        bytemuck::cast_slice(&Model::padded(&model.anchor_weights, 1.0f32)),
        STORAGE_IN,
    );
    let blend_anchors = up.init(
        "blend anchors",
        bytemuck::cast_slice(&model.blend_anchors),
        STORAGE_IN,
    );
    let blend_weights = up.init(
        "blend weights",
        bytemuck::cast_slice(&Model::padded(&model.blend_weights, 0.0f32)),
        STORAGE_IN,
    );
    // One dummy entry each when the model does not blend toward LBS (the shader then
    // skips every vertex past the first, and the first's weights are zero).
    let lbs_influences = up.init(
        "lbs influences",
        bytemuck::cast_slice(&Model::padded(
            &model.lbs_influences,
            bytemuck::Zeroable::zeroed(),
        )),
        STORAGE_IN,
    );
    let lbs_local = up.init(
        "lbs local points",
        bytemuck::cast_slice(if model.lbs_local.is_empty() {
            &[[0.0f32; 4]; 4][..]
        } else {
            &model.lbs_local[..]
        }),
        STORAGE_IN,
    );
    AnatomyBuffers {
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
    }
}

/// The skin's outputs (empty) and triangles.
fn skin(up: &Upload, model: &Model) -> SkinBuffers {
    let anchors = up.empty(
        "anchors",
        16 * up.vertices,
        U::STORAGE | U::COPY_SRC | U::COPY_DST,
    );
    let positions = up.empty(
        "positions",
        16 * up.vertices,
        U::STORAGE | U::VERTEX | U::COPY_SRC | U::COPY_DST,
    );
    let scratch = up.empty("relax scratch", 16 * up.vertices, U::STORAGE);
    let normals = up.empty(
        "normals",
        16 * up.vertices,
        U::STORAGE | U::VERTEX | U::COPY_SRC,
    );
    let triangles = up.init(
        "triangles",
        bytemuck::cast_slice(&Model::padded(&model.skin.triangles, [0u32; 3])),
        STORAGE_IN,
    );
    let triangle_offsets = up.init(
        "triangle offsets",
        bytemuck::cast_slice(&model.skin.triangle_offsets),
        STORAGE_IN,
    );
    let vertex_triangles = up.init(
        "vertex triangles",
        bytemuck::cast_slice(&Model::padded(&model.skin.vertex_triangles, 0u32)),
        STORAGE_IN,
    );
    SkinBuffers {
        anchors,
        positions,
        scratch,
        normals,
        triangles,
        triangle_offsets,
        vertex_triangles,
    }
}

/// The springs, split into chunks of one binding each, and the relaxation's control.
fn relax(
    up: &Upload,
    model: &Model,
    limits: &BufferLimits,
    schedule: &RelaxRun,
    relax_patches: bool,
) -> Result<RelaxBuffers> {
    // The springs slot-major in blocks of `cpu::relax::LANES` vertices (relax.wgsl), in
    // as many buffers as the binding limit asks for (`chunks`).
    let (blocks, blocked) =
        crate::cpu::relax::SpringBlocks::new(model.spring_offsets(), &model.springs).gpu_layout();
    let spring_blocks = up.init(
        "spring blocks",
        bytemuck::cast_slice(&Model::padded(&blocks, [0u32; 2])),
        STORAGE_IN,
    );
    let spring_limit = limits
        .max_storage_buffer_binding_size
        .min(limits.max_buffer_size);
    let spring_chunks = chunks::spring_chunks(&blocks, spring_limit)?;
    let chunk_params: Vec<_> = spring_chunks
        .iter()
        .map(|c| chunks::chunk_params(&blocks, c, up.vertices as u32))
        .collect();
    let largest_chunk = chunk_params
        .iter()
        .map(|c| c.vertex_end.saturating_sub(c.first_vertex))
        .max()
        .unwrap_or(0);
    let springs: Vec<wgpu::Buffer> = spring_chunks
        .iter()
        .map(|c| {
            up.init(
                "springs",
                bytemuck::cast_slice(&Model::padded(
                    chunks::chunk_springs(&blocks, &blocked, c),
                    bytemuck::Zeroable::zeroed(),
                )),
                STORAGE_IN,
            )
        })
        .collect();
    let chunk_uniforms: Vec<wgpu::Buffer> = chunk_params
        .iter()
        .map(|c| up.init("relax chunk", bytemuck::bytes_of(c), U::UNIFORM))
        .collect();
    let relax_params = up.init(
        "relax params",
        bytemuck::bytes_of(&model.relax_params),
        U::UNIFORM | U::COPY_DST,
    );
    let control = up.empty(
        "control",
        std::mem::size_of::<ControlGpu>() as u64,
        U::STORAGE | U::COPY_SRC | U::COPY_DST,
    );
    let args_slots = schedule.slot_count();
    let args = up.empty(
        "indirect args",
        args_slots * ARGS_SLOT_BYTES,
        U::STORAGE | U::INDIRECT | U::COPY_DST,
    );
    // Patched dispatches where the springs take one binding and the plan's arrays do too
    // (they copy the halo's springs, so they are larger than the skin's).
    let patches = if relax_patches && springs.len() == 1 {
        let capacity = crate::gpu::pipelines::Pipelines::patch_capacity(up.device);
        patch_buffers(up, model, spring_limit, capacity)
    } else {
        None
    };
    Ok(RelaxBuffers {
        spring_blocks,
        springs,
        chunk_uniforms,
        relax_params,
        control,
        args,
        largest_chunk,
        patches,
    })
}

/// The patch plan's buffers, or `None` when the skin has no plan (`RelaxPatches::new`) or its
/// arrays exceed one binding (then every iteration is its own dispatch, as without patches).
fn patch_buffers(
    up: &Upload,
    model: &Model,
    binding_limit: u64,
    capacity: usize,
) -> Option<PatchBuffers> {
    let plan =
        crate::cpu::relax::RelaxPatches::new(model.spring_offsets(), &model.springs, capacity)?;
    let largest = [
        4 * plan.info.len() as u64,
        4 * plan.local_vertex.len() as u64,
        4 * plan.local_offsets.len() as u64,
        std::mem::size_of::<Spring>() as u64 * plan.local_springs.len() as u64,
    ]
    .into_iter()
    .max()
    .unwrap_or(0);
    if largest > binding_limit {
        return None;
    }
    let u32s = |label: &str, v: &[u32]| {
        up.init(
            label,
            bytemuck::cast_slice(&Model::padded(v, 0u32)),
            STORAGE_IN,
        )
    };
    Some(PatchBuffers {
        table: u32s("relax patches", &plan.info),
        local_vertex: u32s("patch local vertices", &plan.local_vertex),
        local_offsets: u32s("patch spring offsets", &plan.local_offsets),
        local_springs: up.init(
            "patch springs",
            bytemuck::cast_slice(&Model::padded(
                &plan.local_springs,
                bytemuck::Zeroable::zeroed(),
            )),
            STORAGE_IN,
        ),
        params: ["first patch params", "patch params"].map(|label| {
            up.init(
                label,
                bytemuck::bytes_of(&PatchParams::default()),
                U::UNIFORM | U::COPY_DST,
            )
        }),
        whole: plan.whole,
        patch_count: plan.patch_count() as u32,
        rings: plan.rings,
        max_iterations: plan.max_iterations(),
    })
}

/// The volume term's buffers (stand-ins when it is off).
fn volume(up: &Upload, model: &Model, grid: (u32, u32)) -> VolumeBuffers {
    let volume_params = up.init(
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
    let gradient = up.empty(
        "volume gradient",
        if volume_on { 16 * up.vertices } else { 16 },
        U::STORAGE,
    );
    let partials = up.empty(
        "volume partials",
        if volume_on {
            8 * (grid.0 as u64 * grid.1 as u64)
        } else {
            8
        },
        U::STORAGE,
    );
    let lambda = up.empty("volume lambda", 16, U::STORAGE);
    // One dummy entry each without clearance (volume_params.clearance is then 0).
    let clearance_offsets = up.init(
        "clearance offsets",
        bytemuck::cast_slice(&Model::padded(&model.clearance_offsets, 0u32)),
        STORAGE_IN,
    );
    let clearance_triangles = up.init(
        "clearance triangles",
        bytemuck::cast_slice(&Model::padded(&model.clearance_triangles, 0u32)),
        STORAGE_IN,
    );
    let clearance_on = volume_on && model.volume_params.clearance > 0.0;
    let clearance = up.empty(
        "clearance factors",
        if clearance_on { 4 * up.vertices } else { 4 },
        U::STORAGE,
    );
    VolumeBuffers {
        volume_params,
        gradient,
        partials,
        lambda,
        clearance_offsets,
        clearance_triangles,
        clearance,
        clearance_on,
    }
}

/// The contact term's buffers (one-element stand-ins when it is off). The table and the
/// radius in `bounds` start at zero and every step leaves them there (`cpu::contact`).
fn contact(up: &Upload, model: &Model) -> ContactBuffers {
    let on = model.contact_steps() > 0;
    let p = &model.contact_params;
    let (v, t) = if on {
        (up.vertices, u64::from(p.triangle_count).max(1))
    } else {
        (1, 1)
    };
    let entries = if on {
        crate::layout::table_entries(p) as u64
    } else {
        1
    };
    ContactBuffers {
        contact_params: up.init(
            "contact params",
            bytemuck::bytes_of(&model.contact_params),
            U::UNIFORM,
        ),
        rest: up.init(
            "contact rest positions",
            bytemuck::cast_slice(&Model::padded(&model.contact_rest, [0.0f32; 4])),
            STORAGE_IN,
        ),
        rest_normals: up.init(
            "contact rest normals",
            bytemuck::cast_slice(&Model::padded(&model.contact_rest_normals, [0.0f32; 4])),
            STORAGE_IN,
        ),
        bounds: up.empty("contact bounds", 8, STORAGE_IN),
        table: up.empty("contact table", 4 * entries, STORAGE_IN),
        chunk_sums: up.empty(
            "contact chunk sums",
            4 * u64::from(p.chunk_count.max(1)),
            STORAGE_IN,
        ),
        starts: up.empty("contact starts", 4 * (entries + 1), STORAGE_IN),
        keys: up.empty("contact keys", 4 * t, STORAGE_IN),
        cell_corners: up.empty("contact cell corners", 16 * t, STORAGE_IN),
        cell_planes: up.empty("contact cell planes", 16 * t, STORAGE_IN),
        contact_push: up.empty("contact push", 16 * v, U::STORAGE),
        unit_step: up.init(
            "contact unit step",
            bytemuck::cast_slice(&crate::cpu::contact::UNIT_STEP),
            U::STORAGE,
        ),
    }
}
