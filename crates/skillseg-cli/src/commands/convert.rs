//! `skillseg convert`: a rosbag2 bag to demonstration CSV v1 (crate `skillseg-ros2`).

use crate::data;
use std::path::PathBuf;

/// Arguments of `skillseg convert`.
#[derive(clap::Args)]
pub struct Args {
    /// The bag: a directory with metadata.yaml, a .mcap or a .db3 file.
    pub bag: PathBuf,
    /// The CSV v1 file to write (`.csv.gz` compresses it).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Print the bag's report (topics, rates, gaps, warnings) as JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs `skillseg convert`; the warnings of the bag go to standard error as it is read.
pub fn run(args: Args) -> anyhow::Result<()> {
    let bag = data::read_bag(&args.bag)?;
    skillseg_io::write_demonstration(&args.output, &bag.demonstration)?;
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
