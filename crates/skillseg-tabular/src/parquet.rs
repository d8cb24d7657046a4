//! Parquet files (arrow-rs): demonstrations read through a column map and written with the
//! CSV v1 channel names, and any table of columns written (e.g. a task's segments).
//!
//! List columns (`observation.state` of a LeRobot dataset, a pose vector) are read as one
//! column per entry, named `NAME[0]`, `NAME[1]`, ...

use crate::assemble::{Assembled, assemble};
use crate::map::ColumnMap;
use crate::table::{ColumnData, OutColumn, RowNames, Table, TableError};
use arrow_array::cast::AsArray;
use arrow_array::types::{
    Float32Type, Float64Type, Int8Type, Int16Type, Int32Type, Int64Type, UInt8Type, UInt16Type,
    UInt32Type, UInt64Type,
};
use arrow_array::{
    Array, ArrayRef, BooleanArray, Float64Array, Int8Array, Int64Array, RecordBatch, StringArray,
};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::basic::Compression;
use parquet::file::properties::WriterProperties;
use skillseg_core::Demonstration;
use skillseg_io::COLUMNS;
use std::path::Path;
use std::sync::Arc;

/// Reads a Parquet demonstration under `map` (channel names as in CSV v1 unless mapped).
pub fn read_parquet(path: &Path, map: &ColumnMap) -> Result<Assembled, TableError> {
    let (table, _) = read_parquet_table(path)?;
    let plan = map
        .resolve(&table.names)
        .map_err(|why| TableError::file(path, why))?;
    assemble(&table, &plan, map)
}

/// Reads a whole Parquet file: its rows as one record batch (kept to write an annotated copy
/// with every value unchanged) and as a table of numbers and texts.
pub fn read_parquet_table(path: &Path) -> Result<(Table, RecordBatch), TableError> {
    let file = std::fs::File::open(path)
        .map_err(|err| TableError::file(path, format!("cannot read: {err}")))?;
    let not_parquet = |err: parquet::errors::ParquetError| {
        TableError::file(path, format!("not a readable Parquet file: {err}"))
    };
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).map_err(not_parquet)?;
    let schema = builder.schema().clone();
    let batches = builder
        .build()
        .map_err(not_parquet)?
        .collect::<Result<Vec<_>, _>>()
        .map_err(|err| TableError::file(path, format!("cannot read: {err}")))?;
    let batch = arrow_select::concat::concat_batches(&schema, &batches)
        .map_err(|err| TableError::file(path, format!("cannot read: {err}")))?;
    Ok((table_of(path, &batch), batch))
}

/// The columns of a record batch as a table; list columns become one column per entry.
pub fn table_of(path: &Path, batch: &RecordBatch) -> Table {
    let mut names = Vec::new();
    let mut columns = Vec::new();
    for (field, array) in batch.schema().fields().iter().zip(batch.columns()) {
        match list_entries(array) {
            Some(entries) => {
                for (index, entry) in entries.into_iter().enumerate() {
                    names.push(format!("{}[{index}]", field.name()));
                    columns.push(entry);
                }
            }
            None => {
                names.push(field.name().clone());
                columns.push(column_data(array.as_ref()));
            }
        }
    }
    Table {
        path: path.to_owned(),
        names,
        columns,
        rows: batch.num_rows(),
        row_names: RowNames::Rows,
    }
}

/// A numeric or text column's values.
fn column_data(array: &dyn Array) -> ColumnData {
    if let Some(row) = (0..array.len()).find(|&row| array.is_null(row)) {
        return ColumnData::Unsupported(format!("has an empty (null) value at row {}", row + 1));
    }
    macro_rules! numbers {
        ($type:ty) => {
            ColumnData::Numbers(
                array
                    .as_primitive::<$type>()
                    .values()
                    .iter()
                    .map(|&value| value as f64)
                    .collect(),
            )
        };
    }
    match array.data_type() {
        DataType::Float64 => numbers!(Float64Type),
        DataType::Float32 => numbers!(Float32Type),
        DataType::Int8 => numbers!(Int8Type),
        DataType::Int16 => numbers!(Int16Type),
        DataType::Int32 => numbers!(Int32Type),
        DataType::Int64 => numbers!(Int64Type),
        DataType::UInt8 => numbers!(UInt8Type),
        DataType::UInt16 => numbers!(UInt16Type),
        DataType::UInt32 => numbers!(UInt32Type),
        DataType::UInt64 => numbers!(UInt64Type),
        DataType::Boolean => ColumnData::Numbers(
            array
                .as_boolean()
                .iter()
                .map(|value| f64::from(u8::from(value.unwrap_or_default())))
                .collect(),
        ),
        DataType::Utf8 => texts(array.as_string::<i32>().iter()),
        DataType::LargeUtf8 => texts(array.as_string::<i64>().iter()),
        DataType::Utf8View => texts(array.as_string_view().iter()),
        other => ColumnData::Unsupported(format!("is of type {other}, not numbers")),
    }
}

fn texts<'a>(values: impl Iterator<Item = Option<&'a str>>) -> ColumnData {
    ColumnData::Texts(
        values
            .map(|value| value.unwrap_or_default().to_owned())
            .collect(),
    )
}

/// The entries of a list column of numbers, one column each; `None` if it is not a list.
fn list_entries(array: &ArrayRef) -> Option<Vec<ColumnData>> {
    let (values, offsets): (ArrayRef, Vec<usize>) = match array.data_type() {
        DataType::List(_) => {
            let list = array.as_list::<i32>();
            let offsets = list.offsets().iter().map(|&o| o as usize).collect();
            (list.values().clone(), offsets)
        }
        DataType::LargeList(_) => {
            let list = array.as_list::<i64>();
            let offsets = list.offsets().iter().map(|&o| o as usize).collect();
            (list.values().clone(), offsets)
        }
        DataType::FixedSizeList(_, size) => {
            let list = array.as_fixed_size_list();
            let size = *size as usize;
            let offsets = (0..=list.len()).map(|row| row * size).collect();
            (list.values().clone(), offsets)
        }
        _ => return None,
    };
    let rows = array.len();
    let width = offsets.get(1).map_or(0, |end| end - offsets[0]);
    let ragged = offsets.windows(2).any(|pair| pair[1] - pair[0] != width);
    if ragged || array.null_count() > 0 {
        let why = "is a list of varying length or with empty rows, not a vector of numbers";
        return Some(vec![ColumnData::Unsupported(why.into()); width.max(1)]);
    }
    let ColumnData::Numbers(flat) = column_data(values.as_ref()) else {
        let why = format!("is a list of {}, not of numbers", values.data_type());
        return Some(vec![ColumnData::Unsupported(why); width.max(1)]);
    };
    Some(
        (0..width)
            .map(|entry| {
                ColumnData::Numbers((0..rows).map(|row| flat[offsets[row] + entry]).collect())
            })
            .collect(),
    )
}

/// The arrow array of a column.
fn array(column: OutColumn) -> ArrayRef {
    match column {
        OutColumn::F64(values) => Arc::new(Float64Array::from(values)),
        OutColumn::OptionalF64(values) => Arc::new(Float64Array::from(values)),
        OutColumn::I64(values) => Arc::new(Int64Array::from(values)),
        OutColumn::I8(values) => Arc::new(Int8Array::from(values)),
        OutColumn::Bool(values) => Arc::new(BooleanArray::from(values)),
        OutColumn::Text(values) => Arc::new(StringArray::from(values)),
    }
}

/// Writes named columns of equal length as a Parquet file, atomically.
pub fn write_parquet_columns(
    path: &Path,
    columns: Vec<(String, OutColumn)>,
) -> Result<(), TableError> {
    let (fields, arrays): (Vec<Field>, Vec<ArrayRef>) = columns
        .into_iter()
        .map(|(name, column)| {
            let array = array(column);
            (
                Field::new(name, array.data_type().clone(), array.null_count() > 0),
                array,
            )
        })
        .unzip();
    let batch = RecordBatch::try_new(Arc::new(Schema::new(fields)), arrays)
        .map_err(|err| TableError::file(path, format!("cannot write: {err}")))?;
    write_batch(path, &batch)
}

/// Writes a record batch as a Parquet file (Snappy, as pyarrow writes by default), atomically.
pub fn write_batch(path: &Path, batch: &RecordBatch) -> Result<(), TableError> {
    let failed =
        |err: &dyn std::fmt::Display| TableError::file(path, format!("cannot write: {err}"));
    let properties = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .build();
    let mut bytes = Vec::new();
    let mut writer = ArrowWriter::try_new(&mut bytes, batch.schema(), Some(properties))
        .map_err(|err| failed(&err))?;
    writer.write(batch).map_err(|err| failed(&err))?;
    writer.close().map_err(|err| failed(&err))?;
    skillseg_io::write_atomic(path, |output| output.write_all(&bytes)).map_err(|err| failed(&err))
}

/// Writes a demonstration as Parquet: the CSV v1 columns (`gripper_state` as an 8-bit
/// integer), and `label` as text if it is labelled.
pub fn write_demonstration_parquet(path: &Path, demo: &Demonstration) -> Result<(), TableError> {
    let samples = demo.samples();
    let channel = |value: &dyn Fn(&skillseg_core::Sample) -> f64| {
        OutColumn::F64(samples.iter().map(value).collect())
    };
    let values: [&dyn Fn(&skillseg_core::Sample) -> f64; 15] = [
        &|s| s.time,
        &|s| s.position.x,
        &|s| s.position.y,
        &|s| s.position.z,
        &|s| s.orientation.w,
        &|s| s.orientation.i,
        &|s| s.orientation.j,
        &|s| s.orientation.k,
        &|s| s.force.x,
        &|s| s.force.y,
        &|s| s.force.z,
        &|s| s.torque.x,
        &|s| s.torque.y,
        &|s| s.torque.z,
        &|s| s.gripper_width,
    ];
    let mut columns: Vec<(String, OutColumn)> = COLUMNS
        .iter()
        .zip(values)
        .map(|(name, value)| ((*name).to_owned(), channel(value)))
        .collect();
    columns.push((
        "gripper_state".into(),
        OutColumn::I8(samples.iter().map(|s| s.gripper_state.code()).collect()),
    ));
    if let Some(labels) = demo.labels() {
        columns.push((
            "label".into(),
            OutColumn::Text(labels.iter().map(|label| label.name().to_owned()).collect()),
        ));
    }
    write_parquet_columns(path, columns)
}

#[cfg(test)]
mod tests {
    use super::*;
    use skillseg_sim::{SimParams, simulate_stamping};

    #[test]
    fn a_demonstration_round_trips_through_parquet() {
        let demo = simulate_stamping(&SimParams::default(), 1, None)
            .unwrap()
            .demonstration;
        let directory = tempfile_dir("round-trip");
        let path = directory.join("demo.parquet");
        write_demonstration_parquet(&path, &demo).unwrap();
        let read = read_parquet(&path, &ColumnMap::default()).unwrap();
        assert_eq!(read.demonstration.samples(), demo.samples());
        assert_eq!(read.demonstration.labels(), demo.labels());
        assert!(read.ignored.is_empty());
    }

    #[test]
    fn list_columns_are_read_entry_by_entry() {
        let directory = tempfile_dir("lists");
        let path = directory.join("lists.parquet");
        let values = Float64Array::from(vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let field = Arc::new(Field::new("item", DataType::Float64, false));
        let list =
            arrow_array::FixedSizeListArray::try_new(field, 3, Arc::new(values), None).unwrap();
        let schema = Schema::new(vec![Field::new("state", list.data_type().clone(), false)]);
        let batch = RecordBatch::try_new(Arc::new(schema), vec![Arc::new(list)]).unwrap();
        write_batch(&path, &batch).unwrap();
        let (table, _) = read_parquet_table(&path).unwrap();
        assert_eq!(table.names, ["state[0]", "state[1]", "state[2]"]);
        assert_eq!(table.columns[2], ColumnData::Numbers(vec![3.0, 6.0]));
    }

    fn tempfile_dir(name: &str) -> std::path::PathBuf {
        let directory =
            std::env::temp_dir().join(format!("skillseg-tabular-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&directory).unwrap();
        directory
    }
}
