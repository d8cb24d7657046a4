//! The bad-input corpus (`tests/corpus/`): every file with its expected outcome, so that each
//! kind of messy real recording has a checked behaviour. New files need an entry here.

use skillseg_io::{list_demonstrations, read_demonstration};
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
];

#[test]
fn every_corpus_file_gives_its_expected_outcome() {
    let directory = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus");
    let files = list_demonstrations(&directory).unwrap();
    for file in &files {
        let name = file.file_name().unwrap().to_str().unwrap();
        let Some((_, expected)) = CORPUS.iter().find(|(known, _)| *known == name) else {
            panic!("{name} has no expected outcome in CORPUS");
        };
        match (read_demonstration(file), expected) {
            (Ok(demo), Loads { samples, labelled }) => {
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
            (Ok(_), Rejected { says, .. }) => panic!("{name} loaded; expected: {says}"),
            (Err(err), Loads { .. }) => panic!("{name} was rejected: {err}"),
        }
    }
    assert_eq!(files.len(), CORPUS.len(), "every CORPUS entry has its file");
}
