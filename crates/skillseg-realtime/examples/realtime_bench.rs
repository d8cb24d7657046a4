//! Push latency of a long session at 1 kHz, printed as figures (not a timed test): every push
//! of an hour (by default) of simulated stamping and assembly demonstrations back to back,
//! through [`RealtimeRecognizer`] (region combination on the worker thread) and, for
//! comparison, through the ordinary [`OnlineRecognizer`], which combines inside `push` (that
//! reference run always pushes back to back under the normal policy; the options below are for
//! the real-time runs).
//!
//! For each run it prints:
//! * the push latency (p50, p99, p99.9, p99.99, max; pushes over 50 and 200 µs), over all
//!   pushes and over those during which the operating system did not switch the thread out
//!   (getrusage), so that other processes' share of this machine can be told from ours;
//! * the same by what a push did: `quiet` (the symbolic recogniser and the kinematics, and
//!   in the real-time recogniser a slice of the window SVM's prediction), `grid step` (the
//!   sliding window, and its whole SVM prediction in the ordinary recogniser; every 20th
//!   sample at 1 kHz),
//!   `event` (a contact or a gripper skill starts), `hand-out` (a region cut, or a finished
//!   run copied out, and handed over) and `drain` (results taken back: `Finalized`,
//!   `Preliminary`), with the processor time of the slowest;
//! * the delay from a gripper skill's end to the push that cuts its region (stream time), and
//!   from that push to the one that reports its `Finalized` (wall clock and pushes; the
//!   samples are pushed as fast as possible, at 1 kHz with `--paced`, or at `--speed X` times
//!   that, e.g. 20 kHz for `--speed 20`, which gives the worker time to keep up as in a real
//!   loop while an hour takes 3 minutes);
//! * the allocations and frees on the pushing thread after one warm-up pass, and the load
//!   average;
//! * beside the wall-clock figures (the headline), the pushes' processor time (max, p99.99),
//!   how many pushes took over 200 µs of wall clock while their processor time stayed below it
//!   (the thread was preempted, or its virtual processor stolen, rather than working), and the
//!   machine's steal time during the run (`/proc/stat`: time the hypervisor ran other guests
//!   on this one's processors).
//!
//! Timings on a shared machine vary, so the real-time recogniser runs `--runs` times (3) and
//! the run with the smallest max is printed again at the end. Every run's final segments are
//! checked against the ordinary recogniser's.
//!
//! ```sh
//! cargo run --release -p skillseg-realtime --example realtime_bench -- [--hours 1] [--runs 3] \
//!     [--model PATH] [--paced | --speed X] [--spin] [--mlock] [--fifo PRIORITY] [--cpu N]
//! ```
//!
//! * `--model PATH`: the model file at PATH (as `skillseg train` writes it, or the built-in
//!   default model as `skillseg` caches it, `~/.cache/skillseg/default-model-*.json`) instead
//!   of the bench's own (every task kind of three simulated teachers at 50 Hz, trained at the
//!   start);
//! * `--spin` (with `--paced` or `--speed`): the pushing thread busy-waits for the next
//!   sample instead of sleeping, as a loop on a core of its own may; a sleeping thread lets
//!   the processor go idle (on a VM, to other guests), and the next pushes find the caches
//!   cold. With `--fifo` this keeps a core busy for the run;
//! * `--mlock`: `mlockall` (every page resident, as a real-time process would have it; needs
//!   `CAP_IPC_LOCK` or a large enough `ulimit -l`);
//! * `--fifo PRIORITY`: the pushing thread under `SCHED_FIFO` at that priority (1-99; needs
//!   root or `CAP_SYS_NICE`, or an `rtprio` limit). The recogniser's worker demotes itself to
//!   the time-sharing batch policy. Pushing back to back, the thread then keeps one core busy for the run
//!   (the kernel's real-time throttling leaves others 5 %); `--paced` and `--speed` do not;
//! * `--cpu N`: pins the pushing thread to processor N (the worker may run anywhere).

#[path = "../../skillseg-recognize/tests/common/mod.rs"]
mod common;

use common::{three_teachers, train};
use skillseg_core::Sample;
use skillseg_realtime::RealtimeRecognizer;
use skillseg_recognize::{ModelFile, OnlineEvent, OnlineRecognizer, RecognizerModel, TaskSegment};
use skillseg_sim::{SimParams, TaskKind};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::Arc;
use std::time::{Duration, Instant};

const RATE_HZ: f64 = 1000.0;

thread_local! {
    /// Allocations (and reallocations) and frees made by this thread: the pushing thread's,
    /// not the worker's.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
    static FREES: Cell<usize> = const { Cell::new(0) };
}

struct CountingAllocator;

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|count| count.set(count.get() + 1));
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        FREES.with(|count| count.set(count.get() + 1));
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|count| count.set(count.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// Calls into the allocator by this thread so far: allocations and frees.
fn allocator_calls() -> (usize, usize) {
    (ALLOCATIONS.with(Cell::get), FREES.with(Cell::get))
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

/// The machine's steal time so far, s: the `steal` column of `/proc/stat`'s `cpu` line (all
/// processors), in the kernel's clock ticks (`USER_HZ`); `None` where it cannot be read.
fn steal_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/stat").ok()?;
    let steal: f64 = stat
        .lines()
        .find(|line| line.starts_with("cpu "))?
        .split_whitespace()
        .nth(8)?
        .parse()
        .ok()?;
    // SAFETY: sysconf has no preconditions.
    let ticks_per_s = unsafe { libc::sysconf(libc::_SC_CLK_TCK) };
    (ticks_per_s > 0).then(|| steal / ticks_per_s as f64)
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

    /// The last final segment, if it is a gripper skill (which then closes the region just
    /// reported final).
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

/// At what rate samples are pushed, and how the pushing thread waits for the next one.
#[derive(Clone, Copy)]
struct Pacing {
    /// Times the rate the samples were recorded at.
    speed: f64,
    /// Busy-waits instead of sleeping, so that the processor never goes idle between pushes.
    spin: bool,
}

/// What a push did, by its costliest part (see the module docs).
const KINDS: [&str; 5] = ["quiet", "grid step", "event", "hand-out", "drain"];

/// What one run measured.
struct Run {
    /// Push latencies, µs, sorted: every push, and those the operating system did not take
    /// the processor away from (no involuntary context switch) and that did not wait (no
    /// voluntary one).
    latencies: Vec<f64>,
    undisturbed: Vec<f64>,
    /// Every push's processor time, µs, sorted.
    cpu_times: Vec<f64>,
    /// Pushes over [`SLOW_US`] of wall clock whose processor time stayed below it.
    slow_not_working: usize,
    /// The machine's steal time during the run, s (all processors), and the run's duration.
    steal_s: Option<f64>,
    wall_s: f64,
    preempted: usize,
    blocked: usize,
    /// Latencies by [`KINDS`], sorted, and each kind's largest processor time, µs.
    by_kind: [Vec<f64>; KINDS.len()],
    max_cpu: [f64; KINDS.len()],
    /// Wall-clock ms from the push that cut a region closed by a gripper skill to the push
    /// that reports its `Finalized`, and the same in pushes.
    final_ms: Vec<f64>,
    final_pushes: Vec<f64>,
    /// Stream seconds from a region's closing gripper skill's end to its cut.
    gripper_to_cut_s: Vec<f64>,
    /// Pushes after the warm-up pass, and the allocations and frees in them.
    counted_pushes: usize,
    allocations: usize,
    frees: usize,
    segments: Vec<TaskSegment>,
    load_before: String,
    load_after: String,
}

/// The push latency target, µs: a push over it that did not spend it working was kept from
/// running (preempted, or stolen by the hypervisor).
const SLOW_US: f64 = 200.0;

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

/// Pushes `total` samples of `pieces` back to back (shifted to one time line), as fast as
/// possible or as `pacing` says. `warm_up` samples go
/// by before allocations are counted. `on_grid` says whether the recogniser's kinematics put
/// a sample on the feature grid.
fn run(
    mut recognizer: Recognizer,
    on_grid: &mut dyn FnMut(&Sample) -> bool,
    pieces: &[Vec<Sample>],
    total: usize,
    warm_up: usize,
    pacing: Option<Pacing>,
) -> Run {
    let load_before = load();
    let steal_before = steal_s();
    let mut latencies = Vec::with_capacity(total);
    let mut undisturbed = Vec::with_capacity(total);
    let mut cpu_times = Vec::with_capacity(total);
    let mut slow_not_working = 0;
    let mut by_kind: [Vec<f64>; KINDS.len()] = Default::default();
    let mut max_cpu = [0.0; KINDS.len()];
    let (mut preempted, mut blocked) = (0, 0);
    // When each push began, s after the session's start.
    let mut push_started = Vec::with_capacity(total);
    let (mut final_ms, mut final_pushes, mut gripper_to_cut_s) =
        (Vec::new(), Vec::new(), Vec::new());
    let (mut counted_pushes, mut allocations, mut frees) = (0, 0, 0);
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
                let on_grid = on_grid(&shifted);
                if let Some(pacing) = &pacing {
                    let due = Duration::from_secs_f64(pushed as f64 / (pacing.speed * RATE_HZ));
                    if pacing.spin {
                        while session_start.elapsed() < due {
                            std::hint::spin_loop();
                        }
                    } else if let Some(wait) = due.checked_sub(session_start.elapsed()) {
                        std::thread::sleep(wait);
                    }
                }
                push_started.push(session_start.elapsed().as_secs_f64());
                let combining = recognizer.combining();
                let (involuntary, voluntary) = context_switches();
                let (allocated, freed) = allocator_calls();
                let cpu = thread_cpu_us();
                let began = Instant::now();
                let events = recognizer.push(&shifted);
                let took = began.elapsed().as_secs_f64() * 1e6;
                let cpu = thread_cpu_us() - cpu;
                let (allocated_after, freed_after) = allocator_calls();
                let switches = context_switches();
                let finals = events
                    .iter()
                    .filter(|event| matches!(event, OnlineEvent::Finalized { .. }))
                    .count();
                let drained = events.iter().any(|event| {
                    matches!(
                        event,
                        OnlineEvent::Finalized { .. } | OnlineEvent::Preliminary { .. }
                    )
                });
                let reported = !events.is_empty();
                let kind = if drained {
                    4
                } else if recognizer.combining() > combining {
                    3
                } else if reported {
                    2
                } else {
                    usize::from(on_grid)
                };
                latencies.push(took);
                cpu_times.push(cpu);
                slow_not_working += usize::from(took > SLOW_US && cpu < SLOW_US);
                by_kind[kind].push(took);
                max_cpu[kind] = f64::max(max_cpu[kind], cpu);
                match (switches.0 > involuntary, switches.1 > voluntary) {
                    (false, false) => undisturbed.push(took),
                    (true, _) => preempted += 1,
                    (false, true) => blocked += 1,
                }
                if pushed >= warm_up {
                    counted_pushes += 1;
                    allocations += allocated_after - allocated;
                    frees += freed_after - freed;
                }
                // A region closed by a gripper skill ends with it; the symbolic recogniser
                // confirms the gripper skill, and the region is cut, at the push of the
                // sample after it (`gripper skill end -> cut`, stream time, measured on the
                // inline recogniser, which reports it there), so the delay to `Finalized`
                // counts from that push.
                if finals > 0 {
                    if let Some(gripper) = recognizer.last_gripper() {
                        if matches!(recognizer, Recognizer::Inline(_)) {
                            gripper_to_cut_s.push(shifted.time - gripper.end);
                        }
                        let cut = gripper.end_index.min(pushed);
                        final_pushes.push((pushed - cut) as f64);
                        final_ms.push(
                            (session_start.elapsed().as_secs_f64() - push_started[cut]) * 1e3,
                        );
                    }
                    // A live session hands final segments on as they come (outside the
                    // timed push; the vector is freed here, not in a push).
                    segments.extend(recognizer.take_finalized());
                }
                pushed += 1;
            }
            offset += piece.last().unwrap().time - start + 1.0 / RATE_HZ;
        }
    }
    let wall_s = session_start.elapsed().as_secs_f64();
    let steal_s = steal_s()
        .zip(steal_before)
        .map(|(after, before)| after - before);
    recognizer.finish();
    segments.extend(recognizer.take_finalized());
    latencies.sort_by(f64::total_cmp);
    cpu_times.sort_by(f64::total_cmp);
    undisturbed.sort_by(f64::total_cmp);
    for latencies in &mut by_kind {
        latencies.sort_by(f64::total_cmp);
    }
    Run {
        latencies,
        undisturbed,
        cpu_times,
        slow_not_working,
        steal_s,
        wall_s,
        preempted,
        blocked,
        by_kind,
        max_cpu,
        final_ms,
        final_pushes,
        gripper_to_cut_s,
        counted_pushes,
        allocations,
        frees,
        segments,
        load_before,
        load_after: load(),
    }
}

/// One line of latency figures, µs.
fn latency_line(l: &[f64]) -> String {
    let over = |limit: f64| l.len() - l.partition_point(|&x| x <= limit);
    format!(
        "{} pushes: p50 {:.1}, p99 {:.1}, p99.9 {:.1}, p99.99 {:.1}, max {:.0} µs; {} > 50 µs, {} > {SLOW_US} µs",
        l.len(),
        percentile(l, 0.5),
        percentile(l, 0.99),
        percentile(l, 0.999),
        percentile(l, 0.9999),
        l.last().copied().unwrap_or(f64::NAN),
        over(50.0),
        over(SLOW_US),
    )
}

fn print(name: &str, run: &Run) {
    let max_of = |values: &[f64]| values.iter().copied().fold(0.0, f64::max);
    let mean_of = |values: &[f64]| values.iter().sum::<f64>() / values.len().max(1) as f64;
    println!("{name} (load {} -> {}):", run.load_before, run.load_after);
    println!("    all         {}", latency_line(&run.latencies));
    println!(
        "    undisturbed {} ({} pushes preempted by the OS, {} waited)",
        latency_line(&run.undisturbed),
        run.preempted,
        run.blocked
    );
    let cpu = &run.cpu_times;
    println!(
        "    processor time of a push: p99.99 {:.1}, max {:.0} µs; {} pushes over {SLOW_US} µs \
         wall clock under {SLOW_US} µs of processor time (preempted or stolen); steal time {}",
        percentile(cpu, 0.9999),
        cpu.last().copied().unwrap_or(f64::NAN),
        run.slow_not_working,
        match run.steal_s {
            Some(steal) => format!(
                "{steal:.1} s in {:.0} s ({:.2} % of {} processors)",
                run.wall_s,
                100.0 * steal / (run.wall_s * processors() as f64),
                processors()
            ),
            None => "unknown (no /proc/stat)".into(),
        }
    );
    for ((kind, latencies), cpu) in KINDS.iter().zip(&run.by_kind).zip(run.max_cpu) {
        println!(
            "    {kind:<11} {}; most processor time {cpu:.0} µs",
            latency_line(latencies)
        );
    }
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
        "    on the pushing thread after warm-up: {} allocations and {} frees in {} pushes",
        run.allocations, run.frees, run.counted_pushes
    );
}

/// Processors this process may run on.
fn processors() -> usize {
    std::thread::available_parallelism().map_or(1, usize::from)
}

/// The model `--model PATH` names, else the bench's own, and what it is.
fn bench_model(args: &[String]) -> (RecognizerModel, String) {
    let Some(at) = args.iter().position(|a| a == "--model") else {
        return (
            train(&three_teachers()),
            "model trained on every task kind of three simulated teachers at 50 Hz".into(),
        );
    };
    let Some(path) = args.get(at + 1) else {
        eprintln!("realtime_bench: --model takes a model file");
        std::process::exit(2);
    };
    let file: ModelFile = skillseg_io::read_json(path).unwrap_or_else(|err| {
        eprintln!("realtime_bench: {err}");
        std::process::exit(2);
    });
    if let Err(why) = file.check() {
        eprintln!("realtime_bench: {path}: {why}");
        std::process::exit(2);
    }
    (file.model, format!("model {path} ({})", file.trained_on))
}

/// Puts the calling thread under `SCHED_FIFO` at `priority`; says why not if it cannot.
fn set_fifo(priority: i32) -> Result<(), std::io::Error> {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: a plain system call on the calling thread with a valid argument.
    match unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) } {
        0 => Ok(()),
        code => Err(std::io::Error::from_raw_os_error(code)),
    }
}

/// Pins the calling thread to processor `cpu`.
fn pin(cpu: usize) -> Result<(), std::io::Error> {
    // SAFETY: an all-zero cpu_set_t is the empty set; CPU_SET and sched_setaffinity get
    // valid pointers.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(cpu, &mut set);
        if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) == 0 {
            Ok(())
        } else {
            Err(std::io::Error::last_os_error())
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let option = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .map(|i| args.get(i + 1).and_then(|v| v.parse::<f64>().ok()))
    };
    let number = |name: &str, default: f64| match option(name) {
        None => default,
        Some(Some(value)) => value,
        Some(None) => {
            eprintln!("realtime_bench: {name} takes a number");
            std::process::exit(2);
        }
    };
    let hours = number("--hours", 1.0);
    let runs = number("--runs", 3.0) as usize;
    // Samples pushed at this many times their rate (`--paced`: 1), or back to back.
    let speed = if args.iter().any(|a| a == "--paced") {
        Some(1.0)
    } else {
        option("--speed").map(|_| number("--speed", 1.0))
    };
    let spin = args.iter().any(|a| a == "--spin");
    let pacing = speed.map(|speed| Pacing { speed, spin });
    let mut setup = Vec::new();
    if args.iter().any(|a| a == "--mlock") {
        // Every page resident from its allocation on, so that no push page-faults.
        // SAFETY: mlockall has no memory-safety preconditions.
        if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } == 0 {
            setup.push("memory locked (mlockall)".to_string());
        } else {
            setup.push(format!(
                "mlockall refused: {}",
                std::io::Error::last_os_error()
            ));
        }
    }

    let started = Instant::now();
    // By default trained as bench_recognizer's: every task kind of three simulated teachers.
    let (model, model_name) = bench_model(&args);
    let model = Arc::new(model);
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
        "{model_name}, ready in {:.1} s (window SVM {} SVs, segment SVM {} SVs); streaming {hours} h \
         at {RATE_HZ} Hz from {} simulated stamping and assembly demonstrations repeated{}; {} cores; {}",
        started.elapsed().as_secs_f64(),
        model.window.support_vectors(),
        model.segment.support_vectors(),
        pieces.len(),
        match speed {
            Some(speed) if spin => format!(", paced at {speed}x (spinning)"),
            Some(speed) => format!(", paced at {speed}x"),
            None => " back to back".into(),
        },
        processors(),
        if setup.is_empty() {
            "no mlockall".to_string()
        } else {
            setup.join(", ")
        },
    );

    // One pass through the demonstrations grows every buffer to its longest region.
    let warm_up: usize = pieces.iter().map(Vec::len).sum();
    let measure = |mut recognizer: Recognizer, pacing: Option<Pacing>| {
        // Regions of up to a minute (the forced cut's horizon) never grow a buffer in a push.
        recognizer.reserve((60.0 * RATE_HZ) as usize);
        // The recogniser's own grid, followed on a copy of its kinematics.
        let mut kinematics = model.params.kinematics();
        let mut on_grid = |sample: &Sample| kinematics.push(sample).on_grid;
        run(recognizer, &mut on_grid, &pieces, total, warm_up, pacing)
    };
    // The reference (its segments, and what combining inside a push costs) runs back to back
    // under the normal policy even when the real-time runs are paced or `SCHED_FIFO`: pacing
    // would double the bench's duration, and a `SCHED_FIFO` thread pushing back to back would
    // take a core from everything else on the machine for the whole run.
    let inline = measure(
        Recognizer::Inline(OnlineRecognizer::new(Arc::clone(&model))),
        None,
    );
    println!(
        "regions end every {:.1} s on average (a gripper skill each); allocations counted after \
         the first {:.0} s (one pass through the demonstrations)",
        hours * 3600.0 / inline.final_ms.len().max(1) as f64,
        warm_up as f64 / RATE_HZ
    );
    print("OnlineRecognizer (combines in push; back to back)", &inline);

    let mut scheduling = Vec::new();
    if option("--fifo").is_some() {
        let priority = number("--fifo", 0.0) as i32;
        scheduling.push(match set_fifo(priority) {
            Ok(()) => format!("pushing thread SCHED_FIFO {priority}"),
            Err(err) => format!("SCHED_FIFO {priority} refused: {err}"),
        });
    }
    if option("--cpu").is_some() {
        let cpu = number("--cpu", 0.0) as usize;
        scheduling.push(match pin(cpu) {
            Ok(()) => format!("pushing thread pinned to processor {cpu}"),
            Err(err) => format!("pinning to processor {cpu} refused: {err}"),
        });
    }
    println!(
        "real-time runs: {}",
        if scheduling.is_empty() {
            "normal scheduling".to_string()
        } else {
            scheduling.join(", ")
        }
    );

    let mut best: Option<Run> = None;
    for index in 1..=runs {
        let realtime = measure(
            Recognizer::Realtime(RealtimeRecognizer::new(Arc::clone(&model))),
            pacing,
        );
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
