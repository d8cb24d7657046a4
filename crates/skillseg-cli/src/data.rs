//! Loading demonstrations and models from disk for the commands.

use crate::progress;
use anyhow::Context;
use rayon::prelude::*;
use skillseg_core::Demonstration;
use skillseg_io::{DemoReader, ReadError, Record, Repair, Repairs};
use skillseg_recognize::{ModelFile, ModelHeader, RecognizerModel, RecognizerParams};
use skillseg_sim::Manifest;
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

/// The topic map: `--topics`, else the default map.
#[cfg(feature = "ros2")]
pub fn topic_map() -> &'static skillseg_ros2::TopicMap {
    TOPIC_MAP.get_or_init(skillseg_ros2::TopicMap::default)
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
    let bag = skillseg_ros2::read_bag(path, topic_map())?;
    for warning in &bag.report.warnings {
        eprintln!("warning: {}: {warning}", path.display());
    }
    Ok(bag)
}

/// Reads one demonstration: a CSV v1 file (`.csv`, `.csv.gz`) or a rosbag2 bag.
pub fn read_demonstration(path: &Path) -> anyhow::Result<Demonstration> {
    #[cfg(feature = "ros2")]
    if is_bag(path) {
        return Ok(read_bag(path)?.demonstration);
    }
    Ok(skillseg_io::read_demonstration(path)?)
}

/// A demonstration read record by record: a CSV file streamed line by line, or a bag, which is
/// aligned whole (every topic is resampled onto the wrench stamps) and then handed out sample by
/// sample, its records numbered by sample instead of line.
pub enum DemoInput {
    /// A CSV v1 file.
    Csv(DemoReader<Box<dyn BufRead + Send>>),
    /// A bag, read.
    #[cfg(feature = "ros2")]
    Bag {
        /// The bag as given.
        path: PathBuf,
        /// Its demonstration.
        demo: Demonstration,
        /// The next sample to hand out.
        next: usize,
    },
}

impl DemoInput {
    /// Opens a CSV file (with the repairs allowed) or reads a bag.
    pub fn open(path: &Path, repairs: Repairs) -> anyhow::Result<DemoInput> {
        #[cfg(feature = "ros2")]
        if is_bag(path) {
            return Ok(DemoInput::Bag {
                path: path.to_owned(),
                demo: read_bag(path)?.demonstration,
                next: 0,
            });
        }
        Ok(DemoInput::Csv(
            DemoReader::open(path)?.with_repairs(repairs),
        ))
    }

    /// The file or bag, as given.
    pub fn path(&self) -> &Path {
        match self {
            DemoInput::Csv(reader) => reader.path(),
            #[cfg(feature = "ros2")]
            DemoInput::Bag { path, .. } => path,
        }
    }

    /// The repairs made so far (a bag reports its problems when it is read).
    pub fn repairs(&self) -> &[Repair] {
        match self {
            DemoInput::Csv(reader) => reader.repairs(),
            #[cfg(feature = "ros2")]
            DemoInput::Bag { .. } => &[],
        }
    }

    /// Reads every remaining record into a demonstration.
    pub fn read_remaining(&mut self) -> Result<Demonstration, ReadError> {
        match self {
            DemoInput::Csv(reader) => reader.read_remaining(),
            #[cfg(feature = "ros2")]
            DemoInput::Bag { path, demo, next } => {
                let (meta, mut samples, labels) = std::mem::take(demo).into_parts();
                let labels = labels.map(|labels| labels[*next..].to_vec());
                samples.drain(..*next);
                *next = 0;
                Demonstration::new(meta, samples, labels).map_err(|err| ReadError {
                    path: path.clone(),
                    line: None,
                    column: None,
                    kind: skillseg_io::ReadErrorKind::Demonstration(err),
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
            #[cfg(feature = "ros2")]
            DemoInput::Bag { demo, next, .. } => {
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
/// their CSV files and bags. With `users`, a directory's `manifest.json` restricts it to those users' files.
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
        listed.extend(bags_in(path)?);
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

/// The bags directly inside `directory` (`.mcap`, `.db3`, bag directories), sorted.
fn bags_in(directory: &Path) -> anyhow::Result<Vec<PathBuf>> {
    if cfg!(not(feature = "ros2")) {
        return Ok(Vec::new());
    }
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
        if !hidden && is_bag(&path) {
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
