//! Writing a file so that a reader sees the old content or the new, never a part.

use std::io::Write;
use std::path::{Path, PathBuf};

/// A file that could not be written; the file it was meant for is left as it was.
///
/// It shows the file; the I/O error is its [`source`](std::error::Error::source).
#[derive(Debug, thiserror::Error)]
#[error("cannot write {}", path.display())]
pub struct WriteError {
    path: PathBuf,
    #[source]
    source: std::io::Error,
}

impl WriteError {
    /// The file that was to be written.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// The bare I/O error, for a caller whose own error already names the file.
impl From<WriteError> for std::io::Error {
    fn from(e: WriteError) -> std::io::Error {
        e.source
    }
}

/// Writes `bytes` to `path` atomically and durably: into a new temporary file in the same
/// directory, synced, renamed over `path`, and the directory synced so that the rename
/// survives a crash.
///
/// On any failure the temporary file is removed and an existing `path` keeps its old
/// content. The new file gets the permissions [`std::fs::write`] would give it (`0o666`
/// less the umask), and a failure reads as the system's error, as with `std::fs::write`.
pub fn write_atomically(path: impl AsRef<Path>, bytes: &[u8]) -> Result<(), WriteError> {
    let path = path.as_ref();
    replace(path, bytes, None).map_err(|source| WriteError {
        path: path.to_path_buf(),
        source,
    })
}

/// [`write_atomically`] for a secret: the file is readable and writable by its owner only
/// (mode 0o600) from the moment it is created.
pub fn write_secret_atomically(path: impl AsRef<Path>, bytes: &[u8]) -> Result<(), WriteError> {
    let path = path.as_ref();
    replace(path, bytes, Some(0o600)).map_err(|source| WriteError {
        path: path.to_path_buf(),
        source,
    })
}

fn replace(path: &Path, bytes: &[u8], mode: Option<u32>) -> std::io::Result<()> {
    let dir = match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir,
        _ => Path::new("."),
    };
    let mut prefix = std::ffi::OsString::from(".");
    prefix.push(path.file_name().unwrap_or_default());
    prefix.push(".");
    // Opened as `std::fs::write` opens a file (mode 0o666 less the umask, not tempfile's
    // owner-only 0o600), and through the plain `File` so that errors are the system's own,
    // without the random temporary name. Dropping the temporary file removes it.
    let mut file = tempfile::Builder::new()
        .prefix(&prefix)
        .suffix(".tmp")
        .make_in(dir, |temp| {
            let mut options = std::fs::OpenOptions::new();
            options.write(true).create_new(true);
            #[cfg(unix)]
            if let Some(mode) = mode {
                std::os::unix::fs::OpenOptionsExt::mode(&mut options, mode);
            }
            options.open(temp)
        })?;
    file.as_file_mut().write_all(bytes)?;
    file.as_file().sync_all()?;
    file.persist(path).map_err(|e| e.error)?;
    sync_dir(dir)
}

/// Makes a rename in `dir` durable.
#[cfg(unix)]
fn sync_dir(dir: &Path) -> std::io::Result<()> {
    std::fs::File::open(dir)?.sync_all()
}

#[cfg(not(unix))]
fn sync_dir(_dir: &Path) -> std::io::Result<()> {
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn writes_and_replaces_leaving_no_temporary_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.json");
        write_atomically(&path, b"first").unwrap();
        write_atomically(&path, b"second").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"second");
        assert_eq!(names(dir.path()), ["out.json"]);
    }

    #[cfg(unix)]
    #[test]
    fn the_file_gets_the_permissions_of_a_plain_write() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let plain = dir.path().join("plain");
        std::fs::write(&plain, b"x").unwrap();
        let atomic = dir.path().join("atomic");
        write_atomically(&atomic, b"x").unwrap();
        let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode();
        assert_eq!(mode(&atomic), mode(&plain));
    }

    #[test]
    fn a_failed_rename_removes_the_temporary_file_and_names_the_target() {
        let dir = tempfile::tempdir().unwrap();
        // A file cannot be renamed over a directory that holds something.
        let target = dir.path().join("taken");
        std::fs::create_dir(&target).unwrap();
        std::fs::write(target.join("inside"), b"old").unwrap();
        let err = write_atomically(&target, b"new").unwrap_err();
        assert_eq!(err.path(), target);
        assert!(err.to_string().contains("taken"), "{err}");
        assert!(std::error::Error::source(&err).is_some());
        assert_eq!(names(dir.path()), ["taken"], "the temporary file is gone");
        assert_eq!(std::fs::read(target.join("inside")).unwrap(), b"old");
    }

    #[test]
    fn a_missing_directory_is_an_error_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("absent").join("out.json");
        let err = write_atomically(&path, b"x").unwrap_err();
        assert_eq!(err.to_string(), format!("cannot write {}", path.display()));
        let io: std::io::Error = err.into();
        assert_eq!(io.kind(), std::io::ErrorKind::NotFound);
        // The system's message, not one naming the random temporary file.
        let plain = std::fs::write(&path, b"x").unwrap_err();
        assert_eq!(io.to_string(), plain.to_string());
    }
}
