// finalize.wgsl: copies the scratch buffer into the output buffer. The relaxation ping-pongs
// between the two so that its last scheduled iteration writes the output; when it stops early
// on the other parity, control.wgsl arms this dispatch (otherwise it has zero workgroups), so
// the result always ends in one fixed buffer.

@group(0) @binding(0) var<storage, read> scratch: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read_write> positions: array<vec4<f32>>;

@compute @workgroup_size(WORKGROUP_SIZE)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = linear_index(wid, nwg, lid);
    if i < arrayLength(&positions) {
        positions[i] = scratch[i];
    }
}
