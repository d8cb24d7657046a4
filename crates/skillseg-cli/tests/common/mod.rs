//! Helpers shared by the CLI integration tests.
#![allow(dead_code)] // each test binary uses its own subset

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs the `skillseg` binary.
pub fn skillseg(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_skillseg"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// Lossy UTF-8 of a command's output.
pub fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// A scratch directory of its own for each test, so tests can run in parallel.
pub fn scratch(name: &str) -> PathBuf {
    let directory = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&directory);
    std::fs::create_dir_all(&directory).unwrap();
    directory
}

/// A scratch path as a command-line argument.
pub fn path(p: &Path) -> &str {
    p.to_str().expect("test paths are UTF-8")
}

/// Runs the binary, expects success and returns its standard output.
pub fn run_ok(args: &[&str]) -> String {
    let output = skillseg(args);
    assert!(
        output.status.success(),
        "{args:?}: {}",
        text(&output.stderr)
    );
    text(&output.stdout)
}

/// The skill labels of the task `segment --json` printed, with any extra arguments.
pub fn sequence(file: &Path, model: &Path, extra: &[&str]) -> Vec<String> {
    let mut args = vec!["segment", path(file), "--model", path(model), "--json"];
    args.extend_from_slice(extra);
    let printed = run_ok(&args);
    let task: serde_json::Value = serde_json::from_str(&printed).unwrap();
    task["segments"]
        .as_array()
        .unwrap()
        .iter()
        .map(|segment| segment["label"].as_str().unwrap().to_owned())
        .collect()
}

/// Simulates teacher 1's stamping task into `directory`; returns its CSV file.
pub fn simulate_one_stamping(directory: &Path) -> PathBuf {
    run_ok(&[
        "simulate",
        "--out",
        path(directory),
        "--users",
        "1",
        "--kinds",
        "stamping",
    ]);
    directory.join("user1-stamping.csv")
}

/// Simulates `users` teachers' `kinds` into `directory/data` and trains a model on the
/// `train_users` among them into `directory/model.json`; returns both paths and what `train`
/// printed.
pub fn simulate_and_train(
    directory: &Path,
    simulate: &[&str],
    train_users: &str,
) -> (PathBuf, PathBuf, String) {
    let data = directory.join("data");
    let model = directory.join("model.json");
    let mut args = vec!["simulate", "--out", path(&data)];
    args.extend_from_slice(simulate);
    run_ok(&args);
    let printed = run_ok(&[
        "train",
        "--data",
        path(&data),
        "--users",
        train_users,
        "-o",
        path(&model),
    ]);
    (data, model, printed)
}
