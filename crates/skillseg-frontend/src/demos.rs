//! Demonstrations named by paths: CSV v1 files, other CSV layouts and Parquet files through a
//! column map, rosbag2 bags, directories of them, and directories restricted to some users by
//! their `manifest.json`.

use crate::Progress;
use anyhow::Context;
use rayon::prelude::*;
use skillseg_core::{Demonstration, LabelRun};
use skillseg_io::{ReadError, ReadErrorKind};
use skillseg_recognize::task::{TASK_SCHEMA_VERSION, task_segments};
use skillseg_recognize::{Stage, TaskProgram};
use skillseg_sim::Manifest;
use skillseg_tabular::{ColumnMap, GripperSource};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Reads demonstrations: CSV v1 as it is, bags with a topic map, other layouts through a
/// column map.
#[derive(Clone, Debug, Default)]
pub struct DemoReader {
    #[cfg(feature = "ros2")]
    topics: skillseg_ros2::TopicMap,
    /// The column map of files in other layouts (`--columns`). Without one, CSV v1 files
    /// stream through the strict reader and other files are read by CSV v1 column names.
    columns: Option<ColumnMap>,
}

/// A demonstration read whole from a file of another layout (or a bag), with where its gripper
/// state came from.
pub struct LoadedDemo {
    /// The demonstration.
    pub demo: Demonstration,
    /// Its gripper state: recorded, derived from the width, or absent.
    pub gripper: GripperSource,
}

/// What a demonstration without any gripper channel means for its recognition.
pub const NO_GRIPPER: &str = "no gripper channel (gripper_width or gripper_state): no gripper \
                              skills (pick, place, open_gripper, close_gripper) can be recognised";

/// A header the strict CSV v1 reader refuses only for its names or their order: such a file is
/// read by column name instead.
pub fn is_layout_error(err: &ReadError) -> bool {
    matches!(
        err.kind,
        ReadErrorKind::UnknownColumn { .. }
            | ReadErrorKind::ReorderedColumns { .. }
            | ReadErrorKind::MissingColumns { .. }
    )
}

impl DemoReader {
    /// A reader whose bags are read with a topic map: a preset (`default`, `franka`,
    /// `ur-robotiq`) or a TOML file, as `--topics` takes it.
    #[cfg(feature = "ros2")]
    pub fn with_topics(argument: &str) -> anyhow::Result<DemoReader> {
        let topics =
            skillseg_ros2::TopicMap::from_argument(argument).map_err(anyhow::Error::msg)?;
        Ok(DemoReader {
            topics,
            columns: None,
        })
    }

    /// This reader with a column map for files in other layouts (`--columns MAP.toml`).
    pub fn with_columns(self, columns: ColumnMap) -> DemoReader {
        DemoReader {
            columns: Some(columns),
            ..self
        }
    }

    /// The column map in use: `--columns`, else the empty map (CSV v1 names and units).
    pub fn columns(&self) -> ColumnMap {
        self.columns.clone().unwrap_or_default()
    }

    /// Reads a bag, a Parquet file, or with a column map a CSV file by column name; `None`
    /// for a CSV file the strict CSV v1 reader should stream (falling back to
    /// [`DemoReader::read_by_name`] on a layout error).
    pub fn read_other_layout(
        &self,
        path: &Path,
        progress: &dyn Progress,
    ) -> anyhow::Result<Option<LoadedDemo>> {
        #[cfg(feature = "ros2")]
        if is_bag(path) {
            return Ok(Some(LoadedDemo {
                demo: self.read_bag(path, progress)?.demonstration,
                gripper: GripperSource::Column,
            }));
        }
        if self.columns.is_none() && !skillseg_tabular::is_parquet(path) {
            return Ok(None);
        }
        self.read_by_name(path, progress).map(Some)
    }

    /// Reads a CSV or Parquet file by column name through the column map; what was ignored
    /// and any doubts about the units go to `progress` as warnings.
    pub fn read_by_name(&self, path: &Path, progress: &dyn Progress) -> anyhow::Result<LoadedDemo> {
        let read = skillseg_tabular::read_table_file(path, &self.columns())?;
        let warn =
            |message: &str| progress.note(&format!("warning: {}: {message}", path.display()));
        if !read.ignored.is_empty() {
            warn(&format!(
                "ignored {} column(s) no channel is mapped to: {}",
                read.ignored.len(),
                read.ignored.join(", ")
            ));
        }
        for warning in &read.warnings {
            warn(warning);
        }
        if read.gripper == GripperSource::Absent {
            warn(NO_GRIPPER);
        }
        Ok(LoadedDemo {
            demo: read.demonstration,
            gripper: read.gripper,
        })
    }

    /// The topic map bags are read with.
    #[cfg(feature = "ros2")]
    pub fn topics(&self) -> &skillseg_ros2::TopicMap {
        &self.topics
    }

    /// Reads a bag with the topic map; the warnings of its report go to `progress` as notes.
    #[cfg(feature = "ros2")]
    pub fn read_bag(
        &self,
        path: &Path,
        progress: &dyn Progress,
    ) -> anyhow::Result<skillseg_ros2::BagDemonstration> {
        let bag = skillseg_ros2::read_bag(path, &self.topics)?;
        for warning in &bag.report.warnings {
            progress.note(&format!("warning: {}: {warning}", path.display()));
        }
        Ok(bag)
    }

    /// Reads one demonstration: CSV v1 or any other CSV layout (`.csv`, `.csv.gz`), Parquet,
    /// or a rosbag2 bag.
    pub fn read(&self, path: &Path, progress: &dyn Progress) -> anyhow::Result<Demonstration> {
        if let Some(loaded) = self.read_other_layout(path, progress)? {
            return Ok(loaded.demo);
        }
        match skillseg_io::read_demonstration(path) {
            Err(err) if is_layout_error(&err) => Ok(self.read_by_name(path, progress)?.demo),
            result => Ok(result?),
        }
    }

    /// Reads demonstration files (CSV or bags) in parallel; the first bad file is an error
    /// naming it.
    pub fn read_all(
        &self,
        files: &[PathBuf],
        progress: &dyn Progress,
    ) -> anyhow::Result<Vec<Demonstration>> {
        let done = AtomicUsize::new(0);
        progress.update("reading", 0, files.len());
        files
            .par_iter()
            .map(|file| {
                let demo = self.read(file, progress)?;
                let done = done.fetch_add(1, Ordering::Relaxed) + 1;
                progress.update("reading", done, files.len());
                anyhow::Ok(demo)
            })
            .collect()
    }
}

/// Whether `path` is a rosbag2 recording (directory, `.mcap`, `.db3`) rather than a CSV file.
pub fn is_bag(path: &Path) -> bool {
    #[cfg(feature = "ros2")]
    return skillseg_ros2::is_bag(path);
    #[cfg(not(feature = "ros2"))]
    {
        let _ = path;
        false
    }
}

/// The demonstration files named by `paths`: files and bags as given, directories expanded to
/// their CSV and Parquet files and bags. With `users`, a directory's `manifest.json` restricts it to those
/// users' files.
pub fn demonstration_files(
    paths: &[PathBuf],
    users: Option<&[u32]>,
) -> anyhow::Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for path in paths {
        // A directory is one bag only with its metadata.yaml: a data directory holding CSV
        // files and a stray .mcap is still a data directory.
        if !path.is_dir() || (is_bag(path) && path.join("metadata.yaml").is_file()) {
            files.push(path.clone());
            continue;
        }
        let mut listed = skillseg_io::list_demonstrations(path)?;
        listed.extend(bags_and_parquet_in(path)?);
        match users {
            None => files.extend(listed),
            Some(users) => {
                let manifest_path = path.join("manifest.json");
                let manifest: Manifest =
                    skillseg_io::read_json(&manifest_path).with_context(|| {
                        format!(
                            "--users needs {} to list each file's user",
                            manifest_path.display()
                        )
                    })?;
                files.extend(
                    manifest
                        .files
                        .iter()
                        .filter(|entry| users.contains(&entry.user))
                        .map(|entry| path.join(&entry.file)),
                );
            }
        }
    }
    if files.is_empty() {
        anyhow::bail!("no demonstration files found in {}", display_paths(paths));
    }
    Ok(files)
}

/// The bags (`.mcap`, `.db3`, bag directories) and Parquet files directly inside
/// `directory`, sorted.
fn bags_and_parquet_in(directory: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let mut bags = Vec::new();
    for entry in
        std::fs::read_dir(directory).with_context(|| format!("listing {}", directory.display()))?
    {
        let path = entry
            .with_context(|| format!("listing {}", directory.display()))?
            .path();
        let hidden = path
            .file_name()
            .is_some_and(|name| name.to_string_lossy().starts_with('.'));
        if !hidden && (is_bag(&path) || skillseg_tabular::is_parquet(&path)) {
            bags.push(path);
        }
    }
    bags.sort();
    Ok(bags)
}

/// Paths for a message, comma-separated.
pub fn display_paths(paths: &[PathBuf]) -> String {
    paths
        .iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// The task program of one recogniser's runs over a whole demonstration (symbolic or window
/// alone), every segment final.
pub fn plain_program(runs: &[LabelRun], demo: &Demonstration) -> TaskProgram {
    TaskProgram {
        schema_version: TASK_SCHEMA_VERSION,
        segments: task_segments(runs, demo.samples(), demo.end_time(), Stage::Final),
    }
}
