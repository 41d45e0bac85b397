//! Helpers shared by the render tests: the one GPU device, the picture size, an icosphere
//! and exact spheres to draw, the analytic silhouette of a sphere, coverage counting, and
//! keeping pictures to look at.

use std::path::PathBuf;
use std::sync::OnceLock;

use glam::Vec3;
use image::{Rgba, RgbaImage};
use sinew::gpu::GpuContext;
use sinew::render::{self, Camera};

pub(crate) const W: u32 = 320;
pub(crate) const H: u32 = 240;

/// One device for the whole binary; a missing adapter fails every test that needs one.
pub(crate) fn ctx() -> &'static GpuContext {
    static CTX: OnceLock<GpuContext> = OnceLock::new();
    CTX.get_or_init(|| {
        let ctx =
            GpuContext::new().unwrap_or_else(|e| panic!("render tests need a GPU adapter: {e}"));
        eprintln!("adapter: {} ({:?})", ctx.summary(), ctx.info);
        ctx
    })
}

/// Icosphere: an icosahedron, each triangle split in four `level` times, vertices pushed onto
/// the unit sphere. Counter-clockwise from outside.
pub(crate) fn icosphere(level: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let (mut v, mut f) = sinew::testgen::icosahedron();
    for _ in 0..level {
        let mut mid = std::collections::HashMap::new();
        let mut next = Vec::with_capacity(4 * f.len());
        for [a, b, c] in f {
            let mut m = |i: u32, j: u32| {
                *mid.entry((i.min(j), i.max(j))).or_insert_with(|| {
                    v.push(((v[i as usize] + v[j as usize]) * 0.5).normalize());
                    (v.len() - 1) as u32
                })
            };
            let (ab, bc, ca) = (m(a, b), m(b, c), m(c, a));
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        f = next;
    }
    (v, f)
}

/// Positions, normals (vec4 streams) and triangles.
pub(crate) type Streams = (Vec<[f32; 4]>, Vec<[f32; 4]>, Vec<[u32; 3]>);

/// A sphere of radius `r` at `c` with its exact normals.
pub(crate) fn sphere(c: Vec3, r: f32) -> Streams {
    let (v, f) = icosphere(4);
    (
        v.iter()
            .map(|&p| (c + r * p).extend(1.0).to_array())
            .collect(),
        v.iter().map(|p| p.extend(0.0).to_array()).collect(),
        f,
    )
}

/// With `SINEW_TEST_PICTURES=DIR` set, the pictures a test draws are written there to look at.
pub(crate) fn keep(name: &str, img: &RgbaImage) {
    if let Some(dir) = std::env::var_os("SINEW_TEST_PICTURES") {
        render::write_png(&PathBuf::from(dir).join(format!("{name}.png")), img).unwrap();
    }
}

pub(crate) fn is_background(p: &Rgba<u8>, bg: [u8; 3]) -> bool {
    (0..3).all(|k| (p[k] as i32 - bg[k] as i32).abs() <= 1)
}

/// Covered pixel count and centroid (pixel centers at +0.5).
pub(crate) fn coverage(img: &RgbaImage, bg: [u8; 3]) -> (f64, f64, f64) {
    let (mut n, mut sx, mut sy) = (0.0, 0.0, 0.0);
    for (x, y, p) in img.enumerate_pixels() {
        if !is_background(p, bg) {
            n += 1.0;
            sx += x as f64 + 0.5;
            sy += y as f64 + 0.5;
        }
    }
    (n, sx / n.max(1.0), sy / n.max(1.0))
}

/// The analytic silhouette of a sphere (center `c`, radius `r`) for `camera` in a W x H
/// picture: the cone of sight lines tangent to the sphere (half-angle a, sin a = r/d) around
/// the axis to its center (at angle θ from the view axis) cuts the image plane at focal length
/// f in an ellipse of semi-axes f sin a cos a / A and f sin a / sqrt(A), A = cos²a − sin²θ,
/// centered f sin θ cos θ / A from the principal point toward the sphere.
pub(crate) fn ellipse(camera: &Camera, c: Vec3, r: f32) -> (f64, f64, f64) {
    let (right, up, forward) = camera.axes();
    let to = (c - camera.eye).as_dvec3();
    let d = to.length();
    let (sa, ca) = (r as f64 / d, (1.0 - (r as f64 / d).powi(2)).sqrt());
    let cos_t = to.dot(forward.as_dvec3()) / d;
    let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
    let a = ca * ca - sin_t * sin_t;
    let f = camera.focal_pixels(H) as f64;
    let area = std::f64::consts::PI * f * f * sa * sa * ca / a.powf(1.5);
    let offset = f * sin_t * cos_t / a;
    let radial = glam::DVec2::new(to.dot(right.as_dvec3()), to.dot(up.as_dvec3()));
    let dir = if radial.length() > 0.0 {
        radial / radial.length()
    } else {
        glam::DVec2::ZERO
    };
    (
        area,
        W as f64 / 2.0 + offset * dir.x,
        H as f64 / 2.0 - offset * dir.y,
    )
}

pub(crate) fn camera_looking_down_z() -> Camera {
    Camera::look_at(
        Vec3::new(0.0, 0.0, 6.0),
        Vec3::ZERO,
        Vec3::Y,
        35f32.to_radians(),
        0.5,
        20.0,
    )
}
