//! `skillseg segment-dataset`: recognises the skills of every episode of a LeRobot dataset in
//! parallel and writes them back, as a per-frame `skill` column in an annotated copy of the
//! dataset or as a separate annotations file (crate `skillseg-tabular`, module `lerobot`).

use crate::commands::segment::{model_for, recognise_streaming};
use crate::data::{self, DemoInput};
use crate::progress;
use anyhow::Context;
use rayon::prelude::*;
use serde::Serialize;
use skillseg_recognize::{RecognizerModel, TaskProgram};
use skillseg_tabular::lerobot::{
    DataFile, Dataset, Episode, copy_dataset_without_data, dataset_map,
};
use skillseg_tabular::{ColumnMap, GripperSource, OutColumn, assemble};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Arguments of `skillseg segment-dataset`.
#[derive(clap::Args)]
pub struct Args {
    /// The dataset's root directory: `meta/info.json` and `data/chunk-*/*.parquet` (LeRobot
    /// v2.x or v3.0). Pose, wrench and gripper entries are named with `--columns MAP.toml`,
    /// e.g. `pos_x = "observation.state[0]"`; `time` is the `timestamp` column unless mapped.
    pub dataset: PathBuf,
    /// Write an annotated copy of the dataset to this new directory: every file as it is, the
    /// data files with a per-frame `skill` column added, `meta/info.json` declaring it.
    #[arg(
        short,
        long,
        value_name = "DIR",
        required_unless_present = "annotations"
    )]
    pub output: Option<PathBuf>,
    /// Write the skills to this annotations file instead (or as well): one row per recognised
    /// skill with episode_index, start_frame, end_frame (inclusive), start_s, end_s; CSV, or
    /// JSON if the name ends in `.json`.
    #[arg(long, value_name = "FILE")]
    pub annotations: Option<PathBuf>,
    /// Model file from `skillseg train`; without it, the built-in default model.
    #[arg(long)]
    pub model: Option<PathBuf>,
}

/// One recognised skill of an episode, as the annotations file lists it.
#[derive(Clone, Debug, Serialize)]
struct Annotation {
    episode_index: i64,
    start_frame: i64,
    end_frame: i64,
    skill: String,
    start_s: f64,
    end_s: f64,
}

/// An episode recognised: the skill of each of its rows, and its annotations.
struct Recognised {
    skills: Vec<String>,
    annotations: Vec<Annotation>,
}

/// Runs `skillseg segment-dataset`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let dataset = Dataset::open(&args.dataset)?;
    if let Some(output) = &args.output {
        let occupied = std::fs::read_dir(output).is_ok_and(|mut entries| entries.next().is_some());
        if occupied {
            anyhow::bail!(
                "{}: the annotated copy goes to a new (or empty) directory",
                output.display()
            );
        }
    }
    let map = dataset_map(&data::column_map());
    let model = Arc::new(model_for(args.model.as_ref(), None)?);
    if let Some(output) = &args.output {
        copy_dataset_without_data(&dataset, output)?;
    }
    let total = dataset
        .total_episodes
        .map_or(dataset.data_files.len(), |episodes| episodes as usize);
    let bar = progress::bar("episodes", total);
    let no_gripper = AtomicBool::new(false);
    let annotations = (0..dataset.data_files.len())
        .into_par_iter()
        .map(|position| {
            let file = dataset.read_file(position)?;
            let episodes = file
                .episodes
                .par_iter()
                .map(|episode| {
                    let recognised = recognise_episode(&file, episode, &map, &model, &no_gripper);
                    bar.inc(1);
                    recognised
                })
                .collect::<anyhow::Result<Vec<_>>>()?;
            let mut skills = vec![String::new(); file.table.rows];
            let mut annotations = Vec::new();
            for (episode, recognised) in file.episodes.iter().zip(episodes) {
                for (&row, skill) in episode.rows.iter().zip(recognised.skills) {
                    skills[row] = skill;
                }
                annotations.extend(recognised.annotations);
            }
            if let Some(output) = &args.output {
                file.write_annotated(skills, output)?;
            }
            anyhow::Ok(annotations)
        })
        .collect::<anyhow::Result<Vec<_>>>()?
        .into_iter()
        .flatten()
        .collect::<Vec<_>>();
    bar.finish_and_clear();
    if no_gripper.load(Ordering::Relaxed) {
        eprintln!(
            "warning: {}: {}",
            args.dataset.display(),
            skillseg_frontend::NO_GRIPPER
        );
    }
    if let Some(path) = &args.annotations {
        write_annotations(path, &annotations)?;
    }
    let episodes: std::collections::BTreeSet<i64> =
        annotations.iter().map(|a| a.episode_index).collect();
    println!(
        "{}: {} episode(s) of LeRobot {} segmented into {} skill(s){}{}",
        args.dataset.display(),
        episodes.len(),
        dataset.version,
        annotations.len(),
        args.output.as_ref().map_or_else(String::new, |dir| format!(
            "; annotated copy in {}",
            dir.display()
        )),
        args.annotations
            .as_ref()
            .map_or_else(String::new, |file| format!(
                "; annotations in {}",
                file.display()
            )),
    );
    Ok(())
}

/// Reads one episode through the map and recognises it online, as `segment` does.
fn recognise_episode(
    file: &DataFile,
    episode: &Episode,
    map: &ColumnMap,
    model: &Arc<RecognizerModel>,
    no_gripper: &AtomicBool,
) -> anyhow::Result<Recognised> {
    let table = file.episode_table(episode);
    let plan = map
        .resolve(&table.names)
        .map_err(|why| anyhow::anyhow!("{}: {why}", table.path.display()))?;
    let read =
        assemble(&table, &plan, map).with_context(|| format!("episode {}", episode.index))?;
    for warning in &read.warnings {
        eprintln!(
            "warning: {}: episode {}: {warning}",
            table.path.display(),
            episode.index
        );
    }
    if read.gripper == GripperSource::Absent {
        no_gripper.store(true, Ordering::Relaxed);
    }
    let times: Vec<f64> = read
        .demonstration
        .samples()
        .iter()
        .map(|s| s.time)
        .collect();
    let mut input = DemoInput::Loaded {
        path: PathBuf::from(format!(
            "{} episode {}",
            table.path.display(),
            episode.index
        )),
        demo: read.demonstration,
        gripper: read.gripper,
        next: 0,
    };
    let program = recognise_streaming(model, &mut input)?;
    let skills = frame_skills(&program, &times);
    let frames = file.frame_indices(episode);
    Ok(Recognised {
        annotations: runs(episode.index, &frames, &times, &skills),
        skills,
    })
}

/// The skill of each frame: that of the segment its time falls in (the segments tile the
/// demonstration; a frame past the last end keeps the last skill).
fn frame_skills(program: &TaskProgram, times: &[f64]) -> Vec<String> {
    let mut segment = 0;
    times
        .iter()
        .map(|&time| {
            while segment + 1 < program.segments.len() && time >= program.segments[segment].end {
                segment += 1;
            }
            program
                .segments
                .get(segment)
                .map_or_else(String::new, |s| s.label.name().to_owned())
        })
        .collect()
}

/// Runs of equal skills as annotations with their first and last frame.
fn runs(episode: i64, frames: &[i64], times: &[f64], skills: &[String]) -> Vec<Annotation> {
    let mut annotations: Vec<Annotation> = Vec::new();
    for (row, skill) in skills.iter().enumerate() {
        match annotations.last_mut() {
            Some(last) if &last.skill == skill => {
                last.end_frame = frames[row];
                last.end_s = times[row];
            }
            _ => annotations.push(Annotation {
                episode_index: episode,
                start_frame: frames[row],
                end_frame: frames[row],
                skill: skill.clone(),
                start_s: times[row],
                end_s: times[row],
            }),
        }
    }
    annotations
}

fn write_annotations(path: &Path, annotations: &[Annotation]) -> anyhow::Result<()> {
    let json = path
        .extension()
        .is_some_and(|extension| extension.eq_ignore_ascii_case("json"));
    if json {
        skillseg_io::write_json(path, annotations)?;
        return Ok(());
    }
    let column = |value: &dyn Fn(&Annotation) -> i64| {
        OutColumn::I64(annotations.iter().map(value).collect())
    };
    let seconds = |value: &dyn Fn(&Annotation) -> f64| {
        OutColumn::F64(annotations.iter().map(value).collect())
    };
    let columns = vec![
        ("episode_index".to_owned(), column(&|a| a.episode_index)),
        ("start_frame".to_owned(), column(&|a| a.start_frame)),
        ("end_frame".to_owned(), column(&|a| a.end_frame)),
        (
            "skill".to_owned(),
            OutColumn::Text(annotations.iter().map(|a| a.skill.clone()).collect()),
        ),
        ("start_s".to_owned(), seconds(&|a| a.start_s)),
        ("end_s".to_owned(), seconds(&|a| a.end_s)),
    ];
    skillseg_io::write_atomic(path, |output| {
        skillseg_tabular::write_csv_columns(output, &columns)
    })?;
    Ok(())
}
