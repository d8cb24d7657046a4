//! Hyper-parameters of the recogniser, training, and the fitted model.

use crate::adapt::{AdaptError, Lineage, StoredTrainingSet, WeightedTrainingSet};
use crate::classifier::{ClassifierError, ScoreKind, SkillClassifier, class_index};
use crate::novelty::NoveltyParams;
use crate::pool::PoolParams;
use crate::scoring::SegmentValue;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use skillseg_core::{Demonstration, Skill, label_runs};
use skillseg_features::{
    DerivedSample, FEATURE_COUNT, FeatureSet, KinematicsTracker, SlidingWindow, WindowConfig,
    segment_features,
};
use skillseg_svm::SvmParams;
use skillseg_symbolic::SymbolicParams;
use std::fmt;
use std::ops::Range;

/// How the combined recognition scores and searches the segments pool.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum SearchMode {
    /// The paper as written (§2.4.2): SVM decision scores, pairs joined in the pool, greedy
    /// search by the highest score.
    Paper,
    /// Calibrated class probabilities, valued by duration-weighted log-probability with a cost
    /// per segment, and the exact best tiling of the pool (dynamic programming).
    Exact {
        /// Cost of each segment in the tiling, seconds × nats; larger merges more.
        segment_penalty: f64,
        /// Log-odds per second against labelling symbolic contact as `move` or symbolic free
        /// motion as a contact skill: the symbolic recogniser as a second, independent
        /// witness of contact, whose refined onsets are sharper than window lines. Free
        /// motion weighs in full where the wrench is within the onset band of its baseline,
        /// less as it nears the contact threshold (a light contact below the threshold).
        symbolic_disagreement: f64,
        /// Longest run of same-source segments joined into one pool candidate.
        max_concatenated: usize,
        /// Cost, in nats, of changing from one contact skill to another inside one unbroken
        /// symbolic contact (the exact search weighs which labels meet where). Taught skills are separated by a release of contact (no
        /// simulated teacher, nor the real recordings, moves from one contact skill to the
        /// next without one), while a long contact that changes character half-way (an
        /// insertion that first slides along the part) otherwise splits into two skills on
        /// duration-weighted evidence. Model files written before it existed load with 0.
        #[serde(default)]
        contact_change_penalty: f64,
        /// Cost, in nats, of a boundary between two pieces of the same contact skill inside one
        /// unbroken symbolic contact. The output joins such pieces into one segment, so the
        /// tiling the search values must be the one it reports: without the cost, pieces that
        /// each look like a slide outvote the whole contact, which the classifier sees as an
        /// insertion (a long real snap insertion went to `slide` for one training seed in
        /// five). Model files written before it existed load with 0.
        #[serde(default)]
        contact_split_penalty: f64,
        /// Keep a `user` segment shorter than the minimum skill length where the symbolic
        /// recogniser saw contact for at least half of it. A touch that triggers a hand-over
        /// is brief by nature (a tap lasts 20-60 ms), and the force witnesses it; the minimum
        /// length is there against the classifiers' flicker, which this is not. Model files
        /// written before it existed load with `false`, as the paper folds every short segment.
        #[serde(default)]
        keep_witnessed_touches: bool,
        /// Symbolic contact counts against `move` by `symbolic_disagreement` per second times
        /// the wrench's deviation in units of the contact threshold, at least 1 and at most
        /// this. A wipe at 24 N, eight times a 3 N threshold, is far surer contact than a
        /// touch at the threshold, where a tool's inertia or a sensor's drift can still read as
        /// one; weighed alike, the classifier's vote for `move` on a contact unlike its
        /// training data outweighed the force. 1 weighs all contact alike, as model files
        /// written before it do.
        #[serde(default = "no_contact_strength")]
        max_contact_strength: f64,
    },
}

fn no_contact_strength() -> f64 {
    1.0
}

impl SearchMode {
    /// The default mode: exact search over calibrated probabilities.
    pub const DEFAULT_EXACT: SearchMode = SearchMode::Exact {
        segment_penalty: 0.5,
        symbolic_disagreement: 2.0,
        max_concatenated: 4,
        contact_change_penalty: 50.0,
        contact_split_penalty: 50.0,
        keep_witnessed_touches: true,
        max_contact_strength: 4.0,
    };

    /// The pool construction this mode uses.
    pub fn pool(&self) -> PoolParams {
        match *self {
            SearchMode::Paper => PoolParams::default(),
            SearchMode::Exact {
                max_concatenated, ..
            } => PoolParams { max_concatenated },
        }
    }

    /// The score kind and segment value this mode uses.
    pub fn value(&self) -> (ScoreKind, SegmentValue) {
        match *self {
            SearchMode::Paper => (ScoreKind::Decision, SegmentValue::MaxScore),
            SearchMode::Exact {
                segment_penalty, ..
            } => (
                ScoreKind::Probability,
                SegmentValue::DurationLogProbability { segment_penalty },
            ),
        }
    }
}

/// Everything that configures training and recognition. Defaults follow the paper's Table 2.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RecognizerParams {
    /// Rate of the feature grid, hertz: both SVMs see the stream reduced to this rate (see
    /// [`KinematicsTracker::on_grid`]), so a model describes motion the same way at any sensor
    /// rate. The paper's data and the simulator's default are 50 Hz. Model files written
    /// before this setting existed load with the default.
    #[serde(default = "default_feature_rate_hz")]
    pub feature_rate_hz: f64,
    /// The features both SVMs see: the paper's 35, or the transfer set (the default), whose
    /// descriptors do not depend on a robot's force scale or a teacher's pace. Model files
    /// written before this setting existed used the paper's.
    #[serde(default = "paper_features")]
    pub features: FeatureSet,
    /// How far a segment may lie from the training data before it is marked `uncertain`.
    #[serde(default)]
    pub novelty: NoveltyParams,
    /// The sliding window (paper: W = 0.4 s).
    pub window: WindowConfig,
    /// Attribute each window's label to the sample in its middle rather than its newest sample
    /// (Algorithm 2), which removes the half-window lag of the data-driven lines at the cost of
    /// seeing them half a window later.
    pub centre_window_labels: bool,
    /// Spacing of the sub-windows cut from each training skill, seconds.
    pub training_stride_s: f64,
    /// At most this many sub-windows per skill class (evenly thinned beyond), which bounds the
    /// window SVM's training time and support-vector count.
    pub max_windows_per_class: usize,
    /// Segments shorter than this are folded into their neighbours, seconds (paper: 0.4 s).
    pub min_skill_s: f64,
    /// Also train the segment SVM on the halves of long skills (as that skill) and on spans
    /// across a skill boundary (as the mixed class), so that it can judge the partial and
    /// composite candidates the pool offers. The paper trains on whole skills only.
    pub augment_segments: bool,
    /// Also train both SVMs on every contact skill with its wrench scaled by each of these
    /// factors (see [`DerivedSample::with_wrench_scaled`]): robots, sensors and teachers differ
    /// in force scale by more than one simulated setup shows, and a slide at 3 N is as much a
    /// slide as one at 30 N. Model files written before this setting existed trained without.
    #[serde(default)]
    pub wrench_scale_augmentation: Vec<f64>,
    /// The window SVM (paper: RBF, C = 100, γ = 0.01).
    pub window_svm: SvmParams,
    /// The full-segment SVM (paper: RBF, C = 100, γ = 0.01).
    pub segment_svm: SvmParams,
    /// Symbolic recognition (paper: 5 N and 2 Nm).
    pub symbolic: SymbolicParams,
    /// How the pool is scored and searched.
    pub mode: SearchMode,
}

fn default_feature_rate_hz() -> f64 {
    skillseg_features::DESIGN_RATE_HZ
}

fn paper_features() -> FeatureSet {
    FeatureSet::Paper
}

impl Default for RecognizerParams {
    fn default() -> Self {
        let mut window_svm = SvmParams::new(100.0, 0.01);
        window_svm.probability = false;
        let mut segment_svm = SvmParams::new(100.0, 0.01);
        segment_svm.probability = true;
        RecognizerParams {
            feature_rate_hz: default_feature_rate_hz(),
            features: FeatureSet::Transfer,
            novelty: NoveltyParams::default(),
            window: WindowConfig::default(),
            centre_window_labels: true,
            training_stride_s: 0.1,
            max_windows_per_class: 3000,
            min_skill_s: 0.4,
            augment_segments: true,
            wrench_scale_augmentation: vec![0.3, 3.0],
            window_svm,
            segment_svm,
            symbolic: SymbolicParams::light_contact(),
            mode: SearchMode::DEFAULT_EXACT,
        }
    }
}

/// Share of a symbolic contact's samples that must be labelled `move` for it to train the
/// segment classifier as free motion: most of it, so a contact skill whose labelled onset
/// comes a little after the wrench's is not taught as `move`.
const FREE_MOTION_CONTACT_SHARE: f64 = 0.8;

/// Why the parameters or the training data are unusable.
#[derive(Debug)]
pub enum TrainError {
    /// A parameter is out of range.
    Params(String),
    /// A training demonstration's samples are unusable.
    Input {
        /// The demonstration's source.
        source: String,
        /// What is wrong, with the sample's index.
        error: String,
    },
    /// A training demonstration has no labels.
    Unlabelled {
        /// The demonstration's source.
        source: String,
    },
    /// A classifier could not be trained.
    Classifier {
        /// Which one: "window" or "segment".
        which: &'static str,
        /// Why.
        error: ClassifierError,
    },
}

impl fmt::Display for TrainError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TrainError::Params(why) => write!(f, "invalid parameters: {why}"),
            TrainError::Input { source, error } => write!(f, "{source}: {error}"),
            TrainError::Unlabelled { source } => {
                write!(f, "{source}: training needs a `label` column")
            }
            TrainError::Classifier { which, error } => {
                write!(f, "training the {which} classifier: {error}")
            }
        }
    }
}

impl std::error::Error for TrainError {}

/// A step of training, for progress display.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TrainStep {
    /// Features of demonstration `done` of `total` extracted.
    Features,
    /// The SVMs are being trained (`done` of `total` finished).
    Svms,
}

/// Examples extracted from labelled demonstrations.
#[derive(Clone, Debug, Default)]
pub struct TrainingSet {
    /// Feature rows of sliding windows and whole skills, for the window SVM.
    pub windows: Vec<[f64; FEATURE_COUNT]>,
    /// Their skills.
    pub window_labels: Vec<Skill>,
    /// Feature rows of whole skills (and, with augmentation, parts of skills and spans across
    /// skills), for the segment SVM.
    pub segments: Vec<[f64; FEATURE_COUNT]>,
    /// Their skills; `None` for a span across skills.
    pub segment_labels: Vec<Option<Skill>>,
    /// The index of the demonstration each segment row came from, which the novelty measure
    /// holds out as a whole when it calibrates.
    pub segment_sources: Vec<u32>,
}

impl TrainingSet {
    fn append(&mut self, mut other: TrainingSet) {
        self.windows.append(&mut other.windows);
        self.window_labels.append(&mut other.window_labels);
        self.segments.append(&mut other.segments);
        self.segment_labels.append(&mut other.segment_labels);
        self.segment_sources.append(&mut other.segment_sources);
    }

    /// Number of examples per classified skill: (windows, segments).
    pub fn counts(&self) -> Vec<(Skill, usize, usize)> {
        Skill::CLASSIFIED
            .iter()
            .map(|&skill| {
                let windows = self.window_labels.iter().filter(|&&s| s == skill).count();
                let segments = self
                    .segment_labels
                    .iter()
                    .filter(|&&s| s == Some(skill))
                    .count();
                (skill, windows, segments)
            })
            .collect()
    }
}

/// Evenly keeps at most `limit` of the rows of each class, in their original order.
fn thin_per_class(rows: &mut Vec<[f64; FEATURE_COUNT]>, labels: &mut Vec<Skill>, limit: usize) {
    let mut keep = vec![true; rows.len()];
    for skill in Skill::CLASSIFIED {
        let members: Vec<usize> = (0..labels.len()).filter(|&i| labels[i] == skill).collect();
        if members.len() > limit {
            keep_evenly(&members, limit, &mut keep);
        }
    }
    let mut index = 0;
    rows.retain(|_| {
        index += 1;
        keep[index - 1]
    });
    let mut index = 0;
    labels.retain(|_| {
        index += 1;
        keep[index - 1]
    });
}

fn keep_evenly(members: &[usize], limit: usize, keep: &mut [bool]) {
    for &i in members {
        keep[i] = false;
    }
    for k in 0..limit {
        keep[members[k * members.len() / limit]] = true;
    }
}

impl RecognizerParams {
    /// A kinematics tracker with no history on this model's feature grid: what both training
    /// and recognition derive the SVMs' channels with.
    pub fn kinematics(&self) -> KinematicsTracker {
        KinematicsTracker::on_grid(self.feature_rate_hz)
    }

    /// Checks every parameter once.
    pub fn check(&self) -> Result<(), TrainError> {
        let bad = |why: String| Err(TrainError::Params(why));
        if !(self.training_stride_s > 0.0 && self.training_stride_s.is_finite()) {
            return bad(format!("training_stride_s = {}", self.training_stride_s));
        }
        if !(self.feature_rate_hz > 0.0 && self.feature_rate_hz.is_finite()) {
            return bad(format!("feature_rate_hz = {}", self.feature_rate_hz));
        }
        if !(self.min_skill_s >= 0.0 && self.min_skill_s.is_finite()) {
            return bad(format!("min_skill_s = {}", self.min_skill_s));
        }
        if let Some(factor) = self
            .wrench_scale_augmentation
            .iter()
            .find(|factor| !(**factor > 0.0 && factor.is_finite()))
        {
            return bad(format!("wrench_scale_augmentation has the factor {factor}"));
        }
        if self.max_windows_per_class == 0 {
            return bad("max_windows_per_class = 0".into());
        }
        self.features.check().map_err(TrainError::Params)?;
        self.novelty.check().map_err(TrainError::Params)?;
        if let SearchMode::Exact {
            segment_penalty,
            symbolic_disagreement,
            max_concatenated,
            contact_change_penalty,
            contact_split_penalty,
            keep_witnessed_touches: _,
            max_contact_strength,
        } = self.mode
        {
            if !(max_contact_strength >= 1.0 && max_contact_strength.is_finite()) {
                return bad(format!("max_contact_strength = {max_contact_strength}"));
            }
            if !(contact_change_penalty >= 0.0 && contact_change_penalty.is_finite()) {
                return bad(format!("contact_change_penalty = {contact_change_penalty}"));
            }
            if !(contact_split_penalty >= 0.0 && contact_split_penalty.is_finite()) {
                return bad(format!("contact_split_penalty = {contact_split_penalty}"));
            }
            if !(segment_penalty >= 0.0 && segment_penalty.is_finite()) {
                return bad(format!("segment_penalty = {segment_penalty}"));
            }
            if !(symbolic_disagreement >= 0.0 && symbolic_disagreement.is_finite()) {
                return bad(format!("symbolic_disagreement = {symbolic_disagreement}"));
            }
            if max_concatenated < 1 {
                return bad("max_concatenated must be at least 1".into());
            }
            if !self.segment_svm.probability {
                return bad("the exact search needs segment_svm.probability = true".into());
            }
        }
        for (which, svm) in [("window", &self.window_svm), ("segment", &self.segment_svm)] {
            svm.check()
                .map_err(|err| TrainError::Params(format!("{which} SVM: {err}")))?;
        }
        self.symbolic
            .check()
            .map_err(|err| TrainError::Params(format!("symbolic: {err}")))
    }

    /// Extracts the training examples of one labelled demonstration: every run of a classified
    /// skill gives one whole-skill example to both SVMs, and its sub-windows of length W,
    /// spaced by the stride, to the window SVM.
    pub fn examples(&self, demo: &Demonstration) -> Result<TrainingSet, TrainError> {
        let labels = demo.labels().ok_or_else(|| TrainError::Unlabelled {
            source: demo.meta.source.clone(),
        })?;
        let derived = self.kinematics().derive(demo.samples());
        let mut set = TrainingSet::default();
        let mut window = SlidingWindow::new(&self.window);
        let runs: Vec<_> = label_runs(labels)
            .into_iter()
            .filter(|run| class_index(run.label).is_some() && run.range.len() >= 2)
            .collect();
        let add_samples =
            |samples: &[DerivedSample], label: Option<Skill>, set: &mut TrainingSet| {
                let mut features = [0.0; FEATURE_COUNT];
                segment_features(samples, &mut features);
                set.segments.push(features);
                set.segment_labels.push(label);
                set.segment_sources.push(0);
                features
            };
        let add_segment = |range: Range<usize>, label: Option<Skill>, set: &mut TrainingSet| {
            add_samples(&derived[range], label, set)
        };
        let mut add_whole_run = |samples: &[DerivedSample], label: Skill, set: &mut TrainingSet| {
            let features = add_samples(samples, Some(label), set);
            set.windows.push(features);
            set.window_labels.push(label);
            self.push_sub_windows(samples, label, &mut window, set);
        };
        let duration =
            |range: &Range<usize>| derived[range.end - 1].time - derived[range.start].time;
        for run in &runs {
            add_whole_run(&derived[run.range.clone()], run.label, &mut set);
            if run.label.is_contact() {
                for &factor in &self.wrench_scale_augmentation {
                    let scaled: Vec<DerivedSample> = derived[run.range.clone()]
                        .iter()
                        .map(|sample| sample.with_wrench_scaled(factor))
                        .collect();
                    add_whole_run(&scaled, run.label, &mut set);
                }
            }
            if self.augment_segments && duration(&run.range) >= 2.0 * self.min_skill_s {
                let middle = run.range.start + run.range.len() / 2;
                add_segment(run.range.start..middle, Some(run.label), &mut set);
                add_segment(middle..run.range.end, Some(run.label), &mut set);
            }
        }
        if self.augment_segments {
            for contact in self.contacts_in_free_motion(demo, labels)? {
                add_segment(contact, Some(Skill::Move), &mut set);
            }
            for pair in runs
                .windows(2)
                .filter(|p| p[0].range.end == p[1].range.start)
            {
                let (first, second) = (&pair[0].range, &pair[1].range);
                add_segment(first.start..second.end, None, &mut set);
                let straddle = first.start + first.len() / 2..second.start + second.len() / 2;
                add_segment(straddle, None, &mut set);
            }
            for triple in runs.windows(3).filter(|t| {
                t[0].range.end == t[1].range.start && t[1].range.end == t[2].range.start
            }) {
                add_segment(triple[0].range.start..triple[2].range.end, None, &mut set);
            }
        }
        Ok(set)
    }

    /// The contacts the symbolic recogniser finds where the teacher taught free motion: an
    /// object set down before it is released, a bump in passing. The exact search scores such
    /// pieces on their own, so the segment classifier learns them as `move` rather than
    /// meeting them first at recognition (where it called a set-down before a place a press).
    /// A contact counts when at least [`FREE_MOTION_CONTACT_SHARE`] of its samples are `move`.
    fn contacts_in_free_motion(
        &self,
        demo: &Demonstration,
        labels: &[Skill],
    ) -> Result<Vec<Range<usize>>, TrainError> {
        let segments =
            skillseg_symbolic::recognize(demo.samples(), &self.symbolic).map_err(|error| {
                TrainError::Input {
                    source: demo.meta.source.clone(),
                    error: error.to_string(),
                }
            })?;
        Ok(segments
            .into_iter()
            .filter(|segment| segment.skill == Skill::Contact && segment.end - segment.start >= 2)
            .map(|segment| segment.start..segment.end)
            .filter(|range| {
                let free = labels[range.clone()]
                    .iter()
                    .filter(|&&label| label == Skill::Move)
                    .count();
                free as f64 >= FREE_MOTION_CONTACT_SHARE * range.len() as f64
            })
            .collect())
    }

    /// Adds the sub-windows of one skill's samples to the window SVM's examples.
    fn push_sub_windows(
        &self,
        run: &[DerivedSample],
        label: Skill,
        window: &mut SlidingWindow,
        set: &mut TrainingSet,
    ) {
        let start_time = run[0].time;
        // A window counts once it spans (almost) W inside the run: one sample period short
        // of W is what a full window of evenly spaced samples spans.
        let full = self.window.length_s() * 0.9;
        let mut next_take = start_time + full;
        window.reset();
        for sample in run.iter().filter(|sample| sample.on_grid) {
            let features = window.push(*sample);
            if sample.time + 1e-9 >= next_take {
                set.windows.push(*features);
                set.window_labels.push(label);
                next_take = sample.time + self.training_stride_s;
            }
        }
    }

    /// Extracts the examples of every demonstration (in parallel) and thins the windows to
    /// [`RecognizerParams::max_windows_per_class`]. `progress(Features, done, total)` is called
    /// as demonstrations finish.
    pub fn training_set(
        &self,
        demos: &[Demonstration],
        progress: &(dyn Fn(TrainStep, usize, usize) + Sync),
    ) -> Result<TrainingSet, TrainError> {
        self.check()?;
        let done = std::sync::atomic::AtomicUsize::new(0);
        let sets = demos
            .par_iter()
            .map(|demo| {
                let set = self.examples(demo);
                let finished = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                progress(TrainStep::Features, finished, demos.len());
                set
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mut set = TrainingSet::default();
        for (source, mut part) in sets.into_iter().enumerate() {
            part.segment_sources.fill(source as u32);
            set.append(part);
        }
        thin_per_class(
            &mut set.windows,
            &mut set.window_labels,
            self.max_windows_per_class,
        );
        Ok(set)
    }

    /// Trains both classifiers on labelled demonstrations. `progress(step, done, total)` is
    /// called as work finishes.
    pub fn fit(
        &self,
        demos: &[Demonstration],
        progress: &(dyn Fn(TrainStep, usize, usize) + Sync),
    ) -> Result<RecognizerModel, TrainError> {
        let set = self.training_set(demos, progress)?;
        self.fit_set(&set, progress)
    }

    /// Trains both classifiers on extracted examples.
    pub fn fit_set(
        &self,
        set: &TrainingSet,
        progress: &(dyn Fn(TrainStep, usize, usize) + Sync),
    ) -> Result<RecognizerModel, TrainError> {
        self.check()?;
        progress(TrainStep::Svms, 0, 2);
        let svms_done = std::sync::atomic::AtomicUsize::new(0);
        let fit = |which: &'static str,
                   rows: &[[f64; FEATURE_COUNT]],
                   labels: &[Option<Skill>],
                   params,
                   novelty| {
            let classifier = SkillClassifier::fit(rows, labels, params, &self.features, novelty)
                .map_err(|error| TrainError::Classifier { which, error });
            let finished = svms_done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            progress(TrainStep::Svms, finished, 2);
            classifier
        };
        let (window, segment) = rayon::join(
            || {
                let labels: Vec<Option<Skill>> =
                    set.window_labels.iter().map(|&s| Some(s)).collect();
                fit("window", &set.windows, &labels, &self.window_svm, None)
            },
            || {
                fit(
                    "segment",
                    &set.segments,
                    &set.segment_labels,
                    &self.segment_svm,
                    Some((&self.novelty, set.segment_sources.as_slice())),
                )
            },
        );
        Ok(RecognizerModel {
            params: self.clone(),
            window: window?,
            segment: segment?,
        })
    }
}

/// A trained recogniser: its parameters and both classifiers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RecognizerModel {
    /// The parameters it was trained with (and recognises with).
    pub params: RecognizerParams,
    /// Classifies sliding windows (§2.3).
    pub window: SkillClassifier,
    /// Classifies whole candidate segments (§2.4.2).
    pub segment: SkillClassifier,
}

impl RecognizerModel {
    /// The same model recognising with another search mode. Switching to an exact mode needs a
    /// segment classifier trained with probabilities.
    pub fn with_mode(mut self, mode: SearchMode) -> Result<RecognizerModel, TrainError> {
        if matches!(mode, SearchMode::Exact { .. }) && !self.segment.has_probability() {
            return Err(TrainError::Params(
                "this model's segment SVM has no probabilities; retrain for the exact search"
                    .into(),
            ));
        }
        self.params.mode = mode;
        self.params.check()?;
        Ok(self)
    }
}

/// Identifies a model file and its layout version.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ModelHeader {
    /// Always [`MODEL_FORMAT`].
    pub format: String,
    /// [`MODEL_VERSION`] of the writer.
    pub version: u32,
}

/// The `format` of every skillseg model file.
pub const MODEL_FORMAT: &str = "skillseg-model";
/// The layout version this build reads and writes.
pub const MODEL_VERSION: u32 = 1;

/// A model file: header, a note on what it was trained on, the model, and (since adaptation)
/// its training set and lineage. Files without the last two still load; they cannot be
/// adapted.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelFile {
    /// Format and version, checked before the rest is read.
    #[serde(flatten)]
    pub header: ModelHeader,
    /// Free-form description of the training data.
    pub trained_on: String,
    /// The model.
    pub model: RecognizerModel,
    /// The feature rows both SVMs were trained on, so that the model can be adapted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub training: Option<StoredTrainingSet>,
    /// Held-out data and the adaptations that led to this model.
    #[serde(default, skip_serializing_if = "Lineage::is_empty")]
    pub lineage: Lineage,
}

impl ModelHeader {
    /// The header this build writes.
    pub fn current() -> ModelHeader {
        ModelHeader {
            format: MODEL_FORMAT.to_owned(),
            version: MODEL_VERSION,
        }
    }

    /// Checks that this build can read a file with this header.
    pub fn check(&self) -> Result<(), String> {
        if self.format != MODEL_FORMAT {
            return Err(format!(
                "not a skillseg model (format {:?}, expected {MODEL_FORMAT:?})",
                self.format
            ));
        }
        if self.version != MODEL_VERSION {
            return Err(format!(
                "model file version {} cannot be read by this build (version {MODEL_VERSION}); \
                 retrain with `skillseg train`",
                self.version
            ));
        }
        Ok(())
    }
}

impl ModelFile {
    /// Wraps a model for saving, without training set or lineage.
    pub fn new(model: RecognizerModel, trained_on: String) -> ModelFile {
        ModelFile {
            header: ModelHeader::current(),
            trained_on,
            model,
            training: None,
            lineage: Lineage::default(),
        }
    }

    /// Wraps a model for saving with the training set it was fitted on, so it can be adapted.
    pub fn with_training(
        model: RecognizerModel,
        trained_on: String,
        training: &WeightedTrainingSet,
        lineage: Lineage,
    ) -> ModelFile {
        ModelFile {
            training: Some(StoredTrainingSet::encode(training)),
            lineage,
            ..ModelFile::new(model, trained_on)
        }
    }

    /// The training set to adapt this model from.
    pub fn training_set(&self) -> Result<WeightedTrainingSet, AdaptError> {
        self.training
            .as_ref()
            .ok_or(AdaptError::NoTrainingSet)?
            .decode()
            .map_err(AdaptError::StoredSet)
    }

    /// Checks header and parameters of a loaded file.
    pub fn check(&self) -> Result<(), String> {
        self.header.check()?;
        self.model.params.check().map_err(|err| err.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thinning_keeps_an_even_spread_per_class() {
        let mut rows = vec![[0.0; FEATURE_COUNT]; 10];
        for (i, row) in rows.iter_mut().enumerate() {
            row[0] = i as f64;
        }
        let mut labels = vec![Skill::Move; 8];
        labels.extend([Skill::Press, Skill::Press]);
        thin_per_class(&mut rows, &mut labels, 4);
        let kept: Vec<f64> = rows.iter().map(|r| r[0]).collect();
        assert_eq!(kept, vec![0.0, 2.0, 4.0, 6.0, 8.0, 9.0]);
        assert_eq!(labels.len(), 6);
    }

    #[test]
    fn set_downs_before_a_place_train_as_free_motion_and_presses_do_not() {
        use skillseg_sim::{DemoSpec, SetupFamily, SimParams, Task, simulate_spec};
        let params = RecognizerParams::default();
        let batch = |skill| {
            let spec = DemoSpec {
                user: 5,
                task: Task::Batch(skill),
                family: SetupFamily::Bench,
            };
            simulate_spec(&SimParams::default(), &spec)
                .expect("valid parameters")
                .demonstration
        };
        let places = batch(Skill::Place);
        let labels = places.labels().expect("labelled");
        let set_downs = params.contacts_in_free_motion(&places, labels).unwrap();
        assert!(!set_downs.is_empty(), "no set-down touches found");
        for range in &set_downs {
            let free = labels[range.clone()]
                .iter()
                .filter(|&&l| l == Skill::Move)
                .count();
            assert!(free * 5 >= range.len() * 4, "{range:?} is not free motion");
        }
        let presses = batch(Skill::Press);
        let labels = presses.labels().expect("labelled");
        assert!(
            params
                .contacts_in_free_motion(&presses, labels)
                .unwrap()
                .iter()
                .all(|range| !labels[range.clone()].contains(&Skill::Press)),
            "a press was taken for free motion"
        );
    }

    #[test]
    fn parameters_are_checked() {
        let mut params = RecognizerParams::default();
        assert!(params.check().is_ok());
        params.segment_svm.probability = false;
        assert!(params.check().is_err(), "exact search needs probabilities");
        params.mode = SearchMode::Paper;
        assert!(params.check().is_ok());
        params.training_stride_s = 0.0;
        assert!(params.check().is_err());
        let params = RecognizerParams {
            wrench_scale_augmentation: vec![2.0, 0.0],
            ..RecognizerParams::default()
        };
        assert!(params.check().is_err(), "a wrench scale must be positive");
        let mut params = RecognizerParams::default();
        if let SearchMode::Exact {
            max_contact_strength,
            ..
        } = &mut params.mode
        {
            *max_contact_strength = 0.5;
        }
        assert!(
            params.check().is_err(),
            "contact weighs at least one threshold"
        );
    }

    #[test]
    fn contact_skills_train_at_every_wrench_scale_and_free_motion_at_its_own() {
        use skillseg_features::FEATURE_NAMES;
        use skillseg_sim::{DemoSpec, SetupFamily, SimParams, Task, simulate_spec};
        let spec = DemoSpec {
            user: 2,
            task: Task::Batch(Skill::Slide),
            family: SetupFamily::Bench,
        };
        let demo = simulate_spec(&SimParams::default(), &spec)
            .expect("valid parameters")
            .demonstration;
        let mut plain = RecognizerParams::default();
        plain.wrench_scale_augmentation.clear();
        let mut scaled = plain.clone();
        scaled.wrench_scale_augmentation = vec![0.3, 3.0];
        let (plain, scaled) = (
            plain.examples(&demo).unwrap(),
            scaled.examples(&demo).unwrap(),
        );
        let count =
            |set: &TrainingSet, skill| set.window_labels.iter().filter(|&&l| l == skill).count();
        assert_eq!(count(&scaled, Skill::Move), count(&plain, Skill::Move));
        assert_eq!(
            count(&scaled, Skill::Slide),
            3 * count(&plain, Skill::Slide)
        );
        let column = |name| FEATURE_NAMES.iter().position(|n| *n == name).unwrap();
        let (peak, speed) = (column("force__maximum"), column("speed__mean"));
        let slides = |set: &TrainingSet| -> Vec<[f64; FEATURE_COUNT]> {
            set.segments
                .iter()
                .zip(&set.segment_labels)
                .filter(|(_, label)| **label == Some(Skill::Slide))
                .map(|(row, _)| *row)
                .collect()
        };
        let (original, with_scaled) = (slides(&plain), slides(&scaled));
        let added: Vec<_> = with_scaled
            .iter()
            .filter(|row| !original.contains(row))
            .collect();
        let runs = label_runs(demo.labels().unwrap())
            .into_iter()
            .filter(|run| run.label == Skill::Slide)
            .count();
        assert!(runs >= 5, "{runs} slides");
        assert_eq!(added.len(), 2 * runs);
        for row in added {
            assert!(
                original.iter().any(|twin| [0.3, 3.0].iter().any(|factor| {
                    (row[peak] - factor * twin[peak]).abs() < 1e-9 * row[peak]
                        && row[speed] == twin[speed]
                })),
                "an added slide is no original at another force scale"
            );
        }
    }
}
