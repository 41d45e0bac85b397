//! Recording one frame's passes into a command encoder: the order of the passes (slice
//! frames, forward map, relaxation, volume, contact, normals), each pass's dispatches with their
//! bind groups, and the relaxation's schedule of indirect dispatches (`super::schedule`).

use super::*;

impl Engine {
    /// Records the chosen passes of one frame (the relaxation's arguments and control state
    /// must be in place when they run). `timed`: with the timestamp queries.
    pub(super) fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        stages: Stages,
        run: &RelaxRun,
        timed: bool,
    ) {
        let timestamp_writes = |k: u32| {
            self.timestamps
                .as_ref()
                .filter(|_| timed)
                .map(|t| wgpu::ComputePassTimestampWrites {
                    query_set: &t.query_set,
                    beginning_of_pass_write_index: Some(2 * k),
                    end_of_pass_write_index: Some(2 * k + 1),
                })
        };
        let pass_desc = |label, k| wgpu::ComputePassDescriptor {
            label: Some(label),
            timestamp_writes: timestamp_writes(k),
        };
        if stages.slice_frames {
            let mut pass = encoder.begin_compute_pass(&pass_desc("slice_frames", 0));
            // No muscles: an empty pass (it still carries the timestamps).
            if self.slice_count > 0 {
                pass.set_pipeline(self.pipelines.pipeline(PipelineId::SliceFrames));
                pass.set_bind_group(0, &self.groups.slice_frames, &[]);
                pass.dispatch_workgroups(self.slice_grid.0, self.slice_grid.1, 1);
            }
        }
        if stages.forward_map {
            let mut pass = encoder.begin_compute_pass(&pass_desc("forward_map", 1));
            pass.set_pipeline(self.pipelines.pipeline(PipelineId::ForwardMap));
            pass.set_bind_group(0, &self.groups.forward_map, &[]);
            pass.dispatch_workgroups(self.grid.0, self.grid.1, 1);
        }
        if stages.relax {
            if run.iterations == 0 {
                // No iteration: the result is the start, x = A.
                encoder.copy_buffer_to_buffer(
                    &self.buffers.skin.anchors,
                    0,
                    &self.buffers.skin.positions,
                    0,
                    16 * self.vertex_count as u64,
                );
            }
            let mut pass = encoder.begin_compute_pass(&pass_desc("relax", 2));
            self.record_relax(&mut pass, run);
        }
        if stages.normals || stages.volume || stages.contact {
            let mut pass = encoder.begin_compute_pass(&pass_desc("normals", 3));
            if stages.volume {
                self.record_volume(&mut pass);
            }
            if stages.contact && self.contact_steps > 0 {
                self.record_contact(&mut pass);
                if stages.volume {
                    self.record_volume(&mut pass);
                }
            }
            if stages.normals {
                self.record_normals(&mut pass);
            }
        }
    }

    /// The volume projection's rounds on the output positions (`cpu::volume::project_volume`).
    pub(super) fn record_volume(&self, pass: &mut wgpu::ComputePass<'_>) {
        if self.volume_projections > 0 && self.volume_clearance {
            pass.set_pipeline(self.pipelines.pipeline(PipelineId::VolumeClearance));
            pass.set_bind_group(0, &self.groups.volume[3], &[]);
            pass.dispatch_workgroups(self.grid.0, self.grid.1, 1);
        }
        for _ in 0..self.volume_projections {
            pass.set_pipeline(self.pipelines.pipeline(PipelineId::VolumeGradient));
            pass.set_bind_group(0, &self.groups.volume[0], &[]);
            pass.dispatch_workgroups(self.grid.0, self.grid.1, 1);
            pass.set_pipeline(self.pipelines.pipeline(PipelineId::VolumeLambda));
            pass.set_bind_group(0, &self.groups.volume[1], &[]);
            pass.dispatch_workgroups(1, 1, 1);
            pass.set_pipeline(self.pipelines.pipeline(PipelineId::VolumeApply));
            pass.set_bind_group(0, &self.groups.volume[2], &[]);
            pass.dispatch_workgroups(self.grid.0, self.grid.1, 1);
        }
    }

    /// `normals` of the output positions.
    pub(super) fn record_normals(&self, pass: &mut wgpu::ComputePass<'_>) {
        pass.set_pipeline(self.pipelines.pipeline(PipelineId::Normals));
        pass.set_bind_group(0, &self.groups.normals, &[]);
        pass.dispatch_workgroups(self.grid.0, self.grid.1, 1);
    }

    /// The contact steps on the output positions (`cpu::contact::resolve_contact`): normals,
    /// the hash of the triangles (bounds, count, the three scan passes, scatter), contact, and
    /// volume_apply of the push with λ = 1, each step.
    pub(super) fn record_contact(&self, pass: &mut wgpu::ComputePass<'_>) {
        for _ in 0..self.contact_steps {
            self.record_normals(pass);
            for (id, group) in &self.groups.contact {
                let grid = match id {
                    PipelineId::ContactBounds
                    | PipelineId::ContactCount
                    | PipelineId::ContactScatter => self.triangle_grid,
                    PipelineId::ContactScanSums | PipelineId::ContactScanStarts => self.chunk_grid,
                    PipelineId::ContactScanChunks => (1, 1),
                    // `contact` and its `volume_apply`: per vertex.
                    _ => self.grid,
                };
                pass.set_pipeline(self.pipelines.pipeline(*id));
                pass.set_bind_group(0, group, &[]);
                pass.dispatch_workgroups(grid.0, grid.1, 1);
            }
        }
    }

    /// Iterations per patched dispatch of `run` on this engine (0: one per dispatch), and
    /// whether its first check interval is one dispatch (a one-patch skin).
    pub(super) fn patch_iterations(&self, run: &RelaxRun) -> (u32, bool) {
        match &self.buffers.relax.patches {
            Some(p) => (
                run.patch_iterations(p.max_iterations),
                p.whole && run.whole_first_iterations() > 0,
            ),
            None => (0, false),
        }
    }

    /// The dispatches of `run` on this engine (`RelaxRun::dispatches`).
    pub(super) fn relax_dispatches(&self, run: &RelaxRun) -> Vec<RelaxDispatch> {
        let (k, whole_first) = self.patch_iterations(run);
        run.dispatches(k, whole_first)
    }

    /// The initial indirect arguments of `run` (`RelaxRun::initial_args`, with each patched
    /// dispatch over the patches), and the patch parameters written for it: the first
    /// dispatch's (from the anchors) and the others'.
    pub(super) fn relax_args(&self, run: &RelaxRun) -> Vec<[u32; 3]> {
        let mut args = run.initial_args(self.grid, self.relax_grid);
        let (k, whole_first) = self.patch_iterations(run);
        if let Some(p) = &self.buffers.relax.patches {
            for d in self.relax_dispatches(run).iter().filter(|d| d.count > 1) {
                args[run.relax_slot(d.first) as usize] = [self.patch_grid.0, self.patch_grid.1, 1];
            }
            let params = |iterations: u32, writes_step: bool| crate::layout::PatchParams {
                iterations,
                rings: p.rings,
                stride: p.rings + 2,
                patch_count: p.patch_count,
                writes_step: u32::from(writes_step),
                _pad: [0; 3],
            };
            let first = if whole_first {
                params(run.whole_first_iterations(), true)
            } else {
                params(k, false)
            };
            self.queue
                .write_buffer(&p.params[0], 0, bytemuck::bytes_of(&first));
            self.queue
                .write_buffer(&p.params[1], 0, bytemuck::bytes_of(&params(k, false)));
        }
        args
    }

    /// The relaxation: every dispatch of `RelaxRun::dispatches` indirect (one iteration, or
    /// several in the patches), checks after the iterations the schedule names, then the
    /// (normally disarmed) finalize copy. See `super::schedule`.
    pub(super) fn record_relax(&self, pass: &mut wgpu::ComputePass<'_>, run: &RelaxRun) {
        let mut src = Side::Anchors;
        let mut check = 0;
        for dispatch in self.relax_dispatches(run) {
            let it = dispatch.last();
            let dst = if run.writes_output(it) {
                Side::Output
            } else {
                Side::Scratch
            };
            let pair = pair_index(src, dst);
            let slot = run.relax_slot(dispatch.first) * ARGS_SLOT_BYTES;
            if let (true, Some(groups)) = (dispatch.count > 1, &self.groups.relax_patch) {
                pass.set_pipeline(self.pipelines.pipeline(PipelineId::RelaxPatch));
                pass.set_bind_group(0, &groups[pair], &[]);
                pass.dispatch_workgroups_indirect(&self.buffers.relax.args, slot);
            } else {
                pass.set_pipeline(self.pipelines.pipeline(PipelineId::Relax));
                // One dispatch per spring chunk, all on the iteration's arguments (the
                // chunks' vertices are disjoint, so they may run in any order).
                for groups in &self.groups.relax {
                    pass.set_bind_group(0, &groups[pair], &[]);
                    pass.dispatch_workgroups_indirect(&self.buffers.relax.args, slot);
                }
            }
            if run.checks_after(it) {
                // A dispatch that measured its step itself needs no residual pass.
                if !dispatch.step {
                    pass.set_pipeline(self.pipelines.pipeline(PipelineId::Residual));
                    pass.set_bind_group(0, &self.groups.residual[pair], &[]);
                    pass.dispatch_workgroups_indirect(
                        &self.buffers.relax.args,
                        run.residual_slot(check) * ARGS_SLOT_BYTES,
                    );
                }
                pass.set_pipeline(self.pipelines.pipeline(PipelineId::Control));
                pass.set_bind_group(0, &self.groups.control, &[]);
                pass.dispatch_workgroups(1, 1, 1);
                check += 1;
            }
            src = dst;
        }
        // Only an early stop can leave the result in the scratch buffer.
        if run.early_stop && run.iterations > 1 {
            pass.set_pipeline(self.pipelines.pipeline(PipelineId::Finalize));
            pass.set_bind_group(0, &self.groups.finalize, &[]);
            pass.dispatch_workgroups_indirect(
                &self.buffers.relax.args,
                run.finalize_slot() * ARGS_SLOT_BYTES,
            );
        }
    }
}
