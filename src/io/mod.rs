//! Reading and writing files: the meshes a rig refers to, and every output, written whole or
//! not at all.
//!
//! - `obj`: Wavefront OBJ skins and mesh bones, read in the file's own vertex order so that
//!   deformed frames can be written back with the same vertices, texture coordinates and faces.
//!
//! Every file this crate writes goes through `write_atomically`: the bytes go to a temporary file
//! in the destination's directory, which is then renamed over the destination, so a reader (or
//! a crash) sees the old file or the whole new one, never a half-written one. Commands write
//! their outputs with `write_atomic`, which also refuses an existing file unless the user
//! passed `--force` (`refuse_existing`, the one place that message is written).

pub mod obj;

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::{Error, Result};

/// Writes `path` whole or not at all: `write` fills a temporary file next to `path` (same
/// directory, so the rename cannot cross file systems), which is flushed, synced and renamed over
/// `path`. On any error the temporary file is removed and `path` is left as it was.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> Result<()> {
    let tmp = temporary_sibling(path);
    let result = (|| {
        let file = File::create(&tmp)?;
        let mut w = BufWriter::with_capacity(1 << 20, file);
        write(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, e)
    })
}

/// A name for a temporary file beside `path` that no other writer in this process or another
/// one picks at the same time (process id and a per-process counter).
fn temporary_sibling(path: &Path) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let name = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.{n}.tmp", std::process::id()))
}

/// Writes a whole file from a byte slice, atomically.
pub fn write_bytes_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomically(path, |w| w.write_all(bytes))
}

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

/// Writes `bytes` to `path` whole or not at all ([`write_bytes_atomically`]: a temporary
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
