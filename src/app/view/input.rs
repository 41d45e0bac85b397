//! What the mouse and the keys do in `sinew view`.
//!
//! The camera orbits a point: it is held as a target, a distance and two angles (yaw about +Y,
//! pitch above the horizon), so dragging turns it around the character without ever rolling,
//! the wheel moves it along its line of sight (a fixed fraction per notch: zooming feels the
//! same near and far), and panning slides the target in the picture's plane by the amount the
//! pointer moved at the target's depth (the point under the pointer stays under it). It starts
//! as [`Camera::framing_points`] frames the whole clip, so nothing leaves the picture while it
//! plays, and `R` goes back there.
//!
//! Keys are [`Action`]s; `--keys` presses the same actions from a string, so a script or a
//! test drives the view without a user ([`Action::from_char`]).

use glam::Vec3;

use crate::render::Camera;

/// Something a key asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Action {
    /// Space.
    PlayPause,
    /// Right arrow: one frame on (pauses).
    StepForward,
    /// Left arrow: one frame back (pauses).
    StepBack,
    /// `A`: the anatomy under a translucent skin, or the skin alone.
    ToggleAnatomy,
    /// `B`: LBS and DQS beside sinew (glTF input only).
    ToggleBaselines,
    /// `R`: the camera as it started.
    ResetCamera,
    /// `H`: hide or show the text on screen.
    ToggleOverlay,
    /// `Q` or Escape.
    Quit,
}

impl Action {
    /// The action of `--keys` character `c`: the key's letter (`a`, `b`, `r`, `h`, `q`),
    /// a space, and `>` / `<` for the right and left arrows. Case does not matter.
    pub fn from_char(c: char) -> Option<Action> {
        Some(match c.to_ascii_lowercase() {
            ' ' => Action::PlayPause,
            '>' => Action::StepForward,
            '<' => Action::StepBack,
            'a' => Action::ToggleAnatomy,
            'b' => Action::ToggleBaselines,
            'r' => Action::ResetCamera,
            'h' => Action::ToggleOverlay,
            'q' => Action::Quit,
            _ => return None,
        })
    }

    /// The action of a key pressed in the window.
    pub fn from_key(key: &winit::keyboard::Key) -> Option<Action> {
        use winit::keyboard::{Key, NamedKey};
        match key {
            Key::Named(NamedKey::Space) => Some(Action::PlayPause),
            Key::Named(NamedKey::ArrowRight) => Some(Action::StepForward),
            Key::Named(NamedKey::ArrowLeft) => Some(Action::StepBack),
            Key::Named(NamedKey::Escape) => Some(Action::Quit),
            Key::Character(s) => s
                .chars()
                .next()
                .filter(|c| *c != ' ')
                .and_then(Action::from_char),
            _ => None,
        }
    }
}

/// `--keys`: every character an action, in order; an unknown one is bad input, named.
pub fn parse_keys(keys: &str) -> crate::Result<Vec<Action>> {
    keys.chars()
        .map(|c| {
            Action::from_char(c).ok_or_else(|| {
                crate::Error::input(
                    "--keys",
                    format!(
                        "{c:?} is not a key of the view; use a (anatomy), b (sinew | LBS | DQS side by side), \
                         space (play/pause), > and < (step), r (reset camera), h (key help), q (quit)"
                    ),
                )
            })
        })
        .collect()
}

/// The orbiting camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orbit {
    /// The world point orbited and looked at; panning slides it in the view plane.
    pub target: Vec3,
    /// From the target to the eye, world units; zooming scales it, within [1e-4, 1e6].
    pub distance: f32,
    /// Radians about +Y, 0 looking from +Z toward -Z.
    pub yaw: f32,
    /// Radians above the horizon, kept inside ±[`Orbit::MAX_PITCH`].
    pub pitch: f32,
    /// Full vertical field of view, radians, kept from the camera it started as.
    pub fov_y: f32,
    /// The camera it started as, for `R`; its near and far planes scale with the distance.
    home: Camera,
}

impl Orbit {
    /// Short of straight up or down, where yaw would lose its meaning.
    pub const MAX_PITCH: f32 = 1.5;
    /// Radians of turn per pixel dragged.
    pub const TURN_PER_PIXEL: f32 = 0.008;
    /// Distance factor per wheel notch.
    pub const ZOOM_PER_NOTCH: f32 = 0.9;

    /// The orbit that reproduces `camera` (its eye, target and field of view).
    pub fn from_camera(camera: &Camera) -> Orbit {
        let back = camera.eye - camera.target;
        let distance = back.length().max(1e-6);
        let d = back / distance;
        Orbit {
            target: camera.target,
            distance,
            yaw: d.x.atan2(d.z),
            pitch: d.y.clamp(-1.0, 1.0).asin(),
            fov_y: camera.fov_y,
            home: *camera,
        }
    }

    /// Back to the camera it started as.
    pub fn reset(&mut self) {
        *self = Orbit::from_camera(&self.home);
    }

    /// Unit vector from the target toward the eye.
    fn back(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        Vec3::new(cp * sy, sp, cp * cy)
    }

    /// The camera this orbit looks through, its clip planes scaled from the home camera's
    /// by the distance (so zooming never clips the character).
    pub fn camera(&self) -> Camera {
        let home_distance = (self.home.eye - self.home.target).length().max(1e-6);
        let k = self.distance / home_distance;
        Camera::look_at(
            self.target + self.back() * self.distance,
            self.target,
            Vec3::Y,
            self.fov_y,
            self.home.near * k,
            self.home.far * k.max(1.0),
        )
    }

    /// Dragging by `(dx, dy)` pixels turns the camera around the target.
    pub fn rotate(&mut self, dx: f32, dy: f32) {
        self.yaw -= dx * Orbit::TURN_PER_PIXEL;
        self.pitch =
            (self.pitch + dy * Orbit::TURN_PER_PIXEL).clamp(-Orbit::MAX_PITCH, Orbit::MAX_PITCH);
    }

    /// `notches` of the wheel (positive: closer).
    pub fn zoom(&mut self, notches: f32) {
        let factor = Orbit::ZOOM_PER_NOTCH.powf(notches.clamp(-20.0, 20.0));
        self.distance = (self.distance * factor).clamp(1e-4, 1e6);
    }

    /// Dragging by `(dx, dy)` pixels in a picture `height` pixels tall slides the target so the
    /// point under the pointer follows it.
    pub fn pan(&mut self, dx: f32, dy: f32, height: u32) {
        let camera = self.camera();
        let (right, up, _) = camera.axes();
        let per_pixel = self.distance / camera.focal_pixels(height.max(1));
        self.target += (-right * dx + up * dy) * per_pixel;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_orbit_reproduces_its_camera_and_turns_without_rolling() {
        let start = Camera::framing(Vec3::splat(-1.0), Vec3::ONE, Camera::THREE_QUARTER, 1.5);
        let mut orbit = Orbit::from_camera(&start);
        let c = orbit.camera();
        assert!((c.eye - start.eye).length() < 1e-4 * orbit.distance);
        orbit.rotate(100.0, 1e6);
        assert!(orbit.pitch <= Orbit::MAX_PITCH);
        assert!((orbit.camera().eye - orbit.target).length() - orbit.distance < 1e-3);
        let d = orbit.distance;
        orbit.zoom(1.0);
        assert!((orbit.distance - d * Orbit::ZOOM_PER_NOTCH).abs() < 1e-5 * d);
        orbit.pan(10.0, 0.0, 480);
        orbit.reset();
        assert!((orbit.camera().eye - start.eye).length() < 1e-4 * orbit.distance);
    }

    #[test]
    fn keys_parse_and_unknown_ones_are_named() {
        assert_eq!(
            parse_keys("ab <>").unwrap(),
            [
                Action::ToggleAnatomy,
                Action::ToggleBaselines,
                Action::PlayPause,
                Action::StepBack,
                Action::StepForward
            ]
        );
        let e = parse_keys("az").unwrap_err().to_string();
        assert!(e.contains("--keys") && e.contains("'z'"), "{e}");
    }
}
