//! Every bind group an engine will ever use, made once from its buffers: one per pass, the
//! relaxation's for each spring chunk and each (source, destination) pair it ping-pongs
//! between, the volume term's four and the contact's two.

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
    pub(super) residual: Vec<wgpu::BindGroup>,
    pub(super) control: wgpu::BindGroup,
    pub(super) finalize: wgpu::BindGroup,
    pub(super) normals: wgpu::BindGroup,
    /// `volume_gradient`, `volume_lambda`, `volume_apply`, `volume_clearance`.
    pub(super) volume: [wgpu::BindGroup; 4],
    /// `contact` and its `volume_apply` (λ = 1).
    pub(super) contact: [wgpu::BindGroup; 2],
}

impl BindGroups {
    pub(super) fn new(device: &wgpu::Device, pipelines: &Pipelines, b: &Buffers) -> BindGroups {
        let bind = |id, label: &str, buffers: &[&wgpu::Buffer]| {
            pipelines.bind_group(device, id, label, buffers)
        };
        let slice_frames_group = bind(
            PipelineId::SliceFrames,
            "slice_frames",
            &[&b.segments, &b.muscles, &b.slices, &b.frames],
        );
        let forward_map_group = bind(
            PipelineId::ForwardMap,
            "forward_map",
            &[
                &b.components,
                &b.frames,
                &b.vertex_anchors,
                &b.anchor_weights,
                &b.blend_anchors,
                &b.blend_weights,
                &b.segments,
                &b.lbs_influences,
                &b.lbs_local,
                &b.anchors,
            ],
        );
        let side = |s: Side| match s {
            Side::Anchors => &b.anchors,
            Side::Output => &b.positions,
            Side::Scratch => &b.scratch,
        };
        let relax_groups = b
            .springs
            .iter()
            .zip(&b.chunk_uniforms)
            .map(|(springs, chunk)| {
                RELAX_PAIRS.map(|(src, dst)| {
                    bind(
                        PipelineId::Relax,
                        "relax",
                        &[
                            &b.relax_params,
                            &b.anchors,
                            &b.spring_blocks,
                            springs,
                            side(src),
                            side(dst),
                            chunk,
                        ],
                    )
                })
            })
            .collect();
        let residual_groups = RELAX_PAIRS
            .iter()
            .map(|&(src, dst)| {
                bind(
                    PipelineId::Residual,
                    "residual",
                    &[side(dst), side(src), &b.control],
                )
            })
            .collect();
        let control_group = bind(
            PipelineId::Control,
            "control",
            &[&b.relax_params, &b.control, &b.args],
        );
        let finalize_group = bind(
            PipelineId::Finalize,
            "finalize",
            &[&b.scratch, &b.positions],
        );
        let volume_groups = [
            bind(
                PipelineId::VolumeGradient,
                "volume_gradient",
                &[
                    &b.volume_params,
                    &b.positions,
                    &b.anchors,
                    &b.triangles,
                    &b.triangle_offsets,
                    &b.vertex_triangles,
                    &b.clearance,
                    &b.gradient,
                    &b.partials,
                ],
            ),
            bind(
                PipelineId::VolumeLambda,
                "volume_lambda",
                &[&b.volume_params, &b.partials, &b.lambda],
            ),
            bind(
                PipelineId::VolumeApply,
                "volume_apply",
                &[&b.gradient, &b.lambda, &b.positions],
            ),
            bind(
                PipelineId::VolumeClearance,
                "volume_clearance",
                &[
                    &b.volume_params,
                    &b.positions,
                    &b.triangles,
                    &b.clearance_offsets,
                    &b.clearance_triangles,
                    &b.clearance,
                ],
            ),
        ];
        let contact_groups = [
            bind(
                PipelineId::Contact,
                "contact",
                &[
                    &b.contact_params,
                    &b.positions,
                    &b.normals,
                    &b.triangles,
                    &b.contact_offsets,
                    &b.contact_entries,
                    &b.contact_max_push,
                    &b.contact_push,
                ],
            ),
            bind(
                PipelineId::VolumeApply,
                "contact apply",
                &[&b.contact_push, &b.unit_step, &b.positions],
            ),
        ];
        let normals_group = bind(
            PipelineId::Normals,
            "normals",
            &[
                &b.positions,
                &b.triangles,
                &b.triangle_offsets,
                &b.vertex_triangles,
                &b.normals,
            ],
        );

        BindGroups {
            slice_frames: slice_frames_group,
            forward_map: forward_map_group,
            relax: relax_groups,
            residual: residual_groups,
            control: control_group,
            finalize: finalize_group,
            normals: normals_group,
            volume: volume_groups,
            contact: contact_groups,
        }
    }
}
