//! Finding the demonstration files of a directory.

use crate::error::FileError;
use std::fs;
use std::io;
use std::path::{Path, PathBuf};

/// Whether a file name is that of a demonstration CSV (`.csv` or `.csv.gz`, any case).
pub fn is_demonstration_file(path: &Path) -> bool {
    let Some(name) = path.file_name().and_then(|name| name.to_str()) else {
        return false;
    };
    let name = name.to_ascii_lowercase();
    name.ends_with(".csv") || name.ends_with(".csv.gz")
}

/// The demonstration files (`.csv`, `.csv.gz`) directly inside `directory`, sorted by name so
/// that every run sees them in the same order. Hidden files (such as the temporary files of an
/// unfinished atomic write) are skipped.
pub fn list_demonstrations(directory: impl AsRef<Path>) -> Result<Vec<PathBuf>, FileError> {
    let directory = directory.as_ref();
    let error = |source: io::Error| FileError {
        path: directory.to_owned(),
        source,
    };
    let mut files = Vec::new();
    for entry in fs::read_dir(directory).map_err(error)? {
        let path = entry.map_err(error)?.path();
        let hidden = path
            .file_name()
            .is_some_and(|name| name.to_string_lossy().starts_with('.'));
        if !hidden && is_demonstration_file(&path) && path.is_file() {
            files.push(path);
        }
    }
    files.sort();
    Ok(files)
}
