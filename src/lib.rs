//! # sinew
//!
//! Deforms a pre-existing triangle-mesh skin over an anatomical body — bones, muscles and
//! generalized tissue ("stuffing") — after Schneider & Wilhelms, *Hybrid Anatomically Based
//! Modeling of Animals* (1998).
//!
//! Data flow (see ARCHITECTURE.md):
//!
//! 1. `rig` loads a rig file into a `body::Body`, a `skin::Skin` and `model::SkinParams`.
//! 2. `anchor` attaches each skin vertex once, on the CPU, to its nearest component and stores
//!    its *virtual anchor*: the vertex's rest position in that component's own parameters.
//! 3. Per frame, FK runs on the CPU (`model::FrameInput`), then four passes — `slice_frames`,
//!    `forward_map`, `relax`, `normals` — run either on the GPU (`gpu`, WGSL in `shaders/`) or
//!    on the CPU reference (`cpu`), which share names, formulas and data layout (`layout`).

pub mod anchor;
pub mod animation;
pub mod app;
pub mod assets;
pub mod backend;
pub mod bench;
pub mod body;
pub mod bvh;
pub mod compare;
pub mod conformance;
pub mod cpu;
pub mod creature;
pub mod error;
pub mod fit;
pub mod frame;
pub mod gpu;
pub mod import;
pub mod io;
pub mod layout;
pub mod math;
pub mod model;
pub mod output;
pub mod quality;
pub mod render;
pub mod rig;
pub mod seams;
pub mod skin;
pub mod stats;
pub mod testgen;

pub use error::{Error, Result};
