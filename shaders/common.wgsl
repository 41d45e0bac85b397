// common.wgsl: prepended to every pass (Rust assembles `concat!(common, pass)`), so this file
// is the one layout source on the WGSL side. Every struct is the twin of a `#[repr(C)]` struct
// in src/layout.rs, src/math.rs or src/gpu/schedule.rs; the tests compare naga's reflected
// offsets with `offset_of!`.
//
// Buffers of points (rest positions, anchors A, positions x, normals) are `array<vec4<f32>>`:
// a `vec3` array would have a 16-byte stride anyway, and `.w` is 1 for points, 0 for normals.
// Triangles are a flat `array<u32>`, three indices per triangle (Rust `[[u32; 3]]`).

// An affine map as three rows of a 3x4 matrix (Rust `Affine34`).
struct Affine34 {
    r0: vec4<f32>,
    r1: vec4<f32>,
    r2: vec4<f32>,
}

// Static description of one muscle (Rust `MuscleGpu`).
struct MuscleGpu {
    origin1: vec4<f32>,
    origin2: vec4<f32>,
    insertion1: vec4<f32>,
    insertion2: vec4<f32>,
    segments: vec4<u32>,
    slice_base: u32,
    slice_count: u32,
    fallback_segment: u32,
    _pad0: u32,
    rest_length: f32,
    volume_exponent: f32,
    _pad1: vec2<f32>,
}

// Static per-slice data (Rust `SliceGpu`): offset_u = (offset in the slice frame, u_k),
// rest_twist_end = (a0, b0, twist in radians, 1.0 for an end slice).
struct SliceGpu {
    offset_u: vec4<f32>,
    rest_twist_end: vec4<f32>,
    muscle: u32,
    _pad: array<u32, 3>,
}

// One muscle slice this frame (Rust `SliceFrame`): center.w = a_k, x_axis.w = b_k,
// y_axis.w = axis length L; corners indexed (s > 0) + 2 (t > 0).
struct SliceFrame {
    center: vec4<f32>,
    x_axis: vec4<f32>,
    y_axis: vec4<f32>,
    corners: array<vec4<f32>, 4>,
}

// A skin vertex's virtual anchor (Rust `VertexAnchor`): rigid parameters and component index,
// or (s, t, u) and ANCHOR_MUSCLE_BIT | global index of the section's first slice.
// One vertex's share of the skin's own LBS, weights times its blend (Rust `SkinInfluence`).
struct SkinInfluence {
    segments: vec4<u32>,
    weights: vec4<f32>,
}

struct VertexAnchor {
    q: vec3<f32>,
    code: u32,
}

// One directed spring i -> neighbour (Rust `Spring`, 12 bytes, array stride 12).
struct Spring {
    neighbour: u32,
    rest_length: f32,
    stiffness: f32,
}

// Uniform parameters of relax (Rust `RelaxParams`).
// Rust `layout::VolumeParams`: the volume projection's constants.
struct VolumeParams {
    rest_volume: f32,
    stiffness: f32,
    partial_count: u32,
    vertex_count: u32,
    locality: f32,
    clearance: f32,
    _pad1: f32,
    _pad2: f32,
}

// Rust `layout::ContactParams`: the skin–skin contact's constants.
struct ContactParams {
    vertex_count: u32,
    triangle_count: u32,
    buckets: u32,
    chunk_count: u32,
    thickness: f32,
    memory: f32,
    reach: f32,
    stiffness: f32,
}

struct RelaxParams {
    vertex_count: u32,
    anchor_stiffness: f32,
    compress_ratio: f32,
    step_threshold: f32,
}

// One relax dispatch's vertices first_vertex..vertex_end, and the index in the whole
// slot-major layout of its spring buffer's first spring (Rust `layout::RelaxChunk`; see
// `gpu::engine::chunks`: springs past one storage binding).
struct RelaxChunk {
    first_vertex: u32,
    vertex_end: u32,
    spring_base: u32,
    _pad: u32,
}

struct PatchParams {
    iterations: u32,
    rings: u32,
    stride: u32,
    patch_count: u32,
    writes_step: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

// The convergence state of one relaxation, on the GPU only (Rust `ControlGpu`). residual.wgsl
// folds the largest step into `residual_bits`; control.wgsl reads it at every check, records
// it, and once converged zeroes the indirect arguments of the dispatches that remain.
struct ControlGpu {
    residual_bits: atomic<u32>,
    iterations: u32,
    residual: f32,
    converged: u32,
    checks: u32,
    total_iterations: u32,
    check_every: u32,
    early_stop: u32,
    check_count: u32,
    workgroups_x: u32,
    workgroups_y: u32,
    _pad: u32,
}

const ANCHOR_MUSCLE_BIT: u32 = 0x80000000u;

// Below this squared length two points are "the same place" (cpu::relax::COINCIDENT_EPS2).
const COINCIDENT_EPS2: f32 = 1e-24;

// cpu::relax::SWITCH_BAND: half-width, relative to the rest length, of the band over which a
// spring's weight blends from compressive to tensile (tests/gpu_layout.rs compares the two).
const SWITCH_BAND: f32 = 1e-3;

// A spring's weight in the relaxation (relax.wgsl, relax_patch.wgsl): its stiffness times
// compress_ratio below r (1 - SWITCH_BAND), 1 above r (1 + SWITCH_BAND), linear between (1 for
// a zero rest length). Twin of cpu::relax::compress_weight (times the stiffness).
fn spring_weight(compress_ratio: f32, dist: f32, rest_length: f32, stiffness: f32) -> f32 {
    let band = SWITCH_BAND * rest_length;
    let t = select(1.0, clamp((dist - rest_length) / (2.0 * band) + 0.5, 0.0, 1.0), band > 0.0);
    return stiffness * (compress_ratio + (1.0 - compress_ratio) * t);
}

// Invocations per workgroup of the per-vertex and per-slice passes. Set by the engine from
// `gpu::WORKGROUP_SIZE` when it builds the pipelines; the value here is the default naga sees.
override WORKGROUP_SIZE: u32 = 64u;

// `dot(row, vec4(p, 1))` per row: the same expression as `Affine34::point` on the CPU.
fn affine_point(a: Affine34, p: vec3<f32>) -> vec3<f32> {
    let h = vec4<f32>(p, 1.0);
    return vec3<f32>(dot(a.r0, h), dot(a.r1, h), dot(a.r2, h));
}

// Column `c` of the linear part: the image of local axis c (`Affine34::axis`).
fn affine_axis(a: Affine34, c: u32) -> vec3<f32> {
    return vec3<f32>(a.r0[c], a.r1[c], a.r2[c]);
}

// The element an invocation works on. Large counts are dispatched as a 2D grid of workgroups
// (rows of `num_workgroups.x`), because one dimension holds at most 65535 workgroups.
fn linear_index(wid: vec3<u32>, nwg: vec3<u32>, lid: u32) -> u32 {
    return (wid.y * nwg.x + wid.x) * WORKGROUP_SIZE + lid;
}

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

// The per-frame hash of the skin's triangles of the contact passes (cpu::contact, where the
// math is): twins of the Rust constants and helpers of the same names.
const NORMAL_CLASSES: u32 = 24u;
const SCAN_CHUNK: u32 = 64u;
const CLASS_SKIP_DOT: f32 = 1e-3;
const CELL_SIZE_FACTOR: f32 = 1.001;
const CELL_LIMIT: f32 = 1048576.0;
const RADIUS_LIMIT: f32 = 1e30;
const SAME_FACING_COS: f32 = 0.7;
// The cell hash's multipliers (cpu::contact::CELL_HASH).
const CELL_HASH_X: u32 = 73856093u;
const CELL_HASH_Y: u32 = 19349663u;
const CELL_HASH_Z: u32 = 83492791u;
// Most runs of consecutive classes a vertex reads (cpu::contact::MAX_CLASS_RUNS).
const MAX_CLASS_RUNS: u32 = 12u;

fn contact_cell_size(p: ContactParams, radius: f32) -> f32 {
    return CELL_SIZE_FACTOR * (p.reach + radius);
}

fn contact_cell_coord(x: f32, h: f32) -> f32 {
    return clamp(floor(x / h), -CELL_LIMIT, CELL_LIMIT);
}

fn contact_bucket(c: vec3<i32>, buckets: u32) -> u32 {
    let u = bitcast<vec3<u32>>(c);
    return ((u.x * CELL_HASH_X) ^ (u.y * CELL_HASH_Y) ^ (u.z * CELL_HASH_Z)) & (buckets - 1u);
}

fn normal_class(n: vec3<f32>) -> u32 {
    let m = abs(n);
    var axis = 2u;
    if m.x >= m.y && m.x >= m.z {
        axis = 0u;
    } else if m.y >= m.z {
        axis = 1u;
    }
    var r = n.zxy;
    if axis == 0u {
        r = n.xyz;
    } else if axis == 1u {
        r = n.yzx;
    }
    let face = 2u * axis + select(0u, 1u, r.x < 0.0);
    return face * 4u + 2u * select(0u, 1u, r.y >= 0.0) + select(0u, 1u, r.z >= 0.0);
}

fn class_corner(cls: u32, k: u32) -> vec3<f32> {
    let face = cls / 4u;
    let axis = face / 2u;
    let major = select(-1.0, 1.0, face % 2u == 0u);
    let ku = f32(k / 2u);
    let kv = f32(k % 2u);
    let u = select(-ku, ku, (cls / 2u) % 2u == 1u);
    let v = select(-kv, kv, cls % 2u == 1u);
    if axis == 0u {
        return vec3<f32>(major, u, v);
    } else if axis == 1u {
        return vec3<f32>(v, major, u);
    }
    return vec3<f32>(u, v, major);
}

fn triangle_plane(a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> vec4<f32> {
    let m = cross(b - a, c - a);
    let len = sqrt(dot(m, m));
    if !(len > 0.0) {
        return vec4<f32>(0.0);
    }
    let n = m * (1.0 / len);
    return vec4<f32>(n, dot(n, a));
}

fn triangle_centroid(a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> vec3<f32> {
    return (a + b + c) * (1.0 / 3.0);
}

fn triangle_radius(a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> f32 {
    let m = triangle_centroid(a, b, c);
    let r = max(max(length(a - m), length(b - m)), length(c - m));
    return select(RADIUS_LIMIT, r, r < RADIUS_LIMIT);
}

// The key of triangle t in a table of `buckets` buckets, cells of side h.
fn triangle_key(a: vec3<f32>, b: vec3<f32>, c: vec3<f32>, h: f32, buckets: u32) -> u32 {
    let m = triangle_centroid(a, b, c);
    let cell = vec3<i32>(
        i32(contact_cell_coord(m.x, h)),
        i32(contact_cell_coord(m.y, h)),
        i32(contact_cell_coord(m.z, h)),
    );
    return contact_bucket(cell, buckets) * NORMAL_CLASSES + normal_class(triangle_plane(a, b, c).xyz);
}
