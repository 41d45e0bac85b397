//! Every bind group an engine will ever use, made once from its buffers: one per pass, the
//! relaxation's for each spring chunk and each (source, destination) pair it ping-pongs
//! between, the volume term's four and the contact step's eight.

use super::buffers::Buffers;
use crate::gpu::pipelines::{PipelineId, Pipelines};

/// Where a relax dispatch reads `x` from or writes it to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Side {
    Anchors,
    Output,
    Scratch,
}

/// The four (source, destination) pairs a relaxation uses; one bind group each.
pub(super) const RELAX_PAIRS: [(Side, Side); 4] = [
    (Side::Anchors, Side::Output),
    (Side::Anchors, Side::Scratch),
    (Side::Output, Side::Scratch),
    (Side::Scratch, Side::Output),
];

pub(super) fn pair_index(src: Side, dst: Side) -> usize {
    RELAX_PAIRS
        .iter()
        .position(|&p| p == (src, dst))
        .expect("relax only ping-pongs between the listed pairs")
}

/// The bind groups, by pass.
pub(super) struct BindGroups {
    pub(super) slice_frames: wgpu::BindGroup,
    pub(super) forward_map: wgpu::BindGroup,
    /// Per spring chunk (`chunks`), one bind group per entry of `RELAX_PAIRS`.
    pub(super) relax: Vec<[wgpu::BindGroup; 4]>,
    /// `relax_patch`, one per entry of `RELAX_PAIRS`, where the engine has a patch plan.
    pub(super) relax_patch: Option<[wgpu::BindGroup; 4]>,
    pub(super) residual: Vec<wgpu::BindGroup>,
    pub(super) control: wgpu::BindGroup,
    pub(super) finalize: wgpu::BindGroup,
    pub(super) normals: wgpu::BindGroup,
    /// `volume_gradient`, `volume_lambda`, `volume_apply`, `volume_clearance`.
    pub(super) volume: [wgpu::BindGroup; 4],
    /// The contact step's passes, in order, each with its group (`contact_groups`).
    pub(super) contact: [(PipelineId, wgpu::BindGroup); 8],
}

/// Makes the bind groups of one device's pipelines.
struct Binder<'a> {
    device: &'a wgpu::Device,
    pipelines: &'a Pipelines,
}

impl Binder<'_> {
    fn group(&self, id: PipelineId, label: &str, buffers: &[&wgpu::Buffer]) -> wgpu::BindGroup {
        self.pipelines.bind_group(self.device, id, label, buffers)
    }
}

impl BindGroups {
    pub(super) fn new(device: &wgpu::Device, pipelines: &Pipelines, b: &Buffers) -> BindGroups {
        let bind = Binder { device, pipelines };
        let (slice_frames, forward_map) = anchor_groups(&bind, b);
        let relax = relax_groups(&bind, b);
        BindGroups {
            slice_frames,
            forward_map,
            relax: relax.relax,
            relax_patch: relax.relax_patch,
            residual: relax.residual,
            control: relax.control,
            finalize: relax.finalize,
            normals: normals_group(&bind, b),
            volume: volume_groups(&bind, b),
            contact: contact_groups(&bind, b),
        }
    }
}

/// `slice_frames`' and `forward_map`'s groups.
fn anchor_groups(bind: &Binder, b: &Buffers) -> (wgpu::BindGroup, wgpu::BindGroup) {
    let slice_frames_group = bind.group(
        PipelineId::SliceFrames,
        "slice_frames",
        &[
            &b.anatomy.segments,
            &b.anatomy.muscles,
            &b.anatomy.slices,
            &b.anatomy.frames,
        ],
    );
    let forward_map_group = bind.group(
        PipelineId::ForwardMap,
        "forward_map",
        &[
            &b.anatomy.components,
            &b.anatomy.frames,
            &b.anatomy.vertex_anchors,
            &b.anatomy.anchor_weights,
            &b.anatomy.blend_anchors,
            &b.anatomy.blend_weights,
            &b.anatomy.segments,
            &b.anatomy.lbs_influences,
            &b.anatomy.lbs_local,
            &b.skin.anchors,
        ],
    );
    (slice_frames_group, forward_map_group)
}

/// The relaxation's groups: per spring chunk and ping-pong pair, the residual's per pair, the
/// control's and the finalize copy's.
struct RelaxGroups {
    relax: Vec<[wgpu::BindGroup; 4]>,
    relax_patch: Option<[wgpu::BindGroup; 4]>,
    residual: Vec<wgpu::BindGroup>,
    control: wgpu::BindGroup,
    finalize: wgpu::BindGroup,
}

fn relax_groups(bind: &Binder, b: &Buffers) -> RelaxGroups {
    let side = |s: Side| match s {
        Side::Anchors => &b.skin.anchors,
        Side::Output => &b.skin.positions,
        Side::Scratch => &b.skin.scratch,
    };
    let relax_groups = b
        .relax
        .springs
        .iter()
        .zip(&b.relax.chunk_uniforms)
        .map(|(springs, chunk)| {
            RELAX_PAIRS.map(|(src, dst)| {
                bind.group(
                    PipelineId::Relax,
                    "relax",
                    &[
                        &b.relax.relax_params,
                        &b.skin.anchors,
                        &b.relax.spring_blocks,
                        springs,
                        side(src),
                        chunk,
                        side(dst),
                    ],
                )
            })
        })
        .collect();
    let patch_groups = b.relax.patches.as_ref().map(|p| {
        RELAX_PAIRS.map(|(src, dst)| {
            bind.group(
                PipelineId::RelaxPatch,
                "relax_patch",
                &[
                    &b.relax.relax_params,
                    &b.skin.anchors,
                    &p.table,
                    &p.local_vertex,
                    &p.local_offsets,
                    &p.local_springs,
                    side(src),
                    // The first dispatch (from the anchors) has its own iteration count.
                    &p.params[usize::from(src != Side::Anchors)],
                    side(dst),
                    &b.relax.control,
                ],
            )
        })
    });
    let residual_groups = RELAX_PAIRS
        .iter()
        .map(|&(src, dst)| {
            bind.group(
                PipelineId::Residual,
                "residual",
                &[side(dst), side(src), &b.relax.control],
            )
        })
        .collect();
    let control_group = bind.group(
        PipelineId::Control,
        "control",
        &[&b.relax.relax_params, &b.relax.control, &b.relax.args],
    );
    let finalize_group = bind.group(
        PipelineId::Finalize,
        "finalize",
        &[&b.skin.scratch, &b.skin.positions],
    );
    RelaxGroups {
        relax: relax_groups,
        relax_patch: patch_groups,
        residual: residual_groups,
        control: control_group,
        finalize: finalize_group,
    }
}

/// `volume_gradient`, `volume_lambda`, `volume_apply`, `volume_clearance`.
fn volume_groups(bind: &Binder, b: &Buffers) -> [wgpu::BindGroup; 4] {
    [
        bind.group(
            PipelineId::VolumeGradient,
            "volume_gradient",
            &[
                &b.volume.volume_params,
                &b.skin.positions,
                &b.skin.anchors,
                &b.skin.triangles,
                &b.skin.triangle_offsets,
                &b.skin.vertex_triangles,
                &b.volume.clearance,
                &b.volume.gradient,
                &b.volume.partials,
            ],
        ),
        bind.group(
            PipelineId::VolumeLambda,
            "volume_lambda",
            &[
                &b.volume.volume_params,
                &b.volume.partials,
                &b.volume.lambda,
            ],
        ),
        bind.group(
            PipelineId::VolumeApply,
            "volume_apply",
            &[&b.volume.gradient, &b.volume.lambda, &b.skin.positions],
        ),
        bind.group(
            PipelineId::VolumeClearance,
            "volume_clearance",
            &[
                &b.volume.volume_params,
                &b.skin.positions,
                &b.skin.triangles,
                &b.volume.clearance_offsets,
                &b.volume.clearance_triangles,
                &b.volume.clearance,
            ],
        ),
    ]
}

/// The contact step's passes in order: `contact_bounds`, `contact_count`, `contact_scan_sums`,
/// `contact_scan_chunks`, `contact_scan_starts`, `contact_scatter`, `contact` and its
/// `volume_apply` (λ = 1).
fn contact_groups(bind: &Binder, b: &Buffers) -> [(PipelineId, wgpu::BindGroup); 8] {
    let c = &b.contact;
    let s = &b.skin;
    let group = |id: PipelineId, label: &str, buffers: &[&wgpu::Buffer]| {
        (id, bind.group(id, label, buffers))
    };
    [
        group(
            PipelineId::ContactBounds,
            "contact_bounds",
            &[&c.contact_params, &s.positions, &s.triangles, &c.bounds],
        ),
        group(
            PipelineId::ContactCount,
            "contact_count",
            &[
                &c.contact_params,
                &s.positions,
                &s.triangles,
                &c.bounds,
                &c.table,
                &c.keys,
            ],
        ),
        group(
            PipelineId::ContactScanSums,
            "contact_scan_sums",
            &[&c.contact_params, &c.table, &c.chunk_sums],
        ),
        group(
            PipelineId::ContactScanChunks,
            "contact_scan_chunks",
            &[&c.contact_params, &c.bounds, &c.chunk_sums, &c.starts],
        ),
        group(
            PipelineId::ContactScanStarts,
            "contact_scan_starts",
            &[&c.contact_params, &c.table, &c.chunk_sums, &c.starts],
        ),
        group(
            PipelineId::ContactScatter,
            "contact_scatter",
            &[
                &c.contact_params,
                &s.positions,
                &s.triangles,
                &c.keys,
                &c.starts,
                &c.table,
                &c.cell_corners,
                &c.cell_planes,
            ],
        ),
        group(
            PipelineId::Contact,
            "contact",
            &[
                &c.contact_params,
                &s.positions,
                &s.normals,
                &c.rest,
                &c.rest_normals,
                &c.bounds,
                &c.starts,
                &c.cell_corners,
                &c.cell_planes,
                &c.contact_push,
            ],
        ),
        group(
            PipelineId::VolumeApply,
            "contact apply",
            &[&c.contact_push, &c.unit_step, &s.positions],
        ),
    ]
}

/// `normals`' group.
fn normals_group(bind: &Binder, b: &Buffers) -> wgpu::BindGroup {
    bind.group(
        PipelineId::Normals,
        "normals",
        &[
            &b.skin.positions,
            &b.skin.triangles,
            &b.skin.triangle_offsets,
            &b.skin.vertex_triangles,
            &b.skin.normals,
        ],
    )
}
