//! Atomic file output and JSON helpers.

use crate::error::{FileError, JsonReadError};
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::fs::File;
use std::io::{self, BufReader, BufWriter, Write};
use std::path::Path;

/// Writes a file atomically: `write` fills a temporary file in the same directory, which is
/// flushed, synced to disk and renamed over `path`.
///
/// A crash or kill at any moment leaves either the old file or the complete new one, never a
/// mix; if `write` fails the temporary file is removed and `path` is untouched. A new file gets
/// the usual permissions (0666 less the umask), not the temporary file's private ones.
pub fn write_atomic<F>(path: impl AsRef<Path>, write: F) -> Result<(), FileError>
where
    F: FnOnce(&mut dyn Write) -> io::Result<()>,
{
    let path = path.as_ref();
    write_atomic_inner(path, Visibility::Usual, write).map_err(|source| FileError {
        path: path.to_owned(),
        source,
    })
}

/// Like [`write_atomic`], for secrets: the file is readable and writable by its owner only
/// (mode 0600 on Unix) from the moment it exists, so no other user can read it even briefly.
pub fn write_atomic_private<F>(path: impl AsRef<Path>, write: F) -> Result<(), FileError>
where
    F: FnOnce(&mut dyn Write) -> io::Result<()>,
{
    let path = path.as_ref();
    write_atomic_inner(path, Visibility::Private, write).map_err(|source| FileError {
        path: path.to_owned(),
        source,
    })
}

/// Who may read a file written atomically.
#[derive(Clone, Copy, PartialEq)]
enum Visibility {
    /// 0666 less the umask, as any new file.
    Usual,
    /// The owner only: the temporary file's own 0600.
    Private,
}

fn write_atomic_inner<F>(path: &Path, visibility: Visibility, write: F) -> io::Result<()>
where
    F: FnOnce(&mut dyn Write) -> io::Result<()>,
{
    let name = path.file_name().ok_or_else(|| {
        io::Error::new(io::ErrorKind::InvalidInput, "the path does not name a file")
    })?;
    // Same directory, so the rename never crosses file systems and is atomic.
    let directory = match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent,
        _ => Path::new("."),
    };
    // Hidden, and named after its target, so a leftover from a crash is recognisable.
    let prefix = format!(".{}.", name.to_string_lossy());
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(".tmp");
    #[cfg(unix)]
    if visibility == Visibility::Usual {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let temporary = builder.tempfile_in(directory)?;
    {
        let mut output = BufWriter::new(temporary.as_file());
        write(&mut output)?;
        output.flush()?;
    }
    temporary.as_file().sync_all()?;
    temporary.persist(path).map_err(|err| err.error)?;
    // Sync the directory too, so that the rename itself survives a power loss.
    #[cfg(unix)]
    File::open(directory)?.sync_all()?;
    Ok(())
}

/// Writes `value` as pretty-printed JSON, atomically.
pub fn write_json<T: Serialize + ?Sized>(
    path: impl AsRef<Path>,
    value: &T,
) -> Result<(), FileError> {
    write_atomic(path, |output| {
        serde_json::to_writer_pretty(&mut *output, value)?;
        output.write_all(b"\n")
    })
}

/// Reads a JSON file into `T`; parse errors give the line and column.
pub fn read_json<T: DeserializeOwned>(path: impl AsRef<Path>) -> Result<T, JsonReadError> {
    let path = path.as_ref();
    let file = File::open(path).map_err(|source| JsonReadError::Io {
        path: path.to_owned(),
        source,
    })?;
    serde_json::from_reader(BufReader::new(file)).map_err(|source| JsonReadError::Parse {
        path: path.to_owned(),
        source,
    })
}
