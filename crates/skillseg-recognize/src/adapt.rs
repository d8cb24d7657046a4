//! What a model was trained on, kept in its model file so that it can be adapted: the training
//! feature vectors with a weight each ([`StoredTrainingSet`]) and the model's history
//! ([`Lineage`]).
//!
//! The stored set holds the feature rows the SVMs were fitted on, not the raw samples: a few
//! thousand rows of [`FEATURE_COUNT`] features instead of hours of 1 kHz recordings. Rows are
//! stored as little-endian `f32` in base64, which keeps a default model file at a few MB;
//! standardised features need nowhere near `f64` precision for an SVM.

use crate::classifier::class_index;
use crate::model::{RecognizerModel, RecognizerParams, TrainError, TrainStep, TrainingSet};
use base64::Engine as _;
use base64::engine::general_purpose::STANDARD as BASE64;
use serde::{Deserialize, Serialize};
use skillseg_core::Skill;
use skillseg_features::FEATURE_COUNT;
use std::fmt;

/// Feature rows with their skills and an integer weight each. An example of weight `w` counts
/// as `w` copies in training, which for an SVM is the same as a box constraint `w·C` on it (the
/// copies share one kernel column), so one demonstration among hundreds can carry weight
/// without a weighted solver.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WeightedExamples {
    /// Feature rows.
    pub rows: Vec<[f64; FEATURE_COUNT]>,
    /// Their skills; `None` for a span across skills (the segment SVM's mixed class).
    pub labels: Vec<Option<Skill>>,
    /// Their weights; 0 keeps an example on record without training on it.
    pub weights: Vec<u32>,
    /// The demonstration each example came from (see [`TrainingSet::segment_sources`]): the
    /// novelty measure holds a demonstration out whole, copies included.
    pub sources: Vec<u32>,
}

impl WeightedExamples {
    /// Appends examples with `weight`; `sources` are their demonstrations, offset by
    /// `first_source`.
    fn push_all(
        &mut self,
        rows: &[[f64; FEATURE_COUNT]],
        labels: impl Iterator<Item = Option<Skill>>,
        sources: impl Iterator<Item = u32>,
        weight: u32,
    ) {
        self.rows.extend_from_slice(rows);
        self.labels.extend(labels);
        self.weights.resize(self.rows.len(), weight);
        self.sources.extend(sources);
        self.sources.resize(self.rows.len(), 0);
    }

    /// The first demonstration index not used yet.
    fn next_source(&self) -> u32 {
        self.sources.iter().max().map_or(0, |&last| last + 1)
    }

    /// Rows, labels and sources with every example repeated by its weight.
    fn expanded(&self) -> (Vec<[f64; FEATURE_COUNT]>, Vec<Option<Skill>>, Vec<u32>) {
        let total = self.weights.iter().map(|&w| w as usize).sum();
        let mut rows = Vec::with_capacity(total);
        let mut labels = Vec::with_capacity(total);
        let mut sources = Vec::with_capacity(total);
        for (i, &weight) in self.weights.iter().enumerate() {
            for _ in 0..weight {
                rows.push(self.rows[i]);
                labels.push(self.labels[i]);
                sources.push(self.sources[i]);
            }
        }
        (rows, labels, sources)
    }

    /// (distinct examples, weighted count) of `label`.
    fn count(&self, label: Option<Skill>) -> (usize, u64) {
        self.labels
            .iter()
            .zip(&self.weights)
            .filter(|(l, _)| **l == label)
            .fold((0, 0), |(n, w), (_, &weight)| {
                (n + 1, w + u64::from(weight))
            })
    }
}

/// How many times each example of an added demonstration counts, per SVM. One demonstration
/// gives hundreds of windows but only a handful of segments (each skill whole, its halves and
/// the spans across skills), so it needs a different weight to count for each SVM.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ExampleWeights {
    /// Weight of each window example (the window SVM).
    pub windows: u32,
    /// Weight of each segment example (the segment SVM).
    pub segments: u32,
}

impl ExampleWeights {
    /// Every example counts once, as in training.
    pub const ONE: ExampleWeights = ExampleWeights {
        windows: 1,
        segments: 1,
    };
}

impl fmt::Display for ExampleWeights {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "windows {}, segments {}", self.windows, self.segments)
    }
}

/// The examples both SVMs of a model were trained on.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WeightedTrainingSet {
    /// The window SVM's examples.
    pub windows: WeightedExamples,
    /// The segment SVM's examples.
    pub segments: WeightedExamples,
}

/// Examples of one skill in a [`WeightedTrainingSet`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SkillCount {
    /// The skill; `None` for the segment SVM's mixed class.
    pub skill: Option<Skill>,
    /// Distinct window examples.
    pub windows: usize,
    /// Window examples counting each by its weight.
    pub weighted_windows: u64,
    /// Distinct segment examples.
    pub segments: usize,
    /// Segment examples counting each by its weight.
    pub weighted_segments: u64,
}

impl WeightedTrainingSet {
    /// A training set whose examples all have weight 1.
    pub fn new(set: &TrainingSet) -> WeightedTrainingSet {
        let mut weighted = WeightedTrainingSet::default();
        weighted.add(set, ExampleWeights::ONE);
        weighted
    }

    /// Appends the examples of `set` with `weights`; its demonstrations are numbered after
    /// those already in the set.
    pub fn add(&mut self, set: &TrainingSet, weights: ExampleWeights) {
        self.windows.push_all(
            &set.windows,
            set.window_labels.iter().map(|&s| Some(s)),
            std::iter::empty(),
            weights.windows,
        );
        let first = self.segments.next_source();
        self.segments.push_all(
            &set.segments,
            set.segment_labels.iter().copied(),
            set.segment_sources.iter().map(|&source| first + source),
            weights.segments,
        );
    }

    /// The training set the SVMs see: every example repeated by its weight.
    pub fn expanded(&self) -> TrainingSet {
        let (windows, window_labels, _) = self.windows.expanded();
        let (segments, segment_labels, segment_sources) = self.segments.expanded();
        TrainingSet {
            windows,
            // Window examples always name a skill; `add` only ever stores `Some`.
            window_labels: window_labels.into_iter().flatten().collect(),
            segments,
            segment_labels,
            segment_sources,
        }
    }

    /// Examples per classified skill, then the mixed class.
    pub fn counts(&self) -> Vec<SkillCount> {
        Skill::CLASSIFIED
            .iter()
            .map(|&s| Some(s))
            .chain([None])
            .map(|skill| {
                let (windows, weighted_windows) = self.windows.count(skill);
                let (segments, weighted_segments) = self.segments.count(skill);
                SkillCount {
                    skill,
                    windows,
                    weighted_windows,
                    segments,
                    weighted_segments,
                }
            })
            .collect()
    }
}

/// Label byte of the segment SVM's mixed class in a stored label string.
const MIXED_LABEL: u8 = u8::MAX;

/// [`WeightedExamples`] as stored in a model file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EncodedExamples {
    /// Number of examples.
    pub count: usize,
    /// Base64 of the rows, `count × features` little-endian `f32`, row after row.
    pub rows: String,
    /// Base64 of one byte per example: the index of its skill in [`Skill::CLASSIFIED`], 255 for
    /// the mixed class.
    pub labels: String,
    /// The weight of every example; absent when all are 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weights: Option<Vec<u32>>,
    /// The demonstration of every example; absent when all are 0 (always for windows).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sources: Option<Vec<u32>>,
}

/// The training set kept in a model file, decoded only when a model is adapted (loading a model
/// to recognise never pays for it, and a file from a build with other features still loads).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StoredTrainingSet {
    /// Features per row ([`FEATURE_COUNT`] of the build that wrote it).
    pub features: usize,
    /// The window SVM's examples.
    pub windows: EncodedExamples,
    /// The segment SVM's examples.
    pub segments: EncodedExamples,
}

/// Why a stored training set cannot be used.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum StoredSetError {
    /// Written by a build with another feature set.
    FeatureCount {
        /// Features per row in the file.
        stored: usize,
    },
    /// The encoding is damaged.
    Corrupt(String),
}

impl fmt::Display for StoredSetError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StoredSetError::FeatureCount { stored } => write!(
                f,
                "its training set has {stored} features per example, this build computes \
                 {FEATURE_COUNT}; retrain it with `skillseg train`"
            ),
            StoredSetError::Corrupt(why) => write!(f, "its training set is corrupt: {why}"),
        }
    }
}

impl std::error::Error for StoredSetError {}

fn encode(examples: &WeightedExamples) -> EncodedExamples {
    let mut bytes = Vec::with_capacity(examples.rows.len() * FEATURE_COUNT * 4);
    for row in &examples.rows {
        for &value in row {
            bytes.extend_from_slice(&(value as f32).to_le_bytes());
        }
    }
    let labels: Vec<u8> = examples
        .labels
        .iter()
        .map(|label| {
            label
                .and_then(class_index)
                .map_or(MIXED_LABEL, |index| index as u8)
        })
        .collect();
    EncodedExamples {
        count: examples.rows.len(),
        rows: BASE64.encode(bytes),
        labels: BASE64.encode(labels),
        weights: examples
            .weights
            .iter()
            .any(|&w| w != 1)
            .then(|| examples.weights.clone()),
        sources: examples
            .sources
            .iter()
            .any(|&source| source != 0)
            .then(|| examples.sources.clone()),
    }
}

fn decode(encoded: &EncodedExamples, what: &str) -> Result<WeightedExamples, StoredSetError> {
    let corrupt = |why: String| StoredSetError::Corrupt(format!("{what}: {why}"));
    let bytes = BASE64
        .decode(&encoded.rows)
        .map_err(|err| corrupt(format!("rows: {err}")))?;
    let labels = BASE64
        .decode(&encoded.labels)
        .map_err(|err| corrupt(format!("labels: {err}")))?;
    if bytes.len() != encoded.count * FEATURE_COUNT * 4 || labels.len() != encoded.count {
        return Err(corrupt(format!(
            "{} row bytes and {} labels for {} examples",
            bytes.len(),
            labels.len(),
            encoded.count
        )));
    }
    let rows = bytes
        .chunks_exact(FEATURE_COUNT * 4)
        .map(|row| {
            let mut features = [0.0; FEATURE_COUNT];
            for (value, chunk) in features.iter_mut().zip(row.chunks_exact(4)) {
                *value = f64::from(f32::from_le_bytes([chunk[0], chunk[1], chunk[2], chunk[3]]));
            }
            features
        })
        .collect();
    let labels = labels
        .iter()
        .map(|&byte| match byte {
            MIXED_LABEL => Ok(None),
            index => Skill::CLASSIFIED
                .get(usize::from(index))
                .map(|&skill| Some(skill))
                .ok_or_else(|| corrupt(format!("label byte {index}"))),
        })
        .collect::<Result<Vec<_>, _>>()?;
    let weights = match &encoded.weights {
        None => vec![1; encoded.count],
        Some(weights) if weights.len() == encoded.count => weights.clone(),
        Some(weights) => {
            return Err(corrupt(format!(
                "{} weights for {} examples",
                weights.len(),
                encoded.count
            )));
        }
    };
    let sources = match &encoded.sources {
        None => vec![0; encoded.count],
        Some(sources) if sources.len() == encoded.count => sources.clone(),
        Some(sources) => {
            return Err(corrupt(format!(
                "{} sources for {} examples",
                sources.len(),
                encoded.count
            )));
        }
    };
    Ok(WeightedExamples {
        rows,
        labels,
        weights,
        sources,
    })
}

impl StoredTrainingSet {
    /// Encodes a training set for a model file.
    pub fn encode(set: &WeightedTrainingSet) -> StoredTrainingSet {
        StoredTrainingSet {
            features: FEATURE_COUNT,
            windows: encode(&set.windows),
            segments: encode(&set.segments),
        }
    }

    /// Decodes the training set; fails if it was written with another feature set or is
    /// damaged.
    pub fn decode(&self) -> Result<WeightedTrainingSet, StoredSetError> {
        if self.features != FEATURE_COUNT {
            return Err(StoredSetError::FeatureCount {
                stored: self.features,
            });
        }
        let windows = decode(&self.windows, "windows")?;
        if windows.labels.iter().any(Option::is_none) {
            return Err(StoredSetError::Corrupt(
                "a window example of the mixed class".into(),
            ));
        }
        Ok(WeightedTrainingSet {
            windows,
            segments: decode(&self.segments, "segments")?,
        })
    }
}

/// A model file another was derived from.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ModelReference {
    /// Its file name, or `built-in default`.
    pub name: String,
    /// SHA-256 of the file's bytes, hexadecimal.
    pub sha256: String,
}

/// A demonstration added by an adaptation.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct AddedDemonstration {
    /// Its file name (a session's directory name and take for a live-page session).
    pub file: String,
    /// Its number of samples.
    pub samples: usize,
    /// SHA-256 of its content, hexadecimal: the file's bytes, or for a session take its
    /// samples and corrected labels written as CSV v1.
    pub sha256: String,
}

/// C (the share of samples labelled correctly) on held-out demonstrations before and after an
/// adaptation: the guard against adapting away what worked.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HeldOutCheck {
    /// What was held out, e.g. `simulated users [4, 5, 6], seed 42`.
    pub held_out: String,
    /// Number of held-out demonstrations.
    pub files: usize,
    /// C of the base model.
    pub before: f64,
    /// C of the adapted model.
    pub after: f64,
}

impl HeldOutCheck {
    /// The largest drop in C an adaptation may cause without a warning.
    pub const TOLERATED_DROP: f64 = 0.01;

    /// Whether C dropped by more than [`HeldOutCheck::TOLERATED_DROP`].
    pub fn harmful(&self) -> bool {
        self.before - self.after > Self::TOLERATED_DROP
    }
}

/// One adaptation of a model: its base, what was added, and the guard's result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Adaptation {
    /// The model adapted.
    pub base: ModelReference,
    /// The demonstrations added.
    pub demonstrations: Vec<AddedDemonstration>,
    /// The weights of the added examples.
    pub weights: ExampleWeights,
    /// When, RFC 3339 in UTC.
    pub created: String,
    /// C on the held-out demonstrations before and after, if any were available.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub held_out: Option<HeldOutCheck>,
}

/// Simulated demonstrations never seen in training, regenerated from their seed to check that
/// an adaptation does not harm the recognition of the simulated teachers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HeldOutSimulation {
    /// The simulator's seed.
    pub seed: u64,
    /// Sampling rate, hertz.
    pub rate_hz: f64,
    /// The held-out users.
    pub users: Vec<u32>,
    /// The task kinds, by name.
    pub kinds: Vec<String>,
    /// The simulator's setup families, by name (lineages written before families existed
    /// simulated the bench alone).
    #[serde(default = "bench_family")]
    pub families: Vec<String>,
}

fn bench_family() -> Vec<String> {
    vec!["bench".to_owned()]
}

/// Where a model comes from: what held-out data guards it and every adaptation, oldest first.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Lineage {
    /// The held-out simulation of the root model, inherited by every adaptation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub held_out: Option<HeldOutSimulation>,
    /// The adaptations, oldest first.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub adaptations: Vec<Adaptation>,
}

impl Lineage {
    /// Whether there is nothing to record (a trained model without held-out simulation).
    pub fn is_empty(&self) -> bool {
        self.held_out.is_none() && self.adaptations.is_empty()
    }
}

/// Why a model could not be adapted.
#[derive(Debug)]
pub enum AdaptError {
    /// The base model carries no training set (written before models kept one).
    NoTrainingSet,
    /// Its training set cannot be used.
    StoredSet(StoredSetError),
    /// A demonstration has no labels, or labels outside the skill set.
    Labels {
        /// The demonstration's source.
        source: String,
        /// What is wrong.
        why: String,
    },
    /// Both weights are zero.
    Weight,
    /// Extracting or training failed.
    Train(TrainError),
}

impl fmt::Display for AdaptError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AdaptError::NoTrainingSet => f.write_str(
                "the base model has no training set (it was written before model files kept \
                 one); retrain it with `skillseg train` to adapt it",
            ),
            AdaptError::StoredSet(err) => write!(f, "the base model: {err}"),
            AdaptError::Labels { source, why } => write!(f, "{source}: {why}"),
            AdaptError::Weight => f.write_str(
                "the window and segment weights are both 0, so nothing would be learned",
            ),
            AdaptError::Train(err) => write!(f, "{err}"),
        }
    }
}

impl std::error::Error for AdaptError {}

/// Checks that a demonstration can teach a model: it has labels, and every label is a concrete
/// skill (not the symbolic recogniser's abstract `contact`).
pub fn check_teaching_labels(demo: &skillseg_core::Demonstration) -> Result<(), AdaptError> {
    let labels = |why: String| AdaptError::Labels {
        source: demo.meta.source.clone(),
        why,
    };
    let Some(values) = demo.labels() else {
        return Err(labels(
            "no `label` column; adapting needs the teacher's labelled (corrected) demonstration"
                .into(),
        ));
    };
    if let Some(index) = values.iter().position(|s| !Skill::CONCRETE.contains(s)) {
        return Err(labels(format!(
            "sample {index} is labelled `{}`, which is not in the skill set ({})",
            values[index],
            Skill::CONCRETE.map(Skill::name).join(", ")
        )));
    }
    Ok(())
}

/// A model retrained on a base training set plus labelled demonstrations.
#[derive(Clone, Debug)]
pub struct Adapted {
    /// The new model, with the base model's parameters.
    pub model: RecognizerModel,
    /// What it was trained on.
    pub training: WeightedTrainingSet,
    /// The examples each demonstration gave: (windows, segments).
    pub added: Vec<(usize, usize)>,
}

impl RecognizerParams {
    /// Extracts the examples of `demos` with these parameters, adds them to `base` with
    /// `weights` and trains a model on the result. Refuses demonstrations without labels,
    /// with labels outside the skill set, or too short to give an example.
    pub fn adapt(
        &self,
        base: &WeightedTrainingSet,
        demos: &[skillseg_core::Demonstration],
        weights: ExampleWeights,
        progress: &(dyn Fn(TrainStep, usize, usize) + Sync),
    ) -> Result<Adapted, AdaptError> {
        if weights.windows == 0 && weights.segments == 0 {
            return Err(AdaptError::Weight);
        }
        self.check().map_err(AdaptError::Train)?;
        let mut training = base.clone();
        let mut added = Vec::with_capacity(demos.len());
        for (done, demo) in demos.iter().enumerate() {
            check_teaching_labels(demo)?;
            let examples = self.examples(demo).map_err(AdaptError::Train)?;
            if examples.windows.is_empty() {
                return Err(AdaptError::Labels {
                    source: demo.meta.source.clone(),
                    why: "no skill lasts long enough to give a training example (only gripper \
                          skills, or every labelled run shorter than two samples)"
                        .into(),
                });
            }
            added.push((examples.windows.len(), examples.segments.len()));
            training.add(&examples, weights);
            progress(TrainStep::Features, done + 1, demos.len());
        }
        let model = self
            .fit_set(&training.expanded(), progress)
            .map_err(AdaptError::Train)?;
        Ok(Adapted {
            model,
            training,
            added,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(value: f64) -> [f64; FEATURE_COUNT] {
        let mut row = [0.0; FEATURE_COUNT];
        row[0] = value;
        row[FEATURE_COUNT - 1] = -value;
        row
    }

    fn small_set() -> TrainingSet {
        TrainingSet {
            windows: vec![row(0.5), row(1.25)],
            window_labels: vec![Skill::Move, Skill::Press],
            segments: vec![row(2.0), row(3.0), row(4.0)],
            segment_labels: vec![Some(Skill::Move), None, Some(Skill::User)],
            segment_sources: vec![0, 0, 1],
        }
    }

    #[test]
    fn a_stored_set_round_trips_with_its_weights() {
        let mut set = WeightedTrainingSet::new(&small_set());
        set.add(
            &small_set(),
            ExampleWeights {
                windows: 7,
                segments: 7,
            },
        );
        let stored = StoredTrainingSet::encode(&set);
        let json = serde_json::to_string(&stored).unwrap();
        let back: StoredTrainingSet = serde_json::from_str(&json).unwrap();
        assert_eq!(back.decode().unwrap(), set);
        let counts = set.counts();
        let press = counts
            .iter()
            .find(|c| c.skill == Some(Skill::Press))
            .unwrap();
        assert_eq!((press.windows, press.weighted_windows), (2, 8));
        let mixed = counts.last().unwrap();
        assert_eq!(
            (mixed.skill, mixed.segments, mixed.weighted_segments),
            (None, 2, 8)
        );
    }

    #[test]
    fn expanding_repeats_each_example_by_its_weight() {
        let mut set = WeightedTrainingSet::new(&small_set());
        set.add(
            &small_set(),
            ExampleWeights {
                windows: 3,
                segments: 2,
            },
        );
        let expanded = set.expanded();
        assert_eq!(expanded.windows.len(), 2 + 2 * 3);
        assert_eq!(expanded.window_labels.len(), expanded.windows.len());
        assert_eq!(expanded.segment_labels.len(), 3 + 3 * 2);
        assert_eq!(
            expanded.window_labels[2..5],
            [Skill::Move, Skill::Move, Skill::Move]
        );
        // The added demonstrations are numbered after the base's, copies keeping theirs.
        assert_eq!(expanded.segment_sources, vec![0, 0, 1, 2, 2, 2, 2, 3, 3]);
    }

    #[test]
    fn unweighted_sets_store_no_weights_and_rows_lose_only_f32_precision() {
        let stored = StoredTrainingSet::encode(&WeightedTrainingSet::new(&small_set()));
        assert!(stored.windows.weights.is_none());
        let decoded = stored.decode().unwrap();
        assert_eq!(decoded.windows.rows[1][0], 1.25);
        let mut precise = small_set();
        precise.windows[0][0] = 0.1;
        let decoded = StoredTrainingSet::encode(&WeightedTrainingSet::new(&precise))
            .decode()
            .unwrap();
        assert!((decoded.windows.rows[0][0] - 0.1).abs() < 1e-7);
    }

    #[test]
    fn another_feature_count_or_damage_is_a_clear_error() {
        let mut stored = StoredTrainingSet::encode(&WeightedTrainingSet::new(&small_set()));
        stored.features = FEATURE_COUNT - 1;
        let err = stored.decode().unwrap_err();
        assert!(err.to_string().contains("retrain"), "{err}");
        stored.features = FEATURE_COUNT;
        stored.segments.count = 4;
        assert!(matches!(stored.decode(), Err(StoredSetError::Corrupt(_))));
    }
}
