//! One deformed frame, as every way of making one returns it: the CPU reference
//! (`cpu::frame`), the GPU engine (`gpu::Engine::read_back`, one mapping per frame;
//! `Engine::frames`, one mapping per batch) and the backend-agnostic `backend::Deformer`.
//!
//! Each array is in welded vertex order (`skin::Skin`; `skin.source_to_vertex` maps a file's
//! vertices to it) or, for the slice frames, in the model's slice order (`model::PackedMuscles`).

use crate::layout::SliceFrame;

/// Everything one frame produces.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// The muscles' slices in world space this frame, one per slice (`slice_frames` pass).
    pub slice_frames: Vec<SliceFrame>,
    /// The virtual anchors `A` in world space (`forward_map` pass), one per welded vertex.
    pub anchors: Vec<[f32; 4]>,
    /// The relaxed skin (after the volume and contact terms when the model has them), `w` = 1.
    pub positions: Vec<[f32; 4]>,
    /// Unit vertex normals of `positions`, `w` = 0; zero where the surrounding area is zero.
    pub normals: Vec<[f32; 4]>,
    /// How the relaxation ended.
    pub relax: RelaxOutcome,
    /// GPU time per pass (timestamp queries); `None` on the CPU, in a batch, after a single
    /// pass (`Engine::run_*`), or when the device has no timestamp queries.
    pub pass_ms: Option<PassMs>,
}

/// How a relaxation ended, on either backend.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RelaxOutcome {
    /// Iterations run (<= the requested count; the iteration of the last check).
    pub iterations: u32,
    /// The largest step `|x^k - x^(k-1)|` at the last check, in skin units.
    pub residual: f32,
    /// True when the loop stopped because the step fell below the threshold.
    pub converged: bool,
}

/// GPU time per pass of one frame, in milliseconds (timestamp queries).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct PassMs {
    /// The `slice_frames` pass.
    pub slice_frames: f64,
    /// The `forward_map` pass.
    pub forward_map: f64,
    /// All relax iterations with their checks and the finalize copy.
    pub relax: f64,
    /// The `normals` pass, with the volume and contact rounds before it.
    pub normals: f64,
}
