//! A file read as named columns, and the errors that name where in it a problem is.

use std::fmt;
use std::path::PathBuf;

/// The values of one column, as far as they were read.
#[derive(Clone, Debug, PartialEq)]
pub enum ColumnData {
    /// Numbers, one per row.
    Numbers(Vec<f64>),
    /// Text, one per row (labels, skill names).
    Texts(Vec<String>),
    /// Not read: no channel uses it (CSV files parse only the columns they need).
    NotRead,
    /// A column that cannot hold a channel: why (its type, or an empty value), as the end of
    /// "column NAME ...", e.g. `is of type Binary, not numbers`.
    Unsupported(String),
}

/// How the rows of a table are named in messages.
#[derive(Clone, Debug, PartialEq)]
pub enum RowNames {
    /// Text lines, 1-based, one per row (a CSV file; the header is line 1).
    Lines(Vec<u64>),
    /// Rows counted from 1 (a Parquet file).
    Rows,
}

/// A file as named columns of equal length.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// The file, for messages.
    pub path: PathBuf,
    /// Column names, in file order.
    pub names: Vec<String>,
    /// One entry per name.
    pub columns: Vec<ColumnData>,
    /// Number of rows.
    pub rows: usize,
    /// How messages name a row.
    pub row_names: RowNames,
}

impl Table {
    /// Where row `row` (0-based) is, for a message.
    pub fn row_ref(&self, row: usize) -> RowRef {
        match &self.row_names {
            RowNames::Lines(lines) => RowRef::Line(lines[row]),
            RowNames::Rows => RowRef::Row(row as u64 + 1),
        }
    }

    /// The numbers of column `index`; an error naming it if it holds no numbers.
    pub fn numbers(&self, index: usize) -> Result<&[f64], TableError> {
        match &self.columns[index] {
            ColumnData::Numbers(values) => Ok(values),
            ColumnData::Texts(_) => Err(self.error(None, Some(index), "holds text, not numbers")),
            ColumnData::NotRead => Err(self.error(None, Some(index), "was not read")),
            ColumnData::Unsupported(why) => Err(self.error(None, Some(index), why)),
        }
    }

    /// An error at a row and column of this table.
    pub fn error(&self, row: Option<usize>, column: Option<usize>, problem: &str) -> TableError {
        TableError {
            path: self.path.clone(),
            row: row.map(|row| self.row_ref(row)),
            column: column.map(|column| self.names[column].clone()),
            problem: problem.to_owned(),
        }
    }

    /// The rows `rows` (0-based, in the order given) as a table of their own, for one
    /// episode of a file of several; rows keep their names.
    pub fn select_rows(&self, rows: &[usize]) -> Table {
        let pick = |values: &Vec<f64>| rows.iter().map(|&row| values[row]).collect();
        Table {
            path: self.path.clone(),
            names: self.names.clone(),
            columns: self
                .columns
                .iter()
                .map(|column| match column {
                    ColumnData::Numbers(values) => ColumnData::Numbers(pick(values)),
                    ColumnData::Texts(texts) => {
                        ColumnData::Texts(rows.iter().map(|&row| texts[row].clone()).collect())
                    }
                    other => other.clone(),
                })
                .collect(),
            rows: rows.len(),
            row_names: match &self.row_names {
                RowNames::Lines(lines) => {
                    RowNames::Lines(rows.iter().map(|&row| lines[row]).collect())
                }
                RowNames::Rows => RowNames::Rows,
            },
        }
    }
}

/// A row of a file, as messages name it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RowRef {
    /// A text line, 1-based.
    Line(u64),
    /// A row, 1-based.
    Row(u64),
}

/// Why a file could not be read as a demonstration: where (file, line or row, column) and what.
///
/// Displays as `FILE:LINE: column NAME: PROBLEM` (or `FILE: row N: ...`), as CSV v1 errors do.
#[derive(Clone, Debug, PartialEq)]
pub struct TableError {
    /// The file.
    pub path: PathBuf,
    /// The line or row, when the problem is in one.
    pub row: Option<RowRef>,
    /// The file's column name, when the problem is in one.
    pub column: Option<String>,
    /// What is wrong, and where it helps, the likely fix.
    pub problem: String,
}

impl TableError {
    /// An error about a whole file.
    pub fn file(path: impl Into<PathBuf>, problem: impl Into<String>) -> TableError {
        TableError {
            path: path.into(),
            row: None,
            column: None,
            problem: problem.into(),
        }
    }
}

impl fmt::Display for TableError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.path.display())?;
        match self.row {
            Some(RowRef::Line(line)) => write!(f, ":{line}: ")?,
            Some(RowRef::Row(row)) => write!(f, ": row {row}: ")?,
            None => write!(f, ": ")?,
        }
        if let Some(column) = &self.column {
            write!(f, "column {column}: ")?;
        }
        write!(f, "{}", self.problem)
    }
}

impl std::error::Error for TableError {}

/// A column to write (a task's segments, a demonstration as Parquet).
#[derive(Clone, Debug, PartialEq)]
pub enum OutColumn {
    /// 64-bit floats.
    F64(Vec<f64>),
    /// 64-bit floats, some empty.
    OptionalF64(Vec<Option<f64>>),
    /// 64-bit integers.
    I64(Vec<i64>),
    /// 8-bit integers.
    I8(Vec<i8>),
    /// Booleans.
    Bool(Vec<bool>),
    /// Text.
    Text(Vec<String>),
}

impl OutColumn {
    /// Row `row` as CSV text: the shortest round-trip form of a number, empty for none.
    fn cell(&self, row: usize) -> String {
        match self {
            OutColumn::F64(values) => skillseg_io::Shortest(values[row]).to_string(),
            OutColumn::OptionalF64(values) => values[row]
                .map(|value| skillseg_io::Shortest(value).to_string())
                .unwrap_or_default(),
            OutColumn::I64(values) => values[row].to_string(),
            OutColumn::I8(values) => values[row].to_string(),
            OutColumn::Bool(values) => values[row].to_string(),
            OutColumn::Text(values) => values[row].clone(),
        }
    }

    fn len(&self) -> usize {
        match self {
            OutColumn::F64(values) => values.len(),
            OutColumn::OptionalF64(values) => values.len(),
            OutColumn::I64(values) => values.len(),
            OutColumn::I8(values) => values.len(),
            OutColumn::Bool(values) => values.len(),
            OutColumn::Text(values) => values.len(),
        }
    }
}

/// Writes named columns of equal length as CSV with a header line.
pub fn write_csv_columns(
    output: impl std::io::Write,
    columns: &[(String, OutColumn)],
) -> std::io::Result<()> {
    let mut writer = csv::Writer::from_writer(output);
    writer.write_record(columns.iter().map(|(name, _)| name))?;
    let rows = columns.first().map_or(0, |(_, column)| column.len());
    for row in 0..rows {
        writer.write_record(columns.iter().map(|(_, column)| column.cell(row)))?;
    }
    writer.flush()
}
