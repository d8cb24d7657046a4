//! Evaluation of the three recognisers on labelled demonstrations, and totals over many files.

use crate::ReportError;
use skillseg_core::{Demonstration, LabelRun, Skill};
use skillseg_eval::{
    ConfusionMatrix, FileMetrics, LineMatch, Timeline, match_lines, skill_sequence,
};
use skillseg_recognize::{Recognition, RecognizerModel, expand};
use std::sync::Arc;

/// The recognisers the paper compares (Fig. 7), by their stage in the pipeline (Fig. 3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Recogniser {
    /// Stage 1a: pre- and post-conditions only; contact stays the abstract `contact`.
    Symbolic,
    /// Stage 1b: the sliding-window SVM, with the symbolic gripper skills written over it.
    Window,
    /// Stage 4: the combination through the segments pool.
    Combined,
}

impl Recogniser {
    /// All three, in the paper's order.
    pub const ALL: [Recogniser; 3] = [
        Recogniser::Symbolic,
        Recogniser::Window,
        Recogniser::Combined,
    ];

    /// Name as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Recogniser::Symbolic => "symbolic",
            Recogniser::Window => "window",
            Recogniser::Combined => "combined",
        }
    }

    /// The paper's stage number.
    pub fn stage(self) -> &'static str {
        match self {
            Recogniser::Symbolic => "1a",
            Recogniser::Window => "1b",
            Recogniser::Combined => "4",
        }
    }

    /// This recogniser's label runs in a recognition.
    pub fn runs(self, recognition: &Recognition) -> Vec<LabelRun> {
        match self {
            Recogniser::Symbolic => recognition.symbolic.clone(),
            Recogniser::Window => recognition.window_with_gripper(),
            Recogniser::Combined => recognition.combined.clone(),
        }
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// How files are scored.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EvalSettings {
    /// Line-matching tolerance, seconds (paper: 0.2 s).
    pub tolerance: f64,
    /// Douglas-Peucker tolerance of the time-line representation, metres.
    pub timeline_epsilon: f64,
}

impl Default for EvalSettings {
    fn default() -> Self {
        EvalSettings {
            tolerance: 0.2,
            // 1 cm: well above the hand's tremor, well below the size of a stroke in the tasks.
            timeline_epsilon: 0.01,
        }
    }
}

/// One labelled file run through a model: every recogniser's labels and metrics.
#[derive(Clone, Debug)]
pub struct FileEvaluation {
    /// Name of the file or simulated demonstration.
    pub name: String,
    /// Sample times.
    pub times: Vec<f64>,
    /// Ground-truth labels.
    pub truth: Vec<Skill>,
    /// Per-sample labels of each recogniser, indexed in [`Recogniser::ALL`] order.
    pub predictions: [Vec<Skill>; 3],
    /// Metrics of each recogniser, in the same order.
    pub metrics: [FileMetrics; 3],
    /// Line matching of the time-line representation (Douglas-Peucker points and gripper
    /// events) against the true lines.
    pub timeline: LineMatch,
    /// How the combined recogniser's `uncertain` marks fall on right and wrong segments.
    pub uncertainty: UncertaintyCounts,
}

/// How `uncertain` marks fall on the combined recogniser's classified segments (those with a
/// novelty). A segment is wrong when its label is not the label of most of its samples.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct UncertaintyCounts {
    /// Classified segments.
    pub segments: usize,
    /// Of them, marked uncertain.
    pub uncertain: usize,
    /// Wrong segments.
    pub wrong: usize,
    /// Wrong segments marked uncertain.
    pub wrong_uncertain: usize,
}

impl UncertaintyCounts {
    /// The counts of one task against per-sample truth.
    pub fn of(task: &skillseg_recognize::TaskProgram, truth: &[Skill]) -> UncertaintyCounts {
        let mut counts = UncertaintyCounts::default();
        for segment in task.segments.iter().filter(|s| s.novelty.is_some()) {
            let Some(labels) = truth.get(segment.start_index..segment.end_index) else {
                continue;
            };
            let majority = Skill::ALL
                .iter()
                .max_by_key(|&&skill| labels.iter().filter(|&&l| l == skill).count());
            let wrong = majority != Some(&segment.label);
            counts.segments += 1;
            counts.uncertain += usize::from(segment.uncertain);
            counts.wrong += usize::from(wrong);
            counts.wrong_uncertain += usize::from(wrong && segment.uncertain);
        }
        counts
    }

    /// The counts summed over files.
    pub fn total<'a>(files: impl IntoIterator<Item = &'a FileEvaluation>) -> UncertaintyCounts {
        files
            .into_iter()
            .fold(UncertaintyCounts::default(), |a, f| {
                let b = f.uncertainty;
                UncertaintyCounts {
                    segments: a.segments + b.segments,
                    uncertain: a.uncertain + b.uncertain,
                    wrong: a.wrong + b.wrong,
                    wrong_uncertain: a.wrong_uncertain + b.wrong_uncertain,
                }
            })
    }

    /// Share of segments marked uncertain (0 without segments).
    pub fn flagged_share(&self) -> f64 {
        share(self.uncertain, self.segments)
    }

    /// Share of wrong segments the mark catches (0 without wrong segments).
    pub fn caught_share(&self) -> f64 {
        share(self.wrong_uncertain, self.wrong)
    }

    /// One line for reports: how often the mark is set, and what it catches.
    pub fn summary(&self) -> String {
        format!(
            "uncertain: {}/{} segments ({:.1} %); {}/{} wrong segments caught ({:.0} %), {}/{} \
             right ones flagged",
            self.uncertain,
            self.segments,
            100.0 * self.flagged_share(),
            self.wrong_uncertain,
            self.wrong,
            100.0 * self.caught_share(),
            self.uncertain - self.wrong_uncertain,
            self.segments - self.wrong
        )
    }
}

fn share(part: usize, whole: usize) -> f64 {
    if whole == 0 {
        0.0
    } else {
        part as f64 / whole as f64
    }
}

impl FileEvaluation {
    /// Runs `model` on a labelled demonstration and scores every recogniser.
    pub fn compute(
        model: &Arc<RecognizerModel>,
        name: &str,
        demo: &Demonstration,
        settings: &EvalSettings,
    ) -> Result<FileEvaluation, ReportError> {
        let truth = demo
            .labels()
            .ok_or_else(|| ReportError::Unlabelled(name.to_owned()))?
            .to_vec();
        let recognition = model
            .recognize(demo.samples())
            .map_err(|err| ReportError::Recognition(format!("{name}: {err}")))?;
        let times = demo.times();
        let predictions = Recogniser::ALL.map(|r| expand(&r.runs(&recognition)));
        let mut metrics = Vec::with_capacity(3);
        for predicted in &predictions {
            metrics.push(
                FileMetrics::compute(&times, &truth, predicted, settings.tolerance)
                    .ok_or_else(|| ReportError::Unlabelled(format!("{name} (no samples)")))?,
            );
        }
        let timeline = Timeline::of(demo.samples(), settings.timeline_epsilon);
        let true_lines = skillseg_eval::segmentation_lines(&times, &truth);
        let timeline = match_lines(&true_lines, &timeline.lines(), settings.tolerance);
        let uncertainty = UncertaintyCounts::of(&recognition.task, &truth);
        let metrics: [FileMetrics; 3] = metrics
            .try_into()
            .map_err(|_| ReportError::Recognition(format!("{name}: missing metrics")))?;
        Ok(FileEvaluation {
            name: name.to_owned(),
            times,
            truth,
            predictions,
            metrics,
            timeline,
            uncertainty,
        })
    }

    /// The labels of one recogniser.
    pub fn predicted(&self, recogniser: Recogniser) -> &[Skill] {
        &self.predictions[recogniser.index()]
    }

    /// The metrics of one recogniser.
    pub fn metrics(&self, recogniser: Recogniser) -> &FileMetrics {
        &self.metrics[recogniser.index()]
    }

    /// Whether a recogniser's skill sequence equals the true one.
    pub fn sequence_exact(&self, recogniser: Recogniser) -> bool {
        skill_sequence(&self.truth) == skill_sequence(self.predicted(recogniser))
    }

    /// Duration the file covers, seconds: its time span plus one mean step.
    fn duration(&self) -> f64 {
        match (self.times.first(), self.times.last()) {
            (Some(first), Some(last)) if self.times.len() > 1 => {
                (last - first) * self.times.len() as f64 / (self.times.len() - 1) as f64
            }
            _ => 0.0,
        }
    }
}

/// One recogniser's metrics summed over a set of files.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Totals {
    /// Number of files.
    pub files: usize,
    /// Samples by true and predicted label.
    pub confusion: ConfusionMatrix,
    /// Segmentation lines matched over all files.
    pub lines: LineMatch,
    /// Sum over files of time-weighted accuracy times duration, seconds.
    weighted_correct: f64,
    /// Sum of file durations, seconds.
    duration: f64,
    /// Predicted segments over all files.
    pub predicted_segments: usize,
    /// True segments over all files.
    pub true_segments: usize,
    /// Summed edit distance between true and recognised skill sequences.
    pub edit_distance: usize,
    /// Files whose recognised skill sequence is exactly the true one.
    pub exact_sequences: usize,
}

impl Totals {
    /// Totals of one recogniser over `files`.
    pub fn of<'a>(
        files: impl IntoIterator<Item = &'a FileEvaluation>,
        recogniser: Recogniser,
    ) -> Totals {
        let mut totals = Totals::default();
        for file in files {
            let metrics = file.metrics(recogniser);
            totals.files += 1;
            totals
                .confusion
                .add(&file.truth, file.predicted(recogniser));
            totals.lines.add(metrics.lines);
            let duration = file.duration();
            totals.weighted_correct += metrics.time_weighted_accuracy * duration;
            totals.duration += duration;
            totals.predicted_segments += metrics.predicted_segments;
            totals.true_segments += metrics.true_segments;
            totals.edit_distance += metrics.sequence_edit_distance;
            totals.exact_sequences += usize::from(file.sequence_exact(recogniser));
        }
        totals
    }

    /// Line matching of the time-line representation over `files`.
    pub fn timeline<'a>(files: impl IntoIterator<Item = &'a FileEvaluation>) -> LineMatch {
        let mut lines = LineMatch::default();
        for file in files {
            lines.add(file.timeline);
        }
        lines
    }

    /// Per-sample accuracy C over all samples (eq. 4); 0 without samples.
    pub fn accuracy(&self) -> f64 {
        self.confusion.accuracy().unwrap_or(0.0)
    }

    /// Accuracy with every file's samples weighted by the time they cover; 0 without files.
    pub fn time_weighted_accuracy(&self) -> f64 {
        if self.duration > 0.0 {
            self.weighted_correct / self.duration
        } else {
            0.0
        }
    }

    /// Line F1 over all files (eq. 3).
    pub fn f1(&self) -> f64 {
        self.lines.f1()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use Skill::*;

    fn file(truth: Vec<Skill>, predicted: Vec<Skill>, rate: f64) -> FileEvaluation {
        let times: Vec<f64> = (0..truth.len()).map(|i| i as f64 / rate).collect();
        let metrics = FileMetrics::compute(&times, &truth, &predicted, 0.2).unwrap();
        FileEvaluation {
            name: "test".into(),
            times,
            predictions: [predicted.clone(), predicted.clone(), predicted],
            metrics: [metrics.clone(), metrics.clone(), metrics],
            truth,
            timeline: LineMatch::default(),
            uncertainty: UncertaintyCounts::default(),
        }
    }

    #[test]
    fn totals_pool_samples_and_weight_files_by_duration() {
        // 10 s at 10 Hz all right; 1 s at 100 Hz all wrong: 100 samples each.
        let right = file(vec![Move; 100], vec![Move; 100], 10.0);
        let wrong = file(vec![Press; 100], vec![Move; 100], 100.0);
        let totals = Totals::of([&right, &wrong], Recogniser::Combined);
        assert_eq!(totals.files, 2);
        assert!((totals.accuracy() - 0.5).abs() < 1e-12);
        assert!((totals.time_weighted_accuracy() - 10.0 / 11.0).abs() < 1e-9);
        assert_eq!(totals.exact_sequences, 1);
        assert_eq!(totals.edit_distance, 1);
        assert_eq!((totals.true_segments, totals.predicted_segments), (2, 2));
    }

    #[test]
    fn no_files_give_zero_not_nan() {
        let totals = Totals::of([], Recogniser::Symbolic);
        assert_eq!(totals.accuracy(), 0.0);
        assert_eq!(totals.time_weighted_accuracy(), 0.0);
        assert_eq!(totals.f1(), 1.0);
    }
}
