//! Online recognition from Python: push one sample at a time, get what it changed.

use crate::message;
use crate::task::{Segment, TaskProgram};
use pyo3::prelude::*;
use pyo3::types::PyList;
use skillseg_core::nalgebra::{Quaternion, Vector3};
use skillseg_core::{GripperState, Sample};
use skillseg_io::ReadErrorKind;
use skillseg_recognize::{OnlineEvent, RecognizerModel};
use std::sync::Arc;

/// What one pushed sample (or `finish()`) changed in the task representation, as the
/// recogniser's `OnlineEvent`s: match on `Event.Finalized` and the other variants.
#[pyclass(module = "skillseg", frozen)]
pub enum Event {
    /// The sample was rejected and ignored (`index` counts every pushed sample); recognition
    /// goes on with the next one.
    Rejected {
        /// Position of the sample among everything pushed, 0-based.
        index: usize,
        /// Why.
        reason: String,
    },
    /// A contact is open and the window SVM currently sees `label` in it (Fig. 4, yellow).
    Predicting {
        /// First sample of the contact.
        start_index: usize,
        /// Its time, seconds.
        start_time: f64,
        /// The window SVM's current label.
        label: String,
    },
    /// The fingers started moving: a gripper skill is under way.
    GripperMoving {
        /// First moving sample.
        start_index: usize,
        /// Its time, seconds.
        start_time: f64,
    },
    /// A part is finished and recognised preliminarily (Fig. 4, green).
    Preliminary {
        /// `move`, or the segment classifier's best contact skill.
        label: String,
        /// First sample.
        start_index: usize,
        /// One past the last sample.
        end_index: usize,
        /// Time of the first sample, seconds.
        start: f64,
        /// Time just after the last sample, seconds.
        end: f64,
    },
    /// The time step before sample `index` is a sensor dropout (more than ten typical
    /// periods); features restart after it.
    Dropout {
        /// The first sample after the gap.
        index: usize,
        /// The gap, seconds.
        gap_s: f64,
        /// The typical sample period before it, seconds.
        period_s: f64,
    },
    /// Segments became final (Fig. 4, turquoise): they will not change.
    Finalized {
        /// The new final segments, in order.
        segments: Py<PyList>,
    },
}

/// The online recogniser (the paper's Algorithm 3): push samples as they arrive; the final
/// segments it reports are those offline recognition finds.
#[pyclass(module = "skillseg")]
pub struct OnlineRecognizer {
    inner: skillseg_recognize::OnlineRecognizer,
}

impl OnlineRecognizer {
    pub(crate) fn new(model: Arc<RecognizerModel>) -> OnlineRecognizer {
        OnlineRecognizer {
            inner: skillseg_recognize::OnlineRecognizer::new(model),
        }
    }

    /// The Python events of the recogniser's events.
    fn events(&self, py: Python<'_>, events: &[OnlineEvent]) -> PyResult<Vec<Event>> {
        events
            .iter()
            .map(|event| {
                Ok(match event {
                    OnlineEvent::Rejected {
                        input_index,
                        reason,
                    } => Event::Rejected {
                        index: *input_index,
                        reason: reason.to_string(),
                    },
                    OnlineEvent::Predicting {
                        start,
                        start_time,
                        label,
                    } => Event::Predicting {
                        start_index: *start,
                        start_time: *start_time,
                        label: label.name().to_owned(),
                    },
                    OnlineEvent::GripperMoving { start, start_time } => Event::GripperMoving {
                        start_index: *start,
                        start_time: *start_time,
                    },
                    OnlineEvent::Preliminary {
                        label,
                        start,
                        end,
                        start_time,
                        end_time,
                    } => Event::Preliminary {
                        label: label.name().to_owned(),
                        start_index: *start,
                        end_index: *end,
                        start: *start_time,
                        end: *end_time,
                    },
                    OnlineEvent::Dropout {
                        index,
                        gap_s,
                        period_s,
                    } => Event::Dropout {
                        index: *index,
                        gap_s: *gap_s,
                        period_s: *period_s,
                    },
                    OnlineEvent::Finalized { first, count } => {
                        let segments =
                            self.inner.finalized()[*first..first + count]
                                .iter()
                                .map(|segment| Segment {
                                    inner: segment.clone(),
                                });
                        Event::Finalized {
                            segments: PyList::new(py, segments)?.unbind(),
                        }
                    }
                })
            })
            .collect()
    }
}

#[pymethods]
impl OnlineRecognizer {
    /// Feeds one sample: time (s), position (3, m), orientation (4, unit quaternion
    /// `[w, x, y, z]`), force and torque (3 each, sensor frame), gripper width (m) and gripper
    /// state (-1 no object, 0 fingers moving, 1 object held). Returns the events it caused; a
    /// sample the recogniser cannot use (NaN, time not after the last) gives an
    /// `Event.Rejected` and is ignored.
    #[allow(clippy::too_many_arguments)]
    fn push(
        &mut self,
        py: Python<'_>,
        time: f64,
        position: [f64; 3],
        orientation: [f64; 4],
        force: [f64; 3],
        torque: [f64; 3],
        gripper_width: f64,
        gripper_state: i64,
    ) -> PyResult<Vec<Event>> {
        let gripper_state = GripperState::from_code(gripper_state).map_err(|_| {
            message(format!(
                "gripper_state: {}",
                ReadErrorKind::GripperState(gripper_state.to_string())
            ))
        })?;
        let [w, x, y, z] = orientation;
        let sample = Sample {
            time,
            position: Vector3::from(position),
            orientation: Quaternion::new(w, x, y, z),
            force: Vector3::from(force),
            torque: Vector3::from(torque),
            gripper_width,
            gripper_state,
        };
        let events = self.inner.push(&sample).to_vec();
        self.events(py, &events)
    }

    /// Ends the demonstration: everything not yet final is combined and becomes final.
    fn finish(&mut self, py: Python<'_>) -> PyResult<Vec<Event>> {
        let inner = &mut self.inner;
        let events = py.detach(|| inner.finish().to_vec());
        self.events(py, &events)
    }

    /// The current task representation: final, then preliminary segments, then the open
    /// contact being predicted, if any.
    fn task(&self) -> TaskProgram {
        TaskProgram {
            inner: self.inner.task(),
        }
    }

    /// The final segments so far (since the last `take_finalized()`), in order.
    #[getter]
    fn finalized(&self) -> Vec<Segment> {
        self.inner
            .finalized()
            .iter()
            .map(|segment| Segment {
                inner: segment.clone(),
            })
            .collect()
    }

    /// Moves the final segments out, so a long session does not accumulate them.
    fn take_finalized(&mut self) -> Vec<Segment> {
        self.inner
            .take_finalized()
            .into_iter()
            .map(|inner| Segment { inner })
            .collect()
    }

    /// Number of samples accepted so far.
    #[getter]
    fn accepted(&self) -> usize {
        self.inner.accepted()
    }

    /// Number of samples held for parts that are not final yet.
    #[getter]
    fn buffered(&self) -> usize {
        self.inner.buffered()
    }

    /// Starts a new demonstration with the same model.
    fn reset(&mut self) {
        self.inner.reset();
    }
}
