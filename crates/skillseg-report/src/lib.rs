//! Evaluation of skillseg recognisers the way the paper measures them (§3, §4.2-4.3).
//!
//! - [`FileEvaluation`] runs a model on one labelled demonstration and scores the symbolic
//!   (1a), window (1b) and combined (4) recognisers, plus the time-line representation of \[51\];
//!   [`Totals`] sums one recogniser over many files. Every metric comes from `skillseg-eval`.
//! - [`assign_folds`] makes the cross-validation folds by whole files, optionally by user;
//!   [`cross_validate`] trains and tests in every fold.
//! - [`confusion_svg`] and [`comparison_svg`] draw Fig. 5 and Fig. 7 (with the time-line).
//! - [`adaptation`] guards an adaptation with held-out demonstrations and measures the k-shot
//!   curve of adapting with k labelled real recordings.
//! - [`tables`] formats the results as Markdown, shared by the CLI and the report.
//! - [`write_report`] reproduces the experiments on simulated teachers and the real HIRO
//!   recordings and writes `report.md` with its figures.
//!
//! - The report's transfer section (leave one setup family out, the feature ablation, real
//!   recordings under sim-only models of several seeds) is built by [`transfer_section`].
//!
//! Progress is reported through callbacks; the library draws no progress bars.

pub mod adaptation;
mod cv;
mod evaluation;
mod figures;
mod report;
pub mod tables;
mod transfer;

pub use cv::{FoldResult, assign_folds, cross_validate};
pub use evaluation::{EvalSettings, FileEvaluation, Recogniser, Totals, UncertaintyCounts};
pub use figures::{ComparisonRow, comparison_svg, confusion_svg, segments_of};
pub use report::{
    DEFAULT_MODEL_SIMULATED_USERS, HELD_OUT_USERS, ModelChoice, RealFileResult, ReportOutcome,
    ReportSettings, TargetResult, default_model_training_users, paper_faithful_params,
    real_file_result, write_report,
};
pub use transfer::{GroupedDemo, TransferInputs, TransferOutcome, ablation_sets, transfer_section};

use thiserror::Error;

/// Why an evaluation or report failed.
#[derive(Debug, Error)]
pub enum ReportError {
    /// A file without ground-truth labels cannot be scored.
    #[error("{0}: evaluation needs labels")]
    Unlabelled(String),
    /// The recogniser rejected the input.
    #[error("recognition failed: {0}")]
    Recognition(String),
    /// Folds cannot be made as asked.
    #[error("{0}")]
    Folds(String),
    /// A figure could not be drawn.
    #[error("cannot draw a figure: {0}")]
    Figure(String),
    /// Simulation failed.
    #[error("simulation failed: {0}")]
    Simulation(#[from] skillseg_sim::SimError),
    /// Training failed.
    #[error("training failed: {0}")]
    Training(#[from] skillseg_recognize::TrainError),
    /// Reading or writing a file failed.
    #[error("{0}")]
    File(String),
    /// A model could not be adapted (no training set, unusable labels).
    #[error("{0}")]
    Adapt(String),
}
