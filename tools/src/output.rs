//! Writing output files so that a failure never leaves a half-written one behind.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

/// A path beside `target` to write first; it keeps `target`'s extension, which plotters
/// reads to pick the image format.
pub fn temp_beside(target: &Path) -> PathBuf {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = target
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    target.with_file_name(format!(".{name}.{}.partial{ext}", std::process::id()))
}

/// Produce `target` by letting `write` fill a temporary file beside it, then renaming it
/// into place. On any error the temporary file is removed and `target` is untouched.
pub fn write_atomically(target: &Path, write: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    if let Some(dir) = target.parent().filter(|d| !d.as_os_str().is_empty()) {
        if !dir.is_dir() {
            anyhow::bail!("{}: directory does not exist", dir.display());
        }
    }
    let temp = temp_beside(target);
    let result = write(&temp).and_then(|()| {
        fs::rename(&temp, target).with_context(|| format!("{}: cannot write", target.display()))
    });
    if result.is_err() {
        let _ = fs::remove_file(&temp);
    }
    result
}

/// Write `bytes` to `target` atomically.
pub fn write_bytes(target: &Path, bytes: &[u8]) -> Result<()> {
    write_atomically(target, |temp| {
        let mut f = fs::File::create(temp)
            .with_context(|| format!("{}: cannot create", target.display()))?;
        f.write_all(bytes)
            .and_then(|()| f.sync_all())
            .with_context(|| format!("{}: cannot write", target.display()))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_or_leaves_nothing() {
        let dir = std::env::temp_dir().join(format!("scara-output-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let path = dir.join("fitted.toml");
        write_bytes(&path, b"m1 = 0.5\n").unwrap();
        write_bytes(&path, b"m1 = 0.6\n").unwrap();
        assert_eq!(fs::read_to_string(&path).unwrap(), "m1 = 0.6\n");
        // A folder that does not exist: an error naming it, and nothing left behind.
        let bad = dir.join("missing").join("fitted.toml");
        let e = write_bytes(&bad, b"x").unwrap_err();
        assert!(e.to_string().contains("missing"), "{e}");
        // A writer that fails: the target keeps its contents, no temporary file stays.
        let failed = write_atomically(&path, |temp| {
            fs::write(temp, "half")?;
            anyhow::bail!("simulated failure")
        });
        assert!(failed.is_err());
        assert_eq!(fs::read_to_string(&path).unwrap(), "m1 = 0.6\n");
        assert_eq!(
            fs::read_dir(&dir).unwrap().count(),
            1,
            "only fitted.toml remains"
        );
        fs::remove_dir_all(&dir).unwrap();
    }
}
