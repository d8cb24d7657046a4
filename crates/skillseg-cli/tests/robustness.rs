//! Bad input and long input through the binary: repairs with warnings, dropouts reported by
//! `segment`, and `segment` and `inspect` streaming a recording far larger than their memory.

mod common;

use common::{path, scratch, skillseg, text};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn corpus(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../skillseg-io/tests/corpus")
        .join(name)
}

/// A small model trained once for this test binary (on one simulated teacher).
fn model() -> &'static Path {
    static MODEL: OnceLock<PathBuf> = OnceLock::new();
    MODEL.get_or_init(|| {
        let out = scratch("robustness-model");
        let data = out.join("data");
        let model = out.join("model.json");
        for args in [
            vec!["simulate", "--out", path(&data), "--users", "1"],
            vec!["train", "--data", path(&data), "-o", path(&model)],
        ] {
            let result = skillseg(&args);
            assert!(result.status.success(), "{}", text(&result.stderr));
        }
        model
    })
}

const HEADER: &str = "time,pos_x,pos_y,pos_z,quat_w,quat_x,quat_y,quat_z,force_x,force_y,force_z,\
                      torque_x,torque_y,torque_z,gripper_width,gripper_state";

/// Line `i` of a 1 kHz recording of free motion with a 2 s press every 30 s, and a dropout of
/// 1.5 s every 600 s.
fn synthetic_line(i: u64) -> String {
    let time = i as f64 * 1e-3 + 1.5 * (i / 600_000) as f64;
    let phase = time % 30.0;
    let force = if (20.0..22.0).contains(&phase) {
        -15.0
    } else {
        0.0
    };
    let x = 0.4 + 0.1 * (time * 0.3).sin();
    format!("{time:.4},{x:.5},0.1,0.3,1,0,0,0,0.02,-0.01,{force},0.001,0,0,0.085,-1\n")
}

#[test]
fn segment_repairs_only_when_asked_and_warns() {
    let file = corpus("truncated_last_line.csv");
    let strict = skillseg(&["segment", path(&file), "--model", path(model())]);
    assert_eq!(strict.status.code(), Some(2), "{}", text(&strict.stderr));
    assert!(text(&strict.stderr).contains("truncated_last_line.csv:7: column force_y"));
    for command in ["segment", "inspect"] {
        let mut args = vec![command, path(&file), "--repair"];
        if command == "segment" {
            args.extend(["--model", path(model())]);
        }
        let repaired = skillseg(&args);
        let stderr = text(&repaired.stderr);
        assert!(repaired.status.success(), "{command}: {stderr}");
        assert!(
            stderr.contains("warning: ") && stderr.contains(":7: dropped the cut-off last line"),
            "{command}: {stderr}"
        );
    }
}

#[test]
fn segment_reports_dropouts_and_still_tiles_the_recording() {
    let directory = scratch("segment-dropout");
    let file = directory.join("dropout.csv");
    let mut content = format!("{HEADER}\n");
    for i in 0..3000 {
        // A 2 s dropout after 1 s of data at 500 Hz.
        let time = i as f64 * 0.002 + if i >= 500 { 2.0 } else { 0.0 };
        content += &format!("{time:.3},0.4,0.1,0.3,1,0,0,0,0,0,0,0,0,0,0.085,-1\n");
    }
    std::fs::write(&file, content).unwrap();
    let result = skillseg(&["segment", path(&file), "--model", path(model()), "--json"]);
    let stderr = text(&result.stderr);
    assert!(result.status.success(), "{stderr}");
    assert!(
        stderr.contains("dropout.csv:502: no samples for 2.002 s before this one"),
        "{stderr}"
    );
    let program: serde_json::Value = serde_json::from_slice(&result.stdout).unwrap();
    let segments = program["segments"].as_array().unwrap();
    assert_eq!(segments[0]["start_index"], 0);
    assert_eq!(segments.last().unwrap()["end_index"], 3000);
    for pair in segments.windows(2) {
        assert_eq!(pair[0]["end_index"], pair[1]["start_index"]);
    }
}

/// Peak resident memory of a running process, kB (Linux).
fn peak_memory_kb(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|line| line.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// Feeds `lines` synthetic lines through a named pipe to `skillseg ARGS PIPE` and returns its
/// output and the largest peak memory seen while it read.
#[cfg(target_os = "linux")]
fn run_on_stream(name: &str, args: &[&str], lines: u64) -> (std::process::Output, u64, u64) {
    let directory = scratch(name);
    let pipe = directory.join("stream.csv");
    let made = std::process::Command::new("mkfifo")
        .arg(&pipe)
        .status()
        .unwrap();
    assert!(made.success());
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_skillseg"))
        .args(args)
        .arg(&pipe)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id();
    let mut writer = std::io::BufWriter::new(std::fs::File::create(&pipe).unwrap());
    let mut bytes = 0;
    let mut peak = 0;
    writer.write_all(HEADER.as_bytes()).unwrap();
    writer.write_all(b"\n").unwrap();
    for i in 0..lines {
        let line = synthetic_line(i);
        bytes += line.len() as u64;
        writer.write_all(line.as_bytes()).unwrap();
        if i % 100_000 == 0 {
            peak = peak.max(peak_memory_kb(pid).unwrap_or(0));
        }
    }
    drop(writer);
    peak = peak.max(peak_memory_kb(pid).unwrap_or(0));
    (child.wait_with_output().unwrap(), peak, bytes)
}

#[cfg(target_os = "linux")]
#[test]
fn segment_and_inspect_stream_a_recording_larger_than_their_memory() {
    // 25 minutes at 1 kHz, about 100 MB of text: loaded whole, the samples alone would take
    // about 200 MB.
    let lines = 1_500_000;
    for (name, args) in [
        ("stream-inspect", vec!["inspect"]),
        ("stream-segment", vec!["segment", "--model", path(model())]),
    ] {
        let (output, peak_kb, bytes) = run_on_stream(name, &args, lines);
        let stderr = text(&output.stderr);
        assert!(output.status.success(), "{name}: {stderr}");
        assert!(bytes > 90_000_000, "{bytes} bytes");
        assert!(peak_kb > 0, "{name}: the peak memory was read");
        println!("{name}: peak memory {peak_kb} kB while reading {bytes} bytes");
        assert!(
            peak_kb < 80_000,
            "{name}: peak memory {peak_kb} kB for {bytes} bytes of input"
        );
        let stdout = text(&output.stdout);
        if name == "stream-inspect" {
            assert!(
                stdout.contains(&format!("samples       {lines}")),
                "{stdout}"
            );
        } else {
            assert!(stdout.contains("press"), "{stdout}");
            assert!(stderr.contains("sensor dropout"), "{stderr}");
        }
    }
}
