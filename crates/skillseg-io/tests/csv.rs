//! Demonstration CSV v1: round trips, accepted quirks and every rejection with its message.

use skillseg_core::nalgebra::{Quaternion, Vector3};
use skillseg_core::{DemoMeta, Demonstration, GripperState, Sample, Skill};
use skillseg_io::{
    DemoReader, HEADER, ReadError, ReadErrorKind, list_demonstrations, read_demonstration,
    write_csv, write_demonstration,
};
use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};

const LINE_2: &str = "0,0.3,-0.1,0.5,1,0,0,0,0.1,0.2,0.3,0.01,0.02,0.03,0.085,-1";
const LINE_3: &str = "0.005,0.3,-0.1,0.5,1,0,0,0,0.1,0.2,0.3,0.01,0.02,0.03,0.085,-1";

fn read_text(text: &str) -> Result<Demonstration, ReadError> {
    DemoReader::new(text.as_bytes(), "demo.csv")?.read_all()
}

fn labelled(lines: &[&str]) -> String {
    let mut text = format!("{HEADER},label\n");
    for line in lines {
        text.push_str(line);
        text.push('\n');
    }
    text
}

/// Reads `text`, expects a rejection and checks its line, column and that the message says
/// `needles`.
fn rejected(text: &str, line: Option<u64>, column: Option<&str>, needles: &[&str]) -> ReadError {
    let err = read_text(text).expect_err("the input must be rejected");
    let message = err.to_string();
    assert_eq!(err.line, line, "{message}");
    assert_eq!(err.column, column, "{message}");
    assert!(message.starts_with("demo.csv"), "{message}");
    if let Some(line) = line {
        assert!(
            message.starts_with(&format!("demo.csv:{line}: ")),
            "{message}"
        );
    }
    if let Some(column) = column {
        assert!(message.contains(&format!("column {column}: ")), "{message}");
    }
    for needle in needles {
        assert!(message.contains(needle), "{message:?} lacks {needle:?}");
    }
    err
}

/// A cheap deterministic generator, so that the values are awkward but reproducible.
fn awkward_values(count: usize) -> impl Iterator<Item = f64> {
    let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
    (0..count).map(move |_| {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        let unit = (state >> 11) as f64 / (1u64 << 53) as f64;
        (unit - 0.5) * 10f64.powi((state % 9) as i32 - 4)
    })
}

fn awkward_demo(labelled: bool) -> Demonstration {
    let mut values = awkward_values(100_000);
    let mut next = || values.next().unwrap();
    let mut time = 0.0;
    let mut samples = Vec::new();
    for index in 0..500 {
        // Irregular steps, as real drivers deliver them.
        time += 0.005 + next().abs() * 1e-3 + 1e-9;
        let mut quaternion = Quaternion::new(1.0 + next() * 1e-3, next() * 1e-3, 0.3, 0.1);
        quaternion /= quaternion.norm();
        if index % 7 == 0 {
            quaternion = -quaternion;
        }
        samples.push(Sample {
            time,
            position: Vector3::new(next(), 0.1 + 0.2, if index == 3 { -0.0 } else { 1e-300 }),
            orientation: quaternion,
            force: Vector3::new(next(), next(), next()),
            torque: Vector3::new(next(), next(), 5e-324),
            gripper_width: next().abs(),
            gripper_state: [
                GripperState::NoObject,
                GripperState::Moving,
                GripperState::Holding,
            ][index % 3],
        });
    }
    let labels = labelled.then(|| {
        (0..samples.len())
            .map(|i| Skill::CONCRETE[(i / 37) % Skill::CONCRETE.len()])
            .collect()
    });
    Demonstration::new(DemoMeta::default(), samples, labels).unwrap()
}

fn assert_bit_identical(a: &Demonstration, b: &Demonstration) {
    assert_eq!(a.len(), b.len());
    assert_eq!(a.labels(), b.labels());
    let bits = |s: &Sample| {
        let q = s.orientation;
        [
            s.time,
            s.position.x,
            s.position.y,
            s.position.z,
            q.w,
            q.i,
            q.j,
            q.k,
            s.force.x,
            s.force.y,
            s.force.z,
            s.torque.x,
            s.torque.y,
            s.torque.z,
            s.gripper_width,
        ]
        .map(f64::to_bits)
    };
    for (x, y) in a.samples().iter().zip(b.samples()) {
        assert_eq!(bits(x), bits(y));
        assert_eq!(x.gripper_state, y.gripper_state);
    }
}

fn round_trip(file_name: &str, labelled: bool) {
    let directory = tempfile::tempdir().unwrap();
    let path = directory.path().join(file_name);
    let demo = awkward_demo(labelled);
    write_demonstration(&path, &demo).unwrap();
    let read = read_demonstration(&path).unwrap();
    assert_bit_identical(&demo, &read);
    assert_eq!(read.meta.source, path.display().to_string());
    // write -> read -> write gives the same text.
    let first = write_csv(Vec::new(), &demo).unwrap();
    let second = write_csv(Vec::new(), &read).unwrap();
    assert_eq!(first, second);
    let header =
        String::from_utf8(first[..first.iter().position(|&b| b == b'\n').unwrap()].to_vec())
            .unwrap();
    assert_eq!(header.ends_with(",label"), labelled);
}

#[test]
fn round_trip_is_bit_identical_labelled_and_unlabelled() {
    round_trip("demo.csv", true);
    round_trip("demo.csv", false);
}

#[test]
fn gz_round_trip_is_bit_identical_and_really_compressed() {
    round_trip("demo.csv.gz", true);
    let directory = tempfile::tempdir().unwrap();
    let path = directory.path().join("demo.csv.gz");
    write_demonstration(&path, &awkward_demo(true)).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(&bytes[..2], &[0x1f, 0x8b], "gzip magic");
}

#[test]
fn writer_uses_plain_decimals_and_integer_codes() {
    let demo = read_text(&labelled(&[&format!("{LINE_2},move")])).unwrap();
    let text = String::from_utf8(write_csv(Vec::new(), &demo).unwrap()).unwrap();
    assert_eq!(text, labelled(&[&format!("{LINE_2},move")]));
}

#[test]
fn accepts_bom_crlf_spaces_and_trailing_blank_lines() {
    let text = format!("\u{feff}{HEADER},label\r\n{LINE_2},move\r\n{LINE_3}, press \r\n\r\n\n");
    let demo = read_text(&text).unwrap();
    assert_eq!(demo.len(), 2);
    assert_eq!(demo.labels(), Some(&[Skill::Move, Skill::Press][..]));
    assert_eq!(demo.samples()[1].time, 0.005);
    // No newline after the last line is fine too.
    assert_eq!(read_text(&format!("{HEADER}\n{LINE_2}")).unwrap().len(), 1);
}

#[test]
fn all_empty_label_cells_mean_unlabelled_and_mixed_is_rejected() {
    let demo = read_text(&labelled(&[&format!("{LINE_2},"), &format!("{LINE_3},")])).unwrap();
    assert_eq!(demo.labels(), None);
    rejected(
        &labelled(&[&format!("{LINE_2},move"), &format!("{LINE_3},")]),
        Some(3),
        Some("label"),
        &["this one is empty", "line 2", "all empty"],
    );
    rejected(
        &labelled(&[&format!("{LINE_2},"), &format!("{LINE_3},move")]),
        Some(3),
        Some("label"),
        &["this one is filled"],
    );
}

#[test]
fn accepts_rounded_and_sign_flipped_quaternions() {
    let rounded = "0.005,0.3,-0.1,0.5,0.7071,0.7071,0,0,0.1,0.2,0.3,0.01,0.02,0.03,0.085,1";
    let flipped = "0.01,0.3,-0.1,0.5,-1.009,0,0,0,0.1,0.2,0.3,0.01,0.02,0.03,0.085,1";
    let demo = read_text(&format!("{HEADER}\n{LINE_2}\n{rounded}\n{flipped}\n")).unwrap();
    assert_eq!(demo.samples()[2].orientation.w, -1.009);
    assert_eq!(demo.samples()[2].gripper_state, GripperState::Holding);
}

#[test]
fn streaming_reader_gives_line_numbers_then_one_error() {
    let text = format!("{HEADER}\n{LINE_2}\n\n{LINE_3}\n{LINE_3}\n");
    let mut reader = DemoReader::new(text.as_bytes(), "demo.csv").unwrap();
    assert!(!reader.has_label_column());
    assert_eq!(reader.next().unwrap().unwrap().line, 2);
    let err = reader.next().unwrap().unwrap_err();
    assert_eq!(err.line, Some(3));
    assert!(matches!(err.kind, ReadErrorKind::EmptyLine));
    assert!(reader.next().is_none(), "the reader stops after an error");
}

#[test]
fn rejects_empty_files_and_headers_without_samples() {
    rejected("", None, None, &["demo.csv: the file is empty", HEADER]);
    rejected("\n \r\n", None, None, &["empty"]);
    rejected(
        &format!("{HEADER}\n"),
        None,
        None,
        &["header but no samples"],
    );
    rejected(&format!("{HEADER},label\n\n"), None, None, &["no samples"]);
    rejected(
        &format!("\n{HEADER}\n{LINE_2}\n"),
        Some(1),
        None,
        &["first line must be the header"],
    );
    rejected(
        &format!("{LINE_2}\n{LINE_3}\n"),
        Some(1),
        None,
        &["first line must be the header"],
    );
}

#[test]
fn rejects_bad_headers_naming_the_columns() {
    let unknown = HEADER.replace("force_x", "forcex");
    rejected(
        &format!("{unknown}\n{LINE_2}\n"),
        Some(1),
        None,
        &[
            "unknown header column `forcex` (field 9)",
            HEADER,
            "optionally followed by `,label`",
        ],
    );
    let extra = format!("{HEADER},temperature");
    rejected(
        &format!("{extra}\n{LINE_2}\n"),
        Some(1),
        None,
        &["`temperature`"],
    );
    let missing = HEADER.replace(",torque_z", "");
    rejected(
        &format!("{missing}\n"),
        Some(1),
        None,
        &["missing column(s) `torque_z`"],
    );
    let two_missing = HEADER.replace(",pos_y,pos_z", "");
    rejected(
        &format!("{two_missing}\n"),
        Some(1),
        None,
        &["`pos_y`, `pos_z`"],
    );
    let twice = format!("{HEADER},pos_x");
    rejected(
        &format!("{twice}\n"),
        Some(1),
        Some("pos_x"),
        &["more than once"],
    );
    let reordered = HEADER.replace("pos_x,pos_y", "pos_y,pos_x");
    rejected(
        &format!("{reordered}\n"),
        Some(1),
        Some("pos_x"),
        &["out of order", "found `pos_y`"],
    );
    let label_first = format!("label,{HEADER}");
    rejected(
        &format!("{label_first}\n"),
        Some(1),
        Some("time"),
        &["found `label`"],
    );
}

#[test]
fn rejects_wrong_field_counts() {
    let short = LINE_3.rsplit_once(',').unwrap().0;
    rejected(
        &format!("{HEADER}\n{LINE_2}\n{short}\n"),
        Some(3),
        Some("gripper_state"),
        &[
            "expected 16 fields",
            "found 15",
            "the line ends before this column",
        ],
    );
    rejected(
        &format!("{HEADER}\n{LINE_2},move\n"),
        Some(2),
        None,
        &[
            "expected 16 fields",
            "found 17 (too many; a decimal comma?)",
        ],
    );
    // A truncated last line, as a crash mid-write leaves it.
    rejected(
        &labelled(&[&format!("{LINE_2},move"), "0.005,0.3,-0."]),
        Some(3),
        Some("pos_z"),
        &["found 3"],
    );
}

#[test]
fn rejects_non_numeric_and_non_finite_values() {
    let line = |column: usize, value: &str| {
        let mut fields: Vec<&str> = LINE_3.split(',').collect();
        fields[column] = value;
        format!("{HEADER}\n{LINE_2}\n{}\n", fields.join(","))
    };
    rejected(
        &line(9, "abc"),
        Some(3),
        Some("force_y"),
        &["`abc` is not a number"],
    );
    rejected(
        &line(10, "NaN"),
        Some(3),
        Some("force_z"),
        &["`NaN` is not a finite number"],
    );
    rejected(
        &line(13, "inf"),
        Some(3),
        Some("torque_z"),
        &["`inf` is not a finite number"],
    );
    rejected(
        &line(14, "-infinity"),
        Some(3),
        Some("gripper_width"),
        &["not a finite number"],
    );
    rejected(
        &line(1, ""),
        Some(3),
        Some("pos_x"),
        &["the field is empty"],
    );
    rejected(
        &line(0, "1e400"),
        Some(3),
        Some("time"),
        &["not a finite number"],
    );
}

#[test]
fn rejects_time_that_does_not_increase_giving_both_times() {
    rejected(
        &format!("{HEADER}\n{LINE_2}\n{LINE_3}\n{LINE_3}\n"),
        Some(4),
        Some("time"),
        &["time 0.005 is not after the previous sample's time 0.005 (line 3)"],
    );
    let back = LINE_2.replacen('0', "-0.5", 1);
    rejected(
        &format!("{HEADER}\n{LINE_3}\n{back}\n"),
        Some(3),
        Some("time"),
        &["time -0.5 is not after", "time 0.005"],
    );
}

#[test]
fn rejects_quaternions_far_from_unit_length() {
    let long = LINE_3.replace(",1,0,0,0,", ",1.02,0,0,0,");
    rejected(
        &format!("{HEADER}\n{LINE_2}\n{long}\n"),
        Some(3),
        Some("quat_w..quat_z"),
        &["quaternion length 1.02 is not 1"],
    );
    let euler = LINE_3.replace(",1,0,0,0,", ",0,0,0,0,");
    rejected(
        &format!("{HEADER}\n{euler}\n"),
        Some(2),
        Some("quat_w..quat_z"),
        &["length 0"],
    );
}

#[test]
fn rejects_gripper_states_outside_the_three_codes() {
    for bad in ["2", "-2", "0.5", "open", "nan"] {
        let line = format!("{},{bad}", LINE_3.rsplit_once(',').unwrap().0);
        rejected(
            &format!("{HEADER}\n{LINE_2}\n{line}\n"),
            Some(3),
            Some("gripper_state"),
            &[&format!("`{bad}` is not a gripper state"), "-1 no object"],
        );
    }
    let float_code = format!("{},1.0", LINE_3.rsplit_once(',').unwrap().0);
    let demo = read_text(&format!("{HEADER}\n{float_code}\n")).unwrap();
    assert_eq!(demo.samples()[0].gripper_state, GripperState::Holding);
}

#[test]
fn rejects_unknown_labels_listing_the_valid_ones() {
    for bad in ["wipe", "Move", "contact"] {
        rejected(
            &labelled(&[&format!("{LINE_2},move"), &format!("{LINE_3},{bad}")]),
            Some(3),
            Some("label"),
            &[
                &format!("unknown label `{bad}`"),
                "move, press, slide, contour, peg_in_hole, user, pick, place, open_gripper, \
                 close_gripper",
            ],
        );
    }
}

#[test]
fn rejects_a_line_too_long_to_be_csv_without_reading_it_whole() {
    let long_line = "7".repeat(3 * skillseg_io::MAX_LINE_BYTES);
    rejected(
        &format!("{HEADER}\n{LINE_2}\n{long_line}\n"),
        Some(3),
        None,
        &["longer than 65536 bytes"],
    );
    rejected(&long_line, Some(1), None, &["longer than"]);
}

#[test]
fn rejects_text_that_is_not_utf8() {
    let mut bytes = format!("{HEADER}\n{LINE_2}\n").into_bytes();
    bytes.extend_from_slice(b"0.005,\xff\n");
    let err = DemoReader::new(&bytes[..], "demo.csv")
        .unwrap()
        .read_all()
        .unwrap_err();
    assert_eq!(err.line, Some(3));
    assert!(err.to_string().contains("not valid UTF-8"));
}

#[test]
fn missing_and_corrupt_files_are_errors_naming_the_file() {
    let directory = tempfile::tempdir().unwrap();
    let missing = directory.path().join("absent.csv");
    let err = read_demonstration(&missing).unwrap_err();
    assert!(err.to_string().contains("absent.csv: cannot read"), "{err}");
    let corrupt = directory.path().join("corrupt.csv.gz");
    std::fs::write(&corrupt, b"this is not gzip").unwrap();
    let err = read_demonstration(&corrupt).unwrap_err();
    assert!(matches!(err.kind, ReadErrorKind::Io(_)), "{err}");
    assert!(err.to_string().contains("corrupt.csv.gz"), "{err}");
}

fn hiro_directory() -> Option<PathBuf> {
    let directory =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/real/hiro-snap");
    if directory.is_dir() {
        Some(directory)
    } else {
        println!(
            "note: {} does not exist; skipping the HIRO check",
            directory.display()
        );
        None
    }
}

#[test]
fn every_hiro_recording_loads() {
    let Some(directory) = hiro_directory() else {
        return;
    };
    let files = list_demonstrations(&directory).unwrap();
    assert!(files.len() >= 10, "{files:?}");
    assert!(files.windows(2).all(|pair| pair[0] < pair[1]), "sorted");
    for file in files {
        let demo = read_demonstration(&file).unwrap_or_else(|err| panic!("{err}"));
        assert!(demo.len() > 1000, "{}", file.display());
        let period = demo.median_period().unwrap();
        assert!((period - 0.005).abs() < 1e-6, "200 Hz: {period}");
        assert!(demo.labels().is_some());
        // The format's own output of a real recording reads back identically.
        let again = write_csv(Vec::new(), &demo).unwrap();
        let reread = DemoReader::new(&again[..], "again.csv")
            .unwrap()
            .read_all()
            .unwrap();
        assert_bit_identical(&demo, &reread);
    }
}

/// Produces a long recording line by line on demand, as a pipe or a huge file would: nothing
/// but the current line exists in memory.
struct GeneratedRecording {
    next_line: u64,
    lines: u64,
    current: Vec<u8>,
    offset: usize,
}

impl Read for GeneratedRecording {
    fn read(&mut self, buffer: &mut [u8]) -> std::io::Result<usize> {
        if self.offset == self.current.len() {
            if self.next_line > self.lines {
                return Ok(0);
            }
            self.current = if self.next_line == 1 {
                format!("{HEADER}\n").into_bytes()
            } else {
                let time = (self.next_line - 2) as f64 * 0.001;
                format!("{time},0.3,-0.1,0.5,1,0,0,0,0.1,0.2,0.3,0.01,0.02,0.03,0.085,-1\n")
                    .into_bytes()
            };
            self.offset = 0;
            self.next_line += 1;
        }
        let count = buffer.len().min(self.current.len() - self.offset);
        buffer[..count].copy_from_slice(&self.current[self.offset..self.offset + count]);
        self.offset += count;
        Ok(count)
    }
}

#[test]
fn streams_a_long_recording_record_by_record() {
    let lines = 200_001;
    let source = GeneratedRecording {
        next_line: 1,
        lines,
        current: Vec::new(),
        offset: 0,
    };
    let reader = DemoReader::new(BufReader::new(source), "generated.csv").unwrap();
    let mut count = 0u64;
    let mut last_line = 0;
    for record in reader {
        let record = record.unwrap();
        count += 1;
        last_line = record.line;
    }
    assert_eq!(count, lines - 1);
    assert_eq!(last_line, lines);
}
