//! Online skill recognition for a control loop: [`RealtimeRecognizer::push`] does bounded work
//! and does not allocate once warmed up, whatever the length of the regions between gripper
//! skills.
//!
//! The recognition core ([`OnlineRecognizer`]) stays single-threaded and deterministic. This
//! crate runs one made with [`OnlineRecognizer::deferred`] and gives its [`Combination`]s —
//! the work that grows with a region: combining it once final, labelling a finished move or
//! contact — to one worker thread over bounded channels; a later push hands each result back
//! and reports its [`OnlineEvent::Finalized`] or [`OnlineEvent::Preliminary`]. The final
//! segments are those of [`OnlineRecognizer::new`] and of offline recognition; only the push
//! at which they arrive depends on the worker's speed.
//!
//! ```no_run
//! # fn demo(model: std::sync::Arc<skillseg_recognize::RecognizerModel>, samples: &[skillseg_core::Sample]) {
//! use skillseg_realtime::RealtimeRecognizer;
//! use skillseg_recognize::OnlineEvent;
//!
//! let mut recognizer = RealtimeRecognizer::new(model);
//! for sample in samples {
//!     // In the 1 kHz loop: no blocking, no allocation, no region-sized work.
//!     let events = recognizer.push(sample);
//!     if events.iter().any(|event| matches!(event, OnlineEvent::Finalized { .. })) {
//!         let _final_segments = recognizer.finalized();
//!     }
//! }
//! // Outside the loop: waits for the worker to combine what is left.
//! recognizer.finish();
//! # }
//! ```

use skillseg_core::Sample;
use skillseg_recognize::{
    Combination, OnlineEvent, OnlineRecognizer, RecognizerModel, TaskProgram, TaskSegment,
};
use std::collections::VecDeque;
use std::sync::Arc;
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::thread::JoinHandle;

/// Combinations in flight between the caller and the worker, each way. A gripper skill every
/// few seconds leaves at most one or two outstanding; more wait in the caller's backlog.
const CHANNEL_CAPACITY: usize = 8;

/// The online recogniser with region combination on a worker thread (see the crate docs).
pub struct RealtimeRecognizer {
    recognizer: OnlineRecognizer,
    /// To the worker; `None` once dropped, which ends it.
    jobs: Option<SyncSender<Combination>>,
    results: Receiver<Combination>,
    /// Combinations cut while the job channel was full, oldest first.
    backlog: VecDeque<Combination>,
    worker: Option<JoinHandle<()>>,
    /// What `finish` reported, gathered over its steps.
    finish_events: Vec<OnlineEvent>,
}

impl RealtimeRecognizer {
    /// A recogniser for a new demonstration, with its worker thread started.
    ///
    /// # Panics
    ///
    /// If the operating system cannot start a thread.
    pub fn new(model: Arc<RecognizerModel>) -> RealtimeRecognizer {
        let (jobs, inbox) = sync_channel::<Combination>(CHANNEL_CAPACITY);
        let (outbox, results) = sync_channel::<Combination>(CHANNEL_CAPACITY);
        let worker = std::thread::Builder::new()
            .name("skillseg-combine".into())
            .spawn(move || {
                for mut combination in inbox {
                    combination.run();
                    if outbox.send(combination).is_err() {
                        break;
                    }
                }
            })
            .expect("the operating system starts a thread");
        RealtimeRecognizer {
            recognizer: OnlineRecognizer::deferred(model),
            jobs: Some(jobs),
            results,
            backlog: VecDeque::with_capacity(CHANNEL_CAPACITY),
            worker: Some(worker),
            finish_events: Vec::with_capacity(8),
        }
    }

    /// Makes room for regions of up to `samples` samples (e.g. 60 s at the sample rate), so
    /// that not even the first regions of a session allocate in a push; see
    /// [`OnlineRecognizer::reserve`].
    pub fn reserve(&mut self, samples: usize) {
        self.recognizer.reserve(samples);
    }

    /// Feeds one sample and returns what it changed, including the
    /// [`OnlineEvent::Finalized`] of regions the worker has combined since the last push.
    /// Never blocks and does work independent of the regions' length.
    pub fn push(&mut self, sample: &Sample) -> &[OnlineEvent] {
        self.collect_results();
        self.recognizer.push(sample);
        self.hand_out();
        self.recognizer.events()
    }

    /// Ends the demonstration and waits until the worker has combined every region left;
    /// returns everything that became final meanwhile. Blocks: call it outside the control
    /// loop.
    pub fn finish(&mut self) -> &[OnlineEvent] {
        self.collect_results();
        self.finish_events.clear();
        self.finish_events
            .extend_from_slice(self.recognizer.finish());
        self.hand_out();
        while self.recognizer.combining() > 0 {
            if let Some(mut combination) = self.backlog.pop_front() {
                // The worker is behind: this thread may wait now, so it helps. (Waiting for
                // room in the worker's channel instead could deadlock with the worker
                // waiting for room in ours.)
                combination.run();
                self.recognizer.complete(combination);
            } else {
                // Every combination still out is with the worker.
                match self.results.recv() {
                    Ok(combination) => self.recognizer.complete(combination),
                    Err(_) => break,
                }
            }
            self.finish_events.extend_from_slice(self.recognizer.poll());
        }
        &self.finish_events
    }

    /// Starts a new demonstration with the same model and worker; combinations of the old one
    /// still out are dropped when they come back.
    pub fn reset(&mut self) {
        self.backlog.clear();
        self.recognizer.reset();
    }

    /// Final segments, in order; they never change.
    pub fn finalized(&self) -> &[TaskSegment] {
        self.recognizer.finalized()
    }

    /// Moves the final segments out (see [`OnlineRecognizer::take_finalized`]).
    pub fn take_finalized(&mut self) -> Vec<TaskSegment> {
        self.recognizer.take_finalized()
    }

    /// The current task representation (see [`OnlineRecognizer::task`]); allocates, so call
    /// it outside the control loop.
    pub fn task(&self) -> TaskProgram {
        self.recognizer.task()
    }

    /// Regions made final whose segments have not been reported yet.
    pub fn combining(&self) -> usize {
        self.recognizer.combining()
    }

    /// The recogniser underneath, for everything else it reports.
    pub fn recognizer(&self) -> &OnlineRecognizer {
        &self.recognizer
    }

    /// Hands back what the worker has finished, without waiting.
    fn collect_results(&mut self) {
        while let Ok(combination) = self.results.try_recv() {
            self.recognizer.complete(combination);
        }
    }

    /// Gives the worker the regions cut so far, oldest first, as far as its channel has room.
    fn hand_out(&mut self) {
        while let Some(combination) = self.recognizer.take_combination() {
            self.backlog.push_back(combination);
        }
        let Some(jobs) = &self.jobs else { return };
        while let Some(combination) = self.backlog.pop_front() {
            match jobs.try_send(combination) {
                Ok(()) => {}
                Err(TrySendError::Full(combination)) => {
                    self.backlog.push_front(combination);
                    break;
                }
                Err(TrySendError::Disconnected(mut combination)) => {
                    // The worker is gone (it panicked): combine here rather than lose it.
                    combination.run();
                    self.recognizer.complete(combination);
                }
            }
        }
    }
}

impl Drop for RealtimeRecognizer {
    fn drop(&mut self) {
        // Closing the job channel ends the worker's loop, and dropping the result channel
        // fails a send it may be waiting in; the combinations still out are dropped.
        self.jobs = None;
        drop(std::mem::replace(&mut self.results, sync_channel(0).1));
        if let Some(worker) = self.worker.take() {
            // A worker that panicked has nothing left to clean up.
            let _ = worker.join();
        }
    }
}
