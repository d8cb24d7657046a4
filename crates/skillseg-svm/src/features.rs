//! Dense row-major feature matrix.

use crate::SvmError;

/// An `n × d` matrix of samples (rows) and features (columns), stored row-major in `f64`.
///
/// Construction checks the shape only; finiteness is checked by [`crate::SvmParams::fit`], which
/// reports the first offending sample and feature.
#[derive(Debug, Clone, PartialEq)]
pub struct Features {
    data: Vec<f64>,
    n_samples: usize,
    n_features: usize,
}

impl Features {
    /// Wraps row-major `data` with `n_features` columns.
    ///
    /// Fails if `n_features` is zero or `data.len()` is not a multiple of it.
    pub fn new(data: Vec<f64>, n_features: usize) -> Result<Self, SvmError> {
        if n_features == 0 {
            return Err(SvmError::InvalidData(
                "a sample needs at least one feature".into(),
            ));
        }
        if !data.len().is_multiple_of(n_features) {
            return Err(SvmError::InvalidData(format!(
                "{} values do not form rows of {n_features} features",
                data.len()
            )));
        }
        Ok(Self {
            n_samples: data.len() / n_features,
            data,
            n_features,
        })
    }

    /// Builds the matrix from rows that must all have the same length.
    pub fn from_rows<R: AsRef<[f64]>>(rows: &[R]) -> Result<Self, SvmError> {
        let n_features = rows.first().map_or(0, |r| r.as_ref().len());
        let mut data = Vec::with_capacity(rows.len() * n_features);
        for (i, row) in rows.iter().enumerate() {
            let row = row.as_ref();
            if row.len() != n_features {
                return Err(SvmError::InvalidData(format!(
                    "sample {i} has {} features, sample 0 has {n_features}",
                    row.len()
                )));
            }
            data.extend_from_slice(row);
        }
        if rows.is_empty() {
            return Err(SvmError::InvalidData("no samples".into()));
        }
        Self::new(data, n_features)
    }

    /// Number of samples (rows).
    pub fn n_samples(&self) -> usize {
        self.n_samples
    }

    /// Number of features (columns).
    pub fn n_features(&self) -> usize {
        self.n_features
    }

    /// The features of sample `i`. Panics if `i >= n_samples()`, like slice indexing.
    pub fn row(&self, i: usize) -> &[f64] {
        &self.data[i * self.n_features..(i + 1) * self.n_features]
    }

    /// All values, row-major.
    pub fn as_slice(&self) -> &[f64] {
        &self.data
    }

    /// The first non-finite value as an error, if any.
    pub(crate) fn check_finite(&self) -> Result<(), SvmError> {
        match self.data.iter().position(|v| !v.is_finite()) {
            None => Ok(()),
            Some(k) => Err(SvmError::NonFinite {
                sample: k / self.n_features,
                feature: k % self.n_features,
                value: self.data[k],
            }),
        }
    }
}
