//! Demonstrations named by paths: CSV v1 files and rosbag2 bags, directories of them, and
//! directories restricted to some users by their `manifest.json`.

use crate::Progress;
use anyhow::Context;
use rayon::prelude::*;
use skillseg_core::{Demonstration, LabelRun};
use skillseg_recognize::task::{TASK_SCHEMA_VERSION, task_segments};
use skillseg_recognize::{Stage, TaskProgram};
use skillseg_sim::Manifest;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Reads demonstrations: CSV v1 as it is, bags with a topic map.
#[derive(Clone, Debug, Default)]
pub struct DemoReader {
    #[cfg(feature = "ros2")]
    topics: skillseg_ros2::TopicMap,
}

impl DemoReader {
    /// A reader whose bags are read with a topic map: a preset (`default`, `franka`,
    /// `ur-robotiq`) or a TOML file, as `--topics` takes it.
    #[cfg(feature = "ros2")]
    pub fn with_topics(argument: &str) -> anyhow::Result<DemoReader> {
        let topics =
            skillseg_ros2::TopicMap::from_argument(argument).map_err(anyhow::Error::msg)?;
        Ok(DemoReader { topics })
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

    /// Reads one demonstration: a CSV v1 file (`.csv`, `.csv.gz`) or a rosbag2 bag.
    pub fn read(&self, path: &Path, progress: &dyn Progress) -> anyhow::Result<Demonstration> {
        #[cfg(feature = "ros2")]
        if is_bag(path) {
            return Ok(self.read_bag(path, progress)?.demonstration);
        }
        let _ = progress;
        Ok(skillseg_io::read_demonstration(path)?)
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
/// their CSV files and bags. With `users`, a directory's `manifest.json` restricts it to those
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

/// The task program of one recogniser's runs over a whole demonstration (symbolic or window
/// alone), every segment final.
pub fn plain_program(runs: &[LabelRun], demo: &Demonstration) -> TaskProgram {
    TaskProgram {
        schema_version: TASK_SCHEMA_VERSION,
        segments: task_segments(runs, demo.samples(), demo.end_time(), Stage::Final),
    }
}
