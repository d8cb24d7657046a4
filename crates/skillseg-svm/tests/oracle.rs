//! Oracle test: our C-SVC against scikit-learn's SVC (LIBSVM) on the fixed datasets written by
//! `tools/oracle/svm_golden.py`. Labels must be identical and decision values within 1e-3.

use serde::Deserialize;
use skillseg_svm::{Features, SvmModel, SvmParams};

#[derive(Deserialize)]
struct Golden {
    name: String,
    c: f64,
    gamma: f64,
    tolerance: f64,
    /// sklearn's `class_weight` as (label, weight) pairs.
    class_weight: Vec<(usize, f64)>,
    n_features: usize,
    x_train: Vec<f64>,
    y_train: Vec<usize>,
    x_test: Vec<f64>,
    classes: Vec<usize>,
    n_support: Vec<usize>,
    rho: Vec<f64>,
    labels: Vec<usize>,
    ovo: Vec<f64>,
    ovr: Vec<f64>,
    /// Present for the cases with probabilities: sklearn's `probA_`, `probB_`, `predict_proba`.
    prob_a: Option<Vec<f64>>,
    prob_b: Option<Vec<f64>>,
    proba: Option<Vec<f64>>,
}

const TOLERANCE: f64 = 1e-3;

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn check(file: &str) {
    let path = format!("{}/tests/golden/{file}.json", env!("CARGO_MANIFEST_DIR"));
    let golden: Golden = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let x = Features::new(golden.x_train.clone(), golden.n_features).unwrap();
    let params = SvmParams {
        tolerance: golden.tolerance,
        class_weight: golden.class_weight.clone(),
        ..SvmParams::new(golden.c, golden.gamma)
    };
    let model = params.fit(&x, &golden.y_train).unwrap();
    assert_eq!(
        model.classes(),
        golden.classes.as_slice(),
        "{}: classes",
        golden.name
    );
    assert_eq!(
        model.n_support_per_class(),
        golden.n_support.as_slice(),
        "{}: SV counts",
        golden.name
    );

    let (k, n_pairs) = (model.n_classes(), model.n_pairs());
    let test = Features::new(golden.x_test.clone(), golden.n_features).unwrap();
    let mut ws = model.workspace();
    let (mut ovo, mut ovr, mut labels) = (Vec::new(), Vec::new(), Vec::new());
    let (mut ovo_row, mut ovr_row) = (vec![0.0; n_pairs], vec![0.0; k]);
    for i in 0..test.n_samples() {
        model
            .decision_function_ovo_with(&mut ws, test.row(i), &mut ovo_row)
            .unwrap();
        model
            .decision_function_ovr_with(&mut ws, test.row(i), &mut ovr_row)
            .unwrap();
        ovo.extend_from_slice(&ovo_row);
        ovr.extend_from_slice(&ovr_row);
        labels.push(model.predict_with(&mut ws, test.row(i)).unwrap());
    }
    let agree = labels
        .iter()
        .zip(&golden.labels)
        .filter(|(a, b)| a == b)
        .count();
    let (d_ovo, d_ovr, d_rho) = (
        max_abs_diff(&ovo, &golden.ovo),
        max_abs_diff(&ovr, &golden.ovr),
        max_abs_diff(model.rho(), &golden.rho),
    );
    println!(
        "{}: labels {agree}/{} agree, max |Δovo| = {d_ovo:.2e}, max |Δovr| = {d_ovr:.2e}, max |Δrho| = {d_rho:.2e}, {} SVs",
        golden.name,
        labels.len(),
        model.n_support()
    );
    assert_eq!(labels, golden.labels, "{}: labels", golden.name);
    assert!(
        d_ovo <= TOLERANCE,
        "{}: ovo decision values differ by {d_ovo}",
        golden.name
    );
    assert!(
        d_ovr <= TOLERANCE,
        "{}: ovr scores differ by {d_ovr}",
        golden.name
    );
    assert_eq!(
        model.predict_all(&test).unwrap(),
        golden.labels,
        "{}: batch labels",
        golden.name
    );
    if let (Some(a), Some(b), Some(proba)) = (&golden.prob_a, &golden.prob_b, &golden.proba) {
        check_probability(&golden, &params, &model, &test, a, b, proba);
    }
}

fn all_proba(model: &SvmModel, test: &Features) -> Vec<f64> {
    let mut ws = model.workspace();
    let mut row = vec![0.0; model.n_classes()];
    (0..test.n_samples())
        .flat_map(|i| {
            model
                .predict_proba_with(&mut ws, test.row(i), &mut row)
                .unwrap();
            row.clone()
        })
        .collect()
}

/// With sklearn's sigmoids injected, probabilities must be sklearn's; with our own sigmoids
/// (fitted on differently shuffled folds) they only need to be close.
fn check_probability(
    golden: &Golden,
    params: &SvmParams,
    model: &SvmModel,
    test: &Features,
    a: &[f64],
    b: &[f64],
    proba: &[f64],
) {
    let mut value = serde_json::to_value(model).unwrap();
    value["probability"] = serde_json::json!({ "a": a, "b": b });
    let injected: SvmModel = serde_json::from_value(value).unwrap();
    let d_injected = max_abs_diff(&all_proba(&injected, test), proba);

    let x = Features::new(golden.x_train.clone(), golden.n_features).unwrap();
    let ours = SvmParams {
        probability: true,
        ..params.clone()
    }
    .fit(&x, &golden.y_train)
    .unwrap();
    assert_eq!(
        ours.rho(),
        model.rho(),
        "{}: probabilities must not change the SVM",
        golden.name
    );
    let ours_proba = all_proba(&ours, test);
    let d_own = max_abs_diff(&ours_proba, proba);
    let mean_own = ours_proba
        .iter()
        .zip(proba)
        .map(|(x, y)| (x - y).abs())
        .sum::<f64>()
        / proba.len() as f64;
    println!(
        "{}: probabilities with sklearn's sigmoids max |Δ| = {d_injected:.2e}; \
         with our own sigmoids max |Δ| = {d_own:.3}, mean |Δ| = {mean_own:.4}",
        golden.name
    );
    assert!(
        d_injected <= 1e-6,
        "{}: probabilities differ by {d_injected}",
        golden.name
    );
    assert!(
        mean_own <= 0.05,
        "{}: own probabilities differ by {mean_own} on average",
        golden.name
    );
}

#[test]
fn binary_blobs_match_libsvm() {
    check("binary_blobs");
}

#[test]
fn three_rings_match_libsvm() {
    check("three_rings");
}

#[test]
fn three_overlapping_classes_match_libsvm() {
    check("three_overlap_hard");
}

#[test]
fn six_classes_35_features_match_libsvm() {
    check("six_classes_35");
}

#[test]
fn six_overlapping_classes_match_libsvm() {
    check("six_overlap_hard_35");
}

#[test]
fn duplicated_conflicting_samples_match_libsvm() {
    check("duplicates_conflicting");
}

#[test]
fn class_weights_match_libsvm() {
    check("weighted_three");
}
