//! Reading and writing the meshes a rig refers to.
//!
//! - `obj`: Wavefront OBJ skins and mesh bones, read in the file's own vertex order so that
//!   deformed frames can be written back with the same vertices, texture coordinates and faces.
//!
//! Every file this crate writes goes through `write_atomically`: the bytes go to a temporary file
//! in the destination's directory, which is then renamed over the destination, so a reader (or
//! a crash) sees the old file or the whole new one, never a half-written one.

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
