//! `sinew view MODEL.gltf|RIG [--clip NAME]`: the deformation live in a window.
//!
//! A viewer is a loop over frames driven by the window system's events (winit): between
//! events the clip advances by the wall time that passed (at the clip's frame rate, so a slow
//! machine skips frames rather than slowing the clip), the engine deforms that frame on the
//! GPU, and the frame is drawn from the engine's output buffers where they are, on the same
//! device ([`gfx`]). Paused, nothing is deformed again: the last frame's buffers are simply
//! drawn from the new viewpoint. Mouse and keys change the view's state ([`input`]); the text
//! over the picture reports it, with the frame time and rate ([`overlay`]); [`scene`] is what
//! plays (a rig's own animation, or a glTF fitted on the fly, with LBS and DQS beside it).
//!
//! Scripts and tests have no user: `--frames N` plays exactly one clip frame per drawn frame
//! for N frames and exits, `--screenshot FILE` saves the N-th as the window showed it, and
//! `--keys` presses keys before the first frame.

pub mod gfx;
pub mod input;
pub mod overlay;
pub mod scene;

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::window::WindowId;

use crate::error::{Error, Result};
use crate::render::AnatomyMeshes;

use gfx::{Gfx, Outcome, Panels};
use input::{Action, Orbit};
use overlay::{Baselines, Status};
use scene::{HostSkin, Scene};

/// What `sinew view` was asked to do (its command-line arguments).
#[derive(Clone, Debug, clap::Args)]
pub struct ViewArgs {
    /// A rig file (.json), or a rigged glTF/GLB (fitted on the fly, as `sinew compare` does).
    pub model: PathBuf,
    /// The glTF clip to play (default: the file's first). A rig plays its own animation.
    #[arg(long)]
    pub clip: Option<String>,
    /// The window's size in pixels, WIDTHxHEIGHT.
    #[arg(long, default_value = "960x600")]
    pub size: String,
    /// Play exactly N frames (one clip frame each), then exit.
    #[arg(long)]
    pub frames: Option<usize>,
    /// Save the window's picture of the last frame (--frames, default 1) as a PNG, and exit.
    #[arg(long)]
    pub screenshot: Option<PathBuf>,
    /// Keys pressed before the first frame: a (anatomy), b (sinew | LBS | DQS), space
    /// (play/pause), > and < (step), r (reset camera), h (key help), q (quit).
    #[arg(long, default_value = "")]
    pub keys: String,
    /// `--force`: replace an existing screenshot.
    #[command(flatten)]
    pub overwrite: crate::app::Overwrite,
}

/// Advice for a machine without a display.
const NO_DISPLAY: &str = "sinew view needs a display: set DISPLAY to an X server, or run it \
     under a virtual one with `xvfb-run -a -s \"-screen 0 1280x800x24\" sinew view ...` \
     (`apt-get install -y xvfb`)";

/// Runs `sinew view`.
pub fn run(args: &ViewArgs) -> Result<()> {
    let size = parse_size(&args.size)?;
    let keys = input::parse_keys(&args.keys)?;
    if args.frames == Some(0) {
        return Err(Error::input("--frames", "must be at least 1"));
    }
    if let Some(path) = &args.screenshot {
        crate::io::refuse_existing(path, args.overwrite.force)?;
    }
    // Bad input first (cheap), then the display (before the seconds a fit takes).
    scene::check_readable(&args.model)?;
    scene::check_clip(&args.model, args.clip.as_deref())?;
    let event_loop = open_event_loop()?;
    let scene = Scene::load(&args.model, args.clip.as_deref())?;
    let scripted = args.frames.or(args.screenshot.as_ref().map(|_| 1));
    let mut app = App::new(scene, size, scripted, args, keys);
    event_loop
        .run_app(&mut app)
        .map_err(|e| Error::Runtime(format!("view: the window's event loop failed: {e}")))?;
    if let Some(e) = app.error.take() {
        return Err(e);
    }
    if let (Some(path), false) = (&args.screenshot, app.saved) {
        return Err(Error::Runtime(format!(
            "view: the window closed before the screenshot {} was taken",
            path.display()
        )));
    }
    Ok(())
}

/// `WIDTHxHEIGHT`, both at least 16.
fn parse_size(text: &str) -> Result<[u32; 2]> {
    let bad = || {
        Error::input(
            "--size",
            format!("`{text}` is not WIDTHxHEIGHT in pixels (e.g. 960x600, each 16 to 8192)"),
        )
    };
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    let parse = |s: &str| {
        s.trim()
            .parse::<u32>()
            .ok()
            .filter(|v| (16..=8192).contains(v))
            .ok_or_else(bad)
    };
    Ok([parse(w)?, parse(h)?])
}

/// The window system's event loop; without a display, an error saying what to do.
fn open_event_loop() -> Result<EventLoop<()>> {
    let set = |k: &str| std::env::var_os(k).is_some_and(|v| !v.is_empty());
    if !set("DISPLAY") {
        return Err(Error::Runtime(format!("DISPLAY is not set; {NO_DISPLAY}")));
    }
    EventLoop::new().map_err(|e| {
        Error::Runtime(format!(
            "cannot open a window on DISPLAY={} ({e}); {NO_DISPLAY}",
            std::env::var("DISPLAY").unwrap_or_default()
        ))
    })
}

/// Which mouse buttons are held, and where the pointer was.
#[derive(Default)]
struct Mouse {
    orbit: bool,
    pan: bool,
    at: Option<(f64, f64)>,
}

/// The state of the view between frames.
struct App<'a> {
    scene: Scene,
    args: &'a ViewArgs,
    size: [u32; 2],
    /// `Some(N)`: a script's run of N frames, one clip frame per drawn frame.
    scripted: Option<usize>,
    keys: Vec<Action>,
    gfx: Option<Gfx>,
    /// Framing points of the whole clip (the home camera at any aspect).
    points: Vec<glam::Vec3>,
    orbit: Option<Orbit>,
    mouse: Mouse,
    /// The clip frame shown, and where playback is, in frames (fractional between them).
    frame: usize,
    clock: f64,
    playing: bool,
    anatomy: bool,
    baselines: bool,
    help: bool,
    /// The frame the engine's buffers hold, and the caches of the same frame.
    deformed: Option<usize>,
    anatomy_cache: Option<(usize, AnatomyMeshes)>,
    attached_cache: Option<(usize, AnatomyMeshes)>,
    baseline_cache: Option<(usize, [HostSkin; 2])>,
    /// Frames presented, the last one's time, the smoothed frame time and this frame's costs.
    drawn: usize,
    last: Option<Instant>,
    frame_ms: f64,
    deform_ms: f64,
    draw_ms: f64,
    saved: bool,
    error: Option<Error>,
}

impl<'a> App<'a> {
    fn new(
        scene: Scene,
        size: [u32; 2],
        scripted: Option<usize>,
        args: &'a ViewArgs,
        keys: Vec<Action>,
    ) -> App<'a> {
        App {
            scene,
            args,
            size,
            scripted,
            keys,
            gfx: None,
            points: Vec::new(),
            orbit: None,
            mouse: Mouse::default(),
            frame: 0,
            clock: 0.0,
            playing: true,
            anatomy: false,
            baselines: false,
            help: true,
            deformed: None,
            anatomy_cache: None,
            attached_cache: None,
            baseline_cache: None,
            drawn: 0,
            last: None,
            frame_ms: 0.0,
            deform_ms: 0.0,
            draw_ms: 0.0,
            saved: false,
            error: None,
        }
    }

    fn fail(&mut self, event_loop: &ActiveEventLoop, e: Error) {
        self.error.get_or_insert(e);
        event_loop.exit();
    }

    /// Opens the window and everything on its device.
    fn open(&mut self, event_loop: &ActiveEventLoop) -> Result<()> {
        let attributes = winit::window::Window::default_attributes()
            .with_title(format!("sinew view — {}", self.scene.title))
            .with_inner_size(winit::dpi::PhysicalSize::new(self.size[0], self.size[1]));
        let window = Arc::new(
            event_loop
                .create_window(attributes)
                .map_err(|e| Error::Runtime(format!("cannot open a window: {e}; {NO_DISPLAY}")))?,
        );
        let gfx = Gfx::new(
            window,
            event_loop.owned_display_handle(),
            &self.scene,
            self.args.screenshot.is_some(),
        )?;
        eprintln!(
            "sinew: view: {} skin vertices on {}",
            self.scene.model.vertex_count(),
            gfx.ctx.summary()
        );
        self.points = self.scene.framing_points()?;
        let [w, h] = gfx.size();
        self.orbit = Some(Orbit::from_camera(&Scene::home_camera(
            &self.points,
            w as f32 / h as f32,
        )));
        self.gfx = Some(gfx);
        for action in std::mem::take(&mut self.keys) {
            self.act(action, event_loop);
        }
        Ok(())
    }

    fn act(&mut self, action: Action, event_loop: &ActiveEventLoop) {
        let frames = self.scene.frames.max(1);
        match action {
            Action::PlayPause => {
                self.playing = !self.playing;
                self.clock = self.frame as f64;
            }
            Action::StepForward | Action::StepBack => {
                self.playing = false;
                self.frame = if action == Action::StepForward {
                    (self.frame + 1) % frames
                } else {
                    (self.frame + frames - 1) % frames
                };
                self.clock = self.frame as f64;
            }
            Action::ToggleAnatomy => self.anatomy = !self.anatomy,
            Action::ToggleBaselines => {
                self.baselines = !self.baselines;
                if let (true, Some(why)) = (self.baselines, self.scene.baselines_unavailable()) {
                    // On screen too; said here for scripts, which cannot read the window.
                    eprintln!("sinew: view: {why}");
                }
            }
            Action::ResetCamera => {
                if let Some(o) = self.orbit.as_mut() {
                    o.reset();
                }
            }
            Action::ToggleOverlay => self.help = !self.help,
            Action::Quit => event_loop.exit(),
        }
    }

    /// Moves playback on: one frame per drawn frame in a script, by the wall time otherwise.
    fn advance(&mut self, now: Instant) {
        let frames = self.scene.frames.max(1);
        let dt = self.last.map_or(0.0, |l| (now - l).as_secs_f64());
        // Paused, frames come only with events: the gaps between them are no frame time.
        if dt > 0.0 && (self.playing || self.scripted.is_some()) {
            // Smoothed over about ten frames, so the number can be read.
            let ms = 1e3 * dt;
            self.frame_ms = if self.frame_ms == 0.0 {
                ms
            } else {
                0.9 * self.frame_ms + 0.1 * ms
            };
        }
        if !self.playing {
            return;
        }
        if self.scripted.is_some() {
            if self.drawn > 0 {
                self.frame = (self.frame + 1) % frames;
            }
        } else {
            self.clock = (self.clock + dt * self.scene.fps as f64) % frames as f64;
            self.frame = (self.clock.floor() as usize).min(frames - 1);
        }
    }

    /// Deforms the frame shown when the engine holds another, and fills what the panels need.
    fn prepare(&mut self) -> Result<()> {
        let k = self.frame;
        let Some(gfx) = self.gfx.as_mut() else {
            return Ok(());
        };
        let input = self.scene.input(k)?;
        self.deform_ms = 0.0;
        if self.deformed != Some(k) {
            let started = Instant::now();
            gfx.engine.frame(&input)?;
            // Waited for, so that the number on screen is the deformation's own time.
            gfx.engine.wait()?;
            self.deform_ms = 1e3 * started.elapsed().as_secs_f64();
            self.deformed = Some(k);
        }
        if self.attached_cache.as_ref().is_none_or(|c| c.0 != k) {
            self.attached_cache = Some((k, self.scene.attachments(&input)));
        }
        if self.anatomy && self.anatomy_cache.as_ref().is_none_or(|c| c.0 != k) {
            let mut anatomy = self.scene.anatomy(&input)?;
            if let Some((_, attached)) = &self.attached_cache {
                anatomy.parts.extend(attached.parts.iter().cloned());
            }
            self.anatomy_cache = Some((k, anatomy));
        }
        let available = self.scene.baselines_unavailable().is_none();
        if self.baselines && available && self.baseline_cache.as_ref().is_none_or(|c| c.0 != k) {
            self.baseline_cache = Some((k, self.scene.baselines(k)?));
        }
        Ok(())
    }

    fn baselines_state(&self) -> Baselines {
        match (self.baselines, self.scene.baselines_unavailable()) {
            (false, _) => Baselines::Off,
            (true, Some(why)) => Baselines::Unavailable(why),
            (true, None) => Baselines::On,
        }
    }

    /// One frame: advance, deform, draw, present; the script's screenshot and exit.
    fn redraw(&mut self, event_loop: &ActiveEventLoop) -> Result<()> {
        let now = Instant::now();
        self.advance(now);
        self.prepare()?;
        let baselines = self.baselines_state();
        let started = Instant::now();
        let due = self.scripted.is_some_and(|n| self.drawn + 1 >= n);
        let capture = due && self.args.screenshot.is_some();
        let Some(gfx) = self.gfx.as_mut() else {
            return Ok(());
        };
        let Some(orbit) = self.orbit else {
            return Ok(());
        };
        let [w, h] = gfx.size();
        let mut view = orbit;
        if baselines == Baselines::On {
            // Three panels a third as wide: back off as far as the home framing needs to.
            let full = Scene::home_camera(&self.points, w as f32 / h as f32);
            let third = Scene::home_camera(&self.points, (w as f32 / 3.0) / h as f32);
            let ratio = (third.eye - third.target).length() / (full.eye - full.target).length();
            view.distance *= ratio.max(1.0);
        }
        let empty = AnatomyMeshes::default();
        let panels = Panels {
            anatomy: self
                .anatomy
                .then_some(self.anatomy_cache.as_ref().map(|c| &c.1))
                .flatten(),
            attached: self.attached_cache.as_ref().map_or(&empty, |c| &c.1),
            baselines: (baselines == Baselines::On)
                .then_some(self.baseline_cache.as_ref().map(|c| &c.1))
                .flatten(),
            camera: view.camera(),
        };
        let adapter = gfx.ctx.summary().to_string();
        let status = Status {
            title: &self.scene.title,
            adapter: &adapter,
            frame: self.frame,
            frames: self.scene.frames,
            time: self.scene.time_of(self.frame),
            playing: self.playing,
            frame_ms: self.frame_ms,
            fps: if self.frame_ms > 0.0 {
                1e3 / self.frame_ms
            } else {
                0.0
            },
            deform_ms: self.deform_ms,
            draw_ms: self.draw_ms,
            anatomy: self.anatomy,
            baselines,
            help: self.help,
        };
        let window = gfx.window.clone();
        let prepared = gfx.overlay.prepare(
            &window,
            &gfx.ctx.device,
            &gfx.ctx.queue,
            gfx.size(),
            &status,
        );
        let result = gfx.frame(&self.scene, &panels, &prepared, capture);
        gfx.overlay.finish(prepared);
        let (outcome, picture) = result?;
        self.draw_ms = 1e3 * started.elapsed().as_secs_f64();
        if outcome == Outcome::NotNow {
            return Ok(());
        }
        self.last = Some(now);
        self.drawn += 1;
        if let (Some(image), Some(path)) = (picture, &self.args.screenshot) {
            gfx::save(path, &image, self.args.overwrite.force)?;
            self.saved = true;
            eprintln!(
                "sinew: view: {} ({} x {}, frame {} of {}, {})",
                path.display(),
                image.width(),
                image.height(),
                self.frame + 1,
                self.scene.frames,
                gfx.capture_source()
            );
        }
        if due {
            event_loop.exit();
        }
        Ok(())
    }

    /// The view's own handling of a window event egui did not take.
    fn handle(&mut self, event_loop: &ActiveEventLoop, event: &WindowEvent) {
        let height = self.gfx.as_ref().map_or(1, |g| g.size()[1]);
        match event {
            WindowEvent::KeyboardInput { event, .. } if event.state == ElementState::Pressed => {
                if let Some(action) = Action::from_key(&event.logical_key) {
                    self.act(action, event_loop);
                }
            }
            WindowEvent::MouseInput { state, button, .. } => {
                let down = *state == ElementState::Pressed;
                match button {
                    MouseButton::Left => self.mouse.orbit = down,
                    MouseButton::Right | MouseButton::Middle => self.mouse.pan = down,
                    _ => {}
                }
            }
            WindowEvent::CursorMoved { position, .. } => {
                let at = (position.x, position.y);
                if let (Some(from), Some(orbit)) = (self.mouse.at, self.orbit.as_mut()) {
                    let (dx, dy) = ((at.0 - from.0) as f32, (at.1 - from.1) as f32);
                    if self.mouse.orbit {
                        orbit.rotate(dx, dy);
                    } else if self.mouse.pan {
                        orbit.pan(dx, dy, height);
                    }
                }
                self.mouse.at = Some(at);
            }
            WindowEvent::CursorLeft { .. } => self.mouse.at = None,
            WindowEvent::MouseWheel { delta, .. } => {
                let notches = match delta {
                    MouseScrollDelta::LineDelta(_, y) => *y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                if let Some(orbit) = self.orbit.as_mut() {
                    orbit.zoom(notches);
                }
            }
            _ => {}
        }
    }
}

impl ApplicationHandler for App<'_> {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.gfx.is_none() {
            if let Err(e) = self.open(event_loop) {
                self.fail(event_loop, e);
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        match &event {
            WindowEvent::CloseRequested => {
                event_loop.exit();
                return;
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.redraw(event_loop) {
                    self.fail(event_loop, e);
                }
                return;
            }
            WindowEvent::Resized(size) => {
                if let Some(gfx) = self.gfx.as_mut() {
                    if let Err(e) = gfx.resize(size.width, size.height) {
                        self.fail(event_loop, e);
                        return;
                    }
                }
            }
            _ => {}
        }
        let consumed = match self.gfx.as_mut() {
            Some(gfx) => {
                let window = gfx.window.clone();
                gfx.overlay.on_event(&window, &event)
            }
            None => false,
        };
        if !consumed {
            self.handle(event_loop, &event);
        }
        if let Some(gfx) = &self.gfx {
            gfx.window.request_redraw();
        }
    }

    fn about_to_wait(&mut self, _: &ActiveEventLoop) {
        // Playing (or scripted), draw again as soon as the last frame is out; paused, only
        // events redraw.
        if self.playing || self.scripted.is_some() {
            if let Some(gfx) = &self.gfx {
                gfx.window.request_redraw();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_and_bad_ones_are_named() {
        assert_eq!(parse_size("480x360").unwrap(), [480, 360]);
        assert_eq!(parse_size(" 960 X 600 ").unwrap(), [960, 600]);
        for bad in ["480", "0x360", "480x", "axb", "100000x10"] {
            let e = parse_size(bad).unwrap_err().to_string();
            assert!(e.contains("--size"), "{bad}: {e}");
        }
    }
}
