//! Files written whole: each to a hidden temporary file in its directory, synced, then
//! renamed into place, so that a file is either its old self or complete, never
//! half-written. [`crate::output::OutputSet`] stages a command's files this way and
//! renames them together.

use std::io::Write;
use std::path::{Path, PathBuf};

/// The temporary name of `path` while it is written: hidden, in the same directory
/// (so that renaming it into place is atomic), and unique to this process.
fn temporary(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map_or_else(|| "output".into(), |n| n.to_string_lossy().into_owned());
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// Writes `bytes` to a temporary file next to `path`, synced, and returns its path.
pub(crate) fn stage(path: &Path, bytes: &[u8]) -> Result<PathBuf, String> {
    let tmp = temporary(path);
    let written = std::fs::File::create(&tmp).and_then(|mut f| {
        f.write_all(bytes)?;
        f.sync_all()
    });
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(format!("{}: {e}", path.display()));
    }
    Ok(tmp)
}

/// Writes `bytes` to `path` through a temporary file renamed into place: `path` is then
/// either its old self or complete, never half-written.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let tmp = stage(path, bytes)?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        format!("{}: {e}", path.display())
    })
}
