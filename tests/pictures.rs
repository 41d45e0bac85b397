//! `deform --render` frames its camera on the whole clip (issue 13, point 3): the horse's and
//! the wolf's gallops and the human's run (the assets directory, fitted as `sinew fit` does)
//! rendered through the binary, every frame's skin inside the picture with a clear border, and
//! the framing still tight (the body fills a good part of the picture at its widest). Framed
//! on the rest pose, as before, the wolf's first frame and the human's frame 14 ran off the
//! picture.
//!
//! GPU test: it needs an adapter (`WGPU_BACKEND=vulkan WGPU_ADAPTER_NAME=llvmpipe`) and fails
//! without one.

mod common;

use std::path::PathBuf;

use image::RgbaImage;
use sinew::render::Palette;

fn temp_dir(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sinew-pictures-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The box `[x0, x1] x [y0, y1]` of the pixels that are not the background, and their count.
fn subject(img: &RgbaImage, bg: [u8; 3]) -> Option<([u32; 4], usize)> {
    let mut b: Option<[u32; 4]> = None;
    let mut count = 0;
    for (x, y, p) in img.enumerate_pixels() {
        if (0..3).any(|c| (p[c] as i32 - bg[c] as i32).abs() > 3) {
            count += 1;
            b = Some(match b {
                None => [x, x, y, y],
                Some([x0, x1, y0, y1]) => [x0.min(x), x1.max(x), y0.min(y), y1.max(y)],
            });
        }
    }
    b.map(|b| (b, count))
}

#[test]
fn gallops_and_runs_stay_inside_every_picture() {
    sinew::require_assets!();
    for (model, clip) in [
        ("horse/Horse.gltf", "Gallop"),
        ("wolf/Wolf.gltf", "Gallop"),
        ("human/BaseCharacter.gltf", "Run"),
    ] {
        inside_every_picture(model, clip);
    }
}

fn inside_every_picture(model: &str, clip: &str) {
    let dir = temp_dir(&format!("{}-{clip}", model.replace('/', "-")));
    let out = common::fit_and_deform(
        &sinew::assets::path(model),
        clip,
        &dir,
        &["--render", "--backend", "gpu"],
    );

    let bg = Palette::default().background;
    let mut frames = 0;
    let (mut widest_x, mut widest_y) = (0.0f64, 0.0f64);
    let mut boxes = Vec::new();
    for k in 0.. {
        let path = out.join(format!("pictures/skin_{k:04}.png"));
        if !path.exists() {
            break;
        }
        let img = image::open(&path).unwrap().to_rgba8();
        let (w, h) = img.dimensions();
        let (b, count) =
            subject(&img, bg).unwrap_or_else(|| panic!("{model} {clip} frame {k}: no skin"));
        assert!(
            count > (w * h / 50) as usize,
            "{model} {clip} frame {k}: {count} skin pixels"
        );
        // One pixel of background all round: nothing touches the border.
        assert!(
            b[0] > 0 && b[1] < w - 1 && b[2] > 0 && b[3] < h - 1,
            "{model} {clip} frame {k}: the skin touches the border (box {b:?} in {w}x{h})"
        );
        widest_x = widest_x.max((b[1] - b[0] + 1) as f64 / w as f64);
        widest_y = widest_y.max((b[3] - b[2] + 1) as f64 / h as f64);
        boxes.push(b);
        frames += 1;
    }
    assert!(frames >= 8, "{model} {clip} has {frames} frames");
    // Framed on the clip, not lost in the picture: at its widest the body spans most of it.
    assert!(
        widest_x > 0.6 || widest_y > 0.6,
        "{model} {clip}: the framing is loose: widest {widest_x:.2} x {widest_y:.2} of the picture"
    );
    // The camera holds still while the body moves: the boxes differ from frame to frame.
    assert!(
        boxes.windows(2).any(|w| w[0] != w[1]),
        "{model} {clip}: every frame drew the same box"
    );
}
