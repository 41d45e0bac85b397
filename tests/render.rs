//! Headless pictures, checked against geometry rather than against stored images: a sphere's
//! silhouette has the area and center of the ellipse that the cone of sight lines tangent to
//! it cuts from the image plane; its shading is Lambert's law evaluated at the true sphere
//! normal of each pixel's sight line; the anatomy view of a hand-built leg shows its tissues
//! in their colours, the skin-only view of the same scene none of them. The GPU tests run on
//! whatever adapter the environment names (lavapipe here) and fail without one.

mod common;

use common::pixels::{count, is_bone, is_muscle, is_stuffing};

use std::path::PathBuf;
use std::sync::OnceLock;

use glam::{Affine3A, Quat, Vec3};
use image::{AnimationDecoder, Rgba, RgbaImage};
use sinew::body::muscle::{drawn_mesh, enclosed_volume};
use sinew::body::{Body, Ellipsoid, Muscle, Pose, Rigid, RigidShape, TissueKind};
use sinew::gpu::GpuContext;
use sinew::layout::SliceFrame;
use sinew::model::{FrameInput, PackedMuscles};
use sinew::render::pipeline::{DrawUniform, SHADED_WGSL};
use sinew::render::{
    self, linear_to_srgb, srgb_to_linear, AnatomyMeshes, Camera, PartKind, Renderer, SkinMesh,
};

const W: u32 = 320;
const H: u32 = 240;

/// One device for the whole binary; a missing adapter fails every test that needs one.
fn ctx() -> &'static GpuContext {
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
fn icosphere(level: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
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
type Streams = (Vec<[f32; 4]>, Vec<[f32; 4]>, Vec<[u32; 3]>);

/// A sphere of radius `r` at `c` with its exact normals.
fn sphere(c: Vec3, r: f32) -> Streams {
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
fn keep(name: &str, img: &RgbaImage) {
    if let Some(dir) = std::env::var_os("SINEW_TEST_PICTURES") {
        render::write_png(&PathBuf::from(dir).join(format!("{name}.png")), img).unwrap();
    }
}

fn is_background(p: &Rgba<u8>, bg: [u8; 3]) -> bool {
    (0..3).all(|k| (p[k] as i32 - bg[k] as i32).abs() <= 1)
}

/// Covered pixel count and centroid (pixel centers at +0.5).
fn coverage(img: &RgbaImage, bg: [u8; 3]) -> (f64, f64, f64) {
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
fn ellipse(camera: &Camera, c: Vec3, r: f32) -> (f64, f64, f64) {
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

fn camera_looking_down_z() -> Camera {
    Camera::look_at(
        Vec3::new(0.0, 0.0, 6.0),
        Vec3::ZERO,
        Vec3::Y,
        35f32.to_radians(),
        0.5,
        20.0,
    )
}

#[test]
fn shader_validates_and_its_uniform_matches_the_rust_twin() {
    let module = naga::front::wgsl::parse_str(SHADED_WGSL)
        .unwrap_or_else(|e| panic!("shaded.wgsl: {}", e.emit_to_string(SHADED_WGSL)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("shaded.wgsl: {}", e.emit_to_string(SHADED_WGSL)));
    let (span, members) = module
        .types
        .iter()
        .find_map(|(_, ty)| match (&ty.name, &ty.inner) {
            (Some(n), naga::TypeInner::Struct { members, span }) if n == "DrawUniform" => Some((
                *span,
                members
                    .iter()
                    .map(|m| (m.name.clone().unwrap(), m.offset))
                    .collect::<Vec<_>>(),
            )),
            _ => None,
        })
        .expect("struct DrawUniform (the Rust twin's name)");
    use std::mem::offset_of;
    assert_eq!(span as usize, std::mem::size_of::<DrawUniform>());
    let rust = [
        ("view_proj", offset_of!(DrawUniform, view_proj)),
        ("eye", offset_of!(DrawUniform, eye)),
        ("light", offset_of!(DrawUniform, light)),
        ("color", offset_of!(DrawUniform, color)),
        ("flags", offset_of!(DrawUniform, flags)),
    ];
    assert_eq!(
        members,
        rust.iter()
            .map(|(n, o)| (n.to_string(), *o as u32))
            .collect::<Vec<_>>()
    );
}

/// The heat ramp's colours, written in WGSL and in Rust, are the same numbers bit for bit.
#[test]
fn heat_colours_of_both_twins_agree() {
    let module = naga::front::wgsl::parse_str(SHADED_WGSL)
        .unwrap_or_else(|e| panic!("shaded.wgsl: {}", e.emit_to_string(SHADED_WGSL)));
    let literal = |h: naga::Handle<naga::Expression>| match module.global_expressions[h] {
        naga::Expression::Literal(naga::Literal::F32(v)) => v,
        ref other => panic!("shaded.wgsl: a heat colour component is not an f32: {other:?}"),
    };
    for (name, rust) in [
        ("HEAT_COLD", sinew::render::HEAT_COLD),
        ("HEAT_WARM", sinew::render::HEAT_WARM),
        ("HEAT_HOT", sinew::render::HEAT_HOT),
    ] {
        let (_, constant) = module
            .constants
            .iter()
            .find(|(_, c)| c.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("shaded.wgsl has no constant {name}"));
        let wgsl: Vec<f32> = match &module.global_expressions[constant.init] {
            naga::Expression::Compose { components, .. } => {
                components.iter().map(|&c| literal(c)).collect()
            }
            other => panic!("shaded.wgsl: {name} is not a vec3 literal: {other:?}"),
        };
        assert_eq!(
            wgsl.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            rust.map(f32::to_bits).to_vec(),
            "{name}: WGSL {wgsl:?}, Rust {rust:?}"
        );
    }
}

#[test]
fn framing_fits_every_corner_with_the_margin_and_no_more() {
    let boxes = [
        (Vec3::new(-1.0, 0.0, -2.0), Vec3::new(1.0, 1.5, 2.5)),
        (Vec3::new(10.0, 10.0, 10.0), Vec3::new(10.2, 10.1, 13.0)),
        (Vec3::new(-0.01, -0.01, -0.01), Vec3::new(0.01, 0.01, 0.01)),
    ];
    let dirs = [
        Camera::THREE_QUARTER,
        Vec3::X,
        Vec3::Y,
        Vec3::new(0.0, 0.0, -1.0),
        Vec3::new(-1.0, 2.0, 0.3),
    ];
    for (lo, hi) in boxes {
        for dir in dirs {
            for aspect in [4.0 / 3.0, 1.0, 0.5, 2.5] {
                let cam = Camera::framing(lo, hi, dir, aspect);
                let vp = cam.view_projection(aspect);
                let mut widest: f32 = 0.0;
                for i in 0..8 {
                    let p = Vec3::new(
                        if i & 1 == 0 { lo.x } else { hi.x },
                        if i & 2 == 0 { lo.y } else { hi.y },
                        if i & 4 == 0 { lo.z } else { hi.z },
                    );
                    let clip = vp * p.extend(1.0);
                    let ndc = clip.truncate() / clip.w;
                    assert!(
                        clip.w > 0.0 && ndc.z > 0.0 && ndc.z < 1.0,
                        "{lo} {hi} {dir} {aspect}: corner {p} outside the depth range ({ndc})"
                    );
                    widest = widest.max(ndc.x.abs()).max(ndc.y.abs());
                }
                // The binding corner sits exactly at the margin; none is outside it.
                assert!(
                    (widest - Camera::FILL).abs() < 2e-4,
                    "{lo} {hi} {dir} {aspect}: widest corner at {widest}"
                );
            }
        }
    }
    // Garbage in: a sane camera out.
    let cam = Camera::framing(Vec3::splat(f32::NAN), Vec3::ONE, Vec3::ZERO, 0.0);
    assert!(cam.eye.is_finite() && cam.near > 0.0 && cam.far > cam.near);
}

#[test]
fn framing_points_centers_the_subject_and_touches_the_margin() {
    let mut rng = sinew::math::SplitMix64(7);
    // An elongated, off-center cloud (a creature-like shape: long in z, low in y).
    let points: Vec<Vec3> = (0..2000)
        .map(|_| Vec3::new(3.0, 1.0, 0.5) + rng.in_unit_ball() * Vec3::new(0.4, 0.6, 1.5))
        .collect();
    for dir in [Camera::THREE_QUARTER, Vec3::X, Vec3::new(-0.3, 1.0, 0.2)] {
        for aspect in [4.0 / 3.0, 0.6] {
            let cam = Camera::framing_points(&points, dir, aspect);
            let vp = cam.view_projection(aspect);
            let (mut x, mut y) = ((f32::MAX, f32::MIN), (f32::MAX, f32::MIN));
            for p in &points {
                let c = vp * p.extend(1.0);
                let n = c.truncate() / c.w;
                assert!(c.w > 0.0 && n.z > 0.0 && n.z < 1.0);
                x = (x.0.min(n.x), x.1.max(n.x));
                y = (y.0.min(n.y), y.1.max(n.y));
            }
            let widest = [-x.0, x.1, -y.0, y.1].into_iter().fold(f32::MIN, f32::max);
            eprintln!(
                "framing {dir} {aspect}: x [{:.4}, {:.4}] y [{:.4}, {:.4}]",
                x.0, x.1, y.0, y.1
            );
            assert!(
                (widest - Camera::FILL).abs() < 2e-4,
                "widest point at {widest}"
            );
            // Centered: the margins on opposite sides balance.
            assert!(
                (x.0 + x.1).abs() < 0.01 && (y.0 + y.1).abs() < 0.01,
                "x {x:?} y {y:?}"
            );
        }
    }
}

#[test]
fn multisampled_edges_cover_fractional_pixels_summing_to_the_area() {
    let mut r = Renderer::new(ctx(), W, H).unwrap();
    assert_eq!(r.samples(), 4);
    r.camera = camera_looking_down_z();
    // Flat colour (all ambient), dark on the light ground: a pixel's linear intensity is the
    // covered fraction's blend of the two.
    r.shading.ambient = 1.0;
    r.palette.skin = [20, 20, 20];
    let (c, radius) = (Vec3::new(0.3, -0.2, 0.0), 0.9);
    let (p, n, t) = sphere(c, radius);
    let img = r.render_skin(&SkinMesh::cpu(&p, &n, &t)).unwrap();
    keep("msaa", &img);
    let (bg, fg) = (srgb_to_linear(r.palette.background[0]), srgb_to_linear(20));
    let alpha: Vec<f32> = img
        .pixels()
        .map(|q| ((bg - srgb_to_linear(q[0])) / (bg - fg)).clamp(0.0, 1.0))
        .collect();
    let area: f64 = alpha.iter().map(|&a| a as f64).sum();
    let partial = alpha.iter().filter(|&&a| a > 0.1 && a < 0.9).count();
    let (exact, _, _) = ellipse(&r.camera, c, radius);
    let perimeter = 2.0 * std::f64::consts::PI * (exact / std::f64::consts::PI).sqrt();
    eprintln!("msaa: fractional area {area:.1} vs {exact:.1}; {partial} partial pixels, perimeter {perimeter:.0}");
    assert!((area - exact).abs() < 0.005 * exact, "{area} vs {exact}");
    assert!(
        partial as f64 > 0.4 * perimeter,
        "only {partial} partially covered pixels: no antialiasing?"
    );
}

#[test]
fn sphere_silhouettes_have_the_analytic_area_and_center() {
    let mut r = Renderer::with_samples(ctx(), W, H, 1).unwrap();
    r.camera = camera_looking_down_z();
    let bg = r.palette.background;
    let mut pictures = Vec::new();
    // On the axis, then moved off it in x and y (the ellipse stretches and shifts outward).
    for (c, radius) in [
        (Vec3::ZERO, 1.0),
        (Vec3::new(1.1, 0.6, 0.0), 0.7),
        (Vec3::new(-0.9, -0.7, 0.5), 0.5),
    ] {
        let (p, n, t) = sphere(c, radius);
        let img = r.render_skin(&SkinMesh::cpu(&p, &n, &t)).unwrap();
        let (count, cx, cy) = coverage(&img, bg);
        let (area, ex, ey) = ellipse(&r.camera, c, radius);
        eprintln!("sphere at {c} r {radius}: {count} px vs {area:.1} analytic; centroid ({cx:.2}, {cy:.2}) vs ({ex:.2}, {ey:.2})");
        assert!(
            (count - area).abs() < 0.005 * area,
            "coverage {count} vs analytic {area}"
        );
        assert!(
            (cx - ex).abs() < 0.1 && (cy - ey).abs() < 0.1,
            "centroid ({cx}, {cy}) vs ({ex}, {ey})"
        );
        keep(&format!("sphere_{}", pictures.len()), &img);
        pictures.push(img);
    }
    // Background where nothing is drawn.
    assert!(is_background(pictures[0].get_pixel(0, 0), bg));
    assert_ne!(pictures[0], pictures[1]);
}

/// The true sphere's normal where the sight line through pixel `(x, y)`'s centre meets it,
/// away from the rim (where the icosphere's facets and the sphere part ways); `None` off it.
fn sphere_normal_at(camera: &Camera, c: Vec3, radius: f32, x: u32, y: u32) -> Option<Vec3> {
    let (right, up, forward) = camera.axes();
    let tan = (0.5 * camera.fov_y).tan();
    let ndc = (
        (x as f32 + 0.5) / W as f32 * 2.0 - 1.0,
        1.0 - (y as f32 + 0.5) / H as f32 * 2.0,
    );
    let ray =
        (forward + right * ndc.0 * tan * (W as f32 / H as f32) + up * ndc.1 * tan).normalize();
    let oc = camera.eye - c;
    let b = oc.dot(ray);
    let disc = b * b - (oc.length_squared() - radius * radius);
    if disc <= 0.0 {
        return None;
    }
    let hit = camera.eye + ray * (-b - disc.sqrt());
    let normal = (hit - c) / radius;
    (normal.dot(-ray) >= 0.3).then_some(normal)
}

#[test]
fn shading_is_lambert_at_the_true_normal() {
    let mut r = Renderer::with_samples(ctx(), W, H, 1).unwrap();
    r.camera = camera_looking_down_z();
    let (c, radius) = (Vec3::ZERO, 1.2);
    let (p, n, t) = sphere(c, radius);
    let img = r.render_skin(&SkinMesh::cpu(&p, &n, &t)).unwrap();
    keep("shading", &img);
    let light = r.shading.light_world(&r.camera);
    let base = r.palette.skin.map(srgb_to_linear);
    let (mut checked, mut worst, mut off) = (0, 0i32, 0);
    let (mut lit, mut dark) = ((0.0, 0), (0.0, 0));
    for (x, y, px) in img.enumerate_pixels() {
        let Some(normal) = sphere_normal_at(&r.camera, c, radius, x, y) else {
            continue;
        };
        let k = r.shading.intensity(&r.camera, normal);
        let err = (0..3)
            .map(|i| (px[i] as i32 - linear_to_srgb(base[i] * k) as i32).abs())
            .max()
            .unwrap();
        worst = worst.max(err);
        off += (err > 2) as usize;
        checked += 1;
        let luma = px[0] as f64 + px[1] as f64 + px[2] as f64;
        if normal.dot(light) > 0.5 {
            lit = (lit.0 + luma, lit.1 + 1);
        } else if normal.dot(light) < 0.0 {
            dark = (dark.0 + luma, dark.1 + 1);
        }
    }
    let (lit_mean, dark_mean) = (lit.0 / lit.1 as f64 / 3.0, dark.0 / dark.1 as f64 / 3.0);
    eprintln!("shading: {checked} pixels, worst error {worst}/255, {off} off by more than 2; lit mean {lit_mean:.1}, far side mean {dark_mean:.1}");
    assert!(checked > 10_000, "{checked}");
    assert!(
        worst <= 2 && off == 0,
        "worst {worst}, {off} of {checked} off by > 2"
    );
    assert!(lit.1 > 1000 && dark.1 > 1000);
    // The far side gets the ambient term alone: (ambient)^(1/2.4)-ish of the base in sRGB.
    assert!(
        lit_mean > dark_mean + 60.0,
        "lit {lit_mean} vs far side {dark_mean}"
    );
}

/// A heat picture (`SkinMesh::heat`): each pixel is `heat_color(w)` times the Lambert
/// intensity, `w` interpolated across the triangle; here `w` is the height on the sphere
/// mapped to [0, 1], so the colour at each pixel is known from where its sight line meets it.
#[test]
fn heat_pictures_colour_by_w_with_lambert_shading() {
    let mut r = Renderer::with_samples(ctx(), W, H, 1).unwrap();
    r.camera = camera_looking_down_z();
    let (c, radius) = (Vec3::ZERO, 1.2);
    let (mut p, n, t) = sphere(c, radius);
    for q in &mut p {
        q[3] = 0.5 + 0.5 * q[1] / radius;
    }
    let img = r.render_skin(&SkinMesh::heat(&p, &n, &t)).unwrap();
    keep("heat", &img);
    let (mut checked, mut worst) = (0, 0i32);
    let (mut red_top, mut blue_bottom) = (0, 0);
    for (x, y, px) in img.enumerate_pixels() {
        let Some(normal) = sphere_normal_at(&r.camera, c, radius, x, y) else {
            continue;
        };
        let h = 0.5 + 0.5 * normal.y;
        // Away from the ramp's knee (0.5), where the linear interpolation over a facet and
        // the exact height pick different segments.
        if (h - 0.5).abs() < 0.05 {
            continue;
        }
        let k = r.shading.intensity(&r.camera, normal);
        let want = render::heat_color(h);
        let err = (0..3)
            .map(|i| (px[i] as i32 - linear_to_srgb(want[i] * k) as i32).abs())
            .max()
            .unwrap();
        worst = worst.max(err);
        checked += 1;
        let [pr, _, pb, _] = px.0.map(u32::from);
        // Clearly red and clearly blue, even in the shade (sRGB lifts the dark channels).
        red_top += (h > 0.9 && pr > pb + 40) as usize;
        blue_bottom += (h < 0.1 && pb > pr + 20) as usize;
    }
    eprintln!("heat: {checked} pixels, worst error {worst}/255; red at the top {red_top}, blue at the bottom {blue_bottom}");
    assert!(checked > 10_000, "{checked}");
    // The facets interpolate w linearly where the exact height varies over the sphere: a few
    // levels of 255 apart, well below the ramp's own steps.
    assert!(worst <= 6, "worst {worst} of {checked}");
    assert!(
        red_top > 100 && blue_bottom > 100,
        "{red_top} {blue_bottom}"
    );
    // The same mesh without heat is the palette's skin colour everywhere: w is ignored.
    let plain = r.render_skin(&SkinMesh::cpu(&p, &n, &t)).unwrap();
    let skin = r.palette.skin;
    let centre = plain.get_pixel(W / 2, H / 2).0;
    let hue = |c: [u8; 3]| c[0] as f32 / c[2].max(1) as f32;
    assert!(
        (hue([centre[0], centre[1], centre[2]]) - hue(skin)).abs() < 0.15,
        "{centre:?} against the skin colour {skin:?}"
    );
}

#[test]
fn gpu_buffers_draw_what_cpu_slices_draw() {
    let g = ctx();
    let mut r = Renderer::new(g, W, H).unwrap();
    assert_eq!(r.samples(), render::DEFAULT_SAMPLES);
    r.camera = camera_looking_down_z();
    let (p, n, t) = sphere(Vec3::new(0.2, -0.1, 0.3), 1.0);
    use wgpu::util::DeviceExt;
    let usage = wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::STORAGE;
    let make = |label, data: &[[f32; 4]], usage| {
        g.device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytemuck::cast_slice(data),
                usage,
            })
    };
    let (pb, nb) = (make("positions", &p, usage), make("normals", &n, usage));
    let from_gpu = r.render_skin(&SkinMesh::gpu(&pb, &nb, &t)).unwrap();
    let from_cpu = r.render_skin(&SkinMesh::cpu(&p, &n, &t)).unwrap();
    assert!(coverage(&from_gpu, r.palette.background).0 > 10_000.0);
    assert!(
        from_gpu == from_cpu,
        "the GPU-buffer and CPU-slice paths drew different pictures"
    );

    // Bad input is an error that names the problem, and the renderer keeps working after it.
    let storage_only = make("storage only", &p, wgpu::BufferUsages::STORAGE);
    let e = r
        .render_skin(&SkinMesh::gpu(&storage_only, &nb, &t))
        .unwrap_err()
        .to_string();
    assert!(e.contains("VERTEX"), "{e}");
    let e = r
        .render_skin(&SkinMesh::cpu(&p[..10], &n, &t))
        .unwrap_err()
        .to_string();
    assert!(e.contains("positions"), "{e}");
    let e = r
        .render_skin(&SkinMesh::cpu(&p[..10], &n[..10], &t))
        .unwrap_err()
        .to_string();
    assert!(e.contains("triangle"), "{e}");
    assert!(r.render_skin(&SkinMesh::cpu(&p, &n, &t)).unwrap() == from_cpu);
    // Nothing to draw: the background alone.
    let empty = r.render_skin(&SkinMesh::cpu(&[], &[], &[])).unwrap();
    assert_eq!(coverage(&empty, r.palette.background).0, 0.0);
    assert!(Renderer::new(g, 0, 10).is_err() && Renderer::new(g, 10, 1 << 20).is_err());
    assert!(Renderer::with_samples(g, 10, 10, 3)
        .unwrap_err()
        .to_string()
        .contains("samples"));
}

#[test]
fn a_rotated_mesh_turns_its_silhouette() {
    let mut r = Renderer::with_samples(ctx(), W, H, 1).unwrap();
    r.camera = camera_looking_down_z();
    let bg = r.palette.background;
    // An ellipsoid twice as long in x as in y, then turned 90° about the view axis.
    let (v, t) = icosphere(3);
    let bbox = |img: &RgbaImage| {
        let covered: Vec<(u32, u32)> = img
            .enumerate_pixels()
            .filter(|(_, _, p)| !is_background(p, bg))
            .map(|(x, y, _)| (x, y))
            .collect();
        let w = covered.iter().map(|c| c.0).max().unwrap()
            - covered.iter().map(|c| c.0).min().unwrap()
            + 1;
        let h = covered.iter().map(|c| c.1).max().unwrap()
            - covered.iter().map(|c| c.1).min().unwrap()
            + 1;
        (w as i32, h as i32)
    };
    let mut sizes = Vec::new();
    let mut pictures = Vec::new();
    for angle in [0.0f32, 90.0] {
        let m = Affine3A::from_rotation_z(angle.to_radians())
            * Affine3A::from_scale(Vec3::new(1.6, 0.8, 0.8));
        let p: Vec<[f32; 4]> = v
            .iter()
            .map(|&q| m.transform_point3(q).extend(1.0).to_array())
            .collect();
        let normals = render::vertex_normals(
            &p.iter().map(|q| [q[0], q[1], q[2]]).collect::<Vec<_>>(),
            &t,
        );
        let img = r.render_skin(&SkinMesh::cpu(&p, &normals, &t)).unwrap();
        sizes.push(bbox(&img));
        pictures.push(img);
    }
    let ((w0, h0), (w1, h1)) = (sizes[0], sizes[1]);
    eprintln!("silhouette boxes: {w0}x{h0} then {w1}x{h1}");
    assert!(w0 > h0 * 3 / 2 && h1 > w1 * 3 / 2);
    assert!((w0 - h1).abs() <= 3 && (h0 - w1).abs() <= 3);
    assert!(pictures[0] != pictures[1]);
}

/// Thigh (segment 0) hanging from the origin, shank (segment 1) below the knee at y = -1, an
/// ellipsoid bone in each, a muscle from the femur to the tibia in front of the knee (+X), and
/// a pad of stuffing on the shank toward +Z.
fn leg() -> Body {
    let skeleton = common::thigh_and_shank();
    let ellipsoid = |name: &str, kind, segment, center: Vec3, radii: Vec3| Rigid {
        name: name.into(),
        kind,
        segment,
        shape: RigidShape::Ellipsoid(Ellipsoid {
            center,
            rotation: Quat::IDENTITY,
            radii,
        }),
    };
    let mut body = Body {
        skeleton,
        rigids: vec![
            ellipsoid(
                "femur",
                TissueKind::Bone,
                0,
                Vec3::new(0.0, -0.5, 0.0),
                Vec3::new(0.08, 0.5, 0.08),
            ),
            ellipsoid(
                "tibia",
                TissueKind::Bone,
                1,
                Vec3::new(0.0, -0.5, 0.0),
                Vec3::new(0.08, 0.5, 0.08),
            ),
            ellipsoid(
                "calf pad",
                TissueKind::Stuffing,
                1,
                Vec3::new(0.0, -0.55, 0.13),
                Vec3::new(0.1, 0.3, 0.1),
            ),
        ],
        bone_count: 2,
        muscles: vec![],
    };
    let o = [
        body.attachment(0, Vec3::new(0.5, 0.6, 0.5)),
        body.attachment(0, Vec3::new(0.5, 0.6, -0.5)),
    ];
    let i = [
        body.attachment(1, Vec3::new(0.6, 0.5, 0.4)),
        body.attachment(1, Vec3::new(0.6, 0.5, -0.4)),
    ];
    body.muscles.push(Muscle::new("quad", o, i, 0.22));
    body
}

fn leg_anatomy(knee: f32) -> (Body, AnatomyMeshes, Vec<SliceFrame>) {
    let body = leg();
    let packed = PackedMuscles::new(&body);
    let mut pose = Pose::rest(2);
    pose.angles[1] = Vec3::new(knee, 0.0, 0.0);
    let (world, _) = body.skeleton.forward_kinematics(&pose);
    let input = FrameInput::from_segment_world(&body, &world, Vec::new());
    let mut frames = vec![SliceFrame::default(); packed.slices.len()];
    sinew::cpu::slice_frames(
        &input.segment_world,
        &packed.muscles,
        &packed.slices,
        &mut frames,
    );
    let anatomy = AnatomyMeshes::from_body(&body, &world, &frames, &packed).unwrap();
    (body, anatomy, frames)
}

#[test]
fn anatomy_view_shows_muscle_and_bone_and_the_skin_view_hides_them() {
    let (_, anatomy, _) = leg_anatomy(0.5);
    assert_eq!(
        anatomy.parts.iter().map(|p| p.2).collect::<Vec<_>>(),
        [
            PartKind::Bone,
            PartKind::Bone,
            PartKind::Stuffing,
            PartKind::Muscle
        ]
    );
    // A skin sphere around all of it.
    let (lo, hi) = anatomy.bounds().unwrap();
    let center = (lo + hi) * 0.5;
    let radius = 0.5 * (hi - lo).length() * 1.05;
    let (p, n, t) = sphere(center, radius);
    let skin = SkinMesh::cpu(&p, &n, &t);

    let mut r = Renderer::with_samples(ctx(), W, H, 1).unwrap();
    // Framed on the anatomy: the skin sphere overflows the picture, the tissues fill it.
    r.frame_box(lo, hi, Camera::THREE_QUARTER);
    let total = (W * H) as f64;
    let under_skin = r.render_anatomy(Some(&skin), &anatomy).unwrap();
    let bare = r.render_anatomy(None, &anatomy).unwrap();
    let skin_only = r.render_skin(&skin).unwrap();
    keep("anatomy_under_skin", &under_skin);
    keep("anatomy_bare", &bare);
    keep("anatomy_skin_only", &skin_only);
    let fractions = |img: &RgbaImage| {
        [
            count(img, is_muscle),
            count(img, is_bone),
            count(img, is_stuffing),
        ]
        .map(|c| c as f64 / total)
    };
    let (a, b, s) = (
        fractions(&under_skin),
        fractions(&bare),
        fractions(&skin_only),
    );
    eprintln!(
        "muscle, bone, stuffing fractions: under the skin {a:.4?}, bare {b:.4?}, skin only {s:.4?}"
    );
    // Bare, each tissue covers a fair share of the picture; under the skin nearly all of it is
    // still recognizable by its colour; the skin alone shows none of their colours.
    assert!(
        b[0] > 0.01 && b[1] > 0.01 && b[2] > 0.005,
        "bare anatomy {b:?}"
    );
    for k in 0..3 {
        assert!(
            a[k] > 0.8 * b[k],
            "tissue {k}: {} under the skin vs {} bare",
            a[k],
            b[k]
        );
    }
    assert_eq!(s, [0.0; 3], "the skin alone must show no tissue colours");
    // Under the skin, every pixel is tinted: no background inside the skin's silhouette, and
    // the translucent skin covers about the same area as the opaque one.
    let bg = r.palette.background;
    let (covered_translucent, covered_opaque) =
        (coverage(&under_skin, bg).0, coverage(&skin_only, bg).0);
    assert!(
        (covered_translucent - covered_opaque).abs() < 0.002 * covered_opaque,
        "{covered_translucent} vs {covered_opaque}"
    );
    assert!(under_skin != bare);
}

#[test]
fn anatomy_meshes_follow_the_pose() {
    let knee = 0.9;
    let (body, anatomy, frames) = leg_anatomy(knee);
    let mut pose = Pose::rest(2);
    pose.angles[1] = Vec3::new(knee, 0.0, 0.0);
    let (world, _) = body.skeleton.forward_kinematics(&pose);
    // Every ellipsoid vertex maps back onto the unit sphere through its component's inverse.
    for (k, rigid) in body.rigids.iter().enumerate() {
        let inverse = (world[rigid.segment] * rigid.local_transform()).inverse();
        for q in &anatomy.parts[k].0 {
            let back = inverse.transform_point3(Vec3::from(*q));
            assert!((back.length() - 1.0).abs() < 1e-5, "{}: {back}", rigid.name);
        }
        // Closed, outward: the polyhedron's volume is positive and a little under the ellipsoid's.
        let verts: Vec<Vec3> = anatomy.parts[k].0.iter().map(|&q| Vec3::from(q)).collect();
        let volume = enclosed_volume(&verts, &anatomy.parts[k].1);
        let RigidShape::Ellipsoid(e) = &rigid.shape else {
            unreachable!()
        };
        let exact = 4.0 / 3.0 * std::f64::consts::PI * (e.radii.x * e.radii.y * e.radii.z) as f64;
        assert!(
            volume < exact && volume > 0.97 * exact,
            "{}: volume {volume} vs {exact}",
            rigid.name
        );
    }
    // The muscle is its drawn mesh for this frame's slices.
    let (mv, mt) = drawn_mesh(&frames, body.muscles[0].ring);
    assert_eq!(
        anatomy.parts[3].0,
        mv.iter().map(|v| v.to_array()).collect::<Vec<_>>()
    );
    assert_eq!(anatomy.parts[3].1, mt);
    // Mismatched inputs are errors, not panics.
    let packed = PackedMuscles::new(&body);
    assert!(AnatomyMeshes::from_body(&body, &world[..1], &frames, &packed).is_err());
    assert!(AnatomyMeshes::from_body(&body, &world, &frames[..3], &packed).is_err());
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sinew-render-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn solid(w: u32, h: u32, c: [u8; 3]) -> RgbaImage {
    RgbaImage::from_pixel(w, h, Rgba([c[0], c[1], c[2], 255]))
}

#[test]
fn gif_decodes_to_its_frames_and_loops_forever() {
    let dir = temp_dir("gif");
    let colors = [[200, 30, 30], [30, 200, 30], [30, 30, 200], [240, 240, 240]];
    let frames: Vec<RgbaImage> = colors.iter().map(|&c| solid(64, 48, c)).collect();
    let path = dir.join("a.gif");
    render::write_gif(&path, &frames, 10.0).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let decoded = image::codecs::gif::GifDecoder::new(std::io::Cursor::new(&bytes))
        .unwrap()
        .into_frames()
        .collect_frames()
        .unwrap();
    assert_eq!(decoded.len(), 4);
    for (f, c) in decoded.iter().zip(colors) {
        assert_eq!(f.buffer().dimensions(), (64, 48));
        assert_eq!(f.delay().numer_denom_ms(), (100, 1));
        let p = f.buffer().get_pixel(10, 10);
        assert!(
            (0..3).all(|k| (p[k] as i32 - c[k] as i32).abs() <= 8),
            "{p:?} vs {c:?}"
        );
    }
    // The NETSCAPE2.0 application extension with loop count 0 = forever.
    let at = bytes
        .windows(11)
        .position(|w| w == b"NETSCAPE2.0")
        .expect("no loop extension");
    assert_eq!(&bytes[at + 11..at + 16], &[3, 1, 0, 0, 0]);

    // Large frames are scaled down to GIF_MAX_SIDE on their longer side.
    let big: Vec<RgbaImage> = (0..2).map(|k| solid(960, 720, colors[k])).collect();
    let t = std::time::Instant::now();
    render::write_gif(&path, &big, 24.0).unwrap();
    eprintln!(
        "GIF of 2 frames 960x720 (scaled to 480x360): {:.1} ms",
        t.elapsed().as_secs_f64() * 1e3
    );
    let decoded =
        image::codecs::gif::GifDecoder::new(std::io::Cursor::new(std::fs::read(&path).unwrap()))
            .unwrap()
            .into_frames()
            .collect_frames()
            .unwrap();
    assert_eq!(decoded.len(), 2);
    assert_eq!(
        decoded[0].buffer().dimensions(),
        (render::pictures::GIF_MAX_SIDE, 360)
    );
    assert_eq!(decoded[0].delay().numer_denom_ms(), (40, 1));
    // Bad input: an error naming the file, and no file left behind.
    let bad = dir.join("bad.gif");
    assert!(render::write_gif(&bad, &[], 10.0)
        .unwrap_err()
        .to_string()
        .contains("bad.gif"));
    assert!(render::write_gif(
        &bad,
        &[solid(4, 4, colors[0]), solid(5, 4, colors[0])],
        10.0
    )
    .unwrap_err()
    .to_string()
    .contains("frame 1"));
    assert!(
        render::write_gif(&bad, &frames, 0.0).is_err()
            && render::write_gif(&bad, &frames, f32::NAN).is_err()
    );
    assert!(!bad.exists());
    let leftovers = std::fs::read_dir(&dir)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .contains(".tmp-")
        })
        .count();
    assert_eq!(leftovers, 0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn contact_sheet_places_each_frame_in_its_cell_and_png_round_trips() {
    let images: Vec<RgbaImage> = (0..5)
        .map(|k| solid(30, 20, [40 * k as u8, 100, 200 - 30 * k as u8]))
        .collect();
    let gap = render::pictures::SHEET_GAP;
    let sheet = render::contact_sheet(&images, 3);
    assert_eq!(sheet.dimensions(), (3 * 30 + 2 * gap, 2 * 20 + gap));
    for (k, img) in images.iter().enumerate() {
        let (x, y) = ((k as u32 % 3) * (30 + gap), (k as u32 / 3) * (20 + gap));
        assert_eq!(sheet.get_pixel(x, y), img.get_pixel(0, 0), "cell {k}");
        assert_eq!(
            sheet.get_pixel(x + 29, y + 19),
            img.get_pixel(29, 19),
            "cell {k}"
        );
    }
    assert_eq!(*sheet.get_pixel(30, 0), render::pictures::SHEET_GAP_COLOR);
    // Columns are clamped to [1, n]; nothing gives an empty sheet.
    assert_eq!(
        render::contact_sheet(&images, 0).dimensions(),
        (30, 5 * 20 + 4 * gap)
    );
    assert_eq!(
        render::contact_sheet(&images, 99).dimensions(),
        (5 * 30 + 4 * gap, 20)
    );
    assert_eq!(render::contact_sheet(&[], 3).dimensions(), (0, 0));

    let dir = temp_dir("png");
    let path = dir.join("sheet.png");
    render::write_png(&path, &sheet).unwrap();
    assert_eq!(image::open(&path).unwrap().to_rgba8(), sheet);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_creature_at_rest_hides_its_anatomy_and_shows_it_through_the_skin() {
    let started = std::time::Instant::now();
    let creature = sinew::creature::Creature::new(5_000);
    let skin = &creature.skin;
    let positions: Vec<[f32; 4]> = skin
        .positions
        .iter()
        .map(|p| p.extend(1.0).to_array())
        .collect();
    let normals = render::vertex_normals(
        &skin
            .positions
            .iter()
            .map(|p| p.to_array())
            .collect::<Vec<_>>(),
        &skin.triangles,
    );
    let mesh = SkinMesh::cpu(&positions, &normals, &skin.triangles);
    let mut r = Renderer::new(ctx(), W, H).unwrap();
    r.frame_points(&skin.positions, Camera::THREE_QUARTER);

    let body = &creature.body;
    let packed = PackedMuscles::new(body);
    let mut pictures = Vec::new();
    let frames = creature.animation.frame_count().max(1);
    for k in [0, frames / 4, frames / 2] {
        let pose = creature.animation.sample_frame(body.skeleton.len(), k);
        let (world, _) = body.skeleton.forward_kinematics(&pose);
        let input = FrameInput::from_segment_world(body, &world, Vec::new());
        let mut slices = vec![SliceFrame::default(); packed.slices.len()];
        sinew::cpu::slice_frames(
            &input.segment_world,
            &packed.muscles,
            &packed.slices,
            &mut slices,
        );
        let anatomy = AnatomyMeshes::from_body(body, &world, &slices, &packed).unwrap();
        assert_eq!(anatomy.parts.len(), body.component_count());
        // The skin stays at rest here (no deformation), so only the anatomy moves.
        pictures.push(r.render_anatomy(Some(&mesh), &anatomy).unwrap());
    }
    let skin_only = r.render_skin(&mesh).unwrap();
    // For the record: what a default-size picture costs on this adapter.
    let mut full = Renderer::new(ctx(), render::DEFAULT_WIDTH, render::DEFAULT_HEIGHT).unwrap();
    full.frame_points(&skin.positions, Camera::THREE_QUARTER);
    let t = std::time::Instant::now();
    full.render_skin(&mesh).unwrap();
    let skin_ms = t.elapsed().as_secs_f64() * 1e3;
    let (rest_world, _) = body
        .skeleton
        .forward_kinematics(&Pose::rest(body.skeleton.len()));
    let mut rest_slices = vec![SliceFrame::default(); packed.slices.len()];
    sinew::cpu::slice_frames(
        &FrameInput::from_segment_world(body, &rest_world, Vec::new()).segment_world,
        &packed.muscles,
        &packed.slices,
        &mut rest_slices,
    );
    let anatomy = AnatomyMeshes::from_body(body, &rest_world, &rest_slices, &packed).unwrap();
    let t = std::time::Instant::now();
    full.render_anatomy(Some(&mesh), &anatomy).unwrap();
    eprintln!(
        "{}x{} at {} samples: skin {skin_ms:.1} ms, anatomy + skin {:.1} ms ({} skin triangles)",
        full.width(),
        full.height(),
        full.samples(),
        t.elapsed().as_secs_f64() * 1e3,
        skin.triangles.len()
    );
    keep("creature_skin", &skin_only);
    if let Some(dir) = std::env::var_os("SINEW_TEST_PICTURES") {
        let dir = PathBuf::from(dir);
        render::write_png(
            &dir.join("creature_sheet.png"),
            &render::contact_sheet(&pictures, 3),
        )
        .unwrap();
        render::write_gif(&dir.join("creature.gif"), &pictures, 4.0).unwrap();
    }
    let total = (W * H) as f64;
    let covered = coverage(&skin_only, r.palette.background).0 / total;
    let tissue = |img: &RgbaImage| {
        [
            count(img, is_muscle),
            count(img, is_bone),
            count(img, is_stuffing),
        ]
        .map(|c| c as f64 / total)
    };
    let (at_rest, alone) = (tissue(&pictures[0]), tissue(&skin_only));
    eprintln!("creature: skin covers {covered:.3} of the picture; tissue fractions under the skin {at_rest:.4?}, skin alone {alone:.4?}; {:.2} s", started.elapsed().as_secs_f64());
    assert!(
        covered > 0.15,
        "the framed creature should fill the picture, covers {covered}"
    );
    assert!(
        at_rest[0] > 0.01 && at_rest[1] > 0.003 && at_rest[2] > 0.003,
        "{at_rest:?}"
    );
    assert_eq!(alone, [0.0; 3]);
    assert!(
        pictures[0] != pictures[1],
        "the trot should move the anatomy"
    );
}

#[test]
fn engine_output_buffers_render_like_the_cpu_frame() {
    use sinew::testgen::{random_body, random_pose, RandomBodyOptions};
    let (body, skin) = random_body(&RandomBodyOptions {
        seed: 11,
        target_vertices: 3000,
        ..RandomBodyOptions::default()
    });
    let (model, _) = sinew::anchor::build_model(
        body,
        skin,
        sinew::model::SkinParams::default(),
        Default::default(),
    )
    .unwrap();
    let input = model.frame_input(&random_pose(&model.body, 5, 0.6));
    let mut engine = sinew::gpu::Engine::new(ctx(), &model).unwrap();
    engine.frame(&input).unwrap();
    let cpu = sinew::cpu::frame(&model, &input, None).expect("CPU frame");

    let mut r = Renderer::with_samples(ctx(), W, H, 1).unwrap();
    r.frame_points(&model.skin.positions, Camera::THREE_QUARTER);
    let triangles = &model.skin.triangles;
    // The engine's buffers drawn in place, against the CPU reference's slices uploaded.
    let from_engine = r
        .render_skin(&SkinMesh::engine(&engine, triangles))
        .unwrap();
    let from_cpu = r
        .render_skin(&SkinMesh::cpu(&cpu.positions, &cpu.normals, triangles))
        .unwrap();
    let differing = from_engine
        .pixels()
        .zip(from_cpu.pixels())
        .filter(|(a, b)| (0..3).any(|k| (a[k] as i32 - b[k] as i32).abs() > 2))
        .count();
    let covered = coverage(&from_engine, r.palette.background).0;
    eprintln!(
        "engine vs CPU frame: {differing} of {covered} covered pixels differ by more than 2/255"
    );
    assert!(covered > 0.05 * (W * H) as f64);
    // The two frames agree to ~1e-5 of the extent: a rare silhouette pixel may flip, no more.
    assert!(
        (differing as f64) < 0.002 * covered,
        "{differing} pixels differ"
    );

    // The anatomy of the same frame, from the engine's slice frames and from the CPU's.
    let gpu_anatomy =
        AnatomyMeshes::from_frame(&model, &input, &engine.read_slice_frames().unwrap()).unwrap();
    let cpu_anatomy = AnatomyMeshes::from_frame(&model, &input, &cpu.slice_frames).unwrap();
    assert_eq!(gpu_anatomy.parts.len(), model.body.component_count());
    let a = r
        .render_anatomy(Some(&SkinMesh::engine(&engine, triangles)), &gpu_anatomy)
        .unwrap();
    let b = r
        .render_anatomy(
            Some(&SkinMesh::cpu(&cpu.positions, &cpu.normals, triangles)),
            &cpu_anatomy,
        )
        .unwrap();
    keep("engine_anatomy", &a);
    let differing = a
        .pixels()
        .zip(b.pixels())
        .filter(|(p, q)| (0..3).any(|k| (p[k] as i32 - q[k] as i32).abs() > 2))
        .count();
    assert!(
        (differing as f64) < 0.002 * covered,
        "{differing} anatomy pixels differ"
    );
    assert!(count(&a, is_bone) > 0, "no bone visible through the skin");
}
