//! Pictures on disk: PNG stills, a contact sheet of many frames, and an animated GIF.
//!
//! Every file is encoded into memory first and then written whole through
//! [`crate::io::write_atomic`] (a temporary file, then a rename), so a reader never sees
//! half a picture. Pictures are output, so an existing file of the same name is replaced.

use std::io::Cursor;
use std::path::Path;

use image::codecs::gif::{GifEncoder, Repeat};
use image::codecs::png::PngEncoder;
use image::{Delay, ExtendedColorType, Frame, ImageEncoder, Rgba, RgbaImage};

use crate::error::{Error, Result};
use crate::io::write_atomic;

/// Pixels between the cells of a contact sheet, and their colour.
pub const SHEET_GAP: u32 = 4;
/// The colour of those gaps, and of whatever a smaller image or a missing one leaves of its cell.
pub const SHEET_GAP_COLOR: Rgba<u8> = Rgba([160, 160, 160, 255]);

/// GIF frames larger than this on their longer side are scaled down to it: a GIF holds 256
/// colours per frame and is meant as a preview, so full-size frames only make the file big.
pub const GIF_MAX_SIDE: u32 = 480;

/// The fastest frame rate a GIF plays reliably: delays are whole centiseconds, and viewers
/// slow down delays under 2 cs.
pub const GIF_MAX_FPS: f32 = 50.0;

/// The images in a grid of `columns` (clamped to [1, number of images]), row by row, each cell
/// the size of the largest image, cells separated by [`SHEET_GAP`] pixels. The sheet is
/// `columns * cell_w + (columns - 1) * gap` wide and `rows * cell_h + (rows - 1) * gap` tall,
/// with `rows = ceil(n / columns)`; no images give an empty (0 x 0) sheet.
pub fn contact_sheet(images: &[RgbaImage], columns: usize) -> RgbaImage {
    if images.is_empty() {
        return RgbaImage::new(0, 0);
    }
    let columns = columns.clamp(1, images.len());
    let rows = images.len().div_ceil(columns);
    let cell_w = images.iter().map(|i| i.width()).max().unwrap_or(0);
    let cell_h = images.iter().map(|i| i.height()).max().unwrap_or(0);
    let span = |cells: usize, cell: u32| cells as u32 * cell + (cells as u32 - 1) * SHEET_GAP;
    let mut sheet =
        RgbaImage::from_pixel(span(columns, cell_w), span(rows, cell_h), SHEET_GAP_COLOR);
    for (k, img) in images.iter().enumerate() {
        let x = (k % columns) as u32 * (cell_w + SHEET_GAP);
        let y = (k / columns) as u32 * (cell_h + SHEET_GAP);
        image::imageops::replace(&mut sheet, img, x as i64, y as i64);
    }
    sheet
}

/// The PNG encoding of `image`.
pub fn encode_png(image: &RgbaImage) -> Result<Vec<u8>> {
    let mut bytes = Vec::new();
    PngEncoder::new(&mut bytes)
        .write_image(
            image.as_raw(),
            image.width(),
            image.height(),
            ExtendedColorType::Rgba8,
        )
        .map_err(|e| Error::Runtime(format!("encoding a PNG: {e}")))?;
    Ok(bytes)
}

/// Writes `image` as a PNG at `path`, atomically, replacing any file there.
pub fn write_png(path: &Path, image: &RgbaImage) -> Result<()> {
    write_atomic(path, &encode_png(image)?, true)
}

/// The delay between GIF frames for `fps`, rounded to the centiseconds a GIF stores.
pub fn gif_frame_delay_cs(fps: f32) -> u16 {
    (100.0 / fps.min(GIF_MAX_FPS))
        .round()
        .clamp(2.0, u16::MAX as f32) as u16
}

/// An animated GIF of `images` at `fps` frames per second, looping forever. All images must
/// have the same size; frames larger than [`GIF_MAX_SIDE`] are scaled down to fit it.
pub fn encode_gif(images: &[RgbaImage], fps: f32) -> Result<Vec<u8>> {
    let here = "GIF";
    let first = images
        .first()
        .ok_or_else(|| Error::input(here, "no frames to write"))?;
    if !(fps.is_finite() && fps > 0.0) {
        return Err(Error::input(
            format!("{here}: fps"),
            format!("{fps} is not a positive frame rate"),
        ));
    }
    let (w, h) = first.dimensions();
    if w == 0 || h == 0 {
        return Err(Error::input(here, "frames of zero size"));
    }
    if let Some((k, img)) = images
        .iter()
        .enumerate()
        .find(|(_, i)| i.dimensions() != (w, h))
    {
        return Err(Error::input(
            format!("{here}: frame {k}"),
            format!("is {}x{}, frame 0 is {w}x{h}", img.width(), img.height()),
        ));
    }
    let scale = (GIF_MAX_SIDE as f32 / w.max(h) as f32).min(1.0);
    let size = (
        (w as f32 * scale).round().max(1.0) as u32,
        (h as f32 * scale).round().max(1.0) as u32,
    );
    let delay = Delay::from_numer_denom_ms(10 * gif_frame_delay_cs(fps) as u32, 1);

    let mut bytes = Vec::new();
    {
        // Speed 10 of [1, 30]: the quantizer's default trade of colour quality against time.
        let mut encoder = GifEncoder::new_with_speed(Cursor::new(&mut bytes), 10);
        let fail = |e: image::ImageError| Error::Runtime(format!("encoding a GIF: {e}"));
        encoder.set_repeat(Repeat::Infinite).map_err(fail)?;
        for img in images {
            let frame = if size == (w, h) {
                img.clone()
            } else {
                image::imageops::resize(img, size.0, size.1, image::imageops::FilterType::Triangle)
            };
            encoder
                .encode_frame(Frame::from_parts(frame, 0, 0, delay))
                .map_err(fail)?;
        }
    }
    Ok(bytes)
}

/// Writes an animated GIF of `images` at `fps` at `path` (see [`encode_gif`]), atomically,
/// replacing any file there.
pub fn write_gif(path: &Path, images: &[RgbaImage], fps: f32) -> Result<()> {
    let bytes = encode_gif(images, fps).map_err(|e| match e {
        Error::Input { location, message } => {
            Error::input(format!("{}: {location}", path.display()), message)
        }
        other => other,
    })?;
    write_atomic(path, &bytes, true)
}
