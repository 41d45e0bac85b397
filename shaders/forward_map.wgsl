// forward_map.wgsl: each skin vertex's virtual anchor in world space, A (SPEC §5.3). Twin of
// src/cpu/forward_map.rs.
//
// A rigid anchor is one affine map (segment world * component local) of the component's
// parameters; a muscle anchor is the tri-affine map of its section, evaluated with this
// frame's corners: bilinear in (s, t) on slices k and k+1, then linear in u. A vertex that
// blends across a seam is carried by two anchors: A = A1 + beta (A2 - A1). With the model's
// lbs_blend, A is then pulled toward the skin's own LBS: A + sum_k w_k (W_k x_k - A)
// (cpu::forward_map::lbs_blended; `influences` holds one dummy entry when it is off).

@group(0) @binding(0) var<storage, read> components: array<Affine34>;
@group(0) @binding(1) var<storage, read> frames: array<SliceFrame>;
@group(0) @binding(2) var<storage, read> vertex_anchors: array<VertexAnchor>;
// Per-vertex anchor stiffness multipliers (seams.rs); written into A.w for relax.
@group(0) @binding(3) var<storage, read> anchor_weights: array<f32>;
// The anchor each vertex blends toward across a seam, and its weight beta (0: none).
@group(0) @binding(4) var<storage, read> blend_anchors: array<VertexAnchor>;
@group(0) @binding(5) var<storage, read> blend_weights: array<f32>;
// This frame's segment transforms, each vertex's LBS segments and blend-scaled weights, and
// its rest position in each of those segments' rest frames (four per vertex).
@group(0) @binding(6) var<storage, read> segments: array<Affine34>;
@group(0) @binding(7) var<storage, read> influences: array<SkinInfluence>;
@group(0) @binding(8) var<storage, read> lbs_local: array<vec4<f32>>;
@group(0) @binding(9) var<storage, read_write> anchors: array<vec4<f32>>;

// Bilinear blend of slice k's four corners at (s, t), in the CPU twin's order of operations:
// M + s dS + t dT + (s t) dST around the corners' mean M. The same map as the corner weights
// ((1±s)/2)((1±t)/2), but with every term about the size of the offset it stands for, so
// anchors far outside a muscle (|s t| in the thousands) keep their precision whatever the
// shader compiler reassociates.
fn bilinear(k: u32, s: f32, t: f32) -> vec3<f32> {
    let c = frames[k].corners;
    let p0 = c[0].xyz;
    let p1 = c[1].xyz;
    let p2 = c[2].xyz;
    let p3 = c[3].xyz;
    let mean = ((p0 + p1) + (p2 + p3)) * 0.25;
    let ds = ((p1 - p0) + (p3 - p2)) * 0.25;
    let dt = ((p2 - p0) + (p3 - p1)) * 0.25;
    let dst = ((p3 - p2) - (p1 - p0)) * 0.25;
    return (mean + ds * s) + (dt * t + dst * (s * t));
}

// One virtual anchor in world space: twin of cpu::forward_map::forward_map_vertex.
fn anchor_point(anchor: VertexAnchor) -> vec3<f32> {
    let q = anchor.q;
    let index = anchor.code & ~ANCHOR_MUSCLE_BIT;
    if (anchor.code & ANCHOR_MUSCLE_BIT) != 0u {
        let b0 = bilinear(index, q.x, q.y);
        let b1 = bilinear(index + 1u, q.x, q.y);
        return b0 * (1.0 - q.z) + b1 * q.z;
    }
    return affine_point(components[index], q);
}

// The anchor a pulled toward the skin's own LBS, in slot order: twin of
// cpu::forward_map::lbs_blended (exactly a when no slot has a weight).
fn lbs_blended(influence: SkinInfluence, i: u32, a: vec3<f32>) -> vec3<f32> {
    let w = influence.weights;
    if w.x + w.y + w.z + w.w <= 0.0 {
        return a;
    }
    var d = vec3<f32>(0.0);
    for (var k = 0u; k < 4u; k++) {
        if w[k] > 0.0 {
            let q = affine_point(segments[influence.segments[k]], lbs_local[4u * i + k].xyz);
            d = d + (q - a) * w[k];
        }
    }
    return a + d;
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = linear_index(wid, nwg, lid);
    if i >= arrayLength(&anchors) {
        return;
    }
    var p = anchor_point(vertex_anchors[i]);
    let beta = blend_weights[i];
    if beta > 0.0 {
        let p2 = anchor_point(blend_anchors[i]);
        p = p + (p2 - p) * beta;
    }
    if i < arrayLength(&influences) {
        p = lbs_blended(influences[i], i, p);
    }
    anchors[i] = vec4<f32>(p, anchor_weights[i]);
}
