//! Errors of parameter checking, training, prediction and model loading.

use thiserror::Error;

/// Everything that can go wrong in this crate; each variant says what and where.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SvmError {
    /// A hyper-parameter is out of its domain (for example `c <= 0`).
    #[error("invalid SVM parameter `{name}` = {value}: {reason}")]
    InvalidParameter {
        /// Field name in [`crate::SvmParams`] or [`crate::GridSearch`].
        name: &'static str,
        /// The offending value, formatted.
        value: String,
        /// What the value must satisfy.
        reason: &'static str,
    },
    /// The feature matrix or label vector is unusable.
    #[error("invalid training data: {0}")]
    InvalidData(String),
    /// A value that is NaN or infinite, with its position.
    #[error("non-finite feature value {value} at sample {sample}, feature {feature}")]
    NonFinite {
        /// Row index of the sample.
        sample: usize,
        /// Column index of the feature.
        feature: usize,
        /// The value itself (NaN or ±inf).
        value: f64,
    },
    /// A sample given to a fitted model has the wrong number of features.
    #[error("sample has {actual} features, the model expects {expected}")]
    DimensionMismatch {
        /// Feature count the model was trained with.
        expected: usize,
        /// Feature count of the given sample.
        actual: usize,
    },
    /// A caller-provided output buffer has the wrong length.
    #[error("output buffer `{name}` has length {actual}, expected {expected}")]
    BufferLength {
        /// Which buffer.
        name: &'static str,
        /// Required length.
        expected: usize,
        /// Given length.
        actual: usize,
    },
    /// A workspace created by a different model was passed in.
    #[error("workspace does not belong to this model (it was sized for another model)")]
    ForeignWorkspace,
    /// Probabilities were asked of a model trained without [`crate::SvmParams::probability`].
    #[error("the model was trained without probability estimates")]
    NoProbability,
    /// A deserialised model violates an internal invariant.
    #[error("corrupt SVM model: {0}")]
    CorruptModel(String),
}
