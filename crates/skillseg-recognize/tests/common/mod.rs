//! Helpers shared by the integration tests.
#![allow(dead_code)] // each test binary uses its own subset

use skillseg_core::{LabelRun, Sample};
use skillseg_recognize::{Recognition, RecognizerModel, RecognizerParams, TaskSegment, expand};
use skillseg_sim::{SimParams, TaskKind};
use std::sync::{Arc, OnceLock};

/// Every task kind of simulated teachers 1-3 (seed 42, 50 Hz): what the default model and
/// the report train on.
pub fn three_teachers() -> SimParams {
    SimParams {
        users: 3,
        seed: 42,
        rate_hz: 50.0,
        kinds: TaskKind::ALL.to_vec(),
        ..SimParams::default()
    }
}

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
                ..SimParams::default()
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

/// Share of the samples of `slow` whose combined label in `a` equals that of `b`, the
/// recognition of `fast`, at the same time.
pub fn time_agreement(slow: &[Sample], a: &Recognition, fast: &[Sample], b: &Recognition) -> f64 {
    let times = |samples: &[Sample]| samples.iter().map(|s| s.time).collect::<Vec<_>>();
    skillseg_eval::agreement_across_rates(
        &times(slow),
        &expand(&a.combined),
        &times(fast),
        &expand(&b.combined),
    )
    .unwrap_or(1.0)
}
