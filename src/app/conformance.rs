//! `sinew conformance [RIG]`: every pass on the CPU reference and on this machine's adapter,
//! compared against the bounds of SPEC §8. Without a rig it runs seeded random bodies (from a
//! few dozen to 25k vertices) and the built-in creature through its trot; with one, that rig
//! through (up to 8 frames of) its animation. Exits with 1 past any bound.

use std::path::Path;

use crate::anchor::{build_model, BuildOptions};
use crate::conformance::{run_case, CaseReport, ConformanceReport};
use crate::creature::Creature;
use crate::error::{Error, Result};
use crate::gpu::GpuContext;
use crate::io::write_atomic;
use crate::model::{FrameInput, Model, SkinParams};
use crate::rig::load_rig;
use crate::testgen::{random_body, random_pose, RandomBodyOptions};

fn case(
    ctx: &GpuContext,
    name: String,
    model: &Model,
    inputs: &[FrameInput],
) -> Result<CaseReport> {
    let mut r = run_case(ctx, model, inputs)?;
    r.name = name;
    eprintln!(
        "  {:<28} {:>8} vertices  {}",
        r.name,
        r.vertices,
        if r.ok { "ok" } else { "FAILED" }
    );
    Ok(r)
}

/// Checks `rig` (or the random bodies and the creature) CPU vs adapter, prints the table, writes
/// `report` (JSON; an existing file needs `force`); errs past a bound or if a rerun differs.
pub fn run(rig: Option<&Path>, report: Option<&Path>, force: bool) -> Result<()> {
    let ctx = GpuContext::new()?;
    eprintln!("sinew conformance on {}", ctx.summary());
    let mut cases = Vec::new();
    match rig {
        Some(path) => {
            let rig = load_rig(path)?;
            let skin = rig.skin();
            let options = rig.build_options(&skin);
            let (model, _) = build_model(rig.body.clone(), skin, rig.params.clone(), options)?;
            let n = rig.animation.frame_count();
            let step = n.div_ceil(8).max(1);
            let segments = model.body.skeleton.len();
            let inputs: Vec<FrameInput> = (0..n)
                .step_by(step)
                .map(|k| model.frame_input(&rig.animation.sample_frame(segments, k)))
                .collect();
            cases.push(case(&ctx, path.display().to_string(), &model, &inputs)?);
        }
        None => {
            for (seed, vertices) in [(1u64, 60usize), (2, 500), (3, 2000), (4, 8000), (5, 25000)] {
                let (body, skin) = random_body(&RandomBodyOptions {
                    seed,
                    target_vertices: vertices,
                    ..RandomBodyOptions::default()
                });
                let (model, _) =
                    build_model(body, skin, SkinParams::default(), BuildOptions::default())?;
                let inputs: Vec<FrameInput> = (0..3)
                    .map(|k| model.frame_input(&random_pose(&model.body, seed * 7 + k, 0.8)))
                    .collect();
                cases.push(case(
                    &ctx,
                    format!("random body (seed {seed})"),
                    &model,
                    &inputs,
                )?);
            }
            let c = Creature::try_new(20_000)?;
            let animation = c.animation.clone();
            let (model, _) = build_model(c.body, c.skin, c.params, BuildOptions::default())?;
            let segments = model.body.skeleton.len();
            let inputs: Vec<FrameInput> = (0..animation.frame_count())
                .step_by(5)
                .map(|k| model.frame_input(&animation.sample_frame(segments, k)))
                .collect();
            cases.push(case(&ctx, "built-in creature".into(), &model, &inputs)?);
        }
    }
    let r = ConformanceReport::new(ctx.summary(), cases);
    println!("{:<14} {:>14} {:>14}  ok", "pass", "max abs error", "bound");
    for p in &r.passes {
        println!(
            "{:<14} {:>14.3e} {:>14.3e}  {}",
            p.name,
            p.max_abs_error,
            p.bound,
            if p.ok { "yes" } else { "NO" }
        );
    }
    let deterministic = r.cases.iter().all(|c| c.deterministic);
    println!(
        "deterministic (same frame twice, bit-identical): {}",
        if deterministic { "yes" } else { "NO" }
    );
    if let Some(path) = report {
        let text =
            serde_json::to_string_pretty(&r).map_err(|e| Error::Runtime(format!("report: {e}")))?;
        write_atomic(path, text.as_bytes(), force)?;
    }
    if r.ok && deterministic {
        Ok(())
    } else {
        Err(Error::Runtime(
            "conformance: some pass is past its bound (see the table)".into(),
        ))
    }
}
