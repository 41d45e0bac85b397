//! Every compute pipeline in one table: its name (the shader's stem, the `cpu::` twin's name),
//! its WGSL source (`common.wgsl` followed by the pass), and its bindings in binding order.
//! Bind group layouts and pipelines are built from this table and nowhere else, so a binding
//! is declared exactly once on the Rust side (the tests check the table against naga's
//! reflection of each shader).

use crate::error::{Error, Result};

use super::TRUSTED_SHADERS;
use crate::layout::WORKGROUP_SIZE;

/// How a pass sees one binding.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BindingKind {
    /// `var<uniform>`.
    Uniform,
    /// `var<storage, read>`.
    ReadOnly,
    /// `var<storage, read_write>`.
    ReadWrite,
}

/// One pipeline: group 0 holds `bindings` at binding 0, 1, ...; the entry point is `main`.
#[derive(Clone, Copy, Debug)]
pub struct PipelineDecl {
    /// The shader's file stem in `shaders/` and the name of its `cpu::` twin (`relax`).
    pub name: &'static str,
    /// The whole WGSL module compiled: `common.wgsl` followed by the pass's own file.
    pub source: &'static str,
    /// How the pass sees each binding of group 0, in `@binding(n)` order from 0.
    pub bindings: &'static [BindingKind],
}

/// The shared WGSL prelude: structs, constants, helpers.
pub const COMMON_WGSL: &str = include_str!("../../shaders/common.wgsl");

macro_rules! pipeline {
    ($name:ident, [$($kind:ident),* $(,)?]) => {
        PipelineDecl {
            name: stringify!($name),
            source: concat!(
                include_str!("../../shaders/common.wgsl"),
                include_str!(concat!("../../shaders/", stringify!($name), ".wgsl"))
            ),
            bindings: &[$(BindingKind::$kind),*],
        }
    };
}

/// Names for the rows of [`PIPELINES`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PipelineId {
    /// One invocation per muscle slice: the slices' world frames (SPEC §3).
    SliceFrames = 0,
    /// Each skin vertex's virtual anchor carried into world space, A (SPEC §5.3).
    ForwardMap = 1,
    /// One Jacobi iteration of the skin's springs over one chunk of springs (SPEC §5.4).
    Relax = 2,
    /// The largest step of an iteration, max |x_new - x_old|, for the convergence check.
    Residual = 3,
    /// One thread: compares the step with the tolerance and zeroes the dispatches still to come.
    Control = 4,
    /// Copies the scratch positions into the output when relaxation stops on the other parity.
    Finalize = 5,
    /// Area-weighted vertex normals, gathered per vertex over its triangles (SPEC §5.5).
    Normals = 6,
    /// Per vertex the enclosed volume's gradient and its share of the correction.
    VolumeGradient = 7,
    /// One thread: the volume projection's step λ from the workgroups' partial sums.
    VolumeLambda = 8,
    /// x += λ w g: the volume projection's step (also adds contact's push, with λ = 1).
    VolumeApply = 9,
    /// Per vertex its clearance factor in [0, 1] from the distance to other skin.
    VolumeClearance = 10,
    /// The largest triangle radius, which sizes the contact hash's cells.
    ContactBounds = 11,
    /// Per triangle its hash key (cell, normal class) and the count of each key.
    ContactCount = 12,
    /// The sum of each chunk of the contact hash table (first step of the prefix scan).
    ContactScanSums = 13,
    /// One invocation: the chunk sums become their exclusive prefix; the step's cell side.
    ContactScanChunks = 14,
    /// Per chunk the table's exclusive prefix: the first slot of every key.
    ContactScanStarts = 15,
    /// Per triangle its slot of its key, and there its corners, index and plane.
    ContactScatter = 16,
    /// Per vertex the push out of the skin it is entering, from the 27 cells around it.
    Contact = 17,
    /// Several Jacobi iterations in one dispatch, one patch per workgroup in its memory.
    RelaxPatch = 18,
}

impl PipelineId {
    /// Every id, in table order.
    pub const ALL: [PipelineId; 19] = [
        PipelineId::SliceFrames,
        PipelineId::ForwardMap,
        PipelineId::Relax,
        PipelineId::Residual,
        PipelineId::Control,
        PipelineId::Finalize,
        PipelineId::Normals,
        PipelineId::VolumeGradient,
        PipelineId::VolumeLambda,
        PipelineId::VolumeApply,
        PipelineId::VolumeClearance,
        PipelineId::ContactBounds,
        PipelineId::ContactCount,
        PipelineId::ContactScanSums,
        PipelineId::ContactScanChunks,
        PipelineId::ContactScanStarts,
        PipelineId::ContactScatter,
        PipelineId::Contact,
        PipelineId::RelaxPatch,
    ];

    /// The pass's name: its shader's stem and its row's name in [`PIPELINES`].
    pub fn name(self) -> &'static str {
        match self {
            PipelineId::SliceFrames => "slice_frames",
            PipelineId::ForwardMap => "forward_map",
            PipelineId::Relax => "relax",
            PipelineId::Residual => "residual",
            PipelineId::Control => "control",
            PipelineId::Finalize => "finalize",
            PipelineId::Normals => "normals",
            PipelineId::VolumeGradient => "volume_gradient",
            PipelineId::VolumeLambda => "volume_lambda",
            PipelineId::VolumeApply => "volume_apply",
            PipelineId::VolumeClearance => "volume_clearance",
            PipelineId::ContactBounds => "contact_bounds",
            PipelineId::ContactCount => "contact_count",
            PipelineId::ContactScanSums => "contact_scan_sums",
            PipelineId::ContactScanChunks => "contact_scan_chunks",
            PipelineId::ContactScanStarts => "contact_scan_starts",
            PipelineId::ContactScatter => "contact_scatter",
            PipelineId::Contact => "contact",
            PipelineId::RelaxPatch => "relax_patch",
        }
    }

    /// Its row of [`PIPELINES`].
    pub fn decl(self) -> &'static PipelineDecl {
        &PIPELINES[self as usize]
    }
}

/// The table. Binding order is the shader's `@binding(n)` order.
pub const PIPELINES: [PipelineDecl; 19] = [
    // segments, muscles, slices -> frames
    pipeline!(slice_frames, [ReadOnly, ReadOnly, ReadOnly, ReadWrite]),
    // components, frames, vertex anchors, anchor weights, blend anchors, blend weights,
    // segments, LBS influences, LBS local points -> anchors A
    pipeline!(
        forward_map,
        [
            ReadOnly, ReadOnly, ReadOnly, ReadOnly, ReadOnly, ReadOnly, ReadOnly, ReadOnly,
            ReadOnly, ReadWrite
        ]
    ),
    // params, anchors A, spring blocks, springs (of the chunk), x, the chunk -> x_out
    pipeline!(
        relax,
        [Uniform, ReadOnly, ReadOnly, ReadOnly, ReadOnly, Uniform, ReadWrite]
    ),
    // x_new, x_old -> control (atomic max of the step)
    pipeline!(residual, [ReadOnly, ReadOnly, ReadWrite]),
    // params -> control, indirect arguments
    pipeline!(control, [Uniform, ReadWrite, ReadWrite]),
    // scratch -> positions
    pipeline!(finalize, [ReadOnly, ReadWrite]),
    // positions, triangles, triangle offsets, vertex triangles -> normals
    pipeline!(normals, [ReadOnly, ReadOnly, ReadOnly, ReadOnly, ReadWrite]),
    // params, positions, anchors A, triangles, triangle offsets, vertex triangles, clearance
    // factors -> gradient (and weights), partials
    pipeline!(
        volume_gradient,
        [
            Uniform, ReadOnly, ReadOnly, ReadOnly, ReadOnly, ReadOnly, ReadOnly, ReadWrite,
            ReadWrite
        ]
    ),
    // params, partials -> lambda
    pipeline!(volume_lambda, [Uniform, ReadOnly, ReadWrite]),
    // gradient, lambda -> positions
    pipeline!(volume_apply, [ReadOnly, ReadOnly, ReadWrite]),
    // params, positions, triangles, clearance offsets, clearance triangles -> clearance factors
    pipeline!(
        volume_clearance,
        [Uniform, ReadOnly, ReadOnly, ReadOnly, ReadOnly, ReadWrite]
    ),
    // params, positions, triangles -> bounds (largest triangle radius)
    pipeline!(contact_bounds, [Uniform, ReadOnly, ReadOnly, ReadWrite]),
    // params, positions, triangles, bounds -> table (counts), keys
    pipeline!(
        contact_count,
        [Uniform, ReadOnly, ReadOnly, ReadOnly, ReadWrite, ReadWrite]
    ),
    // params, table -> chunk sums
    pipeline!(contact_scan_sums, [Uniform, ReadOnly, ReadWrite]),
    // params -> bounds (cell side), chunk sums (their prefix), starts (the total)
    pipeline!(
        contact_scan_chunks,
        [Uniform, ReadWrite, ReadWrite, ReadWrite]
    ),
    // params, table, chunk sums -> starts
    pipeline!(
        contact_scan_starts,
        [Uniform, ReadOnly, ReadOnly, ReadWrite]
    ),
    // params, positions, triangles, keys, starts -> table (back to zero), cell corners, planes
    pipeline!(
        contact_scatter,
        [Uniform, ReadOnly, ReadOnly, ReadOnly, ReadOnly, ReadWrite, ReadWrite, ReadWrite]
    ),
    // params, positions, normals, rest positions, rest normals, bounds, starts, cell corners,
    // cell planes -> push
    pipeline!(
        contact,
        [
            Uniform, ReadOnly, ReadOnly, ReadOnly, ReadOnly, ReadOnly, ReadOnly, ReadOnly,
            ReadOnly, ReadWrite
        ]
    ),
    // params, anchors A, patch table, local vertices, local spring offsets, local springs, x,
    // patch params -> x_out, control (the step, on a one-patch skin) (several iterations per
    // dispatch: cpu::relax::patches)
    pipeline!(
        relax_patch,
        [
            Uniform, ReadOnly, ReadOnly, ReadOnly, ReadOnly, ReadOnly, ReadOnly, Uniform,
            ReadWrite, ReadWrite
        ]
    ),
];

/// The built pipelines, indexed by [`PipelineId`].
pub struct Pipelines {
    /// Each pass's group-0 bind group layout, indexed by `PipelineId as usize`.
    pub layouts: Vec<wgpu::BindGroupLayout>,
    /// Each pass's compute pipeline (entry point `main`), indexed by `PipelineId as usize`.
    pub pipelines: Vec<wgpu::ComputePipeline>,
}

impl Pipelines {
    /// Local vertices one `relax_patch` workgroup holds on `device`
    /// (`cpu::relax::patches::capacity_for` its workgroup memory).
    pub fn patch_capacity(device: &wgpu::Device) -> usize {
        crate::cpu::relax::patches::capacity_for(device.limits().max_compute_workgroup_storage_size)
    }

    /// Builds every row of the table. Shader or layout errors come back as `Error::Gpu` (the
    /// caller holds an error scope around this).
    pub fn new(device: &wgpu::Device) -> Result<Pipelines> {
        let mut layouts = Vec::with_capacity(PIPELINES.len());
        let mut pipelines = Vec::with_capacity(PIPELINES.len());
        let constants = [("WORKGROUP_SIZE", WORKGROUP_SIZE as f64)];
        // relax_patch's workgroup array holds as many vertices as this device's memory allows.
        let patch_constants = [
            constants[0],
            ("PATCH_CAPACITY", Pipelines::patch_capacity(device) as f64),
        ];
        for (decl, id) in PIPELINES.iter().zip(PipelineId::ALL) {
            let min_sizes = min_binding_sizes(decl)?;
            let entries: Vec<wgpu::BindGroupLayoutEntry> = decl
                .bindings
                .iter()
                .enumerate()
                .map(|(i, kind)| wgpu::BindGroupLayoutEntry {
                    binding: i as u32,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Buffer {
                        ty: match kind {
                            BindingKind::Uniform => wgpu::BufferBindingType::Uniform,
                            BindingKind::ReadOnly => {
                                wgpu::BufferBindingType::Storage { read_only: true }
                            }
                            BindingKind::ReadWrite => {
                                wgpu::BufferBindingType::Storage { read_only: false }
                            }
                        },
                        has_dynamic_offset: false,
                        min_binding_size: std::num::NonZeroU64::new(min_sizes[i]),
                    },
                    count: None,
                })
                .collect();
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some(decl.name),
                entries: &entries,
            });
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(decl.name),
                bind_group_layouts: &[Some(&layout)],
                immediate_size: 0,
            });
            let module = shader_module(device, decl);
            let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(decl.name),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some("main"),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: if id == PipelineId::RelaxPatch {
                        &patch_constants
                    } else {
                        &constants[..1]
                    },
                    // Every shader writes shared memory before reading it.
                    zero_initialize_workgroup_memory: false,
                },
                cache: None,
            });
            layouts.push(layout);
            pipelines.push(pipeline);
        }
        if layouts.len() != PIPELINES.len() {
            return Err(Error::Gpu("pipeline table was not built completely".into()));
        }
        Ok(Pipelines { layouts, pipelines })
    }

    /// The bind group layout of pass `id` (from its row of [`PIPELINES`]).
    pub fn layout(&self, id: PipelineId) -> &wgpu::BindGroupLayout {
        &self.layouts[id as usize]
    }

    /// The compute pipeline of pass `id`.
    pub fn pipeline(&self, id: PipelineId) -> &wgpu::ComputePipeline {
        &self.pipelines[id as usize]
    }

    /// A bind group for pipeline `id` with `buffers` bound whole, in binding order.
    pub fn bind_group(
        &self,
        device: &wgpu::Device,
        id: PipelineId,
        label: &str,
        buffers: &[&wgpu::Buffer],
    ) -> wgpu::BindGroup {
        assert_eq!(
            buffers.len(),
            id.decl().bindings.len(),
            "{label}: {} buffers for the {} bindings of {}",
            buffers.len(),
            id.decl().bindings.len(),
            id.name()
        );
        let entries: Vec<wgpu::BindGroupEntry> = buffers
            .iter()
            .enumerate()
            .map(|(i, b)| wgpu::BindGroupEntry {
                binding: i as u32,
                resource: b.as_entire_binding(),
            })
            .collect();
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(label),
            layout: self.layout(id),
            entries: &entries,
        })
    }
}

/// Per binding of `decl`, the smallest buffer it may be bound to, read from the shader itself
/// (naga's layout of its WGSL): a uniform or a storage struct its whole size, a runtime-sized
/// array one element. The layouts state it, so a buffer too small for its binding is refused
/// when the bind group is made, not read out of bounds by the pass.
pub fn min_binding_sizes(decl: &PipelineDecl) -> Result<Vec<u64>> {
    let module = naga::front::wgsl::parse_str(decl.source).map_err(|e| {
        Error::Gpu(format!(
            "{}.wgsl: {}",
            decl.name,
            e.emit_to_string(decl.source)
        ))
    })?;
    let mut layouter = naga::proc::Layouter::default();
    layouter
        .update(module.to_ctx())
        .map_err(|e| Error::Gpu(format!("{}.wgsl: layout: {e}", decl.name)))?;
    let mut sizes = vec![0u64; decl.bindings.len()];
    for (_, var) in module.global_variables.iter() {
        let Some(binding) = &var.binding else {
            continue;
        };
        let size = match module.types[var.ty].inner {
            naga::TypeInner::Array {
                stride,
                size: naga::ArraySize::Dynamic,
                ..
            } => u64::from(stride),
            _ => u64::from(layouter[var.ty].size),
        };
        if let Some(s) = sizes.get_mut(binding.binding as usize) {
            *s = size;
        }
    }
    Ok(sizes)
}

/// One shader module; the only place that chooses checked or trusted compilation.
fn shader_module(device: &wgpu::Device, decl: &PipelineDecl) -> wgpu::ShaderModule {
    let desc = wgpu::ShaderModuleDescriptor {
        label: Some(decl.name),
        source: wgpu::ShaderSource::Wgsl(decl.source.into()),
    };
    if TRUSTED_SHADERS {
        // SAFETY: the shaders are ours, validated by naga in the tests, and the engine checks
        // every index it uploads (neighbours, triangles, anchors) against its array first.
        unsafe { device.create_shader_module_trusted(desc, wgpu::ShaderRuntimeChecks::unchecked()) }
    } else {
        device.create_shader_module(desc)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every binding states a minimum size, and it is the Rust type's: the uniforms' structs,
    /// one element of each array (the strides themselves are checked in `tests/gpu_layout.rs`).
    #[test]
    fn every_binding_states_its_minimum_size() {
        use crate::layout::{ContactParams, RelaxChunk, RelaxParams, VolumeParams};
        for decl in &PIPELINES {
            let sizes = min_binding_sizes(decl).unwrap();
            assert!(sizes.iter().all(|&s| s > 0), "{}: {sizes:?}", decl.name);
        }
        let size_of = std::mem::size_of::<RelaxParams>() as u64;
        assert_eq!(
            min_binding_sizes(PipelineId::Relax.decl()).unwrap()[0],
            size_of
        );
        let chunk = std::mem::size_of::<RelaxChunk>() as u64;
        assert_eq!(
            min_binding_sizes(PipelineId::Relax.decl()).unwrap()[5],
            chunk
        );
        let volume = std::mem::size_of::<VolumeParams>() as u64;
        assert_eq!(
            min_binding_sizes(PipelineId::VolumeLambda.decl()).unwrap()[0],
            volume
        );
        let contact = min_binding_sizes(PipelineId::Contact.decl()).unwrap();
        assert_eq!(contact[0], std::mem::size_of::<ContactParams>() as u64);
        // positions, normals, rest, rest normals: vec4; bounds, starts: u32; corners: vec4<u32>;
        // planes, push: vec4.
        assert_eq!(&contact[1..], &[16, 16, 16, 16, 4, 4, 16, 16, 16]);
    }

    /// Every pass binds its inputs first and its outputs (read-write storage) last, so a
    /// reader finds a pass's results at the end of its binding list, in the table and in WGSL.
    #[test]
    fn every_pass_binds_its_outputs_last() {
        for decl in &PIPELINES {
            let first_output = decl
                .bindings
                .iter()
                .position(|&b| b == BindingKind::ReadWrite)
                .unwrap_or_else(|| panic!("{}: no output", decl.name));
            assert!(
                decl.bindings[first_output..]
                    .iter()
                    .all(|&b| b == BindingKind::ReadWrite),
                "{}: an input after an output: {:?}",
                decl.name,
                decl.bindings
            );
        }
    }

    /// Every id names its own row: the enum and the table cannot drift apart.
    #[test]
    fn pipeline_ids_index_their_own_rows() {
        assert_eq!(PipelineId::ALL.len(), PIPELINES.len());
        for (k, id) in PipelineId::ALL.into_iter().enumerate() {
            assert_eq!(id as usize, k, "{id:?}");
            assert_eq!(id.decl().name, id.name(), "{id:?}");
        }
        let mut names: Vec<&str> = PIPELINES.iter().map(|d| d.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), PIPELINES.len(), "a name twice in the table");
    }
}
