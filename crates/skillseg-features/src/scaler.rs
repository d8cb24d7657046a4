//! Standardisation of feature vectors with statistics of the training set (paper §2.3).

use serde::{Deserialize, Serialize};
use std::fmt;

/// A feature whose training standard deviation is at most this fraction of its largest
/// magnitude is treated as constant: it carries no information, and dividing by a rounding-noise
/// spread (e.g. the window duration, 0.4 s up to an ulp) would only amplify that noise.
const CONSTANT_RELATIVE_STD: f64 = 1e-10;

/// The standardisation method, like scikit-learn's `StandardScaler`: per feature,
/// `x ↦ (x - mean) / std` with the population (ddof 0) standard deviation of the training rows.
/// A constant feature gets scale 1, so it maps to `x - mean` (0 on the training set).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StandardScaler;

/// Why a [`Scaler`] could not be fitted, applied or loaded.
#[derive(Clone, Debug, PartialEq)]
pub enum ScalerError {
    /// `fit` was given no rows.
    NoRows,
    /// A row, or a row given to `transform`, has a different width than expected.
    Width {
        /// Index of the row (0 for `transform`).
        row: usize,
        /// The width expected.
        expected: usize,
        /// The width found.
        found: usize,
    },
    /// A training value is NaN or infinite.
    NotFinite {
        /// Index of the row.
        row: usize,
        /// Index of the feature.
        feature: usize,
    },
    /// A stored scaler is inconsistent: lengths differ, or a mean or scale is not finite, or a
    /// scale is not positive.
    Corrupt(String),
}

impl fmt::Display for ScalerError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NoRows => write!(f, "cannot fit a scaler on zero rows"),
            Self::Width {
                row,
                expected,
                found,
            } => write!(f, "row {row} has {found} features, expected {expected}"),
            Self::NotFinite { row, feature } => {
                write!(f, "row {row}, feature {feature} is not a finite number")
            }
            Self::Corrupt(why) => write!(f, "invalid scaler: {why}"),
        }
    }
}

impl std::error::Error for ScalerError {}

/// A fitted standardisation: per-feature mean and scale.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ScalerFields")]
pub struct Scaler {
    mean: Vec<f64>,
    scale: Vec<f64>,
}

/// The serialised form, validated into a [`Scaler`] on load.
#[derive(Deserialize)]
struct ScalerFields {
    mean: Vec<f64>,
    scale: Vec<f64>,
}

impl TryFrom<ScalerFields> for Scaler {
    type Error = ScalerError;

    fn try_from(fields: ScalerFields) -> Result<Self, Self::Error> {
        if fields.mean.len() != fields.scale.len() {
            return Err(ScalerError::Corrupt(format!(
                "{} means but {} scales",
                fields.mean.len(),
                fields.scale.len()
            )));
        }
        if let Some(i) = fields.mean.iter().position(|m| !m.is_finite()) {
            return Err(ScalerError::Corrupt(format!("mean {i} is not finite")));
        }
        if let Some(i) = fields
            .scale
            .iter()
            .position(|s| !(s.is_finite() && *s > 0.0))
        {
            return Err(ScalerError::Corrupt(format!(
                "scale {i} is not a positive number"
            )));
        }
        Ok(Self {
            mean: fields.mean,
            scale: fields.scale,
        })
    }
}

impl StandardScaler {
    /// Fits mean and scale per feature on `rows` (all of one width, finite values).
    pub fn fit<R: AsRef<[f64]>>(&self, rows: &[R]) -> Result<Scaler, ScalerError> {
        let width = rows.first().ok_or(ScalerError::NoRows)?.as_ref().len();
        for (row, values) in rows.iter().enumerate() {
            let values = values.as_ref();
            if values.len() != width {
                return Err(ScalerError::Width {
                    row,
                    expected: width,
                    found: values.len(),
                });
            }
            if let Some(feature) = values.iter().position(|v| !v.is_finite()) {
                return Err(ScalerError::NotFinite { row, feature });
            }
        }
        let n = rows.len() as f64;
        let mut mean = vec![0.0; width];
        let mut scale = vec![1.0; width];
        for feature in 0..width {
            let column = || rows.iter().map(|r| r.as_ref()[feature]);
            let m = column().sum::<f64>() / n;
            let (squares, deviations) = column().fold((0.0, 0.0), |(sq, dev), x| {
                (sq + (x - m) * (x - m), dev + (x - m))
            });
            // Corrected two-pass variance: the second term cancels the rounding of the mean.
            let std = ((squares - deviations * deviations / n) / n)
                .max(0.0)
                .sqrt();
            let largest = column().fold(0.0, |a: f64, x| a.max(x.abs()));
            mean[feature] = m;
            if std > CONSTANT_RELATIVE_STD * largest {
                scale[feature] = std;
            }
        }
        Ok(Scaler { mean, scale })
    }
}

impl Scaler {
    /// Number of features the scaler was fitted on.
    pub fn width(&self) -> usize {
        self.mean.len()
    }

    /// Per-feature training means.
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// Per-feature divisors: the training standard deviation, or 1 for a constant feature.
    pub fn scale(&self) -> &[f64] {
        &self.scale
    }

    /// Standardises `row` in place.
    pub fn transform(&self, row: &mut [f64]) -> Result<(), ScalerError> {
        if row.len() != self.width() {
            return Err(ScalerError::Width {
                row: 0,
                expected: self.width(),
                found: row.len(),
            });
        }
        for ((x, mean), scale) in row.iter_mut().zip(&self.mean).zip(&self.scale) {
            *x = (*x - mean) / scale;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn standardises_to_zero_mean_unit_std_and_keeps_constant_features() {
        let rows: Vec<[f64; 3]> = (0..50)
            .map(|i| {
                let x = i as f64;
                // Column 2 is 0.4 up to rounding noise, like the window duration.
                [
                    x * 3.0 + 7.0,
                    (x * 0.37).sin(),
                    0.4 + (i % 2) as f64 * 5e-17,
                ]
            })
            .collect();
        let scaler = StandardScaler.fit(&rows).unwrap();
        assert_eq!(scaler.scale()[2], 1.0);
        let mut transformed: Vec<[f64; 3]> = rows.clone();
        for row in &mut transformed {
            scaler.transform(row).unwrap();
        }
        for feature in 0..2 {
            let column: Vec<f64> = transformed.iter().map(|r| r[feature]).collect();
            let mean = column.iter().sum::<f64>() / 50.0;
            let var = column.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 50.0;
            assert!(mean.abs() < 1e-12 && (var - 1.0).abs() < 1e-12);
        }
        assert!(transformed.iter().all(|r| r[2].abs() < 1e-15));
    }

    #[test]
    fn round_trips_through_json_and_rejects_corrupt_files() {
        let scaler = StandardScaler.fit(&[[1.0, 2.0], [3.0, 2.0]]).unwrap();
        let json = serde_json::to_string(&scaler).unwrap();
        assert_eq!(serde_json::from_str::<Scaler>(&json).unwrap(), scaler);
        for bad in [
            r#"{"mean":[0.0],"scale":[1.0,1.0]}"#,
            r#"{"mean":[0.0],"scale":[0.0]}"#,
            r#"{"mean":[0.0],"scale":[-2.0]}"#,
        ] {
            let error = serde_json::from_str::<Scaler>(bad).unwrap_err().to_string();
            assert!(error.contains("invalid scaler"), "{error}");
        }
    }

    #[test]
    fn rejects_bad_training_input_and_wrong_widths() {
        let empty: [[f64; 2]; 0] = [];
        assert_eq!(StandardScaler.fit(&empty), Err(ScalerError::NoRows));
        let ragged: [&[f64]; 2] = [&[1.0, 2.0], &[1.0]];
        assert!(matches!(
            StandardScaler.fit(&ragged),
            Err(ScalerError::Width { row: 1, .. })
        ));
        assert_eq!(
            StandardScaler.fit(&[[1.0], [f64::NAN]]),
            Err(ScalerError::NotFinite { row: 1, feature: 0 })
        );
        let scaler = StandardScaler.fit(&[[1.0, 2.0]]).unwrap();
        assert!(scaler.transform(&mut [0.0]).is_err());
    }
}
