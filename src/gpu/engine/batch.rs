//! Many poses of one skin in one submit ([`Engine::frames`]): for training data and render
//! farms, where one pose per submit leaves the device idle between a frame's read-back and the
//! next upload.
//!
//! Every pose's transforms are uploaded at once into one buffer per kind. The command buffer
//! then holds, per pose and in order: copies of that pose's transforms (and of the
//! relaxation's initial arguments and control state, which a frame consumes) into the buffers
//! the passes bind, the frame's passes exactly as [`Engine::frame_with`] records them, and
//! copies of the frame's results (`Engine::frame_parts`: slice frames, anchors, positions,
//! normals, control state) into one read-back buffer.
//! Commands in one submit run in order, so each pose sees only its own inputs; the results
//! are those of one `frame_with` per pose, bit for bit (`tests/batch.rs`), and they come back
//! in ONE mapping.
//!
//! A batch whose read-back would pass `READBACK_BUDGET_BYTES` (or the device's largest buffer)
//! is split into submits of as many poses as fit; the caller still gets every pose.

use wgpu::util::DeviceExt;

use super::readback::{copy_parts, split_parts, unpack_frame};
use super::{Engine, ErrorScope, Stages};
use crate::error::{Error, Result};
use crate::frame::Frame;
use crate::gpu::schedule::ControlGpu;
use crate::model::FrameInput;

/// The most bytes of results one batch submit reads back (anchors, positions and normals:
/// 48 bytes per vertex and pose, and the slice frames). Larger batches are split.
pub const READBACK_BUDGET_BYTES: u64 = 256 << 20;

impl Engine {
    /// Every pose of `inputs` with the model's relaxation schedule, as few submits as the
    /// read-back budget allows (one for any batch of a paper-size skin).
    pub fn frames(&mut self, inputs: &[FrameInput]) -> Result<Vec<Frame>> {
        self.frames_with(inputs, self.schedule)
    }

    /// [`Engine::frames`] with the given relaxation (e.g. `RelaxRun::exactly(64)`).
    pub fn frames_with(
        &mut self,
        inputs: &[FrameInput],
        run: crate::gpu::RelaxRun,
    ) -> Result<Vec<Frame>> {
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

    /// Bytes one pose reads back: its [`Engine::frame_parts`].
    fn batch_pose_bytes(&self) -> u64 {
        self.frame_parts().iter().map(|p| p.1).sum()
    }

    /// One submit of `inputs` (as many poses as the read-back budget allows) and its one
    /// mapping: uploads every pose's inputs, records each pose's frame, reads all back.
    fn batch_submit(
        &mut self,
        inputs: &[FrameInput],
        run: crate::gpu::RelaxRun,
    ) -> Result<Vec<Frame>> {
        let _ = self.device.poll(wgpu::PollType::Poll);
        crate::gpu::context::check_lost(&self.lost)?;
        self.ensure_args(&run)?;
        let scope = ErrorScope::push(&self.device);
        use wgpu::BufferUsages as U;
        let uploads = self.batch_upload(inputs, &run);
        let per_pose = self.batch_pose_bytes();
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
        Ok(self.batch_unpack(&bytes, per_pose))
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
        let transform = std::mem::size_of::<crate::layout::Affine34>() as u64;
        let segment_bytes = transform * self.segment_count as u64;
        let component_bytes = transform * self.component_count as u64;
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
        let parts = self.frame_parts();
        let per_pose: u64 = parts.iter().map(|p| p.1).sum();
        // Per input: its upload, the bytes each pose steps on in it (0: every pose starts its
        // relaxation from the same arguments and control state), its size, where it is bound.
        let pose_inputs = [
            (
                segments,
                segment_bytes,
                segment_bytes,
                &self.buffers.anatomy.segments,
            ),
            (
                components,
                component_bytes,
                component_bytes,
                &self.buffers.anatomy.components,
            ),
            (args, 0, args_bytes, &self.buffers.relax.args),
            (control, 0, control_bytes, &self.buffers.relax.control),
        ];
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("sinew batch"),
            });
        for k in 0..poses {
            for (upload, stride, bytes, bound) in pose_inputs {
                if bytes > 0 {
                    encoder.copy_buffer_to_buffer(upload, k * stride, bound, 0, bytes);
                }
            }
            self.record(&mut encoder, Stages::ALL, run, false);
            copy_parts(&mut encoder, &parts, readback, k * per_pose);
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

impl Engine {
    /// Splits a batch's read-back into its poses' frames (`per_pose` bytes each).
    fn batch_unpack(&self, bytes: &[u8], per_pose: u64) -> Vec<Frame> {
        let parts = self.frame_parts();
        bytes
            .chunks_exact(per_pose as usize)
            .map(|pose| unpack_frame(&split_parts(pose, &parts)))
            .collect()
    }
}
