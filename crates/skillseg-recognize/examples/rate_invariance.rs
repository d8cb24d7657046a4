//! How far recognition is invariant to the sample rate, printed as figures: every task of the
//! held-out simulated users 4-6 recorded at 500 Hz against the same recording reduced to 50 Hz
//! ([`skillseg_core::Demonstration::decimated`]), recognised with one model trained at 50 Hz.
//! Per task kind: how many recognised sequences (symbolic and combined) are equal, and how
//! much of the time the combined labels agree; then the recordings that differ.
//!
//! `cargo run --release -p skillseg-recognize --example rate_invariance [SEEDS]`

#[path = "../tests/common/mod.rs"]
mod common;

use common::{three_teachers, time_agreement, train};
use rayon::prelude::*;
use skillseg_core::Skill;
use skillseg_recognize::Recognition;
use skillseg_sim::{SimParams, TaskKind};
use std::sync::Arc;

/// What one recording gave at both rates.
struct Outcome {
    kind: TaskKind,
    name: String,
    same_symbolic: bool,
    sequences: [Vec<Skill>; 2],
    agreement: f64,
}

fn sequence(recognition: &Recognition) -> Vec<Skill> {
    let mut skills = recognition.task.sequence();
    skills.dedup();
    skills
}

fn names(skills: &[Skill]) -> String {
    skills
        .iter()
        .map(|s| s.name())
        .collect::<Vec<_>>()
        .join(" ")
}

fn main() {
    let seeds: u64 = std::env::args()
        .nth(1)
        .map_or(3, |arg| arg.parse().expect("SEEDS is a number"));
    let training = three_teachers();
    let model = Arc::new(train(&training));
    let mut outcomes: Vec<Outcome> = Vec::new();
    for seed in 0..seeds {
        let params = SimParams {
            users: 6,
            seed: 1000 + seed,
            rate_hz: 500.0,
            kinds: TaskKind::ALL.to_vec(),
            ..SimParams::default()
        };
        let specs: Vec<_> = skillseg_sim::plan(&params)
            .expect("valid parameters")
            .into_iter()
            .filter(|spec| spec.user >= 4)
            .collect();
        outcomes.par_extend(specs.par_iter().map(|spec| {
            let demo = skillseg_sim::simulate_spec(&params, spec).expect("valid user");
            let fast = demo.demonstration.samples();
            let slow = demo.demonstration.decimated(50.0).samples().to_vec();
            let a = model.recognize(&slow).expect("simulated samples are valid");
            let b = model.recognize(fast).expect("simulated samples are valid");
            let symbolic =
                |r: &Recognition| r.symbolic.iter().map(|run| run.label).collect::<Vec<_>>();
            Outcome {
                kind: spec.kind(),
                name: format!("seed {} {}", params.seed, demo.name),
                same_symbolic: symbolic(&a) == symbolic(&b),
                sequences: [sequence(&a), sequence(&b)],
                agreement: time_agreement(&slow, &a, fast, &b),
            }
        }));
    }
    println!(
        "{} recordings of held-out users 4-6 ({seeds} seeds), 500 Hz against the same at 50 Hz:",
        outcomes.len()
    );
    println!("  kind        files  symbolic equal  combined equal  agreement mean  worst");
    for kind in TaskKind::ALL {
        let of_kind: Vec<&Outcome> = outcomes.iter().filter(|o| o.kind == kind).collect();
        let count = of_kind.len();
        let symbolic = of_kind.iter().filter(|o| o.same_symbolic).count();
        let combined = of_kind
            .iter()
            .filter(|o| o.sequences[0] == o.sequences[1])
            .count();
        let mean = of_kind.iter().map(|o| o.agreement).sum::<f64>() / count.max(1) as f64;
        let worst = of_kind.iter().map(|o| o.agreement).fold(1.0, f64::min);
        println!(
            "  {:<10} {count:>6}  {symbolic:>14}  {combined:>14}  {:>13.2} %  {:>4.1} %",
            kind.name(),
            100.0 * mean,
            100.0 * worst
        );
    }
    for outcome in outcomes.iter().filter(|o| o.sequences[0] != o.sequences[1]) {
        println!(
            "differs: {} (labels agree on {:.1} % of the time)\n   50 Hz: {}\n  500 Hz: {}",
            outcome.name,
            100.0 * outcome.agreement,
            names(&outcome.sequences[0]),
            names(&outcome.sequences[1])
        );
    }
}
