//! rosbag2 bags on the command line: `convert`, and `segment`, `inspect`, `evaluate` taking a
//! bag where they take a CSV file, with the same result; a wrong topic preset is an error.
#![cfg(feature = "ros2")]

mod common;

use common::{path, run_ok, scratch, sequence, skillseg, text};
use skillseg_ros2::write::{default_topic_messages, write_mcap};

#[test]
fn a_bag_converts_to_its_csv_and_segments_the_same() {
    let directory = scratch("ros2-cli");
    let data = directory.join("data");
    let model = directory.join("model.json");
    run_ok(&[
        "simulate",
        "--out",
        path(&data),
        "--users",
        "1",
        "--kinds",
        "stamping",
    ]);
    run_ok(&["train", "--data", path(&data), "-o", path(&model)]);
    let csv = data.join("user1-stamping.csv");
    let demo = skillseg_io::read_demonstration(&csv).unwrap();
    let bags = directory.join("bags");
    std::fs::create_dir_all(&bags).unwrap();
    let bag = bags.join("stamping.mcap");
    let messages = default_topic_messages(&demo, 1_700_000_000_000_000_000, 1_000_000);
    write_mcap(&bag, &messages, None).unwrap();

    let converted = directory.join("converted.csv");
    let printed = run_ok(&["convert", path(&bag), "-o", path(&converted)]);
    assert!(
        printed.contains("gripper state from /gripper/state"),
        "{printed}"
    );
    assert!(printed.contains("/ee_pose"), "{printed}");
    let read = skillseg_io::read_demonstration(&converted).unwrap();
    assert_eq!(read.len(), demo.len());
    assert_eq!(read.labels(), demo.labels());

    assert_eq!(sequence(&bag, &model, &[]), sequence(&csv, &model, &[]));
    // Pose and joints at half the wrench rate: interpolated, the same task.
    let mut slower = messages.clone();
    let mut count = 0;
    slower.retain(|message| {
        let resampled = message.topic == "/ee_pose" || message.topic == "/gripper/joint_states";
        count += usize::from(resampled);
        !resampled || count % 4 < 2
    });
    let half_rate = directory.join("half-rate.mcap");
    write_mcap(&half_rate, &slower, None).unwrap();
    assert_eq!(
        sequence(&half_rate, &model, &[]),
        sequence(&csv, &model, &[])
    );
    assert!(run_ok(&["inspect", path(&bag)]).contains("label run(s)"));
    // A directory of bags is data like a directory of CSV files.
    let evaluated = run_ok(&["evaluate", "--data", path(&bags), "--model", path(&model)]);
    assert!(evaluated.contains("combined"), "{evaluated}");

    // The franka preset names topics this bag does not have.
    let wrong = skillseg(&["inspect", path(&bag), "--topics", "franka"]);
    assert_eq!(wrong.status.code(), Some(2));
    let stderr = text(&wrong.stderr);
    assert!(
        stderr.contains("stamping.mcap: topic /franka_robot_state_broadcaster/"),
        "{stderr}"
    );
    let unknown = skillseg(&["inspect", path(&bag), "--topics", "kuka"]);
    assert!(text(&unknown.stderr).contains("neither a preset"));
}
