use crate::commands::train::SearchChoice;
use crate::{data, default_model};
use skillseg_core::LabelRun;
use skillseg_recognize::task::task_segments;
use skillseg_recognize::{Stage, TaskProgram, task::TASK_SCHEMA_VERSION};
use std::path::PathBuf;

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
    /// Demonstration CSV (or .csv.gz).
    pub file: PathBuf,
    /// Model file from `skillseg train`; without it, the built-in default model.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Which recogniser's result to print.
    #[arg(long, value_enum, default_value_t = Output::Combined)]
    pub mode: Output,
    /// Override the model's search of the segments pool.
    #[arg(long, value_enum)]
    pub search: Option<SearchChoice>,
    /// Print the task representation as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Loads the model named on the command line, or the default one.
pub fn model_for(
    path: Option<&PathBuf>,
    search: Option<SearchChoice>,
) -> anyhow::Result<skillseg_recognize::RecognizerModel> {
    let model = match path {
        Some(path) => data::load_model(path)?,
        None => default_model::default_model(true)?,
    };
    Ok(match search {
        Some(choice) => model.with_mode(choice.mode())?,
        None => model,
    })
}

/// Prints a task program as a table.
pub fn print_table(program: &TaskProgram) {
    println!(
        "{:>3}  {:<14} {:>8} {:>8} {:>7}  {:<11} {:>9}  scores",
        "#", "skill", "start s", "end s", "dur s", "stage", "peak |f|"
    );
    for (i, segment) in program.segments.iter().enumerate() {
        let scores = segment
            .scores
            .iter()
            .map(|s| format!("{} {:.2}", s.label, s.score))
            .collect::<Vec<_>>()
            .join(", ");
        println!(
            "{:>3}  {:<14} {:>8.2} {:>8.2} {:>7.2}  {:<11} {:>7.1} N  {}",
            i + 1,
            segment.label.name(),
            segment.start,
            segment.end,
            segment.end - segment.start,
            format!("{:?}", segment.stage).to_lowercase(),
            segment.parameters.peak_force,
            scores
        );
    }
}

/// Runs `skillseg segment`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let demo = skillseg_io::read_demonstration(&args.file)?;
    let model = std::sync::Arc::new(model_for(args.model.as_ref(), args.search)?);
    let recognition = model
        .recognize(demo.samples())
        .map_err(|err| anyhow::anyhow!("{}: {err}", args.file.display()))?;
    let program = match args.mode {
        Output::Combined => recognition.task,
        Output::Symbolic => plain_program(&recognition.symbolic, &demo),
        Output::Window => plain_program(&recognition.window_with_gripper(), &demo),
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&program)?);
    } else {
        print_table(&program);
    }
    Ok(())
}

fn plain_program(runs: &[LabelRun], demo: &skillseg_core::Demonstration) -> TaskProgram {
    TaskProgram {
        schema_version: TASK_SCHEMA_VERSION,
        segments: task_segments(runs, demo.samples(), demo.end_time(), Stage::Final),
    }
}
