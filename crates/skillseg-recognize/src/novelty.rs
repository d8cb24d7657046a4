//! How far a segment's features lie from everything the model was trained on.
//!
//! Far from every support vector an RBF SVM returns the same scores whatever the input, so its
//! probabilities cannot say that a 25 s, 40 N insertion is unlike anything it saw. This
//! measure can: the mean Euclidean distance, in the classifier's standardised feature space,
//! to the `k` nearest training rows, divided by a bound calibrated on held-out training data.
//! Calibration holds out whole demonstrations: each row's distance is taken to rows of *other*
//! demonstrations only, so the bound is what a new recording of a seen setup reaches, and the
//! bound is the chosen quantile of those distances. A novelty above 1 marks a segment
//! `uncertain`.

use serde::{Deserialize, Serialize};

/// Settings of the novelty measure.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct NoveltyParams {
    /// Neighbours averaged over (`k`).
    pub neighbours: usize,
    /// Quantile of the held-out distances taken as the bound: the share of segments of new
    /// recordings of seen setups that stay certain.
    pub quantile: f64,
    /// At most this many training rows are kept as the reference (evenly thinned beyond),
    /// which bounds the model file and the cost of a query.
    pub max_reference_rows: usize,
}

impl Default for NoveltyParams {
    fn default() -> Self {
        NoveltyParams {
            neighbours: 3,
            quantile: 0.99,
            max_reference_rows: 4000,
        }
    }
}

impl NoveltyParams {
    /// Checks every setting once.
    pub fn check(&self) -> Result<(), String> {
        if self.neighbours == 0 {
            return Err("novelty.neighbours must be at least 1".into());
        }
        if !(self.quantile > 0.0 && self.quantile <= 1.0) {
            return Err(format!(
                "novelty.quantile = {} is not in (0, 1]",
                self.quantile
            ));
        }
        if self.max_reference_rows == 0 {
            return Err("novelty.max_reference_rows must be at least 1".into());
        }
        Ok(())
    }

    /// Fits the measure on standardised rows (row-major, `width` values each) and the
    /// demonstration each row came from. `None` without rows.
    pub fn fit(&self, scaled: &[f64], width: usize, groups: &[u32]) -> Option<NoveltyModel> {
        let rows = scaled.len().checked_div(width)?;
        if rows == 0 || groups.len() != rows {
            return None;
        }
        let kept: Vec<usize> = (0..self.max_reference_rows.min(rows))
            .map(|k| k * rows / self.max_reference_rows.min(rows))
            .collect();
        let reference: Vec<f32> = kept
            .iter()
            .flat_map(|&i| scaled[i * width..(i + 1) * width].iter().map(|&x| x as f32))
            .collect();
        let kept_groups: Vec<u32> = kept.iter().map(|&i| groups[i]).collect();
        let mut model = NoveltyModel {
            width,
            neighbours: self.neighbours,
            reference,
            bound: 1.0,
        };
        // Each kept row against the rows of other demonstrations; if there is only one
        // demonstration, against the other rows.
        let several_groups = kept_groups.iter().any(|&g| g != kept_groups[0]);
        let mut nearest = vec![f64::INFINITY; self.neighbours];
        let mut distances: Vec<f64> = kept
            .iter()
            .enumerate()
            .filter_map(|(position, &row)| {
                let query = &scaled[row * width..(row + 1) * width];
                let exclude = |other: usize| {
                    if several_groups {
                        kept_groups[other] == kept_groups[position]
                    } else {
                        other == position
                    }
                };
                let distance = model.mean_distance(query, &mut nearest, exclude);
                distance.is_finite().then_some(distance)
            })
            .collect();
        if distances.is_empty() {
            return None;
        }
        distances.sort_by(f64::total_cmp);
        let at = ((distances.len() - 1) as f64 * self.quantile).round() as usize;
        model.bound = distances[at].max(f64::MIN_POSITIVE);
        Some(model)
    }
}

/// A fitted novelty measure: the reference rows and the calibrated bound.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "NoveltyFields")]
pub struct NoveltyModel {
    width: usize,
    neighbours: usize,
    /// Standardised training rows, row-major; `f32` halves the file at no cost in meaning.
    reference: Vec<f32>,
    /// Distance at the calibration quantile.
    bound: f64,
}

/// The serialised form, validated on load.
#[derive(Deserialize)]
struct NoveltyFields {
    width: usize,
    neighbours: usize,
    reference: Vec<f32>,
    bound: f64,
}

impl TryFrom<NoveltyFields> for NoveltyModel {
    type Error = String;

    fn try_from(fields: NoveltyFields) -> Result<Self, Self::Error> {
        if fields.width == 0 || fields.reference.is_empty() {
            return Err("novelty: no reference rows".into());
        }
        if !fields.reference.len().is_multiple_of(fields.width) {
            return Err(format!(
                "novelty: {} reference values are not rows of {}",
                fields.reference.len(),
                fields.width
            ));
        }
        if fields.neighbours == 0 {
            return Err("novelty: neighbours must be at least 1".into());
        }
        if !(fields.bound > 0.0 && fields.bound.is_finite()) {
            return Err(format!("novelty: bound {} is not positive", fields.bound));
        }
        if fields.reference.iter().any(|x| !x.is_finite()) {
            return Err("novelty: a reference value is not finite".into());
        }
        Ok(NoveltyModel {
            width: fields.width,
            neighbours: fields.neighbours,
            reference: fields.reference,
            bound: fields.bound,
        })
    }
}

impl NoveltyModel {
    /// Number of features per row.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Number of reference rows.
    pub fn reference_rows(&self) -> usize {
        self.reference.len() / self.width
    }

    /// The calibrated distance bound.
    pub fn bound(&self) -> f64 {
        self.bound
    }

    /// The novelty of a standardised row: its mean distance to the `k` nearest reference rows
    /// over the bound; above 1 is beyond what held-out training data reached. `nearest` is
    /// scratch of at least `k` values (so queries do not allocate). NaN for a row of another
    /// width or with a non-finite value.
    pub fn novelty(&self, scaled: &[f64], nearest: &mut [f64]) -> f64 {
        if scaled.len() != self.width || nearest.len() < self.neighbours {
            return f64::NAN;
        }
        self.mean_distance(scaled, &mut nearest[..self.neighbours], |_| false) / self.bound
    }

    /// Neighbours averaged over.
    pub fn neighbours(&self) -> usize {
        self.neighbours
    }

    fn mean_distance(
        &self,
        query: &[f64],
        nearest: &mut [f64],
        exclude: impl Fn(usize) -> bool,
    ) -> f64 {
        nearest.fill(f64::INFINITY);
        for (index, row) in self.reference.chunks_exact(self.width).enumerate() {
            if exclude(index) {
                continue;
            }
            let squared: f64 = row
                .iter()
                .zip(query)
                .map(|(&r, &q)| (f64::from(r) - q).powi(2))
                .sum();
            // Insertion into the sorted k smallest (k is small).
            if squared < nearest[nearest.len() - 1] {
                let mut at = nearest.len() - 1;
                while at > 0 && nearest[at - 1] > squared {
                    nearest[at] = nearest[at - 1];
                    at -= 1;
                }
                nearest[at] = squared;
            }
        }
        let (sum, count) = nearest
            .iter()
            .filter(|d| d.is_finite())
            .fold((0.0, 0usize), |(sum, count), d| (sum + d.sqrt(), count + 1));
        if count == 0 {
            f64::INFINITY
        } else {
            sum / count as f64
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two demonstrations of points on a line; a query off the line is novel.
    #[test]
    fn rows_like_the_training_data_are_familiar_and_far_rows_novel() {
        let mut rows = Vec::new();
        let mut groups = Vec::new();
        for i in 0..200 {
            let x = i as f64 / 100.0;
            rows.extend([x, 0.1 * (i % 7) as f64]);
            groups.push((i % 2) as u32);
        }
        let model = NoveltyParams::default().fit(&rows, 2, &groups).unwrap();
        let mut scratch = [0.0; 3];
        assert!(model.novelty(&[1.005, 0.3], &mut scratch) < 1.0);
        assert!(model.novelty(&[1.0, 5.0], &mut scratch) > 10.0);
        assert!(model.novelty(&[1.0], &mut scratch).is_nan());
        let json = serde_json::to_string(&model).unwrap();
        assert_eq!(serde_json::from_str::<NoveltyModel>(&json).unwrap(), model);
    }

    #[test]
    fn the_bound_is_the_held_out_quantile() {
        // One group only: leave-one-row-out; rows 1 apart, so every held-out distance is 1
        // or more, and 99 % of them are below the bound.
        let rows: Vec<f64> = (0..100).map(f64::from).collect();
        let params = NoveltyParams {
            neighbours: 1,
            ..NoveltyParams::default()
        };
        let model = params.fit(&rows, 1, &[0; 100]).unwrap();
        assert!((model.bound() - 1.0).abs() < 1e-9, "{}", model.bound());
    }

    #[test]
    fn corrupt_files_are_refused() {
        for bad in [
            r#"{"width":2,"neighbours":3,"reference":[1.0],"bound":1.0}"#,
            r#"{"width":1,"neighbours":0,"reference":[1.0],"bound":1.0}"#,
            r#"{"width":1,"neighbours":1,"reference":[1.0],"bound":-1.0}"#,
            r#"{"width":0,"neighbours":1,"reference":[],"bound":1.0}"#,
        ] {
            assert!(serde_json::from_str::<NoveltyModel>(bad).is_err(), "{bad}");
        }
    }
}
