//! Writing output files so that a failure never leaves a half-written one behind.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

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

/// The files one command writes, produced together or not at all: each is written to a
/// temporary file beside its target, and only [`Outputs::commit`] renames them all into
/// place. Dropped without a commit (an error on the way), it removes what it staged and
/// leaves every target as it was.
/// It can be shared between threads that stage files in parallel.
#[derive(Debug, Default)]
pub struct Outputs {
    staged: Mutex<Vec<(PathBuf, PathBuf)>>,
}

impl Outputs {
    /// Nothing staged yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Stage `target`: it must be a path whose folder exists and that is not something
    /// other than a regular file (a device, a folder); `write` fills the temporary file.
    pub fn stage(&self, target: &Path, write: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
        if let Some(dir) = target.parent().filter(|d| !d.as_os_str().is_empty()) {
            if !dir.is_dir() {
                anyhow::bail!("{}: directory does not exist", dir.display());
            }
        }
        if let Ok(meta) = fs::symlink_metadata(target) {
            if !meta.file_type().is_file() {
                anyhow::bail!(
                    "{}: exists and is not a regular file; give a file path",
                    target.display()
                );
            }
        }
        let temp = temp_beside(target);
        match write(&temp) {
            Ok(()) => {
                self.staged
                    .lock()
                    .unwrap_or_else(|poisoned| poisoned.into_inner())
                    .push((temp, target.to_path_buf()));
                Ok(())
            }
            Err(e) => {
                let _ = fs::remove_file(&temp);
                Err(e)
            }
        }
    }

    /// Stage `bytes` as `target`.
    pub fn stage_bytes(&self, target: &Path, bytes: &[u8]) -> Result<()> {
        self.stage(target, |temp| {
            let mut f = fs::File::create(temp)
                .with_context(|| format!("{}: cannot create", target.display()))?;
            f.write_all(bytes)
                .and_then(|()| f.sync_all())
                .with_context(|| format!("{}: cannot write", target.display()))
        })
    }

    /// Rename every staged file into place, in the order staged.
    pub fn commit(self) -> Result<()> {
        let staged = std::mem::take(
            &mut *self
                .staged
                .lock()
                .unwrap_or_else(|poisoned| poisoned.into_inner()),
        );
        for (temp, target) in staged {
            fs::rename(&temp, &target)
                .with_context(|| format!("{}: cannot write", target.display()))?;
        }
        Ok(())
    }
}

impl Drop for Outputs {
    fn drop(&mut self) {
        let staged = self
            .staged
            .get_mut()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        for (temp, _) in staged.iter() {
            let _ = fs::remove_file(temp);
        }
    }
}

/// Write `bytes` to `target` atomically.
pub fn write_bytes(target: &Path, bytes: &[u8]) -> Result<()> {
    let out = Outputs::new();
    out.stage_bytes(target, bytes)?;
    out.commit()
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
        let failed = Outputs::new().stage(&path, |temp| {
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

    #[test]
    fn outputs_are_written_together_or_not_at_all() {
        let dir = std::env::temp_dir().join(format!("scara-outputs-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let (a, b) = (dir.join("run.csv"), dir.join("missing").join("run.png"));
        let out = Outputs::new();
        out.stage_bytes(&a, b"time\n").unwrap();
        assert!(!a.exists(), "nothing is in place before the commit");
        assert!(out.stage_bytes(&b, b"png").is_err());
        drop(out);
        assert_eq!(
            fs::read_dir(&dir).unwrap().count(),
            0,
            "no file, no temporary"
        );
        // A target that exists and is not a regular file is refused.
        let out = Outputs::new();
        let e = out.stage_bytes(&dir, b"x").unwrap_err().to_string();
        assert!(e.contains("not a regular file"), "{e}");
        // Both staged, both in place after the commit.
        let c = dir.join("run.png");
        let out = Outputs::new();
        out.stage_bytes(&a, b"1").unwrap();
        out.stage_bytes(&c, b"2").unwrap();
        out.commit().unwrap();
        assert_eq!(fs::read(&a).unwrap(), b"1");
        assert_eq!(fs::read(&c).unwrap(), b"2");
        fs::remove_dir_all(&dir).unwrap();
    }
}
