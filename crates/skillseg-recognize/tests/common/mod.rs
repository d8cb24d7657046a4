//! Helpers shared by the property and fault tests.

use skillseg_recognize::{RecognizerModel, RecognizerParams};
use skillseg_sim::{SimParams, TaskKind};
use std::sync::{Arc, OnceLock};

/// A model trained once per test binary on two simulated teachers (batches and stamping).
pub fn model() -> Arc<RecognizerModel> {
    static MODEL: OnceLock<Arc<RecognizerModel>> = OnceLock::new();
    MODEL
        .get_or_init(|| {
            let params = SimParams {
                users: 2,
                seed: 11,
                rate_hz: 50.0,
                kinds: vec![TaskKind::Batches, TaskKind::Stamping],
            };
            let demos: Vec<_> = skillseg_sim::simulate(&params, &|_, _| {})
                .unwrap()
                .into_iter()
                .map(|demo| demo.demonstration)
                .collect();
            Arc::new(
                RecognizerParams::default()
                    .fit(&demos, &|_, _, _| {})
                    .unwrap(),
            )
        })
        .clone()
}
