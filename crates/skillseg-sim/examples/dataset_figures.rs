//! Generates the default dataset (6 users, all kinds, 50 Hz) and prints how long it took and
//! what the recordings contain: per skill, typical peak force, torque, duration and speed.
//!
//! `cargo run --release -p skillseg-sim --example dataset_figures [rate_hz]`

use skillseg_core::Skill;
use skillseg_sim::{SimParams, simulate};
use std::collections::BTreeMap;
use std::time::Instant;

fn median(values: &mut [f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

fn main() {
    let rate = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(50.0);
    let params = SimParams {
        rate_hz: rate,
        ..SimParams::default()
    };
    let start = Instant::now();
    let demos = match simulate(&params, &|_, _| {}) {
        Ok(demos) => demos,
        Err(err) => {
            eprintln!("{err}");
            std::process::exit(2);
        }
    };
    let elapsed = start.elapsed();
    let samples: usize = demos.iter().map(|d| d.demonstration.len()).sum();
    let seconds: f64 = demos
        .iter()
        .map(|d| d.demonstration.end_time() - d.demonstration.samples()[0].time)
        .sum();
    println!(
        "{} recordings, {samples} samples, {:.0} s of demonstration at {rate} Hz in {:.2} s",
        demos.len(),
        seconds,
        elapsed.as_secs_f64()
    );
    // Per labelled run: peak |f|, peak |τ|, duration, peak speed.
    let mut stats: BTreeMap<Skill, Vec<[f64; 4]>> = BTreeMap::new();
    for demo in &demos {
        let samples = demo.demonstration.samples();
        for run in demo.demonstration.label_runs().unwrap_or_default() {
            let s = &samples[run.range.clone()];
            let f = s.iter().map(|x| x.force.norm()).fold(0.0, f64::max);
            let t = s.iter().map(|x| x.torque.norm()).fold(0.0, f64::max);
            let duration = s.last().map_or(0.0, |l| l.time) - s[0].time;
            let v = s
                .windows(2)
                .map(|w| (w[1].position - w[0].position).norm() / (w[1].time - w[0].time))
                .fold(0.0, f64::max);
            stats
                .entry(run.label)
                .or_default()
                .push([f, t, duration, v]);
        }
    }
    println!(
        "skill          runs  peak|f| N (p10 / p50 / p90)  peak|tau| Nm p50  duration s p50  peak speed m/s p50"
    );
    for (skill, runs) in stats {
        let mut f: Vec<f64> = runs.iter().map(|r| r[0]).collect();
        f.sort_by(f64::total_cmp);
        let p = |q: f64| f[((f.len() - 1) as f64 * q) as usize];
        let (p10, p50, p90) = (p(0.1), p(0.5), p(0.9));
        let mut t: Vec<f64> = runs.iter().map(|r| r[1]).collect();
        let mut d: Vec<f64> = runs.iter().map(|r| r[2]).collect();
        let mut v: Vec<f64> = runs.iter().map(|r| r[3]).collect();
        println!(
            "{:<14} {:>4}  {p10:>6.1} / {p50:>5.1} / {p90:>5.1}          {:>6.2}          {:>6.2}          {:>6.2}",
            skill.name(),
            runs.len(),
            median(&mut t),
            median(&mut d),
            median(&mut v)
        );
    }
}
