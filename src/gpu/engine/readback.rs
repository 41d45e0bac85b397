//! Getting results to the host: waiting for the device, and the copies of a frame's outputs
//! into one staging buffer, mapped once.

use super::{Engine, ErrorScope, FrameResult, PassMs, TIMESTAMP_BYTES};
use crate::error::{Error, Result};
use crate::gpu::schedule::ControlGpu;
use crate::layout::SliceFrame;

impl Engine {
    /// Blocks until everything submitted so far has run on the device (for timing a frame
    /// without reading it back; `read_back` waits by itself).
    pub fn wait(&self) -> Result<()> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| Error::Gpu(format!("waiting for the device: {e}")))
    }

    /// Positions, normals and the relaxation's outcome of the last submit, copied to the host.
    pub fn read_back(&mut self) -> Result<FrameResult> {
        crate::gpu::context::check_lost(&self.lost)?;
        let v = 16 * self.vertex_count as u64;
        let control_size = std::mem::size_of::<ControlGpu>() as u64;
        let ts = self
            .timestamps
            .as_ref()
            .filter(|_| self.last_was_frame)
            .map(|t| t.resolve.clone());
        let mut parts: Vec<(&wgpu::Buffer, u64)> = vec![
            (&self.buffers.skin.positions, v),
            (&self.buffers.skin.normals, v),
            (&self.buffers.relax.control, control_size),
        ];
        if let Some(ts) = &ts {
            parts.push((ts, TIMESTAMP_BYTES));
        }
        let parts: Vec<(wgpu::Buffer, u64)> =
            parts.into_iter().map(|(b, s)| (b.clone(), s)).collect();
        let bytes = self.read_buffers(&parts)?;
        let control: ControlGpu = bytemuck::pod_read_unaligned(&bytes[2]);
        let pass_ms = (bytes.len() > 3).then(|| {
            let t: Vec<u64> = bytes[3]
                .chunks_exact(8)
                .map(|c| u64::from_le_bytes(c.try_into().unwrap()))
                .collect();
            let period = self.timestamps.as_ref().map_or(1.0, |t| t.period_ns);
            let ms = |k: usize| t[2 * k + 1].saturating_sub(t[2 * k]) as f64 * period * 1e-6;
            PassMs {
                slice_frames: ms(0),
                forward_map: ms(1),
                relax: ms(2),
                normals: ms(3),
            }
        });
        Ok(FrameResult {
            positions: bytemuck::pod_collect_to_vec(&bytes[0]),
            normals: bytemuck::pod_collect_to_vec(&bytes[1]),
            iterations: control.iterations,
            residual: control.residual,
            converged: control.converged != 0,
            pass_ms,
        })
    }

    /// The slice frames of the last slice_frames pass (or as uploaded by `run_forward_map`).
    pub fn read_slice_frames(&mut self) -> Result<Vec<SliceFrame>> {
        if self.slice_count == 0 {
            return Ok(Vec::new());
        }
        let size = self.slice_count as u64 * std::mem::size_of::<SliceFrame>() as u64;
        let bytes = self.read_buffers(&[(self.buffers.anatomy.frames.clone(), size)])?;
        Ok(bytemuck::pod_collect_to_vec(&bytes[0]))
    }

    /// The anchors `A` of the last forward_map pass (or as uploaded by `run_relax`).
    pub fn read_anchors(&mut self) -> Result<Vec<[f32; 4]>> {
        let bytes = self.read_buffers(&[(
            self.buffers.skin.anchors.clone(),
            16 * self.vertex_count as u64,
        )])?;
        Ok(bytemuck::pod_collect_to_vec(&bytes[0]))
    }

    /// Copies `(buffer, bytes)` parts into the staging buffer in one submit and maps it.
    pub(super) fn read_buffers(&mut self, parts: &[(wgpu::Buffer, u64)]) -> Result<Vec<Vec<u8>>> {
        let total: u64 = parts.iter().map(|p| p.1).sum();
        if self.staging.as_ref().is_none_or(|s| s.size() < total) {
            if total > self.limits.max_buffer_size {
                return Err(Error::Limit {
                    what: "read-back staging buffer".into(),
                    needed: total,
                    limit: "max_buffer_size",
                    available: self.limits.max_buffer_size,
                    advice: "read positions and normals from their buffers on the device instead"
                        .into(),
                });
            }
            let scope = ErrorScope::push(&self.device);
            self.staging = Some(self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("read-back staging"),
                size: total,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }));
            scope.pop("creating the read-back buffer")?;
        }
        let staging = self.staging.as_ref().expect("created above");
        let scope = ErrorScope::push(&self.device);
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("sinew read-back"),
            });
        let mut offset = 0;
        for (buffer, size) in parts {
            encoder.copy_buffer_to_buffer(buffer, 0, staging, offset, *size);
            offset += size;
        }
        self.queue.submit([encoder.finish()]);
        let whole = self.map_front(staging, total)?;
        let mut out = Vec::with_capacity(parts.len());
        let mut at = 0usize;
        for (_, size) in parts {
            out.push(whole[at..at + *size as usize].to_vec());
            at += *size as usize;
        }
        scope.pop("reading results back")?;
        Ok(out)
    }

    /// Maps the first `size` bytes of a `MAP_READ` buffer once its copies have run, and
    /// returns them (unmapped again afterwards). The staging buffer is reused and may be
    /// larger than what one read-back fills.
    pub(super) fn map_front(&self, buffer: &wgpu::Buffer, size: u64) -> Result<Vec<u8>> {
        let slice = buffer.slice(0..size);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| Error::Gpu(format!("waiting for the device: {e}")))?;
        rx.recv()
            .map_err(|_| Error::Gpu("the read-back mapping was dropped".into()))?
            .map_err(|e| Error::Gpu(format!("mapping the read-back buffer: {e}")))?;
        let bytes = slice
            .get_mapped_range()
            .map_err(|e| Error::Gpu(format!("reading the mapped buffer: {e}")))?
            .to_vec();
        buffer.unmap();
        Ok(bytes)
    }
}
