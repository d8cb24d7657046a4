//! The column map: which column of a file holds which channel of a demonstration, and in
//! which unit and convention (`--columns MAP.toml`).

use serde::{Deserialize, Serialize};
use skillseg_core::GripperThresholds;
use skillseg_io::{COLUMNS, LABEL_COLUMN};
use std::collections::BTreeMap;
use std::path::Path;

/// A column map as written in a `MAP.toml` file.
///
/// Every channel not named in `[columns]` is looked for under its CSV v1 name, so the empty map
/// reads CSV v1 columns in any order.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ColumnMap {
    /// Our channel (a CSV v1 column name, or a group: `position`, `orientation`, `force`,
    /// `torque`) = the file's column name, or a list of them for a group.
    #[serde(default)]
    pub columns: BTreeMap<String, ColumnRef>,
    /// Units and conventions of the file's values.
    #[serde(default)]
    pub units: Units,
    /// Thresholds of the gripper state derived from the width, when the file has no state.
    #[serde(default, skip_serializing_if = "is_default")]
    pub derive_gripper: GripperThresholds,
}

fn is_default(thresholds: &GripperThresholds) -> bool {
    *thresholds == GripperThresholds::default()
}

/// The file's name for a channel: one column, or the columns of a group in order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ColumnRef {
    /// One column.
    One(String),
    /// Several columns, e.g. `position = ["x", "y", "z"]`.
    Many(Vec<String>),
}

/// Units and conventions of a file's values; the defaults are those of CSV v1.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Units {
    /// Unit of `time`. Absolute stamps are fine: the first sample is the origin.
    pub time: TimeUnit,
    /// Unit of the position.
    pub position: LengthUnit,
    /// How the orientation is written.
    pub orientation: Orientation,
    /// The frame the force and torque are given in.
    pub force_frame: ForceFrame,
    /// Unit of the gripper width.
    pub gripper_width: LengthUnit,
}

/// Unit of time stamps.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TimeUnit {
    /// Seconds.
    #[default]
    S,
    /// Milliseconds.
    Ms,
    /// Microseconds.
    Us,
    /// Nanoseconds.
    Ns,
}

impl TimeUnit {
    /// Every unit, coarsest first.
    pub const ALL: [TimeUnit; 4] = [TimeUnit::S, TimeUnit::Ms, TimeUnit::Us, TimeUnit::Ns];

    /// Seconds per unit.
    pub fn seconds(self) -> f64 {
        match self {
            TimeUnit::S => 1.0,
            TimeUnit::Ms => 1e-3,
            TimeUnit::Us => 1e-6,
            TimeUnit::Ns => 1e-9,
        }
    }

    /// The name in a map file.
    pub fn name(self) -> &'static str {
        match self {
            TimeUnit::S => "s",
            TimeUnit::Ms => "ms",
            TimeUnit::Us => "us",
            TimeUnit::Ns => "ns",
        }
    }
}

/// Unit of a length.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LengthUnit {
    /// Metres.
    #[default]
    M,
    /// Millimetres.
    Mm,
}

impl LengthUnit {
    /// Metres per unit.
    pub fn metres(self) -> f64 {
        match self {
            LengthUnit::M => 1.0,
            LengthUnit::Mm => 1e-3,
        }
    }
}

/// How an orientation is written.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Orientation {
    /// Unit quaternion, scalar first (CSV v1).
    #[default]
    QuatWxyz,
    /// Unit quaternion, scalar last (ROS, Eigen's coefficient order, scipy).
    QuatXyzw,
    /// Roll, pitch, yaw in radians: rotations about the fixed x, y, z axes, in that order.
    RpyRad,
    /// Roll, pitch, yaw in degrees.
    RpyDeg,
    /// Rotation vector (axis times angle in radians), as UR's RTDE reports it.
    Rotvec,
}

impl Orientation {
    /// How many columns the orientation takes.
    pub fn width(self) -> usize {
        match self {
            Orientation::QuatWxyz | Orientation::QuatXyzw => 4,
            _ => 3,
        }
    }

    /// The name in a map file.
    pub fn name(self) -> &'static str {
        match self {
            Orientation::QuatWxyz => "quat_wxyz",
            Orientation::QuatXyzw => "quat_xyzw",
            Orientation::RpyRad => "rpy_rad",
            Orientation::RpyDeg => "rpy_deg",
            Orientation::Rotvec => "rotvec",
        }
    }
}

/// The frame force and torque are given in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ForceFrame {
    /// The wrist sensor's frame, as the sensor reports it (CSV v1).
    #[default]
    Sensor,
    /// The robot base frame (e.g. UR's `actual_TCP_force`); rotated into the sensor frame with
    /// the orientation.
    Base,
}

/// The map keys that name groups of columns, with their members in CSV v1 order.
const GROUPS: [(&str, &[&str]); 4] = [
    ("position", &["pos_x", "pos_y", "pos_z"]),
    ("orientation", &["quat_w", "quat_x", "quat_y", "quat_z"]),
    ("force", &["force_x", "force_y", "force_z"]),
    ("torque", &["torque_x", "torque_y", "torque_z"]),
];

/// Where each channel is in a file: indices into its column names.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// The time column.
    pub time: usize,
    /// Position x, y, z.
    pub position: [usize; 3],
    /// The orientation's columns in the order of [`Plan::orientation_kind`].
    pub orientation: Vec<usize>,
    /// How [`Plan::orientation`] is to be read (a quaternion named by component is `quat_wxyz`).
    pub orientation_kind: Orientation,
    /// Force x, y, z.
    pub force: [usize; 3],
    /// Torque x, y, z.
    pub torque: [usize; 3],
    /// The gripper width, if the file has it.
    pub gripper_width: Option<usize>,
    /// The gripper state, if the file has it.
    pub gripper_state: Option<usize>,
    /// The ground-truth labels, if the file has them.
    pub label: Option<usize>,
    /// The file's columns no channel uses, in file order.
    pub ignored: Vec<String>,
}

impl Plan {
    /// Every column the plan reads as numbers (all but the label).
    pub fn numeric_columns(&self) -> Vec<usize> {
        let mut columns = vec![self.time];
        columns.extend(self.position);
        columns.extend(&self.orientation);
        columns.extend(self.force);
        columns.extend(self.torque);
        columns.extend(self.gripper_width);
        columns.extend(self.gripper_state);
        columns
    }
}

impl ColumnMap {
    /// Reads a map file; the error names the file and what is wrong in it.
    pub fn from_file(path: &Path) -> Result<ColumnMap, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|err| format!("{}: cannot read: {err}", path.display()))?;
        ColumnMap::from_toml(&text).map_err(|err| format!("{}: {err}", path.display()))
    }

    /// Parses a map; checks every key of `[columns]` and the gripper thresholds.
    pub fn from_toml(text: &str) -> Result<ColumnMap, String> {
        let map: ColumnMap = toml::from_str(text).map_err(|err| err.to_string())?;
        map.check()?;
        Ok(map)
    }

    /// The map as TOML, as a user would write it.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a column map is plain TOML")
    }

    /// Checks the keys of `[columns]`: known channels, a list only for a group, of the right
    /// length, and no channel both in a group and alone.
    pub fn check(&self) -> Result<(), String> {
        for (key, value) in &self.columns {
            let group = GROUPS.iter().find(|(name, _)| name == key);
            match (group, value) {
                (Some((name, members)), ColumnRef::Many(list)) => {
                    let expected = if *name == "orientation" {
                        self.units.orientation.width()
                    } else {
                        members.len()
                    };
                    if list.len() != expected {
                        return Err(format!(
                            "[columns] {name} lists {} column(s); it needs {expected}{}",
                            list.len(),
                            if *name == "orientation" {
                                format!(" for orientation = \"{}\"", self.units.orientation.name())
                            } else {
                                String::new()
                            }
                        ));
                    }
                    if let Some(member) = members.iter().find(|m| self.columns.contains_key(**m)) {
                        return Err(format!(
                            "[columns] names `{member}` both alone and in `{name}`"
                        ));
                    }
                }
                (Some((name, _)), ColumnRef::One(_)) => {
                    return Err(format!("[columns] {name} must be a list of column names"));
                }
                (None, ColumnRef::One(_)) if is_channel(key) => {}
                (None, ColumnRef::Many(_)) if is_channel(key) => {
                    return Err(format!("[columns] {key} names one column, not a list"));
                }
                (None, _) => {
                    return Err(format!(
                        "[columns] unknown channel `{key}` (channels: {}, {LABEL_COLUMN}; \
                         groups: position, orientation, force, torque)",
                        COLUMNS.join(", ")
                    ));
                }
            }
        }
        if self.units.orientation.width() == 3
            && ["quat_w", "quat_x", "quat_y", "quat_z"]
                .iter()
                .any(|key| self.columns.contains_key(*key))
        {
            return Err(format!(
                "[columns] names quaternion components, but orientation = \"{}\" needs \
                 `orientation = [three columns]`",
                self.units.orientation.name()
            ));
        }
        self.derive_gripper
            .check()
            .map_err(|why| format!("[derive_gripper] {why}"))
    }

    /// The file's name for one channel: as mapped, else its CSV v1 name.
    fn single(&self, channel: &str) -> String {
        match self.columns.get(channel) {
            Some(ColumnRef::One(name)) => name.clone(),
            _ => channel.to_owned(),
        }
    }

    /// The file's names for a group's members, in the group's order.
    fn group(&self, group: &str) -> Vec<(String, String)> {
        let (_, members) = GROUPS
            .iter()
            .find(|(name, _)| *name == group)
            .expect("a known group");
        match self.columns.get(group) {
            Some(ColumnRef::Many(list)) => list
                .iter()
                .enumerate()
                .map(|(index, name)| (format!("{group}[{index}]"), name.clone()))
                .collect(),
            _ => members
                .iter()
                .map(|member| ((*member).to_owned(), self.single(member)))
                .collect(),
        }
    }

    /// Finds every channel among a file's column names.
    ///
    /// A missing required channel is an error naming it and the column looked for; the
    /// gripper width and state and the label are optional.
    pub fn resolve(&self, names: &[String]) -> Result<Plan, String> {
        let find = |channel: &str, column: &str| -> Result<usize, String> {
            names.iter().position(|name| name == column).ok_or_else(|| {
                if channel == column {
                    format!(
                        "missing column `{column}` (map another column to it in the \
                         --columns map: [columns] {channel} = \"NAME\")"
                    )
                } else {
                    format!("missing column `{column}` (mapped to {channel})")
                }
            })
        };
        let optional = |channel: &str| -> Result<Option<usize>, String> {
            match self.columns.get(channel) {
                Some(_) => find(channel, &self.single(channel)).map(Some),
                None => Ok(names.iter().position(|name| name == channel)),
            }
        };
        let triple = |group: &str| -> Result<[usize; 3], String> {
            let found = self
                .group(group)
                .iter()
                .map(|(channel, column)| find(channel, column))
                .collect::<Result<Vec<_>, _>>()?;
            Ok([found[0], found[1], found[2]])
        };
        let time = find("time", &self.single("time"))?;
        let position = triple("position")?;
        let listed = matches!(self.columns.get("orientation"), Some(ColumnRef::Many(_)));
        let orientation = self
            .group("orientation")
            .iter()
            .map(|(channel, column)| find(channel, column))
            .collect::<Result<Vec<_>, _>>()?;
        // Named component by component, a quaternion is in w, x, y, z order whatever the map says.
        let orientation_kind = match (listed, self.units.orientation) {
            (false, _) => Orientation::QuatWxyz,
            (true, kind) => kind,
        };
        let force = triple("force")?;
        let torque = triple("torque")?;
        let gripper_width = optional("gripper_width")?;
        let gripper_state = optional("gripper_state")?;
        let label = optional(LABEL_COLUMN)?;
        let mut plan = Plan {
            time,
            position,
            orientation,
            orientation_kind,
            force,
            torque,
            gripper_width,
            gripper_state,
            label,
            ignored: Vec::new(),
        };
        let mut used = plan.numeric_columns();
        used.extend(plan.label);
        let mut seen = std::collections::BTreeSet::new();
        if let Some(&twice) = used.iter().find(|&&index| !seen.insert(index)) {
            return Err(format!(
                "column `{}` is mapped to two channels",
                names[twice]
            ));
        }
        plan.ignored = names
            .iter()
            .enumerate()
            .filter(|(index, _)| !seen.contains(index))
            .map(|(_, name)| name.clone())
            .collect();
        Ok(plan)
    }
}

fn is_channel(key: &str) -> bool {
    COLUMNS.contains(&key) || key == LABEL_COLUMN
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(list: &str) -> Vec<String> {
        list.split(',').map(str::to_owned).collect()
    }

    #[test]
    fn the_empty_map_finds_csv_v1_columns_in_any_order() {
        let mut header = names(skillseg_io::HEADER);
        header.reverse();
        header.push("joint_1".into());
        let plan = ColumnMap::default().resolve(&header).unwrap();
        assert_eq!(header[plan.time], "time");
        assert_eq!(header[plan.orientation[0]], "quat_w");
        assert_eq!(plan.ignored, ["joint_1"]);
        assert_eq!(plan.label, None);
    }

    #[test]
    fn a_missing_column_is_named() {
        let header = names("time,pos_x,pos_y");
        let why = ColumnMap::default().resolve(&header).unwrap_err();
        assert!(why.contains("missing column `pos_z`"), "{why}");
        let map = ColumnMap::from_toml("[columns]\ntime = \"stamp\"\n").unwrap();
        let why = map.resolve(&header).unwrap_err();
        assert!(why.contains("`stamp` (mapped to time)"), "{why}");
    }

    #[test]
    fn groups_and_units_parse_and_bad_keys_are_refused() {
        let map = ColumnMap::from_toml(
            "[columns]\norientation = [\"qx\", \"qy\", \"qz\", \"qw\"]\n\
             [units]\norientation = \"quat_xyzw\"\ntime = \"ns\"\n",
        )
        .unwrap();
        assert_eq!(map.units.time, TimeUnit::Ns);
        let mut header = names(skillseg_io::HEADER);
        header.extend(["qx", "qy", "qz", "qw"].map(String::from));
        let plan = map.resolve(&header).unwrap();
        assert_eq!(plan.orientation_kind, Orientation::QuatXyzw);
        assert_eq!(header[plan.orientation[3]], "qw");
        assert!(plan.ignored.contains(&"quat_w".to_owned()));

        for (text, expected) in [
            ("[columns]\nfx = \"a\"\n", "unknown channel `fx`"),
            ("[columns]\nposition = \"a\"\n", "must be a list"),
            ("[columns]\nposition = [\"a\"]\n", "needs 3"),
            ("[units]\ntime = \"min\"\n", "unknown variant"),
            (
                "[columns]\nquat_w = \"a\"\n[units]\norientation = \"rotvec\"\n",
                "needs `orientation = [three columns]`",
            ),
        ] {
            let why = ColumnMap::from_toml(text).unwrap_err();
            assert!(why.contains(expected), "{text}: {why}");
        }
    }

    #[test]
    fn a_map_prints_as_toml_that_reads_back() {
        let map = ColumnMap::from_toml(
            "[columns]\ntime = \"stamp\"\nforce = [\"a\", \"b\", \"c\"]\n[units]\nposition = \"mm\"\n",
        )
        .unwrap();
        assert_eq!(ColumnMap::from_toml(&map.to_toml()).unwrap(), map);
    }
}
