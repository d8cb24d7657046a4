//! Symbolic skill recognition (paper §2.2, Algorithm 1, Fig. 2 top): per-sample predicates,
//! logic skills with IDLE / ACTIVE / DONE, and a push-style online recogniser whose offline use
//! ([`recognize`]) is the same code.
//!
//! The output is the paper's segmentation lines and labels: contiguous [`SymbolicSegment`]s of
//! `move`, the abstract `contact` and the gripper skills `pick`, `place`, `open_gripper`,
//! `close_gripper`, covering every sample exactly once.
//!
//! # Design
//!
//! * **Contact level.** Contact is measured as the deviation of the wrench from a baseline, in
//!   units of the thresholds: `max(|Δf| / 5 N, |Δτ| / 2 Nm)`, on the wrench low-passed with a
//!   10 ms time constant (`wrench_smoothing_s`), so that a threshold crossing means the same at
//!   50 Hz and at 1 kHz, where ten or twenty times as many noisy samples could cross it. The baseline is the empty
//!   gripper's wrench — force in the base frame (where gravity is constant whatever the
//!   orientation), torque in the sensor frame (where the sensor's bias lives) — acquired as a
//!   median over the first 0.2 s and then following slow drift with a 5 s exponential average,
//!   only while the wrench is quiet (level below the onset band), no contact is open and the
//!   fingers are at rest. A slowly rising press leaves the quiet band long before the threshold
//!   and freezes the baseline, so it is not absorbed. A level that sits off the baseline but
//!   below contact for 5 s moves the baseline there (a sensor offset after a heavy load).
//! * **Held objects.** The baseline is never re-tared for a held object: after a pick, a force of
//!   up to `max_payload_n` (5 N ≈ 0.5 kg) along the weight's direction is attributed to the
//!   object. Its weight appears at lift-off, whenever that is, and inertia on top of it stays
//!   below the release level; a press with the object is then the table's push beyond the
//!   object's weight, and setting the object down gently reads as nothing, where a re-tared
//!   baseline would read the whole weight as a push. A recording that starts holding an object
//!   has the object in its baseline; after that object is placed the baseline is acquired
//!   afresh.
//! * **Edges.** ContactRisingEdge: the level exceeds 1 and stays above the release level
//!   `1 − hysteresis` for `debounce_s` — a single-sample spike never qualifies, and noise around
//!   the threshold cannot end the candidate. ContactFallingEdge: below the release level and
//!   never back above 1 for `debounce_s`.
//! * **Onset refinement.** A confirmed contact starts where the level last rose above the onset
//!   band (`onset_level` × threshold, 0.75 N / 0.3 Nm), found by walking back from the threshold
//!   crossing through a fixed ring of recent levels (at most `max_refine_s`, never into the
//!   previous segment), and ends where it first returns to the band, waiting at most
//!   `max_refine_s` for that before falling back to the release crossing.
//! * **Gripper skills** from the gripper status: the run of `Moving` samples between a pre- and a
//!   post-state; `pick` when it ends holding (a re-grasp `Holding → Holding` too), `place` from
//!   `Holding` to `NoObject`, and between `NoObject` states `open_gripper` or `close_gripper` by
//!   the width's direction.
//!
//! The `baseline`, `contact` and `gripper` modules document the details; the logic-skill state
//! machine is on [`SymbolicRecognizer`].
//!
//! Pure and deterministic: no I/O, no clock, no randomness.
//!
//! ```
//! use skillseg_core::nalgebra::{Quaternion, Vector3};
//! use skillseg_core::{GripperState, Sample, Skill};
//! use skillseg_symbolic::{SymbolicEvent, SymbolicParams, SymbolicRecognizer};
//!
//! // 1 s of free motion, then a 10 N push, at 100 Hz.
//! let samples: Vec<Sample> = (0..200)
//!     .map(|i| Sample {
//!         time: i as f64 * 0.01,
//!         position: Vector3::zeros(),
//!         orientation: Quaternion::identity(),
//!         force: Vector3::new(0.0, 0.0, if i < 100 { 0.0 } else { 10.0 }),
//!         torque: Vector3::zeros(),
//!         gripper_width: 0.085,
//!         gripper_state: GripperState::NoObject,
//!     })
//!     .collect();
//! let mut recognizer = SymbolicRecognizer::new(SymbolicParams::default())?;
//! let mut done = Vec::new();
//! for sample in &samples {
//!     for event in &recognizer.push(sample)? {
//!         match event {
//!             SymbolicEvent::ContactStarted { start, .. } => assert_eq!(*start, 100),
//!             SymbolicEvent::SkillDone(segment) => done.push(segment.skill),
//!             SymbolicEvent::GripperStarted { .. } => {}
//!         }
//!     }
//! }
//! for event in &recognizer.finish() {
//!     if let SymbolicEvent::SkillDone(segment) = event {
//!         done.push(segment.skill);
//!     }
//! }
//! assert_eq!(done, [Skill::Move, Skill::Contact]);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod baseline;
mod contact;
mod events;
mod gripper;
mod params;
mod recognizer;

pub use events::{Events, MAX_EVENTS_PER_SAMPLE, SymbolicEvent, SymbolicSegment};
pub use params::{
    LIGHT_CONTACT_THRESHOLD_N, MAX_MEASURED_PAYLOAD_N, NoiseFloor, PAYLOAD_SETTLE_S, ParamError,
    SymbolicParams,
};
pub use recognizer::{Predicates, SymbolicRecognizer};

use skillseg_core::Sample;
use std::fmt;

/// A sample the recogniser cannot use.
#[derive(Clone, Debug, PartialEq)]
pub enum InputError {
    /// Sample `index` is not later than the one before it.
    TimeNotIncreasing {
        /// Index of the offending sample.
        index: usize,
        /// Its timestamp.
        time: f64,
        /// The previous sample's timestamp.
        previous: f64,
    },
    /// A value of sample `index` is NaN or infinite.
    NonFinite {
        /// Index of the offending sample.
        index: usize,
    },
    /// The orientation quaternion of sample `index` has (nearly) zero length.
    ZeroOrientation {
        /// Index of the offending sample.
        index: usize,
    },
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            InputError::TimeNotIncreasing {
                index,
                time,
                previous,
            } => write!(
                f,
                "sample {index}: time {time} is not after the previous sample's time {previous}"
            ),
            InputError::NonFinite { index } => {
                write!(f, "sample {index}: a value is NaN or infinite")
            }
            InputError::ZeroOrientation { index } => {
                write!(
                    f,
                    "sample {index}: the orientation quaternion has zero length"
                )
            }
        }
    }
}

impl std::error::Error for InputError {}

/// Why [`recognize`] failed.
#[derive(Clone, Debug, PartialEq)]
pub enum SymbolicError {
    /// The parameters are unusable.
    Params(ParamError),
    /// A sample is unusable.
    Input(InputError),
}

impl fmt::Display for SymbolicError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SymbolicError::Params(err) => err.fmt(f),
            SymbolicError::Input(err) => err.fmt(f),
        }
    }
}

impl std::error::Error for SymbolicError {}

impl From<ParamError> for SymbolicError {
    fn from(err: ParamError) -> Self {
        SymbolicError::Params(err)
    }
}

impl From<InputError> for SymbolicError {
    fn from(err: InputError) -> Self {
        SymbolicError::Input(err)
    }
}

/// Offline symbolic recognition: pushes every sample through a [`SymbolicRecognizer`] and
/// collects the DONE segments, so online and offline results cannot differ. The segments are
/// contiguous and cover every sample exactly once (none for no samples).
pub fn recognize(
    samples: &[Sample],
    params: &SymbolicParams,
) -> Result<Vec<SymbolicSegment>, SymbolicError> {
    let mut recognizer = SymbolicRecognizer::new(params.clone())?;
    let mut segments = Vec::new();
    let mut collect = |events: &Events| {
        segments.extend(events.iter().filter_map(|event| match event {
            SymbolicEvent::SkillDone(segment) => Some(*segment),
            _ => None,
        }));
    };
    for sample in samples {
        collect(&recognizer.push(sample)?);
    }
    collect(&recognizer.finish());
    Ok(segments)
}
