//! Anchoring (SPEC §4) against independent truth: brute-force nearest components, the rest
//! pose reproduced by the forward map, rigid motion of rigid anchors, and the tri-affine
//! inverse on bent and twisted muscles.

mod blend;
mod build_model;
mod fallback;
mod forward_map;
mod nearest;
mod sections;
mod support;
