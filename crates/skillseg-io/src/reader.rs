//! Streaming reader of demonstration CSV v1.
//!
//! A hand-rolled line parser rather than the `csv` crate: the format has no quoting, and parsing
//! each line ourselves gives every error its exact line and column name, keeps one reused buffer
//! for the whole file (multi-gigabyte recordings stream in constant memory) and lets the reader
//! validate across lines (time order, label consistency) as it goes.

use crate::error::{ReadError, ReadErrorKind};
use crate::format::{COLUMNS, HEADER, LABEL_COLUMN, QUATERNION_COLUMNS, QUATERNION_TOLERANCE};
use crate::is_gzip;
use flate2::read::MultiGzDecoder;
use skillseg_core::nalgebra::{Quaternion, Vector3};
use skillseg_core::{DemoMeta, Demonstration, GripperState, Sample, Skill};
use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};

/// Read buffer size: large enough that a multi-gigabyte file is read in few system calls.
const BUFFER_BYTES: usize = 1 << 16;

/// The longest line accepted. A v1 line is a few hundred bytes; the cap keeps a file without
/// line breaks (binary data, a wrong file) from being loaded whole into the line buffer.
pub const MAX_LINE_BYTES: usize = 1 << 16;

/// One sample of a file, with the line it came from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Record {
    /// 1-based line number in the (decompressed) file.
    pub line: u64,
    /// The sample.
    pub sample: Sample,
    /// Its ground-truth label, if the file is labelled.
    pub label: Option<Skill>,
}

/// A problem found on a line, before the file name and line number are attached.
type LineError = (Option<&'static str>, ReadErrorKind);

/// Repairs the reader may make instead of rejecting a file, each off by default; FORMAT.md
/// specifies them. Every repair made is listed in [`DemoReader::repairs`] so that the caller
/// can warn about it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Repairs {
    /// Drop a last line that is cut off (no line ending) and does not parse: what a recorder
    /// killed in mid-write leaves.
    pub truncated_last_line: bool,
    /// Drop a line that repeats the previous sample's line exactly (same text, so the same
    /// time): what a driver that re-sends its last sample on a missed cycle writes.
    pub repeated_lines: bool,
}

impl Repairs {
    /// Every repair on.
    pub const ALL: Repairs = Repairs {
        truncated_last_line: true,
        repeated_lines: true,
    };
}

/// A repair the reader made.
#[derive(Clone, Debug, PartialEq)]
pub enum Repair {
    /// The cut-off last line was dropped.
    TruncatedLastLine {
        /// Its line number.
        line: u64,
        /// Why it did not parse.
        problem: String,
    },
    /// Lines repeating the previous line exactly were dropped.
    RepeatedLines {
        /// The first such line.
        first_line: u64,
        /// How many were dropped.
        count: u64,
    },
}

impl std::fmt::Display for Repair {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Repair::TruncatedLastLine { line, problem } => {
                write!(f, "{line}: dropped the cut-off last line ({problem})")
            }
            Repair::RepeatedLines { first_line, count } => write!(
                f,
                "{first_line}: dropped {count} line(s) repeating the previous line exactly \
                 (the first here)"
            ),
        }
    }
}

/// Streams the records of a demonstration CSV v1, validating each line as it is read.
///
/// The iterator yields `Ok(record)` per sample, or one `Err` and then ends. Besides per-field
/// checks it enforces, across lines, strictly increasing time and labels that are either all
/// present or all absent; a file with a header and no samples yields [`ReadErrorKind::NoSamples`].
pub struct DemoReader<R> {
    input: R,
    path: PathBuf,
    has_label_column: bool,
    /// Number of the last line read.
    line: u64,
    /// Whether the last line read ended in a line ending (else it ended the input).
    line_terminated: bool,
    buffer: Vec<u8>,
    /// The previous sample's line, kept only to recognise an exact repeat.
    previous_text: Vec<u8>,
    allowed: Repairs,
    repairs: Vec<Repair>,
    /// Time and line of the previous sample.
    previous: Option<(f64, u64)>,
    /// Whether the first sample had a label, and its line: every later sample must agree.
    first_labelled: Option<(bool, u64)>,
    /// The first of a run of blank lines: fine at the end of a file, an error before more data.
    pending_blank: Option<u64>,
    finished: bool,
}

impl DemoReader<Box<dyn BufRead + Send>> {
    /// Opens a file, decompressing it if its name ends in `.gz`, and reads its header.
    pub fn open(path: impl AsRef<Path>) -> Result<Self, ReadError> {
        let path = path.as_ref();
        let file = File::open(path).map_err(|err| ReadError {
            path: path.to_owned(),
            line: None,
            column: None,
            kind: ReadErrorKind::Io(err),
        })?;
        let input: Box<dyn BufRead + Send> = if is_gzip(path) {
            Box::new(BufReader::with_capacity(
                BUFFER_BYTES,
                MultiGzDecoder::new(BufReader::with_capacity(BUFFER_BYTES, file)),
            ))
        } else {
            Box::new(BufReader::with_capacity(BUFFER_BYTES, file))
        };
        DemoReader::new(input, path)
    }
}

impl<R: BufRead> DemoReader<R> {
    /// Reads the header from `input`; `path` names the source in errors.
    pub fn new(input: R, path: impl Into<PathBuf>) -> Result<Self, ReadError> {
        let mut reader = DemoReader {
            input,
            path: path.into(),
            has_label_column: false,
            line: 0,
            line_terminated: false,
            buffer: Vec::with_capacity(256),
            previous_text: Vec::new(),
            allowed: Repairs::default(),
            repairs: Vec::new(),
            previous: None,
            first_labelled: None,
            pending_blank: None,
            finished: false,
        };
        reader.read_header()?;
        Ok(reader)
    }

    /// Allows the given repairs (none by default) for the rest of the file.
    pub fn with_repairs(mut self, allowed: Repairs) -> Self {
        self.allowed = allowed;
        if allowed.repeated_lines {
            self.previous_text.reserve(256);
        }
        self
    }

    /// The repairs made so far, in file order; complete once the iterator has ended.
    pub fn repairs(&self) -> &[Repair] {
        &self.repairs
    }

    /// The file being read, as given.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Whether the header has a `label` column (its cells may still all be empty).
    pub fn has_label_column(&self) -> bool {
        self.has_label_column
    }

    /// Reads every remaining record into a demonstration whose source is the path.
    pub fn read_all(self) -> Result<Demonstration, ReadError> {
        self.read_all_repaired().map(|(demo, _)| demo)
    }

    /// Reads every remaining record into a demonstration, with the repairs made on the way.
    pub fn read_all_repaired(mut self) -> Result<(Demonstration, Vec<Repair>), ReadError> {
        let demo = self.read_remaining()?;
        Ok((demo, std::mem::take(&mut self.repairs)))
    }

    /// Reads every remaining record into a demonstration, keeping the reader (and so its
    /// [`DemoReader::repairs`]).
    pub fn read_remaining(&mut self) -> Result<Demonstration, ReadError> {
        let path = self.path.clone();
        let mut samples = Vec::new();
        let mut labels = Vec::new();
        for record in self.by_ref() {
            let record = record?;
            samples.push(record.sample);
            labels.extend(record.label);
        }
        // The reader guarantees all-or-none labels, so a partial vector cannot occur.
        let labels = (!labels.is_empty()).then_some(labels);
        let meta = DemoMeta {
            source: path.display().to_string(),
            nominal_rate_hz: None,
        };
        Demonstration::new(meta, samples, labels).map_err(|err| ReadError {
            path,
            line: None,
            column: None,
            kind: ReadErrorKind::Demonstration(err),
        })
    }

    fn error(&self, line: Option<u64>, (column, kind): LineError) -> ReadError {
        ReadError {
            path: self.path.clone(),
            line,
            column,
            kind,
        }
    }

    /// Reads the next line into the buffer without its line ending; `false` at end of input.
    fn next_line(&mut self) -> Result<bool, ReadError> {
        self.buffer.clear();
        let read = (&mut self.input)
            .take(MAX_LINE_BYTES as u64)
            .read_until(b'\n', &mut self.buffer)
            .map_err(|err| self.error(Some(self.line + 1), (None, ReadErrorKind::Io(err))))?;
        if read == 0 {
            return Ok(false);
        }
        self.line += 1;
        if read == MAX_LINE_BYTES && self.buffer.last() != Some(&b'\n') {
            let kind = ReadErrorKind::LineTooLong {
                limit: MAX_LINE_BYTES,
            };
            return Err(self.error(Some(self.line), (None, kind)));
        }
        self.line_terminated = self.buffer.last() == Some(&b'\n');
        if self.line_terminated {
            self.buffer.pop();
        }
        if self.buffer.last() == Some(&b'\r') {
            self.buffer.pop();
        }
        Ok(true)
    }

    fn text(&self) -> Result<&str, ReadError> {
        std::str::from_utf8(&self.buffer)
            .map_err(|_| self.error(Some(self.line), (None, ReadErrorKind::NotUtf8)))
    }

    fn read_header(&mut self) -> Result<(), ReadError> {
        if !self.next_line()? {
            return Err(self.error(None, (None, ReadErrorKind::Empty { expected: HEADER })));
        }
        let text = self.text()?;
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        if text.trim().is_empty() {
            // Only blank lines is as good as empty; blank lines before a header are not.
            while self.next_line()? {
                if !self.text()?.trim().is_empty() {
                    return Err(self.error(Some(1), (None, ReadErrorKind::MissingHeader(HEADER))));
                }
            }
            return Err(self.error(None, (None, ReadErrorKind::Empty { expected: HEADER })));
        }
        match check_header(text) {
            Ok(has_label_column) => {
                self.has_label_column = has_label_column;
                Ok(())
            }
            Err(problem) => Err(self.error(Some(self.line), problem)),
        }
    }

    fn next_record(&mut self) -> Result<Option<Record>, ReadError> {
        loop {
            if !self.next_line()? {
                if self.previous.is_none() {
                    return Err(self.error(None, (None, ReadErrorKind::NoSamples)));
                }
                return Ok(None);
            }
            if self.text()?.trim().is_empty() {
                self.pending_blank.get_or_insert(self.line);
                continue;
            }
            if let Some(blank) = self.pending_blank {
                return Err(self.error(Some(blank), (None, ReadErrorKind::EmptyLine)));
            }
            let line = self.line;
            if self.allowed.repeated_lines
                && self.previous.is_some()
                && self.buffer == self.previous_text
            {
                match self.repairs.last_mut() {
                    Some(Repair::RepeatedLines { first_line, count })
                        if *first_line + *count == line =>
                    {
                        *count += 1
                    }
                    _ => self.repairs.push(Repair::RepeatedLines {
                        first_line: line,
                        count: 1,
                    }),
                }
                continue;
            }
            let record = match parse_record(
                self.text()?,
                line,
                self.has_label_column,
                self.previous,
                self.first_labelled,
            ) {
                Ok(record) => record,
                // Without a line ending, this line ended the input: the recorder stopped
                // mid-line. (With one, it is a bad line like any other.)
                Err(problem)
                    if self.allowed.truncated_last_line
                        && !self.line_terminated
                        && self.previous.is_some() =>
                {
                    let (column, kind) = problem;
                    let problem = match column {
                        Some(column) => format!("column {column}: {kind}"),
                        None => kind.to_string(),
                    };
                    self.repairs
                        .push(Repair::TruncatedLastLine { line, problem });
                    return Ok(None);
                }
                Err(problem) => return Err(self.error(Some(line), problem)),
            };
            self.previous = Some((record.sample.time, line));
            self.first_labelled
                .get_or_insert((record.label.is_some(), line));
            if self.allowed.repeated_lines {
                std::mem::swap(&mut self.buffer, &mut self.previous_text);
            }
            return Ok(Some(record));
        }
    }
}

impl<R: BufRead> Iterator for DemoReader<R> {
    type Item = Result<Record, ReadError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.finished {
            return None;
        }
        let result = self.next_record().transpose();
        // After an error or at the end, stop: later lines cannot be trusted to line up.
        if !matches!(result, Some(Ok(_))) {
            self.finished = true;
        }
        result
    }
}

/// Reads a whole demonstration file (`.csv` or `.csv.gz`), checking every line.
pub fn read_demonstration(path: impl AsRef<Path>) -> Result<Demonstration, ReadError> {
    DemoReader::open(path)?.read_all()
}

/// Checks a header line (without BOM); returns whether it has the `label` column.
fn check_header(text: &str) -> Result<bool, LineError> {
    let names: Vec<&str> = text.split(',').map(str::trim).collect();
    check_columns(&names)
}

/// Checks column names as the header of a file is checked (the same rules and messages, for
/// tables that are not files, such as a data frame); returns whether the `label` column is
/// there. An error names the column concerned, where there is one, and the problem.
pub fn check_columns(names: &[&str]) -> Result<bool, (Option<&'static str>, ReadErrorKind)> {
    let known = |name: &str| COLUMNS.contains(&name) || name == LABEL_COLUMN;
    let has_label_column = names.contains(&LABEL_COLUMN);
    if names.len() == COLUMNS.len() + usize::from(has_label_column)
        && names
            .iter()
            .zip(COLUMNS)
            .all(|(found, expected)| *found == expected)
    {
        return Ok(has_label_column);
    }
    if let Some((index, unknown)) = names.iter().enumerate().find(|(_, name)| !known(name)) {
        let kind = if unknown.parse::<f64>().is_ok() {
            ReadErrorKind::MissingHeader(HEADER)
        } else {
            ReadErrorKind::UnknownColumn {
                found: (*unknown).to_owned(),
                position: index + 1,
                expected: HEADER,
            }
        };
        return Err((None, kind));
    }
    let all_names = COLUMNS.iter().chain([&LABEL_COLUMN]);
    for name in all_names.clone() {
        if names.iter().filter(|found| *found == name).count() > 1 {
            return Err((Some(*name), ReadErrorKind::DuplicateColumn));
        }
    }
    let missing: Vec<&'static str> = COLUMNS
        .iter()
        .copied()
        .filter(|name| !names.contains(name))
        .collect();
    if !missing.is_empty() {
        return Err((None, ReadErrorKind::MissingColumns { missing }));
    }
    // All known, none twice, none missing: the order is wrong.
    let (found, expected) = names
        .iter()
        .zip(all_names)
        .find(|(found, expected)| *found != *expected)
        .map(|(found, expected)| ((*found).to_owned(), *expected))
        .unwrap_or_default();
    Err((
        Some(expected),
        ReadErrorKind::ReorderedColumns {
            found,
            expected,
            order: HEADER,
        },
    ))
}

fn parse_number(field: &str) -> Result<f64, ReadErrorKind> {
    let field = field.trim();
    if field.is_empty() {
        return Err(ReadErrorKind::EmptyField);
    }
    let value: f64 = field
        .parse()
        .map_err(|_| ReadErrorKind::NotANumber(field.to_owned()))?;
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ReadErrorKind::NonFinite(field.to_owned()))
    }
}

fn parse_gripper_state(field: &str) -> Result<GripperState, ReadErrorKind> {
    let field = field.trim();
    let invalid = || ReadErrorKind::GripperState(field.to_owned());
    // Integral floats ("1.0") are accepted: some exporters write every column as float.
    let value: f64 = field.parse().map_err(|_| invalid())?;
    if value.fract() != 0.0 || value.abs() > 1.0 {
        return Err(invalid());
    }
    GripperState::from_code(value as i64).map_err(|_| invalid())
}

fn parse_label(field: &str) -> Result<Option<Skill>, ReadErrorKind> {
    let field = field.trim();
    if field.is_empty() {
        return Ok(None);
    }
    match field.parse::<Skill>() {
        // `contact` is internal to the symbolic layer and never ground truth.
        Ok(Skill::Contact) | Err(_) => Err(ReadErrorKind::UnknownLabel {
            found: field.to_owned(),
        }),
        Ok(skill) => Ok(Some(skill)),
    }
}

/// Parses and validates one data line given what came before it.
fn parse_record(
    text: &str,
    line: u64,
    has_label_column: bool,
    previous: Option<(f64, u64)>,
    first_labelled: Option<(bool, u64)>,
) -> Result<Record, LineError> {
    let expected = COLUMNS.len() + usize::from(has_label_column);
    let found = text.bytes().filter(|&b| b == b',').count() + 1;
    if found != expected {
        // Name the first missing column; an extra field has no column to name.
        let column = COLUMNS.iter().chain([&LABEL_COLUMN]).nth(found).copied();
        let column = if found < expected { column } else { None };
        return Err((column, ReadErrorKind::FieldCount { expected, found }));
    }
    let mut fields = text.split(',');
    let mut values = [0.0; COLUMNS.len() - 1];
    for (value, (name, field)) in values.iter_mut().zip(COLUMNS.iter().zip(fields.by_ref())) {
        *value = parse_number(field).map_err(|kind| (Some(*name), kind))?;
    }
    let [
        time,
        pos_x,
        pos_y,
        pos_z,
        quat_w,
        quat_x,
        quat_y,
        quat_z,
        force_x,
        force_y,
        force_z,
        torque_x,
        torque_y,
        torque_z,
        gripper_width,
    ] = values;
    if let Some((previous, previous_line)) = previous
        && time <= previous
    {
        return Err((
            Some("time"),
            ReadErrorKind::TimeNotIncreasing {
                time,
                previous,
                previous_line,
            },
        ));
    }
    let orientation = Quaternion::new(quat_w, quat_x, quat_y, quat_z);
    let norm = orientation.norm();
    if (norm - 1.0).abs() > QUATERNION_TOLERANCE {
        return Err((
            Some(QUATERNION_COLUMNS),
            ReadErrorKind::QuaternionNorm {
                norm,
                tolerance: QUATERNION_TOLERANCE,
            },
        ));
    }
    let gripper_state = parse_gripper_state(fields.next().unwrap_or_default())
        .map_err(|kind| (Some("gripper_state"), kind))?;
    let label = match fields.next() {
        Some(field) => parse_label(field).map_err(|kind| (Some(LABEL_COLUMN), kind))?,
        None => None,
    };
    if let Some((first_has_label, first_line)) = first_labelled
        && first_has_label != label.is_some()
    {
        return Err((
            Some(LABEL_COLUMN),
            ReadErrorKind::MixedLabels {
                this_empty: label.is_none(),
                first_line,
            },
        ));
    }
    Ok(Record {
        line,
        sample: Sample {
            time,
            position: Vector3::new(pos_x, pos_y, pos_z),
            orientation,
            force: Vector3::new(force_x, force_y, force_z),
            torque: Vector3::new(torque_x, torque_y, torque_z),
            gripper_width,
            gripper_state,
        },
        label,
    })
}
