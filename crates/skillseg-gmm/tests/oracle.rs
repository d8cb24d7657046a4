//! skillseg-gmm against scikit-learn's GaussianMixture (golden files of
//! `tools/oracle/gmm_golden.py`): EM started from the same mixture must reach sklearn's
//! parameters in the same number of iterations, and the k-means++ initialised fit must reach
//! sklearn's optimum on well-separated data.

use nalgebra::{DMatrix, DVector};
use serde::Deserialize;
use skillseg_gmm::{Gmm, GmmParams};

#[derive(Deserialize)]
struct Mixture {
    weights: Vec<f64>,
    means: Vec<Vec<f64>>,
    #[serde(default)]
    covariances: Vec<Vec<Vec<f64>>>,
    #[serde(default)]
    n_iter: usize,
    #[serde(default)]
    score: f64,
}

#[derive(Deserialize)]
struct Golden {
    tol: f64,
    max_iter: usize,
    x: Vec<Vec<f64>>,
    init: Mixture,
    from_init: Mixture,
    kmeans: Mixture,
}

fn load(name: &str) -> Golden {
    let path = format!("{}/tests/golden/{name}.json", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn matrix(rows: &[Vec<f64>]) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

fn mixture(m: &Mixture) -> Gmm {
    Gmm {
        weights: m.weights.clone(),
        means: m
            .means
            .iter()
            .map(|v| DVector::from_column_slice(v))
            .collect(),
        covariances: m.covariances.iter().map(|c| matrix(c)).collect(),
        iterations: 0,
    }
}

fn params(golden: &Golden, components: usize) -> GmmParams {
    GmmParams {
        tolerance: golden.tol,
        max_iter: golden.max_iter,
        ..GmmParams::new(components)
    }
}

fn check(name: &str) {
    let golden = load(name);
    let k = golden.init.weights.len();
    let fitted = params(&golden, k)
        .fit_from(&golden.x, mixture(&golden.init))
        .unwrap();
    let expected = mixture(&golden.from_init);
    assert_eq!(
        fitted.iterations, golden.from_init.n_iter,
        "{name}: iterations"
    );
    for c in 0..k {
        assert!(
            (fitted.weights[c] - expected.weights[c]).abs() < 1e-6,
            "{name}: weight {c}"
        );
        assert!(
            (&fitted.means[c] - &expected.means[c]).amax() < 1e-6,
            "{name}: mean {c}: {} vs {}",
            fitted.means[c],
            expected.means[c]
        );
        assert!(
            (&fitted.covariances[c] - &expected.covariances[c]).amax() < 1e-6,
            "{name}: covariance {c}"
        );
    }
    let score = fitted.score(&golden.x).unwrap();
    assert!(
        (score - golden.from_init.score).abs() < 1e-6,
        "{name}: score {score}"
    );

    // Our own k-means++ initialisation reaches sklearn's optimum.
    let own = params(&golden, k).fit(&golden.x).unwrap();
    let mut order: Vec<usize> = (0..k).collect();
    order.sort_by(|&a, &b| own.means[a][0].total_cmp(&own.means[b][0]));
    for (c, &o) in order.iter().enumerate() {
        let want = DVector::from_column_slice(&golden.kmeans.means[c]);
        let scale = want.amax().max(1.0);
        assert!(
            (&own.means[o] - &want).amax() < 1e-2 * scale,
            "{name}: k-means initialised mean {c}: {} vs {want}",
            own.means[o]
        );
    }
    let own_score = own.score(&golden.x).unwrap();
    assert!(
        (own_score - golden.kmeans.score).abs() < 1e-2 * golden.kmeans.score.abs().max(1.0),
        "{name}: k-means initialised score {own_score} vs {}",
        golden.kmeans.score
    );
}

#[test]
fn em_matches_sklearn_on_2d_blobs() {
    check("blobs_2d_k3");
}

#[test]
fn em_matches_sklearn_on_3d_blobs() {
    check("blobs_3d_k4");
}

#[test]
fn em_matches_sklearn_on_a_demonstrated_trajectory() {
    check("trajectory_4d_k5");
}
