//! The files `sinew demo` and `sinew deform` write (SPEC §7), read back and checked against
//! each other: OBJ frames in the input's vertex order, the glTF morph animation reproducing
//! them, the report's fields and their consistency, and the pictures. Runs the built binary on
//! lavapipe (GPU tests fail, never skip, without an adapter).

use std::path::{Path, PathBuf};
use std::process::Command;

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sinew-outputs-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn sinew(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_sinew"))
        .args(args)
        .output()
        .expect("run sinew");
    assert!(
        out.status.success(),
        "sinew {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn obj_positions(path: &Path) -> Vec<[f32; 3]> {
    sinew::io::obj::load_obj(path)
        .unwrap()
        .positions
        .iter()
        .map(|p| p.to_array())
        .collect()
}

#[test]
fn demo_writes_frames_animation_report_and_pictures_that_agree() {
    let dir = temp("demo");
    sinew(&[
        "demo",
        "--out",
        dir.to_str().unwrap(),
        "--frames",
        "3",
        "--resolution",
        "6000",
        "--backend",
        "gpu",
    ]);

    // Frames: same vertex count, with normals, and the pose moves them.
    let frames: Vec<Vec<[f32; 3]>> = (0..3)
        .map(|k| obj_positions(&dir.join(format!("frames/{k:04}.obj"))))
        .collect();
    let n = frames[0].len();
    assert!(n > 4000 && frames.iter().all(|f| f.len() == n));
    let text = std::fs::read_to_string(dir.join("frames/0001.obj")).unwrap();
    assert_eq!(
        text.lines().filter(|l| l.starts_with("vn ")).count(),
        n,
        "one normal per vertex"
    );
    let moved = frames[0]
        .iter()
        .zip(&frames[2])
        .filter(|(a, b)| a != b)
        .count();
    assert!(
        moved > n / 2,
        "frames 0 and 2 differ at {moved} of {n} vertices"
    );

    // The glb: base + target k = frame k.
    let (doc, buffers, _) = gltf::import(dir.join("animation.glb")).expect("a valid glb");
    let prim = doc.meshes().next().unwrap().primitives().next().unwrap();
    let reader = prim.reader(|b| Some(&buffers[b.index()]));
    let base: Vec<[f32; 3]> = reader.read_positions().unwrap().collect();
    assert_eq!(base.len(), n);
    let targets: Vec<Vec<[f32; 3]>> = reader
        .read_morph_targets()
        .map(|(p, _, _)| p.unwrap().collect())
        .collect();
    assert_eq!(targets.len(), 3);
    for (k, t) in targets.iter().enumerate() {
        let worst = (0..n)
            .map(|i| {
                (0..3)
                    .map(|c| (base[i][c] + t[i][c] - frames[k][i][c]).abs())
                    .fold(0.0f32, f32::max)
            })
            .fold(0.0f32, f32::max);
        assert!(worst < 1e-5, "frame {k}: glb vs obj differ by {worst}");
    }
    assert_eq!(doc.animations().count(), 1);

    // The report.
    let r: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("report.json")).unwrap()).unwrap();
    assert_eq!(r["backend"], "gpu");
    assert!(!r["adapter"].as_str().unwrap().is_empty());
    assert_eq!(r["source_vertices"].as_u64().unwrap() as usize, n);
    let rest = r["rest_volume"].as_f64().unwrap();
    let fr = r["frames"].as_array().unwrap();
    assert_eq!(fr.len(), 3);
    for (k, f) in fr.iter().enumerate() {
        assert_eq!(f["frame"].as_u64().unwrap() as usize, k);
        for key in [
            "iterations",
            "residual",
            "volume",
            "volume_change",
            "edge_strain_mean",
            "edge_strain_max",
            "max_anchor_distance",
        ] {
            assert!(f[key].is_number(), "frame {k}: {key}");
        }
        let v = f["volume"].as_f64().unwrap();
        assert!((f["volume_change"].as_f64().unwrap() - (v - rest) / rest).abs() < 1e-9);
        assert!(f["iterations"].as_u64().unwrap() >= 1 && f["iterations"].as_u64().unwrap() <= 64);
        assert!(f["edge_strain_max"].as_f64().unwrap() >= f["edge_strain_mean"].as_f64().unwrap());
        assert!(
            f["pass_ms"]["relax"].as_f64().unwrap() > 0.0,
            "lavapipe has timestamp queries"
        );
    }

    // The pictures.
    for p in [
        "pictures/skin_0000.png",
        "pictures/anatomy_0002.png",
        "pictures/contact_sheet.png",
        "animation.gif",
        "anatomy.gif",
    ] {
        assert!(dir.join(p).is_file(), "{p}");
    }
    let img = image::open(dir.join("pictures/skin_0000.png"))
        .unwrap()
        .to_rgba8();
    assert_eq!(img.dimensions(), (640, 480));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn deform_gltf_format_writes_only_the_requested_frames() {
    let rig = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/rig/example.json");
    let dir = temp("deform");
    sinew(&[
        "deform",
        rig.to_str().unwrap(),
        "--frames",
        "1..3",
        "--format",
        "gltf",
        "--out",
        dir.to_str().unwrap(),
        "--backend",
        "cpu",
    ]);
    assert!(
        !dir.join("frames").exists(),
        "--format gltf writes no OBJ frames"
    );
    let (doc, buffers, _) = gltf::import(dir.join("animation.glb")).unwrap();
    let prim = doc.meshes().next().unwrap().primitives().next().unwrap();
    let reader = prim.reader(|b| Some(&buffers[b.index()]));
    assert_eq!(reader.read_morph_targets().count(), 2, "frames 1 and 2");
    let r: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("report.json")).unwrap()).unwrap();
    assert_eq!(r["backend"], "cpu");
    let frames: Vec<u64> = r["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["frame"].as_u64().unwrap())
        .collect();
    assert_eq!(frames, vec![1, 2]);
    let _ = std::fs::remove_dir_all(&dir);
}
