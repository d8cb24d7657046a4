use std::fmt;
use std::io;
use std::path::PathBuf;
use thiserror::Error;

/// Why a demonstration file could not be read: where (file, line, column) and what is wrong.
///
/// Displays as `FILE:LINE: column NAME: PROBLEM`, the form compilers use, so that editors and
/// terminals can jump to the spot.
#[derive(Debug)]
pub struct ReadError {
    /// The file being read.
    pub path: PathBuf,
    /// 1-based line number, when the problem is on a particular line.
    pub line: Option<u64>,
    /// The column (by its header name) the problem is in, when it is in one.
    pub column: Option<&'static str>,
    /// What is wrong.
    pub kind: ReadErrorKind,
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.path.display())?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        write!(f, ": ")?;
        if let Some(column) = self.column {
            write!(f, "column {column}: ")?;
        }
        write!(f, "{}", self.kind)
    }
}

impl std::error::Error for ReadError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match &self.kind {
            ReadErrorKind::Io(err) => Some(err),
            _ => None,
        }
    }
}

/// The problems a demonstration CSV can have.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ReadErrorKind {
    /// The file could not be opened or read (including a corrupt gzip stream).
    #[error("cannot read: {0}")]
    Io(#[from] io::Error),
    /// Not even a header line.
    #[error("the file is empty (expected the header line `{expected}`, optionally `,label`)")]
    Empty {
        /// The header a v1 file starts with.
        expected: &'static str,
    },
    /// The first line is not a header (blank, or data).
    #[error("the first line must be the header `{0}`, optionally followed by `,label`")]
    MissingHeader(&'static str),
    /// A header line but no samples after it.
    #[error("the file has a header but no samples")]
    NoSamples,
    /// A line longer than any v1 line can be: most likely not a CSV file at all.
    #[error("the line is longer than {limit} bytes; is this a demonstration CSV?")]
    LineTooLong {
        /// The longest line accepted, bytes.
        limit: usize,
    },
    /// A line is not valid UTF-8.
    #[error("the line is not valid UTF-8 text")]
    NotUtf8,
    /// A header column that v1 does not define.
    #[error(
        "unknown header column `{found}` (field {position}); the header must be exactly \
         `{expected}`, optionally followed by `,label`"
    )]
    UnknownColumn {
        /// The name found.
        found: String,
        /// Its 1-based position in the header.
        position: usize,
        /// The header a v1 file starts with.
        expected: &'static str,
    },
    /// A header column that appears more than once.
    #[error("header column appears more than once")]
    DuplicateColumn,
    /// Required header columns that are absent.
    #[error("header is missing column(s) {}", backticked(.missing))]
    MissingColumns {
        /// The absent columns, in format order.
        missing: Vec<&'static str>,
    },
    /// Every column is present but not in the order of the format.
    #[error(
        "header columns are out of order: found `{found}` where `{expected}` belongs \
         (order: `{order}`)"
    )]
    ReorderedColumns {
        /// The column found at the position.
        found: String,
        /// The column the format has at that position.
        expected: &'static str,
        /// The header a v1 file starts with.
        order: &'static str,
    },
    /// A data line with too few or too many fields.
    #[error(
        "expected {expected} fields as in the header, found {found} ({})",
        if .found < .expected {
            "the line ends before this column"
        } else {
            "too many; a decimal comma?"
        }
    )]
    FieldCount {
        /// Fields the header announces.
        expected: usize,
        /// Fields on the line.
        found: usize,
    },
    /// A blank line followed by more data.
    #[error("empty line inside the data")]
    EmptyLine,
    /// A field with nothing in it.
    #[error("the field is empty")]
    EmptyField,
    /// A field that is not a number.
    #[error("`{0}` is not a number")]
    NotANumber(String),
    /// A field that is NaN or infinite.
    #[error("`{0}` is not a finite number")]
    NonFinite(String),
    /// A timestamp not later than the one before it.
    #[error(
        "time {time} is not after the previous sample's time {previous} (line {previous_line})"
    )]
    TimeNotIncreasing {
        /// This line's time.
        time: f64,
        /// The previous sample's time.
        previous: f64,
        /// The previous sample's line.
        previous_line: u64,
    },
    /// A quaternion whose length is too far from one to be a rounded unit quaternion.
    #[error(
        "quaternion length {norm} is not 1 (a tolerance of {tolerance} covers rounding; \
         is this a quaternion of the sensor frame, w first?)"
    )]
    QuaternionNorm {
        /// The quaternion's Euclidean length.
        norm: f64,
        /// The accepted deviation from 1.
        tolerance: f64,
    },
    /// A gripper state other than -1, 0 or 1.
    #[error("`{0}` is not a gripper state (-1 no object, 0 fingers moving, 1 object held)")]
    GripperState(String),
    /// A label that names no concrete skill.
    #[error("unknown label `{found}` (valid labels: {})", valid_labels())]
    UnknownLabel {
        /// The text found.
        found: String,
    },
    /// Some label cells are empty and others are not.
    #[error(
        "label cells must be all empty (unlabelled) or all filled; this one is {}, \
         the first sample's (line {first_line}) is {}",
        if *.this_empty { "empty" } else { "filled" },
        if *.this_empty { "filled" } else { "empty" }
    )]
    MixedLabels {
        /// Whether the offending cell is the empty one.
        this_empty: bool,
        /// Line of the first sample, which set whether the file is labelled.
        first_line: u64,
    },
    /// The samples do not form a valid demonstration (the line checks should make this
    /// impossible; kept so that a gap between the two is an error, not a panic).
    #[error("{0}")]
    Demonstration(#[from] skillseg_core::DemonstrationError),
}

fn backticked(names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn valid_labels() -> String {
    skillseg_core::Skill::CONCRETE
        .iter()
        .map(|s| s.name())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Why a file could not be written or listed.
#[derive(Debug, Error)]
#[error("{}: {source}", .path.display())]
pub struct FileError {
    /// The file or directory concerned.
    pub path: PathBuf,
    /// The underlying failure.
    #[source]
    pub source: io::Error,
}

/// Why a JSON file could not be read.
#[derive(Debug, Error)]
pub enum JsonReadError {
    /// The file could not be opened or read.
    #[error("{}: cannot read: {source}", .path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying failure.
        #[source]
        source: io::Error,
    },
    /// The file is not JSON of the expected shape; the message says at which line and column.
    #[error("{}: {source}", .path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's error, with line and column.
        #[source]
        source: serde_json::Error,
    },
}
