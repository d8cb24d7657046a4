//! Long-run benchmark: streams hours of 1 kHz data through the online recogniser and prints,
//! for every hour, the peak and current resident memory (Linux `/proc/self/status`), the
//! samples still buffered and the throughput, so that flat memory and steady speed can be
//! read off.
//!
//! The data are simulated stamping and assembly demonstrations of six teachers at 1 kHz,
//! repeated back to back with increasing time. With `--no-gripper` the gripper channels are
//! held open and idle, so the session has no gripper skill at all and only the forced cut of
//! long stretches bounds the buffers.
//!
//! ```sh
//! cargo run --release -p skillseg-recognize --example long_run -- [--hours 8] [--no-gripper]
//! ```

#[path = "../tests/common/mod.rs"]
mod common;

use common::train;
use skillseg_core::{GripperState, Sample};
use skillseg_recognize::{OnlineEvent, OnlineRecognizer};
use skillseg_sim::{SimParams, TaskKind};
use std::sync::Arc;
use std::time::Instant;

const RATE_HZ: f64 = 1000.0;

/// `VmHWM` and `VmRSS` of this process, MiB (zero where /proc is missing).
fn memory_mib() -> (f64, f64) {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let field = |name: &str| {
        status
            .lines()
            .find(|line| line.starts_with(name))
            .and_then(|line| line.split_whitespace().nth(1))
            .and_then(|kb| kb.parse::<f64>().ok())
            .map_or(0.0, |kb| kb / 1024.0)
    };
    (field("VmHWM:"), field("VmRSS:"))
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let hours: u32 = args
        .iter()
        .position(|a| a == "--hours")
        .and_then(|i| args.get(i + 1))
        .and_then(|h| h.parse().ok())
        .unwrap_or(8);
    let no_gripper = args.iter().any(|a| a == "--no-gripper");

    let training = SimParams {
        users: 2,
        seed: 1,
        rate_hz: 50.0,
        kinds: vec![TaskKind::Batches, TaskKind::Stamping],
        ..SimParams::default()
    };
    let model = Arc::new(train(&training));
    let source = SimParams {
        users: 6,
        seed: 2,
        rate_hz: RATE_HZ,
        kinds: vec![TaskKind::Stamping, TaskKind::Assembly],
        ..SimParams::default()
    };
    let mut pieces: Vec<Vec<Sample>> = skillseg_sim::simulate(&source, &|_, _| {})
        .unwrap()
        .into_iter()
        .map(|demo| demo.demonstration.samples().to_vec())
        .collect();
    if no_gripper {
        for sample in pieces.iter_mut().flatten() {
            sample.gripper_state = GripperState::NoObject;
            sample.gripper_width = 0.085;
        }
    }
    let source_s: f64 = pieces
        .iter()
        .map(|p| p.last().unwrap().time - p[0].time)
        .sum();
    println!(
        "streaming {hours} h at {RATE_HZ} Hz{}: {} simulated demonstrations ({:.0} s) repeated",
        if no_gripper {
            ", gripper idle (no gripper skills)"
        } else {
            ""
        },
        pieces.len(),
        source_s
    );
    let (peak, rss) = memory_mib();
    println!("after simulating and training: peak {peak:.1} MiB, resident {rss:.1} MiB");
    // The peak so far is the simulation's and the training's; restart it (Linux: writing 5 to
    // clear_refs resets VmHWM to the current resident size) so that it measures streaming only.
    if std::fs::write("/proc/self/clear_refs", "5").is_ok() {
        let (peak, _) = memory_mib();
        println!("peak reset to {peak:.1} MiB before streaming");
    }
    println!(
        "{:>4} {:>12} {:>10} {:>12} {:>10} {:>14} {:>12} {:>10}",
        "hour",
        "samples",
        "peak MiB",
        "resident MiB",
        "buffered",
        "most buffered",
        "samples/s",
        "x realtime"
    );

    let mut online = OnlineRecognizer::new(model);
    let samples_per_hour = (3600.0 * RATE_HZ) as usize;
    let mut offset = 0.0;
    let mut pushed = 0usize;
    let mut final_segments = 0usize;
    let mut rejected = 0usize;
    let mut most_buffered = 0usize;
    let mut hour = 0;
    let mut hour_started = Instant::now();
    'session: loop {
        for piece in &pieces {
            let start = piece[0].time;
            for sample in piece {
                let shifted = Sample {
                    time: sample.time - start + offset,
                    ..*sample
                };
                for event in online.push(&shifted) {
                    if let OnlineEvent::Rejected { .. } = event {
                        rejected += 1;
                    }
                }
                pushed += 1;
                most_buffered = most_buffered.max(online.buffered());
                if pushed.is_multiple_of(samples_per_hour) {
                    hour += 1;
                    let seconds = hour_started.elapsed().as_secs_f64();
                    let (peak, rss) = memory_mib();
                    let throughput = samples_per_hour as f64 / seconds;
                    println!(
                        "{hour:>4} {pushed:>12} {peak:>10.1} {rss:>12.1} {:>10} {most_buffered:>14} \
                         {throughput:>12.0} {:>10.0}",
                        online.buffered(),
                        throughput / RATE_HZ
                    );
                    hour_started = Instant::now();
                    if hour == hours {
                        break 'session;
                    }
                }
            }
            offset += piece.last().unwrap().time - start + 1.0 / RATE_HZ;
            // A live session hands final segments on (display, file) and does not keep them.
            final_segments += online.take_finalized().len();
        }
    }
    online.finish();
    final_segments += online.take_finalized().len();
    println!(
        "{final_segments} final segments, {rejected} samples rejected, at most {most_buffered} \
         samples ({:.1} s) buffered",
        most_buffered as f64 / RATE_HZ
    );
}
