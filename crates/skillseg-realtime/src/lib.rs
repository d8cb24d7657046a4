//! Online skill recognition for a control loop: [`RealtimeRecognizer::push`] does bounded work
//! and does not allocate once warmed up, whatever the length of the regions between gripper
//! skills.
//!
//! The recognition core ([`OnlineRecognizer`]) stays single-threaded and deterministic. This
//! crate runs one made with [`OnlineRecognizer::deferred`] and gives its [`Combination`]s —
//! the work that grows with a region: combining it once final, labelling a finished move or
//! contact — to one worker thread over two preallocated single-producer single-consumer rings;
//! a later push hands each result back and reports its [`OnlineEvent::Finalized`] or
//! [`OnlineEvent::Preliminary`]. The final
//! segments are those of [`OnlineRecognizer::new`] and of offline recognition; only the push
//! at which they arrive depends on the worker's speed. The window SVM's prediction for a grid
//! sample is spread over the 17 pushes after it, so that no push computes one whole.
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
//!         // Taken as they come, so that the recogniser's vector never grows in a push
//!         // (dropping the one taken frees memory: hand it out of the loop).
//!         let _final_segments = recognizer.take_finalized();
//!     }
//! }
//! // Outside the loop: waits for the worker to combine what is left.
//! recognizer.finish();
//! # }
//! ```

use rtrb::{Consumer, Producer, PushError, RingBuffer};
use skillseg_core::Sample;
use skillseg_recognize::{
    Combination, OnlineEvent, OnlineRecognizer, RecognizerModel, TaskProgram, TaskSegment,
};
use std::collections::VecDeque;
use std::sync::Arc;
use std::thread::{JoinHandle, Thread};
use std::time::Duration;

/// Combinations in flight between the caller and the worker, each way. A gripper skill every
/// few seconds leaves at most one or two outstanding; more wait in the caller's backlog.
const CHANNEL_CAPACITY: usize = 8;

/// How often the worker looks for jobs (and for room in a full result ring) while it has
/// none: a push never wakes it, since waking a thread is a system call and lets the kernel
/// run the woken thread in the caller's place; the price is up to this much delay before a
/// combination starts, and about a thousand wake-ups a second of the idle worker.
const WORKER_POLL: Duration = Duration::from_millis(1);

/// How often [`RealtimeRecognizer::finish`] looks for results.
const FINISH_POLL: Duration = Duration::from_micros(200);

/// How much lower than its creator's the worker's scheduling priority is (nice steps), so that
/// on a machine with fewer free cores than busy threads the control loop wins.
const WORKER_NICE_INCREMENT: i32 = 5;

/// The online recogniser with region combination on a worker thread (see the crate docs).
///
/// The caller's side is wait-free: a push only touches two single-producer single-consumer
/// rings ([`rtrb`], preallocated), no lock and no system call; the worker polls them.
pub struct RealtimeRecognizer {
    recognizer: OnlineRecognizer,
    /// To the worker; `None` once dropped, which ends it.
    jobs: Option<Producer<Combination>>,
    results: Consumer<Combination>,
    /// Combinations cut while the job ring was full, oldest first.
    backlog: VecDeque<Combination>,
    worker: Option<JoinHandle<()>>,
    /// The worker's handle, to wake it when the recogniser is dropped.
    worker_thread: Thread,
    /// What `finish` reported, gathered over its steps.
    finish_events: Vec<OnlineEvent>,
}

impl RealtimeRecognizer {
    /// A recogniser for a new demonstration, with its worker thread started. The worker runs
    /// under the time-sharing batch policy at a lower priority than the creating thread (on
    /// Linux), even if that thread is a real-time one.
    ///
    /// # Panics
    ///
    /// If the operating system cannot start a thread.
    pub fn new(model: Arc<RecognizerModel>) -> RealtimeRecognizer {
        let (jobs, inbox) = RingBuffer::<Combination>::new(CHANNEL_CAPACITY);
        let (outbox, results) = RingBuffer::<Combination>::new(CHANNEL_CAPACITY);
        let worker = std::thread::Builder::new()
            .name("skillseg-combine".into())
            .spawn(move || {
                demote_this_thread();
                work(inbox, outbox);
            })
            .expect("the operating system starts a thread");
        RealtimeRecognizer {
            recognizer: OnlineRecognizer::deferred(model),
            jobs: Some(jobs),
            results,
            backlog: VecDeque::with_capacity(CHANNEL_CAPACITY),
            worker_thread: worker.thread().clone(),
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
    /// Never blocks and does work independent of the regions' length. It does not allocate
    /// after [`RealtimeRecognizer::reserve`] (or once warmed up) as long as the caller takes
    /// the final segments ([`RealtimeRecognizer::take_finalized`]) now and then: the vector
    /// holding them has room for a few dozen more, not for a whole session.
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
                // The worker is behind: this thread may wait now, so it helps.
                combination.run();
                self.recognizer.complete(combination);
            } else if self.results.is_empty() {
                if self.results.is_abandoned() {
                    // The worker panicked with combinations out: they are lost.
                    break;
                }
                std::thread::sleep(FINISH_POLL);
            }
            self.collect_results();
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
        while let Ok(combination) = self.results.pop() {
            self.recognizer.complete(combination);
        }
    }

    /// Gives the worker the regions cut so far, oldest first, as far as its ring has room.
    fn hand_out(&mut self) {
        while let Some(combination) = self.recognizer.take_combination() {
            self.backlog.push_back(combination);
        }
        let Some(jobs) = &mut self.jobs else { return };
        while let Some(combination) = self.backlog.pop_front() {
            if jobs.is_abandoned() {
                // The worker is gone (it panicked): combine here rather than lose it.
                let mut combination = combination;
                combination.run();
                self.recognizer.complete(combination);
                continue;
            }
            if let Err(PushError::Full(combination)) = jobs.push(combination) {
                self.backlog.push_front(combination);
                break;
            }
        }
    }
}

/// The worker's loop: runs each combination from `inbox` and hands it back through `outbox`,
/// looking again every [`WORKER_POLL`] while there is nothing to do; ends when the caller's
/// side is dropped.
fn work(mut inbox: Consumer<Combination>, mut outbox: Producer<Combination>) {
    loop {
        let Ok(mut combination) = inbox.pop() else {
            if inbox.is_abandoned() {
                return;
            }
            // Woken early only by the recogniser's drop.
            std::thread::park_timeout(WORKER_POLL);
            continue;
        };
        combination.run();
        loop {
            match outbox.push(combination) {
                Ok(()) => break,
                Err(PushError::Full(back)) => {
                    if outbox.is_abandoned() {
                        return;
                    }
                    combination = back;
                    std::thread::park_timeout(WORKER_POLL);
                }
            }
        }
    }
}

/// Puts the calling thread under the time-sharing batch policy, [`WORKER_NICE_INCREMENT`]
/// nice steps below where it was: lowering one's own priority needs no privilege. Under
/// `SCHED_BATCH` the kernel never lets the worker preempt a running thread when it wakes up
/// (it polls a thousand times a second), so it cannot cut into a push on its core; it still
/// gets its share of the processor.
#[cfg(target_os = "linux")]
fn demote_this_thread() {
    // SAFETY: plain system calls on the calling thread with valid arguments; failure leaves
    // the priority as it was, which is only less polite.
    unsafe {
        let param = libc::sched_param { sched_priority: 0 };
        libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_BATCH, &param);
        // On Linux the nice value is per thread, addressed by the thread id.
        let tid = libc::gettid() as libc::id_t;
        *libc::__errno_location() = 0;
        let nice = libc::getpriority(libc::PRIO_PROCESS, tid);
        if *libc::__errno_location() == 0 {
            libc::setpriority(
                libc::PRIO_PROCESS,
                tid,
                (nice + WORKER_NICE_INCREMENT).min(19),
            );
        }
    }
}

/// Elsewhere the worker keeps its creator's priority.
#[cfg(not(target_os = "linux"))]
fn demote_this_thread() {}

impl Drop for RealtimeRecognizer {
    fn drop(&mut self) {
        // Dropping the job ring's producer ends the worker's loop once it wakes, and a worker
        // waiting for room in the result ring sees that ring abandoned; the combinations
        // still out are dropped.
        self.jobs = None;
        let (_, empty) = RingBuffer::new(0);
        drop(std::mem::replace(&mut self.results, empty));
        self.worker_thread.unpark();
        if let Some(worker) = self.worker.take() {
            // A worker that panicked has nothing left to clean up.
            let _ = worker.join();
        }
    }
}
