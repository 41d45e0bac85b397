//! Shared helpers: the example rig's paths, JSON and loaded form, temp dirs, and the
//! `rejects!` macro behind the one-test-per-validation-error modules.

use std::path::{Path, PathBuf};

use glam::Vec3;
use serde_json::{json, Value};
use sinew::rig::{load_rig, Rig};
use sinew::Error;

pub(crate) fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/rig")
}

pub(crate) fn example_path() -> PathBuf {
    data_dir().join("example.json")
}

/// A fresh, empty directory under the system temp dir, unique to this test and process.
pub(crate) fn temp_dir(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sinew-rig-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The example rig as JSON, its OBJ paths made absolute so it can be written anywhere.
pub(crate) fn example_value() -> Value {
    let mut v: Value =
        serde_json::from_str(&std::fs::read_to_string(example_path()).unwrap()).unwrap();
    let abs = |name: &str| json!(data_dir().join(name).display().to_string());
    v["skin"]["obj"] = abs("skin.obj");
    v["bones"][2]["mesh"]["obj"] = abs("foot.obj");
    v
}

pub(crate) fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
    (a - b).abs().max_element() <= tol
}

pub(crate) const DEG: f32 = std::f32::consts::PI / 180.0;

/// The example rig, loaded (a few hundred vertices: cheap enough to load in every test).
pub(crate) fn example_rig() -> Rig {
    load_rig(&example_path()).unwrap()
}

// ---- validation: every error names the file, the item and the field ----

/// Loads the example changed by `change` from a temp dir and returns the error text.
pub(crate) fn load_err(test: &str, change: impl FnOnce(&mut Value)) -> String {
    let mut v = example_value();
    change(&mut v);
    let path = temp_dir(test).join("rig.json");
    std::fs::write(&path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    load_err_at(&path)
}

pub(crate) fn load_err_at(path: &Path) -> String {
    match load_rig(path) {
        Err(e @ Error::Input { .. }) => e.to_string(),
        Err(e) => panic!("expected an Input error, got {e}"),
        Ok(_) => panic!("expected an error"),
    }
}

/// One test per validation error: the error text must start with `rig.json: ` (the file) and
/// contain `expected` (the item path, the field and the reason).
macro_rules! rejects {
    ($name:ident, |$v:ident| $change:expr, $expected:expr) => {
        #[test]
        fn $name() {
            let e = load_err(stringify!($name), |$v: &mut Value| {
                $change;
            });
            assert!(
                e.contains("rig.json: "),
                "error does not name the file: {e}"
            );
            assert!(
                e.contains($expected),
                "\n  got      {e}\n  expected {}",
                $expected
            );
        }
    };
}

pub(crate) use rejects;
