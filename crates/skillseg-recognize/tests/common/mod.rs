//! Helpers shared by the integration tests.
#![allow(dead_code)] // each test binary uses its own subset

use skillseg_core::{LabelRun, Sample};
use skillseg_recognize::{Recognition, RecognizerModel, RecognizerParams, TaskSegment, expand};
use skillseg_sim::{SimParams, TaskKind};
use std::sync::{Arc, OnceLock};

/// A recogniser with default parameters trained on everything `params` simulates.
pub fn train(params: &SimParams) -> RecognizerModel {
    let demos: Vec<_> = skillseg_sim::simulate(params, &|_, _| {})
        .unwrap()
        .into_iter()
        .map(|demo| demo.demonstration)
        .collect();
    RecognizerParams::default()
        .fit(&demos, &|_, _, _| {})
        .unwrap()
}

/// A model trained once per test binary on two simulated teachers (batches and stamping).
pub fn model() -> Arc<RecognizerModel> {
    static MODEL: OnceLock<Arc<RecognizerModel>> = OnceLock::new();
    MODEL
        .get_or_init(|| {
            Arc::new(train(&SimParams {
                users: 2,
                seed: 11,
                rate_hz: 50.0,
                kinds: vec![TaskKind::Batches, TaskKind::Stamping],
            }))
        })
        .clone()
}

/// The sample ranges and labels of task segments.
pub fn runs_of(segments: &[TaskSegment]) -> Vec<LabelRun> {
    segments
        .iter()
        .map(|s| LabelRun {
            label: s.label,
            range: s.start_index..s.end_index,
        })
        .collect()
}

/// The same motion at 50 Hz as a 500 Hz recording: its samples within half a 500 Hz period of
/// every 20 ms from the first. (A simulator or driver drops a sample now and then, so every
/// tenth sample would drift off the 50 Hz clock.)
pub fn at_50_hz(fast: &[Sample]) -> Vec<Sample> {
    let start = fast[0].time;
    fast.iter()
        .filter(|sample| {
            let ticks = (sample.time - start) / 0.02;
            (ticks - ticks.round()).abs() * 0.02 < 0.001
        })
        .copied()
        .collect()
}

/// Share of the samples of `slow` (a subset of `fast`) whose combined label in `a` equals the
/// label of the same sample in `b`.
pub fn time_agreement(slow: &[Sample], a: &Recognition, fast: &[Sample], b: &Recognition) -> f64 {
    let (slow_labels, fast_labels) = (expand(&a.combined), expand(&b.combined));
    let mut fast_index = 0;
    let mut agree = 0;
    for (sample, label) in slow.iter().zip(&slow_labels) {
        while fast[fast_index].time < sample.time {
            fast_index += 1;
        }
        agree += usize::from(fast_labels[fast_index] == *label);
    }
    agree as f64 / slow.len() as f64
}
