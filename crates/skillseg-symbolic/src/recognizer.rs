//! The push-style symbolic recogniser: Algorithm 1 of the paper as a state machine over samples
//! (documented on [`SymbolicRecognizer`]).

use crate::InputError;
use crate::baseline::{Wrench, WrenchBaseline, WrenchFilter};
use crate::contact::{ContactDetector, ContactEdge, History, Mark};
use crate::events::{Events, SymbolicEvent, SymbolicSegment};
use crate::gripper::{self, GripperChange, GripperTracker};
use crate::{ParamError, SymbolicParams};
use skillseg_core::{GripperState, Sample, Skill};

/// A quaternion shorter than this denotes no rotation at all (recorded ones are within rounding
/// of unit length).
const MIN_QUATERNION_NORM: f64 = 1e-3;

/// The values of the predicates at the last pushed sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Predicates {
    /// HoldingObject: the gripper status is `Holding`.
    pub holding_object: bool,
    /// GripperOpen: the fingers hold nothing and are apart (wider than the closed width).
    pub gripper_open: bool,
    /// The fingers are moving (status `Moving`).
    pub gripper_moving: bool,
    /// The wrench's deviation from its baseline in units of the thresholds (1 = at the force or
    /// torque threshold); `None` while the baseline is being acquired or the fingers move.
    pub contact_level: Option<f64>,
    /// A confirmed contact is open.
    pub in_contact: bool,
    /// ContactRisingEdge was confirmed at this sample.
    pub contact_rising_edge: bool,
    /// ContactFallingEdge was confirmed at this sample (including a contact cut short by the
    /// fingers starting to move).
    pub contact_falling_edge: bool,
}

/// The ACTIVE logic skill of the output.
#[derive(Clone, Copy, Debug, PartialEq)]
enum ActiveSkill {
    Move {
        start: Mark,
    },
    Contact {
        start: Mark,
    },
    /// The contact's wrench is back at its baseline since `end`; a new contact within the merge
    /// gap continues it, otherwise it is DONE at `end`.
    ContactEnding {
        start: Mark,
        end: Mark,
    },
    Gripper,
}

/// The online symbolic recogniser. Feed it samples in time order with [`push`], and call
/// [`finish`] at the end of the data. All buffers are allocated by [`new`]; `push` allocates
/// nothing.
///
/// Every sample, the predicates are evaluated (HoldingObject, GripperOpen, gripper moving, and
/// the debounced contact edges), then the logic skills are updated. Exactly one logic skill is
/// ACTIVE in the output at any time; a skill that becomes DONE is reported with its final
/// `[start, end)` range:
///
/// * `contact` — pre: ContactRisingEdge (starting at the refined onset); post: ContactFallingEdge
///   (ending where the wrench is back at its baseline) **or the fingers start moving**. A gripper
///   skill that begins during a contact is the first to satisfy its pre-condition and overrides
///   the contact (the ground-truth convention too): a press that ends because the gripper opens
///   comes out as `contact` directly followed by `place` (paper §4.2.2). A new rising edge
///   within `merge_gap_s` of the falling edge continues the same contact, as one interaction
///   (taps in a row, a peg-in-hole search with moments without wall contact), so a contact is
///   reported DONE once that gap has passed (or the fingers move, or the data ends).
/// * gripper skills — ACTIVE while the fingers move; which one is DONE follows from the pre- and
///   post-state of the gripper status (see `gripper`). Contact is not evaluated and the baseline
///   is not tracked while the fingers move.
/// * `move` — pre: any other logic skill's post-condition; post: any other's pre-condition. It
///   fills every gap, so the segments tile the samples.
///
/// [`push`]: SymbolicRecognizer::push
/// [`finish`]: SymbolicRecognizer::finish
/// [`new`]: SymbolicRecognizer::new
#[derive(Clone, Debug)]
pub struct SymbolicRecognizer {
    params: SymbolicParams,
    baseline: WrenchBaseline,
    wrench_filter: WrenchFilter,
    history: History,
    contact: ContactDetector,
    gripper: GripperTracker,
    active: Option<ActiveSkill>,
    next_index: usize,
    /// No onset may be moved back before this sample (the last baseline jump).
    refine_floor: usize,
    last_time: Option<f64>,
    last_step: f64,
    predicates: Predicates,
}

impl SymbolicRecognizer {
    /// A recogniser for one stream of samples, after checking the parameters.
    pub fn new(params: SymbolicParams) -> Result<Self, ParamError> {
        params.check()?;
        Ok(SymbolicRecognizer {
            baseline: WrenchBaseline::new(&params),
            wrench_filter: WrenchFilter::default(),
            history: History::new(params.history_capacity()),
            contact: ContactDetector::new(),
            gripper: GripperTracker::default(),
            active: None,
            next_index: 0,
            refine_floor: 0,
            last_time: None,
            last_step: 0.0,
            predicates: Predicates::default(),
            params,
        })
    }

    /// The parameters in use.
    pub fn params(&self) -> &SymbolicParams {
        &self.params
    }

    /// The predicates at the last pushed sample.
    pub fn predicates(&self) -> &Predicates {
        &self.predicates
    }

    /// Number of samples pushed since the start (or the last [`finish`](Self::finish)).
    pub fn samples_seen(&self) -> usize {
        self.next_index
    }

    /// Feeds the next sample. Its index is the number of samples accepted before it. A sample
    /// with a non-finite value, a zero orientation quaternion, or a time not later than the
    /// previous one is rejected with an error naming its index and leaves the recogniser
    /// unchanged.
    pub fn push(&mut self, sample: &Sample) -> Result<Events, InputError> {
        let index = self.next_index;
        if !is_finite(sample) {
            return Err(InputError::NonFinite { index });
        }
        if sample.orientation.norm() < MIN_QUATERNION_NORM {
            return Err(InputError::ZeroOrientation { index });
        }
        if let Some(previous) = self.last_time
            && sample.time <= previous
        {
            return Err(InputError::TimeNotIncreasing {
                index,
                time: sample.time,
                previous,
            });
        }
        let step = self
            .last_time
            .map_or(0.0, |previous| sample.time - previous);
        let now = Mark {
            index,
            time: sample.time,
        };
        self.next_index += 1;
        self.last_time = Some(sample.time);
        self.last_step = step;

        let mut events = Events::new();
        let closed_width = self.params.closed_width_m;
        let moving = sample.gripper_state == GripperState::Moving;
        self.predicates = Predicates {
            holding_object: sample.gripper_state == GripperState::Holding,
            gripper_open: gripper::gripper_open(
                sample.gripper_state,
                sample.gripper_width,
                closed_width,
            ),
            gripper_moving: moving,
            ..Predicates::default()
        };
        if self.active.is_none() && !moving {
            self.active = Some(ActiveSkill::Move { start: now });
        }

        match self.gripper.step(sample, now, closed_width) {
            Some(GripperChange::Started) => {
                self.predicates.contact_falling_edge = self.contact.in_contact();
                self.close_active(now, &mut events);
                self.contact.reset();
                self.active = Some(ActiveSkill::Gripper);
                events.push(SymbolicEvent::GripperStarted {
                    index,
                    time: sample.time,
                });
            }
            Some(GripperChange::Finished { skill, start }) => {
                events.push(done(skill, start, now));
                self.active = Some(ActiveSkill::Move { start: now });
                match skill {
                    Skill::Pick => self.baseline.on_pick(),
                    Skill::Place => self.baseline.on_place(),
                    _ => {}
                }
            }
            None => {}
        }

        let raw = Wrench {
            force_base: sample.force_in_base(),
            torque_sensor: sample.torque,
        };
        let wrench = self
            .wrench_filter
            .push(raw, step, self.params.wrench_smoothing_s);
        let deviation = if moving {
            self.baseline.interrupt_offset();
            None
        } else if self.baseline.is_acquiring() {
            self.baseline.acquire(sample, &wrench, &self.params);
            None
        } else {
            self.baseline.weigh_payload(sample, &wrench, &self.params);
            Some(self.baseline.deviation(sample, &wrench, &self.params))
        };
        // Samples without a level cannot belong to a refined onset.
        self.history
            .push(deviation.map_or(0.0, |d| d.level), sample.time);
        if let Some(deviation) = deviation {
            self.predicates.contact_level = Some(deviation.level);
            self.update_contact(now, deviation.level, &mut events);
            if !self.contact.is_idle() {
                self.baseline.interrupt_offset();
            } else {
                self.baseline
                    .note_free_motion(&deviation, step, &self.params);
                if deviation.level < self.params.onset_level {
                    self.baseline.track(&deviation, step, &self.params);
                } else if self
                    .baseline
                    .note_offset(&deviation, sample.time, &self.params)
                {
                    // Levels before the jump were measured against the old baseline.
                    self.refine_floor = now.index + 1;
                }
            }
        }
        self.predicates.in_contact = self.contact.in_contact();
        Ok(events)
    }

    fn update_contact(&mut self, now: Mark, level: f64, events: &mut Events) {
        if let Some(ActiveSkill::ContactEnding { end, .. }) = self.active
            && now.time - end.time >= self.params.merge_gap_s
        {
            self.close_active(end, events);
            self.active = Some(ActiveSkill::Move { start: end });
        }
        let floor = match self.active {
            Some(ActiveSkill::Move { start }) => start.index.max(self.refine_floor),
            Some(ActiveSkill::ContactEnding { end, .. }) => end.index,
            _ => now.index,
        };
        match self.contact.step(
            now,
            level,
            self.baseline.trigger_level(&self.params),
            floor,
            &self.history,
            &self.params,
        ) {
            Some(ContactEdge::Rising { start }) => {
                self.predicates.contact_rising_edge = true;
                if let Some(ActiveSkill::ContactEnding { start, .. }) = self.active {
                    // Within the merge gap: the same interaction goes on.
                    self.active = Some(ActiveSkill::Contact { start });
                    return;
                }
                self.close_active(start, events);
                self.active = Some(ActiveSkill::Contact { start });
                events.push(SymbolicEvent::ContactStarted {
                    start: start.index,
                    start_time: start.time,
                    confirmed_at: now.index,
                });
            }
            Some(ContactEdge::Falling { end }) => {
                self.predicates.contact_falling_edge = true;
                if let Some(ActiveSkill::Contact { start }) = self.active {
                    self.active = Some(ActiveSkill::ContactEnding { start, end });
                    if self.params.merge_gap_s <= 0.0 {
                        self.close_active(end, events);
                        self.active = Some(ActiveSkill::Move { start: end });
                    }
                }
            }
            None => {}
        }
    }

    /// Reports the ACTIVE move or contact as DONE, ending at `end` (a move that would be empty
    /// is not reported); an ending contact is DONE at its own end and the move after it at
    /// `end`. A gripper skill is closed by its own post-condition instead.
    fn close_active(&mut self, end: Mark, events: &mut Events) {
        match self.active {
            Some(ActiveSkill::Move { start }) if start.index < end.index => {
                events.push(done(Skill::Move, start, end));
            }
            Some(ActiveSkill::Contact { start }) => {
                events.push(done(Skill::Contact, start, end));
            }
            Some(ActiveSkill::ContactEnding {
                start,
                end: contact_end,
            }) => {
                events.push(done(Skill::Contact, start, contact_end));
                if contact_end.index < end.index {
                    events.push(done(Skill::Move, contact_end, end));
                }
            }
            _ => {}
        }
    }

    /// Ends the data: reports the skills still ACTIVE as DONE, up to the last sample (the end
    /// time is the last sample's time plus the last time step), and resets the recogniser for a
    /// new recording.
    pub fn finish(&mut self) -> Events {
        let mut events = Events::new();
        if let Some(last_time) = self.last_time {
            let end = Mark {
                index: self.next_index,
                time: last_time + self.last_step,
            };
            match self.active {
                Some(ActiveSkill::Contact { .. }) => {
                    let contact_end = self.contact.end_at_finish(end);
                    self.close_active(contact_end, &mut events);
                    self.active = Some(ActiveSkill::Move { start: contact_end });
                    self.close_active(end, &mut events);
                }
                Some(ActiveSkill::Gripper) => {
                    if let Some((skill, start)) = self.gripper.finish(self.params.closed_width_m) {
                        events.push(done(skill, start, end));
                    }
                }
                Some(ActiveSkill::Move { .. } | ActiveSkill::ContactEnding { .. }) | None => {
                    self.close_active(end, &mut events)
                }
            }
        }
        self.reset();
        events
    }

    fn reset(&mut self) {
        self.baseline.reset(&self.params);
        self.wrench_filter.reset();
        self.history.reset();
        self.contact.reset();
        self.gripper = GripperTracker::default();
        self.active = None;
        self.next_index = 0;
        self.refine_floor = 0;
        self.last_time = None;
        self.last_step = 0.0;
        self.predicates = Predicates::default();
    }
}

fn done(skill: Skill, start: Mark, end: Mark) -> SymbolicEvent {
    SymbolicEvent::SkillDone(SymbolicSegment {
        skill,
        start: start.index,
        end: end.index,
        start_time: start.time,
        end_time: end.time,
    })
}

fn is_finite(sample: &Sample) -> bool {
    sample.time.is_finite()
        && sample.position.iter().all(|v| v.is_finite())
        && sample.orientation.coords.iter().all(|v| v.is_finite())
        && sample.force.iter().all(|v| v.is_finite())
        && sample.torque.iter().all(|v| v.is_finite())
        && sample.gripper_width.is_finite()
}
