// normals.wgsl: area-weighted vertex normals (SPEC §5.5). Twin of src/cpu/normals.rs.
//
// Gathered per vertex over its triangles in ascending triangle order (a CSR list), so no
// atomics and the same summation order as the CPU. The unnormalized cross product of a
// triangle's edges is twice its area times its normal, so summing them weights by area.

@group(0) @binding(0) var<storage, read> positions: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read> triangles: array<u32>;
@group(0) @binding(2) var<storage, read> triangle_offsets: array<u32>;
@group(0) @binding(3) var<storage, read> vertex_triangles: array<u32>;
@group(0) @binding(4) var<storage, read_write> normals: array<vec4<f32>>;

@compute @workgroup_size(WORKGROUP_SIZE)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = linear_index(wid, nwg, lid);
    if i >= arrayLength(&normals) {
        return;
    }
    var n = vec3<f32>(0.0);
    let end = triangle_offsets[i + 1u];
    for (var e = triangle_offsets[i]; e < end; e++) {
        let t = vertex_triangles[e];
        let a = positions[triangles[3u * t]].xyz;
        let b = positions[triangles[3u * t + 1u]].xyz;
        let c = positions[triangles[3u * t + 2u]].xyz;
        n = n + cross(b - a, c - a);
    }
    let l2 = dot(n, n);
    if l2 > 0.0 {
        normals[i] = vec4<f32>(n * (1.0 / sqrt(l2)), 0.0);
    } else {
        normals[i] = vec4<f32>(0.0);
    }
}
