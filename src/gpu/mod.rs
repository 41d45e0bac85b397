//! The GPU engine: the passes of SPEC §5 as WGSL compute shaders on wgpu.
//!
//! - [`context`]: the adapter policy (`WGPU_BACKEND`, `WGPU_ADAPTER_NAME`) and the device, or a
//!   device and queue the caller already owns.
//! - [`pipelines`]: one table declaring every pipeline, its shader and its bindings in order;
//!   layouts and pipelines are built from it and nothing else.
//! - [`schedule`]: the GPU-side convergence state (`ControlGpu`) and where each dispatch of a
//!   relaxation finds its indirect arguments.
//! - [`engine`]: buffers uploaded once per model, one submit per frame (slice_frames,
//!   forward_map, relax iterations with on-GPU convergence checks, finalize, normals), and
//!   read-back as a separate step; its buffers (`engine::buffers`, sized first by
//!   `engine::plan`) and bind groups (`engine::groups`) are made in modules of their own.
//!
//! Each shader in `shaders/` has a CPU twin of the same stem in `crate::cpu`; the conformance
//! suite (`crate::conformance`) holds them together.

pub mod context;
pub mod engine;
pub mod pipelines;
pub mod schedule;

pub use context::{AdapterRequest, AdapterSummary, GpuContext};
pub use engine::{
    relax_patches_default_for, BufferLimits, Engine, EngineOptions, READBACK_BUDGET_BYTES,
};
pub use schedule::RelaxRun;

/// Build shader modules with wgpu's runtime bounds checks off (`create_shader_module_trusted`).
/// A speed lever for these internal, validated shaders (`../shared/ENVIRONMENT.md` measured
/// ~15% on relax through lavapipe). Safe because `Engine` checks every index it uploads (neighbours,
/// triangles, anchors' components and sections) before any dispatch; the conformance suite
/// runs with it.
pub const TRUSTED_SHADERS: bool = true;
