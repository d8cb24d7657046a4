//! Hyper-parameters of the C-SVC, checked once, and training.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::model::{PairStats, SvmModel, class_pairs};
use crate::probability::{PairSigmoids, fit_pair_sigmoid};
use crate::solver::{BinaryProblem, SolverSettings, solve};
use crate::{Features, SvmError};

/// Hyper-parameters of an RBF C-SVC (the fitted result is a separate [`SvmModel`]).
///
/// Defaults follow LIBSVM / scikit-learn except `c` and `gamma`, which have no sensible
/// problem-independent value and are therefore constructor arguments.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SvmParams {
    /// Box constraint `C > 0`: the cost of a margin violation.
    pub c: f64,
    /// RBF coefficient `γ > 0` in `exp(-γ‖x−y‖²)`.
    pub gamma: f64,
    /// Stopping tolerance `ε > 0` on the maximal KKT violation (LIBSVM `-e`, default 1e-3).
    pub tolerance: f64,
    /// Kernel cache budget per binary problem in MiB (LIBSVM `-m`, default 200). Pairs are solved
    /// in parallel, so peak use is about this times the number of rayon threads.
    pub cache_mb: f64,
    /// Whether the solver shrinks the active set (LIBSVM `-h`, default true).
    pub shrinking: bool,
    /// Iteration limit per binary problem; `None` is LIBSVM's `max(10⁷, 100·l)`. Reaching it is
    /// not an error; [`SvmModel::pair_stats`] reports it.
    pub max_iterations: Option<usize>,
    /// Per-label weights multiplying `c` (LIBSVM `-wi`). Labels absent from the training data are
    /// ignored, as in LIBSVM, so the same parameters work on every cross-validation fold.
    pub class_weight: Vec<(usize, f64)>,
    /// Also fit class probabilities like LIBSVM `-b 1` / scikit-learn `probability=True`
    /// (about six times the training cost; see [`SvmModel::predict_proba_with`]).
    pub probability: bool,
    /// Seed of the cross-validation shuffle behind the probabilities.
    pub probability_seed: u64,
}

impl SvmParams {
    /// Parameters with the given `c` and `gamma` and LIBSVM's defaults otherwise.
    pub fn new(c: f64, gamma: f64) -> Self {
        Self {
            c,
            gamma,
            tolerance: 1e-3,
            cache_mb: 200.0,
            shrinking: true,
            max_iterations: None,
            class_weight: Vec::new(),
            probability: false,
            probability_seed: 0,
        }
    }

    /// Checks every field; [`Self::fit`] calls this first.
    pub fn check(&self) -> Result<(), SvmError> {
        let positive = |name: &'static str, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(SvmError::InvalidParameter {
                    name,
                    value: value.to_string(),
                    reason: "must be finite and > 0",
                })
            }
        };
        positive("c", self.c)?;
        positive("gamma", self.gamma)?;
        positive("tolerance", self.tolerance)?;
        positive("cache_mb", self.cache_mb)?;
        if self.max_iterations == Some(0) {
            return Err(SvmError::InvalidParameter {
                name: "max_iterations",
                value: "0".into(),
                reason: "must be at least 1 (None for LIBSVM's default)",
            });
        }
        for (k, &(label, weight)) in self.class_weight.iter().enumerate() {
            positive("class_weight", weight)?;
            if self.class_weight[..k]
                .iter()
                .any(|&(other, _)| other == label)
            {
                return Err(SvmError::InvalidParameter {
                    name: "class_weight",
                    value: label.to_string(),
                    reason: "label listed twice",
                });
            }
        }
        Ok(())
    }

    /// Trains a one-vs-one C-SVC on all rows of `x` with labels `y`.
    ///
    /// Fails on invalid parameters, empty data, `y.len() != x.n_samples()`, non-finite values or
    /// fewer than two distinct labels.
    pub fn fit(&self, x: &Features, y: &[usize]) -> Result<SvmModel, SvmError> {
        self.check()?;
        check_data(x, y)?;
        let all: Vec<usize> = (0..x.n_samples()).collect();
        self.fit_rows(x, y, &all)
    }

    /// Trains on the rows `rows` of checked data (cross-validation folds, without copying `x`).
    pub(crate) fn fit_rows(
        &self,
        x: &Features,
        y: &[usize],
        rows: &[usize],
    ) -> Result<SvmModel, SvmError> {
        let mut classes: Vec<usize> = rows.iter().map(|&r| y[r]).collect();
        classes.sort_unstable();
        classes.dedup();
        if classes.len() < 2 {
            return Err(SvmError::InvalidData(format!(
                "need at least two classes, found {} (label {:?})",
                classes.len(),
                classes.first()
            )));
        }
        // Samples grouped by class, in input order within a class, as LIBSVM groups them (with
        // classes sorted like scikit-learn's `classes_`).
        let mut members: Vec<Vec<usize>> = vec![Vec::new(); classes.len()];
        for &r in rows {
            let k = classes.binary_search(&y[r]).expect("label collected above");
            members[k].push(r);
        }
        let class_c: Vec<f64> = classes
            .iter()
            .map(|label| {
                let weight = self
                    .class_weight
                    .iter()
                    .find(|(l, _)| l == label)
                    .map_or(1.0, |&(_, w)| w);
                self.c * weight
            })
            .collect();

        let pairs = class_pairs(classes.len());
        let d = x.n_features();
        let cache_bytes = (self.cache_mb * f64::from(1u32 << 20)) as usize;
        let solutions: Vec<_> = pairs
            .par_iter()
            .enumerate()
            .map(|(pair, &(i, j))| {
                let l = members[i].len() + members[j].len();
                let mut xs = Vec::with_capacity(l * d);
                for &r in members[i].iter().chain(&members[j]) {
                    xs.extend_from_slice(x.row(r));
                }
                let mut ys = vec![1i8; members[i].len()];
                ys.resize(l, -1);
                let settings = SolverSettings {
                    c_positive: class_c[i],
                    c_negative: class_c[j],
                    gamma: self.gamma,
                    tolerance: self.tolerance,
                    cache_bytes,
                    shrinking: self.shrinking,
                    max_iterations: self.max_iterations,
                };
                // Each pair gets its own stream so the result does not depend on scheduling.
                let seed = self.probability_seed.wrapping_add(pair as u64);
                let sigmoid = self
                    .probability
                    .then(|| fit_pair_sigmoid(&xs, d, &ys, settings, seed));
                (
                    solve(BinaryProblem {
                        x: xs,
                        n_features: d,
                        y: ys,
                        settings,
                    }),
                    sigmoid,
                )
            })
            .collect();
        let probability = self.probability.then(|| PairSigmoids {
            a: solutions
                .iter()
                .map(|(_, s)| s.map_or(0.0, |(a, _)| a))
                .collect(),
            b: solutions
                .iter()
                .map(|(_, s)| s.map_or(0.0, |(_, b)| b))
                .collect(),
        });
        let solutions: Vec<_> = solutions
            .into_iter()
            .map(|(solution, _)| solution)
            .collect();

        // A sample is a support vector of the model if it is one in any pair; SVs are stored
        // once, grouped by class, and every pair addresses them through shared indices.
        let mut is_sv: Vec<Vec<bool>> = members.iter().map(|m| vec![false; m.len()]).collect();
        for (&(i, j), sol) in pairs.iter().zip(&solutions) {
            let (of_i, of_j) = sol.coefficients.split_at(members[i].len());
            for (flag, &a) in is_sv[i].iter_mut().zip(of_i) {
                *flag |= a != 0.0;
            }
            for (flag, &a) in is_sv[j].iter_mut().zip(of_j) {
                *flag |= a != 0.0;
            }
        }
        // Position of each grouped sample among the SVs.
        let mut sv_index: Vec<Vec<Option<usize>>> = Vec::with_capacity(classes.len());
        let mut support_vectors = Vec::new();
        let mut sv_counts = Vec::with_capacity(classes.len());
        let mut n_sv = 0;
        for (m, flags) in members.iter().zip(&is_sv) {
            let mut index = Vec::with_capacity(m.len());
            let mut count = 0;
            for (&r, &flag) in m.iter().zip(flags) {
                if flag {
                    support_vectors.extend_from_slice(x.row(r));
                    index.push(Some(n_sv));
                    n_sv += 1;
                    count += 1;
                } else {
                    index.push(None);
                }
            }
            sv_index.push(index);
            sv_counts.push(count);
        }
        // LIBSVM's layout: row `j-1` holds class i's coefficients of pair (i, j), row `i` holds
        // class j's, so each SV has one coefficient per opposing class.
        let mut coefficients = vec![0.0; (classes.len() - 1) * n_sv];
        let mut rho = Vec::with_capacity(pairs.len());
        let mut stats = Vec::with_capacity(pairs.len());
        for (&(i, j), sol) in pairs.iter().zip(&solutions) {
            let ni = members[i].len();
            for (k, slot) in sv_index[i].iter().enumerate() {
                if let Some(s) = slot {
                    coefficients[(j - 1) * n_sv + s] = sol.coefficients[k];
                }
            }
            for (k, slot) in sv_index[j].iter().enumerate() {
                if let Some(s) = slot {
                    coefficients[i * n_sv + s] = sol.coefficients[ni + k];
                }
            }
            rho.push(sol.rho);
            stats.push(PairStats {
                iterations: sol.iterations,
                objective: sol.objective,
                reached_max_iterations: sol.reached_max_iterations,
                n_support: sol.coefficients.iter().filter(|&&a| a != 0.0).count(),
            });
        }
        SvmModel::from_parts(crate::model::ModelParts {
            params: self.clone(),
            classes,
            n_features: d,
            support_vectors,
            sv_counts,
            coefficients,
            rho,
            pair_stats: stats,
            probability,
        })
    }
}

/// Shape, length and finiteness checks shared by [`SvmParams::fit`] and grid search.
pub(crate) fn check_data(x: &Features, y: &[usize]) -> Result<(), SvmError> {
    if x.n_samples() == 0 {
        return Err(SvmError::InvalidData("no samples".into()));
    }
    if y.len() != x.n_samples() {
        return Err(SvmError::InvalidData(format!(
            "{} labels for {} samples",
            y.len(),
            x.n_samples()
        )));
    }
    x.check_finite()
}
