use crate::progress;
use skillseg_core::{Skill, label_runs};
use skillseg_eval::{FileMetrics, skill_sequence};
use skillseg_frontend::default_model;
use skillseg_recognize::{OnlineEvent, OnlineRecognizer, Recognition, TaskSegment, expand};
use skillseg_sim::{SetupFamily, SimParams, SimulatedDemo, TaskKind};
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Instant;

/// Arguments of `skillseg demo`.
#[derive(clap::Args)]
pub struct Args {
    /// Simulated teacher of the demonstrations (the default model never saw users 4-6).
    #[arg(long, default_value_t = 4)]
    pub user: u32,
    /// Sampling rate of the demonstrations, Hz.
    #[arg(long, default_value_t = 50.0)]
    pub rate: f64,
    /// Retrain the default model even if a cached one exists.
    #[arg(long)]
    pub retrain: bool,
    /// Print only the final comparison, not the task representation as it evolves.
    #[arg(long)]
    pub quiet: bool,
    /// Instead, serve the live page with a simulated stamping demonstration and print its URL
    /// (with the token that logs the browser in).
    #[arg(long)]
    pub live: bool,
    /// Address the live page listens on (port 0 picks a free port).
    #[arg(long, default_value = skillseg_server::DEFAULT_ADDR, requires = "live")]
    pub addr: SocketAddr,
}

fn sequence_text(skills: &[Skill]) -> String {
    skills
        .iter()
        .map(|s| s.name())
        .collect::<Vec<_>>()
        .join(" ")
}

fn segments_text(segments: &[TaskSegment]) -> String {
    segments
        .iter()
        .map(|s| format!("{} {:.1}-{:.1}", s.label, s.start, s.end))
        .collect::<Vec<_>>()
        .join(" | ")
}

/// Streams a demonstration through the online recogniser, printing how the task
/// representation evolves; returns the final per-sample labels.
fn run_online(
    model: &Arc<skillseg_recognize::RecognizerModel>,
    demo: &SimulatedDemo,
    quiet: bool,
) -> Vec<Skill> {
    let mut recognizer = OnlineRecognizer::new(Arc::clone(model));
    let report = |events: &[OnlineEvent], recognizer: &OnlineRecognizer, now: f64| {
        if quiet {
            return;
        }
        for event in events {
            match event {
                OnlineEvent::Predicting {
                    start_time, label, ..
                } => {
                    println!(
                        "  {now:7.2} s  predicting   contact from {start_time:.2} s looks like {label}"
                    );
                }
                OnlineEvent::Preliminary {
                    label,
                    start_time,
                    end_time,
                    ..
                } => {
                    println!("  {now:7.2} s  preliminary  {label} {start_time:.2}-{end_time:.2} s");
                }
                OnlineEvent::Finalized { first, count } => {
                    println!(
                        "  {now:7.2} s  final        {}",
                        segments_text(&recognizer.finalized()[*first..first + count])
                    );
                }
                OnlineEvent::GripperMoving { .. } => {}
                OnlineEvent::Dropout { gap_s, .. } => {
                    println!("  {now:7.2} s  dropout      no samples for {gap_s:.2} s");
                }
                OnlineEvent::Rejected {
                    input_index,
                    reason,
                } => {
                    println!("  {now:7.2} s  rejected     sample {input_index}: {reason}");
                }
            }
        }
    };
    let mut now = 0.0;
    for sample in demo.demonstration.samples() {
        now = sample.time;
        let events = recognizer.push(sample).to_vec();
        report(&events, &recognizer, now);
    }
    let events = recognizer.finish().to_vec();
    report(&events, &recognizer, now);
    let runs: Vec<_> = recognizer
        .finalized()
        .iter()
        .map(|s| skillseg_core::LabelRun {
            label: s.label,
            range: s.start_index..s.end_index,
        })
        .collect();
    expand(&runs)
}

/// Runs `skillseg demo`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.live {
        return crate::commands::serve::live_demo(args.user, args.rate, args.addr);
    }
    let started = Instant::now();
    let model = Arc::new(progress::with_bars(|bars| {
        default_model::default_model(!args.retrain, bars)
    })?);
    let params = SimParams {
        users: args.user.max(6),
        rate_hz: args.rate,
        kinds: vec![TaskKind::Stamping, TaskKind::Assembly],
        // The quick start shows the bench setup at the rate asked for.
        families: vec![SetupFamily::Bench],
        rate_range: None,
        ..default_model::training_simulation()
    };
    params.check()?;
    let demos = [
        skillseg_sim::simulate_stamping(&params, args.user, None)?,
        skillseg_sim::simulate_assembly(&params, args.user, None)?,
    ];
    let mut summary = Vec::new();
    for demo in &demos {
        let truth = demo.demonstration.labels().unwrap_or_default();
        println!(
            "\n{} (simulated user {}, strategy {}), {:.1} s at {} Hz — online recognition:",
            demo.name,
            demo.user,
            demo.strategy.as_deref().unwrap_or("-"),
            demo.demonstration.end_time() - demo.demonstration.samples()[0].time,
            args.rate
        );
        let online = run_online(&model, demo, args.quiet);
        let offline: Recognition = model.recognize(demo.demonstration.samples())?;
        // Offline recognition is built on the online recogniser; this checks it end to end.
        let agrees = label_runs(&online) == offline.combined;
        let times = demo.demonstration.times();
        let metrics = FileMetrics::compute(&times, truth, &online, 0.2)
            .ok_or_else(|| anyhow::anyhow!("{}: empty demonstration", demo.name))?;
        summary.push((
            demo.name.clone(),
            skill_sequence(truth),
            skill_sequence(&online),
            metrics,
            agrees,
        ));
    }
    println!();
    for (name, truth, recognised, metrics, agrees) in &summary {
        let verdict = if truth == recognised {
            "sequence recognised exactly"
        } else {
            "sequence differs"
        };
        println!(
            "{name}: {verdict}; C = {:.3}, line F1 = {:.3}{}",
            metrics.accuracy,
            metrics.lines.f1(),
            if *agrees {
                ""
            } else {
                " (online and offline results differ!)"
            }
        );
        println!("  truth      {}", sequence_text(truth));
        println!("  recognised {}", sequence_text(recognised));
    }
    println!("\ndone in {:.1} s", started.elapsed().as_secs_f64());
    Ok(())
}
