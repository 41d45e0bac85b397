//! `sinew view` in a real window without a display: the binary runs under `xvfb-run` (a
//! virtual X server) on Mesa lavapipe, plays a few frames of the horse's gallop, saves the
//! window's picture and exits; the tests count pixels in it.
//!
//! These tests FAIL, never skip, when `xvfb-run` is missing: `apt-get install -y xvfb`.
//! Pixels are classified by colour (HSV) against the palette of `src/render/mod.rs`: the pale
//! warm skin, ivory bone, muscle red; the overlay's text and boxes are grey, so they fall in
//! none of the classes.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use image::RgbaImage;

mod common;

use common::pixels::{count, is_bone, is_muscle, is_skin};

const SIZE: &str = "480x360";
const PIXELS: f64 = 480.0 * 360.0;

fn horse() -> PathBuf {
    sinew::assets::path("horse/Horse.gltf")
}

fn out_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sinew-view-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temporary directory");
    dir
}

/// `xvfb-run` on the PATH, or a failure saying how to install it.
fn xvfb_run() -> PathBuf {
    let found = std::env::var_os("PATH").and_then(|paths| {
        std::env::split_paths(&paths)
            .map(|d| d.join("xvfb-run"))
            .find(|p| p.is_file())
    });
    found.unwrap_or_else(|| {
        panic!("xvfb-run is missing: the window tests need a virtual X server; apt-get install -y xvfb")
    })
}

/// The sinew binary with lavapipe pinned (unless the caller's environment pins an adapter).
fn sinew_env(cmd: &mut Command) {
    for (k, v) in [
        ("WGPU_BACKEND", "vulkan"),
        ("WGPU_ADAPTER_NAME", "llvmpipe"),
    ] {
        if std::env::var_os(k).is_none() {
            cmd.env(k, v);
        }
    }
}

/// `sinew view MODEL --size 480x360 ARGS` under xvfb-run.
fn view(model: &Path, args: &[&str]) -> Output {
    let mut cmd = Command::new(xvfb_run());
    cmd.args([
        "-a",
        "-s",
        "-screen 0 1280x800x24",
        env!("CARGO_BIN_EXE_sinew"),
        "view",
    ])
    .arg(model)
    .args(["--size", SIZE])
    .args(args);
    sinew_env(&mut cmd);
    let started = std::time::Instant::now();
    let out = cmd.output().expect("running xvfb-run");
    eprintln!(
        "sinew view {} {args:?}: {:.1} s\n{}",
        model.display(),
        started.elapsed().as_secs_f64(),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The screenshot after `frames` frames, with `keys` pressed first.
fn screenshot(model: &Path, dir: &Path, frames: usize, keys: &str) -> RgbaImage {
    let file = dir.join(format!("frames{frames}_keys{}.png", keys.len()));
    let frames = frames.to_string();
    let out = view(
        model,
        &[
            "--clip",
            "Gallop",
            "--frames",
            &frames,
            "--keys",
            keys,
            "--screenshot",
            file.to_str().expect("utf-8 path"),
            "--force",
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "sinew view failed ({:?}): {stderr}",
        out.status
    );
    // lavapipe's X11 surfaces can be copied from: the picture is the surface texture itself.
    assert!(
        stderr.contains("read from the window's surface texture"),
        "{stderr}"
    );
    let img = image::open(&file)
        .unwrap_or_else(|e| panic!("{}: {e}", file.display()))
        .to_rgba8();
    assert_eq!((img.width(), img.height()), (480, 360), "the window's size");
    img
}

/// Skin pixels in the columns `[x0, x1)`.
fn skin_in(img: &RgbaImage, x0: u32, x1: u32) -> usize {
    img.enumerate_pixels()
        .filter(|(x, _, p)| (x0..x1).contains(x) && is_skin(p))
        .count()
}

#[test]
fn the_window_shows_the_skin_playing_and_the_anatomy_key_shows_bone_and_muscle() {
    sinew::require_assets!();
    let dir = out_dir("horse");
    let first = screenshot(&horse(), &dir, 1, "");
    let later = screenshot(&horse(), &dir, 8, "");
    let anatomy = screenshot(&horse(), &dir, 1, "a");

    let skin = count(&first, is_skin);
    eprintln!(
        "skin pixels: {skin} ({:.3} of the window)",
        skin as f64 / PIXELS
    );
    assert!(
        skin as f64 > 0.1 * PIXELS,
        "the horse's skin should cover the window, {skin} skin pixels"
    );
    // The gallop moves the legs, head and tail: pixels that are skin in one frame only.
    let changed = first
        .pixels()
        .zip(later.pixels())
        .filter(|(a, b)| is_skin(a) != is_skin(b))
        .count();
    eprintln!("pixels that changed between frame 1 and frame 8: {changed}");
    assert!(
        changed as f64 > 0.05 * PIXELS,
        "the picture should change as the clip plays, {changed} pixels did"
    );
    let tissue = |img: &RgbaImage| (count(img, is_bone), count(img, is_muscle));
    let (bone, muscle) = tissue(&anatomy);
    let (skin_bone, skin_muscle) = tissue(&first);
    eprintln!(
        "bone, muscle pixels: anatomy view {bone}, {muscle}; skin view {skin_bone}, {skin_muscle}"
    );
    assert!(
        muscle > 2000 && muscle > 20 * skin_muscle.max(1),
        "the anatomy view should show muscle red the skin view lacks: {muscle} against {skin_muscle}"
    );
    assert!(
        bone > 400 && bone > 20 * skin_bone.max(1),
        "the anatomy view should show bone ivory the skin view lacks: {bone} against {skin_bone}"
    );
}

#[test]
fn the_baselines_key_puts_lbs_and_dqs_beside_sinew_and_says_when_there_are_none() {
    sinew::require_assets!();
    let dir = out_dir("baselines");
    let img = screenshot(&horse(), &dir, 1, "b");
    let third = img.width() / 3;
    let panels = [0, 1, 2].map(|k| skin_in(&img, k * third, (k + 1) * third));
    eprintln!("skin pixels in the sinew | LBS | DQS panels: {panels:?}");
    for (k, n) in panels.iter().enumerate() {
        assert!(
            *n as f64 > 0.012 * PIXELS,
            "panel {k} (sinew | LBS | DQS) should hold a horse, {n} skin pixels"
        );
    }

    // A rig file has no skin weights to blend: the key says so instead of failing.
    let rig = dir.join("horse.rig.json");
    sinew::fit::fit_gltf(&horse(), Some("Gallop"), &rig).expect("fitting the horse");
    let shot = dir.join("rig.png");
    let out = view(
        &rig,
        &[
            "--keys",
            "b",
            "--screenshot",
            shot.to_str().expect("utf-8 path"),
            "--force",
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("only for a glTF input"), "{stderr}");
    let img = image::open(&shot).expect("the rig's screenshot").to_rgba8();
    assert!(count(&img, is_skin) as f64 > 0.04 * PIXELS);
}

#[test]
fn bad_input_and_no_display_are_clear_errors() {
    sinew::require_assets!();
    // A missing file: exit 2, naming it (no window needed to say so).
    let missing = Path::new("no/such/horse.gltf");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_sinew"));
    cmd.arg("view").arg(missing);
    sinew_env(&mut cmd);
    let out = cmd.output().expect("running sinew");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("no/such/horse.gltf"), "{stderr}");

    // --clip is a glTF's: a rig plays its own animation (bad input, before any window).
    let rig = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/rig/example.json");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_sinew"));
    cmd.arg("view").arg(&rig).args(["--clip", "Walk"]);
    sinew_env(&mut cmd);
    let out = cmd.output().expect("running sinew");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--clip") && stderr.contains("rig file"),
        "{stderr}"
    );

    // No display: say how to get one, no panic.
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_sinew"));
    cmd.arg("view")
        .arg(horse())
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY");
    sinew_env(&mut cmd);
    let out = cmd.output().expect("running sinew");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("DISPLAY") && stderr.contains("xvfb-run") && !stderr.contains("panicked"),
        "{stderr}"
    );

    // A display that is not there.
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_sinew"));
    cmd.arg("view").arg(horse()).env("DISPLAY", ":987");
    sinew_env(&mut cmd);
    let out = cmd.output().expect("running sinew");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("xvfb-run") && !stderr.contains("panicked"),
        "{stderr}"
    );
}
