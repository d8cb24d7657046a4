//! Loading demonstrations and models from disk for the commands.

use crate::progress;
use skillseg_core::Demonstration;
use skillseg_frontend::{DemoReader, LoadedDemo, Quiet, is_layout_error};
use skillseg_io::{ReadError, ReadErrorKind, Record, Repair, Repairs};
use skillseg_tabular::{ColumnMap, GripperSource};
use std::io::BufRead;
use std::path::{Path, PathBuf};

pub use skillseg_frontend::{
    demonstration_files, display_paths, file_sha256, is_bag, load_model, load_model_file,
    params_with_overrides, save_model_file,
};

/// How demonstrations are read: bags with the topic map of `--topics`, else the default map.
static READER: std::sync::OnceLock<DemoReader> = std::sync::OnceLock::new();

/// Sets how every demonstration is read from now on: bags with the topic map of `--topics
/// PRESET|MAP.toml` (ignored without the `ros2` feature), other layouts with the column map of
/// `--columns MAP.toml`.
pub fn configure(topics: Option<&str>, columns: Option<&Path>) -> anyhow::Result<()> {
    #[cfg(feature = "ros2")]
    let reader = match topics {
        Some(argument) => DemoReader::with_topics(argument)?,
        None => DemoReader::default(),
    };
    #[cfg(not(feature = "ros2"))]
    let reader = {
        let _ = topics;
        DemoReader::default()
    };
    let reader = match columns {
        Some(path) => reader.with_columns(ColumnMap::from_file(path).map_err(anyhow::Error::msg)?),
        None => reader,
    };
    READER
        .set(reader)
        .map_err(|_| anyhow::anyhow!("how demonstrations are read is already set"))
}

/// The column map in use: `--columns`, else the empty map (CSV v1 names, units, conventions).
pub fn column_map() -> ColumnMap {
    reader().columns()
}

fn reader() -> &'static DemoReader {
    READER.get_or_init(DemoReader::default)
}

/// The topic map: `--topics`, else the default map.
#[cfg(feature = "ros2")]
pub fn topic_map() -> &'static skillseg_ros2::TopicMap {
    reader().topics()
}

/// Reads a bag with the topic map and prints the warnings of its report.
#[cfg(feature = "ros2")]
pub fn read_bag(path: &Path) -> anyhow::Result<skillseg_ros2::BagDemonstration> {
    reader().read_bag(path, &Quiet)
}

/// Reads one demonstration: CSV v1 or any other CSV layout (`.csv`, `.csv.gz`), Parquet, or a
/// rosbag2 bag.
pub fn read_demonstration(path: &Path) -> anyhow::Result<Demonstration> {
    reader().read(path, &Quiet)
}

/// A demonstration read record by record: a CSV v1 file streamed line by line, or a file of
/// another layout or a bag, which is read whole (a bag's topics are resampled onto the wrench
/// stamps) and then handed out sample by sample, its records numbered by sample instead of line.
pub enum DemoInput {
    /// A CSV v1 file.
    Csv(skillseg_io::DemoReader<Box<dyn BufRead + Send>>),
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
        let loaded = |loaded: LoadedDemo| DemoInput::Loaded {
            path: path.to_owned(),
            demo: loaded.demo,
            gripper: loaded.gripper,
            next: 0,
        };
        if let Some(other) = reader().read_other_layout(path, &Quiet)? {
            return Ok(loaded(other));
        }
        match skillseg_io::DemoReader::open(path) {
            Ok(csv) => Ok(DemoInput::Csv(csv.with_repairs(repairs))),
            Err(err) if is_layout_error(&err) => Ok(loaded(reader().read_by_name(path, &Quiet)?)),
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

/// Reads demonstration files (CSV, Parquet or bags) in parallel with a progress bar; the first bad file
/// is an error naming it.
pub fn read_demonstrations(files: &[PathBuf]) -> anyhow::Result<Vec<Demonstration>> {
    progress::with_bars(|bars| reader().read_all(files, bars))
}
