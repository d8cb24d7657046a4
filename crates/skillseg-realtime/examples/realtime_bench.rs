//! Push latency of a long session at 1 kHz, printed as figures (not a timed test): every push
//! of an hour (by default) of simulated stamping and assembly demonstrations back to back,
//! through [`RealtimeRecognizer`] (region combination on the worker thread) and, for
//! comparison, through the ordinary [`OnlineRecognizer`], which combines inside `push`.
//!
//! For each run it prints:
//! * the push latency (p50, p99, p99.9, p99.99, max; pushes over 50 and 200 µs), over all
//!   pushes and over those during which the operating system did not switch the thread out
//!   (getrusage), so that other processes' share of this machine can be told from ours;
//! * the pushes that took over 100 µs of processor time, by what they reported, and the
//!   longest ones (processor time is the thread's own work);
//! * the delay from a gripper skill's end to the push that cuts its region (stream time), and
//!   from that push to the one that reports its `Finalized` (wall clock and pushes; the
//!   samples are pushed as fast as possible, or at 1 kHz with `--paced`);
//! * the allocations on the pushing thread after one warm-up pass, and the load average.
//!
//! Timings on a shared machine vary, so the real-time recogniser runs `--runs` times (3) and
//! the run with the smallest max is printed again at the end. Every run's final segments are
//! checked against the ordinary recogniser's.
//!
//! ```sh
//! nice -n -5 cargo run --release -p skillseg-realtime --example realtime_bench -- [--hours 1] [--runs 3]
//! ```

#[path = "../../skillseg-recognize/tests/common/mod.rs"]
mod common;

use common::{three_teachers, train};
use skillseg_core::Sample;
use skillseg_realtime::RealtimeRecognizer;
use skillseg_recognize::{OnlineEvent, OnlineRecognizer, TaskSegment};
use skillseg_sim::{SimParams, TaskKind};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::Arc;
use std::time::{Duration, Instant};

const RATE_HZ: f64 = 1000.0;

thread_local! {
    /// Allocations made by this thread: the pushing thread's, not the worker's.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

struct CountingAllocator;

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|count| count.set(count.get() + 1));
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|count| count.set(count.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

/// The 1, 5 and 15 minute load averages.
fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|text| {
            text.split_whitespace()
                .take(3)
                .collect::<Vec<_>>()
                .join(" ")
        })
        .unwrap_or_else(|_| "unknown".into())
}

/// Either recogniser, pushed alike.
enum Recognizer {
    Realtime(RealtimeRecognizer),
    Inline(OnlineRecognizer),
}

impl Recognizer {
    fn push(&mut self, sample: &Sample) -> &[OnlineEvent] {
        match self {
            Recognizer::Realtime(r) => r.push(sample),
            Recognizer::Inline(r) => r.push(sample),
        }
    }

    /// The last final segment, if it is a gripper skill (which then closes the region just
    /// reported final).
    fn reserve(&mut self, samples: usize) {
        match self {
            Recognizer::Realtime(r) => r.reserve(samples),
            Recognizer::Inline(r) => r.reserve(samples),
        }
    }

    fn combining(&self) -> usize {
        match self {
            Recognizer::Realtime(r) => r.combining(),
            Recognizer::Inline(r) => r.combining(),
        }
    }

    fn last_gripper(&self) -> Option<&TaskSegment> {
        let finalized = match self {
            Recognizer::Realtime(r) => r.finalized(),
            Recognizer::Inline(r) => r.finalized(),
        };
        finalized
            .last()
            .filter(|segment| segment.label.is_gripper())
    }

    fn take_finalized(&mut self) -> Vec<TaskSegment> {
        match self {
            Recognizer::Realtime(r) => r.take_finalized(),
            Recognizer::Inline(r) => r.take_finalized(),
        }
    }

    fn finish(&mut self) {
        match self {
            Recognizer::Realtime(r) => {
                r.finish();
            }
            Recognizer::Inline(r) => {
                r.finish();
            }
        }
    }
}

/// This thread's involuntary and voluntary context switches so far.
fn context_switches() -> (i64, i64) {
    // SAFETY: getrusage writes the struct it is given; all-zero is a valid `rusage`.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    unsafe { libc::getrusage(libc::RUSAGE_THREAD, &mut usage) };
    (usage.ru_nivcsw, usage.ru_nvcsw)
}

/// This thread's processor time, µs.
fn thread_cpu_us() -> f64 {
    // SAFETY: clock_gettime writes the struct it is given.
    let mut now: libc::timespec = unsafe { std::mem::zeroed() };
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut now) };
    now.tv_sec as f64 * 1e6 + now.tv_nsec as f64 / 1e3
}

/// What one run measured.
struct Run {
    /// Push latencies, µs, sorted: every push, and those the operating system did not take
    /// the processor away from (no involuntary context switch) and that did not wait (no
    /// voluntary one).
    latencies: Vec<f64>,
    undisturbed: Vec<f64>,
    preempted: usize,
    blocked: usize,
    /// Wall-clock ms from the push that cut a region closed by a gripper skill to the push
    /// that reports its `Finalized`, and the same in pushes.
    final_ms: Vec<f64>,
    final_pushes: Vec<f64>,
    /// Stream seconds from a region's closing gripper skill's end to its cut.
    gripper_to_cut_s: Vec<f64>,
    /// Allocations on the pushing thread after the warm-up pass.
    quiet_pushes: usize,
    quiet_allocations: usize,
    event_pushes: usize,
    event_allocations: usize,
    segments: Vec<TaskSegment>,
    /// Pushes over [`SLOW_US`] of processor time, by [`event_kind`].
    slow: [usize; EVENT_KINDS.len()],
    /// The pushes that took the most processor time: wall µs, processor µs, [`event_kind`].
    slowest: Vec<(f64, f64, usize)>,
    load_before: String,
    load_after: String,
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

/// Pushes `total` samples of `pieces` back to back (shifted to one time line), as fast as
/// possible or, with `paced`, at the rate the samples were recorded at. `warm_up` samples go
/// by before allocations are counted.
fn run(
    mut recognizer: Recognizer,
    pieces: &[Vec<Sample>],
    total: usize,
    warm_up: usize,
    paced: bool,
) -> Run {
    let load_before = load();
    let mut latencies = Vec::with_capacity(total);
    let mut undisturbed = Vec::with_capacity(total);
    let (mut preempted, mut blocked) = (0, 0);
    // When each push began, s after the session's start.
    let mut push_started = Vec::with_capacity(total);
    let (mut final_ms, mut final_pushes, mut gripper_to_cut_s) =
        (Vec::new(), Vec::new(), Vec::new());
    let (mut quiet_pushes, mut quiet_allocations) = (0, 0);
    let (mut event_pushes, mut event_allocations) = (0, 0);
    let mut slow = [0; EVENT_KINDS.len()];
    let mut slowest = Vec::new();
    let mut segments = Vec::new();
    let mut offset = 0.0;
    let mut pushed = 0;
    let session_start = Instant::now();
    'session: loop {
        for piece in pieces {
            let start = piece[0].time;
            for sample in piece {
                if pushed == total {
                    break 'session;
                }
                let shifted = Sample {
                    time: sample.time - start + offset,
                    ..*sample
                };
                if paced {
                    let due = Duration::from_secs_f64(pushed as f64 / RATE_HZ);
                    if let Some(wait) = due.checked_sub(session_start.elapsed()) {
                        std::thread::sleep(wait);
                    }
                }
                push_started.push(session_start.elapsed().as_secs_f64());
                let (involuntary, voluntary) = context_switches();
                let allocated = allocations();
                let cpu = thread_cpu_us();
                let began = Instant::now();
                let events = recognizer.push(&shifted);
                let took = began.elapsed().as_secs_f64() * 1e6;
                let allocated = allocations() - allocated;
                let reported = !events.is_empty();
                let finals = events
                    .iter()
                    .filter(|event| matches!(event, OnlineEvent::Finalized { .. }))
                    .count();
                let kind = events.iter().map(event_kind).max().unwrap_or(0);
                // A push reporting nothing while combinations are out (the worker busy).
                let kind = if kind == 0 && recognizer.combining() > 0 {
                    EVENT_KINDS.len() - 1
                } else {
                    kind
                };
                let switches = context_switches();
                let cpu = thread_cpu_us() - cpu;
                latencies.push(took);
                // Processor time is this thread's work, whatever else the machine ran.
                if cpu > SLOW_US {
                    slow[kind] += 1;
                    slowest.push((took, cpu, kind));
                }
                match (switches.0 > involuntary, switches.1 > voluntary) {
                    (false, false) => undisturbed.push(took),
                    (true, _) => preempted += 1,
                    (false, true) => blocked += 1,
                }
                if pushed >= warm_up {
                    if reported {
                        event_pushes += 1;
                        event_allocations += allocated;
                    } else {
                        quiet_pushes += 1;
                        quiet_allocations += allocated;
                    }
                }
                // A region closed by a gripper skill ends with it; the symbolic recogniser
                // confirms the gripper skill, and the region is cut, at the push of the
                // sample after it (`gripper skill end -> cut`, stream time, measured on the
                // inline recogniser, which reports it there), so the delay to `Finalized`
                // counts from that push.
                if finals > 0
                    && let Some(gripper) = recognizer.last_gripper()
                {
                    if matches!(recognizer, Recognizer::Inline(_)) {
                        gripper_to_cut_s.push(shifted.time - gripper.end);
                    }
                    let cut = gripper.end_index.min(pushed);
                    final_pushes.push((pushed - cut) as f64);
                    final_ms
                        .push((session_start.elapsed().as_secs_f64() - push_started[cut]) * 1e3);
                }
                pushed += 1;
            }
            offset += piece.last().unwrap().time - start + 1.0 / RATE_HZ;
            // A live session hands final segments on and does not keep them.
            segments.extend(recognizer.take_finalized());
        }
    }
    recognizer.finish();
    segments.extend(recognizer.take_finalized());
    latencies.sort_by(f64::total_cmp);
    undisturbed.sort_by(f64::total_cmp);
    slowest.sort_by(|a: &(f64, f64, usize), b| b.1.total_cmp(&a.1));
    slowest.truncate(8);
    Run {
        latencies,
        undisturbed,
        preempted,
        blocked,
        final_ms,
        final_pushes,
        gripper_to_cut_s,
        quiet_pushes,
        quiet_allocations,
        event_pushes,
        event_allocations,
        segments,
        slow,
        slowest,
        load_before,
        load_after: load(),
    }
}

/// Pushes that took more processor time than this, µs, are counted by what they reported.
const SLOW_US: f64 = 100.0;

/// What a push reported, by the event that costs the most.
const EVENT_KINDS: [&str; 7] = [
    "nothing",
    "dropout/rejected",
    "gripper moving",
    "predicting",
    "preliminary",
    "finalized",
    "nothing, with combinations out",
];

fn event_kind(event: &OnlineEvent) -> usize {
    match event {
        OnlineEvent::Rejected { .. } | OnlineEvent::Dropout { .. } => 1,
        OnlineEvent::GripperMoving { .. } => 2,
        OnlineEvent::Predicting { .. } => 3,
        OnlineEvent::Preliminary { .. } => 4,
        OnlineEvent::Finalized { .. } => 5,
    }
}

/// One line of latency figures, µs.
fn latency_line(l: &[f64]) -> String {
    let over = |limit: f64| l.len() - l.partition_point(|&x| x <= limit);
    format!(
        "{} pushes: p50 {:.1}, p99 {:.1}, p99.9 {:.1}, p99.99 {:.1}, max {:.0} µs; {} > 50 µs, {} > 200 µs",
        l.len(),
        percentile(l, 0.5),
        percentile(l, 0.99),
        percentile(l, 0.999),
        percentile(l, 0.9999),
        l.last().unwrap(),
        over(50.0),
        over(200.0),
    )
}

fn print(name: &str, run: &Run) {
    let max_of = |values: &[f64]| values.iter().copied().fold(0.0, f64::max);
    let mean_of = |values: &[f64]| values.iter().sum::<f64>() / values.len().max(1) as f64;
    println!("{name} (load {} -> {}):", run.load_before, run.load_after);
    println!("    all        {}", latency_line(&run.latencies));
    println!(
        "    undisturbed {} ({} pushes preempted by the OS, {} waited)",
        latency_line(&run.undisturbed),
        run.preempted,
        run.blocked
    );
    let slow: Vec<String> = EVENT_KINDS
        .iter()
        .zip(run.slow)
        .filter(|(_, count)| *count > 0)
        .map(|(kind, count)| format!("{count} reporting {kind}"))
        .collect();
    println!(
        "    pushes over {SLOW_US} µs of processor time: {}",
        if slow.is_empty() {
            "none".into()
        } else {
            slow.join(", ")
        },
    );
    let slowest: Vec<String> = run
        .slowest
        .iter()
        .map(|(wall, cpu, kind)| {
            format!(
                "{wall:.0} ({cpu:.0} on the processor, {})",
                EVENT_KINDS[*kind]
            )
        })
        .collect();
    println!(
        "    most processor time in a push, µs: {}",
        slowest.join(", ")
    );
    println!(
        "    {} regions final: gripper skill end -> cut mean {:.1} / max {:.1} ms of stream time; \
         cut -> Finalized mean {:.2} / max {:.2} ms wall clock, mean {:.1} / max {:.0} pushes",
        run.final_ms.len(),
        1e3 * mean_of(&run.gripper_to_cut_s),
        1e3 * max_of(&run.gripper_to_cut_s),
        mean_of(&run.final_ms),
        max_of(&run.final_ms),
        mean_of(&run.final_pushes),
        max_of(&run.final_pushes),
    );
    println!(
        "    allocations on the pushing thread after warm-up: {} in {} pushes without events, {} in {} pushes with events",
        run.quiet_allocations, run.quiet_pushes, run.event_allocations, run.event_pushes
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let option = |name: &str, default: f64| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .and_then(|v| v.parse().ok())
            .unwrap_or(default)
    };
    let hours = option("--hours", 1.0);
    let runs = option("--runs", 3.0) as usize;
    let paced = args.iter().any(|a| a == "--paced");
    // As a real-time process would (libfranka asks for it too): every page resident from its
    // allocation on, so that the first touch of a reserved buffer is no page fault in a push.
    // SAFETY: mlockall has no memory-safety preconditions.
    let locked = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } == 0;

    let started = Instant::now();
    // Trained as bench_recognizer's: every task kind of three simulated teachers at 50 Hz.
    let model = Arc::new(train(&three_teachers()));
    // The stream of long_run.
    let source = SimParams {
        users: 6,
        seed: 2,
        rate_hz: RATE_HZ,
        kinds: vec![TaskKind::Stamping, TaskKind::Assembly],
        ..SimParams::default()
    };
    let pieces: Vec<Vec<Sample>> = skillseg_sim::simulate(&source, &|_, _| {})
        .expect("valid simulation")
        .into_iter()
        .map(|demo| demo.demonstration.samples().to_vec())
        .collect();
    let total = (hours * 3600.0 * RATE_HZ) as usize;
    println!(
        "model trained in {:.1} s (window SVM {} SVs, segment SVM {} SVs); streaming {hours} h at \
         {RATE_HZ} Hz from {} simulated stamping and assembly demonstrations repeated; {} cores; \
         memory {}",
        started.elapsed().as_secs_f64(),
        model.window.support_vectors(),
        model.segment.support_vectors(),
        pieces.len(),
        std::thread::available_parallelism().map_or(0, usize::from),
        if locked {
            "locked (mlockall)"
        } else {
            "not locked (mlockall refused)"
        },
    );

    // One pass through the demonstrations grows every buffer to its longest region.
    let warm_up: usize = pieces.iter().map(Vec::len).sum();
    let measure = |mut recognizer: Recognizer| {
        // Regions of up to a minute (the forced cut's horizon) never grow a buffer in a push.
        recognizer.reserve((60.0 * RATE_HZ) as usize);
        run(recognizer, &pieces, total, warm_up, paced)
    };
    let inline = measure(Recognizer::Inline(OnlineRecognizer::new(Arc::clone(
        &model,
    ))));
    println!(
        "regions end every {:.1} s on average (a gripper skill each); allocations counted after \
         the first {:.0} s (one pass through the demonstrations)",
        hours * 3600.0 / inline.final_ms.len().max(1) as f64,
        warm_up as f64 / RATE_HZ
    );
    print("OnlineRecognizer (combines in push)", &inline);

    let mut best: Option<Run> = None;
    for index in 1..=runs {
        let realtime = measure(Recognizer::Realtime(RealtimeRecognizer::new(Arc::clone(
            &model,
        ))));
        print(&format!("RealtimeRecognizer run {index}/{runs}"), &realtime);
        assert!(
            realtime.segments == inline.segments,
            "the real-time recogniser's final segments differ from the inline one's"
        );
        let max = |run: &Run| *run.latencies.last().unwrap();
        if best.as_ref().is_none_or(|b| max(&realtime) < max(b)) {
            best = Some(realtime);
        }
    }
    if let Some(best) = best {
        println!(
            "final segments of every run equal the inline recogniser's ({} segments)",
            best.segments.len()
        );
        print(
            &format!("RealtimeRecognizer best of {runs} (smallest max)"),
            &best,
        );
    }
}
