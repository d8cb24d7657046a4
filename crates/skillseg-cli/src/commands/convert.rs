//! `skillseg convert`: any demonstration input (a rosbag2 bag, CSV of another layout through
//! `--columns`, Parquet) to demonstration CSV v1 or Parquet.

use crate::data;
use skillseg_core::Demonstration;
use std::path::{Path, PathBuf};

/// Arguments of `skillseg convert`.
#[derive(clap::Args)]
pub struct Args {
    /// The recording: a bag (a directory with metadata.yaml, a .mcap or a .db3 file), a CSV
    /// file of any layout (with `--columns MAP.toml`) or a Parquet file.
    pub bag: PathBuf,
    /// The file to write: CSV v1 (`.csv`; `.csv.gz` compresses it) or Parquet (`.parquet`).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Print the bag's report (topics, rates, gaps, warnings) as JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Writes a demonstration as Parquet or CSV v1, by the output's name.
fn write_output(path: &Path, demo: &Demonstration) -> anyhow::Result<()> {
    if skillseg_tabular::is_parquet(path) {
        #[cfg(feature = "parquet")]
        return Ok(skillseg_tabular::parquet::write_demonstration_parquet(
            path, demo,
        )?);
        #[cfg(not(feature = "parquet"))]
        anyhow::bail!("Parquet support is not built in (cargo feature `parquet`)");
    }
    Ok(skillseg_io::write_demonstration(path, demo)?)
}

/// Runs `skillseg convert`; the warnings of the input go to standard error as it is read.
pub fn run(args: Args) -> anyhow::Result<()> {
    #[cfg(feature = "ros2")]
    if data::is_bag(&args.bag) {
        return convert_bag(args);
    }
    if args.json {
        anyhow::bail!(
            "--json prints a bag's report; {} is not a bag",
            args.bag.display()
        );
    }
    let demo = data::read_demonstration(&args.bag)?;
    write_output(&args.output, &demo)?;
    println!(
        "{}: {} samples over {:.3} s, {}",
        args.output.display(),
        demo.len(),
        demo.end_time() - demo.samples()[0].time,
        if demo.labels().is_some() {
            "labelled"
        } else {
            "unlabelled"
        }
    );
    Ok(())
}

/// Converts a bag, printing its report.
#[cfg(feature = "ros2")]
fn convert_bag(args: Args) -> anyhow::Result<()> {
    let bag = data::read_bag(&args.bag)?;
    write_output(&args.output, &bag.demonstration)?;
    let report = &bag.report;
    if args.json {
        println!("{}", serde_json::to_string_pretty(report)?);
        return Ok(());
    }
    let demo = &bag.demonstration;
    println!(
        "{}: {} samples over {:.3} s, {}, gripper state {}",
        args.output.display(),
        demo.len(),
        demo.end_time() - demo.samples()[0].time,
        if report.labelled {
            "labelled"
        } else {
            "unlabelled"
        },
        match &report.gripper_state {
            skillseg_ros2::GripperStateSource::Topic(topic) => format!("from {topic}"),
            skillseg_ros2::GripperStateSource::DerivedFromWidth => "derived from the width".into(),
        }
    );
    println!(
        "  {:<15} {:<50} {:>9} {:>10} {:>10}",
        "role", "topic", "messages", "rate Hz", "max gap s"
    );
    for topic in &report.topics {
        let rate = topic
            .median_period_s
            .filter(|&period| period > 0.0)
            .map_or_else(|| "-".into(), |period| format!("{:.1}", 1.0 / period));
        let gap = topic
            .largest_gap_s
            .map_or_else(|| "-".into(), |gap| format!("{gap:.3}"));
        println!(
            "  {:<15} {:<50} {:>9} {:>10} {:>10}",
            topic.role, topic.topic, topic.messages, rate, gap
        );
    }
    Ok(())
}
