//! Writing bags: MCAP files as rosbag2 writes them, and a demonstration published on the
//! default topics. For tests, fuzz seeds and users who want a bag of a CSV recording to try
//! their pipeline; skillseg itself only reads bags.

use crate::error::BagError;
use crate::messages::{self, Header, encode};
use skillseg_core::Demonstration;
use std::collections::BTreeMap;
use std::path::Path;

/// One message to write.
#[derive(Clone, Debug, PartialEq)]
pub struct BagMessage {
    /// Topic name.
    pub topic: String,
    /// Message type, e.g. `geometry_msgs/msg/WrenchStamped`.
    pub type_name: String,
    /// Receive time, ns.
    pub log_time_ns: i64,
    /// CDR bytes.
    pub data: Vec<u8>,
}

/// Writes `messages` (in the order given) as an MCAP file the way rosbag2 does: one `ros2msg`
/// schema per type, one `cdr` channel per topic, chunks of 64 KiB, optionally compressed.
pub fn write_mcap(
    path: &Path,
    messages: &[BagMessage],
    compression: Option<mcap::Compression>,
) -> Result<(), BagError> {
    let fail = |err: &dyn std::fmt::Display| BagError::file(path, format!("cannot write: {err}"));
    let file = std::fs::File::create(path).map_err(|err| fail(&err))?;
    let mut writer = mcap::WriteOptions::new()
        .compression(compression)
        .chunk_size(Some(64 * 1024))
        .profile("ros2")
        .create(std::io::BufWriter::new(file))
        .map_err(|err| fail(&err))?;
    let mut channels: BTreeMap<&str, u16> = BTreeMap::new();
    for (sequence, message) in messages.iter().enumerate() {
        let channel = match channels.get(message.topic.as_str()) {
            Some(&channel) => channel,
            None => {
                let schema = writer
                    .add_schema(&message.type_name, "ros2msg", b"")
                    .map_err(|err| fail(&err))?;
                let channel = writer
                    .add_channel(schema, &message.topic, "cdr", &BTreeMap::new())
                    .map_err(|err| fail(&err))?;
                channels.insert(&message.topic, channel);
                channel
            }
        };
        let time = u64::try_from(message.log_time_ns).unwrap_or(0);
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: u32::try_from(sequence).unwrap_or(u32::MAX),
            log_time: time,
            publish_time: time,
        };
        writer
            .write_to_known_channel(&header, &message.data)
            .map_err(|err| fail(&err))?;
    }
    writer.finish().map_err(|err| fail(&err))?;
    Ok(())
}

/// A demonstration as a robot would publish it on the default topic map: every sample on
/// `/wrench`, `/ee_pose` and `/gripper/joint_states` (one joint, the width) stamped
/// `origin_ns` plus its time, the gripper state and the label (if labelled) on change.
/// Received `delay_ns` after their stamps.
pub fn default_topic_messages(
    demo: &Demonstration,
    origin_ns: i64,
    delay_ns: i64,
) -> Vec<BagMessage> {
    let mut out = Vec::with_capacity(demo.len() * 3);
    let mut push = |topic: &str, type_name: &str, log_time_ns: i64, data: Vec<u8>| {
        out.push(BagMessage {
            topic: topic.into(),
            type_name: type_name.into(),
            log_time_ns,
            data,
        });
    };
    let labels = demo.labels();
    let samples = demo.samples();
    for (index, sample) in samples.iter().enumerate() {
        let stamp_ns = origin_ns + (sample.time * 1e9).round() as i64;
        let received = stamp_ns + delay_ns;
        let header = |frame: &str| Header {
            stamp_ns,
            frame_id: frame.into(),
        };
        push(
            "/wrench",
            messages::WRENCH_STAMPED,
            received,
            encode::wrench_stamped(&messages::WrenchStamped {
                header: header("ft_sensor"),
                force: sample.force.into(),
                torque: sample.torque.into(),
            }),
        );
        let q = sample.orientation;
        push(
            "/ee_pose",
            messages::POSE_STAMPED,
            received,
            encode::pose_stamped(&messages::PoseStamped {
                header: header("base"),
                position: sample.position.into(),
                orientation_xyzw: [q.i, q.j, q.k, q.w],
            }),
        );
        push(
            "/gripper/joint_states",
            messages::JOINT_STATE,
            received,
            encode::joint_state(&messages::JointState {
                header: header(""),
                name: vec!["finger_width".into()],
                position: vec![sample.gripper_width],
            }),
        );
        if index == 0 || samples[index - 1].gripper_state != sample.gripper_state {
            push(
                "/gripper/state",
                messages::INT8,
                received,
                encode::int8(sample.gripper_state.code()),
            );
        }
        if let Some(labels) = labels
            && (index == 0 || labels[index - 1] != labels[index])
        {
            push(
                "/skill_label",
                messages::STRING,
                received,
                encode::string(labels[index].name()),
            );
        }
    }
    out
}
