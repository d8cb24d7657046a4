//! Offline and online recognition (§2.4-2.5, Algorithm 3).
//!
//! The online recogniser runs a per-sample front end (kinematics, sliding window and window
//! SVM, symbolic recogniser) and combines each region between gripper skills with
//! [`combine_region`] as soon as the gripper skill closing it is done, the rest at
//! [`OnlineRecognizer::finish`]. Offline recognition pushes every sample through the same
//! recogniser, so the two cannot disagree.

use crate::classifier::ClassifierWorkspace;
use crate::combination::{Combination, DISCARD_CAPACITY, RegionBuffers, Work};
use crate::combine::{ClassifierScorer, Stretch, combine_region};
use crate::model::RecognizerModel;
use crate::pool::free_regions;
use crate::task::{
    Stage, TASK_SCHEMA_VERSION, TaskProgram, TaskSegment, preceding, skill_parameters,
};
use skillseg_core::{LabelRun, Sample, Skill, label_runs};
use skillseg_features::{
    DerivedSample, FEATURE_COUNT, KinematicsTracker, SamplePeriod, SlidingWindow,
};
use skillseg_skills::{reference_index, unloaded_reference};
use skillseg_symbolic::{Events, InputError, SymbolicEvent, SymbolicRecognizer};
use std::collections::VecDeque;
use std::ops::Range;
use std::sync::Arc;

/// How many alternative labels a task segment lists.
const TOP_SCORES: usize = 3;

/// A stretch without gripper skills is force-finalised once this much of it is buffered and
/// the teacher has moved freely for [`QUIET_MOVE_S`]: the memory bound for sessions without
/// gripper events, long enough never to cut a demonstration's ordinary stretch.
const MAX_BUFFERED_S: f64 = 60.0;

/// How long the current free motion must have lasted before a forced cut.
const QUIET_MOVE_S: f64 = 10.0;

/// Past [`MAX_BUFFERED_S`] times this factor, any free motion long enough to cut in will do.
const HARD_BUFFER_FACTOR: f64 = 5.0;

/// Extra safety between a forced cut and the earliest sample a future contact onset can be
/// refined back to, seconds.
const CUT_SLACK_S: f64 = 1.0;

/// One accepted sample, as the front end saw it.
struct Step {
    derived: DerivedSample,
    /// The symbolic recogniser's contact level (0 where it has none).
    contact_level: f32,
    /// The window SVM's label.
    label: Skill,
    /// The accepted index up to which (exclusive) the window runs are known with it.
    labelled_until: usize,
    events: Events,
    /// The time step before this sample and the typical period, when it was a dropout.
    dropout: Option<(f64, f64)>,
}

/// Support vectors whose kernel values a [`OnlineRecognizer::deferred`] recogniser computes
/// per push of a window prediction (a few microseconds with warm caches; see
/// [`FrontEnd::slice_for`] for when it computes more), the decision values taking one more
/// push: a model's predictions take as many pushes as its support vectors need, the work per
/// push does not grow with the model.
const PREDICTION_SLICE: usize = 128;

/// A window prediction under way in a [`FrontEnd`] that amortises them.
#[derive(Clone, Copy)]
struct PendingLabel {
    /// The features of the window being classified.
    features: [f64; FEATURE_COUNT],
    /// The lag of its label once known (see [`FrontEnd::lag`]).
    lag: usize,
    /// Where the window runs end until it is known: the previous label's coverage at its grid
    /// sample.
    held_until: usize,
    /// Support vectors computed per push (see [`FrontEnd::slice_for`]).
    slice: usize,
}

/// A window label not yet known when its region was cut out of a deferred recogniser: the
/// [`Combination`] computes it, as the recogniser would have had it at the cut.
#[derive(Clone, Copy)]
pub(crate) struct UnfinishedLabel {
    /// The features of the window.
    pub features: [f64; FEATURE_COUNT],
    /// The accepted index up to which (exclusive) the label covers the window runs.
    pub until: usize,
}

/// The per-sample front end shared by offline and online recognition.
///
/// The symbolic recogniser sees every sample; the window and its SVM only the samples on the
/// feature grid, whose label holds until the next grid sample. Amortised, the SVM's prediction
/// for a grid sample is computed a slice of support vectors per push over the pushes after it
/// (in the same operations, so the label is the same), and its label takes effect at the push
/// that finishes it: until then the window runs stay where the previous label left them at the
/// grid sample.
struct FrontEnd {
    kinematics: KinematicsTracker,
    window: SlidingWindow,
    symbolic: SymbolicRecognizer,
    window_workspace: ClassifierWorkspace,
    last_time: Option<f64>,
    /// The sample period; a gap in it is a dropout.
    period: SamplePeriod,
    /// Accepted-sample indices of the grid samples in the window, oldest first.
    window_indices: VecDeque<usize>,
    /// The latest window label, and how many samples back from a push it belongs (half the
    /// window when labels are attributed to the window's centre, counted from its grid
    /// sample).
    label: Skill,
    lag: usize,
    /// Whether predictions are computed a slice per push, rather than each whole at its grid
    /// sample.
    amortised: bool,
    /// Support vectors per push where the grid period leaves the pushes for it:
    /// [`PREDICTION_SLICE`] (tests make it smaller, to spread their small models' predictions
    /// over many pushes).
    min_slice: usize,
    /// Accepted samples since the last grid sample (`None` before the first, also after a
    /// dropout), and between the last two: how many pushes the next prediction has.
    since_grid: Option<usize>,
    grid_period: Option<usize>,
    pending: Option<PendingLabel>,
}

impl FrontEnd {
    /// A front end; `amortised` spreads each window prediction over the pushes after its grid
    /// sample (see [`FrontEnd::slice_for`]).
    fn new(model: &RecognizerModel, amortised: bool) -> FrontEnd {
        let window = model.params.window;
        FrontEnd {
            kinematics: model.params.kinematics(),
            window: SlidingWindow::new(&window),
            symbolic: SymbolicRecognizer::new(model.params.symbolic.clone())
                .expect("parameters were checked when the model was built"),
            window_workspace: model.window.workspace(),
            last_time: None,
            period: SamplePeriod::default(),
            // One more than the window can hold: the newest index is pushed before the
            // oldest is dropped.
            window_indices: VecDeque::with_capacity(window.capacity() + 1),
            label: Skill::Move,
            lag: 0,
            amortised,
            min_slice: PREDICTION_SLICE,
            since_grid: None,
            grid_period: None,
            pending: None,
        }
    }

    /// Classifies the step to an accepted sample at `time`: a dropout if it is much longer than
    /// the typical period (returned with it), else it refines the typical period.
    fn track_period(&mut self, time: f64) -> Option<(f64, f64)> {
        let step = time - self.last_time.replace(time)?;
        self.period.observe(step).map(|period| (step, period))
    }

    /// Feeds the sample that will have accepted index `index`. A sample the symbolic
    /// recogniser rejects (non-finite, time not increasing, zero quaternion) leaves every part
    /// unchanged.
    ///
    /// After a dropout the kinematics and the window start afresh, as after a gap longer than
    /// the window: a velocity across the gap or a window spanning it would describe motion
    /// nobody measured.
    fn push(
        &mut self,
        model: &RecognizerModel,
        sample: &Sample,
        index: usize,
    ) -> Result<Step, InputError> {
        let events = self.symbolic.push(sample)?;
        let dropout = self.track_period(sample.time);
        if dropout.is_some() {
            self.kinematics.reset();
            self.window.reset();
            self.window_indices.clear();
            self.since_grid = None;
            self.grid_period = None;
        }
        let derived = self.kinematics.push(sample);
        self.since_grid = self.since_grid.map(|pushes| pushes + 1);
        if derived.on_grid {
            // A prediction still unfinished at the next grid sample (a grid period shorter
            // than the pushes the prediction needed) is finished first: its label covers the
            // samples up to this one.
            self.finish_prediction(model);
            self.grid_period = self.since_grid.replace(0).or(self.grid_period);
            self.classify_window(model, derived, index);
        } else if let Some(slice) = self.pending.map(|pending| pending.slice) {
            self.advance_prediction(model, slice);
        }
        let contact_level = self.symbolic.predicates().contact_level.unwrap_or(0.0) as f32;
        Ok(Step {
            derived,
            contact_level,
            label: self.label,
            labelled_until: self.labelled_until(index),
            events,
            dropout,
        })
    }

    /// Where the window runs end after the push of accepted index `index`.
    fn labelled_until(&self, index: usize) -> usize {
        match &self.pending {
            Some(pending) => pending.held_until,
            None => index + 1 - self.lag,
        }
    }

    /// Support vectors per push for a prediction of `support_vectors` started at a grid
    /// sample: [`PREDICTION_SLICE`] (`min_slice`), unless the grid's last period is too few
    /// pushes for that. Then the slice grows so that the kernel values take the pushes before the next
    /// grid sample but one, and the decision values that one (a period of one or two pushes
    /// leaves a push per prediction: its kernel values at the next push, or at the next grid
    /// sample with the rest): the work per push is the least that keeps up with the grid,
    /// rather than the whole remainder at the next grid sample. A prediction unfinished at
    /// the next grid sample anyway (the first after a start or a dropout, whose period is not
    /// known yet, or an irregular grid) is finished there, before the next starts, so every
    /// label is still computed, in order, and covers the same samples. The slices do not
    /// change the label (the same operations in the same order).
    fn slice_for(&self, support_vectors: usize) -> usize {
        match self.grid_period {
            Some(period) => {
                let kernel_pushes = period.saturating_sub(2).max(1);
                self.min_slice.max(support_vectors.div_ceil(kernel_pushes))
            }
            None => self.min_slice,
        }
    }

    /// Finishes the window prediction under way, if any, and takes its label.
    fn finish_prediction(&mut self, model: &RecognizerModel) {
        while self.pending.is_some() {
            self.advance_prediction(model, usize::MAX);
        }
    }

    /// Goes on with the window prediction under way, if any, by one step of up to
    /// `support_vectors`; takes its label once finished.
    fn advance_prediction(&mut self, model: &RecognizerModel, support_vectors: usize) {
        let Some(pending) = &self.pending else {
            return;
        };
        if let Some(label) = model
            .window
            .advance_prediction(&mut self.window_workspace, support_vectors)
        {
            // The mixed class is free motion for the window runs, like an unclassifiable
            // window.
            self.label = label.unwrap_or(Skill::Move);
            self.lag = pending.lag;
            self.pending = None;
        }
    }

    /// The window label still being computed at the push of accepted index `index`, for a
    /// region cut there: what the window runs would reach with it.
    fn unfinished_label(&self, index: usize) -> Option<UnfinishedLabel> {
        self.pending.map(|pending| UnfinishedLabel {
            features: pending.features,
            until: index + 1 - pending.lag,
        })
    }

    /// Slides the window on to the grid sample `derived` (accepted index `index`) and labels it
    /// (or starts labelling it, when amortised).
    fn classify_window(&mut self, model: &RecognizerModel, derived: DerivedSample, index: usize) {
        let features = *self.window.push(derived);
        self.window_indices.push_back(index);
        while self.window_indices.len() > self.window.len() {
            self.window_indices.pop_front();
        }
        let lag = if model.params.centre_window_labels {
            let centre = self.window_indices.len() - 1 - self.window.len() / 2;
            index - self.window_indices[centre]
        } else {
            0
        };
        if model
            .window
            .start_prediction(&mut self.window_workspace, &features)
            .is_err()
        {
            // A window the SVM cannot classify (only possible with non-finite features) is
            // free motion until evidence says otherwise.
            self.label = Skill::Move;
            self.lag = lag;
            return;
        }
        self.pending = Some(PendingLabel {
            features,
            lag,
            held_until: index - self.lag,
            slice: self.slice_for(model.window.support_vectors()),
        });
        if !self.amortised {
            self.finish_prediction(model);
        }
    }
}

/// Labels every sample from the end of `runs` up to `until` (exclusive) with `label`; does
/// nothing if the runs already reach that far. `start` is where the runs begin when empty.
pub(crate) fn extend_runs(runs: &mut Vec<LabelRun>, start: usize, until: usize, label: Skill) {
    let from = runs.last().map_or(start, |run| run.range.end);
    if until <= from {
        return;
    }
    match runs.last_mut() {
        Some(run) if run.label == label => run.range.end = until,
        _ => runs.push(LabelRun {
            label,
            range: from..until,
        }),
    }
}

/// Label runs (symbolic, window, preliminary segments) [`OnlineRecognizer::reserve`] makes
/// room for per buffer: more than a minute-long region between gripper skills holds.
const RESERVED_RUNS: usize = 256;

/// Makes room for `samples` samples in a region's sample buffers and touches the room.
fn reserve_samples(
    samples_buffer: &mut Vec<Sample>,
    derived: &mut Vec<DerivedSample>,
    contact_levels: &mut Vec<f32>,
    samples: usize,
) {
    reserve_touched(samples_buffer, samples);
    reserve_touched(derived, samples);
    reserve_touched(contact_levels, samples);
}

/// Makes room for `total` elements in `buffer` and writes to every page of the spare room, so
/// that it is mapped before a push appends into it.
fn reserve_touched<T>(buffer: &mut Vec<T>, total: usize) {
    buffer.reserve(total.saturating_sub(buffer.len()));
    let stride = (4096 / std::mem::size_of::<T>().max(1)).max(1);
    let spare = buffer.spare_capacity_mut();
    for slot in spare.iter_mut().step_by(stride) {
        *slot = std::mem::MaybeUninit::zeroed();
    }
    // The writes are the point: keep the compiler from dropping them as dead.
    std::hint::black_box(spare);
}

/// Makes room in the empty `spare` for as many elements as `current` has room for, and no
/// more: `reserve`'s amortised doubling would let buffers that take turns as each other's
/// spare double their capacity at every turn (a stream of gripper skills a few samples apart
/// asked for 62 GB).
fn reserve_like<T>(spare: &mut Vec<T>, current: &Vec<T>) {
    spare.reserve_exact(current.capacity().saturating_sub(spare.len()));
}

/// Task segments for runs over a stretch, with scores for the classified ones. `before` is
/// the unloaded reference of the stretch's start, if known ([`reference_index`]).
pub(crate) fn task_segments(
    model: &RecognizerModel,
    workspace: &mut ClassifierWorkspace,
    stretch: Stretch<'_>,
    (samples, before): (&[Sample], Option<&Sample>),
    runs: &[LabelRun],
    stage: Stage,
) -> Vec<TaskSegment> {
    let (kind, _) = model.params.mode.value();
    let mut scorer = ClassifierScorer {
        classifier: &model.segment,
        workspace,
        stretch,
        kind,
    };
    runs.iter()
        .enumerate()
        .map(|(k, run)| {
            let local = run.range.start - stretch.base..run.range.end - stretch.base;
            let end = stretch.time(run.range.end);
            let (scores, novelty) = if run.label.is_gripper() {
                (Vec::new(), None)
            } else {
                scorer.assess(run.range.clone(), TOP_SCORES)
            };
            TaskSegment {
                label: run.label,
                start: stretch.time(run.range.start),
                end,
                start_index: run.range.start,
                end_index: run.range.end,
                stage,
                scores,
                novelty,
                uncertain: novelty.is_some_and(|n| n > 1.0),
                parameters: skill_parameters(&samples[local.clone()], end).with_specific(
                    run.label,
                    &samples[local.clone()],
                    reference_index(run.range.start, preceding(runs, k)).and_then(|i| {
                        match i.checked_sub(stretch.base) {
                            Some(reference) => {
                                samples.get(unloaded_reference(samples, reference, local.clone()))
                            }
                            // Before the stretch: the reference of the stretch's start, past
                            // the gripper skills that lead into it.
                            None => before,
                        }
                    }),
                ),
            }
        })
        .collect()
}

/// The preliminary segment of a finished symbolic run: a contact takes the segment
/// classifier's best label.
pub(crate) fn preliminary_segments(
    model: &RecognizerModel,
    workspace: &mut ClassifierWorkspace,
    stretch: Stretch<'_>,
    samples: &[Sample],
    run: &LabelRun,
) -> Vec<TaskSegment> {
    let mut segments = task_segments(
        model,
        workspace,
        stretch,
        (samples, None),
        std::slice::from_ref(run),
        Stage::Preliminary,
    );
    if run.label == Skill::Contact
        && let Some(best) = segments[0].scores.first()
    {
        segments[0].label = best.label;
    }
    segments
}

/// Everything the offline recogniser found in a demonstration.
#[derive(Clone, Debug, PartialEq)]
pub struct Recognition {
    /// Symbolic recognition alone (stage 1a): `move`, `contact` and gripper skills.
    pub symbolic: Vec<LabelRun>,
    /// The window SVM alone (stage 1b), one prediction per sample.
    pub window: Vec<LabelRun>,
    /// The combined recognition (stage 4).
    pub combined: Vec<LabelRun>,
    /// The combined recognition as a task program.
    pub task: TaskProgram,
}

impl Recognition {
    /// The window SVM's labels with the gripper skills of the symbolic recogniser written over
    /// them: the data-driven recogniser as the paper compares it (Fig. 7), which cannot see
    /// gripper skills by itself.
    pub fn window_with_gripper(&self) -> Vec<LabelRun> {
        let mut labels = expand(&self.window);
        for run in self.symbolic.iter().filter(|run| run.label.is_gripper()) {
            labels[run.range.clone()].fill(run.label);
        }
        label_runs(&labels)
    }
}

/// Per-sample labels of runs that tile `0..n`.
pub fn expand(runs: &[LabelRun]) -> Vec<Skill> {
    let mut labels = Vec::with_capacity(runs.last().map_or(0, |run| run.range.end));
    for run in runs {
        labels.extend(std::iter::repeat_n(run.label, run.range.len()));
    }
    labels
}

/// Combines the regions of `range` (absolute indices) given the symbolic runs over it: the
/// gripper runs are kept, every region between them is combined.
pub(crate) fn combine_all(
    model: &RecognizerModel,
    workspace: &mut ClassifierWorkspace,
    stretch: Stretch<'_>,
    range: Range<usize>,
    symbolic: &[LabelRun],
    window: &[LabelRun],
) -> Vec<LabelRun> {
    let relative: Vec<LabelRun> = symbolic
        .iter()
        .map(|run| LabelRun {
            label: run.label,
            range: run.range.start - range.start..run.range.end - range.start,
        })
        .collect();
    let mut regions = free_regions(&relative, range.len())
        .into_iter()
        .map(|region| region.start + range.start..region.end + range.start);
    let mut grippers = symbolic
        .iter()
        .filter(|run| run.label.is_gripper())
        .peekable();
    let mut next_region = regions.next();
    let mut combined = Vec::new();
    loop {
        let region_first = match (&next_region, grippers.peek()) {
            (Some(region), Some(gripper)) => region.start < gripper.range.start,
            (Some(_), None) => true,
            (None, Some(_)) => false,
            (None, None) => break,
        };
        if region_first {
            let region = next_region.take().expect("checked above");
            combined.extend(combine_region(
                model, workspace, stretch, region, symbolic, window,
            ));
            next_region = regions.next();
        } else {
            combined.push(grippers.next().expect("checked above").clone());
        }
    }
    combined
}

impl RecognizerModel {
    /// Recognises a whole demonstration offline: symbolic, window and combined results. Built
    /// on [`OnlineRecognizer`]; a sample it would reject is an error here.
    pub fn recognize(self: &Arc<Self>, samples: &[Sample]) -> Result<Recognition, InputError> {
        let mut recognizer = OnlineRecognizer::new(Arc::clone(self));
        recognizer.history = Some(History::default());
        for sample in samples {
            if let Some(OnlineEvent::Rejected { reason, .. }) = recognizer
                .push(sample)
                .iter()
                .find(|event| matches!(event, OnlineEvent::Rejected { .. }))
            {
                return Err(reason.clone());
            }
        }
        recognizer.finish();
        let history = recognizer.history.take().unwrap_or_default();
        let combined = recognizer
            .finalized
            .iter()
            .map(|segment| LabelRun {
                label: segment.label,
                range: segment.start_index..segment.end_index,
            })
            .collect();
        Ok(Recognition {
            symbolic: history.symbolic,
            window: history.window,
            combined,
            task: TaskProgram {
                schema_version: TASK_SCHEMA_VERSION,
                segments: recognizer.finalized,
            },
        })
    }
}

/// Every symbolic and window run, kept for offline comparison of the recognisers.
#[derive(Clone, Debug, Default)]
struct History {
    symbolic: Vec<LabelRun>,
    window: Vec<LabelRun>,
}

/// What one pushed sample changed in the online task representation.
#[derive(Clone, Debug, PartialEq)]
pub enum OnlineEvent {
    /// The sample was rejected and ignored; recognition goes on with the next one.
    Rejected {
        /// Position of the sample among everything pushed (0-based), accepted or not.
        input_index: usize,
        /// Why.
        reason: InputError,
    },
    /// A contact is open and the window SVM currently sees this skill in it (Fig. 4, yellow).
    /// Emitted when the contact is confirmed and whenever the prediction changes.
    Predicting {
        /// First sample of the contact.
        start: usize,
        /// Its time, seconds.
        start_time: f64,
        /// The window SVM's current label.
        label: Skill,
    },
    /// The fingers started moving: a gripper skill is under way.
    GripperMoving {
        /// First moving sample.
        start: usize,
        /// Its time, seconds.
        start_time: f64,
    },
    /// A part is finished and recognised preliminarily (Fig. 4, green); it shows in
    /// [`OnlineRecognizer::preliminary`] until the part becomes final.
    Preliminary {
        /// The skill: `move`, or the segment classifier's best contact skill for a contact.
        label: Skill,
        /// First sample.
        start: usize,
        /// One past the last sample.
        end: usize,
        /// Time of the first sample, seconds.
        start_time: f64,
        /// Time just after the last sample, seconds.
        end_time: f64,
    },
    /// The time step before sample `index` is a sensor dropout: longer than ten typical sample
    /// periods. The sample is accepted; features restart after the gap (see
    /// [`OnlineRecognizer`]).
    Dropout {
        /// The first sample after the gap.
        index: usize,
        /// The gap, seconds.
        gap_s: f64,
        /// The typical sample period before it, seconds.
        period_s: f64,
    },
    /// Segments became final (Fig. 4, turquoise): [`OnlineRecognizer::finalized`]`()[first..
    /// first + count]` (indices into the segments not yet taken with
    /// [`OnlineRecognizer::take_finalized`]). The preliminary segments they replace are gone.
    Finalized {
        /// Index of the first new final segment.
        first: usize,
        /// Number of new final segments.
        count: usize,
    },
}

/// The online recogniser: a push-style state machine (Algorithm 3). `push` does not allocate
/// once its buffers have grown to the length of the longest stretch it buffers.
///
/// # Faults and long sessions
///
/// * A sample the front end cannot use (a non-finite value, a zero quaternion, a time not
///   after the previous sample's) is answered with [`OnlineEvent::Rejected`] and ignored.
/// * A time step longer than ten typical periods is a dropout: [`OnlineEvent::Dropout`] is
///   reported, and the kinematics and the sliding window restart at the sample after the gap,
///   so that no velocity is differenced and no window is taken across it. The symbolic
///   recogniser goes on (its thresholds are in seconds).
/// * Samples are buffered only until the region between gripper skills they belong to is
///   final. So that a session without gripper events runs in bounded memory, a region is also
///   made final early ("forced cut") once 60 s of it are buffered and the teacher has moved
///   freely (no contact, no finger motion) for 10 s, or, past 300 s buffered, for just the
///   onset reach of a contact (`max_refine_s + debounce_s`) plus 1 s. The cut lies where that
///   free motion began, a fixed segmentation point like a gripper skill, so the free motion
///   stays one `move` segment; only a free motion that alone lasts past 60 s buffered is cut
///   inside, the onset reach before the current sample (so no later contact can begin before
///   it), and is then reported as two `move` segments. Offline recognition runs through the
///   same code, so it cuts at the same samples. Only an unbroken contact (or contacts less
///   than the onset reach apart) for longer than that keeps growing the buffer.
/// * Final segments accumulate in [`OnlineRecognizer::finalized`] until a caller that has
///   consumed them takes them out with [`OnlineRecognizer::take_finalized`].
///
/// # Real-time use
///
/// Combining a region takes time in proportion to it (milliseconds for 20 s at 1 kHz), and
/// so does the preliminary label of a long finished move or contact; the recogniser made with
/// [`OnlineRecognizer::new`] does both inside the `push` (or `finish`) that needs them. One
/// made with [`OnlineRecognizer::deferred`] never does:
///
/// * a region made final moves its buffers into a [`Combination`] (a swap, no copy);
/// * a finished run is copied out 128 samples per push, then into a [`Combination`] too;
/// * the window SVM's prediction for a grid sample (tens of microseconds with cold caches) is
///   computed 128 support vectors per push over the pushes after it (more if the grid period
///   is too short for that; its decision values at one more push), and its label takes effect
///   at the push that finishes it: `Predicting` labels show up to a grid period (20 pushes at
///   1 kHz) later than with [`OnlineRecognizer::new`]. A region cut while a prediction is
///   under way has its [`Combination`] compute that label, so the final segments do not
///   change.
///
/// The caller takes each with [`OnlineRecognizer::take_combination`], runs it where it likes
/// ([`Combination::run`], e.g. on a worker thread) and hands it back with
/// [`OnlineRecognizer::complete`]; the next `push` (or [`OnlineRecognizer::poll`]) reports
/// its [`OnlineEvent::Finalized`] or [`OnlineEvent::Preliminary`], in the order they were
/// handed out. Until its `Finalized` a region's segments stay preliminary. A run whose region
/// becomes final before its copy is done gets no `Preliminary` (its final segments follow).
/// The final segments are the same either way.
pub struct OnlineRecognizer {
    model: Arc<RecognizerModel>,
    front: FrontEnd,
    segment_workspace: ClassifierWorkspace,
    pushed: usize,
    accepted: usize,
    /// Absolute index of the first buffered sample: everything before is final.
    base: usize,
    samples: Vec<Sample>,
    /// The unloaded reference of the next region's start ([`reference_index`]): the last
    /// sample of the latest final region before the gripper skills it ends with.
    last_final: Option<Sample>,
    derived: Vec<DerivedSample>,
    contact_levels: Vec<f32>,
    window: Vec<LabelRun>,
    symbolic: Vec<LabelRun>,
    last_end_time: f64,
    /// When the current free motion began; `None` during a contact or a gripper skill.
    quiet_since: Option<f64>,
    open_contact: Option<(usize, f64, Skill)>,
    preliminary: Vec<TaskSegment>,
    finalized: Vec<TaskSegment>,
    events: Vec<OnlineEvent>,
    history: Option<History>,
    /// Whether cut regions wait for the caller to combine them (see the type's docs).
    deferred: bool,
    /// Finished runs being copied out for their preliminary label, oldest first.
    copying: VecDeque<PreliminaryCopy>,
    /// Combinations not yet taken by the caller, oldest first.
    outbox: VecDeque<Combination>,
    /// Run combinations handed back ahead of an earlier one, in sequence order.
    ready: VecDeque<Combination>,
    /// Buffers of applied combinations, for the next cut.
    spares: Vec<RegionBuffers>,
    /// The demonstration, unique among all recognisers' ([`new_epoch`]): a combination from
    /// an earlier demonstration, or from another recogniser, is not applied.
    epoch: u64,
    /// Sequence number of the next region cut, and of the next combination to apply.
    next_cut: u64,
    next_apply: u64,
}

/// A number no recogniser's demonstration has had yet.
fn new_epoch() -> u64 {
    static EPOCHS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    EPOCHS.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
}

/// Spare buffers [`OnlineRecognizer::reserve`] makes for a deferred recogniser: one region
/// being combined while the next is cut, and a run's copy for its preliminary label.
const SPARE_BUFFERS: usize = 3;

/// Samples of finished runs a deferred recogniser copies out per push for their preliminary
/// label: about 40 kB, a few microseconds; a 20 s run at 1 kHz takes 160 pushes.
const PRELIMINARY_COPY_PER_PUSH: usize = 128;

/// A finished run being copied out of a deferred recogniser's buffers, for its preliminary
/// label to be computed elsewhere.
struct PreliminaryCopy {
    run: LabelRun,
    /// Time just after the run.
    end_time: f64,
    /// The run's samples copied so far, from its start.
    buffers: RegionBuffers,
}

/// Combinations a deferred recogniser keeps room for without allocating: regions cut but not
/// yet taken, or handed back out of order.
const QUEUED_COMBINATIONS: usize = 8;

impl OnlineRecognizer {
    /// A recogniser for a new demonstration.
    pub fn new(model: Arc<RecognizerModel>) -> OnlineRecognizer {
        OnlineRecognizer::with_front_end(model, false)
    }

    /// A recogniser whose front end (and so its window predictions) is made for `deferred`
    /// use or not; the rest of deferred use is set up by [`OnlineRecognizer::deferred`].
    fn with_front_end(model: Arc<RecognizerModel>, deferred: bool) -> OnlineRecognizer {
        let front = FrontEnd::new(&model, deferred);
        let segment_workspace = model.segment.workspace();
        OnlineRecognizer {
            model,
            front,
            segment_workspace,
            pushed: 0,
            accepted: 0,
            base: 0,
            samples: Vec::new(),
            derived: Vec::new(),
            contact_levels: Vec::new(),
            window: Vec::new(),
            symbolic: Vec::new(),
            last_end_time: 0.0,
            last_final: None,
            quiet_since: None,
            open_contact: None,
            preliminary: Vec::new(),
            finalized: Vec::new(),
            events: Vec::with_capacity(8),
            history: None,
            deferred,
            copying: VecDeque::new(),
            outbox: VecDeque::new(),
            ready: VecDeque::new(),
            spares: Vec::new(),
            epoch: new_epoch(),
            next_cut: 0,
            next_apply: 0,
        }
    }

    /// A recogniser whose `push` and `finish` never combine a region nor label a finished run:
    /// that work waits as [`Combination`]s for the caller to run and
    /// [`OnlineRecognizer::complete`] (see the type's docs, "Real-time use"). Every push then
    /// does work bounded by the front end's (with a slice of a window prediction) and a
    /// 128-sample copy, independent of how long the regions and runs are.
    pub fn deferred(model: Arc<RecognizerModel>) -> OnlineRecognizer {
        let mut recognizer = OnlineRecognizer::with_front_end(model, true);
        recognizer.copying.reserve(QUEUED_COMBINATIONS);
        recognizer.outbox.reserve(QUEUED_COMBINATIONS);
        recognizer.ready.reserve(QUEUED_COMBINATIONS);
        recognizer.spares.reserve(QUEUED_COMBINATIONS);
        recognizer
    }

    /// Starts a new demonstration with the same model, keeping the buffers' capacity, so a
    /// recogniser that has seen one demonstration pushes the next without allocating.
    pub fn reset(&mut self) {
        self.front = FrontEnd::new(&self.model, self.deferred);
        self.pushed = 0;
        self.accepted = 0;
        self.base = 0;
        self.samples.clear();
        self.derived.clear();
        self.contact_levels.clear();
        self.window.clear();
        self.symbolic.clear();
        self.last_end_time = 0.0;
        self.quiet_since = None;
        self.open_contact = None;
        self.preliminary.clear();
        self.finalized.clear();
        self.events.clear();
        if let Some(history) = &mut self.history {
            *history = History::default();
        }
        // Combinations of the old demonstration still out are recognised as stale on return.
        self.epoch = new_epoch();
        self.next_cut = 0;
        self.next_apply = 0;
        let combinations = self.outbox.drain(..).chain(self.ready.drain(..));
        let copies = self.copying.drain(..).map(|copy| copy.buffers);
        for mut buffers in combinations.map(|c| c.buffers).chain(copies) {
            buffers.clear();
            self.spares.push(buffers);
        }
        // Every spare grows to the longest region seen so far: the order they come back in
        // differs between demonstrations, and a small one taken for a long region would make a
        // push of the next demonstration allocate.
        for spare in &mut self.spares {
            reserve_like(&mut spare.samples, &self.samples);
            reserve_like(&mut spare.derived, &self.derived);
            reserve_like(&mut spare.contact_levels, &self.contact_levels);
            reserve_like(&mut spare.symbolic, &self.symbolic);
            reserve_like(&mut spare.window, &self.window);
        }
    }

    /// The model in use.
    pub fn model(&self) -> &Arc<RecognizerModel> {
        &self.model
    }

    /// Number of samples accepted so far.
    pub fn accepted(&self) -> usize {
        self.accepted
    }

    /// Final segments, in order; they never change.
    pub fn finalized(&self) -> &[TaskSegment] {
        &self.finalized
    }

    /// Moves the final segments out (to a caller that stores or sends them), so that a long
    /// session does not accumulate them; [`OnlineRecognizer::finalized`] restarts empty.
    pub fn take_finalized(&mut self) -> Vec<TaskSegment> {
        std::mem::take(&mut self.finalized)
    }

    /// Number of samples held for regions that are not final yet.
    pub fn buffered(&self) -> usize {
        self.samples.len()
    }

    /// Preliminary segments after the last final one, in order.
    pub fn preliminary(&self) -> &[TaskSegment] {
        &self.preliminary
    }

    /// Makes room for regions of up to `samples` samples in the buffers, and in spare buffers
    /// for the combinations of a [`OnlineRecognizer::deferred`] recogniser that are usually
    /// out at once, so that the first regions of a session do not grow them inside a push.
    /// Without it the buffers grow as regions come, until the longest has been seen.
    ///
    /// It also touches every page of the room made, so that the operating system maps it now
    /// rather than at a page fault inside a later push (unless it swaps the pages out again:
    /// a real-time process locks its memory, e.g. with `mlockall`).
    pub fn reserve(&mut self, samples: usize) {
        if self.deferred {
            while self.spares.len() < SPARE_BUFFERS {
                self.spares.push(RegionBuffers::default());
            }
        }
        self.preliminary.reserve(RESERVED_RUNS);
        self.symbolic.reserve(RESERVED_RUNS);
        self.window.reserve(RESERVED_RUNS);
        reserve_samples(
            &mut self.samples,
            &mut self.derived,
            &mut self.contact_levels,
            samples,
        );
        for spare in &mut self.spares {
            reserve_samples(
                &mut spare.samples,
                &mut spare.derived,
                &mut spare.contact_levels,
                samples,
            );
            spare.symbolic.reserve(RESERVED_RUNS);
            spare.window.reserve(RESERVED_RUNS);
            spare.discard.reserve(DISCARD_CAPACITY);
        }
    }

    /// What the last `push`, `finish` or `poll` reported.
    pub fn events(&self) -> &[OnlineEvent] {
        &self.events
    }

    /// Combinations (regions made final, finished runs to label) not applied yet: queued
    /// for [`OnlineRecognizer::take_combination`], out with the caller, or handed back but not
    /// yet reported. Always 0 for a recogniser made with [`OnlineRecognizer::new`].
    pub fn combining(&self) -> usize {
        (self.next_cut - self.next_apply) as usize
    }

    /// The oldest combination a [`OnlineRecognizer::deferred`] recogniser has not yet handed
    /// out, to be run and given back with [`OnlineRecognizer::complete`].
    pub fn take_combination(&mut self) -> Option<Combination> {
        self.outbox.pop_front()
    }

    /// Hands back a combination taken with [`OnlineRecognizer::take_combination`] (running it
    /// first if the caller has not). Its segments become final (or preliminary), and its
    /// event is reported, at the next `push`, `finish` or `poll`, once every combination
    /// before it is back too. One from before a `reset`, or from another recogniser, is
    /// dropped.
    pub fn complete(&mut self, mut combination: Combination) {
        if combination.epoch != self.epoch {
            combination.buffers.clear();
            self.spares.push(combination.buffers);
            return;
        }
        combination.run();
        let at = self
            .ready
            .partition_point(|other| other.sequence < combination.sequence);
        self.ready.insert(at, combination);
    }

    /// Reports the segments of combinations handed back since the last `push`, without a
    /// sample (e.g. after [`OnlineRecognizer::finish`] of a deferred recogniser).
    pub fn poll(&mut self) -> &[OnlineEvent] {
        self.events.clear();
        self.apply_ready();
        &self.events
    }

    /// Applies the handed-back combinations that are next in order.
    fn apply_ready(&mut self) {
        while self
            .ready
            .front()
            .is_some_and(|combination| combination.sequence == self.next_apply)
        {
            let combination = self.ready.pop_front().expect("checked above");
            self.apply(combination);
        }
    }

    /// Applies a run combination (final segments of a region, or a run's preliminary one) and
    /// keeps its buffers for the next cut or copy.
    fn apply(&mut self, mut combination: Combination) {
        let mut segments = combination.segments.take().unwrap_or_default();
        self.next_apply += 1;
        let mut buffers = combination.buffers;
        buffers.clear();
        match combination.work {
            Work::Region => {
                self.apply_final(&mut segments, combination.range.end, &mut buffers.discard)
            }
            Work::Preliminary(_) => self.report_preliminary(&mut segments),
        }
        // Freed where these buffers' next combination runs (the `spent` replaced is empty:
        // `Combination::run` released it).
        buffers.spent = segments;
        self.spares.push(buffers);
    }

    /// Makes a region's final segments final, in place of the preliminary ones before `end`,
    /// which go to `discard`; leaves `segments` empty.
    fn apply_final(
        &mut self,
        segments: &mut Vec<TaskSegment>,
        end: usize,
        discard: &mut Vec<TaskSegment>,
    ) {
        let first = self.finalized.len();
        let count = segments.len();
        if self.finalized.is_empty() {
            // A caller that takes the final segments as they come never makes this grow.
            std::mem::swap(&mut self.finalized, segments);
        } else {
            self.finalized.append(segments);
        }
        let replaced = self
            .preliminary
            .partition_point(|segment| segment.end_index <= end);
        discard.extend(self.preliminary.drain(..replaced));
        self.events.push(OnlineEvent::Finalized { first, count });
    }

    /// Feeds one sample and returns what it changed.
    pub fn push(&mut self, sample: &Sample) -> &[OnlineEvent] {
        self.events.clear();
        self.apply_ready();
        let input_index = self.pushed;
        self.pushed += 1;
        let step = match self.front.push(&self.model, sample, self.accepted) {
            Ok(step) => step,
            Err(reason) => {
                self.events.push(OnlineEvent::Rejected {
                    input_index,
                    reason,
                });
                return &self.events;
            }
        };
        let index = self.accepted;
        self.accepted += 1;
        if let Some((gap_s, period_s)) = step.dropout {
            self.events.push(OnlineEvent::Dropout {
                index,
                gap_s,
                period_s,
            });
        }
        if index == 0 {
            self.quiet_since = Some(sample.time);
        }
        self.samples.push(*sample);
        self.derived.push(step.derived);
        self.contact_levels.push(step.contact_level);
        let label = step.label;
        extend_runs(&mut self.window, self.base, step.labelled_until, label);
        for event in step.events.iter() {
            self.on_symbolic(*event);
        }
        self.cut_if_long(sample.time);
        self.copy_preliminaries();
        if let Some((start, start_time, shown)) = self.open_contact
            && shown != label
        {
            self.open_contact = Some((start, start_time, label));
            self.events.push(OnlineEvent::Predicting {
                start,
                start_time,
                label,
            });
        }
        &self.events
    }

    /// Ends the demonstration: everything not yet final is combined and becomes final. A
    /// [`OnlineRecognizer::deferred`] recogniser queues it as the last [`Combination`]
    /// instead; its segments become final once it and any still out are
    /// [`complete`](OnlineRecognizer::complete)d and [`poll`](OnlineRecognizer::poll)ed.
    pub fn finish(&mut self) -> &[OnlineEvent] {
        self.events.clear();
        self.apply_ready();
        // A window label still being computed is finished here, where the caller waits for
        // the last results anyway, and reaches as far as it would have at the last push.
        if let Some(last_index) = self.accepted.checked_sub(1)
            && self.front.pending.is_some()
        {
            let model = Arc::clone(&self.model);
            self.front.finish_prediction(&model);
            let until = self.front.labelled_until(last_index);
            extend_runs(&mut self.window, self.base, until, self.front.label);
        }
        // The window labels lag behind by up to half a window: the last one covers the rest.
        if let Some(last) = self.window.last().map(|run| run.label) {
            extend_runs(&mut self.window, self.base, self.accepted, last);
        }
        let events = self.front.symbolic.finish();
        for event in events.iter() {
            self.on_symbolic(*event);
        }
        if self.accepted > self.base {
            self.finalize_until(self.accepted, self.last_end_time);
        }
        self.open_contact = None;
        self.quiet_since = None;
        &self.events
    }

    /// The forced cut of a long stretch without gripper skills (see the type's docs), checked
    /// after every accepted sample at `now`.
    fn cut_if_long(&mut self, now: f64) {
        let (Some(quiet_since), Some(first)) = (self.quiet_since, self.samples.first()) else {
            return;
        };
        let buffered_s = now - first.time;
        if buffered_s < MAX_BUFFERED_S {
            return;
        }
        let symbolic = &self.model.params.symbolic;
        // The earliest a contact confirmed from now on can be refined back to.
        let reach = symbolic.max_refine_s + symbolic.debounce_s + CUT_SLACK_S;
        let quiet_needed = if buffered_s >= HARD_BUFFER_FACTOR * MAX_BUFFERED_S {
            reach
        } else {
            QUIET_MOVE_S.max(reach)
        };
        if now - quiet_since < quiet_needed {
            return;
        }
        // Cut where the current free motion began, so that it stays one `move` segment; only
        // a free motion that alone fills the buffer is cut inside, the onset reach back.
        let done_until = self.symbolic.last().map_or(self.base, |run| run.range.end);
        let cut = if done_until > self.base {
            done_until
        } else {
            let cut_time = now - reach;
            self.base
                + self
                    .samples
                    .partition_point(|sample| sample.time < cut_time)
        };
        if cut > self.base {
            self.finalize_until(cut, self.samples[cut - self.base].time);
        }
    }

    /// The current task representation: final, then preliminary segments, then the open
    /// contact being predicted, if any.
    pub fn task(&self) -> TaskProgram {
        let mut segments: Vec<TaskSegment> = self
            .finalized
            .iter()
            .chain(&self.preliminary)
            .cloned()
            .collect();
        if let Some((start, start_time, label)) = self.open_contact
            && start >= self.base
            && self.accepted > start
        {
            let samples = &self.samples[start - self.base..];
            let end = samples.last().map_or(start_time, |s| s.time);
            segments.push(TaskSegment {
                label,
                start: start_time,
                end,
                start_index: start,
                end_index: self.accepted,
                stage: Stage::Predicting,
                scores: Vec::new(),
                novelty: None,
                uncertain: false,
                parameters: skill_parameters(samples, end),
            });
        }
        TaskProgram {
            schema_version: TASK_SCHEMA_VERSION,
            segments,
        }
    }

    fn on_symbolic(&mut self, event: SymbolicEvent) {
        match event {
            SymbolicEvent::ContactStarted {
                start, start_time, ..
            } => {
                self.quiet_since = None;
                let label = self.window.last().map_or(Skill::Move, |run| run.label);
                self.open_contact = Some((start, start_time, label));
                self.events.push(OnlineEvent::Predicting {
                    start,
                    start_time,
                    label,
                });
            }
            SymbolicEvent::GripperStarted { index, time } => {
                self.quiet_since = None;
                self.events.push(OnlineEvent::GripperMoving {
                    start: index,
                    start_time: time,
                });
            }
            SymbolicEvent::SkillDone(segment) => {
                self.last_end_time = segment.end_time;
                // Free motion follows every finished skill until something else starts.
                self.quiet_since = Some(segment.end_time);
                if let Some(history) = &mut self.history {
                    history.symbolic.push(segment.to_label_run());
                }
                if segment.skill == Skill::Contact {
                    self.open_contact = None;
                }
                // A move that began before a forced cut keeps only its part after it.
                let mut run = segment.to_label_run();
                run.range.start = run.range.start.max(self.base);
                if run.range.is_empty() {
                    return;
                }
                self.symbolic.push(run.clone());
                if segment.skill.is_gripper() {
                    self.finalize_until(segment.end, segment.end_time);
                } else {
                    self.add_preliminary(run, segment.end_time);
                }
            }
        }
    }

    /// A finished symbolic part, labelled by the segment classifier if it is a contact.
    /// A deferred recogniser instead queues the run to be copied out of the buffers over the
    /// next pushes and handed out (see [`OnlineRecognizer::copy_preliminaries`]).
    fn add_preliminary(&mut self, run: LabelRun, end_time: f64) {
        // The time just after the run, as the whole buffer gives it.
        let end_time = self
            .derived
            .get(run.range.end - self.base)
            .map_or(end_time, |next| next.time);
        if self.deferred {
            let buffers = self.spares.pop().unwrap_or_default();
            self.copying.push_back(PreliminaryCopy {
                run,
                end_time,
                buffers,
            });
            return;
        }
        let model = Arc::clone(&self.model);
        let stretch = Stretch {
            base: self.base,
            derived: &self.derived,
            contact_levels: &self.contact_levels,
            end_time,
        };
        let mut segments = preliminary_segments(
            &model,
            &mut self.segment_workspace,
            stretch,
            &self.samples,
            &run,
        );
        self.report_preliminary(&mut segments);
    }

    /// Copies up to [`PRELIMINARY_COPY_PER_PUSH`] samples of the finished runs waiting for
    /// their preliminary label, and hands out each run copied whole as a [`Combination`].
    fn copy_preliminaries(&mut self) {
        let mut budget = PRELIMINARY_COPY_PER_PUSH;
        while budget > 0
            && let Some(copy) = self.copying.front_mut()
        {
            let run = copy.run.range.start - self.base..copy.run.range.end - self.base;
            let from = run.start + copy.buffers.samples.len();
            let to = run.end.min(from + budget);
            copy.buffers
                .samples
                .extend_from_slice(&self.samples[from..to]);
            copy.buffers
                .derived
                .extend_from_slice(&self.derived[from..to]);
            copy.buffers
                .contact_levels
                .extend_from_slice(&self.contact_levels[from..to]);
            budget -= to - from;
            if to < run.end {
                break;
            }
            let copy = self.copying.pop_front().expect("checked above");
            let combination = Combination {
                model: Arc::clone(&self.model),
                epoch: self.epoch,
                sequence: self.next_cut,
                work: Work::Preliminary(copy.run.clone()),
                range: copy.run.range,
                end_time: copy.end_time,
                unfinished_label: None,
                buffers: copy.buffers,
                segments: None,
            };
            self.next_cut += 1;
            self.outbox.push_back(combination);
        }
    }

    /// Reports a preliminary segment and shows it until its region is final; leaves
    /// `segments` empty.
    fn report_preliminary(&mut self, segments: &mut Vec<TaskSegment>) {
        let segment = &segments[0];
        self.events.push(OnlineEvent::Preliminary {
            label: segment.label,
            start: segment.start_index,
            end: segment.end_index,
            start_time: segment.start,
            end_time: segment.end,
        });
        self.preliminary.append(segments);
    }

    /// Makes everything buffered before `end` (absolute) final: cuts it out of the buffers as
    /// a [`Combination`], which a deferred recogniser queues for the caller and any other runs
    /// and applies at once. `end_time` is the time just after sample `end - 1`.
    fn finalize_until(&mut self, end: usize, end_time: f64) {
        // Runs still being copied for their preliminary label lie in the region: its final
        // segments come first.
        for mut copy in self.copying.drain(..) {
            copy.buffers.clear();
            self.spares.push(copy.buffers);
        }
        let mut buffers = self.spares.pop().unwrap_or_default();
        // Every buffer in circulation grows to the longest region once, so that which one a
        // region lands in never makes a later push allocate.
        reserve_like(&mut buffers.samples, &self.samples);
        reserve_like(&mut buffers.derived, &self.derived);
        reserve_like(&mut buffers.contact_levels, &self.contact_levels);
        reserve_like(&mut buffers.symbolic, &self.symbolic);
        reserve_like(&mut buffers.window, &self.window);
        // The combination takes the buffers whole (a swap, not a copy of the region); the
        // samples after `end` stay, copied into the spare buffers that take their place.
        let drop = end - self.base;
        buffers.samples.extend_from_slice(&self.samples[drop..]);
        buffers.derived.extend_from_slice(&self.derived[drop..]);
        buffers
            .contact_levels
            .extend_from_slice(&self.contact_levels[drop..]);
        // The reference of the next region: the last sample before the gripper skills this
        // one ends with, or, where they reach back into an earlier region, that one's.
        buffers.before = self.last_final;
        let ending = self.symbolic.iter().filter(|run| run.range.end <= end);
        let reference = reference_index(end, ending.map(|run| (run.label, run.range.start)));
        if let Some(i) = reference.and_then(|i| i.checked_sub(self.base)) {
            self.last_final = Some(self.samples[i]);
        }
        std::mem::swap(&mut buffers.samples, &mut self.samples);
        std::mem::swap(&mut buffers.derived, &mut self.derived);
        std::mem::swap(&mut buffers.contact_levels, &mut self.contact_levels);
        buffers.symbolic.extend(
            self.symbolic
                .iter()
                .filter(|run| run.range.end <= end)
                .cloned(),
        );
        buffers.window.extend_from_slice(&self.window);
        let mut combination = Combination {
            model: Arc::clone(&self.model),
            epoch: self.epoch,
            sequence: self.next_cut,
            work: Work::Region,
            range: self.base..end,
            end_time,
            // Cut inside a push (`finish` finishes the label first).
            unfinished_label: self
                .accepted
                .checked_sub(1)
                .and_then(|index| self.front.unfinished_label(index)),
            buffers,
            segments: None,
        };
        self.next_cut += 1;
        if self.deferred {
            self.outbox.push_back(combination);
        } else {
            combination.run();
            self.apply(combination);
        }

        if let Some(history) = &mut self.history {
            for run in self.window.iter().filter(|run| run.range.start < end) {
                let kept = run.range.start..run.range.end.min(end);
                extend_runs(&mut history.window, 0, kept.end, run.label);
            }
            // Window labels lagging behind the end of the part are taken from the last one.
            let last = history.window.last().map_or(Skill::Move, |run| run.label);
            extend_runs(&mut history.window, 0, end, last);
        }
        self.base = end;
        self.symbolic.retain(|run| run.range.start >= end);
        self.window.retain_mut(|run| {
            run.range.start = run.range.start.max(end);
            run.range.start < run.range.end
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::RecognizerParams;
    use skillseg_sim::{SimParams, TaskKind};

    /// Buffers that take turns as each other's spare, as the region buffers do at every cut,
    /// keep the capacity of the larger one.
    #[test]
    fn spares_taking_turns_do_not_grow() {
        let mut current: Vec<u8> = Vec::with_capacity(100);
        let mut spare: Vec<u8> = Vec::with_capacity(60);
        for _ in 0..50 {
            spare.clear();
            reserve_like(&mut spare, &current);
            assert!(spare.capacity() >= current.capacity());
            std::mem::swap(&mut spare, &mut current);
        }
        assert!(current.capacity() < 200, "{}", current.capacity());
        assert!(spare.capacity() < 200, "{}", spare.capacity());
    }

    /// Stamping demonstrations of two simulated teachers at `rate_hz`.
    fn stamping(rate_hz: f64) -> Vec<skillseg_core::Demonstration> {
        let params = SimParams {
            users: 2,
            seed: 5,
            rate_hz,
            kinds: vec![TaskKind::Stamping],
            ..SimParams::default()
        };
        skillseg_sim::simulate(&params, &|_, _| {})
            .unwrap()
            .into_iter()
            .map(|demo| demo.demonstration)
            .collect()
    }

    /// Every region a deferred recogniser whose window predictions are amortised cuts is
    /// combined from the same window runs, and so into the same segments, as the one that
    /// computes each prediction at its grid sample, also when a region is cut while the
    /// prediction of its last grid sample is still under way. The predictions of this small
    /// model are spread a support vector per push where the grid leaves the time: at 1 kHz the
    /// first of a demonstration is finished at the next grid sample (its period not yet known)
    /// and the others take wider slices so as to finish in a grid period (20 pushes); at 100 and
    /// 50 Hz the grid period (two pushes, one) is shorter than any prediction.
    #[test]
    fn amortised_window_labels_reach_every_combination() {
        let model = Arc::new(
            RecognizerParams::default()
                .fit(&stamping(50.0), &|_, _, _| {})
                .unwrap(),
        );
        // More support vectors than the pushes of a grid period at 1 kHz.
        assert!(model.window.support_vectors() > 20);
        for rate_hz in [1000.0, 100.0, 50.0] {
            cuts_match_with_predictions_at_once(&model, &stamping(rate_hz));
        }
    }

    /// Checks [`amortised_window_labels_reach_every_combination`] on `demonstrations`.
    fn cuts_match_with_predictions_at_once(
        model: &Arc<RecognizerModel>,
        demonstrations: &[skillseg_core::Demonstration],
    ) {
        let mut amortised = OnlineRecognizer::deferred(Arc::clone(model));
        let mut at_once = OnlineRecognizer::deferred(Arc::clone(model));
        let mut cut_while_pending = 0;
        for demonstration in demonstrations {
            amortised.reset();
            amortised.front.min_slice = 1;
            at_once.reset();
            at_once.front = FrontEnd::new(model, false);
            for sample in demonstration.samples() {
                amortised.push(sample);
                at_once.push(sample);
                while let Some(mut late) = amortised.take_combination() {
                    let mut prompt = at_once.take_combination().expect("cut at the same push");
                    cut_while_pending += usize::from(late.unfinished_label.is_some());
                    assert!(prompt.unfinished_label.is_none());
                    late.run();
                    prompt.run();
                    assert_eq!(late.range, prompt.range);
                    assert_eq!(late.buffers.window, prompt.buffers.window);
                    assert_eq!(late.segments, prompt.segments);
                    amortised.complete(late);
                    at_once.complete(prompt);
                }
            }
        }
        assert!(cut_while_pending > 0, "no region was cut mid-prediction");
    }
}
