// volume_gradient.wgsl: per vertex the gradient of the enclosed volume, g_i = 1/6 Σ (b − a) × (c − a)
// over its triangles in ascending order, with its share of the correction
// w_i = min(1, |x_i − A_i| / locality)² (1 without locality) times the clearance factor
// of volume_clearance.wgsl in .w, and per workgroup the partial
// sums [Σ (x_i − x_0) · g_i, Σ w_i |g_i|²] reduced as a tree in shared memory (no atomics: a
// fixed order).
// Twin of `cpu::volume::volume_gradient`; the math is in src/cpu/volume.rs.

@group(0) @binding(0) var<uniform> params: VolumeParams;
@group(0) @binding(1) var<storage, read> positions: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> anchors: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> triangles: array<u32>;
@group(0) @binding(4) var<storage, read> triangle_offsets: array<u32>;
@group(0) @binding(5) var<storage, read> vertex_triangles: array<u32>;
// Per vertex, its clearance factor this frame (volume_clearance.wgsl; one dummy entry when
// params.clearance is 0).
@group(0) @binding(6) var<storage, read> clearance: array<f32>;
@group(0) @binding(7) var<storage, read_write> gradient: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read_write> partials: array<vec2<f32>>;

var<workgroup> sums: array<vec2<f32>, WORKGROUP_SIZE>;

@compute @workgroup_size(WORKGROUP_SIZE)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = linear_index(wid, nwg, lid);
    var s = vec2<f32>(0.0);
    if i < params.vertex_count {
        var n = vec3<f32>(0.0);
        let end = triangle_offsets[i + 1u];
        for (var e = triangle_offsets[i]; e < end; e++) {
            let t = vertex_triangles[e];
            let a = positions[triangles[3u * t]].xyz;
            let b = positions[triangles[3u * t + 1u]].xyz;
            let c = positions[triangles[3u * t + 2u]].xyz;
            n = n + cross(b - a, c - a);
        }
        let g = n * (1.0 / 6.0);
        var w = 1.0;
        if params.locality > 0.0 {
            let d = positions[i].xyz - anchors[i].xyz;
            let r = min(sqrt(dot(d, d)) / params.locality, 1.0);
            w = r * r;
        }
        if params.clearance > 0.0 {
            w = w * clearance[i];
        }
        gradient[i] = vec4<f32>(g, w);
        s = vec2<f32>(dot(positions[i].xyz - positions[0].xyz, g), w * dot(g, g));
    }
    sums[lid] = s;
    workgroupBarrier();
    for (var stride = WORKGROUP_SIZE / 2u; stride > 0u; stride = stride / 2u) {
        if lid < stride {
            sums[lid] = sums[lid] + sums[lid + stride];
        }
        workgroupBarrier();
    }
    let block = wid.y * nwg.x + wid.x;
    if lid == 0u && block < arrayLength(&partials) {
        partials[block] = sums[0];
    }
}
