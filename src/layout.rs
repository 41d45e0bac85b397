//! The flat, GPU-shaped data that both the CPU reference (`cpu::*`) and the WGSL passes
//! (`shaders/*.wgsl`) read and write. Every struct here has a twin of the same name in
//! `shaders/common.wgsl`; the layouts are checked against naga's reflection in the tests.
//!
//! Rules (see ENVIRONMENT.md): `#[repr(C)]`, `Pod`, only `u32/f32/[f32; N]` fields, padding
//! written out, sizes asserted. No glam types cross this boundary.

use bytemuck::{Pod, Zeroable};

pub use crate::math::Affine34;

/// Marks a muscle anchor in `VertexAnchor::code`; the low bits are then a global slice index.
pub const ANCHOR_MUSCLE_BIT: u32 = 0x8000_0000;

/// Static description of one muscle for `slice_frames`. WGSL twin: `struct MuscleGpu`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct MuscleGpu {
    /// The two origins and two insertions in their segments' frames (`.w` unused, 1).
    pub origin1: [f32; 4],
    pub origin2: [f32; 4],
    pub insertion1: [f32; 4],
    pub insertion2: [f32; 4],
    /// Segment index of origin1, origin2, insertion1, insertion2.
    pub segments: [u32; 4],
    /// First slice of this muscle in the global slice arrays, and how many it has.
    pub slice_base: u32,
    pub slice_count: u32,
    /// Segment whose X (then Y) axis replaces a degenerate end direction.
    pub fallback_segment: u32,
    pub _pad0: u32,
    /// Rest axis length `L0`, volume exponent `γ`.
    pub rest_length: f32,
    pub volume_exponent: f32,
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
    pub segments: [u32; 4],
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
    pub q: [f32; 3],
    pub code: u32,
}
const _: () = assert!(std::mem::size_of::<VertexAnchor>() == 16);

impl VertexAnchor {
    pub fn rigid(component: u32, q: [f32; 3]) -> Self {
        VertexAnchor { q, code: component }
    }
    pub fn muscle(global_slice: u32, stu: [f32; 3]) -> Self {
        VertexAnchor {
            q: stu,
            code: ANCHOR_MUSCLE_BIT | global_slice,
        }
    }
    pub fn is_muscle(&self) -> bool {
        self.code & ANCHOR_MUSCLE_BIT != 0
    }
    pub fn index(&self) -> u32 {
        self.code & !ANCHOR_MUSCLE_BIT
    }
}

/// One directed spring of the skin from vertex i to neighbour j. WGSL twin: `struct Spring`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct Spring {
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
    pub first_vertex: u32,
    /// One past the chunk's last vertex.
    pub vertex_end: u32,
    /// The index, in the whole slot-major layout, of the chunk buffer's first spring.
    pub spring_base: u32,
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
    pub vertex_count: u32,
    /// Where the correction goes (`cpu::volume`): a vertex takes it in proportion to
    /// `min(1, |x − A| / locality)²`, by its distance from its virtual anchor; 0 = every vertex
    /// alike (the plain projection).
    pub locality: f32,
    /// Clearance `h` (`cpu::volume`): a vertex takes `clamp((d − h/2) / h, 0, 1)` of its
    /// share, `d` its distance to the nearest candidate triangle; 0 = off.
    pub clearance: f32,
    pub _pad1: f32,
    pub _pad2: f32,
}
const _: () = assert!(std::mem::size_of::<VolumeParams>() == 32);

/// Uniform of the contact passes (`cpu::contact`): the skin–skin contact's constants.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct ContactParams {
    pub vertex_count: u32,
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

/// Uniform parameters of `relax`. WGSL twin: `struct RelaxParams`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct RelaxParams {
    pub vertex_count: u32,
    pub anchor_stiffness: f32,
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
    pub check_every: u32,
    pub early_stop: u32,
    pub check_count: u32,
    /// Workgroup grid of the per-vertex passes, for arming the finalize dispatch.
    pub workgroups_x: u32,
    pub workgroups_y: u32,
    pub _pad: u32,
}
const _: () = assert!(std::mem::size_of::<ControlGpu>() == 48);
