use crate::commands::segment::model_for;
use crate::commands::train::SearchChoice;
use crate::{data, progress};
use rayon::prelude::*;
use skillseg_core::{LabelRun, Skill};
use skillseg_eval::{ConfusionMatrix, FileMetrics, LineMatch, skill_sequence};
use skillseg_recognize::expand;
use std::path::PathBuf;
use std::sync::Arc;

/// Arguments of `skillseg evaluate`.
#[derive(clap::Args)]
pub struct Args {
    /// Labelled demonstration files or directories of them.
    #[arg(long, required = true, num_args = 1..)]
    pub data: Vec<PathBuf>,
    /// Only the files of these users (needs the directory's manifest.json), e.g. 4,5,6.
    #[arg(long, value_delimiter = ',')]
    pub users: Option<Vec<u32>>,
    /// Model file; without it, the built-in default model.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Override the model's search of the segments pool.
    #[arg(long, value_enum)]
    pub search: Option<SearchChoice>,
    /// Line-matching tolerance, seconds.
    #[arg(long, default_value_t = 0.2)]
    pub tolerance: f64,
    /// Print one line per file.
    #[arg(long)]
    pub per_file: bool,
}

/// The recognisers compared, in report order.
const RECOGNISERS: [&str; 3] = ["symbolic", "window", "combined"];

struct FileResult {
    name: String,
    truth: Vec<Skill>,
    predictions: [Vec<Skill>; 3],
    metrics: [FileMetrics; 3],
}

/// Runs `skillseg evaluate`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let files = data::demonstration_files(&args.data, args.users.as_deref())?;
    let model = Arc::new(model_for(args.model.as_ref(), args.search)?);
    let bar = progress::bar("evaluating", files.len());
    let results = files
        .par_iter()
        .map(|file| {
            let demo = skillseg_io::read_demonstration(file)?;
            let truth = demo
                .labels()
                .ok_or_else(|| anyhow::anyhow!("{}: evaluation needs labels", file.display()))?
                .to_vec();
            let recognition = model
                .recognize(demo.samples())
                .map_err(|err| anyhow::anyhow!("{}: {err}", file.display()))?;
            let runs: [&[LabelRun]; 3] = [
                &recognition.symbolic,
                &recognition.window_with_gripper(),
                &recognition.combined,
            ];
            let predictions = runs.map(expand);
            let times = demo.times();
            let metrics = predictions.clone().map(|predicted| {
                FileMetrics::compute(&times, &truth, &predicted, args.tolerance)
                    .expect("a file that loaded has samples")
            });
            bar.inc(1);
            anyhow::Ok(FileResult {
                name: file
                    .file_name()
                    .map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
                truth,
                predictions,
                metrics,
            })
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    bar.finish_and_clear();

    if args.per_file {
        println!(
            "{:<36} {:>8} {:>8} {:>8} {:>8}  sequence",
            "file", "C", "F1", "segs", "true"
        );
        for result in &results {
            let m = &result.metrics[2];
            let exact = skill_sequence(&result.truth) == skill_sequence(&result.predictions[2]);
            println!(
                "{:<36} {:>8.3} {:>8.3} {:>8} {:>8}  {}",
                result.name,
                m.accuracy,
                m.lines.f1(),
                m.predicted_segments,
                m.true_segments,
                if exact { "exact" } else { "differs" }
            );
        }
        println!();
    }
    println!("{} files, tolerance ±{} s", results.len(), args.tolerance);
    println!(
        "{:<10} {:>8} {:>8} {:>10} {:>12}",
        "recogniser", "C", "line F1", "segments", "exact seqs"
    );
    let true_segments: usize = results.iter().map(|r| r.metrics[0].true_segments).sum();
    for (k, name) in RECOGNISERS.iter().enumerate() {
        let mut confusion = ConfusionMatrix::default();
        let mut lines = LineMatch::default();
        let mut segments = 0;
        let mut exact = 0;
        for result in &results {
            confusion.add(&result.truth, &result.predictions[k]);
            lines.add(result.metrics[k].lines);
            segments += result.metrics[k].predicted_segments;
            exact += usize::from(
                skill_sequence(&result.truth) == skill_sequence(&result.predictions[k]),
            );
        }
        println!(
            "{:<10} {:>8.3} {:>8.3} {:>10} {:>7}/{:<4}",
            name,
            confusion.accuracy().unwrap_or(0.0),
            lines.f1(),
            format!("{segments}/{true_segments}"),
            exact,
            results.len()
        );
        if k == 2 {
            println!("\nper-skill recall / precision of the combined recogniser:");
            for skill in Skill::CONCRETE {
                let show = |v: Option<f64>| v.map_or("   -".to_owned(), |v| format!("{v:.3}"));
                println!(
                    "  {:<14} {} / {}",
                    skill.name(),
                    show(confusion.recall(skill)),
                    show(confusion.precision(skill))
                );
            }
        }
    }
    Ok(())
}
