//! `skillseg adapt` and `inspect-model` through the binary: a teacher's relabelled
//! demonstration is learned, the guard warns when held-out recognition suffers, lineage
//! survives a second adaptation, and bad input is refused naming the file.

mod common;

use common::{path, run_ok, scratch, simulate_and_train, skillseg, text};
use std::path::{Path, PathBuf};

/// `user2-stamping.csv` with every `press` labelled `slide`: a teacher whose robot's presses
/// the model should call slides from now on.
fn relabelled_stamping(data: &Path, out: &Path) -> PathBuf {
    let original = std::fs::read_to_string(data.join("user2-stamping.csv")).unwrap();
    let relabelled = original.replace(",press\n", ",slide\n");
    assert_ne!(original, relabelled, "the stamping task has presses");
    let file = out.join("taught.csv");
    std::fs::write(&file, relabelled).unwrap();
    file
}

fn model_json(file: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap()
}

fn sha256(file: &Path) -> String {
    use sha2::Digest as _;
    sha2::Sha256::digest(std::fs::read(file).unwrap())
        .iter()
        .map(|byte| format!("{byte:02x}"))
        .collect()
}

/// C of the combined recogniser as `evaluate` prints it for one file.
fn combined_c(model: &Path, file: &Path) -> f64 {
    let printed = run_ok(&[
        "evaluate",
        "--data",
        path(file),
        "--model",
        path(model),
        "--mode",
        "combined",
    ]);
    // The summary line `combined  C  F1` above the table.
    let row = printed
        .lines()
        .find(|line| line.starts_with("combined"))
        .unwrap_or_else(|| panic!("no combined row in {printed}"));
    row.split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or_else(|| panic!("no C in {row}"))
}

#[test]
fn adapt_learns_a_relabelling_warns_on_harm_and_keeps_its_lineage() {
    let out = scratch("adapt-end-to-end");
    let (data, base, _) =
        simulate_and_train(&out, &["--users", "2", "--kinds", "batches,stamping"], "1");
    let taught = relabelled_stamping(&data, &out);
    let original = data.join("user2-stamping.csv");
    let adapted = out.join("adapted.json");
    let result = skillseg(&[
        "adapt",
        "--model",
        path(&base),
        "--data",
        path(&taught),
        "-o",
        path(&adapted),
        "--held-out",
        path(&original),
    ]);
    assert!(result.status.success(), "{}", text(&result.stderr));
    let printed = text(&result.stdout);
    assert!(printed.contains("taught.csv"), "{printed}");
    assert!(printed.contains("held-out C"), "{printed}");
    // The teacher's labels now win on their own demonstration ...
    let before = combined_c(&base, &taught);
    let after = combined_c(&adapted, &taught);
    assert!(
        after > before + 0.05,
        "C on the taught file {before} → {after}"
    );
    // ... which contradicts the original labels: the guard says so.
    assert!(
        text(&result.stderr).contains("warning: the adaptation lowers C"),
        "{}",
        text(&result.stderr)
    );

    // Lineage: base, file, samples, hash, weight, time, and the held-out check.
    let file = model_json(&adapted);
    let adaptation = &file["lineage"]["adaptations"][0];
    assert_eq!(adaptation["base"]["name"], "model.json");
    assert_eq!(adaptation["base"]["sha256"], sha256(&base));
    assert_eq!(adaptation["demonstrations"][0]["file"], "taught.csv");
    assert_eq!(adaptation["demonstrations"][0]["sha256"], sha256(&taught));
    let samples = skillseg_io::read_demonstration(&taught).unwrap().len();
    assert_eq!(adaptation["demonstrations"][0]["samples"], samples);
    assert_eq!(adaptation["weights"]["windows"], 0);
    assert_eq!(adaptation["weights"]["segments"], 30);
    assert!(adaptation["created"].as_str().unwrap().ends_with('Z'));
    assert!(
        adaptation["held_out"]["after"].as_f64().unwrap()
            < adaptation["held_out"]["before"].as_f64().unwrap()
    );

    // A second adaptation extends the lineage and names the first as its base.
    let again = out.join("again.json");
    run_ok(&[
        "adapt",
        "--model",
        path(&adapted),
        "--data",
        path(&original),
        "-o",
        path(&again),
        "--weight",
        "2",
    ]);
    let file = model_json(&again);
    let adaptations = file["lineage"]["adaptations"].as_array().unwrap();
    assert_eq!(adaptations.len(), 2);
    assert_eq!(
        adaptations[0],
        model_json(&adapted)["lineage"]["adaptations"][0]
    );
    assert_eq!(adaptations[1]["base"]["name"], "adapted.json");
    assert_eq!(adaptations[1]["base"]["sha256"], sha256(&adapted));
    assert_eq!(adaptations[1]["weights"]["windows"], 2);
    assert_eq!(adaptations[1]["weights"]["segments"], 2);

    let shown = run_ok(&["inspect-model", path(&again)]);
    for expected in [
        "training set",
        "peg_in_hole",
        "adaptation 1",
        "adaptation 2",
        "+ taught.csv",
        "+ user2-stamping.csv",
        &sha256(&taught),
        &format!("{samples} samples"),
    ] {
        assert!(
            shown.contains(expected),
            "{expected:?} missing from\n{shown}"
        );
    }
    // Weighted counts are shown where they differ from the distinct examples.
    assert!(shown.contains(" ("), "{shown}");
}

#[test]
fn adapt_refuses_bad_demonstrations_and_models_naming_the_file() {
    let out = scratch("adapt-refusals");
    let (data, base, _) =
        simulate_and_train(&out, &["--users", "1", "--kinds", "batches,stamping"], "1");
    let stamping = data.join("user1-stamping.csv");
    let adapted = out.join("adapted.json");
    let refused = |model: &Path, file: &Path, extra: &[&str], why: &str| {
        let mut args = vec![
            "adapt",
            "--model",
            path(model),
            "--data",
            path(file),
            "-o",
            path(&adapted),
        ];
        args.extend_from_slice(extra);
        let result = skillseg(&args);
        assert_eq!(result.status.code(), Some(2), "{args:?} should be refused");
        let message = text(&result.stderr);
        assert!(message.contains(why), "{why:?} missing from {message}");
        assert!(!adapted.exists(), "nothing is written when refused");
        message
    };

    // No labels.
    let demo = skillseg_io::read_demonstration(&stamping).unwrap();
    let (meta, samples, _) = demo.into_parts();
    let unlabelled = out.join("unlabelled.csv");
    let bare = skillseg_core::Demonstration::new(meta, samples, None).unwrap();
    skillseg_io::write_demonstration(&unlabelled, &bare).unwrap();
    let message = refused(&base, &unlabelled, &[], "no `label` column");
    assert!(message.contains("unlabelled.csv"), "{message}");

    // A label outside the skill set: the symbolic recogniser's abstract `contact` (the reader
    // refuses it with the line).
    let contact = out.join("contact.csv");
    let text_with_contact = std::fs::read_to_string(&stamping)
        .unwrap()
        .replace(",press\n", ",contact\n");
    std::fs::write(&contact, text_with_contact).unwrap();
    let message = refused(&base, &contact, &[], "unknown label `contact`");
    assert!(
        message.contains("contact.csv") && message.contains("`contact`"),
        "{message}"
    );

    // A model file from before model files kept their training set.
    let mut old = model_json(&base);
    old.as_object_mut().unwrap().remove("training");
    let old_model = out.join("old-model.json");
    std::fs::write(&old_model, serde_json::to_string(&old).unwrap()).unwrap();
    let message = refused(&old_model, &stamping, &[], "no training set");
    assert!(
        message.contains("old-model.json") && message.contains("retrain"),
        "{message}"
    );
    // ... still recognises.
    run_ok(&["segment", path(&stamping), "--model", path(&old_model)]);

    refused(&base, &stamping, &["--weight", "0"], "both 0");
}
