//! The frame loop shared by `sinew demo` and `sinew deform`: pose each frame, deform it on the
//! chosen backend, measure it, and write the outputs of SPEC §7 into the output directory:
//! `frames/NNNN.obj`, `animation.glb`, `report.json` (and pictures, when asked). Attachments
//! (unskinned meshes under the joints) move rigidly with their segments and are written with
//! the skin in every output ([`crate::output::attachments`]).

use std::ops::Range;
use std::path::{Path, PathBuf};

use glam::{Affine3A, Vec3};
use serde::Serialize;

use crate::anchor::AnchorReport;
use crate::animation::Animation;
use crate::error::{Error, Result};
use crate::frame::PassMs;
use crate::import::Attachment;
use crate::io::obj::ObjMesh;
use crate::io::write_atomic;
use crate::math::vec3::point;
use crate::model::Model;
use crate::output::attachments::{self as attached, Carried, Placed};
use crate::output::gltf_anim::{animated_meshes_glb, AnimatedMesh, BaseMesh, MorphFrame, Part};
use crate::output::surface::OutputSurface;
use crate::stats::{frame_stats, volume, FrameStats};

use super::OutputFormat;
use crate::backend::{BackendChoice, Deformer};

/// One frame's positions and normals, kept for the glTF writer.
type FramePositionsNormals = (Vec<[f32; 3]>, Vec<[f32; 3]>);
/// What to run and where to put it.
pub struct Job<'a> {
    /// The anchored model to deform (welded skin, body, skin parameters).
    pub model: &'a Model,
    /// Frame `k` is its pose at `k / fps` seconds; its fps is also the GIFs' and the glTF's.
    pub animation: &'a Animation,
    /// The input skin as written in its file (vertex order, faces, texture coordinates).
    pub mesh: &'a ObjMesh,
    /// The anchoring of `model`, summarised into the report's `anchoring`.
    pub anchoring: &'a AnchorReport,
    /// Frame indices to deform, half-open (`--frames A..B`; all frames without it).
    pub frames: Range<usize>,
    /// Output directory (`--out`): `frames/`, `animation.glb`, `report.json`, `pictures/`.
    pub out: PathBuf,
    /// `--format`: OBJ per frame (`frames/NNNN.obj`) or one morph-target `animation.glb`.
    pub format: OutputFormat,
    /// Also write `frames/NNNN.obj` when the format is glTF (the demo writes both).
    pub also_obj: bool,
    /// `--render`: also write pictures, contact sheets and GIFs (skipped if no adapter draws).
    pub render: bool,
    /// Where to write the JSON report (`--report`); `None`: `out/report.json`.
    pub report: Option<PathBuf>,
    /// `--backend`: auto, gpu or cpu.
    pub backend: BackendChoice,
    /// Overwrite existing outputs; without it an existing output is an error before any work.
    pub force: bool,
    /// Lines for the report's `warnings` (the caller has printed them).
    pub warnings: &'a [String],
    /// Unskinned meshes carried by the segments named after their joints (a glTF rig's).
    pub attachments: &'a [Attachment],
    /// Poses deformed per submit (`--batch`; 1: one frame at a time, with pass times).
    pub batch: usize,
    /// A glTF skin's layout and look for the glTF output (`None`: laid out from `mesh`).
    pub gltf_surface: Option<&'a OutputSurface>,
}

/// One line of the report's `frames` (SPEC §7).
#[derive(Clone, Debug, Serialize)]
pub struct FrameReport {
    /// Frame index `k` in the animation (also the `NNNN` of `frames/NNNN.obj`).
    pub frame: usize,
    /// The pose's time, `k / fps`, in seconds.
    pub time: f32,
    /// Relax iterations run (at most the skin params' `iterations`; fewer once converged).
    pub iterations: u32,
    /// Largest relax step `|x^k - x^(k-1)|` at the last convergence check, in skin units.
    pub residual: f32,
    /// Volume, volume change, edge strain and anchor distance; flattened into this JSON object.
    #[serde(flatten)]
    pub stats: FrameStats,
    /// Joint angles clamped to their limits in this frame's pose.
    pub clamped_angles: usize,
    /// GPU milliseconds per pass; `None` (JSON null) on the CPU, with `--batch` > 1, or without
    /// timestamp queries.
    pub pass_ms: Option<PassMs>,
}

/// The `report.json` of `sinew deform` / `sinew demo` (SPEC §7).
#[derive(Clone, Debug, Serialize)]
pub struct RunReport {
    /// The backend that deformed: `"gpu"` or `"cpu"` (what `--backend auto` resolved to).
    pub backend: String,
    /// The GPU adapter's summary, or `CPU reference (N threads)`.
    pub adapter: String,
    /// Welded skin vertices (the spring network) and the input file's vertices.
    pub vertices: usize,
    /// Vertices of the input skin file before welding (those written per OBJ frame).
    pub source_vertices: usize,
    /// Attachments (unskinned meshes under the joints) written with the skin.
    pub attachments: usize,
    /// Enclosed volume of the rest skin, skin units³ (the base of each frame's `volume_change`).
    pub rest_volume: f64,
    /// Anchoring failures, re-anchorings, far and blended vertices, largest anchor distance.
    pub anchoring: AnchorSummary,
    /// What the loaders noticed and handled (the skin's holes or dropped triangles, a glTF's
    /// ignored parts), one line each; also printed on stderr.
    pub warnings: Vec<String>,
    /// One entry per deformed frame, in frame order.
    pub frames: Vec<FrameReport>,
}

/// The anchoring figures a deform report carries (the full table is `sinew anchor`'s).
#[derive(Clone, Debug, Serialize)]
pub struct AnchorSummary {
    /// Vertices whose muscle (tri-affine) solve failed and got a fallback anchor.
    pub failures: usize,
    /// Vertices moved off an ill-conditioned muscle anchor onto a rigid component.
    pub reanchored: usize,
    /// Vertices farther than a tenth of the skin's extent from every component.
    pub far_vertices: usize,
    /// Largest vertex-to-nearest-component distance over all components, in skin units.
    pub max_distance: f32,
    /// Vertices blended across a seam toward a second component (`blend_band`).
    pub blended: usize,
}

impl AnchorSummary {
    /// The counts of `r` and the largest of its components' `max_distance`.
    pub fn new(r: &AnchorReport) -> AnchorSummary {
        AnchorSummary {
            failures: r.failures.len(),
            reanchored: r.reanchored.len(),
            far_vertices: r.far.count,
            blended: r.blended,
            max_distance: r
                .components
                .iter()
                .map(|c| c.max_distance)
                .fold(0.0, f32::max),
        }
    }
}

/// Parses `A..B` (half-open) against the animation's frame count.
pub fn parse_frames(text: Option<&str>, frame_count: usize) -> Result<Range<usize>> {
    let Some(text) = text else {
        return Ok(0..frame_count);
    };
    let bad = || {
        Error::input(
            "--frames",
            format!("`{text}` is not a range A..B of frame numbers (B > A, both >= 0)"),
        )
    };
    let (a, b) = text.split_once("..").ok_or_else(bad)?;
    let a: usize = a.trim().parse().map_err(|_| bad())?;
    let b: usize = b.trim().parse().map_err(|_| bad())?;
    if b <= a {
        return Err(bad());
    }
    Ok(a..b)
}

/// Runs the job; returns the report it also wrote.
pub fn run(job: &Job) -> Result<RunReport> {
    let (report_path, frames_dir) = output_paths(job)?;

    let model = job.model;
    let mut deformer = Deformer::new(model, job.backend)?;
    eprintln!(
        "sinew: {} vertices on {}",
        model.vertex_count(),
        deformer.adapter()
    );
    let rest_volume = volume(model, &model.rest_positions);
    let source_to_vertex = &model.skin.source_to_vertex;
    let (carried, carry_warnings) = attached::carriers(job.attachments, &model.body.skeleton);
    for w in &carry_warnings {
        eprintln!("sinew: warning: {w}");
    }

    let mut pictures = open_pictures(job, &deformer, &carried)?;
    let cx = FrameContext {
        job,
        carried: &carried,
        rest_volume,
        frames_dir: &frames_dir,
    };
    let kept = deform_frames(&cx, &mut deformer, pictures.as_mut())?;

    if let Some(pictures) = pictures {
        pictures.finish(&job.out, job.animation.fps)?;
    }
    if job.format == OutputFormat::Gltf {
        write_glb(
            &job.out.join("animation.glb"),
            model,
            job.mesh,
            job.gltf_surface,
            &kept.frames,
            (&carried, &kept.attached),
            job.animation.fps,
            job.force,
        )?;
    }

    let report = RunReport {
        backend: deformer.backend_name().to_string(),
        adapter: deformer.adapter(),
        vertices: model.vertex_count(),
        source_vertices: source_to_vertex.len(),
        attachments: carried.len(),
        rest_volume,
        anchoring: AnchorSummary::new(job.anchoring),
        warnings: [job.warnings, &carry_warnings].concat(),
        frames: kept.reports,
    };
    let text = serde_json::to_string_pretty(&report)
        .map_err(|e| Error::Runtime(format!("report: {e}")))?;
    write_atomic(&report_path, text.as_bytes(), job.force)?;
    Ok(report)
}

/// The report's path and the frames folder, after refusing outputs that already exist.
fn output_paths(job: &Job) -> Result<(PathBuf, PathBuf)> {
    let report_path = job
        .report
        .clone()
        .unwrap_or_else(|| job.out.join("report.json"));
    let frames_dir = job.out.join("frames");
    // Refuse before doing any work rather than half-way through.
    let first = frames_dir.join(format!("{:04}.obj", job.frames.start));
    for p in [&report_path, &first, &job.out.join("animation.glb")] {
        crate::io::refuse_existing(p, job.force)?;
    }
    Ok((report_path, frames_dir))
}

/// The picture writer, when the job asks for pictures and an adapter can draw them.
fn open_pictures(
    job: &Job,
    deformer: &Deformer,
    carried: &[Carried],
) -> Result<Option<super::pictures::Pictures>> {
    if !job.render {
        return Ok(None);
    }
    // Pictures on the engine's device (its output buffers drawn in place), or on any adapter
    // for the CPU backend; without one, say so and go on without pictures.
    let ctx = match deformer.gpu() {
        Some((ctx, _)) => Some(ctx.clone()),
        None => match crate::gpu::GpuContext::new() {
            Ok(c) => Some(c),
            Err(e) => {
                eprintln!("sinew: no adapter to render pictures with ({e}); writing no pictures");
                None
            }
        },
    };
    match ctx {
        Some(ctx) => Ok(Some(super::pictures::Pictures::new(
            &ctx,
            &job.out,
            &super::pictures::clip_points(job.model, job.animation, job.frames.clone(), carried),
        )?)),
        None => Ok(None),
    }
}

/// What every frame's stages read: the job, its attachments, the rest volume, the frames folder.
struct FrameContext<'a> {
    job: &'a Job<'a>,
    carried: &'a [Carried<'a>],
    rest_volume: f64,
    frames_dir: &'a Path,
}

/// What the frame loop keeps: the report's lines and, for the glTF writer, each frame's skin
/// (in the input file's vertex order) and attachments.
#[derive(Default)]
struct Kept {
    reports: Vec<FrameReport>,
    frames: Vec<FramePositionsNormals>,
    attached: Vec<Vec<Placed>>,
}

/// Deforms the job's frames, `--batch` poses per submit, and finishes each one in turn.
fn deform_frames(
    cx: &FrameContext,
    deformer: &mut Deformer,
    mut pictures: Option<&mut super::pictures::Pictures>,
) -> Result<Kept> {
    let job = cx.job;
    let model = job.model;
    let segments = model.body.skeleton.len();
    let bar = progress_bar(job.frames.len() as u64);
    let mut kept = Kept::default();
    let frame_list: Vec<usize> = job.frames.clone().collect();
    for chunk in frame_list.chunks(job.batch.max(1)) {
        let inputs: Vec<_> = chunk
            .iter()
            .map(|&k| model.frame_input(&job.animation.sample_frame(segments, k)))
            .collect();
        // One pose: `frame` (with its pass times, the skin drawn from the engine's buffers);
        // more: all of them in one submit.
        let batched = inputs.len() > 1;
        let deformed = if batched {
            deformer.frames(&inputs)?
        } else {
            vec![deformer.frame(&inputs[0])?]
        };
        let skin_engine = deformer
            .gpu()
            .filter(|_| !batched)
            .map(|(_, engine)| engine);
        for ((&k, input), d) in chunk.iter().zip(inputs).zip(deformed) {
            finish_frame(
                cx,
                pictures.as_deref_mut(),
                skin_engine,
                k,
                input,
                d,
                &mut kept,
            )?;
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    Ok(kept)
}

/// Measures frame `k`, draws it, writes its OBJ, and keeps what the glTF and report need.
fn finish_frame(
    cx: &FrameContext,
    pictures: Option<&mut super::pictures::Pictures>,
    skin_engine: Option<&crate::gpu::Engine>,
    k: usize,
    input: crate::model::FrameInput,
    d: crate::frame::Frame,
    kept: &mut Kept,
) -> Result<()> {
    let job = cx.job;
    let model = job.model;
    let stats = frame_stats(model, cx.rest_volume, &d.positions, &d.anchors);
    let world: Vec<Affine3A> = input.segment_world.iter().map(|w| w.to_affine()).collect();
    let placed = attached::place_all(cx.carried, &world);
    if let Some(pictures) = pictures {
        draw_frame(cx, pictures, skin_engine, k, &input, &d, &placed)?;
    }

    // Back to the input file's vertex order: welded duplicates share a position.
    let source_to_vertex = &model.skin.source_to_vertex;
    let positions: Vec<Vec3> = source_to_vertex
        .iter()
        .map(|&v| point(&d.positions[v as usize]))
        .collect();
    let normals: Vec<Vec3> = source_to_vertex
        .iter()
        .map(|&v| point(&d.normals[v as usize]))
        .collect();
    if job.format == OutputFormat::Obj || job.also_obj {
        let frames_dir = cx.frames_dir;
        let path = frames_dir.join(format!("{k:04}.obj"));
        crate::io::refuse_existing(&path, job.force)?;
        std::fs::create_dir_all(frames_dir).map_err(|e| Error::io(frames_dir, e))?;
        attached::write_obj_frame(&path, &positions, &normals, job.mesh, cx.carried, &placed)?;
    }
    if job.format == OutputFormat::Gltf || job.render {
        kept.frames.push((
            positions.iter().map(|p| p.to_array()).collect(),
            normals.iter().map(|p| p.to_array()).collect(),
        ));
        kept.attached.push(placed);
    }
    kept.reports.push(FrameReport {
        frame: k,
        time: job.animation.frame_time(k),
        iterations: d.relax.iterations,
        residual: d.relax.residual,
        stats,
        clamped_angles: input.clamps.len(),
        pass_ms: d.pass_ms,
    });
    Ok(())
}

/// Adds frame `k`'s pictures: the skin (from the engine's buffers when `skin_engine` is given),
/// the anatomy of its pose and the attachments as placed.
fn draw_frame(
    cx: &FrameContext,
    pictures: &mut super::pictures::Pictures,
    skin_engine: Option<&crate::gpu::Engine>,
    k: usize,
    input: &crate::model::FrameInput,
    d: &crate::frame::Frame,
    placed: &[Placed],
) -> Result<()> {
    let model = cx.job.model;
    let mut frames = vec![crate::layout::SliceFrame::default(); model.packed.slices.len()];
    crate::cpu::slice_frames(
        &input.segment_world,
        &model.packed.muscles,
        &model.packed.slices,
        &mut frames,
    );
    let anatomy = crate::render::AnatomyMeshes::from_frame(model, input, &frames)?;
    let skin = match skin_engine {
        Some(engine) => crate::render::SkinMesh::engine(engine, &model.skin.triangles),
        None => crate::render::SkinMesh::cpu(&d.positions, &d.normals, &model.skin.triangles),
    };
    pictures.add(k, &skin, &anatomy, &attached::meshes(cx.carried, placed))
}

/// The morph-target animation of the kept frames, over the input skin's rest shape laid out
/// as `surface` says (a glTF skin's own primitives, seams, materials and colours; else the
/// OBJ mesh's positions and UV seams), and of the attachments' kept frames (per frame, one
/// `Placed` per carried attachment) over theirs.
#[expect(
    clippy::too_many_arguments,
    reason = "the skin, its look, the frames and the attachments: each a different input"
)]
fn write_glb(
    path: &Path,
    model: &Model,
    mesh: &ObjMesh,
    surface: Option<&OutputSurface>,
    frames: &[FramePositionsNormals],
    (carried, attached_frames): (&[Carried], &[Vec<Placed>]),
    fps: f32,
    force: bool,
) -> Result<()> {
    let obj_surface;
    let surface = match surface {
        Some(s) => s,
        None => {
            obj_surface = OutputSurface::of_obj(mesh);
            &obj_surface
        }
    };
    let rest_positions: Vec<[f32; 3]> = mesh.positions.iter().map(|p| p.to_array()).collect();
    let rest = crate::cpu::frame(
        model,
        &model.frame_input(&crate::body::Pose::rest(model.body.skeleton.len())),
        Some(0),
    )?;
    let rest_normals: Vec<[f32; 3]> = model
        .skin
        .source_to_vertex
        .iter()
        .map(|&v| point(&rest.normals[v as usize]).to_array())
        .collect();
    let base_positions = surface.expand(&rest_positions);
    let base_normals = surface.expand(&rest_normals);
    let expanded: Vec<FramePositionsNormals> = frames
        .iter()
        .map(|(p, n)| (surface.expand(p), surface.expand(n)))
        .collect();
    let morph: Vec<MorphFrame> = expanded
        .iter()
        .map(|(p, n)| MorphFrame {
            positions: p,
            normals: n,
        })
        .collect();
    let parts: Vec<Part> = surface
        .parts
        .iter()
        .map(|p| Part {
            indices: &p.indices,
            material: p.material,
        })
        .collect();
    let mut meshes = vec![AnimatedMesh {
        name: "skin",
        base: BaseMesh {
            positions: &base_positions,
            normals: &base_normals,
            indices: &[],
            texcoords: surface.texcoords.as_deref(),
            colors: surface.colors.as_deref(),
            parts: &parts,
        },
        frames: morph,
    }];
    let bases: Vec<(Placed, Vec<u32>)> = carried
        .iter()
        .map(|c| {
            let a = c.attachment;
            let base = attached::placed(a.positions.clone(), &a.triangles);
            (base, a.triangles.iter().flatten().copied().collect())
        })
        .collect();
    for (i, (c, (base, indices))) in carried.iter().zip(&bases).enumerate() {
        meshes.push(AnimatedMesh {
            name: &c.attachment.name,
            base: BaseMesh::plain(&base.positions, &base.normals, indices),
            frames: attached_frames
                .iter()
                .map(|f| MorphFrame {
                    positions: &f[i].positions,
                    normals: &f[i].normals,
                })
                .collect(),
        });
    }
    let look = Some(&surface.look).filter(|l| !l.materials.is_empty());
    write_atomic(path, &animated_meshes_glb(&meshes, fps, look), force)
}

/// A progress bar on a terminal; hidden in pipes and files.
pub fn progress_bar(len: u64) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(len);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{msg:>8} [{bar:40}] {pos}/{len} frames, {elapsed} ({eta} left)",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message("deform");
    bar
}
