//! Combined symbolic and data-driven skill recognition (paper §2.4-2.5).
//!
//! The pieces are kept apart the way the paper's pipeline is drawn (Fig. 3): the [`pool`] of
//! candidate segments, what a candidate [`scoring`] is worth, how candidates are [`search`]ed,
//! and the [`postprocess`]ing that folds short segments. No I/O; deterministic.

pub mod pool;
pub mod postprocess;
pub mod scoring;
pub mod search;
pub mod task;
