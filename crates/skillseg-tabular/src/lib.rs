//! Demonstrations from tables of any layout: CSV files with their own column names, order,
//! units and conventions, Parquet files, and LeRobot datasets.
//!
//! A [`ColumnMap`] (`--columns MAP.toml`, specified in `FORMAT.md` of `skillseg-io`) says
//! which column holds which channel, in which unit and convention; [`read_table_file`] reads a
//! file through it into a [`Demonstration`](skillseg_core::Demonstration) in CSV v1 units and
//! conventions, with checks that the numbers fit the declared units. [`suggest_from_names`]
//! guesses a map from a header. CSV v1 itself stays the writing format (`skillseg-io`);
//! Parquet and LeRobot support is the cargo feature `parquet`.

mod assemble;
mod by_name;
#[cfg(feature = "parquet")]
pub mod lerobot;
mod map;
#[cfg(feature = "parquet")]
pub mod parquet;
mod suggest;
mod table;

pub use assemble::{Assembled, GripperSource, assemble};
pub use by_name::{read_csv, read_csv_bytes, read_csv_columns, read_csv_table};
pub use map::{ColumnMap, ColumnRef, ForceFrame, LengthUnit, Orientation, Plan, TimeUnit, Units};
pub use suggest::{Suggestion, refine_units, suggest_from_names};
pub use table::{ColumnData, OutColumn, RowNames, RowRef, Table, TableError, write_csv_columns};

use std::path::Path;

/// Whether a path names a Parquet file (`.parquet`, any case).
pub fn is_parquet(path: &Path) -> bool {
    path.extension()
        .is_some_and(|extension| extension.eq_ignore_ascii_case("parquet"))
}

/// Reads a demonstration through `map`: a Parquet file by its name, else CSV of any layout.
pub fn read_table_file(path: &Path, map: &ColumnMap) -> Result<Assembled, TableError> {
    if is_parquet(path) {
        #[cfg(feature = "parquet")]
        return parquet::read_parquet(path, map);
        #[cfg(not(feature = "parquet"))]
        return Err(TableError::file(
            path,
            "Parquet support is not built in (cargo feature `parquet`)",
        ));
    }
    read_csv(path, map)
}

/// Guesses the column map of a CSV or Parquet file from its header names, then checks the
/// units against the values of the columns it recognised.
pub fn suggest_for_file(path: &Path) -> Result<Suggestion, TableError> {
    let recognised = |names: &[String]| -> (Suggestion, Vec<usize>) {
        let suggestion = suggest_from_names(names);
        let used: Vec<&String> = suggestion
            .map
            .columns
            .values()
            .flat_map(|column| match column {
                ColumnRef::One(name) => vec![name],
                ColumnRef::Many(list) => list.iter().collect(),
            })
            .collect();
        let indices = names
            .iter()
            .enumerate()
            .filter(|(_, name)| used.contains(name))
            .map(|(index, _)| index)
            .collect();
        (suggestion, indices)
    };
    let table = if is_parquet(path) {
        #[cfg(feature = "parquet")]
        {
            parquet::read_parquet_table(path)?.0
        }
        #[cfg(not(feature = "parquet"))]
        return Err(TableError::file(
            path,
            "Parquet support is not built in (cargo feature `parquet`)",
        ));
    } else {
        read_csv_columns(path, &|names| recognised(names).1)?
    };
    let (mut suggestion, _) = recognised(&table.names);
    refine_units(&mut suggestion, &table);
    Ok(suggestion)
}
