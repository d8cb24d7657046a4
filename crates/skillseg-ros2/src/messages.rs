//! The ROS 2 messages skillseg reads, decoded from CDR.

use crate::cdr::{CdrError, CdrReader, CdrWriter};

/// `geometry_msgs/msg/WrenchStamped`.
pub const WRENCH_STAMPED: &str = "geometry_msgs/msg/WrenchStamped";
/// `geometry_msgs/msg/PoseStamped`.
pub const POSE_STAMPED: &str = "geometry_msgs/msg/PoseStamped";
/// `tf2_msgs/msg/TFMessage`.
pub const TF_MESSAGE: &str = "tf2_msgs/msg/TFMessage";
/// `sensor_msgs/msg/JointState`.
pub const JOINT_STATE: &str = "sensor_msgs/msg/JointState";
/// `std_msgs/msg/Int8`.
pub const INT8: &str = "std_msgs/msg/Int8";
/// `std_msgs/msg/String`.
pub const STRING: &str = "std_msgs/msg/String";

/// A `std_msgs/Header`: the stamp in nanoseconds since the epoch of the robot's clock, and the
/// frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Header {
    /// `stamp.sec * 1e9 + stamp.nanosec`.
    pub stamp_ns: i64,
    /// `frame_id`.
    pub frame_id: String,
}

/// A `geometry_msgs/WrenchStamped`.
#[derive(Clone, Debug, PartialEq)]
pub struct WrenchStamped {
    /// Stamp and sensor frame.
    pub header: Header,
    /// Force, N.
    pub force: [f64; 3],
    /// Torque, N m.
    pub torque: [f64; 3],
}

/// A `geometry_msgs/PoseStamped`.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseStamped {
    /// Stamp and the frame the pose is given in.
    pub header: Header,
    /// Position, m.
    pub position: [f64; 3],
    /// Orientation as ROS writes it: `x, y, z, w`.
    pub orientation_xyzw: [f64; 4],
}

/// One `geometry_msgs/TransformStamped` of a `tf2_msgs/TFMessage`: the pose of `child_frame_id`
/// in `header.frame_id`.
#[derive(Clone, Debug, PartialEq)]
pub struct TransformStamped {
    /// Stamp and parent frame.
    pub header: Header,
    /// Child frame.
    pub child_frame_id: String,
    /// Translation, m.
    pub translation: [f64; 3],
    /// Rotation `x, y, z, w`.
    pub rotation_xyzw: [f64; 4],
}

/// A `sensor_msgs/JointState` (velocities and efforts are skipped).
#[derive(Clone, Debug, PartialEq)]
pub struct JointState {
    /// Stamp.
    pub header: Header,
    /// Joint names.
    pub name: Vec<String>,
    /// Joint positions, one per name (m or rad).
    pub position: Vec<f64>,
}

fn header(reader: &mut CdrReader<'_>) -> Result<Header, CdrError> {
    let sec = reader.i32("header.stamp.sec")?;
    let nanosec = reader.u32("header.stamp.nanosec")?;
    let frame_id = reader.string("header.frame_id")?;
    Ok(Header {
        stamp_ns: i64::from(sec) * 1_000_000_000 + i64::from(nanosec),
        frame_id,
    })
}

fn quaternion(reader: &mut CdrReader<'_>, field: &'static str) -> Result<[f64; 4], CdrError> {
    Ok([
        reader.f64(field)?,
        reader.f64(field)?,
        reader.f64(field)?,
        reader.f64(field)?,
    ])
}

/// Decodes a `geometry_msgs/msg/WrenchStamped`.
pub fn wrench_stamped(bytes: &[u8]) -> Result<WrenchStamped, CdrError> {
    let mut reader = CdrReader::new(bytes)?;
    Ok(WrenchStamped {
        header: header(&mut reader)?,
        force: reader.vector3("wrench.force")?,
        torque: reader.vector3("wrench.torque")?,
    })
}

/// Decodes a `geometry_msgs/msg/PoseStamped`.
pub fn pose_stamped(bytes: &[u8]) -> Result<PoseStamped, CdrError> {
    let mut reader = CdrReader::new(bytes)?;
    Ok(PoseStamped {
        header: header(&mut reader)?,
        position: reader.vector3("pose.position")?,
        orientation_xyzw: quaternion(&mut reader, "pose.orientation")?,
    })
}

/// Decodes a `tf2_msgs/msg/TFMessage`.
pub fn tf_message(bytes: &[u8]) -> Result<Vec<TransformStamped>, CdrError> {
    let mut reader = CdrReader::new(bytes)?;
    // A transform takes at least 8 (stamp) + 4 + 4 (two empty strings) + 56 bytes.
    let count = reader.sequence_length("transforms", 72)?;
    (0..count)
        .map(|_| {
            Ok(TransformStamped {
                header: header(&mut reader)?,
                child_frame_id: reader.string("transforms.child_frame_id")?,
                translation: reader.vector3("transforms.transform.translation")?,
                rotation_xyzw: quaternion(&mut reader, "transforms.transform.rotation")?,
            })
        })
        .collect()
}

/// Decodes a `sensor_msgs/msg/JointState`; the positions must be one per name.
pub fn joint_state(bytes: &[u8]) -> Result<JointState, CdrError> {
    let mut reader = CdrReader::new(bytes)?;
    let header = header(&mut reader)?;
    let name = reader.string_sequence("name")?;
    let position = reader.f64_sequence("position")?;
    if position.len() != name.len() {
        return Err(CdrError {
            offset: 0,
            field: "position",
            problem: format!(
                "{} positions for {} joint names",
                position.len(),
                name.len()
            ),
        });
    }
    Ok(JointState {
        header,
        name,
        position,
    })
}

/// Decodes a `std_msgs/msg/Int8`.
pub fn int8(bytes: &[u8]) -> Result<i8, CdrError> {
    CdrReader::new(bytes)?.i8("data")
}

/// Decodes a `std_msgs/msg/String`.
pub fn string(bytes: &[u8]) -> Result<String, CdrError> {
    CdrReader::new(bytes)?.string("data")
}

/// Encoders of the same messages, little endian: for tests, fuzz seeds and tools that write
/// bags.
pub mod encode {
    use super::*;

    fn header(writer: &mut CdrWriter, header: &Header) {
        let sec = header.stamp_ns.div_euclid(1_000_000_000);
        let nanosec = header.stamp_ns.rem_euclid(1_000_000_000);
        writer
            .i32(i32::try_from(sec).unwrap_or(i32::MAX))
            .u32(u32::try_from(nanosec).unwrap_or(0))
            .string(&header.frame_id);
    }

    fn values(writer: &mut CdrWriter, values: &[f64]) {
        for &value in values {
            writer.f64(value);
        }
    }

    /// Encodes a `geometry_msgs/msg/WrenchStamped`.
    pub fn wrench_stamped(message: &WrenchStamped) -> Vec<u8> {
        let mut writer = CdrWriter::new(true);
        header(&mut writer, &message.header);
        values(&mut writer, &message.force);
        values(&mut writer, &message.torque);
        writer.finish()
    }

    /// Encodes a `geometry_msgs/msg/PoseStamped`.
    pub fn pose_stamped(message: &PoseStamped) -> Vec<u8> {
        let mut writer = CdrWriter::new(true);
        header(&mut writer, &message.header);
        values(&mut writer, &message.position);
        values(&mut writer, &message.orientation_xyzw);
        writer.finish()
    }

    /// Encodes a `tf2_msgs/msg/TFMessage`.
    pub fn tf_message(transforms: &[TransformStamped]) -> Vec<u8> {
        let mut writer = CdrWriter::new(true);
        writer.length(transforms.len());
        for transform in transforms {
            header(&mut writer, &transform.header);
            writer.string(&transform.child_frame_id);
            values(&mut writer, &transform.translation);
            values(&mut writer, &transform.rotation_xyzw);
        }
        writer.finish()
    }

    /// Encodes a `sensor_msgs/msg/JointState` with zero velocities and efforts.
    pub fn joint_state(message: &JointState) -> Vec<u8> {
        let mut writer = CdrWriter::new(true);
        header(&mut writer, &message.header);
        writer.length(message.name.len());
        for name in &message.name {
            writer.string(name);
        }
        for _ in 0..3 {
            writer.length(message.position.len());
            values(&mut writer, &message.position);
        }
        writer.finish()
    }

    /// Encodes a `std_msgs/msg/Int8`.
    pub fn int8(value: i8) -> Vec<u8> {
        CdrWriter::new(true).i8(value).finish()
    }

    /// Encodes a `std_msgs/msg/String`.
    pub fn string(value: &str) -> Vec<u8> {
        CdrWriter::new(true).string(value).finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stamped(stamp_ns: i64, frame: &str) -> Header {
        Header {
            stamp_ns,
            frame_id: frame.into(),
        }
    }

    #[test]
    fn messages_round_trip() {
        let wrench = WrenchStamped {
            header: stamped(1_700_000_000_123_456_789, "ft_sensor"),
            force: [1.0, -2.0, 3.5],
            torque: [0.1, 0.2, -0.3],
        };
        assert_eq!(
            wrench_stamped(&encode::wrench_stamped(&wrench)).unwrap(),
            wrench
        );
        let pose = PoseStamped {
            header: stamped(5, "base"),
            position: [0.3, 0.0, 0.5],
            orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
        };
        assert_eq!(pose_stamped(&encode::pose_stamped(&pose)).unwrap(), pose);
        let transforms = vec![
            TransformStamped {
                header: stamped(7, "world"),
                child_frame_id: "base".into(),
                translation: [1.0, 2.0, 3.0],
                rotation_xyzw: [0.0, 0.0, 1.0, 0.0],
            };
            2
        ];
        assert_eq!(
            tf_message(&encode::tf_message(&transforms)).unwrap(),
            transforms
        );
        let joints = JointState {
            header: stamped(-1, ""),
            name: vec!["left".into(), "right".into()],
            position: vec![0.01, 0.02],
        };
        assert_eq!(joint_state(&encode::joint_state(&joints)).unwrap(), joints);
        assert_eq!(int8(&encode::int8(-1)).unwrap(), -1);
        assert_eq!(string(&encode::string("press")).unwrap(), "press");
    }

    #[test]
    fn a_big_endian_wrench_decodes_with_the_same_alignment() {
        let mut writer = CdrWriter::new(false);
        writer.i32(12).u32(34).string("ft");
        for value in [1.0, 2.0, 3.0, 4.0, 5.0, 6.0] {
            writer.f64(value);
        }
        let bytes = writer.finish();
        // stamp 8 bytes, "ft" as 4 + 3, padding to 16, six float64.
        assert_eq!(bytes.len(), 4 + 16 + 48);
        let wrench = wrench_stamped(&bytes).unwrap();
        assert_eq!(wrench.header.stamp_ns, 12_000_000_034);
        assert_eq!(wrench.header.frame_id, "ft");
        assert_eq!(
            (wrench.force, wrench.torque),
            ([1.0, 2.0, 3.0], [4.0, 5.0, 6.0])
        );
    }

    #[test]
    fn big_endian_messages_decode() {
        // Int8 and String as a big-endian publisher writes them.
        assert_eq!(int8(&[0, 0, 0, 0, 0xff]).unwrap(), -1);
        assert_eq!(
            string(&[0, 0, 0, 0, 0, 0, 0, 3, b'o', b'k', 0]).unwrap(),
            "ok"
        );
    }
}
