//! `skillseg execute`: a freshly simulated demonstration's recognised program runs on the
//! simulated robot, writes its labelled recording and, with `--check`, is recognised again.

mod common;

use common::{path, run_ok, scratch, simulate_and_train, skillseg, text};
use skillseg_core::label_runs;
use skillseg_frontend::plain_program;
use skillseg_recognize::TaskProgram;

#[test]
fn a_recognised_program_executes_writes_its_recording_and_checks_its_sequence() {
    let out = scratch("execute");
    // Two teachers to train on: from one alone, a re-executed press may read as a contour.
    let (data, model, _) = simulate_and_train(
        &out,
        &[
            "--users",
            "3",
            "--kinds",
            "batches,stamping",
            "--families",
            "bench",
        ],
        "1,3",
    );
    let demo = data.join("user2-stamping.csv");
    let program = out.join("program.json");
    let printed = run_ok(&["segment", path(&demo), "--model", path(&model), "--json"]);
    std::fs::write(&program, printed).unwrap();
    let recording = out.join("exec.csv");

    let table = run_ok(&[
        "execute",
        path(&program),
        "--scene",
        path(&demo),
        "-o",
        path(&recording),
    ]);
    assert!(table.contains("skills met their goals"), "{table}");

    let report: serde_json::Value = serde_json::from_str(&run_ok(&[
        "execute",
        path(&program),
        "--scene",
        path(&demo),
        "-o",
        path(&recording),
        "--json",
        "--check",
        "--model",
        path(&model),
    ]))
    .expect("--json prints JSON");
    let outcomes = report["outcomes"].as_array().unwrap();
    let segments =
        serde_json::from_str::<serde_json::Value>(&std::fs::read_to_string(&program).unwrap())
            .unwrap()["segments"]
            .as_array()
            .unwrap()
            .len();
    assert_eq!(outcomes.len(), segments);
    assert_eq!(report["success"], true, "{report:#}");
    let presses: Vec<_> = outcomes.iter().filter(|o| o["skill"] == "press").collect();
    assert!(!presses.is_empty());
    for press in presses {
        let (target, peak) = (
            press["target_force"].as_f64().unwrap(),
            press["achieved_force"].as_f64().unwrap(),
        );
        assert!((peak - target).abs() <= 0.15 * target, "{press}");
    }

    let check = &report["check"];
    assert_eq!(check["sequence_equal"], true, "{check:#}");
    assert_eq!(check["program"], check["recognised"]);
    let accuracy = check["accuracy"].as_f64().unwrap();
    assert!(accuracy > 0.8 && accuracy <= 1.0, "C = {accuracy}");

    // The recording is CSV v1, every sample labelled with the skill being executed.
    let executed = skillseg_io::read_demonstration(&recording).unwrap();
    let labels = executed.labels().expect("the recording is labelled");
    assert_eq!(labels.len(), executed.len());
    let sequence: Vec<_> = skillseg_eval::skill_sequence(labels)
        .iter()
        .map(|s| serde_json::Value::from(s.name()))
        .collect();
    assert_eq!(serde_json::Value::from(sequence), check["program"]);
}

#[test]
fn a_demonstration_without_a_manifest_is_a_clear_error() {
    let out = scratch("execute-no-manifest");
    let demo = common::simulate_one_stamping(&out);
    std::fs::remove_file(out.join("manifest.json")).unwrap();
    let program = out.join("program.json");
    skillseg_io::write_json(&program, &truth_program(&demo)).unwrap();
    let error = execute_fails(&program, &demo, &out.join("exec.csv"));
    assert!(error.contains("user1-stamping.csv"), "{error}");
    assert!(error.contains("manifest.json"), "{error}");
    assert!(!out.join("exec.csv").exists());
}

/// Runs `skillseg execute PROGRAM --scene DEMO -o OUTPUT`, which must fail; its error message.
fn execute_fails(
    program: &std::path::Path,
    demo: &std::path::Path,
    output: &std::path::Path,
) -> String {
    let result = skillseg(&[
        "execute",
        path(program),
        "--scene",
        path(demo),
        "-o",
        path(output),
    ]);
    assert!(!result.status.success());
    text(&result.stderr)
}

/// The program a perfect recogniser would find in `demo`: its own labels.
fn truth_program(demo: &std::path::Path) -> TaskProgram {
    let demo = skillseg_io::read_demonstration(demo).unwrap();
    plain_program(&label_runs(demo.labels().unwrap()), &demo)
}

#[test]
fn a_program_of_another_demonstration_names_the_segment_that_does_not_fit() {
    let out = scratch("execute-misfit");
    let demo = common::simulate_one_stamping(&out);
    // The last segment runs on past the demonstration, as in a longer recording's program.
    let mut longer = truth_program(&demo);
    let last = longer.segments.len() - 1;
    longer.segments[last].end_index += 1000;
    let beyond = longer.segments[last].end_index.to_string();
    let program = out.join("program.json");
    skillseg_io::write_json(&program, &longer).unwrap();
    let error = execute_fails(&program, &demo, &out.join("exec.csv"));
    assert!(error.contains("program.json"), "{error}");
    assert!(error.contains(&format!("segment {}", last + 1)), "{error}");
    assert!(error.contains(&beyond), "{error}");
    assert!(!out.join("exec.csv").exists());
}

#[test]
fn a_program_without_segments_is_a_clear_error() {
    let out = scratch("execute-empty");
    let demo = common::simulate_one_stamping(&out);
    let program = out.join("program.json");
    std::fs::write(&program, r#"{"schema_version": 2, "segments": []}"#).unwrap();
    let error = execute_fails(&program, &demo, &out.join("exec.csv"));
    assert!(
        error.contains("program.json") && error.contains("no segments"),
        "{error}"
    );
}
