//! Files that appear whole or not at all.
//!
//! Every output of the crate (images, DEMs, fields, surfaces, reports, charts) is written
//! under a temporary name beside its final path and renamed into place once complete: a
//! rename within one directory is atomic, so a reader never sees a partial file, and a
//! command that fails leaves no output under the name asked for. The temporary name is
//! `.NAME.PID.tmp` in the same directory (the same file system, so the rename cannot turn
//! into a copy; the process id keeps two processes writing the same file apart).
//!
//! This module sits below every layer: it knows nothing of what is written.

use std::io;
use std::path::{Path, PathBuf};

/// The temporary path a write to `path` goes through: `dir/.NAME.PID.tmp`.
#[must_use]
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map_or_else(|| "output".into(), |n| n.to_string_lossy());
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// Writes `bytes` to `path` atomically. On failure no file is left under either name.
pub fn write(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_with(path, |tmp| std::fs::write(tmp, bytes), |e| e)
}

/// Runs `write` on the temporary path beside `path`, then renames the result into place.
///
/// `write` reports its own errors in the caller's type; a failed rename becomes one
/// through `rename_error`. Whatever fails, the temporary file is removed (best effort:
/// the error that matters is the one returned).
pub fn write_with<E>(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), E>,
    rename_error: impl FnOnce(io::Error) -> E,
) -> Result<(), E> {
    let tmp = temp_path(path);
    let result = write(&tmp).and_then(|()| std::fs::rename(&tmp, path).map_err(rename_error));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `name` in a folder of its own: the tests run in parallel and each looks for
    /// temporary files left beside its output.
    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir()
            .join(format!("dunetess-atomic-{}", std::process::id()))
            .join(name);
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    fn leftovers(path: &Path) -> Vec<String> {
        std::fs::read_dir(path.parent().unwrap())
            .unwrap()
            .filter_map(|e| e.ok()?.file_name().into_string().ok())
            .filter(|n| n.ends_with(".tmp"))
            .collect()
    }

    #[test]
    fn a_finished_write_lands_under_its_name_and_leaves_no_temporary() {
        let path = scratch("done.bin");
        write(&path, b"abc").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"abc");
        assert!(leftovers(&path).is_empty(), "{:?}", leftovers(&path));
    }

    #[test]
    fn a_failed_write_leaves_neither_the_file_nor_its_temporary() {
        let path = scratch("failed.bin");
        let r: Result<(), &str> = write_with(
            &path,
            |tmp| {
                std::fs::write(tmp, b"half").unwrap();
                Err("encoder failed")
            },
            |_| "rename",
        );
        assert_eq!(r, Err("encoder failed"));
        assert!(!path.exists());
        assert!(leftovers(&path).is_empty(), "{:?}", leftovers(&path));
    }

    #[test]
    fn a_failed_rename_removes_the_temporary() {
        // A directory in the way: the rename of a file onto it fails.
        let path = scratch("in-the-way");
        std::fs::create_dir_all(path.join("child")).unwrap();
        let r = write(&path, b"x");
        assert!(r.is_err());
        assert!(leftovers(&path).is_empty(), "{:?}", leftovers(&path));
    }
}
