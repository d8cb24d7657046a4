//! Combined symbolic and data-driven skill recognition (paper §2.4-2.5).
//!
//! The pieces are kept apart the way the paper's pipeline is drawn (Fig. 3): the [`pool`] of
//! candidate segments, what a candidate [`scoring`] is worth, how candidates are [`search`]ed,
//! and the [`postprocess`]ing that folds short segments. [`RecognizerParams::fit`] trains a
//! [`RecognizerModel`]; [`RecognizerModel::recognize`] runs offline and [`OnlineRecognizer`]
//! online, on the same code. A model file keeps its training set and lineage ([`adapt`]), so
//! [`RecognizerParams::adapt`] can retrain it with a teacher's demonstrations. No I/O;
//! deterministic.

pub mod adapt;
pub mod classifier;
pub mod combination;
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

pub use adapt::{
    AdaptError, Adaptation, Adapted, AddedDemonstration, ExampleWeights, HeldOutCheck,
    HeldOutSimulation, Lineage, ModelReference, StoredTrainingSet, WeightedTrainingSet,
};
pub use classifier::{ScoreKind, SkillClassifier};
pub use combination::Combination;
pub use model::{
    ModelFile, ModelHeader, RecognizerModel, RecognizerParams, SearchMode, TrainError, TrainStep,
    TrainingSet,
};
pub use novelty::{NoveltyModel, NoveltyParams};
pub use recognizer::{OnlineEvent, OnlineRecognizer, Recognition, expand};
pub use skillseg_features::{FeatureGroup, FeatureSet, MAX_TEACHING_SPEED};
pub use skillseg_symbolic::SymbolicParams;
pub use task::{Stage, TaskProgram, TaskSegment};
