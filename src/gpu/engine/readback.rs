//! Getting results to the host: waiting for the device, and the copies of a frame's outputs
//! into one staging buffer, mapped once.

use super::{Engine, ErrorScope, TIMESTAMP_BYTES};
use crate::error::{Error, Result};
use crate::frame::{Frame, PassMs, RelaxOutcome};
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

    /// The last submit's frame, copied to the host in one mapping: slice frames, anchors,
    /// positions, normals, the relaxation's outcome and (after a whole frame, on a device
    /// with timestamp queries) the pass times. After a single pass (`run_*`) the parts that
    /// pass does not write hold what the buffers held before.
    pub fn read_back(&mut self) -> Result<Frame> {
        crate::gpu::context::check_lost(&self.lost)?;
        let ts = self
            .timestamps
            .as_ref()
            .filter(|_| self.last_was_frame)
            .map(|t| t.resolve.clone());
        let mut parts = self.frame_parts();
        if let Some(ts) = ts {
            parts.push((ts, TIMESTAMP_BYTES));
        }
        let bytes = self.read_buffers(&parts)?;
        let mut frame = unpack_frame(&bytes[..FRAME_PARTS]);
        frame.pass_ms = bytes.get(FRAME_PARTS).map(|t| self.pass_ms(t));
        Ok(frame)
    }

    /// The buffers one frame's results are copied from, `(buffer, bytes)` in the order
    /// [`unpack_frame`] reads them: slice frames, anchors, positions, normals, control.
    pub(super) fn frame_parts(&self) -> Vec<(wgpu::Buffer, u64)> {
        let v = 16 * self.vertex_count as u64;
        let slices = self.slice_count as u64 * std::mem::size_of::<SliceFrame>() as u64;
        let b = &self.buffers;
        vec![
            (b.anatomy.frames.clone(), slices),
            (b.skin.anchors.clone(), v),
            (b.skin.positions.clone(), v),
            (b.skin.normals.clone(), v),
            (
                b.relax.control.clone(),
                std::mem::size_of::<ControlGpu>() as u64,
            ),
        ]
    }

    /// The pass times from the resolved timestamp queries (begin, end per pass).
    fn pass_ms(&self, bytes: &[u8]) -> PassMs {
        let t: Vec<u64> = bytes
            .chunks_exact(8)
            .map(|c| u64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect();
        let period = self.timestamps.as_ref().map_or(1.0, |t| t.period_ns);
        let ms = |k: usize| t[2 * k + 1].saturating_sub(t[2 * k]) as f64 * period * 1e-6;
        PassMs {
            slice_frames: ms(0),
            forward_map: ms(1),
            relax: ms(2),
            normals: ms(3),
        }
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
                    advice: "draw or copy the positions and normals from their buffers on the \
                        device (Engine::positions_buffer, normals_buffer) instead of reading the \
                        whole frame back"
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
        copy_parts(&mut encoder, parts, staging, 0);
        self.queue.submit([encoder.finish()]);
        let whole = self.map_front(staging, total)?;
        let out = split_parts(&whole, parts)
            .into_iter()
            .map(<[u8]>::to_vec)
            .collect();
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

/// Copies `(buffer, bytes)` parts one after the other into `destination` from byte `at` on
/// (a zero-sized part takes no copy: wgpu has no buffer to copy from there).
pub(super) fn copy_parts(
    encoder: &mut wgpu::CommandEncoder,
    parts: &[(wgpu::Buffer, u64)],
    destination: &wgpu::Buffer,
    at: u64,
) {
    let mut offset = at;
    for (buffer, size) in parts {
        if *size > 0 {
            encoder.copy_buffer_to_buffer(buffer, 0, destination, offset, *size);
        }
        offset += size;
    }
}

/// `bytes` cut into the parts [`copy_parts`] laid out from its start.
pub(super) fn split_parts<'b>(mut bytes: &'b [u8], parts: &[(wgpu::Buffer, u64)]) -> Vec<&'b [u8]> {
    parts
        .iter()
        .map(|(_, size)| {
            let (part, rest) = bytes.split_at(*size as usize);
            bytes = rest;
            part
        })
        .collect()
}

/// How many parts [`Engine::frame_parts`] lists.
pub(super) const FRAME_PARTS: usize = 5;

/// A frame from the bytes of its [`Engine::frame_parts`], in that order (no pass times).
pub(super) fn unpack_frame<B: AsRef<[u8]>>(parts: &[B]) -> Frame {
    let [slices, anchors, positions, normals, control] = parts else {
        unreachable!("a frame is read back in {FRAME_PARTS} parts")
    };
    let control: ControlGpu = bytemuck::pod_read_unaligned(control.as_ref());
    Frame {
        slice_frames: bytemuck::pod_collect_to_vec(slices.as_ref()),
        anchors: bytemuck::pod_collect_to_vec(anchors.as_ref()),
        positions: bytemuck::pod_collect_to_vec(positions.as_ref()),
        normals: bytemuck::pod_collect_to_vec(normals.as_ref()),
        relax: RelaxOutcome {
            iterations: control.iterations,
            residual: control.residual,
            converged: control.converged != 0,
        },
        pass_ms: None,
    }
}
