//! Sessions: the recordings (takes) of one teaching session, what the recogniser made of them,
//! and the teacher's corrections. Each session lives in its own directory under the sessions
//! directory and is saved atomically after every change, so a page reload or a server restart
//! loses nothing.

use crate::adapt::AdaptStatus;
use crate::edit::{self, Edit, EditError, ProgramSegment, SegmentRef, Takes};
use crate::execution::{ExecutionStatus, SimulatedScene};
use crate::models::{BASE_MODEL, LoadedModel, ModelError, Models};
use crate::parameters::{self, ParameterView};
use crate::plot::{Decimator, PlotPoint};
use serde::{Deserialize, Serialize};
use skillseg_core::{GripperState, Sample, Skill};
use skillseg_io::{DemoWriter, read_demonstration, write_atomic, write_json};
use skillseg_recognize::{OnlineRecognizer, RecognizerModel, Stage, TaskProgram, TaskSegment};
use skillseg_tabular::ColumnMap;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, TryLockError};
use thiserror::Error;
use tokio::sync::broadcast;

/// Version of `session.json`.
const SESSION_FILE_VERSION: u32 = 1;
/// Name of the session file inside a session directory.
pub(crate) const SESSION_FILE: &str = "session.json";
/// Longest session id accepted from a client.
const MAX_ID_LENGTH: usize = 64;

/// What went wrong with a session request.
#[derive(Debug, Error)]
pub enum SessionError {
    /// The id is not of the form the server hands out.
    #[error("invalid session id")]
    InvalidId,
    /// No session with that id.
    #[error("no such session")]
    NotFound,
    /// A source is already feeding the session.
    #[error("the session is recording; stop it first")]
    Busy,
    /// The main demonstration exists and no segment waits for a replacement.
    #[error(
        "the session already has a demonstration; mark a segment to replace or start a new session"
    )]
    AlreadyRecorded,
    /// The position does not name a segment of the program.
    #[error("no segment at position {0}")]
    NoSuchPosition(usize),
    /// The segment is still being recognised.
    #[error("segment {0} is not final yet")]
    NotFinal(usize),
    /// Nothing to undo or redo.
    #[error("nothing to {0}")]
    NothingTo(&'static str),
    /// The edit does not apply.
    #[error(transparent)]
    Edit(#[from] EditError),
    /// Reading or writing the session's files failed.
    #[error("{0}")]
    Storage(String),
    /// Adapting is not possible now or from this session (no corrections, no labels, a model
    /// without training set).
    #[error("{0}")]
    CannotAdapt(String),
    /// An adaptation is running.
    #[error("the session is being adapted; wait for it to finish")]
    Adapting,
    /// The model asked for cannot be had.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The program cannot be run on the simulated robot (no scene, already running, ...).
    #[error("{0}")]
    CannotExecute(String),
}

/// Checks that `id` can only name a directory directly inside the sessions directory: letters,
/// digits, `-` and `_`, so no separators, no `..`, nothing hidden.
pub fn validate_id(id: &str) -> Result<(), SessionError> {
    let valid = !id.is_empty()
        && id.len() <= MAX_ID_LENGTH
        && id
            .bytes()
            .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'-' || b == b'_');
    if valid {
        Ok(())
    } else {
        Err(SessionError::InvalidId)
    }
}

/// One recording of a session: the main demonstration (take 0) or a replacement.
#[derive(Debug, Default)]
pub struct Take {
    /// Where the samples came from, e.g. `simulated stamping, user 4`.
    pub source: String,
    /// The accepted samples.
    pub samples: Vec<Sample>,
    /// The recogniser's current task representation of this take.
    pub task: TaskProgram,
    /// Whether the recording has ended and every segment is final.
    pub finished: bool,
    /// Samples the recogniser rejected.
    pub rejected: usize,
    /// Why the last one was rejected.
    pub last_rejection: Option<String>,
    /// The decimated signals for the page.
    pub plot: Decimator,
    /// The simulated scene it was recorded in, if it was simulated.
    pub scene: Option<SimulatedScene>,
    /// Number of samples saved, in [`Take::chunks`] CSV files.
    saved_samples: usize,
    /// Number of CSV files holding the saved samples, in order.
    chunks: usize,
}

impl Take {
    /// A take about to be recorded.
    pub fn new(source: String) -> Take {
        Take {
            source,
            ..Take::default()
        }
    }
}

/// A teaching session.
#[derive(Debug)]
pub struct Session {
    /// Its id, also the name of its directory.
    pub id: String,
    /// A name for people.
    pub name: String,
    /// Creation time, seconds since the Unix epoch.
    pub created: u64,
    /// The recordings; take 0 is the main demonstration.
    pub takes: Vec<Take>,
    /// Edits in effect, oldest first.
    pub done: Vec<Edit>,
    /// Undone edits, the most recently undone last.
    pub undone: Vec<Edit>,
    /// The segment the next recording will replace.
    pub pending_replace: Option<SegmentRef>,
    /// The take being recorded.
    pub live_take: Option<usize>,
    /// The name of the model the takes are recognised with ([`BASE_MODEL`] or a file of the
    /// models directory).
    pub model: String,
    /// What the teacher should know about the last change of model (kept in `session.json`).
    pub notice: Option<String>,
    /// The running or last adaptation, if any since the session was loaded.
    pub adapt: Option<AdaptStatus>,
    /// The running or last run on the simulated robot, if any since the session was loaded.
    pub execution: Option<ExecutionStatus>,
}

impl Takes for Session {
    fn samples(&self, take: usize) -> &[Sample] {
        self.takes.get(take).map_or(&[], |t| &t.samples)
    }

    fn final_segments(&self, take: usize) -> Vec<TaskSegment> {
        self.takes.get(take).map_or_else(Vec::new, |t| {
            t.task
                .segments
                .iter()
                .filter(|s| s.stage == Stage::Final)
                .cloned()
                .collect()
        })
    }
}

/// A correction or navigation request from the page; segments are named by their position in
/// the program list the page shows.
#[derive(Clone, Debug, Deserialize)]
#[serde(tag = "op", rename_all = "snake_case")]
pub enum EditRequest {
    /// Give segment `position` the skill `label`.
    Relabel {
        /// Position in the program.
        position: usize,
        /// The new skill.
        label: Skill,
    },
    /// Delete segment `position`.
    Delete {
        /// Position in the program.
        position: usize,
    },
    /// Merge segment `position` with the next one.
    Merge {
        /// Position in the program.
        position: usize,
    },
    /// Split segment `position` at `time` (seconds, the recording's clock).
    Split {
        /// Position in the program.
        position: usize,
        /// Where to cut.
        time: f64,
    },
    /// The next recording replaces segment `position`.
    Replace {
        /// Position in the program.
        position: usize,
    },
    /// Set the editable parameter `name` of segment `position` ([`parameters::EDITABLE`]).
    SetParameter {
        /// Position in the program.
        position: usize,
        /// The parameter, e.g. `target_force`.
        name: String,
        /// The new value, in the units of `TASK_FORMAT.md` (N, s, m).
        value: f64,
    },
    /// Carry segment `position` out as `skill` ([`parameters::EXCHANGEABLE`]).
    Exchange {
        /// Position in the program.
        position: usize,
        /// The skill to carry it out as.
        skill: Skill,
    },
    /// Forget a pending replacement.
    CancelReplace,
    /// Undo the last edit.
    Undo,
    /// Redo the last undone edit.
    Redo,
}

/// A segment as the page shows it in the program list.
#[derive(Clone, Debug, Serialize)]
pub struct ProgramEntry {
    /// The take the segment's times refer to.
    pub take: usize,
    /// Whether corrections may address it (only final segments).
    pub editable: bool,
    /// The skill the demonstration shows there: `label` unless the skill was exchanged.
    pub demonstrated: Skill,
    /// The parameters the teacher can change, with their values (and the demonstrated values
    /// of those changed).
    pub editable_parameters: Vec<ParameterView>,
    /// The segment.
    #[serde(flatten)]
    pub segment: TaskSegment,
}

impl ProgramEntry {
    /// A segment of the edited program.
    fn edited(segment: ProgramSegment) -> ProgramEntry {
        let editable_parameters = segment
            .segment
            .parameters
            .specific
            .as_ref()
            .map(|spec| parameters::views(spec, |name| segment.original.get(name).copied()))
            .unwrap_or_default();
        ProgramEntry {
            take: segment.take,
            editable: true,
            demonstrated: segment.demonstrated,
            editable_parameters,
            segment: segment.segment,
        }
    }

    /// A segment still being recognised: nothing about it can be edited yet.
    fn recognising(segment: TaskSegment) -> ProgramEntry {
        ProgramEntry {
            take: 0,
            editable: false,
            demonstrated: segment.label,
            editable_parameters: Vec::new(),
            segment,
        }
    }
}

/// The recording part of a take as the page receives it.
#[derive(Clone, Debug, Serialize)]
pub struct TakeView {
    /// Where the samples came from.
    pub source: String,
    /// Accepted samples.
    pub accepted: usize,
    /// Rejected samples.
    pub rejected: usize,
    /// Why the last one was rejected.
    pub last_rejection: Option<String>,
    /// Whether the recording has ended.
    pub finished: bool,
    /// The decimated signals.
    pub points: Vec<PlotPoint>,
    /// The recogniser's task representation (with its stages).
    pub task: TaskProgram,
}

/// Everything the page needs to draw a session.
#[derive(Clone, Debug, Serialize)]
pub struct SessionView {
    /// Session id.
    pub id: String,
    /// Session name.
    pub name: String,
    /// The recordings.
    pub takes: Vec<TakeView>,
    /// The state of the program and its edits.
    #[serde(flatten)]
    pub program: ProgramView,
    /// The name of the model in use.
    pub model: String,
    /// What the teacher should know about the last change of model.
    pub notice: Option<String>,
    /// The running or last adaptation.
    pub adapt: Option<AdaptStatus>,
    /// The running or last run on the simulated robot.
    pub execution: Option<ExecutionStatus>,
}

/// The edited program with what can be done to it.
#[derive(Clone, Debug, Serialize)]
pub struct ProgramView {
    /// The edited program followed by the main take's segments that are not final yet.
    pub program: Vec<ProgramEntry>,
    /// Whether there is an edit to undo.
    pub can_undo: bool,
    /// Whether there is an undone edit to redo.
    pub can_redo: bool,
    /// Position of the segment waiting for a replacement.
    pub pending_replace: Option<usize>,
    /// The take being recorded.
    pub live_take: Option<usize>,
    /// Whether the main demonstration has a simulated scene, so the program can run on the
    /// simulated robot (here, as a recording that starts makes it so).
    pub simulated_scene: bool,
    /// Whether the program has changed since it last ran on the simulated robot (`None`: it
    /// has not run).
    pub execution_outdated: Option<bool>,
}

/// The time-line representation of \[51\] of one take: Douglas-Peucker points of the
/// trajectory and the gripper events, with where they are.
#[derive(Clone, Debug, Serialize)]
pub struct TimelineView {
    /// The Douglas-Peucker tolerance, metres.
    pub epsilon: f64,
    /// Notable trajectory points, both ends included.
    pub points: Vec<TimelinePoint>,
    /// Changes of the gripper state.
    pub gripper_events: Vec<TimelinePoint>,
}

/// A point of the time-line representation.
#[derive(Clone, Debug, Serialize)]
pub struct TimelinePoint {
    /// Time, seconds.
    pub time: f64,
    /// Sensor position, metres.
    pub position: [f64; 3],
    /// For gripper events, the state the gripper changed to.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gripper: Option<GripperState>,
}

/// Summary of a session for the session list.
#[derive(Clone, Debug, Serialize)]
pub struct SessionSummary {
    /// Session id.
    pub id: String,
    /// Session name.
    pub name: String,
    /// Creation time, seconds since the Unix epoch.
    pub created: u64,
    /// Number of segments in the program.
    pub segments: usize,
    /// Whether a source is feeding it.
    pub recording: bool,
}

impl Session {
    /// The edited program of final segments.
    pub fn edited(&self) -> Vec<ProgramSegment> {
        edit::edited_program(self, &self.done)
    }

    /// The program list the page shows: the edited program, then the segments of the main take
    /// that are still preliminary or being predicted.
    pub fn program_view(&self) -> ProgramView {
        let edited = self.edited();
        let pending_replace = self
            .pending_replace
            .and_then(|r| edited.iter().position(|s| s.reference() == r));
        let execution_outdated = self.execution.as_ref().and_then(|_| {
            let segments: Vec<TaskSegment> = edited.iter().map(|s| s.segment.clone()).collect();
            self.execution_outdated(&edit::export(&segments))
        });
        let mut program: Vec<ProgramEntry> = edited.into_iter().map(ProgramEntry::edited).collect();
        if let Some(main) = self.takes.first() {
            program.extend(
                main.task
                    .segments
                    .iter()
                    .filter(|s| s.stage != Stage::Final)
                    .cloned()
                    .map(ProgramEntry::recognising),
            );
        }
        ProgramView {
            program,
            can_undo: !self.done.is_empty(),
            can_redo: !self.undone.is_empty(),
            pending_replace,
            live_take: self.live_take,
            simulated_scene: self.simulated_scene().is_some(),
            execution_outdated,
        }
    }

    /// The whole session for the page.
    pub fn view(&self) -> SessionView {
        SessionView {
            id: self.id.clone(),
            name: self.name.clone(),
            takes: self
                .takes
                .iter()
                .map(|take| TakeView {
                    source: take.source.clone(),
                    accepted: take.samples.len(),
                    rejected: take.rejected,
                    last_rejection: take.last_rejection.clone(),
                    finished: take.finished,
                    points: take.plot.points().collect(),
                    task: take.task.clone(),
                })
                .collect(),
            program: self.program_view(),
            model: self.model.clone(),
            notice: self.notice.clone(),
            adapt: self.adapt.clone(),
            execution: self.execution.clone(),
        }
    }

    /// The exported task program (engine schema).
    pub fn export(&self) -> TaskProgram {
        let segments: Vec<TaskSegment> = self.edited().into_iter().map(|s| s.segment).collect();
        edit::export(&segments)
    }

    /// The time-line representation of \[51\] of `take`, simplified with `epsilon` metres; `None`
    /// if there is no such take.
    pub fn timeline(&self, take: usize, epsilon: f64) -> Option<TimelineView> {
        let samples = &self.takes.get(take)?.samples;
        let at = |time: f64, gripper: bool| {
            // The events are sample times: find the sample to report its position and state.
            let index = samples
                .partition_point(|s| s.time < time)
                .min(samples.len() - 1);
            let sample = &samples[index];
            TimelinePoint {
                time,
                position: sample.position.into(),
                gripper: gripper.then_some(sample.gripper_state),
            }
        };
        let (Some(first), Some(last)) = (samples.first(), samples.last()) else {
            return Some(TimelineView {
                epsilon,
                points: Vec::new(),
                gripper_events: Vec::new(),
            });
        };
        let timeline = skillseg_eval::Timeline::of(samples, epsilon);
        let interior = timeline.notable_points.iter().map(|&t| at(t, false));
        Some(TimelineView {
            epsilon,
            points: std::iter::once(at(first.time, false))
                .chain(interior)
                .chain(std::iter::once(at(last.time, false)))
                .collect(),
            gripper_events: timeline
                .gripper_events
                .iter()
                .map(|&t| at(t, true))
                .collect(),
        })
    }

    fn summary(&self) -> SessionSummary {
        SessionSummary {
            id: self.id.clone(),
            name: self.name.clone(),
            created: self.created,
            segments: self.edited().len(),
            recording: self.live_take.is_some(),
        }
    }

    /// Applies a request from the page.
    pub fn request(&mut self, request: EditRequest) -> Result<(), SessionError> {
        // The adaptation resets the log when it ends: an edit now would be lost.
        if self.adapting() {
            return Err(SessionError::Adapting);
        }
        let edited = self.edited();
        let shown = self.program_view().program.len();
        let segment_at = |position: usize| -> Result<SegmentRef, SessionError> {
            match edited.get(position) {
                Some(segment) => Ok(segment.reference()),
                None if position < shown => Err(SessionError::NotFinal(position)),
                None => Err(SessionError::NoSuchPosition(position)),
            }
        };
        let edit = match request {
            EditRequest::Relabel { position, label } => Edit::Relabel {
                segment: segment_at(position)?,
                label,
            },
            EditRequest::Delete { position } => Edit::Delete {
                segment: segment_at(position)?,
            },
            EditRequest::Merge { position } => Edit::Merge {
                segment: segment_at(position)?,
                next: segment_at(position.saturating_add(1))?,
            },
            EditRequest::Split { position, time } => Edit::Split {
                segment: segment_at(position)?,
                time,
            },
            EditRequest::Replace { position } => {
                self.pending_replace = Some(segment_at(position)?);
                return Ok(());
            }
            EditRequest::SetParameter {
                position,
                name,
                value,
            } => Edit::SetParameter {
                segment: segment_at(position)?,
                name,
                value,
            },
            EditRequest::Exchange { position, skill } => Edit::Exchange {
                segment: segment_at(position)?,
                skill,
            },
            EditRequest::CancelReplace => {
                self.pending_replace = None;
                return Ok(());
            }
            EditRequest::Undo => {
                let edit = self.done.pop().ok_or(SessionError::NothingTo("undo"))?;
                self.undone.push(edit);
                return Ok(());
            }
            EditRequest::Redo => {
                let edit = self.undone.pop().ok_or(SessionError::NothingTo("redo"))?;
                self.done.push(edit);
                return Ok(());
            }
        };
        self.push_edit(edit)
    }

    /// Checks an edit against the current program and adds it to the log.
    fn push_edit(&mut self, edit: Edit) -> Result<(), SessionError> {
        let mut program = self.edited();
        edit::apply(&mut program, &edit, self)?;
        self.done.push(edit);
        self.undone.clear();
        Ok(())
    }

    /// Claims the take the next recording goes into and marks the session as recording.
    pub fn begin_take(&mut self, source: String) -> Result<usize, SessionError> {
        if self.live_take.is_some() {
            return Err(SessionError::Busy);
        }
        if self.adapting() {
            return Err(SessionError::Adapting);
        }
        // A main recording that never got a sample (say, a stream of bad lines) is no
        // demonstration: record it again.
        if self.takes.len() == 1 && self.takes[0].samples.is_empty() {
            self.takes.clear();
        }
        let take = match (self.takes.is_empty(), self.pending_replace) {
            (true, _) => 0,
            (false, Some(_)) => self.takes.len(),
            (false, None) => return Err(SessionError::AlreadyRecorded),
        };
        self.takes.push(Take::new(source));
        self.live_take = Some(take);
        Ok(take)
    }

    /// Whether an adaptation of the session is running.
    pub fn adapting(&self) -> bool {
        self.adapt.as_ref().is_some_and(|status| status.running)
    }

    /// Takes `tasks` (one per take, recognised by `model`) as what the takes are now and
    /// forgets the edit log: its edits name segments of the old recognition, which need not
    /// exist any more. `notice` tells the teacher so.
    pub fn recognised_again(&mut self, model: &str, tasks: Vec<TaskProgram>, notice: String) {
        for (take, task) in self.takes.iter_mut().zip(tasks) {
            take.task = task;
        }
        self.done.clear();
        self.undone.clear();
        self.pending_replace = None;
        self.model = model.to_owned();
        self.notice = Some(notice);
    }

    /// Ends the recording of `take`; a replacement recording takes the place of the segment
    /// it was recorded for.
    pub fn end_take(&mut self, take: usize) -> Result<(), SessionError> {
        self.live_take = None;
        if let Some(t) = self.takes.get_mut(take) {
            t.finished = true;
            t.plot.finish();
        }
        if take > 0
            && let Some(segment) = self.pending_replace.take()
        {
            self.push_edit(Edit::Replace { segment, take })?;
        }
        Ok(())
    }

    /// Writes the session, each file atomically: the samples each take received since the last
    /// save as one more CSV v1 chunk (so a save costs what is new, not the whole recording),
    /// then `session.json`, which says how many chunks count.
    pub fn save(&mut self, directory: &Path) -> Result<(), SessionError> {
        let storage = |err: skillseg_io::FileError| SessionError::Storage(err.to_string());
        std::fs::create_dir_all(directory)
            .map_err(|err| SessionError::Storage(format!("{}: {err}", directory.display())))?;
        for (index, take) in self.takes.iter_mut().enumerate() {
            let Some(new) = take
                .samples
                .get(take.saved_samples..)
                .filter(|n| !n.is_empty())
            else {
                continue;
            };
            write_atomic(directory.join(chunk_file(index, take.chunks)), |output| {
                let mut writer = DemoWriter::new(output, false)?;
                for sample in new {
                    writer.push(sample, None)?;
                }
                writer.into_inner().map(drop)
            })
            .map_err(storage)?;
            take.saved_samples = take.samples.len();
            take.chunks += 1;
        }
        let file = SessionFile {
            version: SESSION_FILE_VERSION,
            id: self.id.clone(),
            name: self.name.clone(),
            created: self.created,
            takes: self
                .takes
                .iter()
                .map(|take| TakeFile {
                    source: take.source.clone(),
                    finished: take.finished,
                    rejected: take.rejected,
                    last_rejection: take.last_rejection.clone(),
                    task: take.task.clone(),
                    chunks: take.chunks,
                    scene: take.scene.clone(),
                })
                .collect(),
            done: self.done.clone(),
            undone: self.undone.clone(),
            pending_replace: self.pending_replace,
            segments: Some(self.edited().len()),
            model: self.model.clone(),
            notice: self.notice.clone(),
        };
        write_json(directory.join(SESSION_FILE), &file).map_err(storage)
    }

    /// Reads a saved session and the model it uses, from `models`. A take whose recording was
    /// cut off by a restart is recognised again from its saved samples, so it comes back
    /// final. A session whose model file is gone opens with the base model and says so.
    pub(crate) fn load(
        directory: &Path,
        models: &Models,
    ) -> Result<(Session, Arc<LoadedModel>), SessionError> {
        let mut file: SessionFile = skillseg_io::read_json(directory.join(SESSION_FILE))
            .map_err(|err| SessionError::Storage(err.to_string()))?;
        let loaded = match models.get(&file.model) {
            Ok(loaded) => loaded,
            Err(err) => {
                eprintln!("warning: session {}: {err}; using the base model", file.id);
                file.notice = Some(format!(
                    "this session used the model {:?}, which cannot be loaded ({err}); it \
                     opened with the base model",
                    file.model
                ));
                file.model = BASE_MODEL.to_owned();
                Arc::clone(models.base())
            }
        };
        let model = &loaded.model;
        let mut takes = Vec::with_capacity(file.takes.len());
        for (index, saved) in file.takes.into_iter().enumerate() {
            // A chunk written after the last session.json (a crash in between) is not counted.
            let mut samples = Vec::new();
            for chunk in 0..saved.chunks {
                let demo = read_demonstration(directory.join(chunk_file(index, chunk)))
                    .map_err(|err| SessionError::Storage(err.to_string()))?;
                samples.extend(demo.into_parts().1);
            }
            let mut plot = Decimator::default();
            samples.iter().for_each(|s| plot.push(s));
            plot.finish();
            let task = if saved.finished {
                saved.task
            } else {
                recognise_all(model, &samples)
            };
            takes.push(Take {
                source: saved.source,
                saved_samples: samples.len(),
                chunks: saved.chunks,
                samples,
                task,
                finished: true,
                rejected: saved.rejected,
                last_rejection: saved.last_rejection,
                plot,
                scene: saved.scene,
            });
        }
        let session = Session {
            id: file.id,
            name: file.name,
            created: file.created,
            takes,
            done: file.done,
            undone: file.undone,
            pending_replace: file.pending_replace,
            live_take: None,
            model: file.model,
            notice: file.notice,
            adapt: None,
            execution: None,
        };
        Ok((session, loaded))
    }
}

/// Runs a whole recording through the online recogniser and finishes it.
pub fn recognise_all(model: &Arc<RecognizerModel>, samples: &[Sample]) -> TaskProgram {
    let mut recognizer = OnlineRecognizer::new(Arc::clone(model));
    for sample in samples {
        recognizer.push(sample);
    }
    recognizer.finish();
    recognizer.task()
}

/// The `chunk`-th CSV file of the samples of take `take`.
fn chunk_file(take: usize, chunk: usize) -> String {
    format!("take-{take}-{chunk:06}.csv")
}

#[derive(Serialize, Deserialize)]
struct TakeFile {
    source: String,
    finished: bool,
    rejected: usize,
    last_rejection: Option<String>,
    task: TaskProgram,
    chunks: usize,
    /// The simulated scene of the take; absent for recordings and in older files.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    scene: Option<SimulatedScene>,
}

/// `session.json`: everything but the samples, which are in CSV v1 chunks per take.
#[derive(Serialize, Deserialize)]
struct SessionFile {
    version: u32,
    id: String,
    name: String,
    created: u64,
    takes: Vec<TakeFile>,
    done: Vec<Edit>,
    undone: Vec<Edit>,
    pending_replace: Option<SegmentRef>,
    /// Length of the edited program, so the session list need not load the session; absent
    /// in older files.
    #[serde(default)]
    segments: Option<usize>,
    /// The model the takes are recognised with; the base model in older files.
    #[serde(default = "base_model_name")]
    model: String,
    /// What the teacher should know about the last change of model.
    #[serde(default)]
    notice: Option<String>,
}

fn base_model_name() -> String {
    BASE_MODEL.to_owned()
}

/// The part of `session.json` the session list needs, so listing skips the takes and edits.
#[derive(Deserialize)]
struct SessionFileSummary {
    id: String,
    name: String,
    created: u64,
    #[serde(default)]
    segments: Option<usize>,
}

/// A session in memory, shared by the requests and the recording thread.
#[derive(Debug)]
pub struct SessionHandle {
    /// Its directory.
    pub directory: PathBuf,
    state: Mutex<Session>,
    /// Pushes to the pages watching the session (JSON text of one message each).
    pub events: broadcast::Sender<Arc<str>>,
    /// Set to stop the running source.
    stop: Mutex<Option<Arc<AtomicBool>>>,
    /// The recording thread, joined on shutdown so that its last save completes.
    thread: Mutex<Option<std::thread::JoinHandle<()>>>,
    /// The model of [`Session::model`], changed only with it.
    model: Mutex<Arc<LoadedModel>>,
}

impl SessionHandle {
    fn new(directory: PathBuf, session: Session, model: Arc<LoadedModel>) -> SessionHandle {
        SessionHandle {
            directory,
            model: Mutex::new(model),
            state: Mutex::new(session),
            events: broadcast::channel(256).0,
            stop: Mutex::new(None),
            thread: Mutex::new(None),
        }
    }

    /// Locks the session. A panic while it was locked leaves data that is still consistent
    /// enough to show and save, so the lock is taken over rather than propagating the panic.
    pub fn lock(&self) -> MutexGuard<'_, Session> {
        self.state
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// Locks the session if nobody else has it locked (a poisoned lock is taken over, as in
    /// [`SessionHandle::lock`]).
    fn try_lock(&self) -> Option<MutexGuard<'_, Session>> {
        match self.state.try_lock() {
            Ok(session) => Some(session),
            Err(TryLockError::Poisoned(poisoned)) => Some(poisoned.into_inner()),
            Err(TryLockError::WouldBlock) => None,
        }
    }

    /// The model the session recognises with.
    pub fn model(&self) -> Arc<LoadedModel> {
        Arc::clone(&self.model.lock().unwrap_or_else(|p| p.into_inner()))
    }

    /// Switches the session to `model` (already recognised with it, see
    /// [`Session::recognised_again`]), under the session's lock so both change together.
    pub fn set_model(&self, session: &mut Session, model: Arc<LoadedModel>) {
        session.model = model.name.clone();
        *self.model.lock().unwrap_or_else(|p| p.into_inner()) = model;
    }

    /// Sends the whole session to the watching pages (after its takes were recognised again).
    pub fn broadcast_state(&self) {
        let view = self.lock().view();
        self.broadcast(&serde_json::json!({"type": "state", "state": view}));
    }

    /// Sends a message to every watching page; nobody watching is fine.
    pub fn broadcast(&self, message: &impl Serialize) {
        if let Ok(text) = serde_json::to_string(message) {
            let _ = self.events.send(text.into());
        }
    }

    /// Sends the state of the run on the simulated robot to the watching pages.
    pub fn broadcast_execution(&self) {
        let status = self.lock().execution.clone();
        self.broadcast(&serde_json::json!({"type": "execution", "execution": status}));
    }

    /// Sends the program and its edit state to the watching pages.
    pub fn broadcast_program(&self) {
        let view = self.lock().program_view();
        self.broadcast(&serde_json::json!({"type": "program", "state": view}));
    }

    /// Claims a take for a new recording; returns it with the flag that stops it.
    pub fn begin(&self, source: String) -> Result<(usize, Arc<AtomicBool>), SessionError> {
        let take = self.lock().begin_take(source)?;
        let stop = Arc::new(AtomicBool::new(false));
        *self.stop.lock().unwrap_or_else(|p| p.into_inner()) = Some(Arc::clone(&stop));
        Ok((take, stop))
    }

    /// Remembers the thread recording into the session.
    pub fn set_thread(&self, thread: std::thread::JoinHandle<()>) {
        *self.thread.lock().unwrap_or_else(|p| p.into_inner()) = Some(thread);
    }

    /// Asks the running source to stop; false if none runs.
    pub fn stop(&self) -> bool {
        match self.stop.lock().unwrap_or_else(|p| p.into_inner()).take() {
            Some(flag) => {
                flag.store(true, Ordering::Relaxed);
                true
            }
            None => false,
        }
    }

    /// Saves the session, logging rather than failing: the session goes on in memory.
    pub fn save(&self) -> Result<(), SessionError> {
        self.lock().save(&self.directory)
    }
}

/// The models directory of a sessions directory unless `--models` names another:
/// `SESSIONS/models`, so the sessions and the models they use move together. Session ids are
/// generated (hexadecimal time and a counter), so no session is ever called `models`.
pub fn default_models_directory(sessions: &Path) -> PathBuf {
    sessions.join("models")
}

/// How many sessions [`Hub::new`] keeps in memory; busy sessions stay beyond it.
pub const DEFAULT_RESIDENT_LIMIT: usize = 8;

/// All sessions: those in memory and those saved in the sessions directory.
///
/// A session is loaded on first use and stays in memory while it is used. Only a bounded
/// number stay resident: after every [`Hub::get`] and [`Hub::create`], the least recently used
/// sessions beyond the limit are saved and dropped, provided they are idle (no request, no
/// recording, no page watching them); one whose save fails stays. An evicted session is loaded
/// again on its next use. [`Hub::list`] reads only `session.json` of sessions not in memory.
#[derive(Debug)]
pub struct Hub {
    directory: PathBuf,
    /// The models sessions recognise with.
    pub models: Arc<Models>,
    residents: Mutex<Residents>,
    counter: AtomicU64,
    resident_limit: usize,
    /// How uploaded recordings in other layouts are read.
    columns: ColumnMap,
}

/// The sessions in memory, with when each was last handed out.
#[derive(Debug, Default)]
struct Residents {
    by_id: HashMap<String, Resident>,
    /// Advances at every `get` and `create`; orders the `last_used` stamps.
    clock: u64,
}

/// A session in memory.
#[derive(Debug)]
struct Resident {
    handle: Arc<SessionHandle>,
    /// [`Residents::clock`] when it was last handed out.
    last_used: u64,
}

impl Residents {
    /// Hands out the resident session `id`, stamped as the most recently used.
    fn hand_out(&mut self, id: &str) -> Option<Arc<SessionHandle>> {
        let resident = self.by_id.get_mut(id)?;
        self.clock += 1;
        resident.last_used = self.clock;
        Some(Arc::clone(&resident.handle))
    }

    /// Makes `handle` the resident session `id`, unless another request loaded it meanwhile,
    /// and hands out the resident one, stamped as the most recently used.
    fn insert(&mut self, id: &str, handle: Arc<SessionHandle>) -> Arc<SessionHandle> {
        self.clock += 1;
        let resident = self.by_id.entry(id.to_owned()).or_insert(Resident {
            handle,
            last_used: 0,
        });
        resident.last_used = self.clock;
        Arc::clone(&resident.handle)
    }
}

impl Resident {
    /// Whether the session can be dropped: the hub holds the only reference (so no request,
    /// recording thread or event stream has it), nobody is subscribed, nothing is recording
    /// and its lock is free. Called under the hub lock, so it must not wait for the session.
    fn is_idle(&self) -> bool {
        Arc::strong_count(&self.handle) == 1
            && self.handle.events.receiver_count() == 0
            && self
                .handle
                .try_lock()
                .is_some_and(|session| session.live_take.is_none())
    }
}

fn now_unix() -> std::time::Duration {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default()
}

impl Hub {
    /// A hub keeping its sessions under `directory` and at most [`DEFAULT_RESIDENT_LIMIT`] of
    /// them in memory, busy ones aside, recognising with `model` (which cannot be adapted:
    /// see [`Hub::with_models`]), its models directory the default one.
    pub fn new(directory: PathBuf, model: Arc<RecognizerModel>) -> Hub {
        let models = Models::new(
            default_models_directory(&directory),
            LoadedModel::untracked(model),
        );
        Hub::with_models(directory, models)
    }

    /// A hub keeping its sessions under `directory` and at most [`DEFAULT_RESIDENT_LIMIT`] of
    /// them in memory, busy ones aside, with `models`.
    pub fn with_models(directory: PathBuf, models: Models) -> Hub {
        Hub {
            directory,
            models: Arc::new(models),
            residents: Mutex::new(Residents::default()),
            counter: AtomicU64::new(0),
            resident_limit: DEFAULT_RESIDENT_LIMIT,
            columns: ColumnMap::default(),
        }
    }

    /// The same hub reading uploaded recordings that are not CSV v1 through `columns`.
    pub fn with_columns(self, columns: ColumnMap) -> Hub {
        Hub { columns, ..self }
    }

    /// The column map uploaded recordings in other layouts are read with.
    pub fn columns(&self) -> &ColumnMap {
        &self.columns
    }

    /// The same hub keeping at most `limit` sessions in memory, busy ones aside (0: only the
    /// busy ones).
    pub fn with_resident_limit(self, limit: usize) -> Hub {
        Hub {
            resident_limit: limit,
            ..self
        }
    }

    /// Number of sessions in memory now, busy ones included (for tests and monitoring).
    pub fn resident_sessions(&self) -> usize {
        self.residents().by_id.len()
    }

    /// Locks the resident sessions. Never held while waiting for a session's lock: a request
    /// holding a session may come here.
    fn residents(&self) -> MutexGuard<'_, Residents> {
        self.residents.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Creates and saves a new, empty session recognising with the model `model` (the base
    /// model without one). Blocking: the model may be read from its file.
    pub fn create(
        &self,
        name: Option<String>,
        model: Option<&str>,
    ) -> Result<Arc<SessionHandle>, SessionError> {
        let model = self.models.get(model.unwrap_or(BASE_MODEL))?;
        let now = now_unix();
        let count = self.counter.fetch_add(1, Ordering::Relaxed);
        // Time first, so ids sort by creation; the counter separates ids of one nanosecond.
        let id = format!("{:016x}-{count:x}", now.as_nanos() as u64);
        let name = name
            .map(|n| n.chars().filter(|c| !c.is_control()).take(80).collect())
            .filter(|n: &String| !n.trim().is_empty())
            .unwrap_or_else(|| format!("session {id}"));
        let session = Session {
            id: id.clone(),
            name,
            created: now.as_secs(),
            takes: Vec::new(),
            done: Vec::new(),
            undone: Vec::new(),
            pending_replace: None,
            live_take: None,
            model: model.name.clone(),
            notice: None,
            adapt: None,
            execution: None,
        };
        let directory = self.directory.join(&id);
        let handle = Arc::new(SessionHandle::new(directory, session, model));
        handle.save()?;
        let handle = self.residents().insert(&id, handle);
        self.evict_idle_beyond_limit();
        Ok(handle)
    }

    /// The session `id`, loaded from disk if it is not in memory.
    pub fn get(&self, id: &str) -> Result<Arc<SessionHandle>, SessionError> {
        validate_id(id)?;
        let resident = self.residents().hand_out(id);
        let handle = match resident {
            Some(handle) => handle,
            None => {
                let directory = self.directory.join(id);
                if !directory.join(SESSION_FILE).is_file() {
                    return Err(SessionError::NotFound);
                }
                let (session, model) = Session::load(&directory, &self.models)?;
                let handle = Arc::new(SessionHandle::new(directory, session, model));
                self.residents().insert(id, handle)
            }
        };
        // Our reference keeps `handle` itself from being evicted.
        self.evict_idle_beyond_limit();
        Ok(handle)
    }

    /// Saves and drops the least recently used idle sessions beyond the resident limit. The
    /// saves run outside the hub lock (they write and sync files); a session is dropped only
    /// if nobody was handed it meanwhile, and kept if its save fails.
    fn evict_idle_beyond_limit(&self) {
        let candidates: Vec<(String, u64, Arc<SessionHandle>)> = {
            let residents = self.residents();
            let excess = residents.by_id.len().saturating_sub(self.resident_limit);
            if excess == 0 {
                return;
            }
            let mut idle: Vec<_> = residents
                .by_id
                .iter()
                .filter(|(_, resident)| resident.is_idle())
                .map(|(id, resident)| {
                    (id.clone(), resident.last_used, Arc::clone(&resident.handle))
                })
                .collect();
            idle.sort_unstable_by_key(|&(_, last_used, _)| last_used);
            idle.truncate(excess);
            idle
        };
        for (id, last_used, handle) in candidates {
            // Locked by now means handed out meanwhile: it is in use, keep it.
            let Some(saved) = handle
                .try_lock()
                .map(|mut session| session.save(&handle.directory))
            else {
                continue;
            };
            if let Err(err) = saved {
                eprintln!("warning: session {id} stays in memory, saving it failed: {err}");
                continue;
            }
            let mut residents = self.residents();
            // Every new user gets the session through `get`, which moves `last_used`: if it
            // has not moved, nothing changed since the save.
            if residents
                .by_id
                .get(&id)
                .is_some_and(|resident| resident.last_used == last_used)
            {
                residents.by_id.remove(&id);
            }
        }
    }

    /// Stops every running source; each recording finishes, becomes final and is saved.
    pub fn stop_all(&self) {
        let handles: Vec<_> = self
            .residents()
            .by_id
            .values()
            .map(|resident| Arc::clone(&resident.handle))
            .collect();
        for handle in handles {
            handle.stop();
            // The thread notices within its publish interval, finishes and saves.
            let thread = handle
                .thread
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .take();
            if let Some(thread) = thread {
                let _ = thread.join();
            }
        }
    }

    /// Every saved session, newest first. Sessions that fail to load are left out.
    pub fn list(&self) -> Vec<SessionSummary> {
        let Ok(entries) = std::fs::read_dir(&self.directory) else {
            return Vec::new();
        };
        let mut summaries: Vec<SessionSummary> = entries
            .filter_map(Result::ok)
            .filter_map(|entry| entry.file_name().into_string().ok())
            .filter(|id| validate_id(id).is_ok())
            .filter_map(|id| self.summary(&id))
            .collect();
        summaries.sort_by(|a, b| b.id.cmp(&a.id));
        summaries
    }

    /// The summary of session `id`: from memory if it is resident (listing does not count as
    /// use), else from its `session.json`.
    fn summary(&self, id: &str) -> Option<SessionSummary> {
        let resident = self
            .residents()
            .by_id
            .get(id)
            .map(|resident| Arc::clone(&resident.handle));
        if let Some(handle) = resident {
            return Some(handle.lock().summary());
        }
        let file: SessionFileSummary =
            skillseg_io::read_json(self.directory.join(id).join(SESSION_FILE)).ok()?;
        match file.segments {
            Some(segments) => Some(SessionSummary {
                id: file.id,
                name: file.name,
                created: file.created,
                segments,
                recording: false,
            }),
            // Saved before session.json counted the segments: only loading tells.
            None => self.get(id).ok().map(|handle| handle.lock().summary()),
        }
    }
}
