//! The data model of skillseg: what a robot records while a person teaches it by hand.
//!
//! A [`Sample`] is the paper's measurement `m = [p, o, f, q, g, h]` with a timestamp; a
//! [`Demonstration`] is a time-ordered sequence of samples with metadata and optional per-sample
//! ground-truth [`Skill`] labels; a [`Segment`] is a labelled half-open time interval.
//!
//! This crate does no I/O and has no runtime dependencies beyond `nalgebra` and `serde`: file
//! formats, simulation and user interfaces live in the crates above it.

mod demonstration;
mod gripper;
mod sample;
mod segment;
mod skill;
mod summary;

pub use demonstration::{DemoMeta, Demonstration, DemonstrationError};
pub use gripper::{GripperThresholds, derive_gripper_states};
pub use sample::{GripperState, InvalidGripperState, Sample};
pub use segment::{LabelRun, Segment, label_runs, runs_to_segments};
pub use skill::{Skill, UnknownSkill};
pub use summary::{
    DemoSummary, GripperStateCounts, RunSummary, SummaryBuilder, Timing, ValueRange, WrenchRanges,
};

/// Re-exported so downstream crates use the same linear-algebra types as the data model.
pub use nalgebra;
