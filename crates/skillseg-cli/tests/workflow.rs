//! The main workflow through the binary: simulate, train, segment, evaluate, demo; and the
//! errors a user sees when a file or model is bad.

mod common;

use common::{path, scratch, simulate_and_train, skillseg, text};

#[test]
fn simulate_writes_loadable_labelled_files_and_a_manifest() {
    let out = scratch("simulate");
    let data = out.join("data");
    let result = skillseg(&[
        "simulate",
        "--out",
        path(&data),
        "--users",
        "2",
        "--kinds",
        "stamping,assembly",
        "--seed",
        "3",
    ]);
    assert!(result.status.success(), "{}", text(&result.stderr));
    assert!(text(&result.stdout).contains("wrote 4 demonstrations"));
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(data.join("manifest.json")).unwrap())
            .unwrap();
    let files = manifest["files"].as_array().unwrap();
    assert_eq!(files.len(), 4);
    for entry in files {
        let file = data.join(entry["file"].as_str().unwrap());
        let demo = skillseg_io::read_demonstration(&file).unwrap();
        let sequence: Vec<String> = skillseg_eval::skill_sequence(demo.labels().unwrap())
            .iter()
            .map(|s| s.name().to_owned())
            .collect();
        let listed: Vec<String> = entry["sequence"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s.as_str().unwrap().to_owned())
            .collect();
        assert_eq!(sequence, listed, "{}", file.display());
    }
}

#[test]
fn simulate_at_1_khz() {
    let out = scratch("simulate-1khz");
    let result = skillseg(&[
        "simulate",
        "--out",
        path(&out),
        "--users",
        "1",
        "--kinds",
        "stamping",
        "--rate",
        "1000",
    ]);
    assert!(result.status.success(), "{}", text(&result.stderr));
    let demo = skillseg_io::read_demonstration(out.join("user1-stamping.csv")).unwrap();
    let period = demo.median_period().unwrap();
    assert!((period - 0.001).abs() < 1e-4, "median period {period}");
}

#[test]
fn train_then_segment_and_evaluate_a_held_out_teacher() {
    let out = scratch("train-segment");
    let (data, model, trained) = simulate_and_train(
        &out,
        &["--users", "3", "--kinds", "batches,stamping", "--seed", "5"],
        "1,2",
    );
    assert!(trained.contains("support vectors"));

    let held_out = data.join("user3-stamping.csv");
    let result = skillseg(&[
        "segment",
        path(&held_out),
        "--model",
        path(&model),
        "--json",
    ]);
    assert!(result.status.success(), "{}", text(&result.stderr));
    let task: serde_json::Value = serde_json::from_slice(&result.stdout).unwrap();
    let segments = task["segments"].as_array().unwrap();
    let labels: Vec<&str> = segments
        .iter()
        .map(|s| s["label"].as_str().unwrap())
        .collect();
    assert!(
        labels.contains(&"pick") && labels.contains(&"press"),
        "{labels:?}"
    );
    let mut cursor = 0;
    for segment in segments {
        assert_eq!(segment["start_index"].as_u64().unwrap(), cursor);
        cursor = segment["end_index"].as_u64().unwrap();
    }
    let samples = skillseg_io::read_demonstration(&held_out).unwrap().len() as u64;
    assert_eq!(cursor, samples, "segments tile the demonstration");

    let result = skillseg(&[
        "segment",
        path(&held_out),
        "--model",
        path(&model),
        "--mode",
        "symbolic",
    ]);
    assert!(result.status.success());
    assert!(text(&result.stdout).contains("contact"));

    let result = skillseg(&[
        "evaluate",
        "--data",
        path(&data),
        "--users",
        "3",
        "--model",
        path(&model),
    ]);
    assert!(result.status.success(), "{}", text(&result.stderr));
    let report = text(&result.stdout);
    let combined = report
        .lines()
        .find(|line| line.starts_with("combined"))
        .expect("a combined row");
    let accuracy: f64 = combined.split_whitespace().nth(1).unwrap().parse().unwrap();
    assert!(accuracy > 0.85, "{report}");
}

#[test]
fn train_takes_settings_from_a_file_and_names_a_bad_one() {
    let out = scratch("train-params");
    let data = out.join("data");
    common::simulate_one_stamping(&data);
    let train = |settings: &str| {
        let file = out.join("params.json");
        std::fs::write(&file, settings).unwrap();
        let model = out.join("model.json");
        let _ = std::fs::remove_file(&model);
        let result = skillseg(&[
            "train",
            "--data",
            path(&data),
            "--params",
            path(&file),
            "-o",
            path(&model),
        ]);
        (result, model)
    };
    let (result, model) = train(
        r#"{"symbolic": {"force_threshold_n": 7.5, "payload_direction_base": [0, 0, -1]},
            "mode": {"kind": "exact", "segment_penalty": 0.8}}"#,
    );
    assert!(result.status.success(), "{}", text(&result.stderr));
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    let params = &written["model"]["params"];
    assert_eq!(params["symbolic"]["force_threshold_n"], 7.5);
    assert_eq!(
        params["symbolic"]["payload_direction_base"],
        serde_json::json!([0.0, 0.0, -1.0])
    );
    // What the file does not name keeps its default.
    assert_eq!(params["symbolic"]["torque_threshold_nm"], 2.0);
    assert_eq!(params["mode"]["segment_penalty"], 0.8);
    assert_eq!(params["mode"]["symbolic_disagreement"], 2.0);

    for (settings, expected) in [
        (
            r#"{"symbolic": {"force_treshold_n": 7.5}}"#,
            "unknown setting `symbolic.force_treshold_n`",
        ),
        (r#"{"symbolic": {"hysteresis": 1.5}}"#, "hysteresis"),
        (r#"{"symbolic": 3}"#, "`symbolic` is a group of settings"),
    ] {
        let (result, model) = train(settings);
        assert_eq!(result.status.code(), Some(2), "{settings}");
        let message = text(&result.stderr);
        assert!(
            message.contains("params.json") && message.contains(expected),
            "{settings}: {message}"
        );
        assert!(!model.exists(), "no model is written: {settings}");
    }
}

#[test]
fn a_corrupt_or_foreign_model_file_is_a_clear_error() {
    let out = scratch("bad-model");
    let file = common::simulate_one_stamping(&out.join("demo"));
    let cases = [
        (
            "truncated.json",
            "{\"format\": \"skillseg-model\", \"version\": 1, \"trained_on\"",
            "line 1",
        ),
        (
            "foreign.json",
            "{\"format\": \"onnx\", \"version\": 1}",
            "not a skillseg model",
        ),
        (
            "future.json",
            "{\"format\": \"skillseg-model\", \"version\": 99}",
            "version 99",
        ),
        (
            "hollow.json",
            "{\"format\": \"skillseg-model\", \"version\": 1, \"trained_on\": \"x\", \"model\": {}}",
            "corrupt model file",
        ),
    ];
    for (name, content, expected) in cases {
        let model = out.join(name);
        std::fs::write(&model, content).unwrap();
        let result = skillseg(&["segment", path(&file), "--model", path(&model)]);
        assert_eq!(result.status.code(), Some(2), "{name}");
        let message = text(&result.stderr);
        assert!(
            message.contains(name) && message.contains(expected),
            "{name}: {message}"
        );
    }
}

#[test]
fn demo_recognises_the_tasks_of_an_unseen_teacher() {
    let cache = scratch("demo-cache");
    let run = || {
        std::process::Command::new(env!("CARGO_BIN_EXE_skillseg"))
            .args(["demo", "--quiet"])
            .env("SKILLSEG_CACHE", &cache)
            .output()
            .unwrap()
    };
    let first = run();
    assert!(first.status.success(), "{}", text(&first.stderr));
    assert!(text(&first.stderr).contains("training the default model"));
    let stdout = text(&first.stdout);
    for task in ["user4-stamping", "user4-assembly"] {
        assert!(
            stdout.contains(&format!("{task}: sequence recognised exactly")),
            "{stdout}"
        );
    }
    assert!(
        !stdout.contains("differ!"),
        "online and offline agree: {stdout}"
    );
    // The second run reuses the cached model and gives the same result.
    let second = run();
    assert!(text(&second.stderr).contains("using the cached default model"));
    let strip_timing = |s: &str| {
        s.lines()
            .filter(|l| !l.starts_with("done in"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(strip_timing(&text(&second.stdout)), strip_timing(&stdout));
}
