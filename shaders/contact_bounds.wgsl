// contact_bounds.wgsl: per triangle its largest centroid-to-corner distance, folded into
// bounds[0] by an integer max of the bits (non-negative floats order as their bits, so the
// result does not depend on the order). Twin of `cpu::contact::contact_bounds`; the math is in
// src/cpu/contact.rs.

@group(0) @binding(0) var<uniform> params: ContactParams;
@group(0) @binding(1) var<storage, read> positions: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> triangles: array<u32>;
@group(0) @binding(3) var<storage, read_write> bounds: array<atomic<u32>>;

@compute @workgroup_size(WORKGROUP_SIZE)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let t = linear_index(wid, nwg, lid);
    if t >= params.triangle_count {
        return;
    }
    let a = positions[triangles[3u * t]].xyz;
    let b = positions[triangles[3u * t + 1u]].xyz;
    let c = positions[triangles[3u * t + 2u]].xyz;
    atomicMax(&bounds[0], bitcast<u32>(triangle_radius(a, b, c)));
}
