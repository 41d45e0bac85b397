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

// Twin of math::point_triangle_distance (Ericson's closest point by Voronoi region).
fn point_triangle_distance(p: vec3<f32>, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> f32 {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return length(ap);
    }
    let bp = p - b;
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    if d3 >= 0.0 && d4 <= d3 {
        return length(bp);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return length(p - (a + ab * (d1 / (d1 - d3))));
    }
    let cp = p - c;
    let d5 = dot(ab, cp);
    let d6 = dot(ac, cp);
    if d6 >= 0.0 && d5 <= d6 {
        return length(cp);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return length(p - (a + ac * (d2 / (d2 - d6))));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        return length(p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)))));
    }
    let denom = va + vb + vc;
    if !(denom > 0.0) {
        return min(min(length(ap), length(bp)), length(cp));
    }
    let v = vb / denom;
    let w = vc / denom;
    return length(p - ((a + ab * v) + ac * w));
}

// Twin of cpu::volume::clearance_weight.
fn clearance_weight(i: u32) -> f32 {
    let x = positions[i].xyz;
    var nearest = 3.4028235e38;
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
