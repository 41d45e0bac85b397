//! Headless pictures of the skin and of the anatomy under it, drawn with wgpu into an
//! offscreen target and read back as `image::RgbaImage`.
//!
//! Two pictures, as in the figures of Schneider & Wilhelms:
//! - [`Renderer::render_skin`]: the skin alone, opaque, Lambert-lit ([`Shading`]).
//! - [`Renderer::render_anatomy`]: bones, stuffing and muscles opaque in their own colours
//!   ([`Palette`]), with the skin over them translucent. Translucency without sorting: the
//!   opaque parts are drawn first and write depth; the skin is drawn after them with the depth
//!   test on and depth writes off, front faces only, alpha-blended. Every visible layer of skin
//!   then tints what lies behind it, and since all layers have the same colour and opacity the
//!   order they land in barely matters.
//!
//! The skin can come straight from the GPU engine's output buffers (`vec4<f32>` positions and
//! normals, stride 16, `VERTEX` usage: bound as vertex buffers, no copy) or from CPU slices
//! (uploaded), so the CPU backend renders the same pictures. [`AnatomyMeshes`] builds the
//! anatomy's meshes for a pose; [`pictures`] writes PNGs, contact sheets and GIFs.
//!
//! A live view draws into a texture of its own instead (a window's surface texture:
//! [`Renderer::with_format`] for the surface's format, [`Renderer::draw_skin_into`] and
//! [`Renderer::draw_anatomy_into`], one viewport of it at a time), with nothing read back.
//!
//! lavapipe rasterizes on the CPU, so keep pictures modest ([`DEFAULT_WIDTH`] x
//! [`DEFAULT_HEIGHT`], 4x multisampling by default; [`Renderer::with_samples`] with 1 sample
//! when pixels are to be counted).
//!
//! This file holds the [`Renderer`] and its public calls; `draw` records a picture, `palette`
//! holds the colours, `skin_mesh` the skin it is given, `pipeline` the GPU objects.

pub mod anatomy;
pub mod camera;
mod draw;
mod palette;
pub mod pictures;
pub mod pipeline;
mod skin_mesh;

use glam::Vec3;
use image::RgbaImage;

use crate::error::{Error, Result};
use crate::gpu::GpuContext;

pub use anatomy::{uv_sphere, vertex_normals, AnatomyMeshes, Part, PartKind};
pub use camera::{Camera, Shading};
use draw::Dest;
pub use draw::Destination;
pub use palette::{
    heat_color, linear_to_srgb, srgb_to_linear, Palette, HEAT_COLD, HEAT_HOT, HEAT_WARM,
};
pub use pictures::{contact_sheet, encode_gif, encode_png, write_gif, write_png};

use pipeline::{ErrorScope, Pass, Pipelines, Reusable, Target};
pub use pipeline::{Readback, COLOR_FORMAT, READABLE_FORMATS};
pub use skin_mesh::{SkinMesh, SkinVertices};

/// A modest picture width in pixels, quick to draw on lavapipe, which rasterizes on the CPU.
pub const DEFAULT_WIDTH: u32 = 640;
/// The height in pixels going with [`DEFAULT_WIDTH`]: a 4:3 picture.
pub const DEFAULT_HEIGHT: u32 = 480;
/// Samples per pixel of [`Renderer::new`]: 4x multisampling for smooth silhouettes.
pub const DEFAULT_SAMPLES: u32 = 4;

/// Draws skins and anatomy into an offscreen picture of fixed size.
pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    target: Target,
    pipelines: Pipelines,
    skin_positions: Reusable,
    skin_normals: Reusable,
    skin_indices: Reusable,
    anatomy_positions: Reusable,
    anatomy_normals: Reusable,
    anatomy_indices: Reusable,
    /// Where the pictures are taken from; [`Renderer::frame_box`] fits one to a box.
    pub camera: Camera,
    /// The light (fixed to the camera) and ambient fraction every picture is lit with.
    pub shading: Shading,
    /// The colours of background, skin and tissues, and the skin's opacity over the anatomy.
    pub palette: Palette,
}

impl std::fmt::Debug for Renderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Renderer")
            .field("width", &self.target.width)
            .field("height", &self.target.height)
            .field("samples", &self.target.samples)
            .field("camera", &self.camera)
            .field("shading", &self.shading)
            .field("palette", &self.palette)
            .finish_non_exhaustive()
    }
}

impl Renderer {
    /// A renderer on `ctx`'s device drawing `width` x `height` pictures with
    /// [`DEFAULT_SAMPLES`] samples per pixel. The camera starts out framing the box [-1, 1]^3
    /// from [`Camera::THREE_QUARTER`].
    pub fn new(ctx: &GpuContext, width: u32, height: u32) -> Result<Renderer> {
        Renderer::with_samples(ctx, width, height, DEFAULT_SAMPLES)
    }

    /// As [`Renderer::new`], with `samples` per pixel: 1 (no antialiasing: every pixel is
    /// either covered or not, as measurements want) or 4 (smooth edges; the count every
    /// adapter supports for these formats).
    pub fn with_samples(
        ctx: &GpuContext,
        width: u32,
        height: u32,
        samples: u32,
    ) -> Result<Renderer> {
        Renderer::with_format(ctx, width, height, samples, COLOR_FORMAT)
    }

    /// As [`Renderer::with_samples`], drawing in `format`, one of [`READABLE_FORMATS`]: a
    /// window surface's (viewed as sRGB, so that colours come out as in the pictures).
    pub fn with_format(
        ctx: &GpuContext,
        width: u32,
        height: u32,
        samples: u32,
        format: wgpu::TextureFormat,
    ) -> Result<Renderer> {
        if !READABLE_FORMATS.contains(&format) {
            return Err(Error::input(
                "render: format",
                format!("{format:?}; use one of {READABLE_FORMATS:?}"),
            ));
        }
        if samples != 1 && samples != 4 {
            return Err(Error::input(
                "render: samples",
                format!("{samples} samples per pixel; use 1 or 4"),
            ));
        }
        check_size(ctx, width, height)?;
        let device = ctx.device.clone();
        let scope = ErrorScope::push(&device);
        let target = Target::new(&device, width, height, samples, format);
        let pipelines = Pipelines::new(&device, samples, format);
        scope.pop("creating the render target and pipelines")?;
        use wgpu::BufferUsages as U;
        Ok(Renderer {
            queue: ctx.queue.clone(),
            target,
            pipelines,
            skin_positions: Reusable::new("skin positions", U::VERTEX),
            skin_normals: Reusable::new("skin normals", U::VERTEX),
            skin_indices: Reusable::new("skin indices", U::INDEX),
            anatomy_positions: Reusable::new("anatomy positions", U::VERTEX),
            anatomy_normals: Reusable::new("anatomy normals", U::VERTEX),
            anatomy_indices: Reusable::new("anatomy indices", U::INDEX),
            camera: Camera::framing(
                Vec3::splat(-1.0),
                Vec3::splat(1.0),
                Camera::THREE_QUARTER,
                width as f32 / height as f32,
            ),
            shading: Shading::default(),
            palette: Palette::default(),
            device,
        })
    }

    /// Replaces the render target by one of `width` x `height` (a resized window); the
    /// camera is kept.
    pub fn resize(&mut self, width: u32, height: u32) -> Result<()> {
        if (width, height) == (self.target.width, self.target.height) {
            return Ok(());
        }
        pipeline::check_size_limit(self.device.limits().max_texture_dimension_2d, width, height)?;
        let scope = ErrorScope::push(&self.device);
        let target = Target::new(
            &self.device,
            width,
            height,
            self.target.samples,
            self.target.format,
        );
        scope.pop("resizing the render target")?;
        self.target = target;
        Ok(())
    }

    /// The colour format drawn in.
    pub fn format(&self) -> wgpu::TextureFormat {
        self.target.format
    }

    /// Picture width in pixels (the target's; [`Renderer::resize`] changes it).
    pub fn width(&self) -> u32 {
        self.target.width
    }

    /// Picture height in pixels (the target's; [`Renderer::resize`] changes it).
    pub fn height(&self) -> u32 {
        self.target.height
    }

    /// Width over height of the whole picture: the aspect the camera is framed and drawn with.
    pub fn aspect(&self) -> f32 {
        self.target.width as f32 / self.target.height as f32
    }

    /// Points the camera at the box `[lo, hi]` from `view_dir` (see [`Camera::framing`]).
    pub fn frame_box(&mut self, lo: Vec3, hi: Vec3, view_dir: Vec3) {
        self.camera = Camera::framing(lo, hi, view_dir, self.aspect());
    }

    /// Points the camera at `points` from `view_dir` (see [`Camera::framing_points`]). For an
    /// animation, frame once (e.g. on the rest skin) so the camera stays put from frame to frame.
    pub fn frame_points(&mut self, points: &[Vec3], view_dir: Vec3) {
        self.camera = Camera::framing_points(points, view_dir, self.aspect());
    }

    /// Samples per pixel, 1 (no antialiasing) or 4, fixed at creation.
    pub fn samples(&self) -> u32 {
        self.target.samples
    }

    /// The skin alone, opaque.
    pub fn render_skin(&mut self, skin: &SkinMesh) -> Result<RgbaImage> {
        self.render(Some((skin, Pass::Opaque)), None)
    }

    /// The skin, opaque, with `attached` (meshes carried by the joints, e.g. antlers: parts of
    /// kind [`PartKind::Attachment`]) drawn opaque beside it.
    pub fn render_skin_with(
        &mut self,
        skin: &SkinMesh,
        attached: &AnatomyMeshes,
    ) -> Result<RgbaImage> {
        self.render(Some((skin, Pass::Opaque)), Some(attached))
    }

    /// The anatomy, opaque, under the skin drawn translucent ([`Palette::skin_alpha`]); without
    /// a skin, the anatomy alone.
    pub fn render_anatomy(
        &mut self,
        skin: Option<&SkinMesh>,
        anatomy: &AnatomyMeshes,
    ) -> Result<RgbaImage> {
        self.render(skin.map(|s| (s, Pass::Translucent)), Some(anatomy))
    }

    /// As [`Renderer::render_skin_with`] (`attached` may be empty), drawn into `dest` and
    /// submitted; nothing is read back.
    pub fn draw_skin_into(
        &mut self,
        dest: Destination,
        skin: &SkinMesh,
        attached: &AnatomyMeshes,
    ) -> Result<()> {
        self.draw(
            Dest::Caller(dest),
            Some((skin, Pass::Opaque)),
            Some(attached),
        )
    }

    /// As [`Renderer::render_anatomy`], drawn into `dest` and submitted; nothing is read back.
    pub fn draw_anatomy_into(
        &mut self,
        dest: Destination,
        skin: Option<&SkinMesh>,
        anatomy: &AnatomyMeshes,
    ) -> Result<()> {
        self.draw(
            Dest::Caller(dest),
            skin.map(|s| (s, Pass::Translucent)),
            Some(anatomy),
        )
    }

    fn render(
        &mut self,
        skin: Option<(&SkinMesh, Pass)>,
        anatomy: Option<&AnatomyMeshes>,
    ) -> Result<RgbaImage> {
        self.draw(Dest::Own, skin, anatomy)?;
        self.target.read(&self.device)
    }

    fn draw(
        &mut self,
        dest: Dest,
        skin: Option<(&SkinMesh, Pass)>,
        anatomy: Option<&AnatomyMeshes>,
    ) -> Result<()> {
        let scope = ErrorScope::push(&self.device);
        let drawn = self.upload_and_draw(dest, skin, anatomy);
        // Pop the scope whether or not recording failed, so that scopes stay balanced.
        let popped = scope.pop("drawing a picture");
        drawn?;
        popped
    }
}

/// A picture size the device can hold: at least 1 pixel, at most `max_texture_dimension_2d`.
fn check_size(ctx: &GpuContext, width: u32, height: u32) -> Result<()> {
    pipeline::check_size_limit(ctx.device.limits().max_texture_dimension_2d, width, height)
}
