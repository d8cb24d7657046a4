//! Gaussian mixture models and Gaussian mixture regression (GMR), the trajectory model of the
//! paper's reference [49]: a GMM over (time, pose) samples of one or more demonstrations of a
//! free motion, regressed on time to give the motion to execute.
//!
//! [`GmmParams::fit`] runs EM with full covariances from a k-means++ initialised k-means (as
//! scikit-learn's `GaussianMixture(init_params="kmeans")`); [`GmmParams::fit_from`] starts EM
//! from given parameters, which is how the tests check it against scikit-learn step for step
//! (`tools/oracle/gmm_golden.py`). Deterministic for a seed; no I/O.

use nalgebra::{DMatrix, DVector};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::fmt;

/// Why a mixture could not be fitted.
#[derive(Clone, Debug, PartialEq)]
pub enum GmmError {
    /// Fewer samples than components, or no dimensions.
    TooFewSamples {
        /// Samples given.
        samples: usize,
        /// Components asked for.
        components: usize,
    },
    /// A sample has a different number of values than the first, or a non-finite one.
    BadSample(usize),
    /// A covariance lost positive definiteness even with the regularisation.
    NotPositiveDefinite(usize),
    /// Parameters out of range (named).
    Params(&'static str),
}

impl fmt::Display for GmmError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GmmError::TooFewSamples {
                samples,
                components,
            } => write!(
                f,
                "{samples} samples cannot fit {components} mixture components"
            ),
            GmmError::BadSample(i) => write!(
                f,
                "sample {i}: wrong number of values or a non-finite value"
            ),
            GmmError::NotPositiveDefinite(k) => {
                write!(f, "covariance of component {k} is not positive definite")
            }
            GmmError::Params(what) => write!(f, "invalid mixture parameter: {what}"),
        }
    }
}

impl std::error::Error for GmmError {}

/// Hyper-parameters of EM (scikit-learn's defaults).
#[derive(Clone, Debug, PartialEq)]
pub struct GmmParams {
    /// Number of components.
    pub components: usize,
    /// Largest number of EM iterations.
    pub max_iter: usize,
    /// EM stops when the mean log-likelihood changes by less.
    pub tolerance: f64,
    /// Added to every covariance's diagonal, keeping it invertible.
    pub reg_covar: f64,
    /// Seed of the k-means++ draws.
    pub seed: u64,
}

impl GmmParams {
    /// `components` components with scikit-learn's defaults (100 iterations, tolerance 1e-3,
    /// regularisation 1e-6) and seed 0.
    pub fn new(components: usize) -> Self {
        GmmParams {
            components,
            max_iter: 100,
            tolerance: 1e-3,
            reg_covar: 1e-6,
            seed: 0,
        }
    }

    fn check(&self, data: &[Vec<f64>]) -> Result<usize, GmmError> {
        if self.components == 0 {
            return Err(GmmError::Params("components must be at least 1"));
        }
        if !(self.tolerance >= 0.0 && self.reg_covar >= 0.0) {
            return Err(GmmError::Params("tolerance and reg_covar must be >= 0"));
        }
        let dim = data.first().map_or(0, Vec::len);
        if data.len() < self.components || dim == 0 {
            return Err(GmmError::TooFewSamples {
                samples: data.len(),
                components: self.components,
            });
        }
        if let Some(i) = data
            .iter()
            .position(|x| x.len() != dim || x.iter().any(|v| !v.is_finite()))
        {
            return Err(GmmError::BadSample(i));
        }
        Ok(dim)
    }

    /// Fits a mixture to `data` (one row of values per sample): k-means++ seeds, k-means,
    /// then EM from the k-means clusters.
    pub fn fit(&self, data: &[Vec<f64>]) -> Result<Gmm, GmmError> {
        self.check(data)?;
        let x = rows(data);
        let labels = kmeans(&x, self.components, self.seed);
        let mut resp = DMatrix::zeros(x.len(), self.components);
        for (i, &k) in labels.iter().enumerate() {
            resp[(i, k)] = 1.0;
        }
        let init = m_step(&x, &resp, self.reg_covar)?;
        self.em(&x, init)
    }

    /// Runs EM on `data` from the mixture `init` (which fixes the number of components).
    pub fn fit_from(&self, data: &[Vec<f64>], init: Gmm) -> Result<Gmm, GmmError> {
        let params = GmmParams {
            components: init.weights.len(),
            ..self.clone()
        };
        let dim = params.check(data)?;
        if init.means.iter().any(|m| m.len() != dim) {
            return Err(GmmError::Params(
                "initial means must match the data's dimension",
            ));
        }
        params.em(&rows(data), init)
    }

    /// EM as scikit-learn runs it: E-step, M-step, stop once the E-step's mean log-likelihood
    /// moved by less than the tolerance.
    fn em(&self, x: &[DVector<f64>], mut gmm: Gmm) -> Result<Gmm, GmmError> {
        let mut previous = f64::NEG_INFINITY;
        for iteration in 1..=self.max_iter {
            let (mean_log_likelihood, resp) = gmm.e_step(x)?;
            gmm = m_step(x, &resp, self.reg_covar)?;
            gmm.iterations = iteration;
            if (mean_log_likelihood - previous).abs() < self.tolerance {
                break;
            }
            previous = mean_log_likelihood;
        }
        Ok(gmm)
    }
}

/// A fitted mixture.
#[derive(Clone, Debug, PartialEq)]
pub struct Gmm {
    /// Mixing weights, summing to 1.
    pub weights: Vec<f64>,
    /// Component means.
    pub means: Vec<DVector<f64>>,
    /// Component covariances (full).
    pub covariances: Vec<DMatrix<f64>>,
    /// EM iterations run (0 for a mixture made by hand).
    pub iterations: usize,
}

fn rows(data: &[Vec<f64>]) -> Vec<DVector<f64>> {
    data.iter().map(|r| DVector::from_column_slice(r)).collect()
}

const LN_TAU: f64 = 1.837_877_066_409_345_5; // ln(2π)

/// log N(x; mean, cov) for many x, through the Cholesky factor.
struct Gaussian {
    mean: DVector<f64>,
    chol: nalgebra::Cholesky<f64, nalgebra::Dyn>,
    log_norm: f64,
}

impl Gaussian {
    fn new(mean: &DVector<f64>, cov: &DMatrix<f64>, index: usize) -> Result<Self, GmmError> {
        let chol = cov
            .clone()
            .cholesky()
            .ok_or(GmmError::NotPositiveDefinite(index))?;
        let log_det: f64 = chol
            .l_dirty()
            .diagonal()
            .iter()
            .map(|d| d.ln())
            .sum::<f64>()
            * 2.0;
        Ok(Gaussian {
            mean: mean.clone(),
            log_norm: -0.5 * (mean.len() as f64 * LN_TAU + log_det),
            chol,
        })
    }

    fn log_pdf(&self, x: &DVector<f64>) -> f64 {
        let d = x - &self.mean;
        let z = self
            .chol
            .l_dirty()
            .solve_lower_triangular(&d)
            .unwrap_or_else(|| DVector::from_element(d.len(), f64::INFINITY));
        self.log_norm - 0.5 * z.norm_squared()
    }
}

fn log_sum_exp(values: &[f64]) -> f64 {
    let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !max.is_finite() {
        return max;
    }
    max + values.iter().map(|v| (v - max).exp()).sum::<f64>().ln()
}

impl Gmm {
    fn gaussians(&self) -> Result<Vec<Gaussian>, GmmError> {
        self.means
            .iter()
            .zip(&self.covariances)
            .enumerate()
            .map(|(k, (m, c))| Gaussian::new(m, c, k))
            .collect()
    }

    /// Mean log-likelihood and responsibilities.
    fn e_step(&self, x: &[DVector<f64>]) -> Result<(f64, DMatrix<f64>), GmmError> {
        let gaussians = self.gaussians()?;
        let k = self.weights.len();
        let mut resp = DMatrix::zeros(x.len(), k);
        let mut total = 0.0;
        let mut terms = vec![0.0; k];
        for (i, xi) in x.iter().enumerate() {
            for (j, g) in gaussians.iter().enumerate() {
                terms[j] = self.weights[j].ln() + g.log_pdf(xi);
            }
            let norm = log_sum_exp(&terms);
            total += norm;
            for j in 0..k {
                resp[(i, j)] = (terms[j] - norm).exp();
            }
        }
        Ok((total / x.len() as f64, resp))
    }

    /// Mean log-likelihood of `data` under the mixture (scikit-learn's `score`).
    pub fn score(&self, data: &[Vec<f64>]) -> Result<f64, GmmError> {
        Ok(self.e_step(&rows(data))?.0)
    }

    /// Gaussian mixture regression: the expected values of the dimensions after the first
    /// `given.len()` ones, conditioned on those being `given`.
    pub fn regress(&self, given: &[f64]) -> Result<DVector<f64>, GmmError> {
        let dim = self.means.first().map_or(0, DVector::len);
        let n = given.len();
        if n == 0 || n >= dim {
            return Err(GmmError::Params(
                "regression needs 1 to dimension-1 given values",
            ));
        }
        let xi = DVector::from_column_slice(given);
        let mut log_h = Vec::with_capacity(self.weights.len());
        let mut conditional = Vec::with_capacity(self.weights.len());
        for (k, (mean, cov)) in self.means.iter().zip(&self.covariances).enumerate() {
            let mi = mean.rows(0, n).into_owned();
            let sii = cov.view((0, 0), (n, n)).into_owned();
            let soi = cov.view((n, 0), (dim - n, n));
            let g = Gaussian::new(&mi, &sii, k)?;
            log_h.push(self.weights[k].ln() + g.log_pdf(&xi));
            let gain = g.chol.solve(&(&xi - &mi));
            conditional.push(mean.rows(n, dim - n) + soi * gain);
        }
        let norm = log_sum_exp(&log_h);
        Ok(conditional
            .iter()
            .zip(&log_h)
            .fold(DVector::zeros(dim - n), |acc, (c, l)| {
                acc + c * (l - norm).exp()
            }))
    }
}

/// scikit-learn's M-step: weights, means and regularised full covariances from
/// responsibilities (with its `10·ε` floor on component mass).
fn m_step(x: &[DVector<f64>], resp: &DMatrix<f64>, reg_covar: f64) -> Result<Gmm, GmmError> {
    let dim = x[0].len();
    let n = x.len() as f64;
    let mut gmm = Gmm {
        weights: Vec::new(),
        means: Vec::new(),
        covariances: Vec::new(),
        iterations: 0,
    };
    for k in 0..resp.ncols() {
        let nk = resp.column(k).sum() + 10.0 * f64::EPSILON;
        let mean = x
            .iter()
            .enumerate()
            .fold(DVector::zeros(dim), |acc, (i, xi)| acc + xi * resp[(i, k)])
            / nk;
        let mut cov = x
            .iter()
            .enumerate()
            .fold(DMatrix::zeros(dim, dim), |acc, (i, xi)| {
                let d = xi - &mean;
                acc + (&d * d.transpose()) * resp[(i, k)]
            })
            / nk;
        for j in 0..dim {
            cov[(j, j)] += reg_covar;
        }
        gmm.weights.push(nk / n);
        gmm.means.push(mean);
        gmm.covariances.push(cov);
    }
    Ok(gmm)
}

/// Lloyd's k-means from k-means++ seeds; the cluster of each sample.
fn kmeans(x: &[DVector<f64>], k: usize, seed: u64) -> Vec<usize> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut centres = vec![x[rng.random_range(0..x.len())].clone()];
    let mut nearest: Vec<f64> = x.iter().map(|p| (p - &centres[0]).norm_squared()).collect();
    while centres.len() < k {
        let total: f64 = nearest.iter().sum();
        let next = if total > 0.0 {
            let mut target = rng.random_range(0.0..total);
            nearest
                .iter()
                .position(|d| {
                    target -= d;
                    target < 0.0
                })
                .unwrap_or(x.len() - 1)
        } else {
            rng.random_range(0..x.len())
        };
        centres.push(x[next].clone());
        for (d, p) in nearest.iter_mut().zip(x) {
            *d = d.min((p - &centres[centres.len() - 1]).norm_squared());
        }
    }
    let mut labels = vec![0; x.len()];
    for _ in 0..300 {
        let mut changed = false;
        for (label, p) in labels.iter_mut().zip(x) {
            let best = (0..k)
                .min_by(|&a, &b| {
                    (p - &centres[a])
                        .norm_squared()
                        .total_cmp(&(p - &centres[b]).norm_squared())
                })
                .unwrap_or(0);
            changed |= best != *label;
            *label = best;
        }
        for (c, centre) in centres.iter_mut().enumerate() {
            let members: Vec<&DVector<f64>> = x
                .iter()
                .zip(&labels)
                .filter(|(_, l)| **l == c)
                .map(|(p, _)| p)
                .collect();
            // An emptied cluster keeps its centre.
            if !members.is_empty() {
                *centre = members
                    .iter()
                    .fold(DVector::zeros(x[0].len()), |acc, p| acc + *p)
                    / members.len() as f64;
            }
        }
        if !changed {
            break;
        }
    }
    labels
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A smooth 3-D curve over time, as a free motion, with a little noise.
    fn motion(n: usize) -> Vec<Vec<f64>> {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        (0..n)
            .map(|i| {
                let t = i as f64 / (n - 1) as f64 * 2.0;
                let s = t / 2.0;
                let smooth = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
                vec![
                    t,
                    0.4 + 0.2 * smooth,
                    0.1 * (std::f64::consts::PI * s).sin(),
                    0.3 - 0.1 * smooth + rng.random_range(-0.0005..0.0005),
                ]
            })
            .collect()
    }

    #[test]
    fn gmr_follows_a_smooth_motion_within_two_millimetres_rms() {
        let data = motion(200);
        let gmm = GmmParams::new(6).fit(&data).unwrap();
        let squared: f64 = data
            .iter()
            .map(|row| {
                let y = gmm.regress(&row[..1]).unwrap();
                (0..3).map(|j| (y[j] - row[j + 1]).powi(2)).sum::<f64>()
            })
            .sum();
        let rms = (squared / data.len() as f64).sqrt();
        assert!(rms < 0.002, "rms {rms}");
    }

    #[test]
    fn fitting_is_deterministic_for_a_seed_and_weights_sum_to_one() {
        let data = motion(120);
        let a = GmmParams::new(4).fit(&data).unwrap();
        let b = GmmParams::new(4).fit(&data).unwrap();
        assert_eq!(a, b);
        assert!((a.weights.iter().sum::<f64>() - 1.0).abs() < 1e-9);
        assert!(a.iterations >= 1);
    }

    #[test]
    fn bad_input_is_an_error_naming_the_sample() {
        let mut data = motion(10);
        data[4].push(1.0);
        assert_eq!(GmmParams::new(2).fit(&data), Err(GmmError::BadSample(4)));
        data[4].pop();
        data[7][2] = f64::NAN;
        assert_eq!(GmmParams::new(2).fit(&data), Err(GmmError::BadSample(7)));
        assert!(matches!(
            GmmParams::new(20).fit(&data),
            Err(GmmError::TooFewSamples { .. })
        ));
    }
}
