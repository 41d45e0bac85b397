//! Writing results: every file is written whole or not at all (a temporary file in the same
//! directory, then a rename), and an existing file is replaced only when the caller says so.

pub mod attachments;
pub mod gltf_anim;
pub mod surface;

use std::path::Path;

use crate::error::{Error, Result};

/// The one check every command makes before writing an output: unless `force`, an existing
/// `path` is bad input that names it and says how to replace it.
pub fn refuse_existing(path: &Path, force: bool) -> Result<()> {
    if !force && path.exists() {
        return Err(Error::input(
            path.display().to_string(),
            "already exists; pass --force to replace it",
        ));
    }
    Ok(())
}

/// Writes `bytes` to `path` whole or not at all (`io::write_bytes_atomically`: a temporary
/// file in the same directory, then a rename), creating the directory. With
/// `overwrite == false` an existing `path` is an error that names it.
pub fn write_atomic(path: &Path, bytes: &[u8], overwrite: bool) -> Result<()> {
    refuse_existing(path, overwrite)?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    crate::io::write_bytes_atomically(path, bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_only_when_asked() {
        let dir = std::env::temp_dir().join(format!("sinew-out-{}", std::process::id()));
        let p = dir.join("a.txt");
        write_atomic(&p, b"one", false).unwrap();
        assert!(write_atomic(&p, b"two", false)
            .unwrap_err()
            .to_string()
            .contains("already exists"));
        assert_eq!(std::fs::read(&p).unwrap(), b"one");
        write_atomic(&p, b"two", true).unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        let leftovers: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.path() != p)
            .collect();
        assert!(leftovers.is_empty());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
