// contact.wgsl: per vertex the push out of the skin it is entering, of its deepest acting
// candidate pair (skin::contact, found at rest), added to the positions by volume_apply with
// lambda = 1. Twin of `cpu::contact::contact`; the math is in src/cpu/contact.rs.

@group(0) @binding(0) var<uniform> params: ContactParams;
@group(0) @binding(1) var<storage, read> positions: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> normals: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> triangles: array<u32>;
@group(0) @binding(4) var<storage, read> contact_offsets: array<u32>;
@group(0) @binding(5) var<storage, read> contact_entries: array<vec2<u32>>;
@group(0) @binding(6) var<storage, read> max_push: array<f32>;
@group(0) @binding(7) var<storage, read_write> push: array<vec4<f32>>;

// Twin of cpu::contact::contact_vertex.
fn contact_vertex(i: u32) -> vec4<f32> {
    let x = positions[i].xyz;
    let nv = normals[i].xyz;
    var deepest = 0.0;
    var along = vec3<f32>(0.0);
    let end = contact_offsets[i + 1u];
    for (var e = contact_offsets[i]; e < end; e++) {
        let entry = contact_entries[e];
        let gap = bitcast<f32>(entry.y);
        let t = entry.x;
        let a = positions[triangles[3u * t]].xyz;
        let b = positions[triangles[3u * t + 1u]].xyz;
        let c = positions[triangles[3u * t + 2u]].xyz;
        let m = cross(b - a, c - a);
        let len = sqrt(dot(m, m));
        if !(len > 0.0) {
            continue;
        }
        let n = m * (1.0 / len);
        if dot(nv, n) > 0.0 {
            continue;
        }
        let d = dot(n, x - a);
        if d >= gap || d < -params.depth {
            continue;
        }
        let q = x - n * d;
        let inside = dot(cross(b - a, q - a), n) >= 0.0
            && dot(cross(c - b, q - b), n) >= 0.0
            && dot(cross(a - c, q - c), n) >= 0.0;
        if !inside {
            continue;
        }
        let p = gap - d;
        if p > deepest {
            deepest = p;
            along = n;
        }
    }
    let s = params.stiffness * min(deepest, max_push[i]);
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
