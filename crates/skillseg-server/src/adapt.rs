//! The page's *adapt* action: the session's corrected program labels its recordings
//! ([`crate::teach`]), the session's model is adapted with them on a thread of its own (training
//! and the held-out check take seconds to a minute), the new model is written to the models
//! directory, and the session's takes are recognised again with it.
//!
//! The edit log is reset when the takes are recognised again: its edits name segments of the
//! old recognition, which the new one need not have; the corrections live on in the adapted
//! model (and its lineage), and switching back to the old model recognises the takes with it
//! again. The session's notice says so.

use crate::models::{LoadedModel, ModelError};
use crate::session::{Hub, SessionError, SessionHandle, recognise_all};
use serde::{Deserialize, Serialize};
use skillseg_recognize::{HeldOutCheck, TaskProgram};
use skillseg_report::adaptation::{DEFAULT_WEIGHTS, HeldOutSet, adapt_model_file, now_rfc3339};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Which held-out check an adaptation from the page runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum HeldOutChoice {
    /// Every held-out simulated user the base model's lineage names (the default model: 42
    /// recordings, about a minute on two cores).
    #[default]
    Full,
    /// Only the first of them (a third of the time, a weaker check).
    Quick,
    /// No check.
    None,
}

/// What the page asks for when it adapts.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdaptRequest {
    /// The new model's name; without it, `SESSION-N`.
    #[serde(default)]
    pub name: Option<String>,
    /// The held-out check.
    #[serde(default)]
    pub held_out: HeldOutChoice,
}

/// The state of a session's adaptation, pushed to the page as it goes (`{"type": "adapt"}`).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct AdaptStatus {
    /// Whether it is still running.
    pub running: bool,
    /// What it is doing, e.g. `SVMs` or `held out, after`.
    pub stage: String,
    /// Progress within the stage.
    pub done: usize,
    /// Steps of the stage.
    pub total: usize,
    /// The model it adapted (the session's model when it started).
    pub base: String,
    /// The adapted model's name, once written.
    pub model: Option<String>,
    /// Demonstrations (labelled stretches of takes) it learned from.
    pub demonstrations: usize,
    /// Corrections in the edit log it learned from.
    pub corrections: usize,
    /// C on held-out demonstrations before and after, if checked.
    pub check: Option<HeldOutCheck>,
    /// Why no check ran, if none did.
    pub unchecked: Option<String>,
    /// Whether the check found C dropped by more than [`HeldOutCheck::TOLERATED_DROP`].
    pub harmful: bool,
    /// Why it failed.
    pub error: Option<String>,
}

/// How often progress is pushed at most.
const PROGRESS_INTERVAL: Duration = Duration::from_millis(200);

/// Checks that the session can be adapted and starts the adaptation on a thread of its own.
/// Blocking (it labels the recordings). Refuses a session that is recording or adapting, one
/// without corrections, one whose program labels nothing, and a model without training set.
pub fn start(
    hub: &Arc<Hub>,
    handle: &Arc<SessionHandle>,
    request: AdaptRequest,
) -> Result<(), SessionError> {
    if let Some(name) = &request.name {
        crate::models::validate_name(name)?;
        // Checked again when the file is written; refused here so the page hears it at once.
        if hub.models.taken(name) {
            return Err(ModelError::Exists(name.clone()).into());
        }
    }
    let base = handle.model();
    if base.file.training.is_none() {
        return Err(SessionError::CannotAdapt(format!(
            "the model {:?} keeps no training set, so it cannot be adapted; start the server \
             with a model file of `skillseg train` or `adapt`, or the built-in default",
            base.name
        )));
    }
    let (teaching, session_id) = {
        let mut session = handle.lock();
        if session.live_take.is_some() {
            return Err(SessionError::Busy);
        }
        if session.adapting() {
            return Err(SessionError::Adapting);
        }
        if session.done.is_empty() {
            return Err(SessionError::CannotAdapt(
                "the session has no corrections to learn from: relabel, split, merge, delete \
                 or replace a skill first"
                    .into(),
            ));
        }
        let teaching = session.teaching();
        if teaching.is_empty() {
            return Err(SessionError::CannotAdapt(
                "the session's program labels nothing (no final segment): nothing to learn from"
                    .into(),
            ));
        }
        session.adapt = Some(AdaptStatus {
            running: true,
            stage: "starting".into(),
            base: base.name.clone(),
            demonstrations: teaching.len(),
            corrections: session.done.len(),
            ..AdaptStatus::default()
        });
        (teaching, session.id.clone())
    };
    broadcast_status(handle);
    let job = Job {
        hub: Arc::clone(hub),
        handle: Arc::clone(handle),
        base,
        request,
        session_id,
    };
    let spawned = std::thread::Builder::new()
        .name("adapt".into())
        .spawn(move || job.run(teaching));
    if let Err(err) = spawned {
        finish(handle, |status| {
            status.error = Some(format!("cannot start a thread: {err}"));
        });
    }
    Ok(())
}

fn broadcast_status(handle: &SessionHandle) {
    let status = handle.lock().adapt.clone();
    handle.broadcast(&serde_json::json!({"type": "adapt", "adapt": status}));
}

/// Ends the running adaptation's status with `change` and tells the pages.
fn finish(handle: &SessionHandle, change: impl FnOnce(&mut AdaptStatus)) {
    if let Some(status) = handle.lock().adapt.as_mut() {
        status.running = false;
        change(status);
    }
    broadcast_status(handle);
}

struct Job {
    hub: Arc<Hub>,
    handle: Arc<SessionHandle>,
    base: Arc<LoadedModel>,
    request: AdaptRequest,
    session_id: String,
}

impl Job {
    fn run(self, teaching: Vec<skillseg_report::adaptation::Teaching>) {
        let last_push = std::sync::Mutex::new(Instant::now() - PROGRESS_INTERVAL);
        let progress = |stage: &str, done: usize, total: usize| {
            let changed = {
                let mut session = self.handle.lock();
                let Some(status) = session.adapt.as_mut() else {
                    return;
                };
                let new_stage = status.stage != stage;
                status.stage = stage.to_owned();
                status.done = done;
                status.total = total;
                new_stage || done == total
            };
            let mut last = last_push.lock().unwrap_or_else(|p| p.into_inner());
            if changed || last.elapsed() >= PROGRESS_INTERVAL {
                *last = Instant::now();
                broadcast_status(&self.handle);
            }
        };
        match self.adapt(teaching, &progress) {
            Ok(()) => {}
            Err(err) => finish(&self.handle, |status| status.error = Some(err)),
        }
    }

    fn adapt(
        &self,
        teaching: Vec<skillseg_report::adaptation::Teaching>,
        progress: &(dyn Fn(&str, usize, usize) + Sync),
    ) -> Result<(), String> {
        let spec = self.base.file.lineage.held_out.as_ref();
        let (held_out, unchecked) = match (self.request.held_out, spec) {
            (HeldOutChoice::None, _) => (None, Some("no check was asked for".to_owned())),
            (_, None) => (
                None,
                Some(format!(
                    "the model {:?} records no held-out demonstrations",
                    self.base.name
                )),
            ),
            (choice, Some(spec)) => {
                let users = (choice == HeldOutChoice::Quick).then_some(1);
                let set =
                    HeldOutSet::simulated(spec, users, progress).map_err(|e| e.to_string())?;
                (Some(set), None)
            }
        };
        let adapted = adapt_model_file(
            &self.base.file,
            self.base.reference.clone(),
            teaching,
            DEFAULT_WEIGHTS,
            held_out.as_ref(),
            now_rfc3339(),
            progress,
        )
        .map_err(|err| err.to_string())?;
        let check = adapted.check.clone();
        let loaded = self
            .hub
            .models
            .add(self.request.name.as_deref(), &self.session_id, adapted.file)
            .map_err(|err: ModelError| err.to_string())?;
        let learned = {
            let session = self.handle.lock();
            session
                .adapt
                .as_ref()
                .map_or(0, |status| status.corrections)
        };
        let notice = format!(
            "adapted {} into {} from {learned} correction{}; the takes were recognised again \
             with it and the edit log starts afresh (switch back to {} to see the old \
             recognition)",
            self.base.name,
            loaded.name,
            if learned == 1 { "" } else { "s" },
            self.base.name
        );
        progress("recognising the takes again", 0, 1);
        switch_model(&self.handle, Arc::clone(&loaded), notice).map_err(|err| err.to_string())?;
        finish(&self.handle, |status| {
            status.stage = "done".into();
            status.model = Some(loaded.name.clone());
            status.harmful = check.as_ref().is_some_and(HeldOutCheck::harmful);
            status.check = check;
            status.unchecked = unchecked;
        });
        Ok(())
    }
}

/// Recognises every take of the session with `model` (off the session's lock), then makes it
/// the session's model, resets the edit log with `notice`, saves and pushes the whole session.
/// Blocking. Refused while the session records.
pub fn switch_model(
    handle: &SessionHandle,
    model: Arc<LoadedModel>,
    notice: String,
) -> Result<(), SessionError> {
    let samples: Vec<Vec<skillseg_core::Sample>> = {
        let session = handle.lock();
        if session.live_take.is_some() {
            return Err(SessionError::Busy);
        }
        session
            .takes
            .iter()
            .map(|take| take.samples.clone())
            .collect()
    };
    let tasks: Vec<TaskProgram> = samples
        .iter()
        .map(|samples| recognise_all(&model.model, samples))
        .collect();
    {
        let mut session = handle.lock();
        if session.live_take.is_some() {
            return Err(SessionError::Busy);
        }
        session.recognised_again(&model.name, tasks, notice);
        handle.set_model(&mut session, model);
        session.save(&handle.directory)?;
    }
    handle.broadcast_state();
    Ok(())
}
