//! Many poses of one skin in one submit ([`Engine::frames`]): for training data and render
//! farms, where one pose per submit leaves the device idle between a frame's read-back and the
//! next upload.
//!
//! Every pose's transforms are uploaded at once into one buffer per kind. The command buffer
//! then holds, per pose and in order: copies of that pose's transforms (and of the
//! relaxation's initial arguments and control state, which a frame consumes) into the buffers
//! the passes bind, the frame's passes exactly as [`Engine::frame_with`] records them, and
//! copies of the positions, normals, anchors and control state into one read-back buffer.
//! Commands in one submit run in order, so each pose sees only its own inputs; the results
//! are those of one `frame_with` per pose, bit for bit (`tests/batch.rs`), and they come back
//! in ONE mapping.
//!
//! A batch whose read-back would pass `READBACK_BUDGET_BYTES` (or the device's largest buffer)
//! is split into submits of as many poses as fit; the caller still gets every pose.

use wgpu::util::DeviceExt;

use super::{Engine, ErrorScope, FrameResult, Stages};
use crate::error::{Error, Result};
use crate::gpu::schedule::ControlGpu;
use crate::model::FrameInput;

/// The most bytes of results one batch submit reads back (positions, normals and anchors:
/// 48 bytes per vertex and pose). Larger batches are split.
pub const READBACK_BUDGET_BYTES: u64 = 256 << 20;

/// One pose of a batch, in welded vertex order.
#[derive(Clone, Debug, PartialEq)]
pub struct BatchFrame {
    /// The frame's positions, normals and relaxation outcome (no pass times in a batch).
    pub result: FrameResult,
    /// The virtual anchors `A` of the pose.
    pub anchors: Vec<[f32; 4]>,
}

impl Engine {
    /// Every pose of `inputs` with the model's relaxation schedule, as few submits as the
    /// read-back budget allows (one for any batch of a paper-size skin).
    pub fn frames(&mut self, inputs: &[FrameInput]) -> Result<Vec<BatchFrame>> {
        self.frames_with(inputs, self.schedule)
    }

    /// [`Engine::frames`] with the given relaxation (e.g. `RelaxRun::exactly(64)`).
    pub fn frames_with(
        &mut self,
        inputs: &[FrameInput],
        run: crate::gpu::RelaxRun,
    ) -> Result<Vec<BatchFrame>> {
        for (k, input) in inputs.iter().enumerate() {
            self.check_transforms(input)
                .map_err(|e| Error::input(format!("batch pose {k}"), e.to_string()))?;
        }
        let per_pose = self.batch_pose_bytes();
        let budget = self.readback_budget.min(self.limits.max_buffer_size);
        let poses_per_submit = (budget / per_pose).max(1) as usize;
        let mut out = Vec::with_capacity(inputs.len());
        for chunk in inputs.chunks(poses_per_submit) {
            out.extend(self.batch_submit(chunk, run)?);
        }
        Ok(out)
    }

    /// Bytes one pose reads back: positions, normals, anchors, then the control state.
    fn batch_pose_bytes(&self) -> u64 {
        3 * 16 * self.vertex_count as u64 + std::mem::size_of::<ControlGpu>() as u64
    }

    /// One submit of `inputs` (as many poses as the read-back budget allows) and its one
    /// mapping: uploads every pose's inputs, records each pose's frame, reads all back.
    fn batch_submit(
        &mut self,
        inputs: &[FrameInput],
        run: crate::gpu::RelaxRun,
    ) -> Result<Vec<BatchFrame>> {
        let _ = self.device.poll(wgpu::PollType::Poll);
        crate::gpu::context::check_lost(&self.lost)?;
        self.ensure_args(&run)?;
        let scope = ErrorScope::push(&self.device);
        use wgpu::BufferUsages as U;
        let uploads = self.batch_upload(inputs, &run);
        let per_pose = self.batch_pose_bytes();
        let v = 16 * self.vertex_count as u64;
        let readback = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("batch read-back"),
            size: per_pose * inputs.len() as u64,
            usage: U::MAP_READ | U::COPY_DST,
            mapped_at_creation: false,
        });

        let encoder = self.batch_record(inputs.len() as u64, &uploads, &readback, &run);
        self.queue.submit([encoder.finish()]);
        self.last_was_frame = false;
        scope.pop("recording or submitting a batch of frames")?;

        let scope = ErrorScope::push(&self.device);
        let bytes = self.map_front(&readback, readback.size())?;
        scope.pop("reading a batch of frames back")?;
        Ok(batch_unpack(&bytes, per_pose, v))
    }

    /// Uploads every pose's transforms, one buffer per kind, and the relaxation's initial
    /// arguments and control state, as copy sources for [`Engine::batch_record`].
    fn batch_upload(&self, inputs: &[FrameInput], run: &crate::gpu::RelaxRun) -> BatchUploads {
        use wgpu::BufferUsages as U;
        let upload = |label: &str, bytes: &[u8]| {
            // A zero-sized buffer cannot be created with contents; nothing is copied from it.
            let bytes = if bytes.is_empty() {
                &[0u8; 4][..]
            } else {
                bytes
            };
            self.device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some(label),
                    contents: bytes,
                    usage: U::COPY_SRC,
                })
        };
        let segment_bytes = 48 * self.segment_count as u64;
        let component_bytes = 48 * self.component_count as u64;
        let segments: Vec<crate::layout::Affine34> = inputs
            .iter()
            .flat_map(|i| i.segment_world.iter().copied())
            .collect();
        let components: Vec<crate::layout::Affine34> = inputs
            .iter()
            .flat_map(|i| i.component_world.iter().copied())
            .collect();
        let segments = upload("batch segments", bytemuck::cast_slice(&segments));
        let components = upload("batch components", bytemuck::cast_slice(&components));
        let args = self.relax_args(run);
        let args_bytes = std::mem::size_of_val(args.as_slice()) as u64;
        let args = upload("batch relax arguments", bytemuck::cast_slice(&args));
        let control_bytes = std::mem::size_of::<ControlGpu>() as u64;
        let control = upload(
            "batch relax control",
            bytemuck::bytes_of(&run.initial_control(self.grid)),
        );
        BatchUploads {
            segments,
            components,
            args,
            control,
            segment_bytes,
            component_bytes,
            args_bytes,
            control_bytes,
        }
    }

    /// The batch's command buffer: per pose, its inputs copied in, its frame's passes, and
    /// its results copied into its slot of `readback`.
    fn batch_record(
        &self,
        poses: u64,
        uploads: &BatchUploads,
        readback: &wgpu::Buffer,
        run: &crate::gpu::RelaxRun,
    ) -> wgpu::CommandEncoder {
        let &BatchUploads {
            ref segments,
            ref components,
            ref args,
            ref control,
            segment_bytes,
            component_bytes,
            args_bytes,
            control_bytes,
        } = uploads;
        let per_pose = self.batch_pose_bytes();
        let v = 16 * self.vertex_count as u64;
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("sinew batch"),
            });
        for k in 0..poses {
            if segment_bytes > 0 {
                encoder.copy_buffer_to_buffer(
                    segments,
                    k * segment_bytes,
                    &self.buffers.anatomy.segments,
                    0,
                    segment_bytes,
                );
            }
            if component_bytes > 0 {
                encoder.copy_buffer_to_buffer(
                    components,
                    k * component_bytes,
                    &self.buffers.anatomy.components,
                    0,
                    component_bytes,
                );
            }
            encoder.copy_buffer_to_buffer(args, 0, &self.buffers.relax.args, 0, args_bytes);
            encoder.copy_buffer_to_buffer(
                control,
                0,
                &self.buffers.relax.control,
                0,
                control_bytes,
            );
            self.record(&mut encoder, Stages::ALL, run, false);
            let at = k * per_pose;
            encoder.copy_buffer_to_buffer(&self.buffers.skin.positions, 0, readback, at, v);
            encoder.copy_buffer_to_buffer(&self.buffers.skin.normals, 0, readback, at + v, v);
            encoder.copy_buffer_to_buffer(&self.buffers.skin.anchors, 0, readback, at + 2 * v, v);
            encoder.copy_buffer_to_buffer(
                &self.buffers.relax.control,
                0,
                readback,
                at + 3 * v,
                control_bytes,
            );
        }
        encoder
    }
}

/// The uploaded inputs of a batch and the bytes one pose copies from each.
struct BatchUploads {
    segments: wgpu::Buffer,
    components: wgpu::Buffer,
    args: wgpu::Buffer,
    control: wgpu::Buffer,
    segment_bytes: u64,
    component_bytes: u64,
    args_bytes: u64,
    control_bytes: u64,
}

/// Splits a batch's read-back into its poses (`per_pose` bytes each, `v` bytes per array).
fn batch_unpack(bytes: &[u8], per_pose: u64, v: u64) -> Vec<BatchFrame> {
    bytes
        .chunks_exact(per_pose as usize)
        .map(|pose| {
            let v = v as usize;
            let control: ControlGpu = bytemuck::pod_read_unaligned(&pose[3 * v..]);
            BatchFrame {
                result: FrameResult {
                    positions: bytemuck::pod_collect_to_vec(&pose[..v]),
                    normals: bytemuck::pod_collect_to_vec(&pose[v..2 * v]),
                    iterations: control.iterations,
                    residual: control.residual,
                    converged: control.converged != 0,
                    pass_ms: None,
                },
                anchors: bytemuck::pod_collect_to_vec(&pose[2 * v..3 * v]),
            }
        })
        .collect()
}
