//! Where the real characters the tests, examples and benchmarks read are found: one setting,
//! `SINEW_ASSETS` (a directory laid out like `../shared/data`: `horse/Horse.gltf`,
//! `wolf/Wolf.gltf`, `fox/Fox.glb`, `human/BaseCharacter.gltf`), defaulting to the
//! `../shared/data` beside the project. The model files themselves are never in the
//! repository; each directory's `SOURCE.md` gives its source and licence, and [`DOWNLOAD`]
//! says where to get them.
//!
//! A clone without them still builds and tests: each test that needs them starts with
//! [`require_assets!`](crate::require_assets), which, when the directory is incomplete and
//! `SINEW_ASSETS` was *not* set, prints one line naming the setting and the download and
//! returns; everything else runs. Setting `SINEW_ASSETS` says the assets are meant to be there,
//! so then a missing file fails the test (`.ci/run` sets it, so in CI they always run).

use std::path::PathBuf;

/// The setting that names the assets directory.
pub const ASSETS_VAR: &str = "SINEW_ASSETS";

/// The files the tests read, relative to the assets directory.
pub const FILES: [&str; 8] = [
    "horse/Horse.gltf",
    "horse/horse.obj",
    "horse/horse_skeleton.json",
    "horse/poses/horse_Gallop_00.obj",
    "horse/poses/horse_Walk_00.obj",
    "wolf/Wolf.gltf",
    "fox/Fox.glb",
    "human/BaseCharacter.gltf",
];

/// The dev clips every deformation measure is reported on (issues 11 and 12, the README's
/// table): each model of the assets directory with the clips it is judged by.
pub const DEV_CASES: [(&str, &str); 8] = [
    ("horse/Horse.gltf", "Gallop"),
    ("horse/Horse.gltf", "Walk"),
    ("wolf/Wolf.gltf", "Gallop"),
    ("wolf/Wolf.gltf", "Walk"),
    ("fox/Fox.glb", "Run"),
    ("fox/Fox.glb", "Walk"),
    ("human/BaseCharacter.gltf", "Walk"),
    ("human/BaseCharacter.gltf", "Run"),
];

/// Where each model comes from, with its licence (as each directory's `SOURCE.md` says).
pub const DOWNLOAD: &str =
    "horse/Horse.gltf and wolf/Wolf.gltf: Quaternius, Ultimate Animated Animal Pack \
     (quaternius.com), CC0 1.0; human/BaseCharacter.gltf: Quaternius, Ultimate Animated \
     Character Pack, CC0 1.0; fox/Fox.glb: KhronosGroup glTF-Sample-Assets Models/Fox, mesh CC0 \
     1.0 by PixelMannen, rig and animation CC BY 4.0 by tomkranis (credit required); \
     horse/horse.obj, horse_skeleton.json and poses/: the horse's bind pose, skeleton and LBS \
     reference frames, as in the project's shared data set";

/// The assets directory: `$SINEW_ASSETS`, or `../shared/data` beside the project.
pub fn dir() -> PathBuf {
    match explicit() {
        Some(d) => d,
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data"),
    }
}

/// `rel` (e.g. `"horse/Horse.gltf"`) inside the assets directory.
pub fn path(rel: &str) -> PathBuf {
    dir().join(rel)
}

/// `$SINEW_ASSETS` when set and not empty.
fn explicit() -> Option<PathBuf> {
    std::env::var_os(ASSETS_VAR)
        .filter(|d| !d.is_empty())
        .map(PathBuf::from)
}

/// Whether the tests' assets are present.
#[derive(Clone, Debug, PartialEq)]
pub enum Availability {
    /// Every file of [`FILES`] is in [`dir`]: the tests that read them run.
    Present,
    /// Missing at the default place, `SINEW_ASSETS` unset: the message to print before skipping.
    Absent(String),
    /// Missing where `SINEW_ASSETS` points: the message to fail with.
    Missing(String),
}

/// Checks [`FILES`] in [`dir`].
pub fn availability() -> Availability {
    let d = dir();
    let missing: Vec<&str> = FILES
        .iter()
        .copied()
        .filter(|f| !d.join(f).is_file())
        .collect();
    if missing.is_empty() {
        return Availability::Present;
    }
    let what = format!(
        "the real characters are not in {} (missing: {})",
        d.display(),
        missing.join(", ")
    );
    if explicit().is_some() {
        Availability::Missing(format!(
            "{what}; {ASSETS_VAR} is set, so they must be there. Get them from: {DOWNLOAD}"
        ))
    } else {
        Availability::Absent(format!(
            "skipped: {what}; set {ASSETS_VAR} to a directory laid out like ../shared/data \
             (get them from: {DOWNLOAD})"
        ))
    }
}

/// First line of a test that reads the real characters: returns from the test, saying why in
/// one line, where they are absent and `SINEW_ASSETS` is unset; fails it where `SINEW_ASSETS`
/// is set and they are missing (see the module docs). `require_assets!(value)` returns
/// `value` instead (a proptest body returns `Ok(())`).
#[macro_export]
macro_rules! require_assets {
    () => {
        $crate::require_assets!(())
    };
    ($skipped:expr) => {
        match $crate::assets::availability() {
            $crate::assets::Availability::Present => {}
            $crate::assets::Availability::Absent(why) => {
                // Straight to the process's stderr: the test harness captures `eprintln!`
                // of passing tests, and this line is meant to be seen.
                use ::std::io::Write as _;
                let _ = writeln!(::std::io::stderr(), "{}: {why}", module_path!());
                return $skipped;
            }
            $crate::assets::Availability::Missing(why) => panic!("{why}"),
        }
    };
}
