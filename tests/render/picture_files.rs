//! Picture files: GIFs decode to their frames, loop forever and are scaled down when large,
//! contact sheets place each frame in its cell, PNGs round-trip, and bad input leaves no file.

use std::path::PathBuf;

use image::{AnimationDecoder, Rgba, RgbaImage};
use sinew::render;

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
