//! A private temporary directory, removed with everything in it when dropped.
//!
//! Unpacked FMUs live in one: created with mode 0700 under the system temp directory
//! (so other users cannot swap files between unpacking and loading), with a name that
//! `create_dir` refuses to reuse, so two processes or instances never share it.

use std::io;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// A directory that exists exactly as long as this value.
#[derive(Debug)]
pub struct TempDir {
    path: PathBuf,
}

static COUNTER: AtomicU64 = AtomicU64::new(0);

impl TempDir {
    /// Creates `<temp>/<prefix>-<pid>-<n>` with owner-only permissions.
    pub fn new(prefix: &str) -> io::Result<Self> {
        let base = std::env::temp_dir();
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.subsec_nanos())
            .unwrap_or(0);
        for _ in 0..100 {
            let n = COUNTER.fetch_add(1, Ordering::Relaxed);
            let path = base.join(format!("{prefix}-{}-{n}-{nanos:x}", std::process::id()));
            match create_private_dir(&path) {
                Ok(()) => return Ok(Self { path }),
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(e),
            }
        }
        Err(io::Error::other(format!(
            "cannot create a temporary directory in {}",
            base.display()
        )))
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

fn create_private_dir(path: &Path) -> io::Result<()> {
    let mut builder = std::fs::DirBuilder::new();
    #[cfg(unix)]
    {
        use std::os::unix::fs::DirBuilderExt;
        builder.mode(0o700);
    }
    builder.create(path)
}

impl Drop for TempDir {
    fn drop(&mut self) {
        // Nothing useful can be done about a failure here; the directory is in temp.
        let _ = std::fs::remove_dir_all(&self.path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exists_until_dropped_and_is_private() {
        let d = TempDir::new("spindle-tempdir-test").unwrap();
        let p = d.path().to_path_buf();
        std::fs::write(p.join("a"), b"x").unwrap();
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::metadata(&p).unwrap().permissions().mode();
            assert_eq!(mode & 0o077, 0, "group/other have no access");
        }
        let other = TempDir::new("spindle-tempdir-test").unwrap();
        assert_ne!(other.path(), p.as_path());
        drop(d);
        assert!(!p.exists());
    }
}
