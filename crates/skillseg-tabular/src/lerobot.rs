//! LeRobot datasets on disk, v2.x and v3.0 layouts: finding the episodes, reading each as a
//! demonstration through a column map, and writing the recognised skills back.
//!
//! Both layouts keep `meta/info.json` (with `codebase_version`, `fps`, `features`) and the
//! frames in `data/chunk-NNN/*.parquet`: one file per episode in v2
//! (`episode_000000.parquet`), several episodes per file in v3 (`file-000.parquet`). Every
//! frame row carries `episode_index`, `frame_index` and `timestamp` (seconds from the
//! episode's start), which is all this module relies on; the per-episode metadata files are
//! not needed.

use crate::map::{ColumnMap, ColumnRef};
use crate::parquet::{read_parquet_table, write_batch};
use crate::table::{ColumnData, Table, TableError};
use arrow_array::{ArrayRef, RecordBatch, StringArray};
use arrow_schema::{DataType, Field, Schema};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The per-frame column an annotated copy adds.
pub const SKILL_COLUMN: &str = "skill";

/// A LeRobot dataset directory.
#[derive(Clone, Debug)]
pub struct Dataset {
    /// The dataset's root directory.
    pub root: PathBuf,
    /// `codebase_version` of `meta/info.json`, e.g. `v2.1` or `v3.0`.
    pub version: String,
    /// Frames per second, from `meta/info.json`.
    pub fps: Option<f64>,
    /// Episodes, from `meta/info.json` (`total_episodes`).
    pub total_episodes: Option<u64>,
    /// The frame files, relative to the root, sorted.
    pub data_files: Vec<PathBuf>,
}

/// One data file read: its rows kept for an annotated copy, and its episodes.
#[derive(Clone, Debug)]
pub struct DataFile {
    /// Relative to the dataset's root.
    pub relative: PathBuf,
    /// Every row, as read.
    pub batch: RecordBatch,
    /// The rows as a table (list features entry by entry, `observation.state[3]`).
    pub table: Table,
    /// The episodes in the file, in order of first appearance.
    pub episodes: Vec<Episode>,
}

/// An episode's rows in a data file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Episode {
    /// `episode_index`.
    pub index: i64,
    /// Its rows in the file, 0-based, in file order.
    pub rows: Vec<usize>,
}

impl Dataset {
    /// Opens a dataset: reads `meta/info.json` and lists `data/chunk-*/*.parquet`.
    pub fn open(root: &Path) -> Result<Dataset, TableError> {
        let info_path = root.join("meta/info.json");
        let text = std::fs::read_to_string(&info_path).map_err(|err| {
            TableError::file(
                &info_path,
                format!(
                    "cannot read ({err}); is {} a LeRobot dataset?",
                    root.display()
                ),
            )
        })?;
        let info: serde_json::Value = serde_json::from_str(&text)
            .map_err(|err| TableError::file(&info_path, format!("not JSON: {err}")))?;
        let version = info["codebase_version"]
            .as_str()
            .unwrap_or_default()
            .to_owned();
        if !(version.starts_with("v2") || version.starts_with("v3")) {
            return Err(TableError::file(
                &info_path,
                format!(
                    "codebase_version `{version}` is not a LeRobot v2 or v3 dataset (v1 datasets: \
                     convert them with LeRobot's conversion scripts first)"
                ),
            ));
        }
        let data = root.join("data");
        let mut data_files = Vec::new();
        let listing = |directory: &Path| {
            std::fs::read_dir(directory)
                .map_err(|err| TableError::file(directory, format!("cannot list: {err}")))
        };
        for chunk in listing(&data)? {
            let chunk = chunk
                .map_err(|err| TableError::file(&data, err.to_string()))?
                .path();
            let is_chunk = chunk
                .file_name()
                .is_some_and(|name| name.to_string_lossy().starts_with("chunk-"));
            if !is_chunk || !chunk.is_dir() {
                continue;
            }
            for file in listing(&chunk)? {
                let file = file
                    .map_err(|err| TableError::file(&chunk, err.to_string()))?
                    .path();
                if crate::is_parquet(&file) {
                    data_files.push(file.strip_prefix(root).unwrap_or(&file).to_owned());
                }
            }
        }
        data_files.sort();
        if data_files.is_empty() {
            return Err(TableError::file(
                &data,
                "no data/chunk-*/*.parquet files: not a LeRobot v2/v3 dataset",
            ));
        }
        Ok(Dataset {
            root: root.to_owned(),
            version,
            fps: info["fps"].as_f64(),
            total_episodes: info["total_episodes"].as_u64(),
            data_files,
        })
    }

    /// Reads one data file and finds its episodes by `episode_index` (a file without the
    /// column is one episode, numbered by its position among the files).
    pub fn read_file(&self, position: usize) -> Result<DataFile, TableError> {
        let relative = self.data_files[position].clone();
        let (table, batch) = read_parquet_table(&self.root.join(&relative))?;
        let episodes = match table.names.iter().position(|name| name == "episode_index") {
            Some(column) => {
                let indices = table.numbers(column)?;
                let mut episodes: Vec<Episode> = Vec::new();
                for (row, &index) in indices.iter().enumerate() {
                    let index = index as i64;
                    // Episodes are contiguous in LeRobot's files: the last one is checked first.
                    match episodes
                        .iter_mut()
                        .rev()
                        .find(|episode| episode.index == index)
                    {
                        Some(episode) => episode.rows.push(row),
                        None => episodes.push(Episode {
                            index,
                            rows: vec![row],
                        }),
                    }
                }
                episodes
            }
            None => vec![Episode {
                index: position as i64,
                rows: (0..table.rows).collect(),
            }],
        };
        Ok(DataFile {
            relative,
            batch,
            table,
            episodes,
        })
    }
}

/// The map for a dataset's frames: `time` is the `timestamp` column unless mapped.
pub fn dataset_map(map: &ColumnMap) -> ColumnMap {
    let mut map = map.clone();
    map.columns
        .entry("time".into())
        .or_insert_with(|| ColumnRef::One("timestamp".into()));
    map
}

impl DataFile {
    /// An episode's rows as a table of their own.
    pub fn episode_table(&self, episode: &Episode) -> Table {
        self.table.select_rows(&episode.rows)
    }

    /// The `frame_index` of each of an episode's rows (else its position in the episode).
    pub fn frame_indices(&self, episode: &Episode) -> Vec<i64> {
        let column = self
            .table
            .names
            .iter()
            .position(|name| name == "frame_index");
        match column.map(|column| &self.table.columns[column]) {
            Some(ColumnData::Numbers(frames)) => {
                episode.rows.iter().map(|&row| frames[row] as i64).collect()
            }
            _ => (0..episode.rows.len() as i64).collect(),
        }
    }

    /// Writes this file with a `skill` text column added (one per row, in file order) to
    /// `out_root`, at the same relative path; every other column, its values, types and the
    /// schema's metadata are kept as read.
    pub fn write_annotated(&self, skills: Vec<String>, out_root: &Path) -> Result<(), TableError> {
        let path = out_root.join(&self.relative);
        let schema = self.batch.schema();
        if schema.field_with_name(SKILL_COLUMN).is_ok() {
            return Err(TableError::file(
                &self.table.path,
                format!("already has a `{SKILL_COLUMN}` column"),
            ));
        }
        let mut fields: Vec<Arc<Field>> = schema.fields().iter().cloned().collect();
        fields.push(Arc::new(Field::new(SKILL_COLUMN, DataType::Utf8, false)));
        let mut columns: Vec<ArrayRef> = self.batch.columns().to_vec();
        columns.push(Arc::new(StringArray::from(skills)));
        let schema = Schema::new_with_metadata(fields, schema.metadata().clone());
        let batch = RecordBatch::try_new(Arc::new(schema), columns)
            .map_err(|err| TableError::file(&path, format!("cannot write: {err}")))?;
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent)
                .map_err(|err| TableError::file(parent, format!("cannot create: {err}")))?;
        }
        write_batch(&path, &batch)
    }
}

/// Copies everything of a dataset but its data files to `out_root` (meta, videos, ...), and
/// declares the `skill` feature in the copy's `meta/info.json`.
pub fn copy_dataset_without_data(dataset: &Dataset, out_root: &Path) -> Result<(), TableError> {
    let skip: std::collections::BTreeSet<PathBuf> = dataset
        .data_files
        .iter()
        .map(|file| dataset.root.join(file))
        .collect();
    copy_tree(&dataset.root, out_root, &skip)?;
    let info_path = out_root.join("meta/info.json");
    let text = std::fs::read_to_string(&info_path)
        .map_err(|err| TableError::file(&info_path, format!("cannot read: {err}")))?;
    let mut info: serde_json::Value = serde_json::from_str(&text)
        .map_err(|err| TableError::file(&info_path, format!("not JSON: {err}")))?;
    if let Some(features) = info["features"].as_object_mut() {
        features.insert(
            SKILL_COLUMN.into(),
            serde_json::json!({"dtype": "string", "shape": [1], "names": null}),
        );
    }
    skillseg_io::write_json(&info_path, &info)
        .map_err(|err| TableError::file(&info_path, err.to_string()))
}

fn copy_tree(
    from: &Path,
    to: &Path,
    skip: &std::collections::BTreeSet<PathBuf>,
) -> Result<(), TableError> {
    std::fs::create_dir_all(to)
        .map_err(|err| TableError::file(to, format!("cannot create: {err}")))?;
    let entries = std::fs::read_dir(from)
        .map_err(|err| TableError::file(from, format!("cannot list: {err}")))?;
    for entry in entries {
        let entry = entry.map_err(|err| TableError::file(from, err.to_string()))?;
        let source = entry.path();
        let target = to.join(entry.file_name());
        if skip.contains(&source) {
            continue;
        }
        if source.is_dir() {
            copy_tree(&source, &target, skip)?;
        } else {
            std::fs::copy(&source, &target)
                .map_err(|err| TableError::file(&source, format!("cannot copy: {err}")))?;
        }
    }
    Ok(())
}
