use skillseg_core::{LabelRun, Segment, Skill};
use std::ops::{Deref, Range};

/// A finished (DONE) logic skill: a segment of consecutive samples `[start, end)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SymbolicSegment {
    /// `move`, the abstract `contact`, or a gripper skill.
    pub skill: Skill,
    /// Index of the first sample.
    pub start: usize,
    /// Index of the first sample after the segment.
    pub end: usize,
    /// Time of the first sample, seconds.
    pub start_time: f64,
    /// Time of sample `end`; for a segment that runs to the end of the data, the last sample's
    /// time plus the last time step.
    pub end_time: f64,
}

impl SymbolicSegment {
    /// The sample indices of the segment.
    pub fn range(&self) -> Range<usize> {
        self.start..self.end
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.end - self.start
    }

    /// Whether the segment holds no sample (never true for an emitted segment).
    pub fn is_empty(&self) -> bool {
        self.end == self.start
    }

    /// The segment as a labelled time interval.
    pub fn to_segment(&self) -> Segment {
        Segment {
            label: self.skill,
            start: self.start_time,
            end: self.end_time,
        }
    }

    /// The segment as a run of sample indices.
    pub fn to_label_run(&self) -> LabelRun {
        LabelRun {
            label: self.skill,
            range: self.range(),
        }
    }
}

/// What a pushed sample revealed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SymbolicEvent {
    /// ContactRisingEdge: a contact is confirmed at sample `confirmed_at`; it started at sample
    /// `start` (the refined onset, earlier). Its contact skill can now be predicted (the
    /// "predicting" stage of the online display); it ends with a `SkillDone` of `contact`.
    ContactStarted {
        /// Index of the contact's first sample.
        start: usize,
        /// Time of the contact's first sample, seconds.
        start_time: f64,
        /// Index of the sample at which the contact was confirmed.
        confirmed_at: usize,
    },
    /// The fingers started moving at sample `index`: a gripper skill is ACTIVE; which one is
    /// known when it ends with a `SkillDone`.
    GripperStarted {
        /// Index of the first moving sample.
        index: usize,
        /// Its time, seconds.
        time: f64,
    },
    /// A logic skill is DONE. Segments are reported in order, each starting where the previous
    /// one ended, so together they tile the samples.
    SkillDone(SymbolicSegment),
}

/// Most events one sample can cause: closing segments and opening another (move done and
/// contact started; an ending contact and the move after it done and gripper started; gripper
/// done and, with zero debounce, contact started).
pub const MAX_EVENTS_PER_SAMPLE: usize = 3;

/// The events of one sample, in order: a fixed-capacity list, so pushing allocates nothing.
/// Dereferences to a slice.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Events {
    items: [SymbolicEvent; MAX_EVENTS_PER_SAMPLE],
    len: usize,
}

impl Events {
    pub(crate) fn new() -> Self {
        // The filler is never visible: only `items[..len]` is.
        let filler = SymbolicEvent::GripperStarted {
            index: 0,
            time: 0.0,
        };
        Events {
            items: [filler; MAX_EVENTS_PER_SAMPLE],
            len: 0,
        }
    }

    /// Appends an event. The state machine emits at most [`MAX_EVENTS_PER_SAMPLE`] per sample;
    /// the capacity check only keeps a broken invariant from indexing out of bounds.
    pub(crate) fn push(&mut self, event: SymbolicEvent) {
        if let Some(slot) = self.items.get_mut(self.len) {
            *slot = event;
            self.len += 1;
        }
    }
}

impl Deref for Events {
    type Target = [SymbolicEvent];

    fn deref(&self) -> &[SymbolicEvent] {
        &self.items[..self.len]
    }
}

impl<'a> IntoIterator for &'a Events {
    type Item = &'a SymbolicEvent;
    type IntoIter = std::slice::Iter<'a, SymbolicEvent>;

    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}
