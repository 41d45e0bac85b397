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

// Rust `layout::ContactParams`: the skin–skin contact's per-frame constants.
struct ContactParams {
    vertex_count: u32,
    depth: f32,
    stiffness: f32,
    _pad: f32,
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
