use crate::commands::inspect::{open_reader, warn_repairs};
use crate::commands::train::SearchChoice;
use crate::data::DemoInput;
use crate::{data, progress};
use skillseg_frontend::{default_model, plain_program};
use skillseg_recognize::TaskSegment;
use skillseg_recognize::{
    OnlineEvent, OnlineRecognizer, RecognizerModel, TaskProgram, task::TASK_SCHEMA_VERSION,
};
use skillseg_tabular::OutColumn;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Dropouts reported one by one; the rest are counted.
const DROPOUTS_LISTED: usize = 5;

/// Which recogniser's result to print.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Output {
    /// Symbolic recognition only (stage 1a): move, contact and gripper skills.
    Symbolic,
    /// The window SVM only (stage 1b), with the symbolic gripper skills written over it.
    Window,
    /// The combined recognition (stage 4).
    Combined,
}

/// How `segment` writes the task.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// A table for people (the default).
    Table,
    /// The task representation as JSON (TASK_FORMAT.md).
    Json,
    /// One row per segment, as CSV.
    Csv,
    /// One row per segment, as Parquet (needs `--output`; cargo feature `parquet`).
    Parquet,
}

/// Arguments of `skillseg segment`.
#[derive(clap::Args)]
pub struct Args {
    /// Demonstration CSV (or .csv.gz) of any layout, Parquet file, or rosbag2 bag.
    pub file: PathBuf,
    /// Model file from `skillseg train`; without it, the built-in default model.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Which recogniser's result to print. `combined` streams the file through the online
    /// recogniser (any size, constant memory); `symbolic` and `window` load it whole.
    #[arg(long, value_enum, default_value_t = Output::Combined)]
    pub mode: Output,
    /// Override the model's search of the segments pool.
    #[arg(long, value_enum)]
    pub search: Option<SearchChoice>,
    /// Print the task representation as JSON instead of a table (`--format json`).
    #[arg(long, conflicts_with = "format")]
    pub json: bool,
    /// How to write the task: a table, JSON, or one row per segment as CSV or Parquet.
    #[arg(long, value_enum)]
    pub format: Option<Format>,
    /// Write the task to this file (atomically) instead of standard output.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Repair instead of rejecting, with a warning (as `inspect --repair`).
    #[arg(long)]
    pub repair: bool,
}

/// Loads the model named on the command line, or the default one.
pub fn model_for(
    path: Option<&PathBuf>,
    search: Option<SearchChoice>,
) -> anyhow::Result<skillseg_recognize::RecognizerModel> {
    let model = match path {
        Some(path) => data::load_model(path)?,
        None => progress::with_bars(|bars| default_model::default_model(true, bars))?,
    };
    Ok(match search {
        Some(choice) => model.with_mode(choice.mode())?,
        None => model,
    })
}

/// A task program as a table for people.
pub fn render_table(program: &TaskProgram) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    // Writing to a String cannot fail.
    let _ = writeln!(
        out,
        "{:>3}  {:<14} {:>8} {:>8} {:>7}  {:<11} {:>9}  {:>7}  scores",
        "#", "skill", "start s", "end s", "dur s", "stage", "peak |f|", "novelty"
    );
    for (i, segment) in program.segments.iter().enumerate() {
        let scores = segment
            .scores
            .iter()
            .map(|s| format!("{} {:.2}", s.label, s.score))
            .collect::<Vec<_>>()
            .join(", ");
        // A novelty beyond 1 is outside what held-out training data reached: flag the label.
        let novelty = match segment.novelty {
            Some(novelty) if segment.uncertain => format!("{novelty:.1} ?"),
            Some(novelty) => format!("{novelty:.1}  "),
            None => "–  ".to_owned(),
        };
        let _ = writeln!(
            out,
            "{:>3}  {:<14} {:>8.2} {:>8.2} {:>7.2}  {:<11} {:>7.1} N  {:>7}  {}",
            i + 1,
            segment.label.name(),
            segment.start,
            segment.end,
            segment.end - segment.start,
            format!("{:?}", segment.stage).to_lowercase(),
            segment.parameters.peak_force,
            novelty,
            scores
        );
    }
    let uncertain = program.segments.iter().filter(|s| s.uncertain).count();
    if uncertain > 0 {
        let _ = writeln!(
            out,
            "{uncertain} segment(s) marked ? are uncertain: their features lie beyond what the \
             model's training data covers; check their labels"
        );
    }
    out
}

/// The segments of a task as columns, one row per segment.
pub fn task_columns(program: &TaskProgram) -> Vec<(String, OutColumn)> {
    let segments = &program.segments;
    let numbers =
        |value: &dyn Fn(&TaskSegment) -> f64| OutColumn::F64(segments.iter().map(value).collect());
    let indices = |value: &dyn Fn(&TaskSegment) -> usize| {
        OutColumn::I64(segments.iter().map(|s| value(s) as i64).collect())
    };
    vec![
        (
            "segment".into(),
            OutColumn::I64((1..=segments.len() as i64).collect()),
        ),
        (
            "skill".into(),
            OutColumn::Text(segments.iter().map(|s| s.label.name().to_owned()).collect()),
        ),
        ("start_s".into(), numbers(&|s| s.start)),
        ("end_s".into(), numbers(&|s| s.end)),
        ("start_index".into(), indices(&|s| s.start_index)),
        ("end_index".into(), indices(&|s| s.end_index)),
        (
            "stage".into(),
            OutColumn::Text(
                segments
                    .iter()
                    .map(|s| format!("{:?}", s.stage).to_lowercase())
                    .collect(),
            ),
        ),
        (
            "novelty".into(),
            OutColumn::OptionalF64(segments.iter().map(|s| s.novelty).collect()),
        ),
        (
            "uncertain".into(),
            OutColumn::Bool(segments.iter().map(|s| s.uncertain).collect()),
        ),
        ("peak_force_n".into(), numbers(&|s| s.parameters.peak_force)),
        ("mean_force_n".into(), numbers(&|s| s.parameters.mean_force)),
        (
            "peak_torque_nm".into(),
            numbers(&|s| s.parameters.peak_torque),
        ),
        (
            "path_length_m".into(),
            numbers(&|s| s.parameters.path_length),
        ),
    ]
}

/// Writes the task's segments as a Parquet table.
#[cfg(feature = "parquet")]
fn write_parquet_task(output: &Path, program: &TaskProgram) -> anyhow::Result<()> {
    Ok(skillseg_tabular::parquet::write_parquet_columns(
        output,
        task_columns(program),
    )?)
}

/// Without the `parquet` feature, Parquet output is an error saying so.
#[cfg(not(feature = "parquet"))]
fn write_parquet_task(output: &Path, _: &TaskProgram) -> anyhow::Result<()> {
    anyhow::bail!(
        "{}: Parquet support is not built in (cargo feature `parquet`)",
        output.display()
    )
}

/// Writes the task in `format` to `output`, or prints it.
fn write_task(program: &TaskProgram, format: Format, output: Option<&Path>) -> anyhow::Result<()> {
    let text = match format {
        Format::Table => render_table(program),
        Format::Json => serde_json::to_string_pretty(program)? + "\n",
        Format::Csv => {
            let mut bytes = Vec::new();
            skillseg_tabular::write_csv_columns(&mut bytes, &task_columns(program))?;
            String::from_utf8(bytes)?
        }
        Format::Parquet => {
            let output = output
                .ok_or_else(|| anyhow::anyhow!("--format parquet needs --output FILE.parquet"))?;
            return write_parquet_task(output, program);
        }
    };
    match output {
        Some(output) => {
            skillseg_io::write_atomic(output, |file| file.write_all(text.as_bytes()))?;
        }
        None => print!("{text}"),
    }
    Ok(())
}

/// Runs `skillseg segment`.
pub fn run(args: Args) -> anyhow::Result<()> {
    // The header is checked before a model is trained or loaded.
    let mut reader = open_reader(&args.file, args.repair)?;
    let model = Arc::new(model_for(args.model.as_ref(), args.search)?);
    let program = if args.mode == Output::Combined {
        recognise_streaming(&model, &mut reader)?
    } else {
        let demo = reader.read_remaining()?;
        let recognition = model
            .recognize(demo.samples())
            .map_err(|err| anyhow::anyhow!("{}: {err}", args.file.display()))?;
        match args.mode {
            Output::Symbolic => plain_program(&recognition.symbolic, &demo),
            _ => plain_program(&recognition.window_with_gripper(), &demo),
        }
    };
    warn_repairs(&args.file, reader.repairs());
    let format = match (args.json, args.format) {
        (true, _) => Format::Json,
        (false, format) => format.unwrap_or(Format::Table),
    };
    write_task(&program, format, args.output.as_deref())?;
    if reader.lacks_gripper() {
        eprintln!(
            "note: {}: {}; the task above has none",
            args.file.display(),
            skillseg_frontend::NO_GRIPPER
        );
    }
    Ok(())
}

/// Pushes every record through the online recogniser as it is read; its final segments are
/// the offline result (offline recognition is built on the same recogniser). Dropouts are
/// reported as warnings.
pub fn recognise_streaming(
    model: &Arc<RecognizerModel>,
    reader: &mut DemoInput,
) -> anyhow::Result<TaskProgram> {
    let path = reader.path().to_owned();
    let mut recognizer = OnlineRecognizer::new(Arc::clone(model));
    let mut dropouts = 0;
    for record in reader.by_ref() {
        let record = record?;
        for event in recognizer.push(&record.sample) {
            match event {
                // The reader checks everything the recogniser does; kept as an error, not a
                // panic, should the two ever differ.
                OnlineEvent::Rejected { reason, .. } => {
                    anyhow::bail!("{}:{}: {reason}", path.display(), record.line)
                }
                OnlineEvent::Dropout { gap_s, .. } => {
                    dropouts += 1;
                    if dropouts <= DROPOUTS_LISTED {
                        warn_dropout(&path, record.line, *gap_s);
                    }
                }
                _ => {}
            }
        }
    }
    if dropouts > DROPOUTS_LISTED {
        eprintln!(
            "warning: {}: {} more dropout(s)",
            path.display(),
            dropouts - DROPOUTS_LISTED
        );
    }
    recognizer.finish();
    Ok(TaskProgram {
        schema_version: TASK_SCHEMA_VERSION,
        segments: recognizer.take_finalized(),
    })
}

fn warn_dropout(path: &Path, line: u64, gap_s: f64) {
    eprintln!(
        "warning: {}:{line}: no samples for {gap_s:.3} s before this one (sensor dropout); \
         features restart after the gap",
        path.display()
    );
}
