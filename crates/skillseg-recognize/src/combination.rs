//! A region's combination as a value of its own: cut out of the online recogniser's buffers
//! when the region becomes final, run wherever the caller likes, and handed back.
//!
//! Combining a region (pool, scores, search, task segments) costs time in proportion to the
//! region, milliseconds at 1 kHz; a control loop that pushes a sample every millisecond cannot
//! wait for it. An [`OnlineRecognizer::deferred`](crate::OnlineRecognizer::deferred) recogniser
//! therefore never combines inside `push`: it moves the region's buffers into a
//! [`Combination`] (swapping vectors, not copying the region) and goes on; the caller runs it
//! (on a worker thread, say) and returns it with
//! [`OnlineRecognizer::complete`](crate::OnlineRecognizer::complete). The ordinary recogniser
//! runs the same value at once, so both give the same segments.
//!
//! The preliminary label of a finished move or contact (Fig. 4, green) also takes time in
//! proportion to it. A deferred recogniser copies such a run out of its buffers a bounded
//! number of samples per push and then hands it out the same way, as a [`Combination`] whose
//! result is an [`OnlineEvent::Preliminary`](crate::OnlineEvent::Preliminary).

use crate::classifier::ClassifierWorkspace;
use crate::combine::Stretch;
use crate::model::RecognizerModel;
use crate::recognizer::{
    UnfinishedLabel, combine_all, extend_runs, preliminary_segments, task_segments,
};
use crate::task::{Stage, TaskSegment};
use skillseg_core::{LabelRun, Sample, Skill};
use skillseg_features::DerivedSample;
use std::ops::Range;
use std::sync::Arc;

/// The buffers a region is combined from. They travel with the [`Combination`] and come back
/// with it, so that a long session reuses their capacity instead of allocating.
#[derive(Default)]
pub(crate) struct RegionBuffers {
    /// Buffered samples from the region's start: the region, then the few samples after it
    /// that were buffered when it was cut (the region's end time reads the first of them).
    pub samples: Vec<Sample>,
    /// The unloaded reference sample of the region's start, if any (see [`task_segments`]).
    pub before: Option<Sample>,
    pub derived: Vec<DerivedSample>,
    pub contact_levels: Vec<f32>,
    /// Symbolic runs ending inside the region.
    pub symbolic: Vec<LabelRun>,
    /// Window runs from the region's start on (clipped to the region where they are used).
    pub window: Vec<LabelRun>,
    /// Scratch memory of the segment classifier, made on first use.
    pub workspace: Option<ClassifierWorkspace>,
    /// Scratch memory of the window classifier, made on first use (see
    /// [`Combination::unfinished_label`]).
    pub window_workspace: Option<ClassifierWorkspace>,
    /// Segments the recogniser is done with (preliminary ones a region's final segments
    /// replaced), and the emptied vector a combination's segments came in: left here for
    /// [`Combination::run`] to free, so that a deferred recogniser's pushes never free memory
    /// the worker allocated (a `free` into another thread's arena takes that arena's lock).
    pub discard: Vec<TaskSegment>,
    pub spent: Vec<TaskSegment>,
}

/// Final segments of later regions a region's segment vector has room for (see
/// [`Combination::run`]).
const FINAL_ROOM: usize = 64;

/// Preliminary segments [`RegionBuffers::discard`] holds without growing.
pub(crate) const DISCARD_CAPACITY: usize = 64;

impl RegionBuffers {
    /// Empties every sample buffer, keeping its capacity (and the discarded segments, for
    /// [`RegionBuffers::release`]).
    pub fn clear(&mut self) {
        self.samples.clear();
        self.before = None;
        self.derived.clear();
        self.contact_levels.clear();
        self.symbolic.clear();
        self.window.clear();
    }

    /// Frees what the recogniser discarded into these buffers, keeping `discard`'s capacity.
    fn release(&mut self) {
        self.discard.clear();
        self.spent = Vec::new();
    }
}

/// What a [`Combination`] computes.
#[derive(Clone, Debug)]
pub(crate) enum Work {
    /// The final segments of a region.
    Region,
    /// The preliminary segment of one finished symbolic run.
    Preliminary(LabelRun),
}

/// The combination of one final region (§2.4, steps 2-4 of Fig. 3) into final task segments,
/// cut out of an [`OnlineRecognizer`](crate::OnlineRecognizer). Running it is pure and
/// deterministic: where and when it runs changes nothing in the result.
pub struct Combination {
    pub(crate) model: Arc<RecognizerModel>,
    /// Which demonstration of the recogniser it belongs to (a `reset` starts a new one).
    pub(crate) epoch: u64,
    /// Its place among the recogniser's combinations: they are applied in this order.
    pub(crate) sequence: u64,
    pub(crate) work: Work,
    /// The absolute sample indices of the region (or the run) and `buffers[0]`'s.
    pub(crate) range: Range<usize>,
    /// Time just after the last sample of the range.
    pub(crate) end_time: f64,
    /// The window label a deferred recogniser was still computing (over its pushes) when it
    /// cut the region: computed here and added to the window runs, as the recogniser that
    /// computes each label at once has them at the cut.
    pub(crate) unfinished_label: Option<UnfinishedLabel>,
    pub(crate) buffers: RegionBuffers,
    /// The final segments, once run.
    pub(crate) segments: Option<Vec<TaskSegment>>,
}

impl Combination {
    /// The accepted-sample indices the combination makes final (or preliminary).
    pub fn range(&self) -> Range<usize> {
        self.range.clone()
    }

    /// Whether it makes a region final ([`OnlineEvent::Finalized`](crate::OnlineEvent)),
    /// rather than label a finished run preliminarily
    /// ([`OnlineEvent::Preliminary`](crate::OnlineEvent)).
    pub fn is_final(&self) -> bool {
        matches!(self.work, Work::Region)
    }

    /// Whether [`Combination::run`] has been called.
    pub fn is_done(&self) -> bool {
        self.segments.is_some()
    }

    /// Combines the region: the work that takes time in proportion to it. Calling it again
    /// does nothing.
    pub fn run(&mut self) {
        if self.segments.is_some() {
            return;
        }
        let buffers = &mut self.buffers;
        buffers.release();
        if let Some(unfinished) = self.unfinished_label {
            let workspace = buffers
                .window_workspace
                .get_or_insert_with(|| self.model.window.workspace());
            // As the front end labels a window (an unclassifiable one never gets this far).
            let label = self
                .model
                .window
                .predict(workspace, &unfinished.features)
                .ok()
                .flatten()
                .unwrap_or(Skill::Move);
            extend_runs(
                &mut buffers.window,
                self.range.start,
                unfinished.until,
                label,
            );
        }
        let workspace = buffers
            .workspace
            .get_or_insert_with(|| self.model.segment.workspace());
        let stretch = Stretch {
            base: self.range.start,
            derived: &buffers.derived,
            contact_levels: &buffers.contact_levels,
            end_time: self.end_time,
        };
        self.segments = Some(match &self.work {
            Work::Region => {
                let combined = combine_all(
                    &self.model,
                    workspace,
                    stretch,
                    self.range.clone(),
                    &buffers.symbolic,
                    &buffers.window,
                );
                let mut segments = task_segments(
                    &self.model,
                    workspace,
                    stretch,
                    (&buffers.samples, buffers.before.as_ref()),
                    &combined,
                    Stage::Final,
                );
                // This vector becomes the recogniser's final segments when it has none: room
                // for later regions' segments, so that appending them in a push does not
                // grow it before the caller takes them.
                segments.reserve(FINAL_ROOM);
                segments
            }
            Work::Preliminary(run) => {
                preliminary_segments(&self.model, workspace, stretch, &buffers.samples, run)
            }
        });
    }
}

impl std::fmt::Debug for Combination {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Combination")
            .field("epoch", &self.epoch)
            .field("sequence", &self.sequence)
            .field("work", &self.work)
            .field("range", &self.range)
            .field("done", &self.is_done())
            .finish_non_exhaustive()
    }
}
