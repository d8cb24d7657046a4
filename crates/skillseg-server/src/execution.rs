//! "Run on the simulated robot" (paper §4.1 step 9: the teacher watches the robot carry out
//! the current task representation): the session's edited program executed by
//! `skillseg-exec` in the scene its demonstration was simulated in, the execution recognised
//! again with the session's model, and the per-skill outcomes.
//!
//! Only a demonstration with a simulated scene can be run: the built-in simulated
//! demonstration, or `serve --replay` of a simulated file with the `manifest.json` written
//! beside it. Segments put in by a replacement must come from a take recorded in the same
//! scene. The last execution is kept in memory with the session (not saved: run it again
//! after a restart).

use crate::edit;
use crate::plot::{Decimator, PlotPoint};
use crate::session::{Session, SessionError};
use serde::{Deserialize, Serialize};
use skillseg_core::{Sample, Skill, label_runs};
use skillseg_exec::{Check, SkillOutcome};
use skillseg_recognize::{RecognizerModel, TaskProgram};
use skillseg_sim::{Robot, Scene, SetupParams};
use std::sync::Arc;

/// Seed of the robot's sensor noise and the trajectory models unless the request names one
/// (that of `skillseg execute`).
pub const DEFAULT_SEED: u64 = 1;

/// The world a demonstration was simulated in: enough to set the simulated robot up in it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimulatedScene {
    /// The objects, fixtures and start pose.
    pub scene: Scene,
    /// The sensor, physics and sample rate.
    pub setup: SetupParams,
}

/// What one run needs, taken from the session under its lock so the run itself does not
/// hold it.
#[derive(Debug)]
pub struct Plan {
    /// The edited program as exported, its segments tiling `demonstration`.
    program: TaskProgram,
    /// The samples of every program segment, end to end (segments may come from other takes).
    demonstration: Vec<Sample>,
    scene: SimulatedScene,
}

/// A span of the execution during which the robot carried out one skill.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ExecutedSpan {
    /// The skill.
    pub label: Skill,
    /// First sample's time, s (the execution's clock).
    pub start: f64,
    /// The next span's first sample time (the last sample's at the end), s.
    pub end: f64,
}

/// The outcome of a finished run.
#[derive(Clone, Debug, Serialize)]
pub struct ExecutionResult {
    /// Whether every skill met its goal.
    pub success: bool,
    /// One outcome per program segment, in program order (`segment` is its position).
    pub outcomes: Vec<SkillOutcome>,
    /// The execution recognised again and compared with the program.
    pub check: Check,
    /// What the robot was executing when.
    pub executed: Vec<ExecutedSpan>,
    /// The execution's own recognition (final segments, on the execution's clock).
    pub recognised: TaskProgram,
    /// The decimated signals of the robot's recording, as a take's.
    pub points: Vec<PlotPoint>,
    /// Samples the robot recorded.
    pub samples: usize,
    /// Its sample rate, Hz.
    pub rate_hz: f64,
}

/// The session's last run on the simulated robot.
#[derive(Clone, Debug, Serialize)]
pub struct ExecutionStatus {
    /// Whether it is running now.
    pub running: bool,
    /// The seed of the run.
    pub seed: u64,
    /// Why it failed, if it did.
    pub error: Option<String>,
    /// What it did, once finished.
    pub result: Option<ExecutionResult>,
    /// The program it ran, to tell whether the program has changed since.
    #[serde(skip)]
    pub program: TaskProgram,
}

impl Plan {
    /// Runs the program on the simulated robot and recognises the execution with `model`.
    /// Blocking (seconds): run it off the async runtime.
    pub fn run(self, model: &Arc<RecognizerModel>, seed: u64) -> Result<ExecutionResult, String> {
        let robot = Robot::new(&self.scene.scene, &self.scene.setup, seed);
        let execution = skillseg_exec::execute(&self.program, &self.demonstration, robot, seed)
            .map_err(|err| err.to_string())?;
        let check = skillseg_exec::check(model, &self.program, &execution)
            .map_err(|err| err.to_string())?;
        let recognised = model
            .recognize(&execution.samples)
            .map_err(|err| format!("recognising the execution: {err}"))?
            .task;
        let samples = &execution.samples;
        let executed = label_runs(&execution.labels)
            .into_iter()
            .map(|run| ExecutedSpan {
                label: run.label,
                start: samples[run.range.start].time,
                end: samples
                    .get(run.range.end)
                    .or(samples.last())
                    .map_or(0.0, |s| s.time),
            })
            .collect();
        let mut plot = Decimator::default();
        samples.iter().for_each(|s| plot.push(s));
        plot.finish();
        Ok(ExecutionResult {
            success: execution.success(),
            check,
            executed,
            recognised,
            points: plot.points().collect(),
            samples: samples.len(),
            rate_hz: self.scene.setup.rate_hz,
            outcomes: execution.outcomes,
        })
    }
}

impl Session {
    /// The scene of the main demonstration, if it was simulated.
    pub fn simulated_scene(&self) -> Option<&SimulatedScene> {
        self.takes.first()?.scene.as_ref()
    }

    /// Claims the session for a run of its edited program and returns what the run needs;
    /// the session's execution status says it is running until [`Session::end_execution`].
    pub fn begin_execution(&mut self, seed: u64) -> Result<Plan, SessionError> {
        if self.live_take.is_some() {
            return Err(SessionError::Busy);
        }
        if self.execution.as_ref().is_some_and(|e| e.running) {
            return Err(SessionError::CannotExecute(
                "the program is running on the simulated robot already; wait for it".to_owned(),
            ));
        }
        let scene = self.simulated_scene().cloned().ok_or_else(|| {
            let source = self
                .takes
                .first()
                .map_or("no demonstration", |take| take.source.as_str());
            SessionError::CannotExecute(format!(
                "this session's demonstration ({source}) has no simulated scene to run it in: \
                 only the simulated demonstration, or `skillseg serve --replay` of a file \
                 `skillseg simulate` wrote (with its manifest.json beside it), can run on the \
                 simulated robot"
            ))
        })?;
        let edited = self.edited();
        if edited.is_empty() {
            return Err(SessionError::CannotExecute(
                "the program has no final skills to run".to_owned(),
            ));
        }
        let mut demonstration = Vec::new();
        for (position, entry) in edited.iter().enumerate() {
            let take = &self.takes[entry.take];
            if take.scene.as_ref() != Some(&scene) {
                return Err(SessionError::CannotExecute(format!(
                    "skill {} comes from take {} ({}), which was not recorded in the \
                     demonstration's simulated scene",
                    position + 1,
                    entry.take,
                    take.source
                )));
            }
            let samples = take
                .samples
                .get(entry.segment.start_index..entry.segment.end_index)
                .ok_or(SessionError::NoSuchPosition(position))?;
            demonstration.extend_from_slice(samples);
        }
        let segments: Vec<_> = edited.into_iter().map(|entry| entry.segment).collect();
        let program = edit::export(&segments);
        self.execution = Some(ExecutionStatus {
            running: true,
            seed,
            error: None,
            result: None,
            program: program.clone(),
        });
        Ok(Plan {
            program,
            demonstration,
            scene,
        })
    }

    /// Records the end of the running execution.
    pub fn end_execution(&mut self, outcome: Result<ExecutionResult, String>) {
        if let Some(status) = &mut self.execution {
            status.running = false;
            match outcome {
                Ok(result) => status.result = Some(result),
                Err(error) => status.error = Some(error),
            }
        }
    }

    /// Whether the program differs from the one last run (`None`: none was run).
    pub fn execution_outdated(&self, exported: &TaskProgram) -> Option<bool> {
        self.execution
            .as_ref()
            .map(|status| status.program != *exported)
    }
}
