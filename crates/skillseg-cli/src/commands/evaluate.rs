use crate::commands::segment::{Output, model_for};
use crate::commands::train::SearchChoice;
use crate::{data, progress};
use rayon::prelude::*;
use skillseg_core::Demonstration;
use skillseg_recognize::RecognizerModel;
use skillseg_report::tables::{
    METRICS_HEADER, confusion_table, markdown, metrics_row, per_skill_table, timeline_row,
};
use skillseg_report::{
    EvalSettings, FileEvaluation, Recogniser, Totals, UncertaintyCounts, confusion_svg,
};
use std::path::PathBuf;
use std::sync::Arc;

/// Arguments of `skillseg evaluate`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub files: DataArgs,
    /// Model file; without it, the built-in default model.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Override the model's search of the segments pool.
    #[arg(long, value_enum)]
    pub search: Option<SearchChoice>,
    #[command(flatten)]
    pub recognisers: RecogniserArgs,
    #[command(flatten)]
    pub scoring: ScoringArgs,
    /// Print one line per file.
    #[arg(long)]
    pub per_file: bool,
    /// Write the confusion matrix of the last recogniser of `--mode` as an SVG heat map.
    #[arg(long, short)]
    pub output: Option<PathBuf>,
}

/// The labelled files to score, shared by `evaluate` and `cv`.
#[derive(clap::Args)]
pub struct DataArgs {
    /// Labelled demonstration files or directories of them.
    #[arg(long, required = true, num_args = 1..)]
    pub data: Vec<PathBuf>,
    /// Only the files of these users (needs the directory's manifest.json), e.g. 4,5,6.
    #[arg(long, value_delimiter = ',')]
    pub users: Option<Vec<u32>>,
}

impl DataArgs {
    /// The files named, restricted to the users asked for.
    pub fn files(&self) -> anyhow::Result<Vec<PathBuf>> {
        data::demonstration_files(&self.data, self.users.as_deref())
    }
}

/// The recognisers to report, shared by `evaluate` and `cv`.
#[derive(clap::Args)]
pub struct RecogniserArgs {
    /// The recognisers to report, e.g. `symbolic,combined`; the last one's confusion matrix and
    /// per-skill table are printed (and drawn with `evaluate -o`).
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "symbolic,window,combined"
    )]
    pub mode: Vec<Output>,
}

impl RecogniserArgs {
    /// The recognisers, in the order asked for.
    pub fn recognisers(&self) -> Vec<Recogniser> {
        self.mode.iter().map(|&output| recogniser(output)).collect()
    }
}

/// How lines are scored, shared by `evaluate`, `cv` and `compare`.
#[derive(clap::Args)]
pub struct ScoringArgs {
    /// Line-matching tolerance, seconds.
    #[arg(long, default_value_t = 0.2)]
    pub tolerance: f64,
    /// Douglas-Peucker tolerance of the time-line representation, metres.
    #[arg(long, default_value_t = 0.01)]
    pub timeline_epsilon: f64,
}

impl ScoringArgs {
    /// The settings, checked.
    pub fn settings(&self) -> anyhow::Result<EvalSettings> {
        if !(self.tolerance.is_finite() && self.tolerance >= 0.0) {
            anyhow::bail!("--tolerance must be a non-negative number of seconds");
        }
        if !(self.timeline_epsilon.is_finite() && self.timeline_epsilon > 0.0) {
            anyhow::bail!("--timeline-epsilon must be a positive number of metres");
        }
        Ok(EvalSettings {
            tolerance: self.tolerance,
            timeline_epsilon: self.timeline_epsilon,
        })
    }
}

/// The recogniser a `--mode` value names.
fn recogniser(output: Output) -> Recogniser {
    match output {
        Output::Symbolic => Recogniser::Symbolic,
        Output::Window => Recogniser::Window,
        Output::Combined => Recogniser::Combined,
    }
}

/// Evaluates named demonstrations in parallel with a progress bar.
pub fn evaluate_demos(
    model: &Arc<RecognizerModel>,
    demos: &[(String, Demonstration)],
    settings: &EvalSettings,
    message: &str,
) -> anyhow::Result<Vec<FileEvaluation>> {
    let bar = progress::bar(message, demos.len());
    let results = demos
        .par_iter()
        .map(|(name, demo)| {
            let result = FileEvaluation::compute(model, name, demo, settings);
            bar.inc(1);
            result
        })
        .collect::<Result<Vec<_>, _>>()?;
    bar.finish_and_clear();
    Ok(results)
}

/// Prints every metric of the chosen recognisers over `results`, then the confusion matrix and
/// per-skill table of the last of them. `model` names the model in the table.
pub fn print_summary(
    results: &[FileEvaluation],
    recognisers: &[Recogniser],
    settings: &EvalSettings,
    model: &str,
) {
    println!(
        "{} files, tolerance ±{} s\n",
        results.len(),
        settings.tolerance
    );
    // The headline first, one plain line per recogniser (scripts read these), then every
    // metric as a table.
    println!("{:<10} {:>8} {:>8}", "recogniser", "C", "line F1");
    for &r in recognisers {
        let totals = Totals::of(results, r);
        println!(
            "{:<10} {:>8.3} {:>8.3}",
            r.name(),
            totals.accuracy(),
            totals.f1()
        );
    }
    println!("combined {}", UncertaintyCounts::total(results).summary());
    println!();
    let mut rows: Vec<Vec<String>> = recognisers
        .iter()
        .map(|&r| metrics_row(model, r, &Totals::of(results, r)))
        .collect();
    rows.push(timeline_row(&Totals::timeline(results), results.len()));
    println!("{}", markdown(&METRICS_HEADER, &rows));
    if let Some(&last) = recognisers.last() {
        let totals = Totals::of(results, last);
        println!(
            "confusion of the {} recogniser (rows: truth, row-normalised):\n\n{}",
            last.name(),
            confusion_table(&totals.confusion)
        );
        println!(
            "per skill, {} recogniser:\n\n{}",
            last.name(),
            per_skill_table(&totals.confusion, false)
        );
    }
}

fn file_names(files: &[PathBuf]) -> Vec<String> {
    files
        .iter()
        .map(|file| {
            file.file_name().map_or_else(
                || file.display().to_string(),
                |n| n.to_string_lossy().into_owned(),
            )
        })
        .collect()
}

/// Reads demonstration files and names each by its file name.
pub fn read_named(files: &[PathBuf]) -> anyhow::Result<Vec<(String, Demonstration)>> {
    let demos = data::read_demonstrations(files)?;
    Ok(file_names(files).into_iter().zip(demos).collect())
}

/// Runs `skillseg evaluate`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let settings = args.scoring.settings()?;
    let files = args.files.files()?;
    let model = Arc::new(model_for(args.model.as_ref(), args.search)?);
    let demos = read_named(&files)?;
    let results = evaluate_demos(&model, &demos, &settings, "evaluating")?;
    let recognisers = args.recognisers.recognisers();

    if args.per_file {
        let mut rows = Vec::new();
        for result in &results {
            for &r in &recognisers {
                let m = result.metrics(r);
                rows.push(vec![
                    result.name.clone(),
                    r.name().to_owned(),
                    format!("{:.3}", m.accuracy),
                    format!("{:.3}", m.lines.f1()),
                    format!("{} / {}", m.predicted_segments, m.true_segments),
                    m.sequence_edit_distance.to_string(),
                    if result.sequence_exact(r) {
                        "exact"
                    } else {
                        "differs"
                    }
                    .to_owned(),
                ]);
            }
        }
        println!(
            "{}",
            markdown(
                &[
                    "file",
                    "recogniser",
                    "C",
                    "line F1",
                    "segments / true",
                    "edit distance",
                    "sequence"
                ],
                &rows
            )
        );
    }
    let model_name = args.model.as_ref().map_or_else(
        || "default".to_owned(),
        |path| {
            path.file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
        },
    );
    print_summary(&results, &recognisers, &settings, &model_name);
    if let (Some(path), Some(&last)) = (&args.output, recognisers.last()) {
        let totals = Totals::of(&results, last);
        let title = format!(
            "{} recogniser, {} files: C = {:.3}",
            last.name(),
            totals.files,
            totals.accuracy()
        );
        let svg = confusion_svg(&totals.confusion, &title)?;
        skillseg_io::write_atomic(path, |out| out.write_all(svg.as_bytes()))?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}
