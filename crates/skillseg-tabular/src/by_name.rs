//! CSV files of any layout: columns found by name in any order, through a column map.
//!
//! The `csv` crate rather than the CSV v1 reader's own parser: files from other tools quote
//! fields, use `;` or tabs, and carry text columns we skip. Only the columns a channel uses
//! are parsed, so extra columns of any content cost nothing and cannot fail the file.

use crate::assemble::{Assembled, assemble};
use crate::map::ColumnMap;
use crate::table::{ColumnData, RowNames, RowRef, Table, TableError};
use flate2::read::MultiGzDecoder;
use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::Path;

/// The delimiters a header is checked for, the usual one first.
const DELIMITERS: [u8; 3] = [b',', b';', b'\t'];

/// Reads a CSV file (`.gz` decompressed) by column name under `map`.
pub fn read_csv(path: &Path, map: &ColumnMap) -> Result<Assembled, TableError> {
    let table = read_csv_table(path, map)?;
    let plan = map
        .resolve(&table.names)
        .map_err(|why| located_header_error(&table, why))?;
    assemble(&table, &plan, map)
}

/// Reads CSV text (an upload) by column name under `map`; `name` names it in messages.
pub fn read_csv_bytes(bytes: &[u8], name: &str, map: &ColumnMap) -> Result<Assembled, TableError> {
    let table = table_from(BufReader::new(bytes), Path::new(name), map)?;
    let plan = map
        .resolve(&table.names)
        .map_err(|why| located_header_error(&table, why))?;
    assemble(&table, &plan, map)
}

/// Reads the named columns of a CSV file as numbers, the others not at all (for
/// `--suggest-columns`, which looks at the values of the columns it recognised).
pub fn read_csv_columns(
    path: &Path,
    wanted: &dyn Fn(&[String]) -> Vec<usize>,
) -> Result<Table, TableError> {
    columns_from(open(path)?, path, &|names: &[String]| {
        Ok((wanted(names), None))
    })
}

fn located_header_error(table: &Table, why: String) -> TableError {
    TableError {
        path: table.path.clone(),
        row: Some(RowRef::Line(1)),
        column: None,
        problem: why,
    }
}

fn open(path: &Path) -> Result<Box<dyn BufRead>, TableError> {
    let file =
        File::open(path).map_err(|err| TableError::file(path, format!("cannot read: {err}")))?;
    let gzip = path
        .extension()
        .is_some_and(|extension| extension.eq_ignore_ascii_case("gz"));
    Ok(if gzip {
        Box::new(BufReader::new(MultiGzDecoder::new(BufReader::new(file))))
    } else {
        Box::new(BufReader::new(file))
    })
}

/// Reads the header and the columns `map` needs of a CSV file.
pub fn read_csv_table(path: &Path, map: &ColumnMap) -> Result<Table, TableError> {
    table_from(open(path)?, path, map)
}

/// A CSV reader with the delimiter the first line uses most.
fn csv_reader<R: BufRead>(mut input: R, path: &Path) -> Result<csv::Reader<R>, TableError> {
    let start = input
        .fill_buf()
        .map_err(|err| TableError::file(path, format!("cannot read: {err}")))?;
    let first_line = start.split(|&b| b == b'\n').next().unwrap_or_default();
    let delimiter = DELIMITERS
        .into_iter()
        .max_by_key(|&d| (first_line.iter().filter(|&&b| b == d).count(), d == b','))
        .expect("delimiters");
    let reader = csv::ReaderBuilder::new()
        .delimiter(delimiter)
        .has_headers(false)
        .trim(csv::Trim::All)
        .from_reader(input);
    Ok(reader)
}

fn header_names<R: Read>(
    reader: &mut csv::Reader<R>,
    path: &Path,
) -> Result<Vec<String>, TableError> {
    let mut header = csv::ByteRecord::new();
    let read = reader
        .read_byte_record(&mut header)
        .map_err(|err| csv_error(path, err))?;
    if !read {
        return Err(TableError::file(
            path,
            "the file is empty (expected a header line)",
        ));
    }
    header
        .iter()
        .enumerate()
        .map(|(index, name)| {
            let name = std::str::from_utf8(name).map_err(|_| TableError {
                path: path.to_owned(),
                row: Some(RowRef::Line(1)),
                column: None,
                problem: format!("header field {} is not UTF-8 text", index + 1),
            })?;
            let name = if index == 0 {
                name.trim_start_matches('\u{feff}')
            } else {
                name
            };
            Ok(name.to_owned())
        })
        .collect()
}

/// The columns a reading parses: those read as numbers, and the label column.
type Selection = (Vec<usize>, Option<usize>);

fn table_from<R: BufRead>(input: R, path: &Path, map: &ColumnMap) -> Result<Table, TableError> {
    columns_from(input, path, &|names: &[String]| {
        let plan = map.resolve(names)?;
        Ok((plan.numeric_columns(), plan.label))
    })
}

/// Reads the header, then the columns `select` picks from it.
fn columns_from<R: BufRead>(
    input: R,
    path: &Path,
    select: &dyn Fn(&[String]) -> Result<Selection, String>,
) -> Result<Table, TableError> {
    let mut reader = csv_reader(input, path)?;
    let names = header_names(&mut reader, path)?;
    if names.iter().all(|name| name.parse::<f64>().is_ok()) {
        return Err(TableError {
            path: path.to_owned(),
            row: Some(RowRef::Line(1)),
            column: None,
            problem: "the first line is data, not a header of column names".into(),
        });
    }
    let (numeric, label) = select(&names).map_err(|why| TableError {
        path: path.to_owned(),
        row: Some(RowRef::Line(1)),
        column: None,
        problem: why,
    })?;
    let mut columns: Vec<ColumnData> = (0..names.len())
        .map(|index| {
            if Some(index) == label {
                ColumnData::Texts(Vec::new())
            } else if numeric.contains(&index) {
                ColumnData::Numbers(Vec::new())
            } else {
                ColumnData::NotRead
            }
        })
        .collect();
    let mut lines = Vec::new();
    let mut record = csv::ByteRecord::new();
    loop {
        match reader.read_byte_record(&mut record) {
            Ok(false) => break,
            Ok(true) => {}
            Err(err) => return Err(csv_error(path, err)),
        }
        let line = record.position().map_or(0, |position| position.line());
        // The csv crate skips blank lines and rejects a record of another length.
        for (index, column) in columns.iter_mut().enumerate() {
            let field = &record[index];
            let at = |problem: String| TableError {
                path: path.to_owned(),
                row: Some(RowRef::Line(line)),
                column: Some(names[index].clone()),
                problem,
            };
            match column {
                ColumnData::Numbers(values) => {
                    let text = std::str::from_utf8(field)
                        .map_err(|_| at("the field is not UTF-8 text".into()))?;
                    values.push(parse_number(text).map_err(at)?);
                }
                ColumnData::Texts(texts) => texts.push(
                    std::str::from_utf8(field)
                        .map_err(|_| at("the field is not UTF-8 text".into()))?
                        .to_owned(),
                ),
                _ => {}
            }
        }
        lines.push(line);
    }
    Ok(Table {
        path: path.to_owned(),
        names,
        columns,
        rows: lines.len(),
        row_names: RowNames::Lines(lines),
    })
}

fn parse_number(text: &str) -> Result<f64, String> {
    if text.is_empty() {
        return Err("the field is empty".into());
    }
    let value: f64 = text.parse().map_err(|_| {
        if text.contains(',') {
            format!("`{text}` is not a number (a decimal comma? write a point)")
        } else {
            format!("`{text}` is not a number")
        }
    })?;
    if value.is_finite() {
        Ok(value)
    } else {
        Err(format!("`{text}` is not a finite number"))
    }
}

fn csv_error(path: &Path, err: csv::Error) -> TableError {
    let row = err.position().map(|position| RowRef::Line(position.line()));
    TableError {
        path: path.to_owned(),
        row,
        column: None,
        problem: match err.into_kind() {
            csv::ErrorKind::Io(err) => format!("cannot read: {err}"),
            csv::ErrorKind::UnequalLengths {
                expected_len, len, ..
            } => format!("expected {expected_len} fields as in the header, found {len}"),
            other => format!("{other:?}"),
        },
    }
}
