//! Headless pictures, checked against geometry rather than against stored images: a sphere's
//! silhouette has the area and center of the ellipse that the cone of sight lines tangent to
//! it cuts from the image plane; its shading is Lambert's law evaluated at the true sphere
//! normal of each pixel's sight line; the anatomy view of a hand-built leg shows its tissues
//! in their colours, the skin-only view of the same scene none of them. The GPU tests run on
//! whatever adapter the environment names (lavapipe here) and fail without one.
//!
//! One test binary, its tests grouped by what they check: `shader` (the WGSL and its Rust
//! twins), `framing` (the camera), `silhouettes` (coverage against the analytic ellipse),
//! `shading` (Lambert and heat colours), `mesh_sources` (GPU, engine and CPU vertices draw
//! alike), `anatomy` (tissue views) and `picture_files` (GIF, PNG, contact sheets); `support`
//! holds the helpers they share.

#[path = "../common/mod.rs"]
mod common;

mod support;

mod anatomy;
mod framing;
mod mesh_sources;
mod picture_files;
mod shader;
mod shading;
mod silhouettes;
