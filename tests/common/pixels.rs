//! Pixels classified by colour (HSV) against the palette of `src/render/palette.rs`: the pale warm
//! skin, ivory bone, yellow-orange stuffing, muscle red; the background and grey text fall in
//! none of the classes.

use image::{Rgba, RgbaImage};

/// Hue in degrees [0, 360), saturation and value in [0, 1] of an sRGB pixel.
pub fn hsv(p: &Rgba<u8>) -> (f32, f32, f32) {
    let [r, g, b] = [p[0], p[1], p[2]].map(|c| c as f32 / 255.0);
    let (max, min) = (r.max(g).max(b), r.min(g).min(b));
    let d = max - min;
    let h = if d == 0.0 {
        0.0
    } else if max == r {
        60.0 * ((g - b) / d).rem_euclid(6.0)
    } else if max == g {
        60.0 * ((b - r) / d + 2.0)
    } else {
        60.0 * ((r - g) / d + 4.0)
    };
    (h, if max > 0.0 { d / max } else { 0.0 }, max)
}

/// Muscle red, also under the translucent skin: a red hue, saturated (the skin's hue is ~25°,
/// its saturation under 0.2).
pub fn is_muscle(p: &Rgba<u8>) -> bool {
    let (h, s, _) = hsv(p);
    (h <= 18.0 || h >= 345.0) && s > 0.25
}

/// Bone ivory: a yellowish hue, pale, bright (also under the skin).
pub fn is_bone(p: &Rgba<u8>) -> bool {
    let (h, s, v) = hsv(p);
    (34.0..=62.0).contains(&h) && (0.06..=0.3).contains(&s) && v > 0.35
}

/// Stuffing: yellow-orange, saturated (also under the skin), unlike pale bone.
pub fn is_stuffing(p: &Rgba<u8>) -> bool {
    let (h, s, _) = hsv(p);
    (28.0..=48.0).contains(&h) && s > 0.35
}

pub fn count(img: &RgbaImage, class: fn(&Rgba<u8>) -> bool) -> usize {
    img.pixels().filter(|p| class(p)).count()
}

/// The skin, lit or in shade: the palette's warm, weakly saturated hue (~25°).
pub fn is_skin(p: &Rgba<u8>) -> bool {
    let (h, s, v) = hsv(p);
    (12.0..=40.0).contains(&h) && (0.08..=0.45).contains(&s) && v > 0.08
}
