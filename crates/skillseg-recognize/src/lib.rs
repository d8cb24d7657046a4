//! Combined symbolic and data-driven skill recognition (paper §2.4-2.5).
//!
//! The pieces are kept apart the way the paper's pipeline is drawn (Fig. 3): the [`pool`] of
//! candidate segments, what a candidate [`scoring`] is worth, how candidates are [`search`]ed,
//! and the [`postprocess`]ing that folds short segments. [`RecognizerParams::fit`] trains a
//! [`RecognizerModel`]; [`RecognizerModel::recognize`] runs offline and [`OnlineRecognizer`]
//! online, on the same code. No I/O; deterministic.

pub mod classifier;
pub mod combine;
pub mod model;
pub mod novelty;
pub mod pool;
pub mod postprocess;
pub mod recognizer;
pub mod scoring;
pub mod search;
pub mod task;

#[cfg(test)]
mod test_support;

pub use classifier::{ScoreKind, SkillClassifier};
pub use model::{
    ModelFile, ModelHeader, RecognizerModel, RecognizerParams, SearchMode, TrainError, TrainStep,
    TrainingSet,
};
pub use novelty::{NoveltyModel, NoveltyParams};
pub use recognizer::{OnlineEvent, OnlineRecognizer, Recognition, expand};
pub use skillseg_features::{FeatureGroup, FeatureSet};
pub use task::{Stage, TaskProgram, TaskSegment};
