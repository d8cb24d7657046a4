//! How far recognition is invariant to the sample rate, printed as figures: held-out simulated
//! stamping demonstrations at 500 Hz against the same motion at 50 Hz (the samples on every
//! 20 ms), recognised with one model trained at 50 Hz.
//!
//! `cargo run --release -p skillseg-recognize --example rate_invariance [CASES]`

#[path = "../tests/common/mod.rs"]
mod common;

use common::{time_agreement, train};
use skillseg_recognize::Recognition;
use skillseg_sim::{SimParams, StampingStrategy, TaskKind};
use std::sync::Arc;

fn main() {
    let cases: u64 = std::env::args()
        .nth(1)
        .map_or(100, |arg| arg.parse().expect("CASES is a number"));
    let training = SimParams {
        users: 3,
        seed: 42,
        rate_hz: 50.0,
        kinds: TaskKind::ALL.to_vec(),
    };
    let model = Arc::new(train(&training));
    let (mut same_symbolic, mut same_combined) = (0, 0);
    let mut agreements = Vec::new();
    for case in 0..cases {
        let (seed, user) = (1000 + case, 4 + (case % 3) as u32);
        let strategy = StampingStrategy::ALL[case as usize % StampingStrategy::ALL.len()];
        let params = SimParams {
            users: 6,
            seed,
            rate_hz: 500.0,
            kinds: vec![TaskKind::Stamping],
        };
        let recording = skillseg_sim::simulate_stamping(&params, user, Some(strategy))
            .expect("valid user")
            .demonstration;
        let fast = recording.samples();
        let slow = recording.decimated(50.0).samples().to_vec();
        let a = model.recognize(&slow).expect("simulated samples are valid");
        let b = model.recognize(fast).expect("simulated samples are valid");
        let symbolic = |r: &Recognition| r.symbolic.iter().map(|run| run.label).collect::<Vec<_>>();
        let sequence = |r: &Recognition| {
            let mut skills = r.task.sequence();
            skills.dedup();
            skills
        };
        same_symbolic += usize::from(symbolic(&a) == symbolic(&b));
        let same = sequence(&a) == sequence(&b);
        same_combined += usize::from(same);
        let agreement = time_agreement(&slow, &a, fast, &b);
        if !same {
            println!(
                "differs: seed {seed}, user {user}, {strategy:?}; labels agree on {:.1} % of the time",
                100.0 * agreement
            );
        }
        agreements.push(agreement);
    }
    let mean = agreements.iter().sum::<f64>() / agreements.len() as f64;
    let worst = agreements.iter().copied().fold(1.0, f64::min);
    println!("{cases} stamping demonstrations of held-out users 4-6, 500 Hz against 50 Hz:");
    println!("  symbolic sequence equal   {same_symbolic} / {cases}");
    println!("  combined sequence equal   {same_combined} / {cases}");
    println!(
        "  combined labels agree     {:.2} % of the time on average, {:.1} % at worst",
        100.0 * mean,
        100.0 * worst
    );
}
