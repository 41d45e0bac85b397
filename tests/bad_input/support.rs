//! Shared helpers: the example rig copied into a fresh directory, the `sinew` binary run and
//! its failure checked, and a directory's files snapshotted byte for byte.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

pub(crate) fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/rig")
}

pub(crate) fn horse_gltf() -> PathBuf {
    sinew::assets::path("horse/Horse.gltf")
}

/// An empty directory for one test.
pub(crate) fn temp_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sinew-bad-input-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The example rig (with its meshes) in a fresh directory, changed by `change`; returns its path.
pub(crate) fn example_rig(test: &str, change: impl FnOnce(&mut Value)) -> PathBuf {
    let dir = temp_dir(test);
    for f in ["skin.obj", "foot.obj"] {
        std::fs::copy(data_dir().join(f), dir.join(f)).unwrap();
    }
    let mut v: Value =
        serde_json::from_str(&std::fs::read_to_string(data_dir().join("example.json")).unwrap())
            .unwrap();
    change(&mut v);
    let path = dir.join("rig.json");
    std::fs::write(&path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    path
}

/// Runs the `sinew` binary with `args` and extra environment variables.
pub(crate) fn sinew(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_sinew"));
    c.args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("the sinew binary runs")
}

pub(crate) fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

pub(crate) fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The binary failed with `code` and said `needle` on stderr, without panicking.
pub(crate) fn assert_fails(o: &Output, code: i32, needle: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(code), "exit status; stderr:\n{err}");
    assert!(err.contains(needle), "stderr lacks {needle:?}:\n{err}");
    assert!(!err.contains("panicked"), "a panic:\n{err}");
}

pub(crate) fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// Every file under `dir`, recursively, with its bytes.
pub(crate) fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let path = e.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else {
                let bytes = std::fs::read(&path).unwrap();
                out.push((path, bytes));
            }
        }
    }
    out.sort();
    out
}
