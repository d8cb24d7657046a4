//! Feature-extraction throughput on 0.4 s windows at 50 Hz (20 samples), for comparison with
//! `tools/oracle/tsfresh_bench.py` on the same number of windows. Prints figures; not a test.
//!
//! ```text
//! cargo run --release -p skillseg-features --example bench_features [-- WINDOWS]
//! ```

use skillseg_core::nalgebra::{UnitQuaternion, Vector3};
use skillseg_core::{GripperState, Sample};
use skillseg_features::{
    FEATURE_COUNT, KinematicsTracker, SlidingWindow, WindowConfig, segment_features,
};
use std::hint::black_box;
use std::time::Instant;

const RATE_HZ: f64 = 50.0;
const WINDOW_SAMPLES: usize = 20;

/// A smooth synthetic motion with contact-like force bursts.
fn recording(count: usize) -> Vec<Sample> {
    (0..count)
        .map(|k| {
            let t = k as f64 / RATE_HZ;
            let rotation =
                UnitQuaternion::from_euler_angles(0.3 * t.sin(), 0.2 * (0.7 * t).cos(), 0.1 * t);
            Sample {
                time: t,
                position: Vector3::new(0.4 + 0.1 * (0.5 * t).sin(), 0.2 * (0.3 * t).cos(), 0.3),
                orientation: rotation.into_inner(),
                force: Vector3::new(2.0 * (3.1 * t).sin(), 0.5, 10.0 * (0.9 * t).sin().max(0.0)),
                torque: Vector3::new(0.1 * (2.3 * t).cos(), 0.2 * (1.7 * t).sin(), 0.05),
                gripper_width: 0.05,
                gripper_state: GripperState::NoObject,
            }
        })
        .collect()
}

fn rate(count: usize, seconds: f64) -> String {
    format!(
        "{:>12.0}/s  ({:.3} µs each)",
        count as f64 / seconds,
        seconds * 1e6 / count as f64
    )
}

fn main() {
    let windows: usize = std::env::args()
        .nth(1)
        .map(|a| a.parse().expect("WINDOWS must be a number"))
        .unwrap_or(1_000_000);
    let samples = recording(windows + WINDOW_SAMPLES - 1);

    let start = Instant::now();
    let mut tracker = KinematicsTracker::new();
    for sample in &samples {
        black_box(tracker.push(black_box(sample)));
    }
    let kinematics_s = start.elapsed().as_secs_f64();
    let derived = KinematicsTracker::new().derive(&samples);

    let config = WindowConfig::new(WINDOW_SAMPLES as f64 / RATE_HZ, RATE_HZ).unwrap();
    let mut window = SlidingWindow::new(&config);
    let start = Instant::now();
    let mut checksum = 0.0;
    for sample in &derived {
        checksum += window.push(black_box(*sample))[FEATURE_COUNT - 1];
    }
    let sliding_s = start.elapsed().as_secs_f64();
    assert_eq!(window.len(), WINDOW_SAMPLES);

    let start = Instant::now();
    let mut out = [0.0; FEATURE_COUNT];
    for slice in derived.windows(WINDOW_SAMPLES) {
        segment_features(black_box(slice), &mut out);
        checksum += out[FEATURE_COUNT - 1];
    }
    let batch_s = start.elapsed().as_secs_f64();
    black_box(checksum);

    println!(
        "{windows} windows of {WINDOW_SAMPLES} samples (0.4 s at 50 Hz), 35 features each, one thread"
    );
    println!(
        "kinematics tracker    {}",
        rate(samples.len(), kinematics_s)
    );
    println!(
        "sliding window        {}  windows, {} re-syncs",
        rate(derived.len(), sliding_s),
        window.resync_count()
    );
    println!("segment_features      {}  windows", rate(windows, batch_s));
}
