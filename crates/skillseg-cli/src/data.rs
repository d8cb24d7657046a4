//! Loading demonstrations and models from disk for the commands.

use crate::progress;
use skillseg_core::Demonstration;
use skillseg_frontend::{DemoReader, Quiet};
use skillseg_io::{ReadError, Record, Repair, Repairs};
use std::io::BufRead;
use std::path::{Path, PathBuf};

pub use skillseg_frontend::{
    demonstration_files, display_paths, file_sha256, is_bag, load_model, load_model_file,
    params_with_overrides, save_model_file,
};

/// How demonstrations are read: bags with the topic map of `--topics`, else the default map.
static READER: std::sync::OnceLock<DemoReader> = std::sync::OnceLock::new();

/// Sets the topic map of every bag read from now on (`--topics PRESET|MAP.toml`).
#[cfg(feature = "ros2")]
pub fn set_topic_map(argument: &str) -> anyhow::Result<()> {
    READER
        .set(DemoReader::with_topics(argument)?)
        .map_err(|_| anyhow::anyhow!("the topic map is already set"))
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

/// Reads one demonstration: a CSV v1 file (`.csv`, `.csv.gz`) or a rosbag2 bag.
pub fn read_demonstration(path: &Path) -> anyhow::Result<Demonstration> {
    reader().read(path, &Quiet)
}

/// A demonstration read record by record: a CSV file streamed line by line, or a bag, which is
/// aligned whole (every topic is resampled onto the wrench stamps) and then handed out sample by
/// sample, its records numbered by sample instead of line.
pub enum DemoInput {
    /// A CSV v1 file.
    Csv(skillseg_io::DemoReader<Box<dyn BufRead + Send>>),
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
            skillseg_io::DemoReader::open(path)?.with_repairs(repairs),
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

/// Reads demonstration files (CSV or bags) in parallel with a progress bar; the first bad file
/// is an error naming it.
pub fn read_demonstrations(files: &[PathBuf]) -> anyhow::Result<Vec<Demonstration>> {
    progress::with_bars(|bars| reader().read_all(files, bars))
}
