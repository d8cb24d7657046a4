//! Bags written here (MCAP through the `mcap` crate, SQLite in rosbag2's schema through
//! rusqlite, CDR by the crate's encoder) from simulated demonstrations, read back by
//! `read_bag`: the same samples within interpolation tolerance, at different topic rates with
//! jitter, cut off by a crash, and with the errors of a wrong topic map or a corrupt message.

use skillseg_core::nalgebra::UnitQuaternion;
use skillseg_core::{Demonstration, GripperState, Skill};
use skillseg_ros2::messages::{self, Header, encode};
use skillseg_ros2::write::{BagMessage as Message, write_mcap};
use skillseg_ros2::{BagError, GripperStateSource, TfLookup, TopicMap, read_bag};
use skillseg_sim::{SimParams, simulate_stamping};
use std::collections::BTreeMap;
use std::path::Path;

/// The bag clock's time of the demonstration's time 0 (a 2023 epoch time, as a robot has).
const ORIGIN_NS: i64 = 1_700_000_000_000_000_000;
/// Transport delay between a header stamp and the recorder's receive time.
const DELAY_NS: i64 = 1_500_000;

/// A small deterministic generator of jitter, so the tests need no random crate.
struct Jitter(u64);

impl Jitter {
    /// Uniform in [-amplitude, amplitude] ns.
    fn next(&mut self, amplitude_ns: i64) -> i64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let unit = (self.0 >> 11) as f64 / (1u64 << 53) as f64;
        ((unit * 2.0 - 1.0) * amplitude_ns as f64) as i64
    }
}

fn demo_at(rate_hz: f64) -> Demonstration {
    let params = SimParams {
        rate_hz,
        ..SimParams::default()
    };
    simulate_stamping(&params, 1, None).unwrap().demonstration
}

fn stamp_of(time: f64) -> i64 {
    ORIGIN_NS + (time * 1e9).round() as i64
}

fn header(stamp_ns: i64, frame: &str) -> Header {
    Header {
        stamp_ns,
        frame_id: frame.into(),
    }
}

/// The demonstration's value at `time`, linearly interpolated (slerp for the orientation),
/// as a driver sampling the same motion at its own clock would see it.
fn pose_at(demo: &Demonstration, time: f64) -> ([f64; 3], UnitQuaternion<f64>, f64) {
    let samples = demo.samples();
    let after = samples
        .partition_point(|s| s.time <= time)
        .clamp(1, samples.len() - 1);
    let (a, b) = (&samples[after - 1], &samples[after]);
    let fraction = ((time - a.time) / (b.time - a.time)).clamp(0.0, 1.0);
    let position = a.position.lerp(&b.position, fraction);
    let rotation = a.rotation().slerp(&b.rotation(), fraction);
    let width = a.gripper_width + (b.gripper_width - a.gripper_width) * fraction;
    ([position.x, position.y, position.z], rotation, width)
}

/// How the simulated robot publishes.
struct Recording {
    pose_hz: f64,
    joints_hz: f64,
    jitter_ns: i64,
    /// Publish the pose as tf (base -> flange dynamic, flange -> sensor static) instead.
    pose_as_tf: bool,
    state_topic: bool,
}

impl Default for Recording {
    fn default() -> Self {
        Recording {
            pose_hz: 100.0,
            joints_hz: 30.0,
            jitter_ns: 2_000_000,
            pose_as_tf: false,
            state_topic: true,
        }
    }
}

/// The messages a robot would publish during `demo`, in receive order.
fn record(demo: &Demonstration, recording: &Recording) -> Vec<Message> {
    let mut messages = Vec::new();
    let samples = demo.samples();
    let labels = demo.labels().unwrap();
    let end = demo.samples().last().unwrap().time;
    for (index, sample) in samples.iter().enumerate() {
        let stamp = stamp_of(sample.time);
        messages.push(Message {
            topic: "/wrench".into(),
            type_name: messages::WRENCH_STAMPED.into(),
            log_time_ns: stamp + DELAY_NS,
            data: encode::wrench_stamped(&messages::WrenchStamped {
                header: header(stamp, "ft_sensor"),
                force: sample.force.into(),
                torque: sample.torque.into(),
            }),
        });
        // Event topics publish on change, unstamped.
        if recording.state_topic
            && (index == 0 || samples[index - 1].gripper_state != sample.gripper_state)
        {
            messages.push(Message {
                topic: "/gripper/state".into(),
                type_name: messages::INT8.into(),
                log_time_ns: stamp + DELAY_NS,
                data: encode::int8(sample.gripper_state.code()),
            });
        }
        if index == 0 || labels[index - 1] != labels[index] {
            messages.push(Message {
                topic: "/skill_label".into(),
                type_name: messages::STRING.into(),
                log_time_ns: stamp + DELAY_NS,
                data: encode::string(labels[index].name()),
            });
        }
    }
    let mut jitter = Jitter(7);
    // The sensor frame sits 0.1 m along the flange's z axis.
    let sensor_in_flange = skillseg_core::nalgebra::Isometry3::translation(0.0, 0.0, 0.1);
    if recording.pose_as_tf {
        messages.push(Message {
            topic: "/tf_static".into(),
            type_name: messages::TF_MESSAGE.into(),
            log_time_ns: ORIGIN_NS,
            data: encode::tf_message(&[transform(
                "flange",
                "sensor",
                ORIGIN_NS,
                &sensor_in_flange,
            )]),
        });
    }
    let mut time = 0.0;
    while time <= end {
        let stamp = stamp_of(time) + jitter.next(recording.jitter_ns);
        let (position, rotation, _) = pose_at(demo, seconds_since_origin(stamp));
        if recording.pose_as_tf {
            let sensor = skillseg_core::nalgebra::Isometry3::from_parts(
                skillseg_core::nalgebra::Translation3::from(
                    skillseg_core::nalgebra::Vector3::from(position),
                ),
                rotation,
            );
            let flange = sensor * sensor_in_flange.inverse();
            messages.push(Message {
                topic: "/tf".into(),
                type_name: messages::TF_MESSAGE.into(),
                log_time_ns: stamp + DELAY_NS,
                data: encode::tf_message(&[transform("base", "flange", stamp, &flange)]),
            });
        } else {
            messages.push(Message {
                topic: "/ee_pose".into(),
                type_name: messages::POSE_STAMPED.into(),
                log_time_ns: stamp + DELAY_NS,
                data: encode::pose_stamped(&messages::PoseStamped {
                    header: header(stamp, "base"),
                    position,
                    orientation_xyzw: [rotation.i, rotation.j, rotation.k, rotation.w],
                }),
            });
        }
        time += 1.0 / recording.pose_hz;
    }
    let mut time = 0.0;
    while time <= end {
        let stamp = stamp_of(time) + jitter.next(recording.jitter_ns);
        let (_, _, width) = pose_at(demo, seconds_since_origin(stamp));
        messages.push(Message {
            topic: "/gripper/joint_states".into(),
            type_name: messages::JOINT_STATE.into(),
            log_time_ns: stamp + DELAY_NS,
            data: encode::joint_state(&messages::JointState {
                header: header(stamp, ""),
                name: vec!["left_finger".into(), "right_finger".into()],
                position: vec![width / 2.0, width / 2.0],
            }),
        });
        time += 1.0 / recording.joints_hz;
    }
    messages.sort_by_key(|m| m.log_time_ns);
    messages
}

fn transform(
    parent: &str,
    child: &str,
    stamp_ns: i64,
    pose: &skillseg_core::nalgebra::Isometry3<f64>,
) -> messages::TransformStamped {
    let r = pose.rotation;
    messages::TransformStamped {
        header: header(stamp_ns, parent),
        child_frame_id: child.into(),
        translation: pose.translation.vector.into(),
        rotation_xyzw: [r.i, r.j, r.k, r.w],
    }
}

fn seconds_since_origin(stamp: i64) -> f64 {
    (stamp - ORIGIN_NS) as f64 * 1e-9
}

/// Writes a `.db3` file in rosbag2's SQLite schema.
fn write_db3(path: &Path, messages: &[Message]) {
    let connection = rusqlite::Connection::open(path).unwrap();
    connection
        .execute_batch(
            "CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
             INSERT INTO schema VALUES (3, 'humble');
             CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
                 serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL);
             CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL,
                 timestamp INTEGER NOT NULL, data BLOB NOT NULL);
             CREATE INDEX timestamp_idx ON messages (timestamp ASC);",
        )
        .unwrap();
    let mut topics: BTreeMap<&str, i64> = BTreeMap::new();
    let transaction = connection.unchecked_transaction().unwrap();
    for message in messages {
        let next_id = topics.len() as i64 + 1;
        let id = *topics.entry(&message.topic).or_insert_with(|| {
            transaction
                .execute(
                    "INSERT INTO topics VALUES (?1, ?2, ?3, 'cdr', '')",
                    rusqlite::params![next_id, message.topic, message.type_name],
                )
                .unwrap();
            next_id
        });
        transaction
            .execute(
                "INSERT INTO messages (topic_id, timestamp, data) VALUES (?1, ?2, ?3)",
                rusqlite::params![id, message.log_time_ns, message.data],
            )
            .unwrap();
    }
    transaction.commit().unwrap();
}

/// A bag directory with `metadata.yaml` naming one storage file.
fn write_metadata(directory: &Path, storage: &str, file: &str) {
    let text = format!(
        "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: {storage}\n  \
         relative_file_paths:\n    - {file}\n  compression_format: \"\"\n  compression_mode: \"\"\n"
    );
    std::fs::write(directory.join("metadata.yaml"), text).unwrap();
}

/// Largest differences between two demonstrations sample by sample: position (m), rotation
/// (rad), width (m); asserts the rest equal.
fn compare(source: &Demonstration, read: &Demonstration) -> (f64, f64, f64) {
    assert_eq!(source.len(), read.len());
    let mut worst = (0.0f64, 0.0f64, 0.0f64);
    // A bag's time 0 is its first wrench stamp.
    let start = source.samples()[0].time;
    for (a, b) in source.samples().iter().zip(read.samples()) {
        assert!(
            (a.time - start - b.time).abs() < 1e-9,
            "time {} vs {}",
            a.time,
            b.time
        );
        assert_eq!(a.force, b.force);
        assert_eq!(a.torque, b.torque);
        worst.0 = worst.0.max((a.position - b.position).norm());
        worst.1 = worst.1.max(a.rotation().angle_to(&b.rotation()));
        worst.2 = worst.2.max((a.gripper_width - b.gripper_width).abs());
    }
    worst
}

fn assert_round_trip(source: &Demonstration, read: &Demonstration) {
    let (position, rotation, width) = compare(source, read);
    // Interpolating an interpolation: second-order small for the pose; the width bends sharply
    // where the fingers start and stop, and joints come at only 30 Hz.
    assert!(position < 5e-4, "position off by {position} m");
    assert!(rotation < 2e-3, "rotation off by {rotation} rad");
    assert!(width < 3e-3, "width off by {width} m");
    let states = |demo: &Demonstration| -> Vec<GripperState> {
        demo.samples().iter().map(|s| s.gripper_state).collect()
    };
    assert_eq!(states(source), states(read));
    assert_eq!(source.labels(), read.labels());
}

#[test]
fn mcap_bag_directory_round_trips_with_jittered_rates() {
    let demo = demo_at(200.0);
    let directory = tempfile::tempdir().unwrap();
    write_mcap(
        &directory.path().join("demo_0.mcap"),
        &record(&demo, &Recording::default()),
        Some(mcap::Compression::Zstd),
    )
    .unwrap();
    write_metadata(directory.path(), "mcap", "demo_0.mcap");
    let read = read_bag(directory.path(), &TopicMap::default()).unwrap();
    assert_round_trip(&demo, &read.demonstration);
    let report = &read.report;
    assert_eq!(report.origin_stamp_ns, stamp_of(demo.samples()[0].time));
    assert!((report.receive_delay_s - 1.5e-3).abs() < 1e-9);
    assert_eq!(
        report.gripper_state,
        GripperStateSource::Topic("/gripper/state".into())
    );
    assert!(report.labelled);
    let joints = report
        .topics
        .iter()
        .find(|t| t.role == "gripper joints")
        .unwrap();
    let period = joints.median_period_s.unwrap();
    assert!((period - 1.0 / 30.0).abs() < 3e-3, "joint period {period}");
    assert!(report.warnings.is_empty(), "{:?}", report.warnings);
}

#[test]
fn sqlite_bag_round_trips_at_1_khz() {
    let demo = demo_at(1000.0);
    let directory = tempfile::tempdir().unwrap();
    let path = directory.path().join("demo_0.db3");
    write_db3(&path, &record(&demo, &Recording::default()));
    let read = read_bag(&path, &TopicMap::default()).unwrap();
    assert_round_trip(&demo, &read.demonstration);
    // The same file as a bag directory.
    write_metadata(directory.path(), "sqlite3", "demo_0.db3");
    let again = read_bag(directory.path(), &TopicMap::default()).unwrap();
    assert_eq!(read.demonstration.samples(), again.demonstration.samples());
}

#[test]
fn pose_from_a_tf_chain() {
    let demo = demo_at(100.0);
    let directory = tempfile::tempdir().unwrap();
    let path = directory.path().join("tf.mcap");
    let recording = Recording {
        pose_as_tf: true,
        ..Recording::default()
    };
    write_mcap(&path, &record(&demo, &recording), None).unwrap();
    let map = TopicMap {
        pose: None,
        pose_tf: Some(TfLookup {
            parent: "base".into(),
            child: "sensor".into(),
            topic: "/tf".into(),
            static_topic: "/tf_static".into(),
        }),
        ..TopicMap::default()
    };
    let read = read_bag(&path, &map).unwrap();
    assert_round_trip(&demo, &read.demonstration);
    let tf = read.report.topics.iter().find(|t| t.role == "tf").unwrap();
    assert_eq!(tf.topic, "/tf base -> flange");
}

#[test]
fn gripper_state_is_derived_from_the_width_without_a_state_topic() {
    let demo = demo_at(100.0);
    let directory = tempfile::tempdir().unwrap();
    let path = directory.path().join("no-state.mcap");
    let recording = Recording {
        state_topic: false,
        joints_hz: 100.0,
        jitter_ns: 0,
        ..Recording::default()
    };
    write_mcap(&path, &record(&demo, &recording), None).unwrap();
    let read = read_bag(&path, &TopicMap::default()).unwrap();
    assert_eq!(
        read.report.gripper_state,
        GripperStateSource::DerivedFromWidth
    );
    assert!(
        read.report
            .warnings
            .iter()
            .any(|w| w.contains("derived from the width"))
    );
    let agree = demo
        .samples()
        .iter()
        .zip(read.demonstration.samples())
        .filter(|(a, b)| a.gripper_state == b.gripper_state)
        .count();
    let share = agree as f64 / demo.len() as f64;
    assert!(
        share > 0.97,
        "derived states agree on {share:.3} of the samples"
    );
    // Every pick ends holding, as in the source.
    let holding = |d: &Demonstration| {
        d.samples()
            .iter()
            .any(|s| s.gripper_state == GripperState::Holding)
    };
    assert!(holding(&read.demonstration));
}

#[test]
fn a_truncated_mcap_is_read_up_to_its_last_complete_message() {
    let demo = demo_at(200.0);
    let directory = tempfile::tempdir().unwrap();
    let full = directory.path().join("full.mcap");
    write_mcap(
        &full,
        &record(&demo, &Recording::default()),
        Some(mcap::Compression::Zstd),
    )
    .unwrap();
    let bytes = std::fs::read(&full).unwrap();
    let complete = read_bag(&full, &TopicMap::default()).unwrap().demonstration;
    // Cut in the middle of a chunk, as a killed recorder leaves it.
    let cut = directory.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 3 / 5]).unwrap();
    let read = read_bag(&cut, &TopicMap::default()).unwrap();
    let warning = read
        .report
        .warnings
        .iter()
        .find(|w| w.contains("cut off"))
        .expect("a warning about the cut");
    assert!(
        warning.contains("at byte") && warning.contains("the last one on /"),
        "{warning}"
    );
    let kept = read.demonstration.len();
    assert!(
        kept > complete.len() / 3 && kept < complete.len(),
        "{kept} samples kept"
    );
    // What was read agrees with the complete file, but for the last samples, whose pose and
    // joints are held instead of interpolated towards messages that were lost.
    for (a, b) in complete
        .samples()
        .iter()
        .zip(read.demonstration.samples())
        .take(kept - 10)
    {
        assert_eq!(a.time, b.time);
        assert_eq!(a.gripper_state, b.gripper_state);
        assert_eq!(a.force, b.force);
        assert!((a.position - b.position).norm() < 1e-9);
    }
    // Cut inside the file header: nothing to read is an error, not a panic.
    let stub = directory.path().join("stub.mcap");
    std::fs::write(&stub, &bytes[..5]).unwrap();
    assert!(read_bag(&stub, &TopicMap::default()).is_err());
}

#[test]
fn a_missing_topic_is_an_error_naming_it_and_listing_the_bag() {
    let demo = demo_at(50.0);
    let directory = tempfile::tempdir().unwrap();
    let path = directory.path().join("demo.mcap");
    write_mcap(&path, &record(&demo, &Recording::default()), None).unwrap();
    let franka = TopicMap::preset("franka").unwrap();
    let err: BagError = read_bag(&path, &franka).unwrap_err();
    assert_eq!(
        err.topic.as_deref(),
        Some("/franka_robot_state_broadcaster/external_wrench_in_stiffness_frame")
    );
    let text = err.to_string();
    assert!(text.starts_with(&path.display().to_string()), "{text}");
    assert!(
        text.contains("/ee_pose (geometry_msgs/msg/PoseStamped)"),
        "{text}"
    );
    // A topic of the wrong type.
    let wrong = TopicMap {
        pose: Some("/wrench".into()),
        wrench: "/ee_pose".into(),
        ..TopicMap::default()
    };
    let text = read_bag(&path, &wrong).unwrap_err().to_string();
    assert!(
        text.contains("must be geometry_msgs/msg/WrenchStamped"),
        "{text}"
    );
    // Finger joints the messages do not have.
    let mut joints = TopicMap::default();
    joints.gripper.joints = vec!["finger_joint".into()];
    let text = read_bag(&path, &joints).unwrap_err().to_string();
    assert!(text.contains("left_finger, right_finger"), "{text}");
}

#[test]
fn a_corrupt_message_is_an_error_naming_file_topic_and_index() {
    let demo = demo_at(50.0);
    let directory = tempfile::tempdir().unwrap();
    let path = directory.path().join("corrupt.db3");
    let mut messages = record(&demo, &Recording::default());
    let wrenches: Vec<usize> = (0..messages.len())
        .filter(|&i| messages[i].topic == "/wrench")
        .collect();
    messages[wrenches[41]].data.truncate(30);
    let label = messages
        .iter()
        .position(|m| m.topic == "/skill_label")
        .unwrap();
    write_db3(&path, &messages);
    let err = read_bag(&path, &TopicMap::default()).unwrap_err();
    assert_eq!(
        (err.topic.as_deref(), err.message),
        (Some("/wrench"), Some(42))
    );
    assert!(err.to_string().contains("WrenchStamped"), "{err}");
    // An unknown label.
    let mut messages = record(&demo, &Recording::default());
    messages[label].data = encode::string("wipe");
    let path = directory.path().join("label.db3");
    write_db3(&path, &messages);
    let err = read_bag(&path, &TopicMap::default()).unwrap_err();
    assert!(err.to_string().contains("unknown label `wipe`"), "{err}");
    // Not a bag at all.
    let text = directory.path().join("notes.db3");
    std::fs::write(&text, "hello").unwrap();
    assert!(
        read_bag(&text, &TopicMap::default())
            .unwrap_err()
            .to_string()
            .contains("notes.db3")
    );
}

#[test]
fn a_late_pose_and_a_gap_are_reported() {
    let demo = demo_at(100.0);
    let directory = tempfile::tempdir().unwrap();
    let path = directory.path().join("late.mcap");
    let mut messages = record(&demo, &Recording::default());
    // The pose starts 0.5 s late and drops out for a second in the middle.
    let middle = demo.samples().last().unwrap().time / 2.0;
    messages.retain(|m| {
        let t = seconds_since_origin(m.log_time_ns);
        m.topic != "/ee_pose" || (t > 0.5 && !(middle..middle + 1.0).contains(&t))
    });
    write_mcap(&path, &messages, None).unwrap();
    let read = read_bag(&path, &TopicMap::default()).unwrap();
    let warnings = read.report.warnings.join("\n");
    // 0.5 s after time 0, less the first sample's time and the jitter.
    assert!(
        warnings.contains("topic /ee_pose starts 0.49"),
        "{warnings}"
    );
    assert!(
        warnings.contains("topic /ee_pose: no message for 1.0"),
        "{warnings}"
    );
    assert_eq!(read.demonstration.labels().unwrap()[0], Skill::Move);
}

#[test]
fn a_demonstration_published_on_the_default_topics_reads_back_exactly() {
    let demo = demo_at(50.0);
    let directory = tempfile::tempdir().unwrap();
    let path = directory.path().join("exact.mcap");
    let messages = skillseg_ros2::write::default_topic_messages(&demo, ORIGIN_NS, DELAY_NS);
    write_mcap(&path, &messages, None).unwrap();
    let read = read_bag(&path, &TopicMap::default()).unwrap();
    // Every topic at the wrench stamps: nothing to interpolate.
    let (position, rotation, width) = compare(&demo, &read.demonstration);
    assert!(position < 1e-12 && rotation < 1e-7 && width < 1e-12);
    assert_round_trip(&demo, &read.demonstration);
}

#[test]
fn corrupted_bags_are_errors_or_demonstrations_never_panics() {
    let (meta, samples, labels) = demo_at(20.0).into_parts();
    let demo = Demonstration::new(
        meta,
        samples[..30].to_vec(),
        labels.map(|l| l[..30].to_vec()),
    )
    .unwrap();
    let messages = skillseg_ros2::write::default_topic_messages(&demo, ORIGIN_NS, DELAY_NS);
    let directory = tempfile::tempdir().unwrap();
    let originals = [
        ("plain.mcap", {
            let path = directory.path().join("plain.mcap");
            write_mcap(&path, &messages, None).unwrap();
            std::fs::read(&path).unwrap()
        }),
        ("zstd.mcap", {
            let path = directory.path().join("zstd.mcap");
            write_mcap(&path, &messages, Some(mcap::Compression::Zstd)).unwrap();
            std::fs::read(&path).unwrap()
        }),
        ("bag.db3", {
            let path = directory.path().join("bag.db3");
            write_db3(&path, &messages);
            std::fs::read(&path).unwrap()
        }),
    ];
    let mut outcomes = (0, 0);
    for (name, bytes) in &originals {
        let path = directory.path().join(format!("mutated-{name}"));
        let step = (bytes.len() / 150).max(1);
        for at in (0..bytes.len()).step_by(step) {
            let mut flipped = bytes.clone();
            flipped[at] ^= 0xa5;
            for mutated in [&bytes[..at], &flipped[..]] {
                std::fs::write(&path, mutated).unwrap();
                match read_bag(&path, &TopicMap::default()) {
                    Ok(bag) => {
                        assert!(!bag.demonstration.is_empty());
                        outcomes.0 += 1;
                    }
                    Err(err) => {
                        assert!(err.to_string().contains("mutated-"), "{err}");
                        outcomes.1 += 1;
                    }
                }
            }
        }
    }
    // Both kinds of outcome occur: the test exercises the reader, not only its first check.
    assert!(
        outcomes.0 > 50 && outcomes.1 > 50,
        "{outcomes:?} read / rejected"
    );
}
