//! Colour: the [`Palette`] of the pictures, given as sRGB bytes as a colour picker shows them,
//! and the conversions to and from the linear intensities the shaders light and blend in (the
//! sRGB target encodes back on write). Also the heat ramp of
//! [`SkinMesh::heat`](super::SkinMesh::heat) pictures.

use super::PartKind;

/// Colours of the pictures, as sRGB bytes (what a colour picker shows).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Palette {
    /// What every picture (or a cleared [`Destination`](super::Destination)) is cleared to.
    pub background: [u8; 3],
    /// The skin, opaque or translucent, and the [`PartKind::Attachment`] meshes it carries.
    pub skin: [u8; 3],
    /// Every [`PartKind::Bone`] part.
    pub bone: [u8; 3],
    /// Every [`PartKind::Stuffing`] part (generalized tissue).
    pub stuffing: [u8; 3],
    /// Every [`PartKind::Muscle`] part.
    pub muscle: [u8; 3],
    /// Opacity of the skin over the anatomy, in [0, 1].
    pub skin_alpha: f32,
}

impl Default for Palette {
    /// Light grey ground; a pale warm skin (hue ~25°, little saturation, so that it tints what it
    /// covers only a little); ivory bone (hue ~48°, pale);
    /// yellow-orange stuffing (hue ~37°, saturated); muscle red (hue 0°). The hues are kept
    /// apart so that each tissue stays recognizable under the translucent skin.
    fn default() -> Palette {
        Palette {
            background: [236, 236, 236],
            skin: [222, 200, 184],
            bone: [240, 232, 200],
            stuffing: [236, 168, 52],
            muscle: [196, 42, 42],
            skin_alpha: 0.3,
        }
    }
}

impl Palette {
    /// The colour parts of `kind` are drawn in; attachments take the skin's.
    pub fn of(&self, kind: PartKind) -> [u8; 3] {
        match kind {
            PartKind::Bone => self.bone,
            PartKind::Stuffing => self.stuffing,
            PartKind::Muscle => self.muscle,
            PartKind::Attachment => self.skin,
        }
    }
}

/// sRGB byte -> linear intensity in [0, 1] (the IEC 61966-2-1 curve).
pub fn srgb_to_linear(c: u8) -> f32 {
    let c = c as f32 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// The heat ramp of [`SkinMesh::heat`](super::SkinMesh::heat) pictures, in linear colour: blue
/// at 0, yellow at 0.5, red at 1, linear between (clamped). WGSL twin: `heat_color` in
/// `shaders/render/shaded.wgsl`.
pub fn heat_color(h: f32) -> [f32; 3] {
    let t = h.clamp(0.0, 1.0);
    let mix = |a: [f32; 3], b: [f32; 3], s: f32| std::array::from_fn(|k| a[k] + (b[k] - a[k]) * s);
    if t < 0.5 {
        mix(HEAT_COLD, HEAT_WARM, 2.0 * t)
    } else {
        mix(HEAT_WARM, HEAT_HOT, 2.0 * t - 1.0)
    }
}

/// The heat ramp at 0 (blue), linear. WGSL twin: the constant of the same name in
/// `shaders/render/shaded.wgsl` (compared by `tests/render/shader.rs`).
pub const HEAT_COLD: [f32; 3] = [0.05, 0.15, 0.60];
/// The heat ramp at 0.5 (yellow), linear; WGSL twin of the same name.
pub const HEAT_WARM: [f32; 3] = [0.90, 0.75, 0.10];
/// The heat ramp at 1 (red), linear; WGSL twin of the same name.
pub const HEAT_HOT: [f32; 3] = [0.80, 0.03, 0.02];

/// Linear intensity -> sRGB byte (clamped to [0, 1] first), as the sRGB target encodes it.
pub fn linear_to_srgb(c: f32) -> u8 {
    let c = c.clamp(0.0, 1.0);
    let s = if c <= 0.0031308 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0).round() as u8
}
