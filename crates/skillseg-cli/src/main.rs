//! The `skillseg` command-line tool: simulate, inspect, train, segment and watch kinesthetic
//! demonstrations.

mod commands;
mod data;
mod progress;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Live skill recognition during kinesthetic teaching.
#[derive(Parser)]
#[command(name = "skillseg", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Topic map for rosbag2 bags: a preset (default, franka, ur-robotiq) or a TOML file.
    #[cfg(feature = "ros2")]
    #[arg(long, global = true, value_name = "PRESET|MAP.toml")]
    topics: Option<String>,
    /// Column map for demonstrations in other layouts (CSV with other column names, order,
    /// units or conventions; Parquet); see FORMAT.md. Without it, files are read by the CSV
    /// v1 column names.
    #[arg(long, global = true, value_name = "MAP.toml")]
    columns: Option<std::path::PathBuf>,
}

#[derive(Subcommand)]
enum Command {
    /// Print a summary of a demonstration file: duration, rate, labels, wrench ranges.
    Inspect(commands::inspect::Args),
    /// Draw position z and force over time with coloured skill bands (SVG), like the paper's Fig. 9.
    Plot(commands::plot::Args),
    /// Simulate, train (or reuse the cached default model), and recognise a stamping and an
    /// assembly demonstration online, next to the ground truth.
    Demo(commands::demo::Args),
    /// Measure recognition against labelled demonstrations: accuracy, line F1, confusion.
    Evaluate(commands::evaluate::Args),
    /// Cross-validate a recogniser: folds by whole files, or by user with --group-by-user.
    Cv(commands::cv::Args),
    /// The symbolic, window and combined recognisers and the time-line side by side (Fig. 7).
    Compare(commands::compare::Args),
    /// Reproduce the paper's experiments on simulated and real data and write a report.
    Report(commands::report::Args),
    /// Train a recogniser on labelled demonstrations.
    Train(commands::train::Args),
    /// Adapt a model to the teacher's robot: retrain it with their labelled (corrected)
    /// demonstrations added to its training set, checked on held-out demonstrations.
    Adapt(commands::adapt::Args),
    /// Print a model file's settings, training set per skill and lineage.
    InspectModel(commands::inspect_model::Args),
    /// Recognise the skills of a demonstration file and print the task representation.
    Segment(commands::segment::Args),
    /// Run a task program on the simulated robot in its demonstration's scene: per-skill
    /// outcomes, the robot's labelled recording, and with --check its recognition.
    Execute(commands::execute::Args),
    /// Serve the live task representation in the browser: watch, check and correct.
    Serve(commands::serve::Args),
    /// Write simulated, labelled kinesthetic demonstrations and a manifest.json.
    Simulate(commands::simulate::Args),
    /// Convert a recording (rosbag2 bag, CSV of any layout with --columns, Parquet) to
    /// demonstration CSV v1 or Parquet.
    Convert(commands::convert::Args),
    /// Recognise every episode of a LeRobot dataset (v2/v3) and write the skills back: a
    /// per-frame `skill` column in an annotated copy, or an annotations file.
    #[cfg(feature = "parquet")]
    SegmentDataset(commands::segment_dataset::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if !matches!(cli.command, Command::Serve(_) | Command::Demo(_)) {
        die_quietly_on_closed_stdout();
    }
    #[cfg(feature = "ros2")]
    let topics = cli.topics.as_deref();
    #[cfg(not(feature = "ros2"))]
    let topics = None;
    if let Err(err) = data::configure(topics, cli.columns.as_deref()) {
        eprintln!("error: {err:#}");
        return ExitCode::from(2);
    }
    let result = match cli.command {
        Command::Inspect(args) => commands::inspect::run(args),
        Command::Plot(args) => commands::plot::run(args),
        Command::Simulate(args) => commands::simulate::run(args),
        Command::Demo(args) => commands::demo::run(args),
        Command::Evaluate(args) => commands::evaluate::run(args),
        Command::Cv(args) => commands::cv::run(args),
        Command::Compare(args) => commands::compare::run(args),
        Command::Report(args) => commands::report::run(args),
        Command::Train(args) => commands::train::run(args),
        Command::Adapt(args) => commands::adapt::run(args),
        Command::InspectModel(args) => commands::inspect_model::run(args),
        Command::Segment(args) => commands::segment::run(args),
        Command::Execute(args) => commands::execute::run(args),
        Command::Serve(args) => commands::serve::run(args),
        Command::Convert(args) => commands::convert::run(args),
        #[cfg(feature = "parquet")]
        Command::SegmentDataset(args) => commands::segment_dataset::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            // Exit code 2 means the input was invalid; the message says where and why.
            ExitCode::from(2)
        }
    }
}

/// Lets a closed standard output (`skillseg segment demo.csv | head`) end the process as it
/// ends other command-line tools: by the default action of `SIGPIPE`, which Rust's runtime
/// ignores so that the next `print!` would panic on the write's error instead. The server
/// commands keep it ignored: a client that goes away must not end the server.
fn die_quietly_on_closed_stdout() {
    #[cfg(unix)]
    // SAFETY: called before any other thread exists; SIG_DFL is a valid disposition.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}
