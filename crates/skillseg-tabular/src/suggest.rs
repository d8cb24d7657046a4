//! Guessing a column map from a file's header names and values (`inspect --suggest-columns`).
//!
//! Names are split into lower-case words (`field.wrench.force.x` -> `field wrench force x`,
//! `actual_TCP_pose_0` -> `actual tcp pose 0`, `Fx` -> `fx`), words that say nothing about the
//! channel (`field`, `actual`, `tcp`, ...) are dropped, and the rest is matched against the
//! ways loggers name each channel. Units come from name suffixes (`x_mm`, `time_ns`) and from
//! the values (the time step, the reach of the positions). The result is for the user to check.

use crate::map::{ColumnMap, ColumnRef, ForceFrame, LengthUnit, Orientation, TimeUnit};
use crate::table::{ColumnData, Table};
use std::collections::BTreeMap;

/// Words that carry no channel: prefixes of loggers and frames.
const NOISE: [&str; 14] = [
    "field",
    "actual",
    "measured",
    "ee",
    "eef",
    "tcp",
    "robot",
    "header",
    "sensor",
    "ft",
    "wrench",
    "cartesian",
    "current",
    "data",
];

/// Words of names that are commands, not measurements: never suggested.
const COMMANDS: [&str; 5] = ["target", "desired", "cmd", "command", "setpoint"];

/// What a header name was recognised as.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Role {
    Time,
    Position(usize),
    /// Quaternion component: 0 = w, 1..=3 = x, y, z.
    Quaternion(usize),
    /// Three-angle orientation component, with its kind.
    Angles(usize, Orientation),
    Force(usize),
    Torque(usize),
    GripperWidth,
    GripperState,
    Label,
}

/// A header name's words, with a unit suffix taken off.
struct Words {
    words: Vec<String>,
    unit: Option<String>,
    base_frame: bool,
}

fn words(name: &str) -> Words {
    let mut words: Vec<String> = Vec::new();
    let mut current = String::new();
    let mut previous_lower = false;
    for c in name.chars() {
        if !c.is_ascii_alphanumeric() {
            words.extend((!current.is_empty()).then(|| std::mem::take(&mut current)));
            previous_lower = false;
            continue;
        }
        // camelCase splits: `forceX` -> `force x`; `TCP` stays one word.
        if c.is_ascii_uppercase() && previous_lower {
            words.push(std::mem::take(&mut current));
        }
        previous_lower = c.is_ascii_lowercase() || c.is_ascii_digit();
        current.push(c.to_ascii_lowercase());
    }
    words.extend((!current.is_empty()).then_some(current));
    let unit = match words.last().map(String::as_str) {
        Some("mm" | "m" | "ns" | "ms" | "us" | "s" | "sec" | "deg" | "rad") if words.len() > 1 => {
            words.pop()
        }
        _ => None,
    };
    let base_frame = words.iter().any(|word| word == "base");
    words.retain(|word| word != "base");
    Words {
        words,
        unit,
        base_frame,
    }
}

fn axis(word: &str) -> Option<usize> {
    match word {
        "x" | "0" => Some(0),
        "y" | "1" => Some(1),
        "z" | "2" => Some(2),
        _ => None,
    }
}

/// Splits a two-letter word like `fx` or `qw` into its kind letter and axis letter.
fn letter_axis(word: &str) -> Option<(&str, &str)> {
    (word.len() == 2 && word.is_ascii()).then(|| word.split_at(1))
}

fn role(name: &str) -> Option<Role> {
    let Words { words, unit, .. } = words(name);
    if words.iter().any(|word| COMMANDS.contains(&word.as_str())) {
        return None;
    }
    let has = |wanted: &[&str]| words.iter().any(|word| wanted.contains(&word.as_str()));
    if has(&["gripper", "finger", "fingers", "width"]) {
        return Some(if has(&["state", "status"]) {
            Role::GripperState
        } else {
            Role::GripperWidth
        });
    }
    let all: Vec<&str> = words.iter().map(String::as_str).collect();
    match all.as_slice() {
        ["label" | "labels" | "skill"] => return Some(Role::Label),
        ["time" | "t" | "timestamp" | "timestamps" | "stamp" | "sec" | "secs"]
        | ["time", "stamp"]
        | ["header", "stamp"]
        | ["field", "header", "stamp"] => return Some(Role::Time),
        _ => {}
    }
    let meaningful: Vec<&str> = all
        .iter()
        .copied()
        .filter(|word| !NOISE.contains(word))
        .collect();
    let degrees = unit.as_deref() == Some("deg");
    let angles = if degrees {
        Orientation::RpyDeg
    } else {
        Orientation::RpyRad
    };
    match meaningful.as_slice() {
        ["roll"] => Some(Role::Angles(0, angles)),
        ["pitch"] => Some(Role::Angles(1, angles)),
        ["yaw"] => Some(Role::Angles(2, angles)),
        // UR's RTDE: the pose is x, y, z, then the rotation vector; the force vector is the
        // force, then the torque.
        ["pose", digit] => match digit.parse::<usize>().ok()? {
            index @ 0..=2 => Some(Role::Position(index)),
            index @ 3..=5 => Some(Role::Angles(index - 3, Orientation::Rotvec)),
            _ => None,
        },
        ["force", digit] if matches!(digit.parse::<usize>(), Ok(3..=5)) => {
            Some(Role::Torque(digit.parse::<usize>().ok()? - 3))
        }
        [single] => {
            if let Some(index) = axis(single).filter(|_| single.len() == 1 && *single != "0") {
                return Some(Role::Position(index));
            }
            let (kind, axis_letter) = letter_axis(single)?;
            kind_role(kind, axis_letter)
        }
        [.., kind, axis_word] => {
            // `pose position x`: the word before the axis names the channel.
            kind_role(kind, axis_word)
        }
        _ => None,
    }
}

fn kind_role(kind: &str, axis_word: &str) -> Option<Role> {
    let quaternion_component = match axis_word {
        "w" => Some(0),
        "x" => Some(1),
        "y" => Some(2),
        "z" => Some(3),
        _ => None,
    };
    match kind {
        "p" | "pos" | "position" | "translation" | "trans" | "location" | "pose" => {
            axis(axis_word).map(Role::Position)
        }
        "q" | "quat" | "quaternion" | "orientation" | "ori" | "orient" | "rotation" => {
            quaternion_component.map(Role::Quaternion)
        }
        "r" | "rot" | "rotvec" => {
            axis(axis_word).map(|index| Role::Angles(index, Orientation::Rotvec))
        }
        "f" | "force" => axis(axis_word).map(Role::Force),
        "t" | "tau" | "torque" | "m" | "moment" => axis(axis_word).map(Role::Torque),
        _ => None,
    }
}

/// A guessed map, what it is based on and what it could not find.
#[derive(Clone, Debug, PartialEq)]
pub struct Suggestion {
    /// The map.
    pub map: ColumnMap,
    /// Required channels no column was found for.
    pub missing: Vec<&'static str>,
    /// Why a unit or convention was chosen, for the comments of the printed map.
    pub notes: Vec<String>,
}

impl Suggestion {
    /// The map as TOML with comments: what to check and what is missing.
    pub fn render(&self) -> String {
        let mut out = String::from(
            "# Column map guessed by `skillseg inspect --suggest-columns`: check every line.\n",
        );
        for note in &self.notes {
            out += &format!("# {note}\n");
        }
        if !self.missing.is_empty() {
            out += &format!(
                "# NOT FOUND (map these by hand): {}\n",
                self.missing.join(", ")
            );
        }
        out += &self.map.to_toml();
        out
    }
}

/// Guesses a map from header names alone; [`refine_units`] then checks the values.
pub fn suggest_from_names(names: &[String]) -> Suggestion {
    let mut found: BTreeMap<&'static str, String> = BTreeMap::new();
    let mut quaternion: [Option<(usize, &String)>; 4] = [None; 4];
    let mut angles: [Option<&String>; 3] = [None; 3];
    let mut angle_kind = None;
    let mut map = ColumnMap::default();
    let mut notes = Vec::new();
    for (position, name) in names.iter().enumerate() {
        let Some(role) = role(name) else { continue };
        let Words {
            unit, base_frame, ..
        } = words(name);
        let channel: &'static str = match role {
            Role::Time => "time",
            Role::Position(index) => ["pos_x", "pos_y", "pos_z"][index],
            Role::Quaternion(index) => {
                quaternion[index].get_or_insert((position, name));
                continue;
            }
            Role::Angles(index, kind) => {
                if angle_kind.is_none_or(|known| known == kind) && angles[index].is_none() {
                    angles[index] = Some(name);
                    angle_kind = Some(kind);
                }
                continue;
            }
            Role::Force(index) => ["force_x", "force_y", "force_z"][index],
            Role::Torque(index) => ["torque_x", "torque_y", "torque_z"][index],
            Role::GripperWidth => "gripper_width",
            Role::GripperState => "gripper_state",
            Role::Label => "label",
        };
        if found.contains_key(channel) {
            continue;
        }
        match (channel, unit.as_deref()) {
            ("time", Some(unit @ ("ns" | "ms" | "us" | "s"))) => {
                map.units.time = match unit {
                    "ns" => TimeUnit::Ns,
                    "ms" => TimeUnit::Ms,
                    "us" => TimeUnit::Us,
                    _ => TimeUnit::S,
                };
            }
            ("pos_x" | "pos_y" | "pos_z", Some("mm")) => map.units.position = LengthUnit::Mm,
            ("gripper_width", Some("mm")) => map.units.gripper_width = LengthUnit::Mm,
            _ => {}
        }
        if base_frame && channel.starts_with("force") {
            map.units.force_frame = ForceFrame::Base;
        }
        if name.to_ascii_lowercase().starts_with("actual_tcp_force") && channel == "force_x" {
            map.units.force_frame = ForceFrame::Base;
            notes.push(
                "UR RTDE's actual_TCP_force is in the base frame: force_frame = \"base\"".into(),
            );
        }
        found.insert(channel, name.clone());
    }
    for (channel, column) in &found {
        map.columns
            .insert((*channel).to_owned(), ColumnRef::One(column.clone()));
    }
    let mut missing: Vec<&'static str> = ["time", "pos_x", "pos_y", "pos_z"]
        .into_iter()
        .chain([
            "force_x", "force_y", "force_z", "torque_x", "torque_y", "torque_z",
        ])
        .filter(|channel| !found.contains_key(channel))
        .collect();
    if let [Some(w), Some(x), Some(y), Some(z)] = quaternion {
        // Listed in the file's order, so the map reads like the file.
        let (list, kind) = if w.0 < x.0 {
            ([w.1, x.1, y.1, z.1], Orientation::QuatWxyz)
        } else {
            ([x.1, y.1, z.1, w.1], Orientation::QuatXyzw)
        };
        map.units.orientation = kind;
        map.columns.insert(
            "orientation".into(),
            ColumnRef::Many(list.iter().map(|name| (*name).clone()).collect()),
        );
    } else if let ([Some(a), Some(b), Some(c)], Some(kind)) = (angles, angle_kind) {
        map.units.orientation = kind;
        map.columns.insert(
            "orientation".into(),
            ColumnRef::Many(vec![a.clone(), b.clone(), c.clone()]),
        );
    } else {
        missing.push("orientation");
    }
    if !found.contains_key("gripper_width") && !found.contains_key("gripper_state") {
        notes.push("no gripper column found: no gripper skills will be recognised".into());
    } else if !found.contains_key("gripper_state") {
        notes.push("no gripper state column: it is derived from the width".into());
    }
    if map.units.force_frame == ForceFrame::Sensor && !missing.contains(&"force_x") {
        notes.push(
            "force_frame = \"sensor\" assumed: set \"base\" if the wrench is in the robot base frame"
                .into(),
        );
    }
    Suggestion {
        map,
        missing,
        notes,
    }
}

/// Sets the units the values point to: the time unit from the median step, millimetres from
/// positions or widths too large for metres, degrees from angles beyond a turn. `table` holds
/// the columns the suggestion names (others may be unread).
pub fn refine_units(suggestion: &mut Suggestion, table: &Table) {
    let column = |name: &str| -> Option<&[f64]> {
        let index = table.names.iter().position(|n| n == name)?;
        match &table.columns[index] {
            ColumnData::Numbers(values) if !values.is_empty() => Some(values),
            _ => None,
        }
    };
    let single = |map: &ColumnMap, channel: &str| match map.columns.get(channel) {
        Some(ColumnRef::One(name)) => Some(name.clone()),
        _ => None,
    };
    let map = &mut suggestion.map;
    if let Some(times) = single(map, "time").as_deref().and_then(column) {
        let mut steps: Vec<f64> = times.windows(2).map(|pair| pair[1] - pair[0]).collect();
        steps.sort_by(f64::total_cmp);
        if let Some(&median) = steps.get(steps.len() / 2)
            && let Some(unit) = TimeUnit::ALL
                .into_iter()
                .find(|unit| (2e-4..=0.1).contains(&(median * unit.seconds())))
        {
            if unit != map.units.time {
                suggestion.notes.push(format!(
                    "time = \"{}\": the median time step is {median}",
                    unit.name()
                ));
            }
            map.units.time = unit;
        }
    }
    let largest = |values: &[f64]| values.iter().fold(0.0f64, |max, v| max.max(v.abs()));
    let reach = ["pos_x", "pos_y", "pos_z"]
        .iter()
        .filter_map(|channel| single(map, channel))
        .filter_map(|name| column(&name).map(largest))
        .fold(0.0, f64::max);
    if reach > 20.0 && map.units.position == LengthUnit::M {
        map.units.position = LengthUnit::Mm;
        suggestion
            .notes
            .push(format!("position = \"mm\": positions reach {reach}"));
    }
    if let Some(widest) = single(map, "gripper_width")
        .as_deref()
        .and_then(column)
        .map(largest)
        && widest > 0.5
        && map.units.gripper_width == LengthUnit::M
    {
        map.units.gripper_width = LengthUnit::Mm;
        suggestion
            .notes
            .push(format!("gripper_width = \"mm\": widths reach {widest}"));
    }
    if map.units.orientation == Orientation::RpyRad
        && let Some(ColumnRef::Many(list)) = map.columns.get("orientation")
    {
        let largest_angle = list
            .iter()
            .filter_map(|name| column(name).map(largest))
            .fold(0.0, f64::max);
        if largest_angle > std::f64::consts::TAU {
            map.units.orientation = Orientation::RpyDeg;
            suggestion.notes.push(format!(
                "orientation = \"rpy_deg\": angles reach {largest_angle}"
            ));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn suggest(header: &str) -> Suggestion {
        let names: Vec<String> = header.split(',').map(str::to_owned).collect();
        suggest_from_names(&names)
    }

    fn column(suggestion: &Suggestion, channel: &str) -> String {
        match suggestion.map.columns.get(channel) {
            Some(ColumnRef::One(name)) => name.clone(),
            Some(ColumnRef::Many(list)) => list.join(","),
            None => panic!("{channel} not suggested: {:?}", suggestion.map),
        }
    }

    #[test]
    fn ros_bag2csv_headers_are_recognised() {
        let suggestion = suggest(
            "%time,field.header.seq,field.header.stamp,field.header.frame_id,\
             field.pose.position.x,field.pose.position.y,field.pose.position.z,\
             field.pose.orientation.x,field.pose.orientation.y,field.pose.orientation.z,\
             field.pose.orientation.w,field.wrench.force.x,field.wrench.force.y,\
             field.wrench.force.z,field.wrench.torque.x,field.wrench.torque.y,\
             field.wrench.torque.z",
        );
        assert!(suggestion.missing.is_empty(), "{:?}", suggestion.missing);
        assert_eq!(column(&suggestion, "time"), "%time");
        assert_eq!(column(&suggestion, "pos_y"), "field.pose.position.y");
        assert_eq!(column(&suggestion, "force_z"), "field.wrench.force.z");
        assert_eq!(column(&suggestion, "torque_x"), "field.wrench.torque.x");
        assert_eq!(
            column(&suggestion, "orientation"),
            "field.pose.orientation.x,field.pose.orientation.y,field.pose.orientation.z,\
             field.pose.orientation.w"
        );
        assert_eq!(suggestion.map.units.orientation, Orientation::QuatXyzw);
        assert!(!suggestion.map.columns.contains_key("gripper_width"));
    }

    #[test]
    fn ur_rtde_headers_are_recognised() {
        let mut header = vec!["timestamp".to_owned()];
        for prefix in ["target_TCP_pose", "actual_TCP_pose", "actual_TCP_force"] {
            header.extend((0..6).map(|i| format!("{prefix}_{i}")));
        }
        header.push("actual_q_0".into());
        let suggestion = suggest_from_names(&header);
        assert!(suggestion.missing.is_empty(), "{:?}", suggestion.missing);
        assert_eq!(column(&suggestion, "pos_x"), "actual_TCP_pose_0");
        assert_eq!(column(&suggestion, "pos_z"), "actual_TCP_pose_2");
        assert_eq!(
            column(&suggestion, "orientation"),
            "actual_TCP_pose_3,actual_TCP_pose_4,actual_TCP_pose_5"
        );
        assert_eq!(suggestion.map.units.orientation, Orientation::Rotvec);
        assert_eq!(column(&suggestion, "force_x"), "actual_TCP_force_0");
        assert_eq!(column(&suggestion, "torque_z"), "actual_TCP_force_5");
        assert_eq!(suggestion.map.units.force_frame, ForceFrame::Base);
    }

    #[test]
    fn short_and_suffixed_names_are_recognised() {
        let suggestion = suggest(
            "timestamp_ns,x_mm,y_mm,z_mm,qw,qx,qy,qz,Fx,Fy,Fz,Tx,Ty,Tz,gripper_width_mm,joint_1",
        );
        assert!(suggestion.missing.is_empty(), "{:?}", suggestion.missing);
        assert_eq!(suggestion.map.units.time, TimeUnit::Ns);
        assert_eq!(suggestion.map.units.position, LengthUnit::Mm);
        assert_eq!(suggestion.map.units.gripper_width, LengthUnit::Mm);
        assert_eq!(suggestion.map.units.orientation, Orientation::QuatWxyz);
        assert_eq!(column(&suggestion, "force_y"), "Fy");
        assert_eq!(column(&suggestion, "torque_z"), "Tz");
        let suggestion = suggest("time,wrench_force_x,force.y,forceZ,roll_deg,pitch_deg,yaw_deg");
        assert_eq!(column(&suggestion, "force_x"), "wrench_force_x");
        assert_eq!(column(&suggestion, "force_y"), "force.y");
        assert_eq!(column(&suggestion, "force_z"), "forceZ");
        assert_eq!(suggestion.map.units.orientation, Orientation::RpyDeg);
        assert!(suggestion.missing.contains(&"pos_x"));
        assert!(suggestion.render().contains("NOT FOUND"));
    }

    #[test]
    fn the_suggestion_reads_back_as_a_map() {
        let suggestion = suggest("t,px,py,pz,qx,qy,qz,qw,fx,fy,fz,mx,my,mz,gripper_state");
        let text = suggestion.render();
        assert_eq!(ColumnMap::from_toml(&text).unwrap(), suggestion.map);
    }
}
