// contact.wgsl: per vertex the push out of the skin it is entering, of its deepest acting
// pair among the triangles of the 27 hash cells around it (contact_scatter), added to the
// positions by volume_apply with lambda = 1. Twin of `cpu::contact::contact`; the math is in
// src/cpu/contact.rs.

@group(0) @binding(0) var<uniform> params: ContactParams;
@group(0) @binding(1) var<storage, read> positions: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> normals: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> rest: array<vec4<f32>>; // w: the vertex's depth
@group(0) @binding(4) var<storage, read> rest_normals: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read> bounds: array<u32>;
@group(0) @binding(6) var<storage, read> starts: array<u32>;
@group(0) @binding(7) var<storage, read> cell_corners: array<vec4<u32>>;
@group(0) @binding(8) var<storage, read> cell_planes: array<vec4<f32>>;
@group(0) @binding(9) var<storage, read_write> push: array<vec4<f32>>;

// Twin of cpu::contact::facing_classes.
fn facing_classes(nv: vec3<f32>) -> u32 {
    var mask = 0u;
    for (var cls = 0u; cls < NORMAL_CLASSES; cls++) {
        var all_ahead = true;
        for (var k = 0u; k < 4u; k++) {
            if !(dot(class_corner(cls, k), nv) > CLASS_SKIP_DOT) {
                all_ahead = false;
            }
        }
        if !all_ahead {
            mask |= 1u << cls;
        }
    }
    return mask;
}

// Twin of cpu::contact::plane_distance: d, or NO_PAIR where the plane refuses the pair.
const NO_PAIR: f32 = 3.0e38;
fn plane_distance(x: vec3<f32>, nv: vec3<f32>, depth: f32, plane: vec4<f32>) -> f32 {
    let n = plane.xyz;
    if !(dot(n, n) > 0.0) {
        return NO_PAIR;
    }
    if dot(nv, n) > 0.0 {
        return NO_PAIR;
    }
    let d = dot(n, x) - plane.w;
    if d >= params.thickness || d < -depth {
        return NO_PAIR;
    }
    return d;
}

// Twin of cpu::contact::pair_depth.
fn pair_depth(
    i: u32,
    x: vec3<f32>,
    d: f32,
    rest_x: vec4<f32>,
    rest_n: vec3<f32>,
    corners: vec4<u32>,
    plane: vec4<f32>,
) -> f32 {
    let n = plane.xyz;
    if corners.x == i || corners.y == i || corners.z == i {
        return 0.0;
    }
    let a = positions[corners.x].xyz;
    let b = positions[corners.y].xyz;
    let c = positions[corners.z].xyz;
    let q = x - n * d;
    let inside = dot(cross(b - a, q - a), n) >= 0.0
        && dot(cross(c - b, q - b), n) >= 0.0
        && dot(cross(a - c, q - c), n) >= 0.0;
    if !inside {
        return 0.0;
    }
    let ra = rest[corners.x].xyz;
    let rb = rest[corners.y].xyz;
    let rc = rest[corners.z].xyz;
    let rm = cross(rb - ra, rc - ra);
    let rlen = sqrt(dot(rm, rm));
    var rn = vec3<f32>(0.0);
    if rlen > 0.0 {
        rn = rm * (1.0 / rlen);
    }
    if dot(rest_n, rn) > SAME_FACING_COS {
        return 0.0;
    }
    let rd = point_triangle_distance(rest_x.xyz, ra, rb, rc);
    var gap = params.thickness;
    if rd < params.memory {
        if dot(rn, rest_x.xyz - ra) < 0.0 {
            return 0.0;
        }
        gap = min(params.thickness, rd);
    }
    if d >= gap {
        return 0.0;
    }
    return gap - d;
}

// Twin of cpu::contact::contact_vertex.
fn contact_vertex(i: u32) -> vec4<f32> {
    let x = positions[i].xyz;
    let nv = normals[i].xyz;
    let rest_x = rest[i];
    let rest_n = rest_normals[i];
    let h = bitcast<f32>(bounds[1]);
    let mask = facing_classes(nv);
    let cell = vec3<i32>(
        i32(contact_cell_coord(x.x, h)),
        i32(contact_cell_coord(x.y, h)),
        i32(contact_cell_coord(x.z, h)),
    );
    // The runs of classes the vertex reads, each one range of slots in a bucket.
    var runs: array<vec2<u32>, MAX_CLASS_RUNS>;
    var run_count = 0u;
    var cls = 0u;
    while cls < NORMAL_CLASSES {
        if (mask & (1u << cls)) == 0u {
            cls++;
            continue;
        }
        let first = cls;
        while cls < NORMAL_CLASSES && (mask & (1u << cls)) != 0u {
            cls++;
        }
        runs[run_count] = vec2<u32>(first, cls);
        run_count++;
    }
    var deepest = 0.0;
    var best = 0xffffffffu;
    var along = vec3<f32>(0.0);
    for (var dz = -1; dz <= 1; dz++) {
        for (var dy = -1; dy <= 1; dy++) {
            for (var dx = -1; dx <= 1; dx++) {
                let base = contact_bucket(cell + vec3<i32>(dx, dy, dz), params.buckets) * NORMAL_CLASSES;
                for (var r = 0u; r < run_count; r++) {
                    let end = starts[base + runs[r].y];
                    for (var k = starts[base + runs[r].x]; k < end; k++) {
                        let plane = cell_planes[k];
                        let d = plane_distance(x, nv, rest_x.w, plane);
                        if d == NO_PAIR {
                            continue;
                        }
                        let corners = cell_corners[k];
                        let p = pair_depth(i, x, d, rest_x, rest_n.xyz, corners, plane);
                        // Twin of cpu::contact::deeper.
                        if p > deepest || (p == deepest && p > 0.0 && corners.w < best) {
                            deepest = p;
                            best = corners.w;
                            along = plane.xyz;
                        }
                    }
                }
            }
        }
    }
    let s = params.stiffness * min(deepest, rest_n.w);
    return vec4<f32>(along * s, 1.0);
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
    push[i] = contact_vertex(i);
}
