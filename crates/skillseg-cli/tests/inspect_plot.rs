//! `skillseg inspect` and `skillseg plot` on a real recording and on broken files.

mod common;

use common::{path, scratch, skillseg, text};
use std::path::{Path, PathBuf};

fn hiro_file() -> Option<PathBuf> {
    let file = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/real/hiro-snap/hiro-20121127-HIROSA-S-02.csv");
    if file.is_file() {
        Some(file)
    } else {
        println!("note: {} does not exist; skipping", file.display());
        None
    }
}

const HEADER: &str = "time,pos_x,pos_y,pos_z,quat_w,quat_x,quat_y,quat_z,force_x,force_y,force_z,\
                      torque_x,torque_y,torque_z,gripper_width,gripper_state,label";

fn bad_file(directory: &Path) -> PathBuf {
    let path = directory.join("bad.csv");
    std::fs::write(
        &path,
        format!(
            "{HEADER}\n0,0,0,0.5,1,0,0,0,0,0,0.1,0,0,0,0.085,-1,move\n\
             0.02,0,0,0.5,1,0,0,0,0,0,nan,0,0,0,0.085,-1,move\n"
        ),
    )
    .unwrap();
    path
}

#[test]
fn inspect_summarises_a_real_recording() {
    let Some(file) = hiro_file() else { return };
    let output = skillseg(&["inspect", file.to_str().unwrap()]);
    let stdout = text(&output.stdout);
    assert!(output.status.success(), "{}", text(&output.stderr));
    for needle in [
        "samples       6659",
        "200.00 Hz",
        "median period 5.000 ms",
        "peg_in_hole",
        "|f|",
    ] {
        assert!(stdout.contains(needle), "{needle:?} not in\n{stdout}");
    }
    let json = skillseg(&["inspect", "--json", file.to_str().unwrap()]);
    let summary: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    assert_eq!(summary["samples"], 6659);
    assert_eq!(summary["label_runs"][1]["label"], "peg_in_hole");
}

#[test]
fn inspect_rejects_a_bad_file_with_exit_code_2_and_the_position() {
    let directory = scratch("inspect_bad");
    let output = skillseg(&["inspect", bad_file(&directory).to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(2));
    let stderr = text(&output.stderr);
    assert!(
        stderr.contains("bad.csv:3: column force_z: `nan` is not a finite number"),
        "{stderr}"
    );
    assert!(output.stdout.is_empty());
    let missing = skillseg(&["inspect", directory.join("absent.csv").to_str().unwrap()]);
    assert_eq!(missing.status.code(), Some(2));
    assert!(text(&missing.stderr).contains("absent.csv: cannot read"));
}

#[test]
fn plot_writes_an_svg_with_truth_and_extra_rows() {
    let Some(file) = hiro_file() else { return };
    let directory = scratch("plot_hiro");
    let segments = directory.join("recognised.json");
    std::fs::write(
        &segments,
        r#"[{"label":"move","start":0.0,"end":7.5},{"label":"press","start":7.5,"end":40.0}]"#,
    )
    .unwrap();
    let figure = directory.join("fig.svg");
    let output = skillseg(&[
        "plot",
        file.to_str().unwrap(),
        "-o",
        figure.to_str().unwrap(),
        "--segments",
        segments.to_str().unwrap(),
    ]);
    assert!(output.status.success(), "{}", text(&output.stderr));
    let svg = std::fs::read_to_string(&figure).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    for name in ["truth", "recognised", "move", "peg_in_hole", "press"] {
        assert!(
            svg.contains(&format!("\n{name}\n</text>")),
            "no text {name}"
        );
    }
}

#[test]
fn plot_draws_what_segment_json_printed_and_names_a_bad_segments_file() {
    let directory = scratch("plot_task");
    let file = common::simulate_one_stamping(&directory.join("data"));
    let program = directory.join("combined.json");
    // The default model, trained into a cache of this test's own.
    let printed = std::process::Command::new(env!("CARGO_BIN_EXE_skillseg"))
        .args(["segment", path(&file), "--json"])
        .env("SKILLSEG_CACHE", directory.join("cache"))
        .output()
        .unwrap();
    assert!(printed.status.success(), "{}", text(&printed.stderr));
    std::fs::write(&program, &printed.stdout).unwrap();
    let figure = directory.join("fig.svg");
    let plot = |segments: &std::path::Path| {
        skillseg(&[
            "plot",
            path(&file),
            "-o",
            path(&figure),
            "--segments",
            path(segments),
        ])
    };
    let output = plot(&program);
    assert!(output.status.success(), "{}", text(&output.stderr));
    let svg = std::fs::read_to_string(&figure).unwrap();
    assert!(
        svg.contains("\ncombined\n</text>"),
        "no row named after the file"
    );
    assert!(svg.contains("\npress\n</text>"), "no press band");

    let wrong = directory.join("wrong.json");
    std::fs::write(&wrong, r#"{"segments": 3}"#).unwrap();
    let output = plot(&wrong);
    assert_eq!(output.status.code(), Some(2));
    let message = text(&output.stderr);
    assert!(
        message.contains("wrong.json") && message.contains("skillseg segment --json"),
        "{message}"
    );
}

#[test]
fn plot_of_a_bad_file_fails_and_writes_nothing() {
    let directory = scratch("plot_bad");
    let figure = directory.join("fig.svg");
    let output = skillseg(&[
        "plot",
        bad_file(&directory).to_str().unwrap(),
        "-o",
        figure.to_str().unwrap(),
    ]);
    assert_eq!(output.status.code(), Some(2));
    assert!(text(&output.stderr).contains("bad.csv:3"));
    assert!(!figure.exists());
    let entries = std::fs::read_dir(&directory).unwrap().count();
    assert_eq!(entries, 1, "only the input, no temporary file");
}

#[test]
fn inspect_exits_2_on_every_bad_corpus_file_and_0_on_the_good_ones() {
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("../skillseg-io/tests/corpus");
    let mut checked = 0;
    for entry in std::fs::read_dir(&corpus).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if name.starts_with('.') {
            continue;
        }
        let output = skillseg(&["inspect", path.to_str().unwrap()]);
        let stderr = text(&output.stderr);
        // Layouts the strict CSV v1 reader refuses, which the CLI reads by column name.
        let read_by_name = ["extra_column.csv", "reordered_columns.csv"];
        if name.starts_with("ok_") || read_by_name.contains(&name.as_str()) {
            assert!(output.status.success(), "{name}: {stderr}");
            if name == "extra_column.csv" {
                assert!(stderr.contains("ignored 1 column(s)"), "{name}: {stderr}");
            }
        } else {
            assert_eq!(output.status.code(), Some(2), "{name}: {stderr}");
            let expected = format!("error: {}", path.display());
            assert!(stderr.starts_with(&expected), "{name}: {stderr}");
            assert!(!stderr.contains("panicked"), "{name}: {stderr}");
        }
        checked += 1;
    }
    assert!(checked >= 20, "{checked} corpus files");
}

/// A reader that closes the pipe early (`skillseg inspect F | head -0`) ends the process as
/// `SIGPIPE` ends other tools, not with a panic's message and exit code 101.
#[cfg(unix)]
#[test]
fn a_closed_standard_output_ends_inspect_without_a_panic() {
    use std::os::unix::process::ExitStatusExt;
    let directory = scratch("closed_stdout");
    let file = directory.join("good.csv");
    std::fs::write(
        &file,
        format!(
            "{HEADER}\n0,0,0,0.5,1,0,0,0,0,0,0.1,0,0,0,0.085,-1,move\n\
             0.02,0,0,0.5,1,0,0,0,0,0,0.1,0,0,0,0.085,-1,move\n"
        ),
    )
    .unwrap();
    let (reader, writer) = std::io::pipe().unwrap();
    // Closed before the process starts: its first write to standard output fails.
    drop(reader);
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_skillseg"))
        .args(["inspect", path(&file)])
        .stdout(writer)
        .output()
        .unwrap();
    let stderr = text(&output.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(
        output.status.signal(),
        Some(libc::SIGPIPE),
        "{:?}",
        output.status
    );
}
