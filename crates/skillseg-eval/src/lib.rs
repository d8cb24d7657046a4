//! Segmentation metrics, one implementation used by every command and report.
//!
//! The paper measures two things (§3.1): how close the recognised segmentation lines lie to the
//! true ones, ignoring labels ([`line_f1`], eq. 3), and the share of correctly labelled samples
//! ([`accuracy`], eq. 4). We add a time-weighted accuracy for non-uniform sampling, a confusion
//! matrix, and measures of over-segmentation.

mod timeline;

pub use timeline::{Timeline, douglas_peucker};

use serde::{Deserialize, Serialize};
use skillseg_core::{Skill, label_runs};

/// Share of samples whose predicted label equals the true one (eq. 4). `None` for no samples.
pub fn accuracy(truth: &[Skill], predicted: &[Skill]) -> Option<f64> {
    assert_eq!(truth.len(), predicted.len(), "one prediction per sample");
    if truth.is_empty() {
        return None;
    }
    let correct = truth.iter().zip(predicted).filter(|(t, p)| t == p).count();
    Some(correct as f64 / truth.len() as f64)
}

/// Accuracy where each sample counts for the time until the next one (the last for the median
/// step), so dropped samples or a rate change do not shift the weight. `None` for no samples.
pub fn time_weighted_accuracy(times: &[f64], truth: &[Skill], predicted: &[Skill]) -> Option<f64> {
    assert_eq!(truth.len(), predicted.len(), "one prediction per sample");
    assert_eq!(truth.len(), times.len(), "one time per sample");
    if truth.is_empty() {
        return None;
    }
    let mut steps: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    let last_step = if steps.is_empty() {
        1.0
    } else {
        let mut sorted = steps.clone();
        sorted.sort_by(f64::total_cmp);
        sorted[sorted.len() / 2]
    };
    steps.push(last_step);
    let total: f64 = steps.iter().sum();
    let correct: f64 = steps
        .iter()
        .zip(truth.iter().zip(predicted))
        .filter(|(_, (t, p))| t == p)
        .map(|(w, _)| w)
        .sum();
    Some(correct / total)
}

/// The segmentation lines of a per-sample labelling: the times at which the label changes.
pub fn segmentation_lines(times: &[f64], labels: &[Skill]) -> Vec<f64> {
    label_runs(labels)
        .iter()
        .skip(1)
        .map(|run| times[run.range.start])
        .collect()
}

/// Counts of matched and unmatched segmentation lines.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct LineMatch {
    /// Predicted lines within the tolerance of a true line (each true line matched once).
    pub true_positives: usize,
    /// Predicted lines with no true line left to match.
    pub false_positives: usize,
    /// True lines with no predicted line within the tolerance.
    pub false_negatives: usize,
}

impl LineMatch {
    /// F1 = 2TP / (2TP + FN + FP), eq. 3; 1 when there are no lines at all.
    pub fn f1(&self) -> f64 {
        let denominator = 2 * self.true_positives + self.false_negatives + self.false_positives;
        if denominator == 0 {
            1.0
        } else {
            2.0 * self.true_positives as f64 / denominator as f64
        }
    }

    /// Adds the counts of another file, for totals over a data set.
    pub fn add(&mut self, other: LineMatch) {
        self.true_positives += other.true_positives;
        self.false_positives += other.false_positives;
        self.false_negatives += other.false_negatives;
    }
}

/// Matches predicted against true lines: a pair matches when the lines are at most `tolerance`
/// seconds apart; each line takes part in at most one pair, closest pairs first (ties: earlier
/// lines first). Labels play no part, as in the paper.
pub fn match_lines(truth: &[f64], predicted: &[f64], tolerance: f64) -> LineMatch {
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for (t, &true_line) in truth.iter().enumerate() {
        for (p, &predicted_line) in predicted.iter().enumerate() {
            let distance = (true_line - predicted_line).abs();
            if distance <= tolerance {
                pairs.push((distance, t, p));
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut true_used = vec![false; truth.len()];
    let mut predicted_used = vec![false; predicted.len()];
    let mut matched = 0;
    for (_, t, p) in pairs {
        if !true_used[t] && !predicted_used[p] {
            true_used[t] = true;
            predicted_used[p] = true;
            matched += 1;
        }
    }
    LineMatch {
        true_positives: matched,
        false_positives: predicted.len() - matched,
        false_negatives: truth.len() - matched,
    }
}

/// Line F1 of a predicted labelling against the truth, eq. 3.
pub fn line_f1(times: &[f64], truth: &[Skill], predicted: &[Skill], tolerance: f64) -> LineMatch {
    match_lines(
        &segmentation_lines(times, truth),
        &segmentation_lines(times, predicted),
        tolerance,
    )
}

/// The labels a confusion matrix has rows and columns for: the concrete skills, then the
/// abstract `contact` that a symbolic-only recogniser predicts.
pub const CONFUSION_LABELS: [Skill; 11] = Skill::ALL;

/// Sample counts by true label (rows) and predicted label (columns), in [`CONFUSION_LABELS`]
/// order.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ConfusionMatrix {
    /// `counts[truth][predicted]`.
    pub counts: [[u64; 11]; 11],
}

fn confusion_index(skill: Skill) -> usize {
    CONFUSION_LABELS
        .iter()
        .position(|&s| s == skill)
        .expect("every skill has a row")
}

impl ConfusionMatrix {
    /// Adds one file's samples.
    pub fn add(&mut self, truth: &[Skill], predicted: &[Skill]) {
        assert_eq!(truth.len(), predicted.len(), "one prediction per sample");
        for (&t, &p) in truth.iter().zip(predicted) {
            self.counts[confusion_index(t)][confusion_index(p)] += 1;
        }
    }

    /// Row-normalised matrix: the share of each true label's samples given each predicted
    /// label (Fig. 5). Rows without samples are all zero.
    pub fn row_normalised(&self) -> [[f64; 11]; 11] {
        let mut shares = [[0.0; 11]; 11];
        for (row, counts) in shares.iter_mut().zip(&self.counts) {
            let total: u64 = counts.iter().sum();
            if total > 0 {
                for (share, &count) in row.iter_mut().zip(counts) {
                    *share = count as f64 / total as f64;
                }
            }
        }
        shares
    }

    /// Recall of a label: correctly labelled share of its true samples. `None` without any.
    pub fn recall(&self, skill: Skill) -> Option<f64> {
        let i = confusion_index(skill);
        let total: u64 = self.counts[i].iter().sum();
        (total > 0).then(|| self.counts[i][i] as f64 / total as f64)
    }

    /// Precision of a label: share of the samples predicted as it that truly are it. `None` if
    /// it was never predicted.
    pub fn precision(&self, skill: Skill) -> Option<f64> {
        let i = confusion_index(skill);
        let total: u64 = self.counts.iter().map(|row| row[i]).sum();
        (total > 0).then(|| self.counts[i][i] as f64 / total as f64)
    }

    /// Overall accuracy of all samples added. `None` without samples.
    pub fn accuracy(&self) -> Option<f64> {
        let total: u64 = self.counts.iter().flatten().sum();
        let correct: u64 = (0..11).map(|i| self.counts[i][i]).sum();
        (total > 0).then(|| correct as f64 / total as f64)
    }
}

/// Agreement of two labellings of one motion sampled at two rates: the share of the samples at
/// `times` whose label equals that of the latest sample of the other labelling at or before
/// the same time (`other_times` increasing). `None` for no samples.
pub fn agreement_across_rates(
    times: &[f64],
    labels: &[Skill],
    other_times: &[f64],
    other_labels: &[Skill],
) -> Option<f64> {
    assert_eq!(times.len(), labels.len(), "one label per sample");
    assert_eq!(
        other_times.len(),
        other_labels.len(),
        "one label per sample"
    );
    if times.is_empty() {
        return None;
    }
    let agree = times
        .iter()
        .zip(labels)
        .filter(|&(&time, label)| {
            let at = other_times.partition_point(|&t| t <= time);
            at > 0 && other_labels[at - 1] == *label
        })
        .count();
    Some(agree as f64 / times.len() as f64)
}

/// The skill sequence of a labelling: labels with runs collapsed.
pub fn skill_sequence(labels: &[Skill]) -> Vec<Skill> {
    label_runs(labels)
        .into_iter()
        .map(|run| run.label)
        .collect()
}

/// Levenshtein distance between two skill sequences: insertions, deletions and substitutions
/// needed to turn one into the other.
pub fn edit_distance(a: &[Skill], b: &[Skill]) -> usize {
    let mut previous: Vec<usize> = (0..=b.len()).collect();
    let mut current = vec![0; b.len() + 1];
    for (i, x) in a.iter().enumerate() {
        current[0] = i + 1;
        for (j, y) in b.iter().enumerate() {
            let substitution = previous[j] + usize::from(x != y);
            current[j + 1] = substitution.min(previous[j + 1] + 1).min(current[j] + 1);
        }
        std::mem::swap(&mut previous, &mut current);
    }
    previous[b.len()]
}

/// Time of the first sample labelled with a contact skill (or the abstract `contact`): where a
/// labelling says the first contact begins. `None` if it never does.
pub fn contact_onset(times: &[f64], labels: &[Skill]) -> Option<f64> {
    labels
        .iter()
        .position(|label| label.is_contact())
        .and_then(|i| times.get(i).copied())
}

/// Share of the samples truly in contact (a contact skill in `truth`) that `predicted` gives
/// the label `skill`. `None` if no sample is in contact.
pub fn contact_share(truth: &[Skill], predicted: &[Skill], skill: Skill) -> Option<f64> {
    let (in_contact, hits) = truth
        .iter()
        .zip(predicted)
        .filter(|(t, _)| t.is_contact())
        .fold((0usize, 0usize), |(n, hits), (_, &p)| {
            (n + 1, hits + usize::from(p == skill))
        });
    (in_contact > 0).then(|| hits as f64 / in_contact as f64)
}

/// Every metric of one predicted labelling against the truth.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FileMetrics {
    /// Per-sample accuracy C.
    pub accuracy: f64,
    /// Time-weighted accuracy.
    pub time_weighted_accuracy: f64,
    /// Line matching at the tolerance used.
    pub lines: LineMatch,
    /// Number of true segments.
    pub true_segments: usize,
    /// Number of predicted segments.
    pub predicted_segments: usize,
    /// Edit distance between the true and predicted skill sequences.
    pub sequence_edit_distance: usize,
}

impl FileMetrics {
    /// Computes every metric; `tolerance` is the line-matching tolerance in seconds.
    /// `None` for an empty file.
    pub fn compute(
        times: &[f64],
        truth: &[Skill],
        predicted: &[Skill],
        tolerance: f64,
    ) -> Option<FileMetrics> {
        let true_sequence = skill_sequence(truth);
        let predicted_sequence = skill_sequence(predicted);
        Some(FileMetrics {
            accuracy: accuracy(truth, predicted)?,
            time_weighted_accuracy: time_weighted_accuracy(times, truth, predicted)?,
            lines: line_f1(times, truth, predicted, tolerance),
            true_segments: true_sequence.len(),
            predicted_segments: predicted_sequence.len(),
            sequence_edit_distance: edit_distance(&true_sequence, &predicted_sequence),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use Skill::*;

    /// Labels at 50 Hz from (label, seconds) pieces.
    fn labels(pieces: &[(Skill, f64)]) -> (Vec<f64>, Vec<Skill>) {
        let mut labels = Vec::new();
        for &(skill, seconds) in pieces {
            labels.extend(std::iter::repeat_n(
                skill,
                (seconds * 50.0).round() as usize,
            ));
        }
        let times = (0..labels.len()).map(|i| i as f64 / 50.0).collect();
        (times, labels)
    }

    #[test]
    fn a_perfect_prediction_scores_one() {
        let (times, truth) = labels(&[(Move, 1.0), (Press, 2.0), (Move, 1.0), (Pick, 0.5)]);
        let metrics = FileMetrics::compute(&times, &truth, &truth, 0.2).unwrap();
        assert_eq!(metrics.accuracy, 1.0);
        assert_eq!(metrics.time_weighted_accuracy, 1.0);
        assert_eq!(metrics.lines.f1(), 1.0);
        assert_eq!(metrics.lines.true_positives, 3);
        assert_eq!(metrics.sequence_edit_distance, 0);
    }

    #[test]
    fn a_shifted_line_counts_only_within_the_tolerance() {
        let (times, truth) = labels(&[(Move, 1.0), (Press, 2.0)]);
        // Line at 1.0 s in the truth; predicted 0.18 s late: inside ±0.2 s.
        let (_, inside) = labels(&[(Move, 1.18), (Press, 1.82)]);
        let m = line_f1(&times, &truth, &inside, 0.2);
        assert_eq!(
            (m.true_positives, m.false_positives, m.false_negatives),
            (1, 0, 0)
        );
        // Predicted 0.24 s late: outside, so one false positive and one false negative.
        let (_, outside) = labels(&[(Move, 1.24), (Press, 1.76)]);
        let m = line_f1(&times, &truth, &outside, 0.2);
        assert_eq!(
            (m.true_positives, m.false_positives, m.false_negatives),
            (0, 1, 1)
        );
        assert_eq!(m.f1(), 0.0);
    }

    #[test]
    fn a_missing_and_an_extra_line() {
        // Truth lines at 1.0, 2.0, 3.0; prediction misses 2.0 and adds 3.5.
        let (times, truth) = labels(&[(Move, 1.0), (Press, 1.0), (Slide, 1.0), (Move, 1.0)]);
        let (_, predicted) = labels(&[(Move, 1.0), (Press, 2.0), (Move, 0.5), (User, 0.5)]);
        let m = line_f1(&times, &truth, &predicted, 0.2);
        assert_eq!(
            (m.true_positives, m.false_positives, m.false_negatives),
            (2, 1, 1)
        );
        assert!((m.f1() - 4.0 / 6.0).abs() < 1e-12);
    }

    #[test]
    fn each_true_line_is_matched_once_nearest_first() {
        let matched = match_lines(&[1.0], &[0.9, 1.05], 0.2);
        assert_eq!(matched.true_positives, 1);
        assert_eq!(matched.false_positives, 1);
        // Two true lines close together share the candidates nearest first.
        let matched = match_lines(&[1.0, 1.3], &[1.1], 0.2);
        assert_eq!((matched.true_positives, matched.false_negatives), (1, 1));
    }

    #[test]
    fn a_constant_prediction() {
        let (times, truth) = labels(&[(Move, 3.0), (Press, 1.0)]);
        let predicted = vec![Move; truth.len()];
        let metrics = FileMetrics::compute(&times, &truth, &predicted, 0.2).unwrap();
        assert!((metrics.accuracy - 0.75).abs() < 1e-12);
        assert_eq!(metrics.lines.false_negatives, 1);
        assert_eq!(metrics.lines.f1(), 0.0);
        assert_eq!(metrics.predicted_segments, 1);
        assert_eq!(metrics.sequence_edit_distance, 1);
    }

    #[test]
    fn time_weighting_discounts_densely_sampled_parts() {
        // Two samples 1 s apart, then ten samples 0.1 s apart: the first sample weighs 1 s.
        let times: Vec<f64> = [0.0]
            .into_iter()
            .chain((0..10).map(|i| 1.0 + 0.1 * i as f64))
            .collect();
        let truth = vec![Move; 11];
        let mut predicted = truth.clone();
        predicted[0] = Press;
        let weighted = time_weighted_accuracy(&times, &truth, &predicted).unwrap();
        assert!((weighted - 1.0 / 2.0).abs() < 1e-9, "{weighted}");
        assert!((accuracy(&truth, &predicted).unwrap() - 10.0 / 11.0).abs() < 1e-12);
    }

    #[test]
    fn confusion_matrix_rows_sum_to_one_and_give_precision_and_recall() {
        let mut matrix = ConfusionMatrix::default();
        matrix.add(
            &[Slide, Slide, Slide, Contour],
            &[Slide, Contour, Slide, Contour],
        );
        let shares = matrix.row_normalised();
        assert!((shares[2][2] - 2.0 / 3.0).abs() < 1e-12);
        assert!((shares[2].iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert_eq!(shares[0].iter().sum::<f64>(), 0.0);
        assert!((matrix.recall(Slide).unwrap() - 2.0 / 3.0).abs() < 1e-12);
        assert!((matrix.precision(Contour).unwrap() - 0.5).abs() < 1e-12);
        assert_eq!(matrix.precision(Press), None);
        assert_eq!(matrix.accuracy(), Some(0.75));
    }

    #[test]
    fn contact_onset_and_share() {
        let (times, truth) = labels(&[(Move, 1.0), (PegInHole, 2.0), (Move, 1.0)]);
        let (_, predicted) = labels(&[(Move, 1.1), (PegInHole, 1.4), (User, 0.5), (Move, 1.0)]);
        assert!((contact_onset(&times, &truth).unwrap() - 1.0).abs() < 1e-12);
        assert!((contact_onset(&times, &predicted).unwrap() - 1.1).abs() < 1e-12);
        assert_eq!(contact_onset(&times, &vec![Move; times.len()]), None);
        // 100 contact samples: 5 predicted move, 70 peg-in-hole, 25 user.
        let share = contact_share(&truth, &predicted, PegInHole).unwrap();
        assert!((share - 0.70).abs() < 1e-12, "{share}");
        assert_eq!(contact_share(&[Move], &[PegInHole], PegInHole), None);
    }

    #[test]
    fn edit_distance_counts_insertions_deletions_and_substitutions() {
        let instructed = [Move, Pick, Move, Press, Move, Press, Move, Place, Move];
        let extra_press = [
            Move, Pick, Move, Press, Move, Press, Move, Press, Place, Move,
        ];
        assert_eq!(edit_distance(&instructed, &extra_press), 1);
        assert_eq!(edit_distance(&instructed, &[]), 9);
        assert_eq!(edit_distance(&[Press, Slide], &[Press, Contour]), 1);
    }

    #[test]
    fn agreement_across_rates_looks_up_the_other_labelling_at_the_same_time() {
        use Skill::{Move, Press};
        let slow_times = [0.0, 0.02, 0.04, 0.06];
        let slow = [Move, Move, Press, Press];
        let fast_times: Vec<f64> = (0..8).map(|k| k as f64 * 0.01).collect();
        let fast = [Move, Move, Move, Press, Press, Press, Move, Move];
        // At 0.06 s the fast labelling is back to move: three of four agree.
        let share = agreement_across_rates(&slow_times, &slow, &fast_times, &fast).unwrap();
        assert!((share - 0.75).abs() < 1e-12, "{share}");
        assert_eq!(agreement_across_rates(&[], &[], &fast_times, &fast), None);
    }
}
