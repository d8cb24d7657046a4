//! The topic map: which topics of a bag hold the wrench, the pose, the gripper and the labels,
//! read from TOML (`--topics MAP.toml`) or one of the presets.

use serde::{Deserialize, Serialize};
use skillseg_core::GripperThresholds;
use std::path::Path;

/// The presets by name, each a TOML topic map shipped in `presets/`.
pub const PRESETS: [(&str, &str); 3] = [
    ("default", include_str!("../presets/default.toml")),
    ("franka", include_str!("../presets/franka.toml")),
    ("ur-robotiq", include_str!("../presets/ur-robotiq.toml")),
];

/// Which topics of a bag make a demonstration. Exactly one of `pose` and `pose_tf` is set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TopicMap {
    /// `geometry_msgs/msg/WrenchStamped`, in the sensor frame; its header stamps are the
    /// sample times.
    pub wrench: String,
    /// `geometry_msgs/msg/PoseStamped`: the sensor frame in the base frame.
    #[serde(default)]
    pub pose: Option<String>,
    /// The pose as a tf lookup instead.
    #[serde(default)]
    pub pose_tf: Option<TfLookup>,
    /// The gripper.
    pub gripper: GripperMap,
    /// `std_msgs/msg/String`, optional: the skill label from each message on.
    #[serde(default)]
    pub label: Option<String>,
    /// A step between two messages of a topic longer than this many of its median periods is
    /// reported as a gap; a topic starting or ending that much away from the wrench as late.
    #[serde(default = "default_gap_periods")]
    pub gap_periods: f64,
}

fn default_gap_periods() -> f64 {
    5.0
}

fn default_tf() -> String {
    "/tf".into()
}

fn default_tf_static() -> String {
    "/tf_static".into()
}

fn one() -> f64 {
    1.0
}

/// The pose of `child` in `parent` from `tf2_msgs/msg/TFMessage` topics, through any chain of
/// frames between them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TfLookup {
    /// The base frame, e.g. `base`.
    pub parent: String,
    /// The sensor frame, e.g. `ft_sensor`.
    pub child: String,
    /// The dynamic transforms.
    #[serde(default = "default_tf")]
    pub topic: String,
    /// The static transforms (the latest of each frame is used at every time).
    #[serde(default = "default_tf_static")]
    pub static_topic: String,
}

/// The gripper's topics and how to read its width and state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GripperMap {
    /// `sensor_msgs/msg/JointState` with the finger joints.
    pub joint_states: String,
    /// The finger joints whose positions add up to the width; empty: every joint.
    #[serde(default)]
    pub joints: Vec<String>,
    /// Width = `width_offset + width_scale * sum`, metres: for grippers that report an angle.
    #[serde(default = "one")]
    pub width_scale: f64,
    /// See `width_scale`.
    #[serde(default)]
    pub width_offset: f64,
    /// `std_msgs/msg/Int8`, optional: -1 no object, 0 moving, 1 holding, as in CSV v1.
    #[serde(default)]
    pub state: Option<String>,
    /// Thresholds of the state derived from the width when there is no state topic.
    #[serde(default)]
    pub derive: GripperThresholds,
}

impl Default for TopicMap {
    fn default() -> Self {
        // The preset is part of the crate and tested to parse.
        TopicMap::parse(PRESETS[0].1).unwrap_or_else(|err| panic!("default preset: {err}"))
    }
}

impl TopicMap {
    /// Parses and checks a TOML topic map.
    pub fn parse(text: &str) -> Result<TopicMap, String> {
        let map: TopicMap = toml::from_str(text).map_err(|err| err.to_string())?;
        map.check()?;
        Ok(map)
    }

    /// A preset by name (`default`, `franka`, `ur-robotiq`).
    pub fn preset(name: &str) -> Option<TopicMap> {
        PRESETS
            .iter()
            .find(|(preset, _)| *preset == name)
            .and_then(|(_, text)| TopicMap::parse(text).ok())
    }

    /// What `--topics` names: a preset, else a TOML file; the error names the file.
    pub fn from_argument(argument: &str) -> Result<TopicMap, String> {
        if let Some(map) = TopicMap::preset(argument) {
            return Ok(map);
        }
        let path = Path::new(argument);
        if !path.exists() {
            let names: Vec<&str> = PRESETS.iter().map(|(name, _)| *name).collect();
            return Err(format!(
                "--topics {argument}: neither a preset ({}) nor a file",
                names.join(", ")
            ));
        }
        let text = std::fs::read_to_string(path)
            .map_err(|err| format!("{}: cannot read: {err}", path.display()))?;
        TopicMap::parse(&text).map_err(|err| format!("{}: {err}", path.display()))
    }

    /// Checks the map: one pose source, sensible numbers, no topic in two roles.
    pub fn check(&self) -> Result<(), String> {
        if self.pose.is_some() == self.pose_tf.is_some() {
            return Err("set exactly one of `pose` (a PoseStamped topic) and `pose_tf`".into());
        }
        if !(self.gap_periods.is_finite() && self.gap_periods >= 1.0) {
            return Err(format!(
                "gap_periods = {} must be at least 1",
                self.gap_periods
            ));
        }
        let gripper = &self.gripper;
        if !(gripper.width_scale.is_finite()
            && gripper.width_scale != 0.0
            && gripper.width_offset.is_finite())
        {
            return Err(
                "gripper.width_scale must be finite and non-zero, width_offset finite".into(),
            );
        }
        gripper
            .derive
            .check()
            .map_err(|err| format!("gripper.derive: {err}"))?;
        let mut topics = vec![self.wrench.as_str(), gripper.joint_states.as_str()];
        topics.extend(self.pose.as_deref());
        if let Some(tf) = &self.pose_tf {
            topics.extend([tf.topic.as_str(), tf.static_topic.as_str()]);
        }
        topics.extend(gripper.state.as_deref());
        topics.extend(self.label.as_deref());
        for (index, topic) in topics.iter().enumerate() {
            if topic.is_empty() {
                return Err("a topic name is empty".into());
            }
            if topics[..index].contains(topic) {
                return Err(format!("topic {topic} is given two roles"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_parse_and_differ() {
        for (name, _) in PRESETS {
            assert!(TopicMap::preset(name).is_some(), "preset {name}");
        }
        let franka = TopicMap::preset("franka").unwrap();
        assert_eq!(
            franka.pose.as_deref(),
            Some("/franka_robot_state_broadcaster/current_pose")
        );
        assert_eq!(franka.gripper.state, None);
        let ur = TopicMap::preset("ur-robotiq").unwrap();
        assert_eq!(ur.wrench, "/force_torque_sensor_broadcaster/wrench");
        assert_eq!(ur.pose.as_deref(), Some("/tcp_pose_broadcaster/pose"));
        // Open (0 rad) is 85 mm, closed (0.8 rad) is 0.
        let width = |angle: f64| ur.gripper.width_offset + ur.gripper.width_scale * angle;
        assert!((width(0.0) - 0.085).abs() < 1e-12 && width(0.8).abs() < 1e-12);
        let default = TopicMap::default();
        assert_eq!(default.wrench, "/wrench");
        assert_eq!(default.gripper.state.as_deref(), Some("/gripper/state"));
    }

    #[test]
    fn maps_are_checked() {
        let tf = "wrench = \"/ft\"\npose_tf = { parent = \"base\", child = \"tool0\" }\n\
                  [gripper]\njoint_states = \"/joints\"\n[gripper.derive]\nmin_holding_width_m = 0.01\n";
        let map = TopicMap::parse(tf).unwrap();
        assert_eq!(map.pose_tf.as_ref().unwrap().static_topic, "/tf_static");
        assert_eq!(map.gripper.derive.min_holding_width_m, 0.01);
        let both = format!("pose = \"/p\"\n{tf}");
        assert!(TopicMap::parse(&both).unwrap_err().contains("exactly one"));
        let typo = tf.replace("joint_states", "joint_state");
        assert!(TopicMap::parse(&typo).unwrap_err().contains("joint_state"));
        let twice = tf.replace("/joints", "/ft");
        assert!(TopicMap::parse(&twice).unwrap_err().contains("two roles"));
        assert!(
            TopicMap::from_argument("no-such-preset")
                .unwrap_err()
                .contains("franka")
        );
    }
}
