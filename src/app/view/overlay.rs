//! The text over the picture: what plays, how fast, and the keys.
//!
//! Drawn with egui (immediate mode: the whole overlay is described again every frame from the
//! view's state, and egui turns it into textured triangles), which egui-wgpu draws on the
//! engine's own device in a pass of its own after the 3D panels, loading what they drew.
//! egui-winit feeds it the window's events; an event egui uses (the pointer over the text) is
//! not also an orbit or a zoom.

use std::sync::Arc;

use egui::{Align2, Color32, RichText};
use winit::window::Window;

use crate::error::{Error, Result};
use crate::render::pipeline::ErrorScope;

/// The side-by-side state, as the overlay reports it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Baselines {
    /// Not asked for: one panel, sinew alone (toggled with B).
    Off,
    /// Three panels, left to right sinew | LBS | DQS.
    On,
    /// Asked for, but this input has none: why.
    Unavailable(&'static str),
}

/// What the overlay shows this frame.
pub struct Status<'a> {
    /// The scene's title, first line of the status box (bold).
    pub title: &'a str,
    /// The adapter's summary (name, backend, driver); shown only with the key help.
    pub adapter: &'a str,
    /// The frame shown, 0-based (shown 1-based, as `frame k/n`).
    pub frame: usize,
    /// Frames in the clip, at least 1.
    pub frames: usize,
    /// The shown frame's time in the clip, seconds.
    pub time: f32,
    /// Whether the clip plays (`false`: paused, stepping with the arrow keys).
    pub playing: bool,
    /// Smoothed wall time between frames, and its inverse.
    pub frame_ms: f64,
    /// `1000 / frame_ms`, frames per second; 0 before the first frame time is known.
    pub fps: f64,
    /// This frame's deformation (GPU passes, waited for), milliseconds; 0 when the frame did
    /// not change (paused).
    pub deform_ms: f64,
    /// The previous frame's drawing, milliseconds: panels, overlay, present (and a capture).
    pub draw_ms: f64,
    /// The anatomy is shown under the translucent skin (A): marked "(on)" in the key help.
    pub anatomy: bool,
    /// Whether the LBS and DQS panels are shown, and why not when asked for in vain.
    pub baselines: Baselines,
    /// Show the key help and the adapter (H toggles).
    pub help: bool,
}

/// egui's context, its window glue and its renderer.
pub struct Overlay {
    ctx: egui::Context,
    state: egui_winit::State,
    renderer: egui_wgpu::Renderer,
    format: wgpu::TextureFormat,
    /// A first frame has been laid out.
    laid_out: bool,
}

/// One frame of overlay, tessellated, ready to paint (once or more) and then [`Overlay::finish`].
pub struct Prepared {
    primitives: Vec<egui::ClippedPrimitive>,
    screen: egui_wgpu::ScreenDescriptor,
    free: Vec<egui::TextureId>,
}

impl Overlay {
    /// An overlay for `window`, drawing into textures of `format` on `device`.
    pub fn new(
        window: &Arc<Window>,
        device: &wgpu::Device,
        format: wgpu::TextureFormat,
    ) -> Overlay {
        let ctx = egui::Context::default();
        ctx.set_visuals(egui::Visuals::dark());
        // No fading in: a screenshot shows the text as it is, not half-way through appearing.
        ctx.global_style_mut(|style| style.animation_time = 0.0);
        let max_side = device.limits().max_texture_dimension_2d as usize;
        let state = egui_winit::State::new(
            ctx.clone(),
            egui::ViewportId::ROOT,
            window.as_ref(),
            Some(window.scale_factor() as f32),
            None,
            Some(max_side),
        );
        let renderer =
            egui_wgpu::Renderer::new(device, format, egui_wgpu::RendererOptions::default());
        Overlay {
            ctx,
            state,
            renderer,
            format,
            laid_out: false,
        }
    }

    /// Gives egui the window's event; `true` when egui used it (the view should not).
    pub fn on_event(&mut self, window: &Window, event: &winit::event::WindowEvent) -> bool {
        self.state.on_window_event(window, event).consumed
    }

    /// Describes the overlay for `status` and uploads the textures egui asks for.
    pub fn prepare(
        &mut self,
        window: &Window,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        size: [u32; 2],
        status: &Status,
    ) -> Prepared {
        let input = self.state.take_egui_input(window);
        // egui lays a new box out unseen in its first pass (to learn its size) and shows it in
        // the next: the very first frame runs twice, so a one-frame screenshot has its text.
        let passes = if self.laid_out { 1 } else { 2 };
        self.laid_out = true;
        let mut delta = egui::TexturesDelta::default();
        let mut out = self.ctx.run_pass(input.clone(), |ctx| ui(ctx, status));
        for _ in 1..passes {
            delta.append(std::mem::take(&mut out.textures_delta));
            out = self.ctx.run_pass(input.clone(), |ctx| ui(ctx, status));
        }
        delta.append(std::mem::take(&mut out.textures_delta));
        // Taken out, so what is left behind is empty (egui checks that deltas were handled).
        let set = std::mem::take(&mut delta.set);
        let free = std::mem::take(&mut delta.free);
        self.state
            .handle_platform_output(window, out.platform_output);
        for (id, deltas) in &set {
            for delta in deltas {
                self.renderer.update_texture(device, queue, *id, delta);
            }
        }
        Prepared {
            primitives: self.ctx.tessellate(out.shapes, out.pixels_per_point),
            screen: egui_wgpu::ScreenDescriptor {
                size_in_pixels: size,
                pixels_per_point: out.pixels_per_point,
            },
            free: free.into_iter().collect(),
        }
    }

    /// Draws `prepared` over what `texture` holds (the format given to [`Overlay::new`] as its
    /// view format), and submits.
    pub fn paint(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        texture: &wgpu::Texture,
        prepared: &Prepared,
    ) -> Result<()> {
        let scope = ErrorScope::push(device);
        let view = texture.create_view(&wgpu::TextureViewDescriptor {
            format: Some(self.format),
            ..Default::default()
        });
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("view overlay"),
        });
        let mut commands = self.renderer.update_buffers(
            device,
            queue,
            &mut encoder,
            &prepared.primitives,
            &prepared.screen,
        );
        {
            let mut pass = encoder
                .begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("view overlay"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: &view,
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Load,
                            store: wgpu::StoreOp::Store,
                        },
                    })],
                    depth_stencil_attachment: None,
                    timestamp_writes: None,
                    occlusion_query_set: None,
                    multiview_mask: None,
                })
                .forget_lifetime();
            self.renderer
                .render(&mut pass, &prepared.primitives, &prepared.screen);
        }
        commands.push(encoder.finish());
        queue.submit(commands);
        scope
            .pop("drawing the overlay")
            .map_err(|e| Error::Gpu(format!("view: {e}")))
    }

    /// Frees the textures egui is done with.
    pub fn finish(&mut self, prepared: Prepared) {
        for id in &prepared.free {
            self.renderer.free_texture(id);
        }
    }
}

/// Dark translucent boxes, light text.
fn boxed(ctx: &egui::Context) -> egui::Frame {
    egui::Frame::popup(&ctx.global_style())
        .fill(Color32::from_black_alpha(170))
        .inner_margin(6.0)
}

fn ui(ctx: &egui::Context, s: &Status) {
    let text = |t: String| RichText::new(t).color(Color32::from_gray(225)).size(12.0);
    egui::Area::new(egui::Id::unique("status"))
        .anchor(Align2::LEFT_TOP, [8.0, 8.0])
        .show(ctx, |ui| {
            boxed(ctx).show(ui, |ui| {
                ui.label(text(s.title.to_string()).strong());
                ui.label(text(format!(
                    "frame {}/{}  t = {:.3} s  {}",
                    s.frame + 1,
                    s.frames,
                    s.time,
                    if s.playing { "playing" } else { "paused" }
                )));
                ui.label(text(format!(
                    "{:.1} ms/frame  {:.1} fps  (deform {:.1} ms, draw {:.1} ms)",
                    s.frame_ms, s.fps, s.deform_ms, s.draw_ms
                )));
                if s.help {
                    ui.label(text(s.adapter.to_string()).size(10.0));
                }
                if let Baselines::Unavailable(why) = s.baselines {
                    ui.label(
                        RichText::new(why)
                            .color(Color32::from_rgb(255, 190, 90))
                            .size(12.0),
                    );
                }
            });
        });
    if s.help {
        egui::Area::new(egui::Id::unique("keys"))
            .anchor(Align2::LEFT_BOTTOM, [8.0, -8.0])
            .show(ctx, |ui| {
                boxed(ctx).show(ui, |ui| {
                    ui.label(text(format!(
                        "space play/pause   Left/Right step   A anatomy{}   B sinew | LBS | DQS{}",
                        if s.anatomy { " (on)" } else { "" },
                        if s.baselines == Baselines::On { " (on)" } else { "" }
                    )));
                    ui.label(text(
                        "drag orbit   right/middle drag pan   wheel zoom   R reset   H hide   Q quit"
                            .to_string(),
                    ));
                });
            });
    }
    if s.baselines == Baselines::On {
        // Under each panel, above the key help.
        let width = ctx.content_rect().width();
        let y = if s.help { -64.0 } else { -8.0 };
        for (k, name) in ["sinew", "LBS", "DQS"].into_iter().enumerate() {
            egui::Area::new(egui::Id::unique(("panel", k)))
                .anchor(Align2::CENTER_BOTTOM, [(k as f32 - 1.0) * width / 3.0, y])
                .show(ctx, |ui| {
                    boxed(ctx).show(ui, |ui| ui.label(text(name.to_string()).strong()));
                });
        }
    }
}
