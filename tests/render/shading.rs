//! Shading against the true sphere normal of each pixel's sight line: Lambert's law for the
//! skin colour, and the heat ramp times the same intensity for heat pictures.

use glam::Vec3;
use sinew::render::{self, linear_to_srgb, srgb_to_linear, Camera, Renderer, SkinMesh};

use crate::support::{camera_looking_down_z, ctx, keep, sphere, H, W};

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
