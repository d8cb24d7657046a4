//! Loading demonstrations and models from disk for the commands.

use crate::progress;
use anyhow::Context;
use rayon::prelude::*;
use skillseg_core::Demonstration;
use skillseg_io::{DemoReader, ReadError, ReadErrorKind, Record, Repair, Repairs};
use skillseg_recognize::{ModelFile, ModelHeader, RecognizerModel, RecognizerParams};
use skillseg_sim::Manifest;
use skillseg_tabular::{ColumnMap, GripperSource};
use std::io::BufRead;
use std::path::{Path, PathBuf};

/// The topic map bags are read with: `--topics`, else the default map.
#[cfg(feature = "ros2")]
static TOPIC_MAP: std::sync::OnceLock<skillseg_ros2::TopicMap> = std::sync::OnceLock::new();

/// Sets the topic map of every bag read from now on (`--topics PRESET|MAP.toml`).
#[cfg(feature = "ros2")]
pub fn set_topic_map(argument: &str) -> anyhow::Result<()> {
    let map = skillseg_ros2::TopicMap::from_argument(argument).map_err(anyhow::Error::msg)?;
    TOPIC_MAP
        .set(map)
        .map_err(|_| anyhow::anyhow!("the topic map is already set"))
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

/// Reads a bag with the topic map and prints the warnings of its report.
#[cfg(feature = "ros2")]
pub fn read_bag(path: &Path) -> anyhow::Result<skillseg_ros2::BagDemonstration> {
    let map = TOPIC_MAP.get_or_init(skillseg_ros2::TopicMap::default);
    let bag = skillseg_ros2::read_bag(path, map)?;
    for warning in &bag.report.warnings {
        eprintln!("warning: {}: {warning}", path.display());
    }
    Ok(bag)
}

/// The column map of files in other layouts (`--columns`); unset, CSV v1 files stream through
/// the strict reader and others are read by CSV v1 column names.
static COLUMN_MAP: std::sync::OnceLock<ColumnMap> = std::sync::OnceLock::new();

/// Sets the column map of every demonstration read from now on (`--columns MAP.toml`).
pub fn set_column_map(path: &Path) -> anyhow::Result<()> {
    let map = ColumnMap::from_file(path).map_err(anyhow::Error::msg)?;
    COLUMN_MAP
        .set(map)
        .map_err(|_| anyhow::anyhow!("the column map is already set"))
}

/// The column map in use: `--columns`, else the empty map (CSV v1 names, units, conventions).
pub fn column_map() -> &'static ColumnMap {
    COLUMN_MAP.get_or_init(ColumnMap::default)
}

/// A header the strict CSV v1 reader refuses only for its names or their order: such a file is
/// read by column name instead.
fn is_layout_error(err: &ReadError) -> bool {
    matches!(
        err.kind,
        ReadErrorKind::UnknownColumn { .. }
            | ReadErrorKind::ReorderedColumns { .. }
            | ReadErrorKind::MissingColumns { .. }
    )
}

/// A demonstration read whole from a file of another layout (or a bag), with where its
/// gripper state came from.
struct Loaded {
    demo: Demonstration,
    gripper: GripperSource,
}

/// Reads a bag, a Parquet file, or with `--columns` a CSV file by column name; `None` for a
/// CSV file the strict CSV v1 reader should stream (or fall back from to [`read_by_name`]).
fn load_other_layout(path: &Path) -> anyhow::Result<Option<Loaded>> {
    #[cfg(feature = "ros2")]
    if is_bag(path) {
        return Ok(Some(Loaded {
            demo: read_bag(path)?.demonstration,
            gripper: GripperSource::Column,
        }));
    }
    if COLUMN_MAP.get().is_none() && !skillseg_tabular::is_parquet(path) {
        return Ok(None);
    }
    read_by_name(path).map(Some)
}

/// Reads a CSV or Parquet file by column name through the column map, printing what was
/// ignored and any doubts about the units as warnings.
fn read_by_name(path: &Path) -> anyhow::Result<Loaded> {
    let read = skillseg_tabular::read_table_file(path, column_map())?;
    if !read.ignored.is_empty() {
        eprintln!(
            "warning: {}: ignored {} column(s) no channel is mapped to: {}",
            path.display(),
            read.ignored.len(),
            read.ignored.join(", ")
        );
    }
    for warning in &read.warnings {
        eprintln!("warning: {}: {warning}", path.display());
    }
    if read.gripper == GripperSource::Absent {
        eprintln!("warning: {}: {}", path.display(), NO_GRIPPER);
    }
    Ok(Loaded {
        demo: read.demonstration,
        gripper: read.gripper,
    })
}

/// What a demonstration without any gripper channel means for its recognition.
pub const NO_GRIPPER: &str = "no gripper channel (gripper_width or gripper_state): no gripper \
                              skills (pick, place, open_gripper, close_gripper) can be recognised";

/// Reads one demonstration: CSV v1 or any other CSV layout (`.csv`, `.csv.gz`), Parquet, or a
/// rosbag2 bag.
pub fn read_demonstration(path: &Path) -> anyhow::Result<Demonstration> {
    if let Some(loaded) = load_other_layout(path)? {
        return Ok(loaded.demo);
    }
    match skillseg_io::read_demonstration(path) {
        Err(err) if is_layout_error(&err) => Ok(read_by_name(path)?.demo),
        result => Ok(result?),
    }
}

/// A demonstration read record by record: a CSV v1 file streamed line by line, or a file of
/// another layout or a bag, which is read whole (a bag's topics are resampled onto the wrench
/// stamps) and then handed out sample by sample, its records numbered by sample instead of line.
pub enum DemoInput {
    /// A CSV v1 file.
    Csv(DemoReader<Box<dyn BufRead + Send>>),
    /// A file of another layout, or a bag, read.
    Loaded {
        /// The file or bag as given.
        path: PathBuf,
        /// Its demonstration.
        demo: Demonstration,
        /// Where its gripper state came from.
        gripper: GripperSource,
        /// The next sample to hand out.
        next: usize,
    },
}

impl DemoInput {
    /// Opens a CSV v1 file (with the repairs allowed), or reads a file of another layout or a bag.
    pub fn open(path: &Path, repairs: Repairs) -> anyhow::Result<DemoInput> {
        let loaded = |loaded: Loaded| DemoInput::Loaded {
            path: path.to_owned(),
            demo: loaded.demo,
            gripper: loaded.gripper,
            next: 0,
        };
        if let Some(other) = load_other_layout(path)? {
            return Ok(loaded(other));
        }
        match DemoReader::open(path) {
            Ok(reader) => Ok(DemoInput::Csv(reader.with_repairs(repairs))),
            Err(err) if is_layout_error(&err) => Ok(loaded(read_by_name(path)?)),
            Err(err) => Err(err.into()),
        }
    }

    /// Whether the demonstration has no gripper channel at all (so no gripper skills).
    pub fn lacks_gripper(&self) -> bool {
        matches!(
            self,
            DemoInput::Loaded {
                gripper: GripperSource::Absent,
                ..
            }
        )
    }

    /// The file or bag, as given.
    pub fn path(&self) -> &Path {
        match self {
            DemoInput::Csv(reader) => reader.path(),
            DemoInput::Loaded { path, .. } => path,
        }
    }

    /// The repairs made so far (other files report their problems when they are read).
    pub fn repairs(&self) -> &[Repair] {
        match self {
            DemoInput::Csv(reader) => reader.repairs(),
            DemoInput::Loaded { .. } => &[],
        }
    }

    /// Reads every remaining record into a demonstration.
    pub fn read_remaining(&mut self) -> Result<Demonstration, ReadError> {
        match self {
            DemoInput::Csv(reader) => reader.read_remaining(),
            DemoInput::Loaded {
                path, demo, next, ..
            } => {
                let (meta, mut samples, labels) = std::mem::take(demo).into_parts();
                let labels = labels.map(|labels| labels[*next..].to_vec());
                samples.drain(..*next);
                *next = 0;
                Demonstration::new(meta, samples, labels).map_err(|err| ReadError {
                    path: path.clone(),
                    line: None,
                    column: None,
                    kind: ReadErrorKind::Demonstration(err),
                })
            }
        }
    }

    /// Reads every remaining record, with the repairs made.
    pub fn read_all_repaired(mut self) -> Result<(Demonstration, Vec<Repair>), ReadError> {
        let demo = self.read_remaining()?;
        Ok((demo, self.repairs().to_vec()))
    }
}

impl Iterator for DemoInput {
    type Item = Result<Record, ReadError>;

    fn next(&mut self) -> Option<Self::Item> {
        match self {
            DemoInput::Csv(reader) => reader.next(),
            DemoInput::Loaded { demo, next, .. } => {
                let sample = *demo.samples().get(*next)?;
                let label = demo.labels().map(|labels| labels[*next]);
                *next += 1;
                Some(Ok(Record {
                    line: *next as u64,
                    sample,
                    label,
                }))
            }
        }
    }
}

/// The demonstration files named by `paths`: files and bags as given, directories expanded to
/// their CSV and Parquet files and bags. With `users`, a directory's `manifest.json` restricts it to those users' files.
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

/// Reads demonstration files (CSV or bags) in parallel with a progress bar; the first bad file
/// is an error naming it.
pub fn read_demonstrations(files: &[PathBuf]) -> anyhow::Result<Vec<Demonstration>> {
    let bar = progress::bar("reading", files.len());
    let demos = files
        .par_iter()
        .map(|file| {
            let demo = read_demonstration(file)?;
            bar.inc(1);
            anyhow::Ok(demo)
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    bar.finish_and_clear();
    Ok(demos)
}

/// Loads a model file, checking its format and version before the rest.
pub fn load_model(path: &Path) -> anyhow::Result<RecognizerModel> {
    Ok(load_model_file(path)?.model)
}

/// Loads a whole model file (with its training set and lineage, if any), checking its format
/// and version before the rest.
pub fn load_model_file(path: &Path) -> anyhow::Result<ModelFile> {
    let value: serde_json::Value = skillseg_io::read_json(path)?;
    let header: ModelHeader = serde_json::from_value(value.clone())
        .map_err(|err| anyhow::anyhow!("{}: not a skillseg model file: {err}", path.display()))?;
    header
        .check()
        .map_err(|why| anyhow::anyhow!("{}: {why}", path.display()))?;
    let file: ModelFile = serde_json::from_value(value)
        .map_err(|err| anyhow::anyhow!("{}: corrupt model file: {err}", path.display()))?;
    file.check()
        .map_err(|why| anyhow::anyhow!("{}: {why}", path.display()))?;
    Ok(file)
}

/// Saves a model file atomically, creating its directory.
pub fn save_model_file(path: &Path, file: &ModelFile) -> anyhow::Result<()> {
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .with_context(|| format!("creating {}", parent.display()))?;
    }
    skillseg_io::write_json(path, file)?;
    Ok(())
}

/// SHA-256 of a file's bytes, hexadecimal.
pub fn file_sha256(path: &Path) -> anyhow::Result<String> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    Ok(skillseg_io::sha256_hex(&bytes))
}

/// `base` with the settings of a JSON file laid over it: any subset of [`RecognizerParams`],
/// nested as in a model file's `params` object (e.g. `{"symbolic": {"force_threshold_n": 8}}`).
/// A key the parameters do not have is an error naming it, so a typo cannot pass silently; a
/// search mode of another `kind` replaces the default whole. Values are checked as training
/// checks them.
pub fn params_with_overrides(
    base: &RecognizerParams,
    path: &Path,
) -> anyhow::Result<RecognizerParams> {
    let overrides: serde_json::Value = skillseg_io::read_json(path)?;
    let mut merged = serde_json::to_value(base)?;
    overlay(&mut merged, overrides, "")
        .map_err(|why| anyhow::anyhow!("{}: {why}", path.display()))?;
    let params: RecognizerParams = serde_json::from_value(merged)
        .map_err(|err| anyhow::anyhow!("{}: {err}", path.display()))?;
    params
        .check()
        .map_err(|err| anyhow::anyhow!("{}: {err}", path.display()))?;
    Ok(params)
}

/// Lays `overrides` over `target` key by key; `at` is the dotted path so far.
fn overlay(
    target: &mut serde_json::Value,
    overrides: serde_json::Value,
    at: &str,
) -> Result<(), String> {
    use serde_json::Value;
    match (target, overrides) {
        (Value::Object(fields), Value::Object(new))
            if new
                .get("kind")
                .is_none_or(|kind| fields.get("kind") == Some(kind)) =>
        {
            for (key, value) in new {
                let name = if at.is_empty() {
                    key.clone()
                } else {
                    format!("{at}.{key}")
                };
                let Some(field) = fields.get_mut(&key) else {
                    let known: Vec<&str> = fields.keys().map(String::as_str).collect();
                    return Err(format!(
                        "unknown setting `{name}` (known here: {})",
                        known.join(", ")
                    ));
                };
                overlay(field, value, &name)?;
            }
            Ok(())
        }
        (Value::Object(_), value) if !value.is_object() && !at.is_empty() => Err(format!(
            "setting `{at}` is a group of settings, not {value}"
        )),
        (target, value) => {
            *target = value;
            Ok(())
        }
    }
}
