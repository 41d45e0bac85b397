//! Pictures of a run: per frame the shaded skin and the anatomy under a translucent skin
//! (`pictures/skin_NNNN.png`, `pictures/anatomy_NNNN.png`), contact sheets of both, and
//! animated GIFs (`animation.gif`, `anatomy.gif`). Rendered headlessly on the GPU device (the
//! engine's own, drawing its output buffers in place; with the CPU backend, any adapter).
//! Attachments (unskinned meshes carried by the joints) are drawn in both pictures, opaque, in
//! the skin's colour.

use std::path::{Path, PathBuf};

use glam::Vec3;
use image::RgbaImage;

use crate::error::Result;
use crate::gpu::GpuContext;
use crate::render::{
    contact_sheet, write_gif, write_png, AnatomyMeshes, Camera, Renderer, SkinMesh,
};

pub struct Pictures {
    renderer: Renderer,
    dir: PathBuf,
    skin: Vec<RgbaImage>,
    anatomy: Vec<RgbaImage>,
}

impl Pictures {
    /// A renderer framed once on the rest skin and the attachments' rest positions
    /// (`attached`), so the camera holds still through the animation.
    pub fn new(
        ctx: &GpuContext,
        out: &Path,
        rest: &[[f32; 4]],
        attached: &[Vec3],
    ) -> Result<Pictures> {
        let mut renderer = Renderer::new(ctx, 640, 480)?;
        let mut points: Vec<Vec3> = rest.iter().map(|p| Vec3::new(p[0], p[1], p[2])).collect();
        points.extend_from_slice(attached);
        renderer.frame_points(&points, Camera::THREE_QUARTER);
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
