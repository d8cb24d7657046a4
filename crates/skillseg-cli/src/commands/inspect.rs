use crate::data::DemoInput;
use anyhow::Context;
use skillseg_core::{DemoSummary, SummaryBuilder, ValueRange};
use skillseg_io::{Repair, Repairs};
use std::path::{Path, PathBuf};

/// Sampling rates the recogniser is designed for; outside them `inspect` warns.
const SUPPORTED_RATES_HZ: std::ops::RangeInclusive<f64> = 20.0..=2000.0;

/// Arguments of `skillseg inspect`.
#[derive(clap::Args)]
pub struct Args {
    /// Demonstration CSV (or .csv.gz) of any layout, Parquet file, or rosbag2 bag, to summarise.
    pub file: PathBuf,
    /// Print a column map (TOML, for `--columns`) guessed from the file's header names and
    /// values instead of the summary; check it before use.
    #[arg(long, conflicts_with_all = ["json", "repair"])]
    pub suggest_columns: bool,
    /// Print the summary as JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Repair instead of rejecting: drop a cut-off last line and lines repeating the previous
    /// one exactly, with a warning (FORMAT.md, Repairs).
    #[arg(long)]
    pub repair: bool,
}

/// Opens a demonstration (CSV or bag) for streaming, with every repair allowed if `repair`.
pub fn open_reader(path: &Path, repair: bool) -> anyhow::Result<DemoInput> {
    let repairs = if repair {
        Repairs::ALL
    } else {
        Repairs::default()
    };
    DemoInput::open(path, repairs)
}

/// Prints the repairs made while reading `path` as warnings.
pub fn warn_repairs(path: &Path, repairs: &[Repair]) {
    for repair in repairs {
        eprintln!("warning: {}:{repair}", path.display());
    }
}

/// Prints a summary of one demonstration file.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.suggest_columns {
        let suggestion = skillseg_tabular::suggest_for_file(&args.file)?;
        print!("{}", suggestion.render());
        return Ok(());
    }
    // Streamed record by record: a multi-gigabyte recording is never held in memory.
    let mut builder = SummaryBuilder::new(None);
    let mut reader = open_reader(&args.file, args.repair)?;
    for record in reader.by_ref() {
        let record = record?;
        builder.push(&record.sample, record.label);
    }
    warn_repairs(&args.file, reader.repairs());
    // The reader rejects files without samples, so a summary always exists.
    let summary = builder
        .finish()
        .with_context(|| format!("{}: no samples", args.file.display()))?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print!("{}", render(&args.file.display().to_string(), &summary));
    }
    if let Some(timing) = summary.timing
        && !SUPPORTED_RATES_HZ.contains(&(1.0 / timing.median_period))
    {
        eprintln!(
            "warning: {}: a sample period of {} ms is outside the supported 20 Hz to 2 kHz",
            args.file.display(),
            milliseconds(timing.median_period)
        );
    }
    Ok(())
}

fn milliseconds(seconds: f64) -> String {
    format!("{:.3}", seconds * 1e3)
}

fn range_row(name: &str, range: ValueRange, unit: &str) -> String {
    format!(
        "  {name:<14}{:>11.3} {:>11.3}  {unit}\n",
        range.min, range.max
    )
}

/// The text report: timing first, then signal ranges, then labels.
fn render(name: &str, summary: &DemoSummary) -> String {
    let mut out = format!("{name}\n");
    out += &format!("  samples       {}\n", summary.samples);
    out += &format!(
        "  time          {:.3} s to {:.3} s ({:.3} s)\n",
        summary.start,
        summary.start + summary.duration,
        summary.duration
    );
    if let Some(t) = summary.timing {
        out += &format!(
            "  rate          {:.2} Hz mean, median period {} ms, jitter {} ms\n",
            t.mean_rate_hz,
            milliseconds(t.median_period),
            milliseconds(t.jitter)
        );
        out += &format!(
            "  largest gap   {} ms after {:.3} s; {} step(s) over 1.5 periods\n",
            milliseconds(t.largest_gap),
            t.largest_gap_at,
            t.long_steps
        );
    }
    let states = summary.gripper_states;
    out += &format!(
        "  gripper       width {:.4} to {:.4} m; state -1 (no object) {}, 0 (moving) {}, \
         1 (holding) {}\n",
        summary.gripper_width.min,
        summary.gripper_width.max,
        states.no_object,
        states.moving,
        states.holding
    );
    out += &format!("\n  {:<14}{:>11} {:>11}\n", "signal", "min", "max");
    let wrench = &summary.wrench;
    for (axis, range) in ["x", "y", "z"].iter().zip(wrench.force) {
        out += &range_row(&format!("force_{axis}"), range, "N");
    }
    out += &range_row("|f|", wrench.force_norm, "N");
    for (axis, range) in ["x", "y", "z"].iter().zip(wrench.torque) {
        out += &range_row(&format!("torque_{axis}"), range, "Nm");
    }
    out += &range_row("|tau|", wrench.torque_norm, "Nm");
    match &summary.label_runs {
        None => out += "\n  unlabelled\n",
        Some(runs) => {
            out += &format!("\n  {} label run(s)\n", runs.len());
            out += &format!(
                "  {:<14}{:>10} {:>10} {:>9}\n",
                "label", "start s", "length s", "samples"
            );
            for run in runs {
                out += &format!(
                    "  {:<14}{:>10.3} {:>10.3} {:>9}\n",
                    run.label.name(),
                    run.start,
                    run.duration,
                    run.samples
                );
            }
            out += "\n  per skill\n";
            for (skill, samples, duration) in summary.label_totals() {
                out += &format!(
                    "  {:<14}{:>10.3} s {:>5.1} % {:>9} samples\n",
                    skill.name(),
                    duration,
                    100.0 * duration / summary.duration,
                    samples
                );
            }
        }
    }
    out
}
