//! Bags written by an independent implementation, the Python `rosbags` package
//! (`tools/rosbags/csv_to_bag.py`), as MCAP and as SQLite, from simulated CSV demonstrations at
//! 50 Hz and 1 kHz with the pose at 100 Hz and the joint states at 30 Hz on their own clocks:
//! read back they give the CSV's samples within interpolation tolerance, and `segment` gives
//! the CSV's sequence with boundaries within one wrench period. A truncated MCAP is read up to
//! its last complete message.
//!
//! Needs `python3` with `rosbags` (`pip install rosbags`); without it the tests say so and
//! pass, except where `SKILLSEG_ROSBAGS=require` or `CI=true` (as in `.ci/run`, which installs
//! it), where a missing package fails them.
#![cfg(feature = "ros2")]

mod common;

use common::{path, run_ok, scratch, simulate_and_train};
use skillseg_core::{Demonstration, Sample};
use skillseg_ros2::{TopicMap, read_bag};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

const WRITER: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../tools/rosbags/csv_to_bag.py"
);
const POSE_HZ: f64 = 100.0;
const JOINTS_HZ: f64 = 30.0;

/// Whether `rosbags` can be used; panics where it is required and missing.
fn rosbags_available() -> bool {
    let found = Command::new("python3")
        .args(["-c", "import rosbags"])
        .output()
        .is_ok_and(|output| output.status.success());
    let required = std::env::var("SKILLSEG_ROSBAGS").is_ok_and(|v| v == "require")
        || std::env::var("CI").is_ok_and(|v| v == "true");
    if !found {
        assert!(
            !required,
            "python3 with the rosbags package is required here (pip install rosbags)"
        );
        eprintln!("skipped: python3 with the rosbags package not found (pip install rosbags)");
    }
    found
}

/// Writes `csv` as a bag directory `out` with the independent writer.
fn write_with_rosbags(csv: &Path, out: &Path, storage: &str) {
    let output = Command::new("python3")
        .arg(WRITER)
        .args([path(csv), path(out), "--storage", storage])
        .args(["--pose-hz", &POSE_HZ.to_string()])
        .args(["--joints-hz", &JOINTS_HZ.to_string()])
        .output()
        .expect("python3 runs");
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
}

/// A simulated stamping demonstration at `rate` Hz, with a model trained on teacher 1 at
/// 50 Hz (shared by the tests; trained once).
fn demonstration(rate: u32) -> (PathBuf, &'static Path) {
    static MODEL: OnceLock<PathBuf> = OnceLock::new();
    let model = MODEL.get_or_init(|| {
        let directory = scratch("rosbags-model");
        simulate_and_train(&directory, &["--users", "1", "--kinds", "stamping"], "1").1
    });
    let data = scratch(&format!("rosbags-{rate}hz"));
    run_ok(&[
        "simulate",
        "--out",
        path(&data),
        "--users",
        "2",
        "--kinds",
        "stamping",
        "--rate",
        &rate.to_string(),
    ]);
    (data.join("user2-stamping.csv"), model)
}

/// How far a topic resampled at `period` may be from the CSV at sample `index`: linear
/// interpolation between two values taken within one period of the sample (each itself
/// between the CSV samples around its stamp) stays within the range the signal spans there.
fn spread(samples: &[Sample], index: usize, period: f64, value: impl Fn(&Sample) -> f64) -> f64 {
    let time = samples[index].time;
    let from = samples.partition_point(|s| s.time < time - period);
    let to = samples.partition_point(|s| s.time <= time + period);
    let (from, to) = (from.saturating_sub(1), (to + 1).min(samples.len()));
    let near = samples[from..to].iter().map(value);
    let (low, high) = near.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    high - low
}

/// The bag's samples are the CSV's: wrench, gripper state and labels exactly, times to the
/// nanosecond, pose and width within interpolation tolerance.
fn assert_same_samples(csv: &Demonstration, bag: &Demonstration) {
    assert_eq!(bag.len(), csv.len());
    assert_eq!(bag.labels(), csv.labels());
    let (a, b) = (csv.samples(), bag.samples());
    let origin = a[0].time;
    let pose_period = 1.0 / POSE_HZ;
    let joints_period = 1.0 / JOINTS_HZ;
    for (index, (want, got)) in a.iter().zip(b).enumerate() {
        let at = format!("sample {index} at {:.3} s", want.time);
        assert!((got.time - (want.time - origin)).abs() < 1e-9, "{at}: time");
        assert_eq!(got.force, want.force, "{at}: force");
        assert_eq!(got.torque, want.torque, "{at}: torque");
        assert_eq!(got.gripper_state, want.gripper_state, "{at}: gripper state");
        for axis in 0..3 {
            let tolerance = spread(a, index, pose_period, |s| s.position[axis]) + 1e-9;
            let error = (got.position[axis] - want.position[axis]).abs();
            assert!(error <= tolerance, "{at}: position {axis} off by {error}");
        }
        let angle = got.rotation().angle_to(&want.rotation());
        let turn = |s: &Sample| s.rotation().angle_to(&want.rotation());
        assert!(
            angle <= spread(a, index, pose_period, turn) + 1e-6,
            "{at}: orientation off by {angle} rad"
        );
        let error = (got.gripper_width - want.gripper_width).abs();
        let tolerance = spread(a, index, joints_period, |s| s.gripper_width) + 1e-9;
        assert!(error <= tolerance, "{at}: width off by {error}");
    }
}

/// The skills and their start times of what `segment --json` printed.
fn segments(file: &Path, model: &Path) -> Vec<(String, f64)> {
    let printed = run_ok(&["segment", path(file), "--model", path(model), "--json"]);
    let task: serde_json::Value = serde_json::from_str(&printed).unwrap();
    task["segments"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            let label = s["label"].as_str().unwrap().to_owned();
            (label, s["start"].as_f64().unwrap())
        })
        .collect()
}

fn bags_segment_as_their_csv(rate: u32) {
    if !rosbags_available() {
        return;
    }
    let (csv, model) = demonstration(rate);
    let demo = skillseg_io::read_demonstration(&csv).unwrap();
    let period = 1.0 / f64::from(rate);
    let expected = segments(&csv, model);
    assert!(expected.len() > 5, "{expected:?}");
    for storage in ["mcap", "sqlite3"] {
        let bag = csv.with_file_name(format!("bag-{storage}"));
        write_with_rosbags(&csv, &bag, storage);
        let read = read_bag(&bag, &TopicMap::default()).unwrap();
        assert!(
            read.report.warnings.is_empty(),
            "{:?}",
            read.report.warnings
        );
        assert_same_samples(&demo, &read.demonstration);
        let got = segments(&bag, model);
        let labels = |s: &[(String, f64)]| s.iter().map(|(l, _)| l.clone()).collect::<Vec<_>>();
        assert_eq!(labels(&got), labels(&expected), "{storage} at {rate} Hz");
        for ((label, start), (_, want)) in got.iter().zip(&expected) {
            assert!(
                (start - want).abs() <= period + 1e-9,
                "{storage} at {rate} Hz: {label} starts at {start} s, the CSV's at {want} s"
            );
        }
    }
}

#[test]
fn rosbags_bags_at_50_hz_segment_as_their_csv() {
    bags_segment_as_their_csv(50);
}

#[test]
fn rosbags_bags_at_1_khz_segment_as_their_csv() {
    bags_segment_as_their_csv(1000);
}

#[test]
fn a_truncated_rosbags_mcap_is_read_up_to_its_last_complete_message() {
    if !rosbags_available() {
        return;
    }
    let (csv, _) = demonstration(50);
    let bag = csv.with_file_name("whole");
    write_with_rosbags(&csv, &bag, "mcap");
    let whole_file = bag.join("whole.mcap");
    let whole = read_bag(&whole_file, &TopicMap::default()).unwrap();
    let bytes = std::fs::read(&whole_file).unwrap();
    let cut = csv.with_file_name("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 3 / 5]).unwrap();
    let read = read_bag(&cut, &TopicMap::default()).unwrap();
    let warning = read.report.warnings.join("\n");
    assert!(warning.contains("the recording is cut off"), "{warning}");
    let (full, part) = (whole.demonstration.samples(), read.demonstration.samples());
    assert!(part.len() > full.len() / 2 && part.len() < full.len() * 3 / 4);
    // Up to the last joint-state message before the cut the samples are the whole bag's;
    // after it the cut bag holds the last values.
    let last = part[part.len() - 1].time;
    let before_end = part.iter().take_while(|s| s.time < last - 1.0 / JOINTS_HZ);
    for (index, sample) in before_end.enumerate() {
        assert_eq!(*sample, full[index], "sample {index}");
    }
}
