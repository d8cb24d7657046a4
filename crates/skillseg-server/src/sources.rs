//! Where samples come from besides a robot driver: recorded files, the built-in simulated
//! live demonstration, and recordings from elsewhere as they happen (live ROS 2 topics).

use crate::execution::SimulatedScene;
use crate::routes::MAX_SPEED;
use crate::runner;
use crate::runner::TaskObserver;
use crate::session::{Hub, SessionError, SessionHandle};
use serde::Deserialize;
use skillseg_core::Sample;
use skillseg_io::{DemoReader, ReadErrorKind};
use skillseg_sim::{SimParams, TaskKind};
use skillseg_tabular::ColumnMap;
use std::path::Path;
use std::sync::Arc;

/// A recording to replay into a session.
#[derive(Clone, Debug)]
pub struct Replay {
    /// Shown in the page, e.g. the file name.
    pub source: String,
    /// The samples.
    pub samples: Vec<Sample>,
    /// Times real time.
    pub speed: f64,
    /// The simulated scene the samples were recorded in, so the program can run there (boxed:
    /// it is large, and most replays have none).
    pub scene: Option<Box<SimulatedScene>>,
}

/// The simulated scene a recording was made in, if `skillseg simulate` wrote it (the
/// `manifest.json` beside `path` has its scene), so that its program can run on the simulated
/// robot. A manifest that is there but gives no scene is warned about.
pub fn scene_beside(path: &Path) -> Option<Box<SimulatedScene>> {
    if !skillseg_exec::manifest_beside(path).is_file() {
        return None;
    }
    match skillseg_exec::scene_of(path) {
        Ok((scene, setup)) => Some(Box::new(SimulatedScene { scene, setup })),
        Err(err) => {
            eprintln!("warning: cannot run its program on the simulated robot: {err}");
            None
        }
    }
}

/// Checks a replay speed: positive and at most [`MAX_SPEED`].
pub fn check_speed(speed: f64) -> Result<f64, String> {
    if speed > 0.0 && speed <= MAX_SPEED {
        Ok(speed)
    } else {
        Err(format!("speed {speed} is not in (0, {MAX_SPEED}]"))
    }
}

/// Reads an uploaded CSV file: CSV v1, or another layout by column name through `columns`
/// (a header CSV v1 refuses only for its names or order); the error names the line, column
/// and problem.
pub fn parse_csv(bytes: &[u8], name: &str, columns: &ColumnMap) -> Result<Vec<Sample>, String> {
    let demo = match DemoReader::new(bytes, name).and_then(DemoReader::read_all) {
        Ok(demo) => demo,
        Err(err)
            if matches!(
                err.kind,
                ReadErrorKind::UnknownColumn { .. }
                    | ReadErrorKind::ReorderedColumns { .. }
                    | ReadErrorKind::MissingColumns { .. }
            ) =>
        {
            skillseg_tabular::read_csv_bytes(bytes, name, columns)
                .map_err(|err| err.to_string())?
                .demonstration
        }
        Err(err) => return Err(err.to_string()),
    };
    Ok(demo.into_parts().1)
}

/// The simulated tasks of the paper's user study (§4).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum SimulatedTask {
    /// Stamping: pick the stamp, press it at three spots, put it back (Fig. 10).
    Stamping,
    /// Assembly: peg-in-hole, sliding and contour following (Fig. 11).
    Assembly,
}

/// The built-in simulated live demonstration.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationRequest {
    /// Which task.
    pub task: SimulatedTask,
    /// The simulated teacher, 1-6 (the default model was trained on 1-3).
    #[serde(default = "default_user")]
    pub user: u32,
    /// Sampling rate, Hz.
    #[serde(default = "default_rate")]
    pub rate: f64,
    /// Times real time.
    #[serde(default = "default_speed")]
    pub speed: f64,
}

fn default_user() -> u32 {
    4
}

fn default_rate() -> f64 {
    50.0
}

fn default_speed() -> f64 {
    1.0
}

/// Seed of the simulated demonstrations, that of the default model's training data.
const SIMULATION_SEED: u64 = 42;
/// Highest simulated teacher offered (the simulator's styles repeat beyond the study's six).
const MAX_USER: u32 = 6;

impl SimulationRequest {
    /// Simulates the demonstration (takes a moment: run it off the async runtime).
    pub fn simulate(&self) -> Result<Replay, String> {
        let speed = check_speed(self.speed)?;
        if !(1..=MAX_USER).contains(&self.user) {
            return Err(format!("user {} is not in 1-{MAX_USER}", self.user));
        }
        let params = SimParams {
            users: MAX_USER,
            seed: SIMULATION_SEED,
            rate_hz: self.rate,
            kinds: vec![TaskKind::Stamping, TaskKind::Assembly],
            ..SimParams::default()
        };
        params.check().map_err(|err| err.to_string())?;
        let demo = match self.task {
            SimulatedTask::Stamping => skillseg_sim::simulate_stamping(&params, self.user, None),
            SimulatedTask::Assembly => skillseg_sim::simulate_assembly(&params, self.user, None),
        }
        .map_err(|err| err.to_string())?;
        Ok(Replay {
            source: format!(
                "simulated {} (user {}, {} Hz)",
                demo.name, self.user, self.rate
            ),
            samples: demo.demonstration.into_parts().1,
            speed,
            scene: demo.scene.map(|scene| {
                Box::new(SimulatedScene {
                    scene,
                    setup: demo.setup,
                })
            }),
        })
    }
}

/// Starts replaying `replay` into the session on the async runtime.
pub fn start_replay(handle: &Arc<SessionHandle>, replay: Replay) -> Result<(), SessionError> {
    let feed = runner::start(handle, replay.source)?;
    {
        // The take just claimed; nothing else can claim one while it records.
        let mut session = handle.lock();
        if let Some(take) = session.live_take {
            session.takes[take].scene = replay.scene.map(|scene| *scene);
        }
    }
    tokio::spawn(runner::replay(replay.samples, replay.speed, feed));
    Ok(())
}

/// Recordings that come from elsewhere as they happen, e.g. live ROS 2 topics: each one a
/// channel of samples (its recording ends when the sender is dropped), each recorded into a
/// new session, as a robot driver's stream would be.
pub struct LiveSource {
    /// Shown in the page, e.g. `ROS 2 /wrench`; sessions are named after it.
    pub source: String,
    /// One receiver per recording, in order.
    pub recordings: tokio::sync::mpsc::Receiver<tokio::sync::mpsc::Receiver<Sample>>,
    /// Told of every new task of a recording.
    pub on_task: Option<TaskObserver>,
}

/// Records every recording of `live` into a session of its own, until its sender is dropped.
pub async fn run_live(hub: Arc<Hub>, mut live: LiveSource) {
    let mut count = 0;
    while let Some(mut samples) = live.recordings.recv().await {
        count += 1;
        let name = format!("{} #{count}", live.source);
        let hub = Arc::clone(&hub);
        let created = tokio::task::spawn_blocking(move || hub.create(Some(name), None)).await;
        let feed = match created {
            Ok(Ok(handle)) => {
                runner::start_observed(&handle, live.source.clone(), live.on_task.clone())
            }
            Ok(Err(err)) => Err(err),
            Err(err) => Err(SessionError::Storage(err.to_string())),
        };
        let feed = match feed {
            Ok(feed) => feed,
            Err(err) => {
                eprintln!("warning: {}: cannot record: {err}", live.source);
                continue;
            }
        };
        while let Some(sample) = samples.recv().await {
            if feed.stopped() || !feed.send(sample).await {
                break;
            }
        }
    }
}
