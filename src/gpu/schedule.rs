//! How a relaxation runs on the GPU without the CPU in the loop (SPEC §5.4).
//!
//! All `iterations` relax dispatches of a frame are recorded up front, each as an *indirect*
//! dispatch whose workgroup counts live in one small arguments buffer. Every `check_every`
//! iterations, and after the last, a residual dispatch folds the largest step into
//! [`ControlGpu`] and a one-thread control dispatch compares it with the threshold. Once it is
//! below, the control pass writes zero workgroup counts into the arguments of every relax and
//! residual dispatch still to come: they run as no-ops, and the frame needs no round trip.
//!
//! The arguments buffer holds one slot (3 × u32: x, y, z workgroups) per dispatch:
//! relax iteration `it` (1-based) at slot `it - 1`, the residual of check `c` at slot
//! `iterations + c`, and the finalize copy at slot `iterations + checks`.

/// GPU-side state of one relaxation (a mirror struct, so it lives in `layout`).
pub use crate::layout::ControlGpu;

/// Bytes of one indirect dispatch's arguments.
pub const ARGS_SLOT_BYTES: u64 = 12;

/// One dispatch of a relaxation: iterations `first..=last()` (1-based). More than one
/// iteration is a patched dispatch (`relax_patch.wgsl`, `cpu::relax::patches`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RelaxDispatch {
    /// The dispatch's first iteration, 1-based within the frame's relaxation.
    pub first: u32,
    /// Iterations it runs, at least 1; more than 1 only for a patched (`relax_patch`) dispatch.
    pub count: u32,
    /// The dispatch ends on a check and measures that check's step itself (a one-patch skin),
    /// so no residual pass follows it.
    pub step: bool,
}

impl RelaxDispatch {
    /// The dispatch's last iteration (1-based).
    pub fn last(&self) -> u32 {
        self.first + self.count - 1
    }
}

/// What one relaxation runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RelaxRun {
    /// Iterations at most.
    pub iterations: u32,
    /// Check the step every this many iterations (and after the last); 0 is taken as 1.
    pub check_every: u32,
    /// Stop when the step falls below `RelaxParams::step_threshold`. Off: exactly `iterations`.
    pub early_stop: bool,
}

impl RelaxRun {
    /// The model's own schedule (rig `skin_params`).
    pub fn schedule(params: &crate::model::SkinParams) -> RelaxRun {
        RelaxRun {
            iterations: params.iterations,
            check_every: params.check_every,
            early_stop: true,
        }
    }

    /// Exactly `iterations` iterations, no early stop (conformance, benchmarks).
    pub fn exactly(iterations: u32) -> RelaxRun {
        RelaxRun {
            iterations,
            check_every: u32::MAX,
            early_stop: false,
        }
    }

    /// `check_every`, 0 taken as 1.
    pub fn check_every(&self) -> u32 {
        self.check_every.max(1)
    }

    /// Number of convergence checks: one per `check_every` iterations plus one after the last.
    pub fn check_count(&self) -> u32 {
        if self.iterations == 0 {
            0
        } else {
            self.iterations.div_ceil(self.check_every())
        }
    }

    /// Is there a check right after iteration `it` (1-based)? Same rule as `cpu::relax`.
    pub fn checks_after(&self, it: u32) -> bool {
        it.is_multiple_of(self.check_every()) || it == self.iterations
    }

    /// Iterations per patched dispatch when a patch plan allows at most `max` (see
    /// `RelaxPatches::max_iterations`): the largest odd count that fits before the last
    /// iteration of a check interval, which stays a plain dispatch so that the residual
    /// compares it with the one before. Odd, so that a patched dispatch swaps the ping-pong
    /// buffers as one iteration does ([`RelaxRun::writes_output`]). 0 when no count of three
    /// or more fits (then every iteration is its own dispatch).
    pub fn patch_iterations(&self, max: u32) -> u32 {
        let span = self.check_every().min(self.iterations).saturating_sub(1);
        let k = max.min(span);
        let k = if k.is_multiple_of(2) {
            k.saturating_sub(1)
        } else {
            k
        };
        if k >= 3 {
            k
        } else {
            0
        }
    }

    /// Iterations of the first dispatch when one patch holds the whole skin: the whole first
    /// check interval, which it starts from the anchors (so it cannot write the buffer it
    /// reads, whatever the count's parity) and ends by measuring the step itself. 0 when the
    /// interval is a single iteration.
    pub fn whole_first_iterations(&self) -> u32 {
        let m = self.check_every().min(self.iterations);
        if m >= 2 {
            m
        } else {
            0
        }
    }

    /// The dispatches of the relaxation, in order. With `whole_first` (a one-patch skin) the
    /// first check interval is one dispatch ([`RelaxRun::whole_first_iterations`]). Then,
    /// within each check interval, patched dispatches of `patch_iterations` iterations while
    /// they end before the interval's last iteration, then one dispatch per iteration.
    /// `patch_iterations` 0 and no `whole_first`: one dispatch per iteration.
    pub fn dispatches(&self, patch_iterations: u32, whole_first: bool) -> Vec<RelaxDispatch> {
        assert!(
            patch_iterations == 0 || patch_iterations % 2 == 1,
            "a patched dispatch runs an odd number of iterations"
        );
        let mut out = Vec::new();
        let mut it = 1;
        let first = self.whole_first_iterations();
        if whole_first && first > 0 {
            out.push(RelaxDispatch {
                first: 1,
                count: first,
                step: true,
            });
            it = first + 1;
        }
        while it <= self.iterations {
            let check = (it.div_ceil(self.check_every()))
                .saturating_mul(self.check_every())
                .min(self.iterations);
            while patch_iterations > 1 && it + patch_iterations <= check {
                out.push(RelaxDispatch {
                    first: it,
                    count: patch_iterations,
                    step: false,
                });
                it += patch_iterations;
            }
            while it <= check {
                out.push(RelaxDispatch {
                    first: it,
                    count: 1,
                    step: false,
                });
                it += 1;
            }
        }
        out
    }

    /// Argument slots needed: every relax and residual dispatch, and finalize.
    pub fn slot_count(&self) -> u64 {
        self.iterations as u64 + self.check_count() as u64 + 1
    }

    /// The argument slot of relax iteration `it` (1-based); a patched dispatch uses its first.
    pub fn relax_slot(&self, it: u32) -> u64 {
        it as u64 - 1
    }

    /// The argument slot of the residual dispatch of check `check` (0-based).
    pub fn residual_slot(&self, check: u32) -> u64 {
        self.iterations as u64 + check as u64
    }

    /// The argument slot of the finalize copy.
    pub fn finalize_slot(&self) -> u64 {
        self.iterations as u64 + self.check_count() as u64
    }

    /// Does iteration `it` write the output buffer (else the scratch buffer)? The parity is
    /// chosen so that the last scheduled iteration always writes the output.
    pub fn writes_output(&self, it: u32) -> bool {
        (self.iterations - it).is_multiple_of(2)
    }

    /// The initial arguments: every residual dispatch over the whole vertex grid, every relax
    /// dispatch over `relax_grid` (one spring chunk's vertices; the whole grid with one
    /// chunk), finalize off.
    pub fn initial_args(&self, grid: (u32, u32), relax_grid: (u32, u32)) -> Vec<[u32; 3]> {
        let mut args = vec![[grid.0, grid.1, 1]; self.slot_count() as usize];
        for it in 1..=self.iterations {
            args[self.relax_slot(it) as usize] = [relax_grid.0, relax_grid.1, 1];
        }
        args[self.finalize_slot() as usize] = [0, 0, 0];
        args
    }

    /// The initial control state.
    pub fn initial_control(&self, grid: (u32, u32)) -> ControlGpu {
        ControlGpu {
            total_iterations: self.iterations,
            check_every: self.check_every(),
            early_stop: self.early_stop as u32,
            check_count: self.check_count(),
            workgroups_x: grid.0,
            workgroups_y: grid.1,
            ..ControlGpu::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The dispatches cover every iteration once, in order; a patched one never holds a
    /// check's iteration; every check's iteration is a plain dispatch.
    #[test]
    fn dispatches_cover_the_iterations_and_keep_checks_plain() {
        for (iterations, check_every) in [(64, u32::MAX), (64, 8), (30, 7), (5, 1), (1, 4), (9, 3)]
        {
            let run = RelaxRun {
                iterations,
                check_every,
                early_stop: true,
            };
            for (max, whole) in [(0, false), (3, false), (5, false), (u32::MAX, true)] {
                let k = run.patch_iterations(max);
                assert!(k == 0 || (k % 2 == 1 && k >= 3 && k <= max));
                let d = run.dispatches(k, whole);
                let mut next = 1;
                for (n, x) in d.iter().enumerate() {
                    assert_eq!(x.first, next);
                    if x.step {
                        // Only the first, from the anchors, over the first check interval.
                        assert!(whole && n == 0 && x.count >= 2);
                        assert!(run.checks_after(x.last()));
                        assert!((x.first..x.last()).all(|it| !run.checks_after(it)));
                    } else {
                        assert!(x.count == 1 || x.count == k);
                        if x.count > 1 {
                            assert!((x.first..=x.last()).all(|it| !run.checks_after(it)));
                        }
                    }
                    next = x.last() + 1;
                }
                assert_eq!(next, iterations + 1, "{iterations}/{check_every}/{max}");
            }
        }
        // The paper-size benchmark on a one-patch skin: all 64 iterations in one dispatch.
        let run = RelaxRun::exactly(64);
        assert_eq!(
            run.dispatches(run.patch_iterations(u32::MAX), true).len(),
            1
        );
        assert_eq!(run.dispatches(run.patch_iterations(3), false).len(), 22);
    }

    /// The check schedule must be the CPU's: every `check_every` and after the last iteration.
    #[test]
    fn checks_match_the_cpu_rule() {
        for (n, every) in [
            (0u32, 8u32),
            (1, 8),
            (8, 8),
            (9, 8),
            (64, 8),
            (64, 3),
            (5, 0),
            (7, 1),
        ] {
            let run = RelaxRun {
                iterations: n,
                check_every: every,
                early_stop: true,
            };
            let at: Vec<u32> = (1..=n).filter(|&it| run.checks_after(it)).collect();
            assert_eq!(at.len() as u32, run.check_count(), "n {n} every {every}");
            // control.wgsl derives the iteration of check c as min((c+1) * every, n).
            for (c, &it) in at.iter().enumerate() {
                assert_eq!(it, ((c as u32 + 1) * run.check_every()).min(n));
            }
            if n > 0 {
                assert!(run.writes_output(n));
                assert_eq!(run.finalize_slot() + 1, run.slot_count());
            }
        }
    }

    #[test]
    fn exactly_checks_once_at_the_end() {
        let run = RelaxRun::exactly(64);
        assert_eq!(run.check_count(), 1);
        assert!(run.checks_after(64) && !run.checks_after(63));
    }
}
