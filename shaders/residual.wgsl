// residual.wgsl: the largest step of one iteration, max_i |x_new_i - x_old_i|, for the
// convergence check (SPEC §5.4). Twin of `cpu::relax::residual`.
//
// Each workgroup reduces its steps in shared memory, then folds its maximum into
// `control.residual_bits` with an atomic max on the float's bits: for non-negative floats the
// bit patterns order like the values, and a max is exact in any order, so the result does not
// depend on scheduling.

@group(0) @binding(0) var<storage, read> x_new: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read> x_old: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> control: ControlGpu;

var<workgroup> partial: array<f32, WORKGROUP_SIZE>;

@compute @workgroup_size(WORKGROUP_SIZE)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = linear_index(wid, nwg, lid);
    var step = 0.0;
    if i < arrayLength(&x_new) {
        let d = x_new[i].xyz - x_old[i].xyz;
        step = sqrt(dot(d, d));
    }
    partial[lid] = step;
    workgroupBarrier();
    // Tree reduction; WORKGROUP_SIZE is a power of two.
    for (var stride = WORKGROUP_SIZE / 2u; stride > 0u; stride = stride / 2u) {
        if lid < stride {
            partial[lid] = max(partial[lid], partial[lid + stride]);
        }
        workgroupBarrier();
    }
    if lid == 0u {
        atomicMax(&control.residual_bits, bitcast<u32>(partial[0]));
    }
}
