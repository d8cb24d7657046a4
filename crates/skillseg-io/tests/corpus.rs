//! The bad-input corpus (`tests/corpus/`): every file with its expected outcome, so that each
//! kind of messy real recording has a checked behaviour, read strictly and with every repair
//! allowed. New files need an entry here.

use skillseg_core::Demonstration;
use skillseg_io::{DemoReader, ReadError, Repairs, list_demonstrations};
use std::path::Path;

/// What reading a corpus file must give.
enum Expected {
    /// Loads, with this many samples, labelled or not.
    Loads { samples: usize, labelled: bool },
    /// Rejected at this line and column, with a message containing the text.
    Rejected {
        line: Option<u64>,
        column: Option<&'static str>,
        says: &'static str,
    },
    /// Rejected because the bytes cannot be read (corrupt gzip), at whatever line that shows.
    Unreadable { says: &'static str },
}

use Expected::*;

const fn rejected(line: u64, column: &'static str, says: &'static str) -> Expected {
    Rejected {
        line: Some(line),
        column: Some(column),
        says,
    }
}

const fn rejected_line(line: u64, says: &'static str) -> Expected {
    Rejected {
        line: Some(line),
        column: None,
        says,
    }
}

const CORPUS: &[(&str, Expected)] = &[
    (
        "ok_bom_crlf.csv",
        Loads {
            samples: 5,
            labelled: true,
        },
    ),
    (
        "ok_unlabelled.csv",
        Loads {
            samples: 5,
            labelled: false,
        },
    ),
    (
        "ok_empty_label_cells.csv",
        Loads {
            samples: 5,
            labelled: false,
        },
    ),
    (
        "ok_gap_of_seconds.csv",
        Loads {
            samples: 10,
            labelled: true,
        },
    ),
    (
        "ok_rate_change.csv",
        Loads {
            samples: 10,
            labelled: true,
        },
    ),
    (
        "ok_sign_flip_and_rounded_quaternion.csv",
        Loads {
            samples: 4,
            labelled: true,
        },
    ),
    (
        "ok_no_final_newline.csv",
        Loads {
            samples: 5,
            labelled: true,
        },
    ),
    (
        "ok_trailing_blank_lines.csv",
        Loads {
            samples: 5,
            labelled: true,
        },
    ),
    (
        "ok_gzipped.csv.gz",
        Loads {
            samples: 5,
            labelled: true,
        },
    ),
    (
        "nan.csv",
        rejected(4, "force_z", "`NaN` is not a finite number"),
    ),
    (
        "infinity.csv",
        rejected(5, "force_z", "`inf` is not a finite number"),
    ),
    (
        "not_a_number.csv",
        rejected(4, "force_z", "`abc` is not a number"),
    ),
    (
        "extra_field.csv",
        rejected_line(3, "found 18 (too many; a decimal comma?)"),
    ),
    (
        "missing_column.csv",
        rejected_line(1, "missing column(s) `torque_y`"),
    ),
    (
        "extra_column.csv",
        rejected_line(1, "unknown header column `temperature` (field 18)"),
    ),
    (
        "reordered_columns.csv",
        rejected(1, "force_x", "found `force_y` where `force_x` belongs"),
    ),
    (
        "wrong_header.csv",
        rejected_line(1, "unknown header column `t` (field 1)"),
    ),
    (
        "no_header.csv",
        rejected_line(1, "the first line must be the header"),
    ),
    (
        "duplicate_time.csv",
        rejected(
            5,
            "time",
            "time 0.04 is not after the previous sample's time 0.04 (line 4)",
        ),
    ),
    (
        "decreasing_time.csv",
        rejected(
            5,
            "time",
            "time 0.01 is not after the previous sample's time 0.04",
        ),
    ),
    (
        "non_unit_quaternion.csv",
        rejected(4, "quat_w..quat_z", "quaternion length 0.9 is not 1"),
    ),
    (
        "zero_quaternion.csv",
        rejected(3, "quat_w..quat_z", "quaternion length 0 is not 1"),
    ),
    (
        "gripper_state_2.csv",
        rejected(6, "gripper_state", "`2` is not a gripper state"),
    ),
    (
        "unknown_label.csv",
        rejected(
            4,
            "label",
            "unknown label `wipe` (valid labels: move, press",
        ),
    ),
    (
        "mixed_empty_label.csv",
        rejected(4, "label", "must be all empty (unlabelled) or all filled"),
    ),
    (
        "empty.csv",
        Rejected {
            line: None,
            column: None,
            says: "the file is empty",
        },
    ),
    (
        "header_only.csv",
        Rejected {
            line: None,
            column: None,
            says: "header but no samples",
        },
    ),
    (
        "truncated_last_line.csv",
        rejected(7, "force_y", "found 9 (the line ends before this column)"),
    ),
    (
        "blank_line_inside.csv",
        rejected_line(4, "empty line inside the data"),
    ),
    ("binary_not_utf8.csv", rejected_line(2, "not valid UTF-8")),
    (
        "duplicate_time_different_values.csv",
        rejected(
            5,
            "time",
            "time 0.04 is not after the previous sample's time 0.04 (line 4)",
        ),
    ),
    (
        "overflow.csv",
        rejected(3, "force_z", "`1e400` is not a finite number"),
    ),
    (
        "gripper_state_fraction.csv",
        rejected(3, "gripper_state", "`0.5` is not a gripper state"),
    ),
    (
        "label_contact.csv",
        rejected(3, "label", "unknown label `contact`"),
    ),
    (
        "label_wrong_case.csv",
        rejected(3, "label", "unknown label `Move`"),
    ),
    (
        "time_nan.csv",
        rejected(3, "time", "`nan` is not a finite number"),
    ),
    (
        "empty_field.csv",
        rejected(3, "force_z", "the field is empty"),
    ),
    (
        "short_line_with_newline.csv",
        rejected(4, "torque_y", "found 12 (the line ends before this column)"),
    ),
    (
        "truncated_last_line_crlf.csv",
        rejected(4, "force_z", "found 10 (the line ends before this column)"),
    ),
    (
        "ok_quaternion_flip_every_sample.csv",
        Loads {
            samples: 5,
            labelled: true,
        },
    ),
    (
        "ok_spaces_and_tabs.csv",
        Loads {
            samples: 5,
            labelled: true,
        },
    ),
    (
        "ok_dropout_and_rate_change_2khz_to_20hz.csv",
        Loads {
            samples: 60,
            labelled: true,
        },
    ),
    (
        "gzip_cut_off.csv.gz",
        Unreadable {
            says: "cannot read: ",
        },
    ),
    (
        "not_gzip.csv.gz",
        Unreadable {
            says: "cannot read: invalid gzip header",
        },
    ),
];

/// The files a repair changes: name, samples kept, and the warning the repair gives. Every
/// other file has the same outcome with repairs allowed as without.
const REPAIRED: &[(&str, usize, &str)] = &[
    (
        "truncated_last_line.csv",
        5,
        "7: dropped the cut-off last line (column force_y: expected 17 fields",
    ),
    (
        "truncated_last_line_crlf.csv",
        2,
        "4: dropped the cut-off last line (column force_z: expected 17 fields",
    ),
    (
        "duplicate_time.csv",
        4,
        "5: dropped 1 line(s) repeating the previous line exactly",
    ),
];

/// Reads a file with the given repairs allowed; returns the demonstration and the warnings.
fn read(file: &Path, repairs: Repairs) -> Result<(Demonstration, Vec<String>), ReadError> {
    let (demo, repairs) = DemoReader::open(file)?
        .with_repairs(repairs)
        .read_all_repaired()?;
    Ok((demo, repairs.iter().map(ToString::to_string).collect()))
}

fn corpus_files() -> Vec<std::path::PathBuf> {
    let directory = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus");
    list_demonstrations(&directory).unwrap()
}

fn name_of(file: &Path) -> &str {
    file.file_name().unwrap().to_str().unwrap()
}

#[test]
fn every_corpus_file_gives_its_expected_outcome() {
    let files = corpus_files();
    for file in &files {
        let name = name_of(file);
        let Some((_, expected)) = CORPUS.iter().find(|(known, _)| *known == name) else {
            panic!("{name} has no expected outcome in CORPUS");
        };
        match (read(file, Repairs::default()), expected) {
            (Ok((demo, warnings)), Loads { samples, labelled }) => {
                assert!(
                    warnings.is_empty(),
                    "{name}: strict reading repairs nothing"
                );
                assert_eq!(demo.len(), *samples, "{name}");
                assert_eq!(demo.labels().is_some(), *labelled, "{name}");
            }
            (Err(err), Rejected { line, column, says }) => {
                let message = err.to_string();
                assert_eq!((err.line, err.column), (*line, *column), "{message}");
                assert!(
                    message.starts_with(&file.display().to_string()),
                    "{message}"
                );
                assert!(message.contains(says), "{message:?} lacks {says:?}");
            }
            (Err(err), Unreadable { says }) => {
                let message = err.to_string();
                assert!(err.line.is_some() && err.column.is_none(), "{message}");
                assert!(message.contains(says), "{message:?} lacks {says:?}");
            }
            (Ok(_), Rejected { says, .. } | Unreadable { says }) => {
                panic!("{name} loaded; expected: {says}")
            }
            (Err(err), Loads { .. }) => panic!("{name} was rejected: {err}"),
        }
    }
    assert_eq!(files.len(), CORPUS.len(), "every CORPUS entry has its file");
}

#[test]
fn repairs_change_only_the_files_they_are_for_and_say_so() {
    for file in &corpus_files() {
        let name = name_of(file);
        let strict = read(file, Repairs::default());
        let repaired = read(file, Repairs::ALL);
        match REPAIRED.iter().find(|(known, _, _)| *known == name) {
            Some((_, samples, warning)) => {
                assert!(strict.is_err(), "{name} needs no repair");
                let (demo, warnings) = repaired.unwrap_or_else(|err| panic!("{name}: {err}"));
                assert_eq!(demo.len(), *samples, "{name}");
                assert_eq!(warnings.len(), 1, "{name}: {warnings:?}");
                assert!(warnings[0].starts_with(warning), "{name}: {warnings:?}");
            }
            None => match (strict, repaired) {
                (Ok((a, _)), Ok((b, warnings))) => {
                    assert_eq!(a.samples(), b.samples(), "{name}");
                    assert!(warnings.is_empty(), "{name}: {warnings:?}");
                }
                (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string()),
                (a, b) => panic!("{name}: {:?} vs {:?}", a.err(), b.err()),
            },
        }
    }
}

#[test]
fn repeated_lines_are_counted_in_runs() {
    let header = skillseg_io::HEADER;
    let line = |t: &str| format!("{t},0,0,0.5,1,0,0,0,0,0,0,0,0,0,0.085,-1");
    let text = [
        header.to_owned(),
        line("0"),
        line("0"),
        line("0"),
        line("0.1"),
        line("0.2"),
        line("0.2"),
    ]
    .join("\n");
    let mut reader = DemoReader::new(text.as_bytes(), "demo.csv")
        .unwrap()
        .with_repairs(Repairs {
            repeated_lines: true,
            truncated_last_line: false,
        });
    let lines: Vec<u64> = reader.by_ref().map(|record| record.unwrap().line).collect();
    assert_eq!(lines, [2, 5, 6]);
    let warnings: Vec<String> = reader.repairs().iter().map(ToString::to_string).collect();
    assert_eq!(
        warnings,
        [
            "3: dropped 2 line(s) repeating the previous line exactly (the first here)",
            "7: dropped 1 line(s) repeating the previous line exactly (the first here)"
        ]
    );
}
