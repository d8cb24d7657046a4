//! Grid search over `C` and `γ` with stratified k-fold cross-validation.

use std::sync::atomic::{AtomicUsize, Ordering};

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::params::check_data;
use crate::{Features, SvmError, SvmParams};

/// Which values of `C` and `γ` to try and how to cross-validate them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridSearch {
    /// Everything except `c` and `gamma`, which the grid overrides.
    pub base: SvmParams,
    /// Values of `C` (rows of the result table).
    pub c_values: Vec<f64>,
    /// Values of `γ` (columns of the result table).
    pub gamma_values: Vec<f64>,
    /// Number of cross-validation folds (≥ 2).
    pub folds: usize,
    /// Seed of the fold assignment; equal seeds give equal results.
    pub seed: u64,
}

/// Cross-validation accuracy of one `(C, γ)` pair.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GridCell {
    /// Box constraint.
    pub c: f64,
    /// RBF coefficient.
    pub gamma: f64,
    /// Fraction of samples predicted correctly when held out, over all folds.
    pub accuracy: f64,
}

/// The full table and its best cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridSearchResult {
    /// One cell per `(C, γ)`, `C`-major in the order of [`GridSearch::c_values`] and
    /// [`GridSearch::gamma_values`].
    pub cells: Vec<GridCell>,
    /// Highest accuracy; among equals the first in table order.
    pub best: GridCell,
}

impl GridSearch {
    /// The grid of LIBSVM's `grid.py` (`C = 2^-5, 2^-3, …, 2^15`, `γ = 2^3, 2^1, …, 2^-15`),
    /// 5 folds, seed 0.
    pub fn new(base: SvmParams) -> Self {
        Self {
            base,
            c_values: (-5..=15).step_by(2).map(|e| 2f64.powi(e)).collect(),
            gamma_values: (-15..=3).rev().step_by(2).map(|e| 2f64.powi(e)).collect(),
            folds: 5,
            seed: 0,
        }
    }

    /// Cross-validates every cell (cells × folds fits run in parallel with rayon) and calls
    /// `progress(done, total)` once with `done = 0` and after each fit, from whichever thread
    /// finished it.
    ///
    /// Fails like [`SvmParams::fit`] on bad data or parameters (any cell), if `folds` is not in
    /// `2..=n_samples`, or if some training fold holds a single class.
    pub fn run(
        &self,
        x: &Features,
        y: &[usize],
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<GridSearchResult, SvmError> {
        if self.c_values.is_empty() || self.gamma_values.is_empty() {
            return Err(SvmError::InvalidParameter {
                name: "c_values/gamma_values",
                value: format!("{} × {}", self.c_values.len(), self.gamma_values.len()),
                reason: "the grid must not be empty",
            });
        }
        check_data(x, y)?;
        if self.folds < 2 || self.folds > x.n_samples() {
            return Err(SvmError::InvalidParameter {
                name: "folds",
                value: self.folds.to_string(),
                reason: "must be between 2 and the number of samples",
            });
        }
        let cell_params: Vec<SvmParams> = self
            .c_values
            .iter()
            .flat_map(|&c| {
                self.gamma_values.iter().map(move |&gamma| SvmParams {
                    c,
                    gamma,
                    ..self.base.clone()
                })
            })
            .collect();
        for p in &cell_params {
            p.check()?;
        }
        let fold_of = stratified_folds(y, self.folds, self.seed);
        let splits: Vec<(Vec<usize>, Vec<usize>)> = (0..self.folds)
            .map(|f| (0..y.len()).partition(|&i| fold_of[i] != f))
            .collect();

        let total = cell_params.len() * self.folds;
        let done = AtomicUsize::new(0);
        progress(0, total);
        let correct: Vec<usize> = (0..total)
            .into_par_iter()
            .map(|task| {
                let (train, test) = &splits[task % self.folds];
                let model = cell_params[task / self.folds].fit_rows(x, y, train)?;
                let mut ws = model.workspace();
                let mut hits = 0;
                for &i in test {
                    hits += usize::from(model.predict_with(&mut ws, x.row(i))? == y[i]);
                }
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
                Ok(hits)
            })
            .collect::<Result<_, SvmError>>()?;

        let cells: Vec<GridCell> = cell_params
            .iter()
            .zip(correct.chunks_exact(self.folds))
            .map(|(p, hits)| GridCell {
                c: p.c,
                gamma: p.gamma,
                accuracy: hits.iter().sum::<usize>() as f64 / y.len() as f64,
            })
            .collect();
        let best = cells.iter().fold(cells[0], |best, &cell| {
            if cell.accuracy > best.accuracy {
                cell
            } else {
                best
            }
        });
        Ok(GridSearchResult { cells, best })
    }
}

/// Fold index per sample: each class is shuffled and dealt round-robin, continuing where the
/// previous class stopped, so folds have near-equal sizes and class proportions.
fn stratified_folds(y: &[usize], folds: usize, seed: u64) -> Vec<usize> {
    let mut labels: Vec<usize> = y.to_vec();
    labels.sort_unstable();
    labels.dedup();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut fold_of = vec![0; y.len()];
    let mut next = 0;
    for label in labels {
        let mut members: Vec<usize> = (0..y.len()).filter(|&i| y[i] == label).collect();
        members.shuffle(&mut rng);
        for i in members {
            fold_of[i] = next % folds;
            next += 1;
        }
    }
    fold_of
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folds_are_stratified_and_balanced() {
        let y: Vec<usize> = (0..100).map(|i| if i < 70 { 0 } else { 1 }).collect();
        let fold_of = stratified_folds(&y, 5, 7);
        for f in 0..5 {
            let in_fold: Vec<usize> = (0..100).filter(|&i| fold_of[i] == f).collect();
            assert_eq!(in_fold.len(), 20);
            assert_eq!(in_fold.iter().filter(|&&i| y[i] == 0).count(), 14);
        }
        assert_eq!(fold_of, stratified_folds(&y, 5, 7));
        assert_ne!(fold_of, stratified_folds(&y, 5, 8));
    }
}
