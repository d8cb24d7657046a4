use crate::commands::inspect::{open_reader, warn_repairs};
use crate::commands::train::SearchChoice;
use crate::data::DemoInput;
use crate::{data, progress};
use skillseg_frontend::{default_model, plain_program};
use skillseg_recognize::{
    OnlineEvent, OnlineRecognizer, RecognizerModel, TaskProgram, task::TASK_SCHEMA_VERSION,
};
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

/// Arguments of `skillseg segment`.
#[derive(clap::Args)]
pub struct Args {
    /// Demonstration CSV (or .csv.gz), or a rosbag2 bag.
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
    /// Print the task representation as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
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

/// Prints a task program as a table.
pub fn print_table(program: &TaskProgram) {
    println!(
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
        println!(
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
        println!(
            "{uncertain} segment(s) marked ? are uncertain: their features lie beyond what the \
             model's training data covers; check their labels"
        );
    }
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
    if args.json {
        println!("{}", serde_json::to_string_pretty(&program)?);
    } else {
        print_table(&program);
    }
    Ok(())
}

/// Pushes every record through the online recogniser as it is read; its final segments are
/// the offline result (offline recognition is built on the same recogniser). Dropouts are
/// reported as warnings.
fn recognise_streaming(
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
