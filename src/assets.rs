//! Where the real characters the tests, examples and benchmarks read are found: one setting,
//! `SINEW_ASSETS` (a directory laid out like `../shared/data`: `horse/Horse.gltf`,
//! `wolf/Wolf.gltf`, `fox/Fox.glb`, `human/BaseCharacter.gltf`), defaulting to the
//! `../shared/data` beside the project. The model files themselves are never in the
//! repository; each directory's `SOURCE.md` gives its source and licence.

use std::path::PathBuf;

/// The setting that names the assets directory.
pub const ASSETS_VAR: &str = "SINEW_ASSETS";

/// The assets directory: `$SINEW_ASSETS`, or `../shared/data` beside the project.
pub fn dir() -> PathBuf {
    match std::env::var_os(ASSETS_VAR) {
        Some(d) if !d.is_empty() => PathBuf::from(d),
        _ => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data"),
    }
}

/// `rel` (e.g. `"horse/Horse.gltf"`) inside the assets directory.
pub fn path(rel: &str) -> PathBuf {
    dir().join(rel)
}
