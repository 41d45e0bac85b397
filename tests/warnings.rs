//! What the glTF loader notices reaches the user: `sinew fit` prints it and its report holds
//! it, `sinew deform` and `sinew anchor` print it, and `report.json` carries it. The case: the
//! horse with a non-uniform scale on one ear joint (sinew's segments are rigid, so the loader
//! says it keeps the joint's rotation and position but not its stretch).

use std::path::PathBuf;
use std::process::Command;

fn horse() -> PathBuf {
    sinew::assets::path("horse/Horse.gltf")
}

/// The horse with node `Ear4.L` scaled by (1, 1.5, 1), written into a fresh directory.
fn stretched_horse(name: &str) -> PathBuf {
    let mut j: serde_json::Value =
        serde_json::from_slice(&std::fs::read(horse()).unwrap()).unwrap();
    let node = j["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .position(|n| n["name"] == "Ear4.L")
        .expect("the horse has an Ear4.L node");
    j["nodes"][node]["scale"] = serde_json::json!([1.0, 1.5, 1.0]);
    let dir = std::env::temp_dir().join(format!("sinew-warnings-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("stretched.gltf");
    std::fs::write(&path, serde_json::to_vec(&j).unwrap()).unwrap();
    path
}

fn sinew(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_sinew"))
        .args(args)
        .env("WGPU_BACKEND", "vulkan")
        .env("WGPU_ADAPTER_NAME", "llvmpipe")
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn loader_warnings_are_printed_and_reported() {
    sinew::require_assets!();
    let gltf = stretched_horse("cli");
    let dir = gltf.parent().unwrap();
    let asset = sinew::import::load_gltf(&gltf).unwrap();
    let said = |text: &str| text.contains("Ear4.L") && text.contains("non-uniform scale");
    assert!(
        asset.warnings.iter().any(|w| said(w)),
        "{:?}",
        asset.warnings
    );

    // fit: the summary on stderr and the report.
    let rig = dir.join("rig.json");
    let report = sinew::fit::fit_gltf(&gltf, Some("Gallop"), &rig).unwrap();
    assert!(
        report.warnings.iter().any(|w| said(w)),
        "{:?}",
        report.warnings
    );
    let (code, stderr) = sinew(&[
        "fit",
        gltf.to_str().unwrap(),
        "--clip",
        "Gallop",
        "--out",
        rig.to_str().unwrap(),
        "--force",
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(said(&stderr), "fit did not print the warning: {stderr}");

    // deform: stderr, and report.json's `warnings`.
    let out = dir.join("frames");
    let (code, stderr) = sinew(&[
        "deform",
        rig.to_str().unwrap(),
        "--frames",
        "0..2",
        "--out",
        out.to_str().unwrap(),
        "--backend",
        "cpu",
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(said(&stderr), "deform did not print the warning: {stderr}");
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    let warnings = json["warnings"]
        .as_array()
        .expect("report.json has warnings");
    assert!(
        warnings.iter().any(|w| said(w.as_str().unwrap_or(""))),
        "{warnings:?}"
    );

    // anchor: stderr.
    let (code, stderr) = sinew(&["anchor", rig.to_str().unwrap()]);
    assert_eq!(code, 0, "{stderr}");
    assert!(said(&stderr), "anchor did not print the warning: {stderr}");

    // And a file with nothing to say reports an empty list, not a missing field.
    let clean_dir = dir.join("clean");
    std::fs::create_dir_all(&clean_dir).unwrap();
    let clean_rig = clean_dir.join("rig.json");
    sinew::fit::fit_gltf(&horse(), Some("Gallop"), &clean_rig).unwrap();
    let clean_out = clean_dir.join("frames");
    let (code, stderr) = sinew(&[
        "deform",
        clean_rig.to_str().unwrap(),
        "--frames",
        "0..1",
        "--out",
        clean_out.to_str().unwrap(),
        "--backend",
        "cpu",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(clean_out.join("report.json")).unwrap()).unwrap();
    assert_eq!(json["warnings"], serde_json::json!([]));
    let _ = std::fs::remove_dir_all(dir);
}
