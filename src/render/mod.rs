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

pub mod anatomy;
pub mod camera;
pub mod pictures;
pub mod pipeline;

use glam::Vec3;
use image::RgbaImage;

use crate::error::{Error, Result};
use crate::gpu::GpuContext;

pub use anatomy::{uv_sphere, vertex_normals, AnatomyMeshes, Part, PartKind};
pub use camera::{Camera, Shading};
pub use pictures::{contact_sheet, encode_gif, encode_png, write_gif, write_png};

use pipeline::{DrawUniform, ErrorScope, Pass, Pipelines, Reusable, Target, SLOT_STRIDE};
pub use pipeline::{Readback, COLOR_FORMAT, READABLE_FORMATS};

pub const DEFAULT_WIDTH: u32 = 640;
pub const DEFAULT_HEIGHT: u32 = 480;
/// Samples per pixel of [`Renderer::new`]: 4x multisampling for smooth silhouettes.
pub const DEFAULT_SAMPLES: u32 = 4;

/// Colours of the pictures, as sRGB bytes (what a colour picker shows).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Palette {
    pub background: [u8; 3],
    pub skin: [u8; 3],
    pub bone: [u8; 3],
    pub stuffing: [u8; 3],
    pub muscle: [u8; 3],
    /// Opacity of the skin over the anatomy, in [0, 1].
    pub skin_alpha: f32,
}

impl Default for Palette {
    /// Light grey ground; a pale warm skin (hue ~25°, little saturation, so that it tints what it
    /// covers only a little); ivory bone (hue ~48°, pale);
    /// yellow-orange stuffing (hue ~37°, saturated); muscle red (hue 0°). The hues are kept
    /// apart so that each tissue stays recognizable under the translucent skin.
    fn default() -> Palette {
        Palette {
            background: [236, 236, 236],
            skin: [222, 200, 184],
            bone: [240, 232, 200],
            stuffing: [236, 168, 52],
            muscle: [196, 42, 42],
            skin_alpha: 0.3,
        }
    }
}

impl Palette {
    pub fn of(&self, kind: PartKind) -> [u8; 3] {
        match kind {
            PartKind::Bone => self.bone,
            PartKind::Stuffing => self.stuffing,
            PartKind::Muscle => self.muscle,
            PartKind::Attachment => self.skin,
        }
    }
}

/// sRGB byte -> linear intensity in [0, 1] (the IEC 61966-2-1 curve).
pub fn srgb_to_linear(c: u8) -> f32 {
    let c = c as f32 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// The heat ramp of [`SkinMesh::heat`] pictures, in linear colour: blue at 0, yellow at 0.5,
/// red at 1, linear between (clamped). WGSL twin: `heat_color` in `shaders/render/shaded.wgsl`.
pub fn heat_color(h: f32) -> [f32; 3] {
    const COLD: [f32; 3] = [0.05, 0.15, 0.60];
    const WARM: [f32; 3] = [0.90, 0.75, 0.10];
    const HOT: [f32; 3] = [0.80, 0.03, 0.02];
    let t = h.clamp(0.0, 1.0);
    let mix = |a: [f32; 3], b: [f32; 3], s: f32| std::array::from_fn(|k| a[k] + (b[k] - a[k]) * s);
    if t < 0.5 {
        mix(COLD, WARM, 2.0 * t)
    } else {
        mix(WARM, HOT, 2.0 * t - 1.0)
    }
}

/// Linear intensity -> sRGB byte (clamped to [0, 1] first), as the sRGB target encodes it.
pub fn linear_to_srgb(c: f32) -> u8 {
    let c = c.clamp(0.0, 1.0);
    let s = if c <= 0.0031308 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0).round() as u8
}

/// Where a skin's vertices are.
#[derive(Clone, Copy, Debug)]
pub enum SkinVertices<'a> {
    /// On the renderer's device, `vec4<f32>` per vertex, with `VERTEX` usage (the engine's
    /// `positions_buffer()` and `normals_buffer()`). Drawn in place.
    Gpu {
        positions: &'a wgpu::Buffer,
        normals: &'a wgpu::Buffer,
    },
    /// On the host, `[x, y, z, w]` per vertex (w ignored). Uploaded for each picture.
    Cpu {
        positions: &'a [[f32; 4]],
        normals: &'a [[f32; 4]],
    },
}

/// A skin to draw: its vertices and its triangles (welded vertex order, `model.skin.triangles`),
/// wound counter-clockwise seen from outside.
#[derive(Clone, Copy, Debug)]
pub struct SkinMesh<'a> {
    pub vertices: SkinVertices<'a>,
    pub triangles: &'a [[u32; 3]],
    /// Colour each vertex by its position's w, a value in [0, 1] ([`heat_color`]: blue, yellow,
    /// red), instead of the palette's skin colour. Meant for host positions
    /// ([`SkinMesh::heat`]); the engine's buffers hold w = 1.
    pub heat: bool,
}

impl<'a> SkinMesh<'a> {
    pub fn gpu(
        positions: &'a wgpu::Buffer,
        normals: &'a wgpu::Buffer,
        triangles: &'a [[u32; 3]],
    ) -> SkinMesh<'a> {
        SkinMesh {
            vertices: SkinVertices::Gpu { positions, normals },
            triangles,
            heat: false,
        }
    }

    /// The GPU engine's output of its last frame, drawn in place.
    pub fn engine(engine: &'a crate::gpu::Engine, triangles: &'a [[u32; 3]]) -> SkinMesh<'a> {
        SkinMesh::gpu(
            engine.positions_buffer(),
            engine.normals_buffer(),
            triangles,
        )
    }

    pub fn cpu(
        positions: &'a [[f32; 4]],
        normals: &'a [[f32; 4]],
        triangles: &'a [[u32; 3]],
    ) -> SkinMesh<'a> {
        SkinMesh {
            vertices: SkinVertices::Cpu { positions, normals },
            triangles,
            heat: false,
        }
    }

    /// Host positions drawn in heat colours: each position's w in [0, 1] picks its colour
    /// ([`heat_color`]), e.g. the size of a correction divided by the largest.
    pub fn heat(
        positions: &'a [[f32; 4]],
        normals: &'a [[f32; 4]],
        triangles: &'a [[u32; 3]],
    ) -> SkinMesh<'a> {
        SkinMesh {
            heat: true,
            ..SkinMesh::cpu(positions, normals, triangles)
        }
    }

    /// Vertices available to index: the shorter of the two streams.
    fn vertex_count(&self) -> Result<u64> {
        match self.vertices {
            SkinVertices::Cpu { positions, normals } => {
                if positions.len() != normals.len() {
                    return Err(Error::input(
                        "render: skin",
                        format!(
                            "{} positions but {} normals",
                            positions.len(),
                            normals.len()
                        ),
                    ));
                }
                Ok(positions.len() as u64)
            }
            SkinVertices::Gpu { positions, normals } => {
                for (name, b) in [("positions", positions), ("normals", normals)] {
                    if !b.usage().contains(wgpu::BufferUsages::VERTEX) {
                        return Err(Error::input(
                            format!("render: skin {name} buffer"),
                            "lacks VERTEX usage; create it with BufferUsages::VERTEX",
                        ));
                    }
                }
                Ok(positions.size().min(normals.size()) / 16)
            }
        }
    }
}

/// Index ranges of one picture's draws in their index buffers, with their uniform slots.
struct DrawList {
    opaque: Vec<(Geometry, std::ops::Range<u32>, u32)>,
    translucent: Option<(std::ops::Range<u32>, u32)>,
}

/// Where a drawing goes: a texture of the caller's ([`Renderer::draw_skin_into`]), or a
/// rectangle of it, in pixels, top-left origin.
#[derive(Clone, Copy, Debug)]
pub struct Destination<'a> {
    /// The size of the renderer ([`Renderer::resize`]), in its format or one whose view
    /// format it is (a non-sRGB surface viewed as sRGB), with `RENDER_ATTACHMENT` usage.
    pub texture: &'a wgpu::Texture,
    /// `[x, y, width, height]`; `None` = the whole texture. The camera takes its aspect ratio.
    pub viewport: Option<[u32; 4]>,
    /// Clear the whole texture to the background first; `false` keeps what earlier drawings
    /// left (panels side by side: clear with the first only).
    pub clear: bool,
}

/// What a pass draws into: the renderer's own target, or a caller's texture.
enum Dest<'a> {
    Own,
    Caller(Destination<'a>),
}

#[derive(Clone, Copy, PartialEq)]
enum Geometry {
    Skin,
    Anatomy,
}

/// Uniform slots: the skin opaque, the skin translucent, then one per anatomy part kind
/// (attachments are drawn with the opaque skin's).
const SLOT_SKIN: u32 = 0;
const SLOT_SKIN_TRANSLUCENT: u32 = 1;
const PART_KINDS: [PartKind; 4] = [
    PartKind::Bone,
    PartKind::Stuffing,
    PartKind::Muscle,
    PartKind::Attachment,
];

fn kind_index(kind: PartKind) -> usize {
    match kind {
        PartKind::Bone => 0,
        PartKind::Stuffing => 1,
        PartKind::Muscle => 2,
        PartKind::Attachment => 3,
    }
}

fn slot_of(kind: PartKind) -> u32 {
    match kind {
        PartKind::Attachment => SLOT_SKIN,
        _ => 2 + kind_index(kind) as u32,
    }
}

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
    pub shading: Shading,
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

    pub fn width(&self) -> u32 {
        self.target.width
    }

    pub fn height(&self) -> u32 {
        self.target.height
    }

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

    /// Uploads the geometry and uniforms, records the pass (and, into the own target, the copy
    /// out), and submits.
    fn upload_and_draw(
        &mut self,
        dest: Dest,
        skin: Option<(&SkinMesh, Pass)>,
        anatomy: Option<&AnatomyMeshes>,
    ) -> Result<()> {
        let caller_view = self.caller_view(&dest)?;
        let (viewport, clear) = match &dest {
            Dest::Own => (None, true),
            Dest::Caller(d) => (d.viewport, d.clear),
        };
        let mut list = DrawList {
            opaque: Vec::new(),
            translucent: None,
        };
        let heat = skin.is_some_and(|(mesh, _)| mesh.heat);
        let skin_source = match skin {
            Some((mesh, pass)) => self.upload_skin(mesh, pass, &mut list)?,
            None => None,
        };
        if let Some(anatomy) = anatomy {
            self.upload_anatomy(anatomy, &mut list)?;
        }
        let aspect = match viewport {
            Some([_, _, w, h]) => w as f32 / h as f32,
            None => self.aspect(),
        };
        self.write_uniforms(aspect, heat);

        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("render"),
            });
        {
            let mut pass = self.begin_pass(&mut encoder, caller_view.as_ref(), viewport, clear);
            self.record_draws(&mut pass, skin_source, &list);
        }
        if caller_view.is_none() {
            self.target.copy_out(&mut encoder);
        }
        self.queue.submit([encoder.finish()]);
        Ok(())
    }

    /// Checks a caller's destination against the renderer's size and views it in the
    /// renderer's format; `None` for the own target.
    fn caller_view(&self, dest: &Dest) -> Result<Option<wgpu::TextureView>> {
        let (width, height) = (self.target.width, self.target.height);
        match dest {
            Dest::Own => Ok(None),
            Dest::Caller(d) => {
                let size = d.texture.size();
                if (size.width, size.height) != (width, height) {
                    return Err(Error::input(
                        "render: destination",
                        format!(
                            "{} x {} texture for a {width} x {height} renderer; resize it first",
                            size.width, size.height
                        ),
                    ));
                }
                if let Some([x, y, w, h]) = d.viewport {
                    if w == 0 || h == 0 || x + w > width || y + h > height {
                        return Err(Error::input(
                            "render: viewport",
                            format!("{w} x {h} at ({x}, {y}) is not inside {width} x {height}"),
                        ));
                    }
                }
                Ok(Some(d.texture.create_view(&wgpu::TextureViewDescriptor {
                    format: Some(self.target.format),
                    ..Default::default()
                })))
            }
        }
    }

    /// Checks the skin's indices, uploads its indices (and host vertices) and lists its draw
    /// for `pass`; returns where its vertices are, `None` when it has no triangles.
    fn upload_skin<'m>(
        &mut self,
        mesh: &SkinMesh<'m>,
        pass: Pass,
        list: &mut DrawList,
    ) -> Result<Option<SkinVertices<'m>>> {
        let count = mesh.vertex_count()?;
        if let Some((k, t)) = mesh
            .triangles
            .iter()
            .enumerate()
            .find(|(_, t)| t.iter().any(|&i| i as u64 >= count))
        {
            return Err(Error::input(
                format!("render: skin triangle {k}"),
                format!("{t:?} indexes past the {count} vertices"),
            ));
        }
        if mesh.triangles.is_empty() {
            return Ok(None);
        }
        let n = u32::try_from(3 * mesh.triangles.len())
            .map_err(|_| Error::input("render: skin", "more than 2^32 indices"))?;
        self.skin_indices.write(
            &self.device,
            &self.queue,
            bytemuck::cast_slice(mesh.triangles),
        )?;
        if let SkinVertices::Cpu { positions, normals } = mesh.vertices {
            self.skin_positions.write(
                &self.device,
                &self.queue,
                bytemuck::cast_slice(positions),
            )?;
            self.skin_normals
                .write(&self.device, &self.queue, bytemuck::cast_slice(normals))?;
        }
        match pass {
            Pass::Opaque => list.opaque.push((Geometry::Skin, 0..n, SLOT_SKIN)),
            Pass::Translucent => list.translucent = Some((0..n, SLOT_SKIN_TRANSLUCENT)),
        }
        Ok(Some(mesh.vertices))
    }

    /// Begins the render pass into the own target or `caller_view`: colour cleared to the
    /// background (or loaded, unless `clear`), depth cleared, within `viewport` if given.
    fn begin_pass<'e>(
        &self,
        encoder: &'e mut wgpu::CommandEncoder,
        caller_view: Option<&wgpu::TextureView>,
        viewport: Option<[u32; 4]>,
        clear: bool,
    ) -> wgpu::RenderPass<'e> {
        let bg = self.palette.background.map(|c| srgb_to_linear(c) as f64);
        let (color_view, resolve_target) = match (caller_view, &self.target.msaa_view) {
            (None, _) => self.target.attachment(),
            (Some(view), Some(msaa)) => (msaa, Some(view)),
            (Some(view), None) => (view, None),
        };
        // Multisampled, only the resolved picture is kept, unless a later panel loads it
        // again (the resolve writes the whole texture from it).
        let store = match (resolve_target, caller_view) {
            (Some(_), None) => wgpu::StoreOp::Discard,
            _ => wgpu::StoreOp::Store,
        };
        let load = if clear {
            wgpu::LoadOp::Clear(wgpu::Color {
                r: bg[0],
                g: bg[1],
                b: bg[2],
                a: 1.0,
            })
        } else {
            wgpu::LoadOp::Load
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("render"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: color_view,
                depth_slice: None,
                resolve_target,
                ops: wgpu::Operations { load, store },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &self.target.depth_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        if let Some([x, y, w, h]) = viewport {
            pass.set_viewport(x as f32, y as f32, w as f32, h as f32, 0.0, 1.0);
        }
        pass
    }

    /// Records `list`'s draws: the opaque ones first (rebinding buffers only when the geometry
    /// changes), then the translucent skin with its own pipeline.
    fn record_draws(
        &self,
        pass: &mut wgpu::RenderPass,
        skin_source: Option<SkinVertices>,
        list: &DrawList,
    ) {
        let skin_buffers = match skin_source {
            Some(SkinVertices::Gpu { positions, normals }) => Some((positions, normals)),
            Some(SkinVertices::Cpu { .. }) => {
                self.skin_positions.get().zip(self.skin_normals.get())
            }
            None => None,
        };
        let bind = |pass: &mut wgpu::RenderPass, geometry: Geometry| {
            let (p, n, i) = match geometry {
                Geometry::Skin => (
                    skin_buffers.map(|b| b.0),
                    skin_buffers.map(|b| b.1),
                    self.skin_indices.get(),
                ),
                Geometry::Anatomy => (
                    self.anatomy_positions.get(),
                    self.anatomy_normals.get(),
                    self.anatomy_indices.get(),
                ),
            };
            if let (Some(p), Some(n), Some(i)) = (p, n, i) {
                pass.set_vertex_buffer(0, p.slice(..));
                pass.set_vertex_buffer(1, n.slice(..));
                pass.set_index_buffer(i.slice(..), wgpu::IndexFormat::Uint32);
            }
        };
        pass.set_pipeline(&self.pipelines.opaque);
        let mut bound = None;
        for (geometry, range, slot) in &list.opaque {
            if bound != Some(*geometry) {
                bind(pass, *geometry);
                bound = Some(*geometry);
            }
            pass.set_bind_group(0, &self.pipelines.bind_group, &[*slot * SLOT_STRIDE as u32]);
            pass.draw_indexed(range.clone(), 0, 0..1);
        }
        if let Some((range, slot)) = &list.translucent {
            pass.set_pipeline(&self.pipelines.translucent);
            bind(pass, Geometry::Skin);
            pass.set_bind_group(0, &self.pipelines.bind_group, &[*slot * SLOT_STRIDE as u32]);
            pass.draw_indexed(range.clone(), 0, 0..1);
        }
    }

    /// All parts in one vertex and one index buffer, their triangles grouped by kind so that
    /// each kind is one draw.
    fn upload_anatomy(&mut self, anatomy: &AnatomyMeshes, list: &mut DrawList) -> Result<()> {
        let vertices: usize = anatomy.parts.iter().map(|p| p.0.len()).sum();
        if vertices > u32::MAX as usize {
            return Err(Error::input("render: anatomy", "more than 2^32 vertices"));
        }
        let mut positions = Vec::with_capacity(vertices);
        let mut normals = Vec::with_capacity(vertices);
        let mut by_kind: [Vec<u32>; 4] = Default::default();
        for (k, (points, triangles, kind)) in anatomy.parts.iter().enumerate() {
            if let Some(t) = triangles
                .iter()
                .find(|t| t.iter().any(|&i| i as usize >= points.len()))
            {
                return Err(Error::input(
                    format!("render: anatomy part {k}"),
                    format!("triangle {t:?} indexes past its {} vertices", points.len()),
                ));
            }
            let base = positions.len() as u32;
            positions.extend(points.iter().map(|p| [p[0], p[1], p[2], 1.0]));
            normals.extend(vertex_normals(points, triangles));
            by_kind[kind_index(*kind)].extend(triangles.iter().flatten().map(|&i| base + i));
        }
        let mut indices = Vec::with_capacity(by_kind.iter().map(Vec::len).sum());
        for (k, kind) in PART_KINDS.into_iter().enumerate() {
            if by_kind[k].is_empty() {
                continue;
            }
            let start = u32::try_from(indices.len())
                .map_err(|_| Error::input("render: anatomy", "more than 2^32 indices"))?;
            indices.extend_from_slice(&by_kind[k]);
            let end = u32::try_from(indices.len())
                .map_err(|_| Error::input("render: anatomy", "more than 2^32 indices"))?;
            list.opaque
                .push((Geometry::Anatomy, start..end, slot_of(kind)));
        }
        if !indices.is_empty() {
            self.anatomy_positions.write(
                &self.device,
                &self.queue,
                bytemuck::cast_slice(&positions),
            )?;
            self.anatomy_normals.write(
                &self.device,
                &self.queue,
                bytemuck::cast_slice(&normals),
            )?;
            self.anatomy_indices.write(
                &self.device,
                &self.queue,
                bytemuck::cast_slice(&indices),
            )?;
        }
        Ok(())
    }

    /// The uniforms (camera, light and colour) of every slot; `heat`: the skin's are drawn in
    /// heat colours.
    fn write_uniforms(&self, aspect: f32, heat: bool) {
        let view_proj = self.camera.view_projection(aspect).to_cols_array_2d();
        let light = self.shading.light_world(&self.camera);
        let linear = |c: [u8; 3], a: f32| {
            [
                srgb_to_linear(c[0]),
                srgb_to_linear(c[1]),
                srgb_to_linear(c[2]),
                a,
            ]
        };
        let p = &self.palette;
        let slots = [
            (SLOT_SKIN, linear(p.skin, 1.0), true),
            (
                SLOT_SKIN_TRANSLUCENT,
                linear(p.skin, p.skin_alpha.clamp(0.0, 1.0)),
                false,
            ),
            (slot_of(PartKind::Bone), linear(p.bone, 1.0), true),
            (slot_of(PartKind::Stuffing), linear(p.stuffing, 1.0), true),
            (slot_of(PartKind::Muscle), linear(p.muscle, 1.0), true),
        ];
        for (slot, color, two_sided) in slots {
            let skin = slot == SLOT_SKIN || slot == SLOT_SKIN_TRANSLUCENT;
            let u = DrawUniform {
                view_proj,
                eye: self.camera.eye.extend(1.0).to_array(),
                light: light
                    .extend(self.shading.ambient.clamp(0.0, 1.0))
                    .to_array(),
                color,
                flags: [
                    if two_sided { 1.0 } else { 0.0 },
                    if heat && skin { 1.0 } else { 0.0 },
                    0.0,
                    0.0,
                ],
            };
            self.queue.write_buffer(
                &self.pipelines.uniforms,
                slot as u64 * SLOT_STRIDE,
                bytemuck::bytes_of(&u),
            );
        }
    }
}

/// A picture size the device can hold: at least 1 pixel, at most `max_texture_dimension_2d`.
fn check_size(ctx: &GpuContext, width: u32, height: u32) -> Result<()> {
    pipeline::check_size_limit(ctx.device.limits().max_texture_dimension_2d, width, height)
}
