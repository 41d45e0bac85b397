//! `sinew compare MODEL.gltf --clip NAME`: sinew against linear blend skinning (LBS) and
//! dual-quaternion skinning (DQS) on a rigged glTF clip ([`crate::compare`]).
//!
//! It fits an anatomy with `sinew fit`'s fitter (in a temporary directory), deforms frames
//! `k = 0..N` at `t = k / N × T` with all three, prints one row per frame and deformer and a
//! summary line of each one's worst frames, and writes, when asked:
//! - `--report FILE`: the JSON of [`CompareReport`];
//! - `--pictures DIR`: `DIR/compare_worst.png`, the frame where LBS changes the volume most,
//!   drawn three times side by side, left to right **sinew | LBS | DQS**, with one camera
//!   framed on the union of the three skins' bounds (so their sizes compare), each panel
//!   640 × 480 ([`PANEL_WIDTH`], [`PANEL_HEIGHT`]), separated by the contact sheet's gap;
//!   and `DIR/compare_correction.png`, sinew's skin at that frame coloured by how far the
//!   volume and contact terms moved each vertex ([`correction_picture`]: blue none, yellow half, red the
//!   largest, which is printed), with the same camera as sinew's panel.
//!
//! Existing outputs are refused before any work unless `--force` is given.

use std::path::{Path, PathBuf};

use glam::Vec3;
use image::RgbaImage;

use crate::compare::{run_comparison, CompareReport, Comparison, FramePositions, Method};
use crate::error::{Error, Result};
use crate::gpu::GpuContext;
use crate::io::write_atomic;
use crate::render::{contact_sheet, encode_png, vertex_normals, Camera, Renderer, SkinMesh};

use crate::backend::BackendChoice;

/// The size of each of the picture's three panels.
pub const PANEL_WIDTH: u32 = 640;
/// Each panel's height in pixels (its width is [`PANEL_WIDTH`]); also the correction picture's.
pub const PANEL_HEIGHT: u32 = 480;
/// The picture's file name in `--pictures DIR`.
pub const PICTURE: &str = "compare_worst.png";
/// The volume and contact terms' correction at the same frame, in `--pictures DIR`.
pub const CORRECTION_PICTURE: &str = "compare_correction.png";

/// What `sinew compare` was asked to do (its command-line arguments).
#[derive(Clone, Debug, clap::Args)]
pub struct CompareArgs {
    /// The rigged glTF/GLB.
    pub model: PathBuf,
    /// Name of the glTF animation (clip) to deform; an unknown name lists the file's clips.
    #[arg(long)]
    pub clip: String,
    /// Frames k = 0..N at k/N of the clip's length.
    #[arg(long, default_value_t = 8)]
    pub frames: usize,
    /// Draw LBS's worst frame with sinew | LBS | DQS side by side as DIR/compare_worst.png.
    #[arg(long)]
    pub pictures: Option<PathBuf>,
    /// What deforms sinew's frames: auto (GPU if an adapter exists, else CPU), gpu or cpu.
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    pub backend: BackendChoice,
    /// `--report FILE` (the JSON of `CompareReport`) and `--force`.
    #[command(flatten)]
    pub output: super::ReportArgs,
}

/// Runs `sinew compare`; returns the report (also written with `--report`).
pub fn run(args: &CompareArgs) -> Result<CompareReport> {
    let picture = args.pictures.as_ref().map(|d| d.join(PICTURE));
    let correction = args.pictures.as_ref().map(|d| d.join(CORRECTION_PICTURE));
    check_inputs(args, picture.as_deref())?;
    check_inputs(args, correction.as_deref())?;
    // Pictures need an adapter whatever the backend: find out before the work, not after.
    let render_ctx =
        match &picture {
            Some(_) => Some(GpuContext::new().map_err(|e| {
                Error::Gpu(format!("--pictures needs an adapter to render with: {e}"))
            })?),
            None => None,
        };
    let asset = crate::import::load_gltf(&args.model)?;
    let duration = asset.clip_duration(&args.clip)?;
    let fitted = crate::compare::fit_model(&args.model, &args.clip)?;
    eprint!("{}", fitted.fit.summary());
    let (asset, model) = (&fitted.asset, &fitted.model);
    let comparison = run_comparison(asset, model, &args.clip, args.frames, args.backend)?;
    let report = CompareReport::new(
        &args.model.display().to_string(),
        &args.clip,
        duration,
        &model.skin,
        &comparison,
    );
    print!("{}", rows_text(&comparison));
    println!("{}", summary(&report));
    if let Some(path) = &args.output.report {
        let text = serde_json::to_string_pretty(&report)
            .map_err(|e| Error::Runtime(format!("report: {e}")))?;
        write_atomic(path, text.as_bytes(), args.output.overwrite.force)?;
    }
    if let (Some(path), Some(ctx), Some(worst)) = (&picture, &render_ctx, &comparison.lbs_worst) {
        let image = side_by_side(ctx, worst, &model.skin.triangles)?;
        write_atomic(path, &encode_png(&image)?, args.output.overwrite.force)?;
        eprintln!(
            "sinew: {}: frame {} (t = {:.3} s, LBS's largest volume change), left to right sinew | LBS | DQS",
            path.display(),
            worst.frame,
            worst.time
        );
        let pose = crate::compare::pose_for(asset, model, &args.clip, worst.time)?;
        let (image, largest) = correction_picture(ctx, model, &pose, worst)?;
        let path = correction.as_ref().expect("with --pictures");
        write_atomic(path, &encode_png(&image)?, args.output.overwrite.force)?;
        let extent = model.skin.extent();
        eprintln!(
            "sinew: {}: the volume and contact terms' correction at frame {} (blue none, red the largest: {largest:.3e}, {:.3} % of the extent)",
            path.display(),
            worst.frame,
            100.0 * largest / extent.max(f32::MIN_POSITIVE)
        );
    }
    Ok(report)
}

/// Bad arguments, a missing model and outputs in the way, before any work.
fn check_inputs(args: &CompareArgs, picture: Option<&Path>) -> Result<()> {
    if args.frames == 0 {
        return Err(Error::input("--frames", "must be at least 1"));
    }
    if !args.model.is_file() {
        let what = if args.model.exists() {
            "is not a file (expected a rigged .gltf or .glb)"
        } else {
            "no such file (expected a rigged .gltf or .glb)"
        };
        return Err(Error::input(args.model.display().to_string(), what));
    }
    for p in args
        .output
        .report
        .iter()
        .map(PathBuf::as_path)
        .chain(picture)
    {
        crate::io::refuse_existing(p, args.output.overwrite.force)?;
    }
    Ok(())
}

/// One row per frame and deformer.
fn rows_text(c: &Comparison) -> String {
    let mut s = format!(
        "{:>5} {:>7}  {:<8} {:>9} {:>9} {:>9} {:>11} {:>10}\n",
        "frame", "time", "deformer", "volume", "crossings", "self-int", "strain mean", "strain max"
    );
    for r in &c.rows {
        for method in Method::ALL {
            let m = r.of(method);
            s += &format!(
                "{:>5} {:>7.3}  {:<8} {:>+7.2} % {:>9} {:>9} {:>11.3} {:>10.3}\n",
                r.frame,
                r.time,
                method.name(),
                100.0 * m.volume_change,
                m.crossings,
                m.self_intersections,
                m.strain_mean,
                m.strain_max
            );
        }
    }
    s
}

/// The worst frames of each deformer, in one line.
fn summary(report: &CompareReport) -> String {
    let Some(w) = &report.worst else {
        return "no frames".to_string();
    };
    let each = |f: &dyn Fn(&crate::compare::WorstOf) -> String| {
        [("sinew", &w.sinew), ("LBS", &w.lbs), ("DQS", &w.dqs)]
            .iter()
            .map(|(name, x)| format!("{name} {}", f(x)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "worst volume change: {}; most crossings beyond bind ({} at bind): {}",
        each(&|x| format!(
            "{:+.2} % (frame {})",
            100.0 * x.volume_change,
            x.volume_frame
        )),
        report.rest_crossings,
        each(&|x| format!("{} (frame {})", x.crossings, x.crossings_frame)),
    )
}

/// Sinew's skin at `pose` (CPU reference) coloured by the size of the volume and contact
/// terms' correction: per vertex `|x - x_off|`, `x_off` the same frame with
/// `volume_projections` and `contact_steps` 0, divided by the largest (returned, in skin
/// units; 0 when the rig has neither term, and
/// then the picture is all blue). The camera is [`side_by_side`]'s, framed on the three skins
/// of `skins`, so the picture lies over sinew's panel.
pub fn correction_picture(
    ctx: &GpuContext,
    model: &crate::model::Model,
    pose: &crate::body::Pose,
    skins: &FramePositions,
) -> Result<(RgbaImage, f32)> {
    let input = model.frame_input(pose);
    let on = crate::cpu::frame(model, &input, None)?.positions;
    let mut plain = model.clone();
    plain.params.volume_projections = 0;
    plain.params.contact_steps = 0;
    let off = crate::cpu::frame(&plain, &input, None)?.positions;
    let size: Vec<f32> = on
        .iter()
        .zip(&off)
        .map(|(a, b)| {
            let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
            (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
        })
        .collect();
    let largest = size
        .iter()
        .copied()
        .filter(|d| d.is_finite())
        .fold(0.0f32, f32::max);
    let scale = if largest > 0.0 { 1.0 / largest } else { 0.0 };
    let p: Vec<[f32; 3]> = on.iter().map(|v| [v[0], v[1], v[2]]).collect();
    let normals = vertex_normals(&p, &model.skin.triangles);
    let heated: Vec<[f32; 4]> = p
        .iter()
        .zip(&size)
        .map(|(v, d)| [v[0], v[1], v[2], d * scale])
        .collect();
    let mut renderer = Renderer::new(ctx, PANEL_WIDTH, PANEL_HEIGHT)?;
    let (lo, hi) = union_box(skins);
    renderer.frame_box(lo, hi, Camera::THREE_QUARTER);
    let image = renderer.render_skin(&SkinMesh::heat(&heated, &normals, &model.skin.triangles))?;
    Ok((image, largest))
}

/// The box around the three skins of a frame (their finite points).
fn union_box(skins: &FramePositions) -> (Vec3, Vec3) {
    let all = Method::ALL
        .iter()
        .flat_map(|&m| skins.of(m).iter().copied())
        .filter(|p| p.is_finite());
    all.fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(lo, hi), p| (lo.min(p), hi.max(p)),
    )
}

/// The three skins of one frame side by side (sinew | LBS | DQS), one camera for all three.
pub fn side_by_side(
    ctx: &GpuContext,
    skins: &FramePositions,
    triangles: &[[u32; 3]],
) -> Result<RgbaImage> {
    let mut renderer = Renderer::new(ctx, PANEL_WIDTH, PANEL_HEIGHT)?;
    let (lo, hi) = union_box(skins);
    renderer.frame_box(lo, hi, Camera::THREE_QUARTER);
    let mut panels = Vec::with_capacity(3);
    for method in Method::ALL {
        let p: Vec<[f32; 3]> = skins.of(method).iter().map(|v| v.to_array()).collect();
        let normals = vertex_normals(&p, triangles);
        let positions: Vec<[f32; 4]> = p.iter().map(|v| [v[0], v[1], v[2], 1.0]).collect();
        panels.push(renderer.render_skin(&SkinMesh::cpu(&positions, &normals, triangles))?);
    }
    Ok(contact_sheet(&panels, 3))
}
