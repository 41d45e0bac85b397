//! Silhouettes against geometry: a sphere's covered area and centroid match the analytic
//! ellipse, multisampled edges cover fractional pixels summing to that area, and a rotated
//! mesh turns its silhouette.

use glam::{Affine3A, Vec3};
use image::RgbaImage;
use sinew::render::{self, srgb_to_linear, Renderer, SkinMesh};

use crate::support::{
    camera_looking_down_z, coverage, ctx, ellipse, icosphere, is_background, keep, sphere, H, W,
};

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
