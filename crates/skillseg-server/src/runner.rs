//! Feeding a session: the recording thread that runs the online recogniser, and the sources
//! that feed it (paced replay of recorded or simulated samples, a robot driver's stream).

use crate::session::{SessionError, SessionHandle};
use serde::Deserialize;
use skillseg_core::nalgebra::{Quaternion, Vector3};
use skillseg_core::{GripperState, Sample};
use skillseg_recognize::{OnlineEvent, OnlineRecognizer, TaskProgram};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// How often the page gets the new samples and the task representation while recording.
const PUBLISH_EVERY: Duration = Duration::from_millis(100);
/// How often a running recording is saved, so a server crash loses at most this much.
const CHECKPOINT_EVERY: Duration = Duration::from_secs(5);
/// Samples buffered between a source and the recording thread.
const FEED_CAPACITY: usize = 8192;

/// The sending end of a running recording: send samples, drop it to end the recording.
pub struct Feed {
    samples: mpsc::SyncSender<Sample>,
    stop: Arc<AtomicBool>,
}

impl Feed {
    /// Whether the user asked the recording to stop.
    pub fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    /// Hands a sample to the recogniser, waiting (without blocking the runtime) while its
    /// queue is full; false once the recording has ended.
    pub async fn send(&self, sample: Sample) -> bool {
        let mut sample = sample;
        loop {
            match self.samples.try_send(sample) {
                Ok(()) => return true,
                Err(mpsc::TrySendError::Full(back)) => {
                    sample = back;
                    tokio::time::sleep(Duration::from_millis(1)).await;
                }
                Err(mpsc::TrySendError::Disconnected(_)) => return false,
            }
        }
    }
}

/// Starts a recording into `handle`: claims a take and spawns the thread that runs the
/// recogniser on what the returned [`Feed`] receives. The recogniser is synchronous and gets
/// its own thread, so it never blocks the async runtime.
pub fn start(handle: &Arc<SessionHandle>, source: String) -> Result<Feed, SessionError> {
    start_observed(handle, source, None)
}

/// Called with the task whenever the recording changed it (about ten times a second while
/// samples come, and at the end), on the recording thread: e.g. to publish it elsewhere.
pub type TaskObserver = Arc<dyn Fn(&TaskProgram) + Send + Sync>;

/// [`start`], with `on_task` told of every new task.
pub fn start_observed(
    handle: &Arc<SessionHandle>,
    source: String,
    on_task: Option<TaskObserver>,
) -> Result<Feed, SessionError> {
    let (take, stop) = handle.begin(source)?;
    let model = &handle.model().model;
    let (sender, receiver) = mpsc::sync_channel(FEED_CAPACITY);
    let recording = Recording {
        handle: Arc::clone(handle),
        take,
        recognizer: OnlineRecognizer::new(Arc::clone(model)),
        batch: Vec::new(),
        rejected: 0,
        last_rejection: None,
        points_sent: 0,
        last_checkpoint: Instant::now(),
        stop: Arc::clone(&stop),
        changed: false,
        on_task,
    };
    let spawned = std::thread::Builder::new()
        .name(format!("recognizer-{take}"))
        .spawn(move || recording.run(receiver));
    match spawned {
        Ok(thread) => handle.set_thread(thread),
        Err(err) => {
            let _ = handle.lock().end_take(take);
            return Err(SessionError::Storage(format!(
                "cannot start a thread: {err}"
            )));
        }
    }
    handle.broadcast_program();
    Ok(Feed {
        samples: sender,
        stop,
    })
}

/// The recording thread's state.
struct Recording {
    handle: Arc<SessionHandle>,
    take: usize,
    recognizer: OnlineRecognizer,
    /// Accepted samples not yet handed to the session.
    batch: Vec<Sample>,
    rejected: usize,
    last_rejection: Option<String>,
    /// Plot points already pushed to the pages.
    points_sent: usize,
    last_checkpoint: Instant,
    stop: Arc<AtomicBool>,
    /// Whether anything arrived since the last publish.
    changed: bool,
    on_task: Option<TaskObserver>,
}

impl Recording {
    fn run(mut self, receiver: mpsc::Receiver<Sample>) {
        let mut last_publish = Instant::now();
        while !self.stop.load(Ordering::Relaxed) {
            let sample = match receiver.try_recv() {
                Ok(sample) => sample,
                Err(mpsc::TryRecvError::Empty) => {
                    // Nothing waiting: show what we have, then wait for the next sample,
                    // looking at the stop flag now and then.
                    self.publish(false);
                    last_publish = Instant::now();
                    match receiver.recv_timeout(PUBLISH_EVERY) {
                        Ok(sample) => sample,
                        Err(mpsc::RecvTimeoutError::Timeout) => continue,
                        Err(mpsc::RecvTimeoutError::Disconnected) => break,
                    }
                }
                Err(mpsc::TryRecvError::Disconnected) => break,
            };
            self.push(&sample);
            if last_publish.elapsed() >= PUBLISH_EVERY {
                self.publish(false);
                last_publish = Instant::now();
            }
        }
        self.recognizer.finish();
        self.publish(true);
    }

    /// Runs one sample through the recogniser; a rejected sample is counted and dropped, and
    /// the recording goes on.
    fn push(&mut self, sample: &Sample) {
        self.changed = true;
        let events = self.recognizer.push(sample);
        match events.iter().find_map(|event| match event {
            OnlineEvent::Rejected { reason, .. } => Some(reason.to_string()),
            _ => None,
        }) {
            Some(reason) => {
                self.rejected += 1;
                self.last_rejection = Some(reason);
            }
            None => self.batch.push(*sample),
        }
    }

    /// Hands the new samples and the current task to the session and the pages; at the end
    /// (or every [`CHECKPOINT_EVERY`]) saves the session.
    fn publish(&mut self, finished: bool) {
        if !self.changed && !finished {
            return;
        }
        self.changed = false;
        let mut task = None;
        let message = {
            let mut session = self.handle.lock();
            let Some(take) = session.takes.get_mut(self.take) else {
                return;
            };
            for sample in &self.batch {
                take.plot.push(sample);
            }
            take.samples.append(&mut self.batch);
            take.task = self.recognizer.task();
            if self.on_task.is_some() {
                task = Some(take.task.clone());
            }
            take.rejected = self.rejected;
            take.last_rejection.clone_from(&self.last_rejection);
            if finished {
                // A replacement whose recording found no final segment stays pending.
                let _ = session.end_take(self.take);
            }
            let take = &session.takes[self.take];
            let points = take.plot.closed_from(self.points_sent).to_vec();
            self.points_sent = take.plot.closed();
            serde_json::json!({
                "type": "live",
                "take": self.take,
                "source": take.source,
                "points": points,
                "accepted": take.samples.len(),
                "rejected": take.rejected,
                "last_rejection": take.last_rejection,
                "finished": take.finished,
                "task": take.task,
                "state": session.program_view(),
            })
        };
        self.handle.broadcast(&message);
        // Outside the session's lock: the observer may take a while.
        if let (Some(on_task), Some(task)) = (&self.on_task, &task) {
            on_task(task);
        }
        if finished || self.last_checkpoint.elapsed() >= CHECKPOINT_EVERY {
            self.last_checkpoint = Instant::now();
            if let Err(err) = self.handle.save() {
                eprintln!(
                    "warning: session {}: {err}",
                    self.handle.directory.display()
                );
            }
        }
    }
}

/// Feeds recorded samples at `speed` times real time (by their timestamps); stops early when
/// asked to. Dropping the feed at the end finishes the recording.
pub async fn replay(samples: Vec<Sample>, speed: f64, feed: Feed) {
    let Some(first_time) = samples.first().map(|s| s.time) else {
        return;
    };
    let started = tokio::time::Instant::now();
    for sample in samples {
        if feed.stopped() {
            break;
        }
        let offset = ((sample.time - first_time) / speed).max(0.0);
        let due = started + Duration::try_from_secs_f64(offset).unwrap_or(Duration::ZERO);
        // Sleep only when a few milliseconds ahead, so 1 kHz input goes in small batches
        // instead of a timer per sample.
        if due > tokio::time::Instant::now() + Duration::from_millis(2) {
            tokio::time::sleep_until(due).await;
        }
        if !feed.send(sample).await {
            break;
        }
    }
}

/// One sample of the robot-driver protocol (`PROTOCOL.md`): a JSON object per line.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WireSample {
    /// Seconds, strictly increasing.
    pub time: f64,
    /// Sensor position in the base frame, metres.
    pub position: [f64; 3],
    /// Sensor orientation in the base frame, `[w, x, y, z]`.
    pub orientation: [f64; 4],
    /// Force in the sensor frame, newtons.
    pub force: [f64; 3],
    /// Torque in the sensor frame, newton-metres.
    pub torque: [f64; 3],
    /// Finger opening, metres.
    pub gripper_width: f64,
    /// `-1` no object, `0` fingers moving, `1` object held.
    pub gripper_state: i64,
}

/// Parses one protocol line into a sample; the error says what is wrong with it.
pub fn parse_wire_line(line: &str) -> Result<Sample, String> {
    let wire: WireSample = serde_json::from_str(line).map_err(|err| err.to_string())?;
    let gripper_state =
        GripperState::from_code(wire.gripper_state).map_err(|err| err.to_string())?;
    let [w, x, y, z] = wire.orientation;
    Ok(Sample {
        time: wire.time,
        position: Vector3::from(wire.position),
        orientation: Quaternion::new(w, x, y, z),
        force: Vector3::from(wire.force),
        torque: Vector3::from(wire.torque),
        gripper_width: wire.gripper_width,
        gripper_state,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn protocol_lines_parse_and_bad_ones_say_why() {
        let line = r#"{"time":0.5,"position":[0.4,0,0.2],"orientation":[0,1,0,0],"force":[0,0,-3],"torque":[0,0,0],"gripper_width":0.085,"gripper_state":-1}"#;
        let sample = parse_wire_line(line).unwrap();
        assert_eq!(sample.time, 0.5);
        assert_eq!(sample.force.z, -3.0);
        assert_eq!(sample.gripper_state, GripperState::NoObject);
        let bad_state = line.replace("\"gripper_state\":-1", "\"gripper_state\":7");
        assert!(parse_wire_line(&bad_state).is_err());
        let err = parse_wire_line(r#"{"time":1}"#).unwrap_err();
        assert!(err.contains("missing field"), "{err}");
        assert!(parse_wire_line("not json").is_err());
    }
}
