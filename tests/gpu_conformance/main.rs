//! The GPU engine against the CPU reference (SPEC §8), on this machine's adapter.
//!
//! Run with `WGPU_BACKEND=vulkan WGPU_ADAPTER_NAME=llvmpipe` on a machine without a GPU (Mesa
//! lavapipe). These tests FAIL, never skip, when no adapter is found.
//!
//! Each pass is compared alone from identical inputs (`conformance::run_case`), on seeded random
//! bodies from a handful of vertices to ~100k, on hand-made edge cases (no muscles, no
//! triangles, mesh bones, far-extrapolated muscle anchors), and on the real horse mesh. Then
//! the engine's own machinery: early stop on both ping-pong parities against the CPU's
//! iteration count, zero iterations, no history between frames, bit-identical reruns, the 2D
//! dispatch grid, refusals (limits, bad input, no adapter) and per-pass timestamps.

mod dispatch;
mod edge_cases;
mod horse;
mod outputs;
mod passes;
mod random_bodies;
mod refusals;

use std::sync::OnceLock;

use sinew::anchor::build_model;
use sinew::body::Body;
use sinew::conformance::CaseReport;
use sinew::gpu::GpuContext;
use sinew::model::{FrameInput, Model, SkinParams};
use sinew::skin::Skin;
use sinew::testgen::{random_body, random_pose, RandomBodyOptions};

/// One device for the whole test binary; a missing adapter fails every test that needs one.
fn ctx() -> &'static GpuContext {
    static CTX: OnceLock<GpuContext> = OnceLock::new();
    CTX.get_or_init(|| {
        let ctx = GpuContext::new().unwrap_or_else(|e| panic!("GPU tests need an adapter: {e}"));
        eprintln!(
            "adapter: {} ; timestamps: {}",
            ctx.summary(),
            ctx.has_timestamps()
        );
        ctx
    })
}

fn random_model(seed: u64, target_vertices: usize, params: SkinParams) -> Model {
    let (body, skin) = random_body(&RandomBodyOptions {
        seed,
        target_vertices,
        ..RandomBodyOptions::default()
    });
    build_model(body, skin, params, Default::default())
        .unwrap()
        .0
}

/// The model of `skin` over `body` with the default skin params, anchored as the paper does.
fn default_model(body: Body, skin: Skin) -> Model {
    build_model(body, skin, SkinParams::default(), Default::default())
        .unwrap()
        .0
}

/// A few poses: one within the limits, one asking for angles past them (clamped by FK).
fn poses(model: &Model, seed: u64, count: usize) -> Vec<FrameInput> {
    (0..count)
        .map(|k| {
            model.frame_input(&random_pose(
                &model.body,
                seed * 31 + k as u64,
                if k % 2 == 0 { 0.6 } else { 1.3 },
            ))
        })
        .collect()
}

/// Every pass of the case within its bound, and bit-identical reruns.
fn assert_case(name: &str, report: CaseReport) -> CaseReport {
    assert_passes(
        name,
        report,
        &[
            "slice_frames",
            "forward_map",
            "relax",
            "normals",
            "volume",
            "whole_frame",
        ],
    )
}

/// The named passes within their bounds (the others are printed), bit-identical reruns, and
/// early stops after the CPU's iteration counts.
fn assert_passes(name: &str, mut report: CaseReport, asserted: &[&str]) -> CaseReport {
    report.name = name.to_string();
    for p in &report.passes {
        let checked = asserted.contains(&p.name.as_str());
        eprintln!(
            "{name:>16} {:>7} v amp {:>8.1e}  {:<13} {:>10.3e} / {:>9.3e}  ({} compared){}",
            report.vertices,
            report.amplification,
            p.name,
            p.max_abs_error,
            p.bound,
            p.compared,
            match (p.ok, checked) {
                (true, _) => "",
                (false, true) => "  FAIL",
                (false, false) => "  (over the bound; not asserted, see the test's docs)",
            }
        );
        if checked {
            assert!(p.compared > 0, "{name}: {} compared nothing", p.name);
            assert!(
                p.ok,
                "{name}: {} off by {} (bound {}): {report:#?}",
                p.name, p.max_abs_error, p.bound
            );
        }
    }
    assert!(
        report.deterministic,
        "{name}: the same frame twice on the GPU gave different bits"
    );
    for s in &report.schedule {
        assert_eq!(
            s.cpu_iterations, s.gpu_iterations,
            "{name}: early stop after different iteration counts: {s:?}"
        );
    }
    report
}
