// volume_clearance.wgsl: per vertex its clearance factor clamp((d − h/2) / h, 0, 1), d the
// distance to the nearest of its candidate triangles of other skin (skin::clearance), once per
// frame before the volume projections, which weigh their correction by it. Twin of
// `cpu::volume::volume_clearance`; the math is in src/cpu/volume.rs.

@group(0) @binding(0) var<uniform> params: VolumeParams;
@group(0) @binding(1) var<storage, read> positions: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> triangles: array<u32>;
@group(0) @binding(3) var<storage, read> clearance_offsets: array<u32>;
@group(0) @binding(4) var<storage, read> clearance_triangles: array<u32>;
@group(0) @binding(5) var<storage, read_write> clearance: array<f32>;

// Rust's f32::MAX (WGSL names no such constant): "no triangle seen yet".
const F32_MAX: f32 = 3.4028235e38;

// Twin of cpu::volume::clearance_weight.
fn clearance_weight(i: u32) -> f32 {
    let x = positions[i].xyz;
    var nearest = F32_MAX;
    let end = clearance_offsets[i + 1u];
    for (var e = clearance_offsets[i]; e < end; e++) {
        let t = clearance_triangles[e];
        let a = positions[triangles[3u * t]].xyz;
        let b = positions[triangles[3u * t + 1u]].xyz;
        let c = positions[triangles[3u * t + 2u]].xyz;
        nearest = min(nearest, point_triangle_distance(x, a, b, c));
    }
    return clamp((nearest - 0.5 * params.clearance) / params.clearance, 0.0, 1.0);
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = linear_index(wid, nwg, lid);
    if i >= params.vertex_count {
        return;
    }
    clearance[i] = clearance_weight(i);
}
