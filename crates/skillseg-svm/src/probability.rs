//! Class probabilities as LIBSVM's `-b 1` (scikit-learn's `probability=True`): per pair, a Platt
//! sigmoid fitted to decision values from an internal 5-fold cross-validation (Lin, Lin & Weng
//! 2007), combined by pairwise coupling (Wu, Lin & Weng 2004, method 2).
//!
//! The folds come from our own seeded shuffle, so the fitted sigmoids (and probabilities) differ
//! slightly from scikit-learn's, which shuffles with its own generator; given the same sigmoids
//! the probabilities are LIBSVM's.

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::solver::{BinaryProblem, SolverSettings, solve};

/// Folds of the internal cross-validation, as in LIBSVM.
const FOLDS: usize = 5;
/// Pairwise probabilities are clamped to `[MIN_PROB, 1 − MIN_PROB]`, as in LIBSVM.
const MIN_PROB: f64 = 1e-7;

/// Sigmoid `P(first class | f) = 1 / (1 + exp(a·f + b))` of each pair's decision value `f`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct PairSigmoids {
    /// LIBSVM's `probA`, scikit-learn's `probA_`.
    pub a: Vec<f64>,
    /// LIBSVM's `probB`, scikit-learn's `probB_`.
    pub b: Vec<f64>,
}

/// Fits the sigmoid of one binary problem (`x` row-major with `d` features, `y` ±1) on decision
/// values of held-out folds (LIBSVM's `svm_binary_svc_probability`).
pub(crate) fn fit_pair_sigmoid(
    x: &[f64],
    d: usize,
    y: &[i8],
    settings: SolverSettings,
    seed: u64,
) -> (f64, f64) {
    let l = y.len();
    let row = |r: usize| &x[r * d..(r + 1) * d];
    let mut perm: Vec<usize> = (0..l).collect();
    perm.shuffle(&mut ChaCha8Rng::seed_from_u64(seed));
    let mut decision = vec![0.0; l];
    for fold in 0..FOLDS {
        let (begin, end) = (fold * l / FOLDS, (fold + 1) * l / FOLDS);
        let train: Vec<usize> = perm[..begin].iter().chain(&perm[end..]).copied().collect();
        let held_out = &perm[begin..end];
        let n_positive = train.iter().filter(|&&r| y[r] > 0).count();
        let n_negative = train.len() - n_positive;
        if n_positive == 0 || n_negative == 0 {
            // One class only: LIBSVM assigns the decision value of that class.
            let value = if n_positive > 0 {
                1.0
            } else if n_negative > 0 {
                -1.0
            } else {
                0.0
            };
            held_out.iter().for_each(|&r| decision[r] = value);
            continue;
        }
        let mut xs = Vec::with_capacity(train.len() * d);
        train.iter().for_each(|&r| xs.extend_from_slice(row(r)));
        let ys = train.iter().map(|&r| y[r]).collect();
        let solution = solve(BinaryProblem {
            x: xs,
            n_features: d,
            y: ys,
            settings,
        });
        for &r in held_out {
            let sum: f64 = train
                .iter()
                .zip(&solution.coefficients)
                .filter(|&(_, &c)| c != 0.0)
                .map(|(&t, &c)| {
                    let d2: f64 = row(r)
                        .iter()
                        .zip(row(t))
                        .map(|(a, b)| (a - b) * (a - b))
                        .sum();
                    c * (-settings.gamma * d2).exp()
                })
                .sum();
            decision[r] = sum - solution.rho;
        }
    }
    sigmoid_train(&decision, y)
}

/// Maximum-likelihood sigmoid by Newton's method with backtracking (LIBSVM's `sigmoid_train`,
/// Lin, Lin & Weng 2007), with Platt's regularised targets.
fn sigmoid_train(decision: &[f64], y: &[i8]) -> (f64, f64) {
    const MAX_ITERATIONS: usize = 100;
    const MIN_STEP: f64 = 1e-10;
    const SIGMA: f64 = 1e-12; // Hessian regularisation
    const EPS: f64 = 1e-5;
    let prior1 = y.iter().filter(|&&v| v > 0).count() as f64;
    let prior0 = y.len() as f64 - prior1;
    let (hi_target, lo_target) = ((prior1 + 1.0) / (prior1 + 2.0), 1.0 / (prior0 + 2.0));
    let target: Vec<f64> = y
        .iter()
        .map(|&v| if v > 0 { hi_target } else { lo_target })
        .collect();
    let objective = |a: f64, b: f64| -> f64 {
        decision
            .iter()
            .zip(&target)
            .map(|(&f, &t)| {
                let fab = f * a + b;
                if fab >= 0.0 {
                    t * fab + (-fab).exp().ln_1p()
                } else {
                    (t - 1.0) * fab + fab.exp().ln_1p()
                }
            })
            .sum()
    };
    let (mut a, mut b) = (0.0, ((prior0 + 1.0) / (prior1 + 1.0)).ln());
    let mut fval = objective(a, b);
    for _ in 0..MAX_ITERATIONS {
        let (mut h11, mut h22, mut h21, mut g1, mut g2) = (SIGMA, SIGMA, 0.0, 0.0, 0.0);
        for (&f, &t) in decision.iter().zip(&target) {
            let fab = f * a + b;
            let (p, q) = if fab >= 0.0 {
                let e = (-fab).exp();
                (e / (1.0 + e), 1.0 / (1.0 + e))
            } else {
                let e = fab.exp();
                (1.0 / (1.0 + e), e / (1.0 + e))
            };
            let d2 = p * q;
            h11 += f * f * d2;
            h22 += d2;
            h21 += f * d2;
            let d1 = t - p;
            g1 += f * d1;
            g2 += d1;
        }
        if g1.abs() < EPS && g2.abs() < EPS {
            break;
        }
        let det = h11 * h22 - h21 * h21;
        let (da, db) = (-(h22 * g1 - h21 * g2) / det, -(-h21 * g1 + h11 * g2) / det);
        let gd = g1 * da + g2 * db;
        let mut step = 1.0;
        while step >= MIN_STEP {
            let (new_a, new_b) = (a + step * da, b + step * db);
            let new_f = objective(new_a, new_b);
            if new_f < fval + 1e-4 * step * gd {
                (a, b, fval) = (new_a, new_b, new_f);
                break;
            }
            step /= 2.0;
        }
        if step < MIN_STEP {
            break; // line search failed; LIBSVM keeps the last point too
        }
    }
    (a, b)
}

/// Probability of the first class of a pair from its decision value, clamped like LIBSVM.
pub(crate) fn pair_probability(decision: f64, a: f64, b: f64) -> f64 {
    let fab = decision * a + b;
    // Written so that neither branch cancels catastrophically.
    let p = if fab >= 0.0 {
        (-fab).exp() / (1.0 + (-fab).exp())
    } else {
        1.0 / (1.0 + fab.exp())
    };
    p.clamp(MIN_PROB, 1.0 - MIN_PROB)
}

/// Class probabilities `p` (length `k`) from pairwise probabilities `r[i·k + j]` ≈ P(i | i or j),
/// by LIBSVM's `multiclass_probability`; `q` (k·k) and `qp` (k) are scratch.
pub(crate) fn couple(k: usize, r: &[f64], q: &mut [f64], qp: &mut [f64], p: &mut [f64]) {
    let max_iterations = 100.max(k);
    let eps = 0.005 / k as f64;
    for t in 0..k {
        p[t] = 1.0 / k as f64;
        q[t * k + t] = 0.0;
        for j in 0..t {
            q[t * k + t] += r[j * k + t] * r[j * k + t];
            q[t * k + j] = q[j * k + t];
        }
        for j in t + 1..k {
            q[t * k + t] += r[j * k + t] * r[j * k + t];
            q[t * k + j] = -r[j * k + t] * r[t * k + j];
        }
    }
    for _ in 0..max_iterations {
        // Recomputed every iteration for numerical accuracy, as LIBSVM does.
        let mut pqp = 0.0;
        for t in 0..k {
            qp[t] = (0..k).map(|j| q[t * k + j] * p[j]).sum();
            pqp += p[t] * qp[t];
        }
        if qp.iter().all(|&v| (v - pqp).abs() < eps) {
            break;
        }
        for t in 0..k {
            let diff = (-qp[t] + pqp) / q[t * k + t];
            p[t] += diff;
            pqp = (pqp + diff * (diff * q[t * k + t] + 2.0 * qp[t])) / (1.0 + diff) / (1.0 + diff);
            for j in 0..k {
                qp[j] = (qp[j] + diff * q[t * k + j]) / (1.0 + diff);
                p[j] /= 1.0 + diff;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coupling_recovers_consistent_pairwise_probabilities() {
        // r_ij = p_i / (p_i + p_j) for p = (0.5, 0.3, 0.2) is exactly consistent.
        let truth = [0.5, 0.3, 0.2];
        let k = 3;
        let mut r = vec![0.0; k * k];
        for i in 0..k {
            for j in 0..k {
                if i != j {
                    r[i * k + j] = truth[i] / (truth[i] + truth[j]);
                }
            }
        }
        let (mut q, mut qp, mut p) = (vec![0.0; k * k], vec![0.0; k], vec![0.0; k]);
        couple(k, &r, &mut q, &mut qp, &mut p);
        for (ours, want) in p.iter().zip(truth) {
            assert!((ours - want).abs() < 1e-3, "{p:?}");
        }
        assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn sigmoid_fits_separated_scores() {
        let decision: Vec<f64> = (0..40)
            .map(|i| {
                if i < 20 {
                    1.0 + i as f64 * 0.1
                } else {
                    -1.0 - i as f64 * 0.05
                }
            })
            .collect();
        let y: Vec<i8> = (0..40).map(|i| if i < 20 { 1 } else { -1 }).collect();
        let (a, b) = sigmoid_train(&decision, &y);
        assert!(
            a < 0.0,
            "positive decision values must mean high probability, a = {a}"
        );
        assert!(pair_probability(2.0, a, b) > 0.9);
        assert!(pair_probability(-2.0, a, b) < 0.1);
    }
}
