//! Symbolic skill recognition (paper §2.2, Algorithm 1, Fig. 2 top): per-sample predicates,
//! logic skills with IDLE / ACTIVE / DONE, and a push-style online recogniser whose offline use
//! ([`recognize`]) is the same code.
//!
//! The output is the paper's segmentation lines and labels: contiguous [`SymbolicSegment`]s of
//! `move`, the abstract `contact` and the gripper skills `pick`, `place`, `open_gripper`,
//! `close_gripper`, covering every sample exactly once.
//!
//! How contact is measured — deviation from a tracked empty-gripper baseline in the base frame,
//! with a held object's weight excused, hysteresis, debouncing, and onset/end refinement to
//! where the wrench left and regained its baseline — is described in the `baseline` and
//! `contact` modules; the gripper skills in `gripper`; the logic-skill state machine on
//! [`SymbolicRecognizer`].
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
pub use params::{ParamError, SymbolicParams};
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
