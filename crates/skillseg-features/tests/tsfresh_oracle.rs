//! Our seven minimal statistics against golden values of the real tsfresh package, written by
//! `tools/oracle/tsfresh_golden.py`.

mod common;

use common::{close, derived};
use serde::Deserialize;
use skillseg_core::nalgebra::Vector3;
use skillseg_features::{
    FEATURE_COUNT, FEATURE_NAMES, SlidingWindow, WindowConfig, segment_features,
};
use std::collections::BTreeMap;

#[derive(Deserialize)]
struct Golden {
    calculators: Vec<String>,
    cases: Vec<Case>,
}

#[derive(Deserialize)]
struct Case {
    name: String,
    values: Vec<f64>,
    features: BTreeMap<String, f64>,
}

const RELATIVE: f64 = 1e-9;

fn golden() -> Golden {
    let text = include_str!("golden/tsfresh.json");
    serde_json::from_str(text).expect("golden file parses")
}

/// Checks one channel's seven outputs; returns the largest relative error among values that are
/// not rounding noise around zero.
fn check(case: &Case, calculators: &[String], ours: &[f64], what: &str) -> f64 {
    let scale = case.values.iter().fold(0.0, |a: f64, x| a.max(x.abs()));
    let mut worst: f64 = 0.0;
    for (calculator, &value) in calculators.iter().zip(ours) {
        let expected = case.features[calculator];
        // numpy leaves ~1e-17 of spread on a constant 0.1 series where we give exactly 0;
        // allow absolute noise of 1e-15 of the series' scale (squared for the variance).
        let absolute = if calculator == "variance" {
            1e-15 * scale * scale
        } else {
            1e-15 * scale
        };
        assert!(
            close(value, expected, RELATIVE, absolute),
            "{what} {}: {calculator} = {value}, tsfresh {expected}",
            case.name
        );
        if (value - expected).abs() > absolute {
            worst = worst.max((value - expected).abs() / expected.abs());
        }
    }
    worst
}

#[test]
fn seven_minimal_features_match_tsfresh_on_50_hz_series() {
    let golden = golden();
    assert_eq!(
        golden.calculators,
        [
            "standard_deviation",
            "sum_values",
            "maximum",
            "median",
            "minimum",
            "variance",
            "mean"
        ]
    );
    let mut worst: f64 = 0.0;
    for case in &golden.cases {
        // The same series on each of the four channels, at the design rate of 50 Hz.
        let samples: Vec<_> = case
            .values
            .iter()
            .enumerate()
            .map(|(k, &x)| derived(k as f64 / 50.0, Vector3::zeros(), [x; 4], [0.0; 2]))
            .collect();
        let mut batch = [0.0; FEATURE_COUNT];
        segment_features(&samples, &mut batch);

        // A window just long enough to hold the whole series, fed sample by sample.
        let length = case.values.len() as f64 / 50.0;
        let mut window = SlidingWindow::new(&WindowConfig::new(length, 50.0).unwrap());
        let mut incremental = [0.0; FEATURE_COUNT];
        for sample in &samples {
            incremental = *window.push(*sample);
        }
        assert_eq!(window.len(), samples.len());

        for channel in 0..4 {
            let range = channel * 7..channel * 7 + 7;
            assert!(FEATURE_NAMES[range.start].ends_with("__standard_deviation"));
            worst = worst.max(check(
                case,
                &golden.calculators,
                &batch[range.clone()],
                "batch",
            ));
            worst = worst.max(check(
                case,
                &golden.calculators,
                &incremental[range],
                "window",
            ));
        }
    }
    println!("max relative error against tsfresh: {worst:e}");
}
