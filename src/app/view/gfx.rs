//! The window's GPU side: one device for the engine, the 3D panels and the overlay, and the
//! surface they are drawn into.
//!
//! The device is opened on an instance connected to the window's display, with an adapter
//! that can present to the window's surface ([`GpuContext::open`], the same adapter policy as
//! every command: `WGPU_BACKEND`, `WGPU_ADAPTER_NAME`). The engine deforms on it, and the
//! renderer draws the engine's output buffers in place ([`SkinMesh::engine`]): nothing about
//! the skin crosses to the host between the deformation and the picture.
//!
//! The surface is configured in an 8-bit RGBA or BGRA format; when it has no sRGB one, its
//! texture is viewed as sRGB (a view format), so the shading comes out exactly as in the
//! headless pictures. A screenshot ([`Gfx::frame`] with `capture`) is the window's own picture: the
//! frame's surface texture, 3D panels and overlay, copied into a buffer before it is
//! presented — when the surface allows `COPY_SRC` usage (lavapipe's X11 surfaces do). Where it
//! does not, the same frame is drawn a second time into an offscreen texture of the surface's
//! format, and that is read back.

use std::path::Path;
use std::sync::Arc;

use winit::window::Window;

use crate::error::{Error, Result};
use crate::gpu::context::{instance_with_display, AdapterRequest};
use crate::gpu::{Engine, GpuContext};
use crate::render::pipeline::ErrorScope;
use crate::render::{AnatomyMeshes, Destination, Readback, Renderer, SkinMesh, READABLE_FORMATS};

use super::overlay::{Overlay, Prepared};
use super::scene::{HostSkin, Scene};

/// Samples per pixel of the 3D panels: smooth silhouettes, cheap at window sizes.
const SAMPLES: u32 = 4;

/// What the 3D panels show this frame.
pub struct Panels<'a> {
    /// The anatomy under the translucent skin (with the attachments), or `None`: the skin.
    pub anatomy: Option<&'a AnatomyMeshes>,
    /// Meshes the joints carry (antlers; may be empty), drawn opaque beside the sinew skin.
    pub attached: &'a AnatomyMeshes,
    /// LBS and DQS, drawn right of sinew in panels of a third of the width each.
    pub baselines: Option<&'a [HostSkin; 2]>,
    /// The camera of every panel this frame (the orbit's), framed at the panels' aspect.
    pub camera: crate::render::Camera,
}

/// The window's GPU side: its surface, and the device that deforms, draws and overlays into it.
pub struct Gfx {
    /// The window drawn into; shared with the event loop, which owns its events.
    pub window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    /// The format drawn in: the surface's, or its sRGB view.
    view_format: wgpu::TextureFormat,
    /// The surface can be copied from (screenshots read it directly).
    copy_src: bool,
    /// The device, opened on an adapter that can present to the window's surface.
    pub ctx: GpuContext,
    /// Deforms the scene's skin on `ctx`'s device; its output buffers are drawn in place.
    pub engine: Engine,
    /// Draws the 3D panels into the surface texture, in `view_format`, the window's size.
    pub renderer: Renderer,
    /// The text drawn over the panels (status line, key help), painted after them.
    pub overlay: Overlay,
}

/// Whether a frame reached the window.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// The frame was drawn and presented (and captured, if asked).
    Presented,
    /// The surface had no texture to give (occluded, timed out, reconfigured): try again.
    NotNow,
}

impl Gfx {
    /// The device, engine, renderer and overlay for `window`, its surface configured at the
    /// window's size. `screenshots`: ask for `COPY_SRC` surface usage where offered.
    pub fn new(
        window: Arc<Window>,
        display: winit::event_loop::OwnedDisplayHandle,
        scene: &Scene,
        screenshots: bool,
    ) -> Result<Gfx> {
        let request = AdapterRequest::from_env();
        let instance = instance_with_display(&request, Box::new(display));
        let surface = instance
            .create_surface(window.clone())
            .map_err(|e| Error::Gpu(format!("cannot make a wgpu surface for the window: {e}")))?;
        let (ctx, adapter) = GpuContext::open(&instance, &request, Some(&surface))?;
        let caps = surface.get_capabilities(&adapter);
        let format = caps
            .formats
            .iter()
            .copied()
            .filter(|f| READABLE_FORMATS.contains(f))
            .max_by_key(|f| f.is_srgb())
            .ok_or_else(|| {
                Error::Gpu(format!(
                    "the window's surface offers none of the formats the view draws in ({READABLE_FORMATS:?}); it offers {:?}",
                    caps.formats
                ))
            })?;
        let view_format = format.add_srgb_suffix();
        let copy_src = screenshots && caps.usages.contains(wgpu::TextureUsages::COPY_SRC);
        let size = window.inner_size();
        let config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                | if copy_src {
                    wgpu::TextureUsages::COPY_SRC
                } else {
                    wgpu::TextureUsages::empty()
                },
            format,
            color_space: Default::default(),
            width: size.width.max(1),
            height: size.height.max(1),
            // A script takes pictures as fast as frames come; a user gets no tearing.
            present_mode: if screenshots {
                wgpu::PresentMode::AutoNoVsync
            } else {
                wgpu::PresentMode::AutoVsync
            },
            desired_maximum_frame_latency: 2,
            alpha_mode: caps
                .alpha_modes
                .first()
                .copied()
                .unwrap_or(wgpu::CompositeAlphaMode::Auto),
            view_formats: if view_format == format {
                vec![]
            } else {
                vec![view_format]
            },
        };
        configure(&ctx.device, &surface, &config)?;
        let engine = Engine::new(&ctx, &scene.model)?;
        let renderer =
            Renderer::with_format(&ctx, config.width, config.height, SAMPLES, view_format)?;
        let overlay = Overlay::new(&window, &ctx.device, view_format);
        Ok(Gfx {
            window,
            surface,
            config,
            view_format,
            copy_src,
            ctx,
            engine,
            renderer,
            overlay,
        })
    }

    /// Where [`Gfx::frame`]'s pictures come from (see the module docs).
    pub fn capture_source(&self) -> &'static str {
        if self.copy_src {
            "read from the window's surface texture"
        } else {
            "drawn again offscreen: this surface cannot be copied from"
        }
    }

    /// The surface's `[width, height]` in pixels, as configured (at least 1 each).
    pub fn size(&self) -> [u32; 2] {
        [self.config.width, self.config.height]
    }

    /// Follows the window to `width` x `height` (ignored while minimized, at 0).
    pub fn resize(&mut self, width: u32, height: u32) -> Result<()> {
        if width == 0 || height == 0 {
            return Ok(());
        }
        self.config.width = width;
        self.config.height = height;
        configure(&self.ctx.device, &self.surface, &self.config)?;
        self.renderer.resize(width, height)
    }

    /// Draws the panels and the overlay into the window and presents them; with `capture`,
    /// also returns the picture (see the module docs).
    pub fn frame(
        &mut self,
        scene: &Scene,
        panels: &Panels,
        overlay: &Prepared,
        capture: bool,
    ) -> Result<(Outcome, Option<image::RgbaImage>)> {
        let texture =
            match self.surface.get_current_texture() {
                wgpu::CurrentSurfaceTexture::Success(t)
                | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
                wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => {
                    return Ok((Outcome::NotNow, None))
                }
                wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                    configure(&self.ctx.device, &self.surface, &self.config)?;
                    return Ok((Outcome::NotNow, None));
                }
                wgpu::CurrentSurfaceTexture::Validation => return Err(Error::Gpu(
                    "view: the window's surface texture could not be acquired (validation error)"
                        .into(),
                )),
            };
        self.draw(scene, panels, &texture.texture)?;
        self.overlay
            .paint(&self.ctx.device, &self.ctx.queue, &texture.texture, overlay)?;
        let picture = if !capture {
            None
        } else if self.copy_src {
            Some(self.copy_out(&texture.texture)?)
        } else {
            let offscreen = self.offscreen();
            self.draw(scene, panels, &offscreen)?;
            self.overlay
                .paint(&self.ctx.device, &self.ctx.queue, &offscreen, overlay)?;
            Some(self.copy_out(&offscreen)?)
        };
        self.window.pre_present_notify();
        self.ctx.queue.present(texture);
        Ok((Outcome::Presented, picture))
    }

    /// The panels into `texture`: sinew (skin, or anatomy under it) and, beside it, LBS and DQS.
    fn draw(&mut self, scene: &Scene, panels: &Panels, texture: &wgpu::Texture) -> Result<()> {
        let [width, height] = self.size();
        let triangles = &scene.model.skin.triangles;
        let skin = SkinMesh::engine(&self.engine, triangles);
        self.renderer.camera = panels.camera;
        let columns = if panels.baselines.is_some() { 3 } else { 1 };
        let viewport = |k: u32| {
            let w = width / columns;
            let x = k * w;
            let w = if k + 1 == columns { width - x } else { w };
            (columns > 1 && w > 0).then_some([x, 0, w, height])
        };
        let dest = |k: u32| Destination {
            texture,
            viewport: viewport(k),
            clear: k == 0,
        };
        match panels.anatomy {
            Some(anatomy) => self
                .renderer
                .draw_anatomy_into(dest(0), Some(&skin), anatomy)?,
            None => self
                .renderer
                .draw_skin_into(dest(0), &skin, panels.attached)?,
        }
        if let Some(baselines) = panels.baselines {
            for (k, b) in baselines.iter().enumerate() {
                let mesh = SkinMesh::cpu(&b.positions, &b.normals, triangles);
                self.renderer.draw_skin_into(
                    dest(k as u32 + 1),
                    &mesh,
                    &AnatomyMeshes::default(),
                )?;
            }
        }
        Ok(())
    }

    /// A texture like the surface's, that can be copied from.
    fn offscreen(&self) -> wgpu::Texture {
        self.ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("view screenshot"),
            size: wgpu::Extent3d {
                width: self.config.width,
                height: self.config.height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: self.config.format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[self.view_format],
        })
    }

    /// `texture` (the surface's size and format, `COPY_SRC`) read back as RGBA.
    fn copy_out(&self, texture: &wgpu::Texture) -> Result<image::RgbaImage> {
        let device = &self.ctx.device;
        let scope = ErrorScope::push(device);
        let readback = Readback::new(
            device,
            self.config.width,
            self.config.height,
            texture.format(),
        );
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("view screenshot"),
        });
        readback.copy_from(&mut encoder, texture);
        self.ctx.queue.submit([encoder.finish()]);
        scope.pop("copying the window's picture")?;
        readback.read(device)
    }
}

/// Configures the surface, with wgpu's validation errors as `Error::Gpu` (not a panic).
fn configure(
    device: &wgpu::Device,
    surface: &wgpu::Surface,
    config: &wgpu::SurfaceConfiguration,
) -> Result<()> {
    let scope = ErrorScope::push(device);
    surface.configure(device, config);
    scope.pop(&format!(
        "configuring the window's surface ({} x {}, {:?})",
        config.width, config.height, config.format
    ))
}

/// Writes the screenshot (refusing to replace a file unless `force`).
pub fn save(path: &Path, image: &image::RgbaImage, force: bool) -> Result<()> {
    crate::io::write_atomic(path, &crate::render::encode_png(image)?, force)
}
