//! The camera and the light of the pictures.
//!
//! A pinhole camera: an eye, a point it looks at, an up direction and a vertical field of view.
//! The projection is wgpu's (right-handed view space looking down -Z, depth in [0, 1]); the
//! aspect ratio is the render target's, applied when drawing, so one camera serves any size.
//!
//! [`Camera::framing_points`] fits a set of points (a skin's vertices; [`Camera::framing`] a
//! box's corners): it looks at them from a given direction, centered in the picture, and
//! backs off just far enough that every point falls inside the picture, with a margin.
//! The light is fixed to the camera ([`Shading::key_light`] is in camera space), so a mesh is lit
//! the same way from any viewpoint.

use glam::{Mat4, Vec2, Vec3, Vec4};

/// A pinhole camera. `fov_y` is the full vertical field of view in radians.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Where the camera is, in world (skin) units; two-sided parts turn their normals toward it.
    pub eye: Vec3,
    /// The world point it looks at, drawn at the picture's center.
    pub target: Vec3,
    /// Which way is up in the picture; need not be orthogonal to the view direction.
    pub up: Vec3,
    /// Full vertical field of view, radians; the horizontal one follows from the aspect ratio.
    pub fov_y: f32,
    /// Distance from the eye to the near clip plane (depth 0), world units, > 0.
    pub near: f32,
    /// Distance from the eye to the far clip plane (depth 1), world units, > `near`.
    pub far: f32,
}

impl Camera {
    /// A 3/4 side view of an animal whose body runs along +Z with +Y up (the built-in creature):
    /// from its left (+X), a little above and a little in front. The direction from the subject
    /// toward the eye.
    pub const THREE_QUARTER: Vec3 = Vec3::new(1.0, 0.4, 0.75);

    /// Vertical field of view of [`Camera::framing`]: a long lens, little perspective distortion.
    pub const FOV_Y_DEG: f32 = 30.0;

    /// Fraction of the half-picture that [`Camera::framing`] fills (the rest is margin).
    pub const FILL: f32 = 0.92;

    /// A camera at `eye` looking at `target`. `up` need not be orthogonal to the view direction;
    /// when it is (nearly) parallel to it, another up is chosen.
    pub fn look_at(eye: Vec3, target: Vec3, up: Vec3, fov_y: f32, near: f32, far: f32) -> Camera {
        Camera {
            eye,
            target,
            up,
            fov_y,
            near,
            far,
        }
    }

    /// Fits the box `[lo, hi]` in a picture of `aspect = width / height`, seen from
    /// `view_dir` (the direction from the box toward the eye; e.g. [`Camera::THREE_QUARTER`]):
    /// [`Camera::framing_points`] of its eight corners. A non-finite or empty box falls back to
    /// [-1, 1]^3 rather than producing a camera full of NaNs.
    pub fn framing(lo: Vec3, hi: Vec3, view_dir: Vec3, aspect: f32) -> Camera {
        let (lo, hi) = if lo.is_finite() && hi.is_finite() && lo.cmple(hi).all() {
            (lo, hi)
        } else {
            (Vec3::splat(-1.0), Vec3::splat(1.0))
        };
        let corners: Vec<Vec3> = (0..8)
            .map(|i| {
                Vec3::new(
                    if i & 1 == 0 { lo.x } else { hi.x },
                    if i & 2 == 0 { lo.y } else { hi.y },
                    if i & 4 == 0 { lo.z } else { hi.z },
                )
            })
            .collect();
        Camera::framing_points(&corners, view_dir, aspect)
    }

    /// Fits `points` (e.g. a skin's vertices: a tighter fit than their box) in a picture of
    /// `aspect = width / height`, seen from `view_dir` (from the subject toward the eye): the
    /// nearest eye from which every point lies within [`Camera::FILL`] of the picture's
    /// half-width and half-height, with the subject centered in the picture. Non-finite points
    /// are ignored; none at all, a zero direction or a bad aspect fall back to sane defaults.
    pub fn framing_points(points: &[Vec3], view_dir: Vec3, aspect: f32) -> Camera {
        let dir = view_dir
            .try_normalize()
            .filter(|d| d.is_finite())
            .unwrap_or(Camera::THREE_QUARTER.normalize());
        let aspect = if aspect.is_finite() && aspect > 0.0 {
            aspect
        } else {
            1.0
        };
        let finite = || points.iter().copied().filter(|p| p.is_finite());
        let (lo, hi) = finite()
            .fold(None, |acc: Option<(Vec3, Vec3)>, p| match acc {
                None => Some((p, p)),
                Some((lo, hi)) => Some((lo.min(p), hi.max(p))),
            })
            .unwrap_or((Vec3::splat(-1.0), Vec3::splat(1.0)));
        let radius = ((hi - lo) * 0.5)
            .length()
            .max(1e-6 * ((lo + hi) * 0.5).length())
            .max(f32::MIN_POSITIVE.sqrt());
        let fov_y = Camera::FOV_Y_DEG.to_radians();
        let (right, up, _) = basis(dir, Vec3::Y);
        let tan_y = (fov_y * 0.5).tan() * Camera::FILL;
        let tan_x = tan_y * aspect;

        // With the eye at `target + d dir`, a point at offset (x, y, z) from the target in the
        // camera basis (z toward the eye) lies at depth d - z; it is inside the picture when
        // |x| <= tan_x (d - z) and |y| <= tan_y (d - z). `fit` is the smallest such d over all
        // points, and the extent of z (nearest, farthest) for the clip planes.
        let fit = |target: Vec3| {
            let mut d: f32 = 0.0;
            let (mut z_near, mut z_far) = (f32::MIN, f32::MAX);
            for p in finite() {
                let rel = p - target;
                let (x, y, z) = (rel.dot(right), rel.dot(up), rel.dot(dir));
                d = d.max(z + x.abs() / tan_x).max(z + y.abs() / tan_y);
                z_near = z_near.max(z);
                z_far = z_far.min(z);
            }
            // Keep the eye clear of the subject along the view direction too (seen end-on).
            (d.max(z_near + 0.05 * radius), z_near, z_far)
        };
        // Start at the box center, then move the target sideways to the middle of what the
        // picture shows, so the margins balance; the projection is not linear, so twice.
        let mut target = (lo + hi) * 0.5;
        for _ in 0..2 {
            let (d, _, _) = fit(target);
            let (mut u, mut v) = ((f32::MAX, f32::MIN), (f32::MAX, f32::MIN));
            for p in finite() {
                let rel = p - target;
                let depth = (d - rel.dot(dir)).max(1e-6 * d);
                let (x, y) = (rel.dot(right) / depth, rel.dot(up) / depth);
                u = (u.0.min(x), u.1.max(x));
                v = (v.0.min(y), v.1.max(y));
            }
            target += (right * (u.0 + u.1) * 0.5 + up * (v.0 + v.1) * 0.5) * d;
        }
        let (distance, z_near, z_far) = fit(target);
        let near = ((distance - z_near) * 0.5).max(distance * 1e-3);
        let far = (distance - z_far) * 1.5 + radius;
        Camera {
            eye: target + dir * distance,
            target,
            up: Vec3::Y,
            fov_y,
            near,
            far,
        }
    }

    /// Unit vectors of the camera: (right, true up, forward = from the eye toward the target).
    pub fn axes(&self) -> (Vec3, Vec3, Vec3) {
        let back = (self.eye - self.target).try_normalize().unwrap_or(Vec3::Z);
        let (right, up, back) = basis(back, self.up);
        (right, up, -back)
    }

    /// World -> view space (right-handed, looking down -Z): the rows are the camera's axes.
    pub fn view(&self) -> Mat4 {
        let (r, u, f) = self.axes();
        let b = -f;
        let e = self.eye;
        Mat4::from_cols(
            Vec4::new(r.x, u.x, b.x, 0.0),
            Vec4::new(r.y, u.y, b.y, 0.0),
            Vec4::new(r.z, u.z, b.z, 0.0),
            Vec4::new(-r.dot(e), -u.dot(e), -b.dot(e), 1.0),
        )
    }

    /// View -> clip space for a picture of `aspect = width / height`: perspective, with view
    /// depth `-near` mapped to 0 and `-far` to 1 (wgpu's depth range).
    pub fn projection(&self, aspect: f32) -> Mat4 {
        let f = 1.0 / (0.5 * self.fov_y).tan();
        let (n, fa) = (self.near, self.far);
        Mat4::from_cols(
            Vec4::new(f / aspect, 0.0, 0.0, 0.0),
            Vec4::new(0.0, f, 0.0, 0.0),
            Vec4::new(0.0, 0.0, fa / (n - fa), -1.0),
            Vec4::new(0.0, 0.0, n * fa / (n - fa), 0.0),
        )
    }

    /// [`Camera::projection`] times [`Camera::view`]: world to clip space, the shaders' matrix.
    pub fn view_projection(&self, aspect: f32) -> Mat4 {
        self.projection(aspect) * self.view()
    }

    /// The focal length in pixels of a picture `height` pixels tall: a point at depth `z` in
    /// front of the eye and `h` above the view axis lands `focal * h / z` pixels above the center.
    pub fn focal_pixels(&self, height: u32) -> f32 {
        0.5 * height as f32 / (0.5 * self.fov_y).tan()
    }

    /// Where `p` lands in a `width` x `height` picture, in pixels (x right, y down, the
    /// picture's top-left corner at (0, 0)); `None` behind the eye.
    pub fn project(&self, p: Vec3, width: u32, height: u32) -> Option<Vec2> {
        let clip = self.view_projection(width as f32 / height as f32) * p.extend(1.0);
        (clip.w > 0.0).then(|| {
            let ndc = Vec2::new(clip.x, clip.y) / clip.w;
            Vec2::new(
                (ndc.x + 1.0) * 0.5 * width as f32,
                (1.0 - ndc.y) * 0.5 * height as f32,
            )
        })
    }
}

/// How surfaces are lit: one directional key light fixed to the camera, plus ambient.
/// A surface of base colour `c` and unit normal `n` is drawn as
/// `c * (ambient + (1 - ambient) * max(0, n · l))` in linear colour, `l` toward the light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shading {
    /// Direction toward the light in camera space: x right, y up, z back toward the viewer.
    pub key_light: Vec3,
    /// Fraction of the base colour that every surface gets regardless of the light, in [0, 1].
    pub ambient: f32,
}

impl Default for Shading {
    /// A key light over the viewer's left shoulder, so the side facing the camera is lit and
    /// the far side falls into shade.
    fn default() -> Shading {
        Shading {
            key_light: Vec3::new(-0.45, 0.6, 0.65),
            ambient: 0.18,
        }
    }
}

impl Shading {
    /// The unit vector toward the light in world space, for `camera`.
    pub fn light_world(&self, camera: &Camera) -> Vec3 {
        let (right, up, forward) = camera.axes();
        (right * self.key_light.x + up * self.key_light.y - forward * self.key_light.z)
            .try_normalize()
            .unwrap_or(-forward)
    }

    /// The linear intensity factor for a unit normal `n`: `ambient + (1 - ambient) max(0, n · l)`.
    pub fn intensity(&self, camera: &Camera, n: Vec3) -> f32 {
        let a = self.ambient.clamp(0.0, 1.0);
        a + (1.0 - a) * n.dot(self.light_world(camera)).max(0.0)
    }
}

/// An orthonormal right-handed basis (right, up, back) with `back` along `back_dir` and `up`
/// as close to `up_hint` as it can be; a hint parallel to `back` is replaced by +Z or +X.
fn basis(back_dir: Vec3, up_hint: Vec3) -> (Vec3, Vec3, Vec3) {
    let back = back_dir.normalize();
    let hint = [up_hint, Vec3::Z, Vec3::X]
        .into_iter()
        .find(|h| h.cross(back).length_squared() > 1e-6 * h.length_squared().max(1e-30))
        .unwrap_or(Vec3::Y);
    let right = hint.cross(back).normalize();
    let up = back.cross(right);
    (right, up, back)
}
