//! Recordings in the user's own layout: a CSV with other column names, order, units and
//! conventions read through `--columns` segments as its CSV v1 original; `inspect
//! --suggest-columns` finds that map; Parquet in and out; a LeRobot dataset written by pyarrow
//! is annotated with every original column unchanged (python3 with pyarrow required when
//! `CI=true`, else the test says why it skips).

mod common;

use common::{path, run_ok, scratch, sequence, skillseg, text};
use skillseg_core::Demonstration;
use skillseg_core::nalgebra::UnitQuaternion;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Columns of the rewritten recording, before they are reversed: another logger's names,
/// time in ns from the Unix epoch, millimetres, x-y-z-w quaternions, the wrench in the base
/// frame, the width in mm and no gripper state; plus two channels skillseg does not use.
const REWRITTEN: [&str; 17] = [
    "timestamp_ns",
    "x_mm",
    "y_mm",
    "z_mm",
    "qx",
    "qy",
    "qz",
    "qw",
    "base_fx",
    "base_fy",
    "base_fz",
    "base_tx",
    "base_ty",
    "base_tz",
    "gripper_width_mm",
    "joint_1",
    "temperature",
];

/// The map a user writes for [`REWRITTEN`].
const REWRITTEN_MAP: &str = r#"
[columns]
time = "timestamp_ns"
position = ["x_mm", "y_mm", "z_mm"]
orientation = ["qx", "qy", "qz", "qw"]
force = ["base_fx", "base_fy", "base_fz"]
torque = ["base_tx", "base_ty", "base_tz"]
gripper_width = "gripper_width_mm"

[units]
time = "ns"
position = "mm"
orientation = "quat_xyzw"
force_frame = "base"
gripper_width = "mm"
"#;

/// Writes `demo` in the [`REWRITTEN`] layout with its columns reversed, leaving out the
/// columns `drop` names.
fn rewrite(demo: &Demonstration, target: &Path, drop: &[&str]) {
    let epoch_ns: u64 = 1_734_480_000_123_456_789;
    let kept: Vec<usize> = (0..REWRITTEN.len())
        .rev()
        .filter(|&index| !drop.contains(&REWRITTEN[index]))
        .collect();
    let mut out = kept
        .iter()
        .map(|&index| REWRITTEN[index])
        .collect::<Vec<_>>()
        .join(",");
    out.push('\n');
    for (row, sample) in demo.samples().iter().enumerate() {
        let rotation = UnitQuaternion::from_quaternion(sample.orientation);
        let force = rotation * sample.force;
        let torque = rotation * sample.torque;
        let q = sample.orientation;
        let values: [String; 17] = [
            (epoch_ns + (sample.time * 1e9).round() as u64).to_string(),
            (sample.position.x * 1e3).to_string(),
            (sample.position.y * 1e3).to_string(),
            (sample.position.z * 1e3).to_string(),
            q.i.to_string(),
            q.j.to_string(),
            q.k.to_string(),
            q.w.to_string(),
            force.x.to_string(),
            force.y.to_string(),
            force.z.to_string(),
            torque.x.to_string(),
            torque.y.to_string(),
            torque.z.to_string(),
            (sample.gripper_width * 1e3).to_string(),
            (0.1 * row as f64).to_string(),
            "36.5".to_owned(),
        ];
        let fields: Vec<&str> = kept.iter().map(|&index| values[index].as_str()).collect();
        out += &fields.join(",");
        out.push('\n');
    }
    std::fs::write(target, out).unwrap();
}

#[test]
fn a_recording_in_another_layout_segments_as_its_csv_v1_original() {
    let directory = scratch("byo-layout");
    let data = directory.join("data");
    let model = directory.join("model.json");
    let csv = common::simulate_one_stamping(&data);
    run_ok(&["train", "--data", path(&data), "-o", path(&model)]);
    let demo = skillseg_io::read_demonstration(&csv).unwrap();
    let rewritten = directory.join("my_log.csv");
    rewrite(&demo, &rewritten, &[]);
    let map = directory.join("map.toml");
    std::fs::write(&map, REWRITTEN_MAP).unwrap();

    let original = sequence(&csv, &model, &[]);
    assert!(original.contains(&"pick".to_owned()), "{original:?}");
    let output = skillseg(&[
        "segment",
        path(&rewritten),
        "--model",
        path(&model),
        "--columns",
        path(&map),
        "--json",
    ]);
    assert!(output.status.success(), "{}", text(&output.stderr));
    let stderr = text(&output.stderr);
    assert!(
        stderr.contains("ignored 2 column(s) no channel is mapped to: temperature, joint_1"),
        "{stderr}"
    );
    assert_eq!(
        sequence(&rewritten, &model, &["--columns", path(&map)]),
        original
    );

    // Without the map, the file is read by CSV v1 names, and the first missing one is named.
    let output = skillseg(&["segment", path(&rewritten), "--model", path(&model)]);
    assert_eq!(output.status.code(), Some(2));
    let stderr = text(&output.stderr);
    assert!(
        stderr.contains("my_log.csv:1: missing column `time`"),
        "{stderr}"
    );

    // The suggested map is the right one: it reads the file to the same task.
    let suggested = run_ok(&["inspect", path(&rewritten), "--suggest-columns"]);
    assert!(!suggested.contains("NOT FOUND"), "{suggested}");
    for line in [
        "time = \"ns\"",
        "position = \"mm\"",
        "force_frame = \"base\"",
        "gripper_width = \"mm\"",
    ] {
        assert!(suggested.contains(line), "{line} not in\n{suggested}");
    }
    let suggested_map = directory.join("suggested.toml");
    std::fs::write(&suggested_map, &suggested).unwrap();
    assert_eq!(
        sequence(&rewritten, &model, &["--columns", path(&suggested_map)]),
        original
    );

    // Without any gripper channel: no gripper skills, and the output says so.
    let no_gripper = directory.join("no_gripper.csv");
    rewrite(&demo, &no_gripper, &["gripper_width_mm"]);
    let map = directory.join("map_without_gripper.toml");
    std::fs::write(
        &map,
        REWRITTEN_MAP.replace("gripper_width = \"gripper_width_mm\"\n", ""),
    )
    .unwrap();
    let output = skillseg(&[
        "segment",
        path(&no_gripper),
        "--model",
        path(&model),
        "--columns",
        path(&map),
    ]);
    assert!(output.status.success(), "{}", text(&output.stderr));
    assert!(
        text(&output.stderr)
            .contains("no gripper skills (pick, place, open_gripper, close_gripper)"),
        "{}",
        text(&output.stderr)
    );
    let without: Vec<String> = sequence(&no_gripper, &model, &["--columns", path(&map)]);
    assert!(
        without
            .iter()
            .all(|skill| !["pick", "place", "open_gripper", "close_gripper"]
                .contains(&skill.as_str())),
        "{without:?}"
    );
}

#[cfg(feature = "parquet")]
#[test]
fn parquet_demonstrations_and_task_tables() {
    let directory = scratch("byo-parquet");
    let data = directory.join("data");
    let model = directory.join("model.json");
    let csv = common::simulate_one_stamping(&data);
    run_ok(&["train", "--data", path(&data), "-o", path(&model)]);
    let parquet = directory.join("demo.parquet");
    run_ok(&["convert", path(&csv), "-o", path(&parquet)]);
    assert_eq!(sequence(&parquet, &model, &[]), sequence(&csv, &model, &[]));

    let task = directory.join("task.parquet");
    run_ok(&[
        "segment",
        path(&csv),
        "--model",
        path(&model),
        "--format",
        "parquet",
        "-o",
        path(&task),
    ]);
    let (table, _) = skillseg_tabular::parquet::read_parquet_table(&task).unwrap();
    let skill = table.names.iter().position(|name| name == "skill").unwrap();
    let skillseg_tabular::ColumnData::Texts(skills) = &table.columns[skill] else {
        panic!("skill is text");
    };
    assert_eq!(skills, &sequence(&csv, &model, &[]));
    let printed = run_ok(&[
        "segment",
        path(&csv),
        "--model",
        path(&model),
        "--format",
        "csv",
    ]);
    let mut lines = printed.lines();
    assert!(
        lines
            .next()
            .unwrap()
            .starts_with("segment,skill,start_s,end_s,"),
        "{printed}"
    );
    assert_eq!(lines.count(), skills.len());
}

#[cfg(feature = "parquet")]
/// `python3` with pyarrow, or why not; in CI (`CI=true`) its absence fails the test.
fn python_with_pyarrow() -> Option<PathBuf> {
    let works = Command::new("python3")
        .args(["-c", "import pyarrow"])
        .output()
        .is_ok_and(|output| output.status.success());
    if works {
        return Some(PathBuf::from("python3"));
    }
    let why = "python3 with pyarrow is not installed (pip install pyarrow)";
    assert!(
        std::env::var("CI").as_deref() != Ok("true"),
        "CI=true but {why}: .ci/run installs it"
    );
    eprintln!("skipping the LeRobot dataset test: {why}");
    None
}

#[cfg(feature = "parquet")]
fn tool(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tools/lerobot")
        .join(name)
}

/// The map of the datasets `tools/lerobot/make_dataset.py` writes.
#[cfg(feature = "parquet")]
const LEROBOT_MAP: &str = r#"
[columns]
position = ["observation.state[0]", "observation.state[1]", "observation.state[2]"]
orientation = ["observation.state[3]", "observation.state[4]", "observation.state[5]", "observation.state[6]"]
gripper_width = "observation.state[7]"
force = ["observation.wrench[0]", "observation.wrench[1]", "observation.wrench[2]"]
torque = ["observation.wrench[3]", "observation.wrench[4]", "observation.wrench[5]"]

[units]
orientation = "quat_xyzw"
"#;

#[cfg(feature = "parquet")]
#[test]
fn a_lerobot_dataset_is_annotated_with_every_original_column_unchanged() {
    let Some(python) = python_with_pyarrow() else {
        return;
    };
    let directory = scratch("byo-lerobot");
    let data = directory.join("data");
    let model = directory.join("model.json");
    run_ok(&[
        "simulate",
        "--out",
        path(&data),
        "--users",
        "2",
        "--kinds",
        "stamping",
        "--rate",
        "50",
    ]);
    run_ok(&["train", "--data", path(&data), "-o", path(&model)]);
    let map = directory.join("lerobot.toml");
    std::fs::write(&map, LEROBOT_MAP).unwrap();
    for version in ["v3.0", "v2.1"] {
        let dataset = directory.join(format!("dataset-{version}"));
        let made = Command::new(&python)
            .arg(tool("make_dataset.py"))
            .args(["--out", path(&dataset), "--version", version, "--fps", "50"])
            .args([
                data.join("user1-stamping.csv"),
                data.join("user2-stamping.csv"),
            ])
            .output()
            .unwrap();
        assert!(made.status.success(), "{}", text(&made.stderr));

        let copy = directory.join(format!("annotated-{version}"));
        let annotations = directory.join(format!("annotations-{version}.csv"));
        let printed = run_ok(&[
            "segment-dataset",
            path(&dataset),
            "--columns",
            path(&map),
            "--model",
            path(&model),
            "-o",
            path(&copy),
            "--annotations",
            path(&annotations),
        ]);
        assert!(
            printed.contains(&format!("2 episode(s) of LeRobot {version}")),
            "{printed}"
        );

        let checked = Command::new(&python)
            .arg(tool("check_annotated.py"))
            .args([&dataset, &copy])
            .output()
            .unwrap();
        assert!(
            checked.status.success(),
            "{version}: {}",
            text(&checked.stderr)
        );
        let summary: serde_json::Value = serde_json::from_slice(&checked.stdout).unwrap();
        for episode in ["0", "1"] {
            let skills: Vec<&str> = summary["sequences"][episode]
                .as_array()
                .unwrap_or_else(|| panic!("episode {episode} in {summary}"))
                .iter()
                .map(|skill| skill.as_str().unwrap())
                .collect();
            for expected in ["pick", "press", "place"] {
                assert!(
                    skills.contains(&expected),
                    "{version} episode {episode}: {skills:?}"
                );
            }
        }
        let rows = std::fs::read_to_string(&annotations).unwrap();
        assert!(
            rows.starts_with("episode_index,start_frame,end_frame,skill,"),
            "{rows}"
        );
        assert!(rows.lines().any(|line| line.starts_with("1,")), "{rows}");

        // A second run does not write over the copy.
        let again = skillseg(&[
            "segment-dataset",
            path(&dataset),
            "--columns",
            path(&map),
            "-o",
            path(&copy),
        ]);
        assert_eq!(again.status.code(), Some(2));
    }
}
