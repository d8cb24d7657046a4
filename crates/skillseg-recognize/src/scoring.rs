//! What a candidate segment scores: per-class scores from a classifier, turned into the label
//! and scalar value a [`crate::search::Search`] maximises.

use crate::pool::Candidate;
use crate::search::ScoredCandidate;
use skillseg_core::Skill;
use std::ops::Range;

/// Number of classified skills ([`Skill::CLASSIFIED`]).
pub const CLASSES: usize = Skill::CLASSIFIED.len();

/// Scores a range of samples for each classified skill, in [`Skill::CLASSIFIED`] order.
pub trait SegmentScorer {
    /// Writes one score per classified skill for the samples in `range`.
    fn class_scores(&mut self, range: Range<usize>, out: &mut [f64; CLASSES]);
}

/// How per-class scores of a candidate become the value a search maximises.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum SegmentValue {
    /// The paper's eq. 1-2: the label with the largest score, valued by that score. Scores are
    /// SVM decision values; a value does not grow with the segment's length, so a short piece
    /// can beat a whole skill.
    MaxScore,
    /// Scores are class probabilities; the value is `duration × ln p(label) + prior(label) −
    /// penalty`. Summed over a tiling it is the log-likelihood of the segmentation with every
    /// second weighted alike, plus the log-prior other evidence gives each label (see
    /// [`score_candidates`]), less a fixed cost per segment against over-segmentation.
    DurationLogProbability {
        /// Cost of each segment, in (seconds × nats).
        segment_penalty: f64,
    },
}

impl SegmentValue {
    /// The best label and its value for one candidate. `log_prior` adds per-label evidence
    /// from outside the classifier; the paper's [`SegmentValue::MaxScore`] ignores it.
    pub fn evaluate(
        &self,
        scores: &[f64; CLASSES],
        duration: f64,
        log_prior: &[f64; CLASSES],
    ) -> (Skill, f64) {
        let values: [f64; CLASSES] = match *self {
            SegmentValue::MaxScore => *scores,
            SegmentValue::DurationLogProbability { segment_penalty } => std::array::from_fn(|k| {
                duration * scores[k].max(1e-12).ln() + log_prior[k] - segment_penalty
            }),
        };
        // Ties go to the earlier class, so the choice is deterministic.
        let (best, &value) = values
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1).then(b.0.cmp(&a.0)))
            .expect("CLASSES > 0");
        (Skill::CLASSIFIED[best], value)
    }
}

/// Scores every candidate of a pool. `log_prior(range)` gives per-label evidence that does not
/// come from the classifier, such as agreement with the symbolic recogniser.
pub fn score_candidates(
    pool: &[Candidate],
    scorer: &mut dyn SegmentScorer,
    value: &SegmentValue,
    duration: &dyn Fn(Range<usize>) -> f64,
    log_prior: &dyn Fn(Range<usize>) -> [f64; CLASSES],
) -> Vec<ScoredCandidate> {
    let mut scores = [0.0; CLASSES];
    pool.iter()
        .map(|candidate| {
            scorer.class_scores(candidate.range.clone(), &mut scores);
            let (label, value) = value.evaluate(
                &scores,
                duration(candidate.range.clone()),
                &log_prior(candidate.range.clone()),
            );
            ScoredCandidate {
                range: candidate.range.clone(),
                label,
                value,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn max_score_takes_the_largest_decision_value() {
        let scores = [0.1, 5.2, 3.0, -1.0, 0.0, 2.0];
        let prior = [0.0, -100.0, 0.0, 0.0, 0.0, 0.0];
        assert_eq!(
            SegmentValue::MaxScore.evaluate(&scores, 9.0, &prior),
            (Skill::Press, 5.2),
            "the paper's scoring ignores priors"
        );
    }

    #[test]
    fn duration_log_probability_grows_with_confidence_and_charges_each_segment() {
        let value = SegmentValue::DurationLogProbability {
            segment_penalty: 0.5,
        };
        let confident = [0.9, 0.02, 0.02, 0.02, 0.02, 0.02];
        let unsure = [0.4, 0.3, 0.1, 0.1, 0.05, 0.05];
        let no_prior = [0.0; CLASSES];
        let (label, high) = value.evaluate(&confident, 2.0, &no_prior);
        assert_eq!(label, Skill::Move);
        let (_, low) = value.evaluate(&unsure, 2.0, &no_prior);
        assert!(high > low);
        assert!((high - (2.0 * 0.9f64.ln() - 0.5)).abs() < 1e-12);
        // Evidence against `move` hands an unsure segment to the runner-up.
        let against_move = [-3.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        assert_eq!(value.evaluate(&unsure, 2.0, &against_move).0, Skill::Press);
    }
}
