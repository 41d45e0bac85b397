// control.wgsl: the convergence check, one thread, after every residual reduction (SPEC §5.4).
// Twin of the check in `cpu::relax::relax`.
//
// The engine records every relax iteration up front as an indirect dispatch. At a check this
// pass records the iteration count and the step; once the step falls below the threshold it
// writes zero workgroup counts into the arguments of every relax and residual dispatch still to
// come, so the GPU stops without a round trip to the CPU. If the last iteration run wrote the
// scratch buffer rather than the output buffer, it arms the finalize dispatch that copies it.
//
// Argument slots (3 u32 each): relax iteration `it` (1-based) at slot it - 1, the residual of
// check c at slot total_iterations + c, finalize at slot total_iterations + check_count.

@group(0) @binding(0) var<uniform> params: RelaxParams;
@group(0) @binding(1) var<storage, read_write> control: ControlGpu;
@group(0) @binding(2) var<storage, read_write> args: array<u32>;

fn set_args(slot: u32, x: u32, y: u32, z: u32) {
    args[3u * slot] = x;
    args[3u * slot + 1u] = y;
    args[3u * slot + 2u] = z;
}

@compute @workgroup_size(1)
fn main() {
    if control.converged != 0u {
        return;
    }
    let n = control.total_iterations;
    let check = control.checks;
    // Checks fall every check_every iterations and after the last one.
    let it = min((check + 1u) * control.check_every, n);
    control.checks = check + 1u;
    let step = bitcast<f32>(atomicLoad(&control.residual_bits));
    atomicStore(&control.residual_bits, 0u);
    control.iterations = it;
    control.residual = step;
    if control.early_stop != 0u && step < params.step_threshold {
        control.converged = 1u;
        for (var s = it; s < n; s++) {
            set_args(s, 0u, 0u, 0u);
        }
        for (var c = check + 1u; c < control.check_count; c++) {
            set_args(n + c, 0u, 0u, 0u);
        }
        // Iteration it wrote the output buffer when n - it is even (iteration n always does).
        if ((n - it) & 1u) == 1u {
            set_args(n + control.check_count, control.workgroups_x, control.workgroups_y, 1u);
        }
    }
}
