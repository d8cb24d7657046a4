//! Speed of recognition, printed as figures (not a timed test):
//! online `push` latency at 50 Hz and 1 kHz (the window SVM runs on the 50 Hz feature grid),
//! and offline combined recognition as a multiple of real time.
//!
//! `cargo run --release -p skillseg-recognize --example bench_recognizer`

#[path = "../tests/common/mod.rs"]
mod common;

use common::{three_teachers, train};
use skillseg_recognize::{OnlineRecognizer, expand};
use skillseg_sim::{SimParams, TaskKind};
use std::sync::Arc;
use std::time::Instant;

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

fn main() {
    let started = Instant::now();
    let training = three_teachers();
    let model = Arc::new(train(&training));
    println!(
        "model: trained on {} simulated users' demonstrations in {:.1} s; window SVM {} SVs, segment SVM {} SVs",
        training.users,
        started.elapsed().as_secs_f64(),
        model.window.support_vectors(),
        model.segment.support_vectors()
    );

    for rate_hz in [50.0, 1000.0] {
        let params = SimParams {
            users: 6,
            rate_hz,
            kinds: vec![TaskKind::Assembly],
            ..training.clone()
        };
        let demo = skillseg_sim::simulate_assembly(&params, 5, None).expect("valid user");
        let samples = demo.demonstration.samples();
        let duration = samples.last().unwrap().time - samples[0].time;

        let mut online = OnlineRecognizer::new(Arc::clone(&model));
        let mut latencies = Vec::with_capacity(samples.len());
        for sample in samples {
            let start = Instant::now();
            online.push(sample);
            latencies.push(start.elapsed().as_secs_f64() * 1e6);
        }
        let finish = Instant::now();
        online.finish();
        let finish_ms = finish.elapsed().as_secs_f64() * 1e3;
        latencies.sort_by(f64::total_cmp);

        let offline_start = Instant::now();
        let recognition = model.recognize(samples).expect("valid samples");
        let offline_s = offline_start.elapsed().as_secs_f64();
        let truth = demo.demonstration.labels().unwrap();
        let predicted = expand(&recognition.combined);
        let accuracy =
            predicted.iter().zip(truth).filter(|(p, t)| p == t).count() as f64 / truth.len() as f64;

        println!(
            "{rate_hz:>6} Hz, {:.1} s assembly ({} samples): push p50 {:.1} µs, p99 {:.1} µs, max {:.0} µs \
             (budget at this rate {:.0} µs); finish {finish_ms:.1} ms; offline {:.0}× real time; C = {accuracy:.3}",
            duration,
            samples.len(),
            percentile(&latencies, 0.5),
            percentile(&latencies, 0.99),
            latencies.last().unwrap(),
            1e6 / rate_hz / 10.0,
            duration / offline_s,
        );
    }
}
