//! Files of skillseg: demonstration CSV v1 (plain or gzipped), JSON, and atomic writes.
//!
//! The CSV format is documented in `FORMAT.md` beside this crate's manifest. Reading streams:
//! [`DemoReader`] yields one validated [`Record`] per line in constant memory, and
//! [`read_demonstration`] collects them. Every rejection is a [`ReadError`] naming the file,
//! line, column and problem. Every output goes through [`write_atomic`], so a crash leaves the
//! old file or the new one.

mod atomic;
mod directory;
mod error;
mod format;
mod hash;
mod reader;
mod writer;

pub use atomic::{read_json, write_atomic, write_atomic_private, write_json};
pub use directory::{is_demonstration_file, list_demonstrations};
pub use error::{FileError, JsonReadError, ReadError, ReadErrorKind};
pub use format::{COLUMNS, HEADER, LABEL_COLUMN, QUATERNION_TOLERANCE, Shortest};
pub use hash::sha256_hex;
pub use reader::{
    DemoReader, MAX_LINE_BYTES, Record, Repair, Repairs, check_columns, read_demonstration,
};
pub use writer::{DemoWriter, write_csv, write_demonstration};

use std::path::Path;

/// Whether a path is gzip-compressed by its name (`.gz`, any case).
fn is_gzip(path: &Path) -> bool {
    path.extension()
        .is_some_and(|extension| extension.eq_ignore_ascii_case("gz"))
}
