//! The flat, GPU-shaped data that both the CPU reference (`cpu::*`) and the WGSL passes
//! (`shaders/*.wgsl`) read and write. Every struct here has a twin of the same name in
//! `shaders/common.wgsl`; the layouts are checked against naga's reflection in the tests.
//!
//! Rules (see the team's `../shared/ENVIRONMENT.md`, outside this repository): `#[repr(C)]`,
//! `Pod`, only `u32/f32/[f32; N]` fields, padding written out, sizes asserted. No glam types
//! cross this boundary.

use bytemuck::{Pod, Zeroable};

pub use crate::math::Affine34;

/// Invocations per workgroup of the per-vertex and per-slice passes, and the block of the
/// volume term's fixed-order sums on both twins (`cpu::volume`). The shaders take it as the
/// pipeline-overridable constant `WORKGROUP_SIZE`, so this is the one place to change it. It
/// must be a power of two (the residual reduction halves it) and at most the adapter's 256.
pub const WORKGROUP_SIZE: u32 = 64;
const _: () = assert!(WORKGROUP_SIZE.is_power_of_two() && WORKGROUP_SIZE <= 256);

/// Marks a muscle anchor in `VertexAnchor::code`; the low bits are then a global slice index.
pub const ANCHOR_MUSCLE_BIT: u32 = 0x8000_0000;

/// Static description of one muscle for `slice_frames`. WGSL twin: `struct MuscleGpu`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct MuscleGpu {
    /// The two origins and two insertions in their segments' frames (`.w` unused, 1).
    pub origin1: [f32; 4],
    /// Second origin `o2`, in the frame of segment `segments[1]`.
    pub origin2: [f32; 4],
    /// First insertion `i1`, in the frame of segment `segments[2]`.
    pub insertion1: [f32; 4],
    /// Second insertion `i2`, in the frame of segment `segments[3]`.
    pub insertion2: [f32; 4],
    /// Segment index of origin1, origin2, insertion1, insertion2.
    pub segments: [u32; 4],
    /// First slice of this muscle in the global slice arrays, and how many it has.
    pub slice_base: u32,
    /// The muscle's slice count `N` (its sections are `N - 1`).
    pub slice_count: u32,
    /// Segment whose X (then Y) axis replaces a degenerate end direction.
    pub fallback_segment: u32,
    /// Padding to a 16-byte boundary, as in the WGSL twin; written 0.
    pub _pad0: u32,
    /// Rest axis length `L0`, volume exponent `γ`.
    pub rest_length: f32,
    /// `γ`: interior slices scale by `(L0 / L)^(γ/2)`; 0 turns volume preservation off.
    pub volume_exponent: f32,
    /// Padding to the struct's 112 bytes, as in the WGSL twin; written 0.
    pub _pad1: [f32; 2],
}
const _: () = assert!(std::mem::size_of::<MuscleGpu>() == 112);

/// Static per-slice data. WGSL twin: `struct SliceGpu`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct SliceGpu {
    /// Offset of the slice center in its own frame (X_k, Y_k, Z); `.w` = u_k = k/(N-1).
    pub offset_u: [f32; 4],
    /// Rest radii a0, b0; twist (radians); 1.0 for an end slice (keeps rest radii), else 0.0.
    pub rest_twist_end: [f32; 4],
    /// Index of the muscle this slice belongs to.
    pub muscle: u32,
    /// Padding to the struct's 48 bytes, as in the WGSL twin; written 0.
    pub _pad: [u32; 3],
}
const _: () = assert!(std::mem::size_of::<SliceGpu>() == 48);

/// One slice of a muscle in world space this frame. WGSL twin: `struct SliceFrame`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable, Default)]
pub struct SliceFrame {
    /// Center C_k; `.w` = a_k (radius along X_k).
    pub center: [f32; 4],
    /// X_k; `.w` = b_k (radius along Y_k).
    pub x_axis: [f32; 4],
    /// Y_k = Z × X_k; `.w` = the axis length L this frame.
    pub y_axis: [f32; 4],
    /// P_k(s, t) at (-1,-1), (+1,-1), (-1,+1), (+1,+1): index = (s>0) + 2 (t>0).
    pub corners: [[f32; 4]; 4],
}
const _: () = assert!(std::mem::size_of::<SliceFrame>() == 112);

/// One welded vertex's share of the skin's own linear blend skinning, for
/// `skin_params.lbs_blend` (`cpu::forward_map::lbs_blended`): up to four segments and their
/// weights, the weights already multiplied by the vertex's blend `γ` (all zero: the anatomy's
/// anchor alone). WGSL twin: `struct SkinInfluence` (32 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct SkinInfluence {
    /// Skeleton segment index of each of the four slots (whose world transform the LBS uses).
    pub segments: [u32; 4],
    /// Each slot's skin weight times `γ`; a slot with weight 0 is skipped.
    pub weights: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<SkinInfluence>() == 32);

/// A skin vertex's virtual anchor. WGSL twin: `struct VertexAnchor` (vec3 + u32 = 16 bytes).
///
/// Rigid: `q` are the component's parameters (unit-sphere or box), `code` the component index.
/// Muscle: `q = (s, t, u)` of section k, `code = ANCHOR_MUSCLE_BIT | global slice index of k`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct VertexAnchor {
    /// The vertex's rest position in the component's parameters: rigid `q`, or muscle `(s, t, u)`.
    pub q: [f32; 3],
    /// Rigid: the component index; muscle: [`ANCHOR_MUSCLE_BIT`] | the global slice index.
    pub code: u32,
}
const _: () = assert!(std::mem::size_of::<VertexAnchor>() == 16);

impl VertexAnchor {
    /// An anchor on rigid component `component` (bone or stuffing) at its parameters `q`.
    pub fn rigid(component: u32, q: [f32; 3]) -> Self {
        VertexAnchor { q, code: component }
    }
    /// An anchor in the muscle section that starts at slice `global_slice`, at `(s, t, u)`.
    pub fn muscle(global_slice: u32, stu: [f32; 3]) -> Self {
        VertexAnchor {
            q: stu,
            code: ANCHOR_MUSCLE_BIT | global_slice,
        }
    }
    /// True when `code` has [`ANCHOR_MUSCLE_BIT`]: `q` is then `(s, t, u)` of a section.
    pub fn is_muscle(&self) -> bool {
        self.code & ANCHOR_MUSCLE_BIT != 0
    }
    /// `code` without the muscle bit: the component index, or the muscle's global slice index.
    pub fn index(&self) -> u32 {
        self.code & !ANCHOR_MUSCLE_BIT
    }
}

/// One directed spring of the skin from vertex i to neighbour j. WGSL twin: `struct Spring`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct Spring {
    /// Welded vertex index `j` at the spring's other end.
    pub neighbour: u32,
    /// r_ij = (1 - prestretch) |rest_i - rest_j|.
    pub rest_length: f32,
    /// k_e c_ij.
    pub stiffness: f32,
}
const _: () = assert!(std::mem::size_of::<Spring>() == 12);

/// Which vertices one relax dispatch relaxes, and where their springs start
/// (`gpu::engine::chunks`: springs past one storage binding). WGSL twin: `struct RelaxChunk`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct RelaxChunk {
    /// The chunk's first vertex (welded index).
    pub first_vertex: u32,
    /// One past the chunk's last vertex.
    pub vertex_end: u32,
    /// The index, in the whole slot-major layout, of the chunk buffer's first spring.
    pub spring_base: u32,
    /// Padding to the struct's 16 bytes, as in the WGSL twin; written 0.
    pub _pad: u32,
}
const _: () = assert!(std::mem::size_of::<RelaxChunk>() == 16);

/// Uniform parameters of one patched relax dispatch (`relax_patch.wgsl`,
/// `cpu::relax::patches`). WGSL twin: `struct PatchParams`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct PatchParams {
    /// Jacobi iterations each dispatch runs inside its patches.
    pub iterations: u32,
    /// Halo rings of the plan (`RelaxPatches::rings`).
    pub rings: u32,
    /// `u32`s per patch in the patch table (`rings + 2`).
    pub stride: u32,
    /// Patches in the table (the dispatch grid may hold a few more workgroups).
    pub patch_count: u32,
    /// 1: the dispatch ends on a convergence check and folds its last iteration's largest step
    /// into `ControlGpu::residual_bits` itself (a one-patch skin; `cpu::relax::patches`).
    pub writes_step: u32,
    /// Padding to the struct's 32 bytes, as in the WGSL twin; written 0.
    pub _pad: [u32; 3],
}
const _: () = assert!(std::mem::size_of::<PatchParams>() == 32);

/// Uniform parameters of the volume projection (`volume_gradient`, `volume_lambda`). WGSL
/// twin: `struct VolumeParams`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct VolumeParams {
    /// The rest skin's enclosed volume, as `cpu::volume` computes it.
    pub rest_volume: f32,
    /// Fraction of the volume error one projection removes.
    pub stiffness: f32,
    /// Partial sums written by `volume_gradient`: one per workgroup of the engine's dispatch
    /// grid (the engine sets it; the CPU twin sums however many blocks it has).
    pub partial_count: u32,
    /// Welded skin vertices the projection moves.
    pub vertex_count: u32,
    /// Where the correction goes (`cpu::volume`): a vertex takes it in proportion to
    /// `min(1, |x − A| / locality)²`, by its distance from its virtual anchor; 0 = every vertex
    /// alike (the plain projection).
    pub locality: f32,
    /// Clearance `h` (`cpu::volume`): a vertex takes `clamp((d − h/2) / h, 0, 1)` of its
    /// share, `d` its distance to the nearest candidate triangle; 0 = off.
    pub clearance: f32,
    /// Padding to the struct's 32 bytes, as in the WGSL twin; written 0.
    pub _pad1: f32,
    /// Padding, as `_pad1`.
    pub _pad2: f32,
}
const _: () = assert!(std::mem::size_of::<VolumeParams>() == 32);

/// Uniform of the contact passes (`cpu::contact`): the skin–skin contact's constants.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct ContactParams {
    /// Welded skin vertices (the contact passes' per-vertex grid).
    pub vertex_count: u32,
    /// Skin triangles hashed into the table each frame.
    pub triangle_count: u32,
    /// Buckets of the per-frame hash of the skin's triangles, a power of two
    /// (`skin::contact::table_buckets`); the table has `buckets × NORMAL_CLASSES` entries.
    pub buckets: u32,
    /// How many `SCAN_CHUNK`-entry chunks the table's prefix sum walks.
    pub chunk_count: u32,
    /// The gap skin keeps from other skin (`skin_params.contact_thickness`, skin units).
    pub thickness: f32,
    /// Rest distance below which a pair keeps the side and gap it had at rest
    /// (`skin::contact::MEMORY_THICKNESSES × thickness`).
    pub memory: f32,
    /// The farthest from a triangle a pair acts (skin units): the thickness, or the deepest
    /// any vertex is still pushed out from (`Model::contact_rest`'s `w`), whichever is more.
    pub reach: f32,
    /// Fraction of the penetration one step removes, in (0, 1].
    pub stiffness: f32,
}
const _: () = assert!(std::mem::size_of::<ContactParams>() == 32);

/// Normal classes of the hash: each of the six faces of the cube of directions in 2 × 2
/// quarters (`cpu::contact::normal_class`).
pub const NORMAL_CLASSES: u32 = 24;
/// Table entries one invocation of the scan passes sums.
pub const SCAN_CHUNK: u32 = 64;

/// Entries of the hash table: `buckets × NORMAL_CLASSES`.
pub fn table_entries(params: &ContactParams) -> usize {
    params.buckets as usize * NORMAL_CLASSES as usize
}

/// The chunks `contact_scan_*` walk for a table of `entries`.
pub fn chunk_count(entries: usize) -> u32 {
    entries.div_ceil(SCAN_CHUNK as usize) as u32
}

/// Uniform parameters of `relax`. WGSL twin: `struct RelaxParams`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct RelaxParams {
    /// Welded skin vertices relaxed.
    pub vertex_count: u32,
    /// `k_a`, the pull toward each vertex's virtual anchor (`skin_params.anchor_stiffness`).
    pub anchor_stiffness: f32,
    /// Spring weight factor while compressed (`skin_params.compress_ratio`): below
    /// `r_ij (1 - SWITCH_BAND)`, blended to 1 across the band (`cpu::relax::compress_weight`).
    pub compress_ratio: f32,
    /// Converged when the largest step falls below this (tolerance x mean rest edge length).
    pub step_threshold: f32,
}
const _: () = assert!(std::mem::size_of::<RelaxParams>() == 16);

/// GPU-side state of one relaxation. WGSL twin: `struct ControlGpu`; written by
/// `residual.wgsl` and `control.wgsl` only (`gpu::schedule`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable, Default)]
pub struct ControlGpu {
    /// Largest step of the current check, as `f32` bits (`atomicMax` by residual.wgsl).
    pub residual_bits: u32,
    /// Iterations run, as of the last check.
    pub iterations: u32,
    /// The largest step at the last check.
    pub residual: f32,
    /// 1 once the step fell below the threshold.
    pub converged: u32,
    /// Checks done so far.
    pub checks: u32,
    /// The schedule: iterations requested, check interval, whether to stop early, checks.
    pub total_iterations: u32,
    /// Iterations between convergence checks (at least 1; a check also follows the last).
    pub check_every: u32,
    /// 1: stop once the step falls below `step_threshold`; 0: run all `total_iterations`.
    pub early_stop: u32,
    /// Checks scheduled: `ceil(total_iterations / check_every)`, 0 without iterations.
    pub check_count: u32,
    /// Workgroup grid of the per-vertex passes, for arming the finalize dispatch.
    pub workgroups_x: u32,
    /// The grid's Y extent: 1 unless X alone would pass the adapter's per-dimension limit.
    pub workgroups_y: u32,
    /// Padding to the struct's 48 bytes, as in the WGSL twin; written 0.
    pub _pad: u32,
}
const _: () = assert!(std::mem::size_of::<ControlGpu>() == 48);
