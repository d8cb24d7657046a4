//! The evaluation commands end to end: `report --quick`, `evaluate -o`, `cv`, `compare`.

mod common;

use common::{path, run_ok, scratch, simulate_and_train, skillseg, text};
use std::path::Path;

fn assert_svg(file: &Path) {
    let content =
        std::fs::read_to_string(file).unwrap_or_else(|err| panic!("{}: {err}", file.display()));
    assert!(
        content.starts_with("<svg"),
        "{} is not an SVG",
        file.display()
    );
    assert!(
        content.trim_end().ends_with("</svg>"),
        "{} is cut off",
        file.display()
    );
}

/// The numbers of a Markdown table row's cells, e.g. `C = 0.975 (paper mode 0.965)`.
fn numbers(cell: &str) -> Vec<f64> {
    cell.split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .filter(|s| !s.is_empty() && *s != ".")
        .map(|s| {
            s.parse()
                .unwrap_or_else(|_| panic!("{s} in {cell} is not a number"))
        })
        .collect()
}

#[test]
fn the_quick_report_has_every_section_with_numbers_and_figures() {
    let out = scratch("report-quick");
    let real = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/real/hiro-snap");
    let stdout = run_ok(&[
        "report",
        "--quick",
        "-o",
        path(&out),
        "--real-data",
        path(&real),
    ]);
    assert!(stdout.contains("held-out users: C ≥ 0.95"), "{stdout}");

    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    for section in [
        "## Targets (issues 4 and 11)",
        "## Held-out simulated users",
        "-fold cross-validation on the training users (§3.1)",
        "## Sample rate",
        "| exact, 500 Hz | 4 combined |",
        "sequences equal at both rates: ",
        "## Confusion matrix (Fig. 5)",
        "## Comparison of approaches (Fig. 7)",
        "## Stamping and assembly tasks (Figs. 9 and 11)",
        "## Table 3 analogue",
        "## Table 4 analogue",
        "## Real data: HIRO snap",
        "## Transfer: setups, teachers and robots the model never saw",
        "### Feature ablation (paper §3.3)",
        "| paper | 35 |",
    ] {
        assert!(report.contains(section), "missing {section}:\n{report}");
    }
    let transfer_row = format!(
        "| transfer | {} |",
        skillseg_recognize::FeatureSet::Transfer.columns().len()
    );
    assert!(report.contains(&transfer_row), "missing {transfer_row}");
    // Every target has a measured number in [0, 1] (or seconds), and a verdict.
    let targets: Vec<&str> = report
        .lines()
        .skip_while(|l| !l.starts_with("## Targets"))
        .filter(|l| l.starts_with("| ") && !l.starts_with("| target"))
        .take_while(|l| !l.contains("recogniser"))
        .collect();
    // Issue 4's six, issue 10's three, issue 11's two, and the seeds on real data when it is
    // there (issue 11's are measured on the real recordings).
    let expected = if real.is_dir() { 12 } else { 9 };
    assert_eq!(targets.len(), expected, "{targets:?}");
    for row in &targets {
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        let verdict = cells[3];
        assert!(
            ["yes", "**no**", "not measured"].contains(&verdict),
            "{row}"
        );
        if verdict != "not measured" {
            assert!(!numbers(cells[2]).is_empty(), "{row}");
        }
    }
    // Both models' three recognisers and the time-line, with C and F1 that parse.
    let metric_rows: Vec<&str> = report
        .lines()
        .filter(|l| l.starts_with("| paper | ") || l.starts_with("| exact | "))
        .collect();
    assert!(metric_rows.len() >= 6, "{metric_rows:?}");
    for row in &metric_rows[..6] {
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        for value in [cells[4], cells[6]] {
            let v: f64 = value.parse().unwrap_or_else(|_| panic!("{row}"));
            assert!((0.0..=1.0).contains(&v), "{row}");
        }
    }
    assert!(report.contains("time-line [51]"));
    assert!(
        report.contains("0.922") && report.contains("0.87"),
        "the paper's numbers"
    );
    if real.is_dir() {
        assert!(report.contains("hiro-20121127"), "real files are listed");
        assert!(report.contains("## Adapting to the robot: k-shot on real HIRO"));
        assert!(report.contains("k-shot.svg"));
    } else {
        assert!(report.contains("absent"));
    }
    // Every linked figure exists and is an SVG.
    let links: Vec<&str> = report
        .lines()
        .filter_map(|l| l.strip_prefix("![")?.split("](").nth(1)?.strip_suffix(')'))
        .collect();
    assert!(links.len() >= 5, "{links:?}");
    for link in links {
        assert_svg(&out.join(link));
    }
}

#[test]
fn the_report_says_when_the_real_data_is_absent() {
    let out = scratch("report-no-real");
    let missing = out.join("no-such-directory");
    run_ok(&[
        "report",
        "--quick",
        "-o",
        path(&out),
        "--real-data",
        path(&missing),
    ]);
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("**The real recordings are absent**"),
        "{report}"
    );
    assert!(report.contains("| not measured |"));
}

#[test]
fn evaluate_cv_and_compare_on_simulated_batches() {
    let dir = scratch("evaluation-commands");
    let (data, model, _) = simulate_and_train(&dir, &["--users", "2", "--kinds", "batches"], "1");

    let matrix = dir.join("confusion.svg");
    let stdout = run_ok(&[
        "evaluate",
        "--data",
        path(&data),
        "--users",
        "2",
        "--model",
        path(&model),
        "--mode",
        "symbolic,combined",
        "-o",
        path(&matrix),
        "--per-file",
    ]);
    assert!(
        stdout.contains("1a symbolic") && stdout.contains("4 combined"),
        "{stdout}"
    );
    assert!(
        !stdout.contains("1b window"),
        "only the recognisers asked for: {stdout}"
    );
    assert!(stdout.contains("time-line [51]"));
    assert!(stdout.contains("user2-batch-press.csv"));
    assert_svg(&matrix);

    let stdout = run_ok(&[
        "cv",
        "--data",
        path(&data),
        "--folds",
        "2",
        "--group-by-user",
        "--mode",
        "combined",
    ]);
    assert!(
        stdout.contains("2-fold cross-validation by user"),
        "{stdout}"
    );
    // Each fold tests on exactly one user, trained on the other's 10 files.
    assert!(
        stdout.contains("| 1 | 10 | 10 | ") && stdout.contains("| 2 | 10 | 10 | "),
        "{stdout}"
    );

    // Leaving a manifest field out: one fold per value, named in the table, with recall.
    let stdout = run_ok(&[
        "cv",
        "--data",
        path(&data),
        "--leave-out",
        "user",
        "--mode",
        "combined",
    ]);
    assert!(
        stdout.contains("2-fold cross-validation by user"),
        "{stdout}"
    );
    assert!(stdout.contains("| test user |"), "{stdout}");
    assert!(stdout.contains("| peg_in_hole recall |"), "{stdout}");
    let rows: Vec<&str> = stdout
        .lines()
        .filter(|l| l.starts_with("| 1 | ") || l.starts_with("| 2 | "))
        .collect();
    let held_out: Vec<&str> = rows
        .iter()
        .map(|row| row.split('|').map(str::trim).nth(4).unwrap())
        .collect();
    assert_eq!(held_out.len(), 2, "{stdout}");
    assert!(
        held_out.contains(&"1") && held_out.contains(&"2"),
        "{held_out:?}"
    );
    let output = skillseg(&["cv", "--data", path(&data), "--leave-out", "nonsense"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(
        text(&output.stderr).contains("in no manifest.json that gives its nonsense"),
        "{}",
        text(&output.stderr)
    );

    let figure = dir.join("compare.svg");
    let file = data.join("user2-batch-peg_in_hole.csv");
    let stdout = run_ok(&[
        "compare",
        path(&file),
        "--model",
        path(&model),
        "-o",
        path(&figure),
    ]);
    for row in ["1a symbolic", "1b window", "4 combined", "time-line [51]"] {
        assert!(stdout.contains(row), "{row}: {stdout}");
    }
    assert_svg(&figure);

    // Too many folds for the users is a clear error, not a panic.
    let output = skillseg(&[
        "cv",
        "--data",
        path(&data),
        "--folds",
        "3",
        "--group-by-user",
    ]);
    assert_eq!(output.status.code(), Some(2));
    assert!(text(&output.stderr).contains("2 groups cannot fill 3 folds"));
}
