//! Pictures of a run: per frame the shaded skin and the anatomy under a translucent skin
//! (`pictures/skin_NNNN.png`, `pictures/anatomy_NNNN.png`), contact sheets of both, and
//! animated GIFs (`animation.gif`, `anatomy.gif`). Rendered headlessly on the GPU device (the
//! engine's own, drawing its output buffers in place; with the CPU backend, any adapter).
//! Attachments (unskinned meshes carried by the joints) are drawn in both pictures, opaque, in
//! the skin's colour.
//!
//! The camera is framed once, on the whole job ([`clip_points`]): every frame's skin and
//! attachments fit, so a gallop's tail, hooves and head stay in the picture and the camera
//! holds still while the body moves through it.

use std::ops::Range;
use std::path::{Path, PathBuf};

use glam::{Affine3A, Vec3};
use image::RgbaImage;

use crate::animation::Animation;
use crate::error::Result;
use crate::gpu::GpuContext;
use crate::layout::SliceFrame;
use crate::model::Model;
use crate::output::attachments::{self as attached, Carried};
use crate::render::{
    contact_sheet, write_gif, write_png, AnatomyMeshes, Camera, Renderer, SkinMesh,
};
use crate::skin::bounding_box;

/// A run's picture maker: a 640 × 480 renderer with a fixed camera that writes each frame's
/// PNGs under `OUT/pictures` as it goes and keeps them for the sheets and GIFs of `finish`.
pub struct Pictures {
    renderer: Renderer,
    dir: PathBuf,
    skin: Vec<RgbaImage>,
    anatomy: Vec<RgbaImage>,
}

impl Pictures {
    /// A renderer framed once on `points` (those of [`clip_points`]: every frame of the job),
    /// so the camera holds still through the animation and nothing leaves the picture.
    pub fn new(ctx: &GpuContext, out: &Path, points: &[Vec3]) -> Result<Pictures> {
        let mut renderer = Renderer::new(ctx, 640, 480)?;
        renderer.frame_points(points, Camera::THREE_QUARTER);
        Ok(Pictures {
            renderer,
            dir: out.join("pictures"),
            skin: Vec::new(),
            anatomy: Vec::new(),
        })
    }

    /// Frame `frame`'s pictures: `attached` holds the attachments' meshes in this frame's pose
    /// (parts of kind `PartKind::Attachment`).
    pub fn add(
        &mut self,
        frame: usize,
        skin: &SkinMesh,
        anatomy: &AnatomyMeshes,
        attached: &AnatomyMeshes,
    ) -> Result<()> {
        let a = self.renderer.render_skin_with(skin, attached)?;
        let b = if attached.parts.is_empty() {
            self.renderer.render_anatomy(Some(skin), anatomy)?
        } else {
            let mut all = anatomy.clone();
            all.parts.extend(attached.parts.iter().cloned());
            self.renderer.render_anatomy(Some(skin), &all)?
        };
        std::fs::create_dir_all(&self.dir).map_err(|e| crate::Error::io(&self.dir, e))?;
        write_png(&self.dir.join(format!("skin_{frame:04}.png")), &a)?;
        write_png(&self.dir.join(format!("anatomy_{frame:04}.png")), &b)?;
        self.skin.push(a);
        self.anatomy.push(b);
        Ok(())
    }

    /// Contact sheets (at most 12 frames, evenly picked) and the GIFs of every frame.
    pub fn finish(self, out: &Path, fps: f32) -> Result<()> {
        if self.skin.is_empty() {
            return Ok(());
        }
        let pick = |v: &[RgbaImage]| -> Vec<RgbaImage> {
            let step = v.len().div_ceil(12).max(1);
            v.iter().step_by(step).cloned().collect()
        };
        write_png(
            &self.dir.join("contact_sheet.png"),
            &contact_sheet(&pick(&self.skin), 4),
        )?;
        write_png(
            &self.dir.join("anatomy_sheet.png"),
            &contact_sheet(&pick(&self.anatomy), 4),
        )?;
        write_gif(&out.join("animation.gif"), &self.skin, fps)?;
        write_gif(&out.join("anatomy.gif"), &self.anatomy, fps)?;
        Ok(())
    }
}

/// At most this many skin points per frame go into the framing (besides the extremes).
const POINTS_PER_FRAME: usize = 4096;

/// How far the framing points are pushed out from each frame's centre, as a fraction of the
/// rest skin's extent: the relaxed skin lies off its virtual anchors by the springs' smoothing
/// and the volume term's inflation, a small fraction of that (below 1 % on the dev clips).
const FRAMING_PAD: f32 = 0.02;

/// Points that hold every frame of the job, for the camera: per frame `k` of `frames`, the
/// skin's virtual anchors (slice frames and forward map on the CPU, as the engine computes
/// them; cheap against the relaxation) — the extreme one along each axis and at most
/// `POINTS_PER_FRAME` more, evenly picked — pushed out from the frame's centre by
/// `FRAMING_PAD` of the extent, and every vertex of the attachments in that frame's pose.
pub fn clip_points(
    model: &Model,
    animation: &Animation,
    frames: Range<usize>,
    carried: &[Carried],
) -> Vec<Vec3> {
    let segments = model.body.skeleton.len();
    let poses = frames.map(|k| animation.sample_frame(segments, k));
    clip_points_of(model, poses, carried)
}

/// [`clip_points`] of any sequence of poses (e.g. a glTF clip's, sampled by
/// `compare::pose_for`).
pub fn clip_points_of(
    model: &Model,
    poses: impl IntoIterator<Item = crate::body::Pose>,
    carried: &[Carried],
) -> Vec<Vec3> {
    let rest = &model.skin.positions;
    let extent = bounding_box(rest).map_or(0.0, |(lo, hi)| (hi - lo).max_element());
    let n = model.vertex_count();
    let stride = n.div_ceil(POINTS_PER_FRAME).max(1);
    let mut points = Vec::new();
    let mut slice_frames = vec![SliceFrame::default(); model.packed.slices.len()];
    let mut anchors = vec![[0.0f32; 4]; n];
    for pose in poses {
        let input = model.frame_input(&pose);
        crate::cpu::virtual_anchors(model, &input, &mut slice_frames, &mut anchors);
        let frame: Vec<Vec3> = anchors
            .iter()
            .map(crate::math::vec3::point)
            .filter(|p| p.is_finite())
            .collect();
        let Some((lo, hi)) = bounding_box(&frame) else {
            continue;
        };
        let centre = (lo + hi) * 0.5;
        let pad = |p: Vec3| p + (p - centre).normalize_or_zero() * (FRAMING_PAD * extent);
        for axis in 0..3 {
            for pick in [f32::min, f32::max] {
                let best = frame.iter().copied().reduce(|a, b| {
                    if pick(a[axis], b[axis]) == a[axis] {
                        a
                    } else {
                        b
                    }
                });
                points.extend(best.map(pad));
            }
        }
        points.extend(frame.iter().step_by(stride).copied().map(pad));
        let world: Vec<Affine3A> = input.segment_world.iter().map(|w| w.to_affine()).collect();
        for placed in attached::place_all(carried, &world) {
            points.extend(placed.positions.iter().map(|p| Vec3::from(*p)));
        }
    }
    if points.is_empty() {
        points = rest.clone();
    }
    points
}
