//! Reading a bag into a demonstration: every topic resampled onto the wrench's header stamps.
//!
//! Position and gripper width are interpolated linearly, orientation by slerp, the gripper
//! state and the label are held from their last message. Header stamps are used, not receive
//! times, except for `std_msgs` Int8 and String, which have no header: their receive times are
//! moved onto the header clock by the median delay between the wrench's stamps and its receive
//! times.

use crate::error::BagError;
use crate::interpolate;
use crate::messages::{self, INT8, JOINT_STATE, POSE_STAMPED, STRING, TF_MESSAGE, WRENCH_STAMPED};
use crate::storage::{self, RawMessage, StorageSummary};
use crate::tf::{self, TfTree};
use crate::topics::TopicMap;
use serde::Serialize;
use skillseg_core::nalgebra::{UnitQuaternion, Vector3};
use skillseg_core::{DemoMeta, Demonstration, GripperState, Sample, Skill, derive_gripper_states};
use std::path::{Path, PathBuf};

/// How far from unit length a recorded quaternion may be (as in CSV v1).
const QUATERNION_TOLERANCE: f64 = 0.01;

/// Gaps listed one by one per topic; the rest are counted.
const GAPS_LISTED: usize = 3;

/// A demonstration read from a bag, with what was found on the way.
#[derive(Clone, Debug)]
pub struct BagDemonstration {
    /// The samples (times from the first wrench stamp) and labels.
    pub demonstration: Demonstration,
    /// Rates, gaps and warnings.
    pub report: BagReport,
}

/// Where the gripper state came from.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GripperStateSource {
    /// The `std_msgs/msg/Int8` topic named.
    Topic(String),
    /// Derived from the width with the map's thresholds.
    DerivedFromWidth,
}

/// Messages, rate and gaps of one topic (or one dynamic link of a tf chain).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TopicStats {
    /// What it is used for: `wrench`, `pose`, `tf`, `gripper joints`, `gripper state`, `label`.
    pub role: &'static str,
    /// The topic (for tf, `TOPIC parent -> child`).
    pub topic: String,
    /// Messages used.
    pub messages: usize,
    /// First and last stamp, seconds from the first wrench stamp.
    pub first_s: f64,
    /// See `first_s`.
    pub last_s: f64,
    /// Median time between messages, if there are two or more.
    pub median_period_s: Option<f64>,
    /// Longest time between two messages.
    pub largest_gap_s: Option<f64>,
}

/// What reading a bag found besides the samples; the CLI prints the warnings.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BagReport {
    /// The bag as given.
    pub path: PathBuf,
    /// Its storage files.
    pub files: Vec<PathBuf>,
    /// The first wrench header stamp, ns: time 0 of the demonstration.
    pub origin_stamp_ns: i64,
    /// Median of receive time minus header stamp of the wrench, s: how unstamped topics were
    /// moved onto the header clock.
    pub receive_delay_s: f64,
    /// Every topic used.
    pub topics: Vec<TopicStats>,
    /// Where the gripper state came from.
    pub gripper_state: GripperStateSource,
    /// Whether the demonstration has labels.
    pub labelled: bool,
    /// Gaps, late or missing topics, dropped messages, a cut-off file; about this bag, whose
    /// path they do not repeat.
    pub warnings: Vec<String>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Role {
    Wrench,
    Pose,
    Tf,
    TfStatic,
    Joints,
    State,
    Label,
}

impl Role {
    pub(crate) fn type_name(self) -> &'static str {
        match self {
            Role::Wrench => WRENCH_STAMPED,
            Role::Pose => POSE_STAMPED,
            Role::Tf | Role::TfStatic => TF_MESSAGE,
            Role::Joints => JOINT_STATE,
            Role::State => INT8,
            Role::Label => STRING,
        }
    }

    pub(crate) fn name(self) -> &'static str {
        match self {
            Role::Wrench => "wrench",
            Role::Pose => "pose",
            Role::Tf | Role::TfStatic => "tf",
            Role::Joints => "gripper joints",
            Role::State => "gripper state",
            Role::Label => "label",
        }
    }

    /// Whether a bag without this topic cannot be read.
    fn required(self) -> bool {
        matches!(self, Role::Wrench | Role::Pose | Role::Tf | Role::Joints)
    }
}

pub(crate) struct WrenchMessage {
    pub(crate) stamp: i64,
    pub(crate) receive_delay: i64,
    pub(crate) force: [f64; 3],
    pub(crate) torque: [f64; 3],
}

/// Everything decoded from the bag, before alignment.
#[derive(Default)]
pub(crate) struct Collected {
    /// Messages seen per role (in `roles` order).
    pub(crate) counts: Vec<u64>,
    pub(crate) wrench: Vec<WrenchMessage>,
    pub(crate) pose: Vec<(i64, Vector3<f64>, UnitQuaternion<f64>)>,
    pub(crate) tf: TfTree,
    pub(crate) joints: Vec<(i64, f64)>,
    /// Joint-state messages without the named joints (another publisher on the topic).
    pub(crate) joints_skipped: u64,
    pub(crate) joint_names_seen: Vec<String>,
    pub(crate) state: Vec<(i64, GripperState)>,
    pub(crate) label: Vec<(i64, Skill)>,
}

/// The topics of a map with their roles.
pub(crate) fn roles(map: &TopicMap) -> Vec<(&str, Role)> {
    let mut roles: Vec<(&str, Role)> = vec![(map.wrench.as_str(), Role::Wrench)];
    if let Some(pose) = &map.pose {
        roles.push((pose, Role::Pose));
    }
    if let Some(lookup) = &map.pose_tf {
        roles.push((&lookup.topic, Role::Tf));
        roles.push((&lookup.static_topic, Role::TfStatic));
    }
    roles.push((&map.gripper.joint_states, Role::Joints));
    if let Some(state) = &map.gripper.state {
        roles.push((state, Role::State));
    }
    if let Some(label) = &map.label {
        roles.push((label, Role::Label));
    }
    roles
}

/// Reads a bag (directory, `.mcap` or `.db3`) with a topic map into a demonstration.
pub fn read_bag(path: &Path, map: &TopicMap) -> Result<BagDemonstration, BagError> {
    map.check()
        .map_err(|problem| BagError::file(path, format!("topic map: {problem}")))?;
    let roles = roles(map);
    let mut collected = Collected {
        counts: vec![0; roles.len()],
        ..Collected::default()
    };
    let wanted = |topic: &str| roles.iter().any(|(name, _)| *name == topic);
    let summary = storage::read_messages(path, &wanted, &mut |message| {
        collect(path, map, &roles, &mut collected, message)
    })?;
    check_present(path, &roles, &collected.counts, &summary)?;
    align(path, map, &roles, collected, summary)
}

/// Decodes one message into its role's series.
fn collect(
    path: &Path,
    map: &TopicMap,
    roles: &[(&str, Role)],
    collected: &mut Collected,
    message: RawMessage<'_>,
) -> Result<(), BagError> {
    let Some(slot) = roles.iter().position(|(name, _)| *name == message.topic) else {
        return Ok(());
    };
    let role = roles[slot].1;
    collected.counts[slot] += 1;
    let index = collected.counts[slot];
    let fail = |problem: String| BagError::message(path, message.topic, index, problem);
    if !message.type_name.is_empty() && message.type_name != role.type_name() {
        return Err(BagError::topic(
            path,
            message.topic,
            format!(
                "has type {}, but the {} must be {} (choose topics with --topics MAP.toml)",
                message.type_name,
                role.name(),
                role.type_name()
            ),
        ));
    }
    let decoded = Decoded::read(role, message.data)
        .map_err(|err| fail(format!("cannot decode {}: {err}", role.type_name())))?;
    collected
        .add(map, role, decoded, message.log_time_ns)
        .map_err(fail)
}

/// A message decoded for its role: from CDR bytes in a bag, or from a live subscription.
#[derive(Clone, Debug)]
pub(crate) enum Decoded {
    Wrench(messages::WrenchStamped),
    Pose(messages::PoseStamped),
    Tf(Vec<messages::TransformStamped>),
    Joints(messages::JointState),
    State(i8),
    Label(String),
}

impl Decoded {
    pub(crate) fn read(role: Role, data: &[u8]) -> Result<Decoded, crate::cdr::CdrError> {
        Ok(match role {
            Role::Wrench => Decoded::Wrench(messages::wrench_stamped(data)?),
            Role::Pose => Decoded::Pose(messages::pose_stamped(data)?),
            Role::Tf | Role::TfStatic => Decoded::Tf(messages::tf_message(data)?),
            Role::Joints => Decoded::Joints(messages::joint_state(data)?),
            Role::State => Decoded::State(messages::int8(data)?),
            Role::Label => Decoded::Label(messages::string(data)?),
        })
    }
}

impl Collected {
    /// Checks a decoded message of `role`, received at `log_time_ns`, and adds it to its
    /// series; the error says what is wrong with it.
    pub(crate) fn add(
        &mut self,
        map: &TopicMap,
        role: Role,
        decoded: Decoded,
        log_time_ns: i64,
    ) -> Result<(), String> {
        match decoded {
            Decoded::Wrench(wrench) => self.wrench.push(WrenchMessage {
                stamp: wrench.header.stamp_ns,
                receive_delay: log_time_ns.saturating_sub(wrench.header.stamp_ns),
                force: wrench.force,
                torque: wrench.torque,
            }),
            Decoded::Pose(pose) => {
                let rotation = tf::rotation(pose.orientation_xyzw, QUATERNION_TOLERANCE)?;
                self.pose
                    .push((pose.header.stamp_ns, Vector3::from(pose.position), rotation));
            }
            Decoded::Tf(transforms) => {
                for transform in transforms {
                    self.tf
                        .add(&transform, role == Role::TfStatic, QUATERNION_TOLERANCE)
                        .map_err(|problem| {
                            format!("transform of frame {}: {problem}", transform.child_frame_id)
                        })?;
                }
            }
            Decoded::Joints(joints) => self.add_joints(map, joints),
            Decoded::State(code) => {
                let state = GripperState::from_code(i64::from(code)).map_err(|_| {
                    format!("{code} is not a gripper state (-1 no object, 0 moving, 1 holding)")
                })?;
                self.state.push((log_time_ns, state));
            }
            Decoded::Label(text) => {
                let skill = match text.trim().parse::<Skill>() {
                    Ok(Skill::Contact) | Err(_) => {
                        return Err(format!(
                            "unknown label `{text}` (valid labels: move, press, slide, contour, \
                             peg_in_hole, user, pick, place, open_gripper, close_gripper)"
                        ));
                    }
                    Ok(skill) => skill,
                };
                self.label.push((log_time_ns, skill));
            }
        }
        Ok(())
    }

    /// The gripper width of a joint-state message: the sum of the map's finger joints; a
    /// message without them is counted and its names remembered.
    fn add_joints(&mut self, map: &TopicMap, joints: messages::JointState) {
        let gripper = &map.gripper;
        let sum = if gripper.joints.is_empty() {
            Some(joints.position.iter().sum::<f64>())
        } else {
            gripper
                .joints
                .iter()
                .map(|wanted| {
                    joints
                        .name
                        .iter()
                        .position(|name| name == wanted)
                        .and_then(|at| joints.position.get(at).copied())
                })
                .sum::<Option<f64>>()
        };
        match sum {
            Some(sum) => self.joints.push((
                joints.header.stamp_ns,
                gripper.width_offset + gripper.width_scale * sum,
            )),
            None => {
                self.joints_skipped += 1;
                for name in joints.name {
                    if !self.joint_names_seen.contains(&name) {
                        self.joint_names_seen.push(name);
                    }
                }
            }
        }
    }
}

/// A required topic the bag lacks is an error listing what it has.
fn check_present(
    path: &Path,
    roles: &[(&str, Role)],
    counts: &[u64],
    summary: &StorageSummary,
) -> Result<(), BagError> {
    for ((topic, role), &count) in roles.iter().zip(counts) {
        if count > 0 || !role.required() {
            continue;
        }
        let known = summary.topics.iter().find(|(name, _)| name == topic);
        let problem = match known {
            Some(_) => format!("the {} topic has no messages", role.name()),
            None => {
                let present: Vec<String> = summary
                    .topics
                    .iter()
                    .map(|(name, type_name)| format!("{name} ({type_name})"))
                    .collect();
                format!(
                    "the {} topic ({}) is not in the bag, which has: {}; choose topics with \
                     --topics MAP.toml or a preset (franka, ur-robotiq)",
                    role.name(),
                    role.type_name(),
                    if present.is_empty() {
                        "no topics".into()
                    } else {
                        present.join(", ")
                    }
                )
            }
        };
        return Err(BagError::topic(path, topic, problem));
    }
    Ok(())
}

/// Sorts by stamp and drops repeated stamps, keeping the first; returns how many were dropped.
fn sort_unique<T>(series: &mut Vec<T>, stamp: impl Fn(&T) -> i64) -> usize {
    series.sort_by_key(&stamp);
    let before = series.len();
    series.dedup_by(|later, earlier| stamp(later) == stamp(earlier));
    before - series.len()
}

/// Moves receive times onto the header clock (stable, so messages received together keep
/// their order). Saturating: a corrupt receive time must not overflow.
fn onto_header_clock<T>(series: &mut [(i64, T)], receive_delay: i64) {
    for item in series.iter_mut() {
        item.0 = item.0.saturating_sub(receive_delay);
    }
    series.sort_by_key(|item| item.0);
}

fn seconds(ns: i64) -> f64 {
    ns as f64 * 1e-9
}

fn median(mut values: Vec<i64>) -> Option<i64> {
    if values.is_empty() {
        return None;
    }
    let middle = values.len() / 2;
    Some(*values.select_nth_unstable(middle).1)
}

/// Statistics of a series of stamps, with warnings for gaps and a late start or early end.
struct StatsInput<'a> {
    role: &'static str,
    topic: String,
    stamps: &'a [i64],
    /// Whether messages come at a rate (gaps and lateness mean something).
    periodic: bool,
}

fn topic_stats(
    input: StatsInput<'_>,
    wrench: &[i64],
    gap_periods: f64,
    warnings: &mut Vec<String>,
) -> TopicStats {
    let origin = wrench[0];
    let stamps = input.stamps;
    let steps: Vec<i64> = stamps
        .windows(2)
        .map(|pair| pair[1].saturating_sub(pair[0]))
        .collect();
    let median_period = median(steps.clone());
    let largest = steps.iter().copied().max();
    let topic = &input.topic;
    if input.periodic
        && let Some(period) = median_period.filter(|&period| period > 0)
    {
        let limit = (period as f64 * gap_periods) as i64;
        let gaps: Vec<(usize, i64)> = steps
            .iter()
            .enumerate()
            .filter(|(_, step)| **step > limit)
            .map(|(index, step)| (index, *step))
            .collect();
        for (index, step) in gaps.iter().take(GAPS_LISTED) {
            warnings.push(format!(
                "topic {topic}: no message for {:.3} s after {:.3} s ({:.0} periods)",
                seconds(*step),
                seconds(stamps[*index].saturating_sub(origin)),
                *step as f64 / period as f64
            ));
        }
        if gaps.len() > GAPS_LISTED {
            warnings.push(format!(
                "topic {topic}: {} more gap(s) over {gap_periods} periods",
                gaps.len() - GAPS_LISTED
            ));
        }
        if input.role != "wrench" {
            let late = stamps[0].saturating_sub(wrench[0]);
            if late > limit {
                let held = wrench.partition_point(|&s| s < stamps[0]);
                warnings.push(format!(
                    "topic {topic} starts {:.3} s after the first wrench: the first {held} \
                     sample(s) hold its first value",
                    seconds(late)
                ));
            }
            let early = wrench[wrench.len() - 1].saturating_sub(stamps[stamps.len() - 1]);
            if early > limit {
                let held =
                    wrench.len() - wrench.partition_point(|&s| s <= stamps[stamps.len() - 1]);
                warnings.push(format!(
                    "topic {topic} ends {:.3} s before the last wrench: the last {held} \
                     sample(s) hold its last value",
                    seconds(early)
                ));
            }
        }
    }
    if input.periodic && stamps.len() == 1 && input.role != "wrench" {
        warnings.push(format!(
            "topic {topic} has a single message: its value is held throughout"
        ));
    }
    TopicStats {
        role: input.role,
        topic: input.topic,
        messages: stamps.len(),
        first_s: seconds(stamps[0].saturating_sub(origin)),
        last_s: seconds(stamps[stamps.len() - 1].saturating_sub(origin)),
        median_period_s: median_period.map(seconds),
        largest_gap_s: largest.map(seconds),
    }
}

/// Collects the statistics and warnings of every topic against the wrench stamps.
struct Reporter<'a> {
    wrench: &'a [i64],
    gap_periods: f64,
    topics: Vec<TopicStats>,
    warnings: Vec<String>,
}

impl Reporter<'_> {
    fn add(&mut self, role: &'static str, topic: String, stamps: &[i64], periodic: bool) {
        let input = StatsInput {
            role,
            topic,
            stamps,
            periodic,
        };
        let stats = topic_stats(input, self.wrench, self.gap_periods, &mut self.warnings);
        self.topics.push(stats);
    }
}

fn align(
    path: &Path,
    map: &TopicMap,
    roles: &[(&str, Role)],
    mut collected: Collected,
    summary: StorageSummary,
) -> Result<BagDemonstration, BagError> {
    let mut warnings = summary.warnings.clone();
    let topic_of = |role: Role| {
        roles
            .iter()
            .find(|(_, r)| *r == role)
            .map_or_else(String::new, |(name, _)| (*name).to_owned())
    };

    // The wrench defines the samples.
    let wrench_topic = topic_of(Role::Wrench);
    if collected.wrench.iter().all(|w| w.stamp == 0) {
        return Err(BagError::topic(
            path,
            &wrench_topic,
            "every header stamp is zero: the driver does not stamp its messages, and skillseg \
             needs the stamps to align the topics",
        ));
    }
    let receive_delay =
        median(collected.wrench.iter().map(|w| w.receive_delay).collect()).unwrap_or(0);
    let dropped = sort_unique(&mut collected.wrench, |w| w.stamp);
    if dropped > 0 {
        warnings.push(format!(
            "topic {wrench_topic}: dropped {dropped} message(s) repeating an earlier header stamp"
        ));
    }
    let stamps: Vec<i64> = collected.wrench.iter().map(|w| w.stamp).collect();
    let origin = stamps[0];
    let mut report = Reporter {
        wrench: &stamps,
        gap_periods: map.gap_periods,
        topics: Vec::new(),
        warnings,
    };
    report.add("wrench", wrench_topic, &stamps, true);

    // Pose: a PoseStamped topic or a tf chain.
    let poses: Vec<(Vector3<f64>, UnitQuaternion<f64>)> = if map.pose.is_some() {
        let topic = topic_of(Role::Pose);
        sort_unique(&mut collected.pose, |p| p.0);
        let pose_stamps: Vec<i64> = collected.pose.iter().map(|p| p.0).collect();
        let positions: Vec<Vector3<f64>> = collected.pose.iter().map(|p| p.1).collect();
        let rotations: Vec<UnitQuaternion<f64>> = collected.pose.iter().map(|p| p.2).collect();
        report.add("pose", topic, &pose_stamps, true);
        stamps
            .iter()
            .map(|&s| {
                (
                    interpolate::linear(&pose_stamps, &positions, s),
                    interpolate::slerp(&pose_stamps, &rotations, s),
                )
            })
            .collect()
    } else {
        let lookup = map
            .pose_tf
            .as_ref()
            .ok_or_else(|| BagError::file(path, "topic map: no pose source"))?;
        collected.tf.finish();
        let chain = collected
            .tf
            .chain(&lookup.parent, &lookup.child)
            .map_err(|problem| BagError::topic(path, &lookup.topic, problem))?;
        for (link, link_stamps) in &chain.dynamic {
            report.add("tf", format!("{} {link}", lookup.topic), link_stamps, true);
        }
        stamps
            .iter()
            .map(|&s| {
                let pose = chain.at(s);
                (pose.translation.vector, pose.rotation)
            })
            .collect()
    };

    // Gripper width.
    let joints_topic = topic_of(Role::Joints);
    if collected.joints.is_empty() {
        return Err(BagError::topic(
            path,
            &joints_topic,
            format!(
                "no message has every finger joint named in the map ({}); the messages name: {}",
                map.gripper.joints.join(", "),
                collected.joint_names_seen.join(", ")
            ),
        ));
    }
    if collected.joints_skipped > 0 {
        report.warnings.push(format!(
            "topic {joints_topic}: skipped {} message(s) without the finger joints",
            collected.joints_skipped
        ));
    }
    sort_unique(&mut collected.joints, |j| j.0);
    let joint_stamps: Vec<i64> = collected.joints.iter().map(|j| j.0).collect();
    let joint_widths: Vec<f64> = collected.joints.iter().map(|j| j.1).collect();
    report.add("gripper joints", joints_topic, &joint_stamps, true);
    let widths: Vec<f64> = stamps
        .iter()
        .map(|&s| interpolate::linear_scalar(&joint_stamps, &joint_widths, s))
        .collect();

    // Unstamped topics: receive times moved onto the header clock.
    let times: Vec<f64> = stamps.iter().map(|&s| seconds(s - origin)).collect();
    let (states, gripper_state) = if collected.state.is_empty() {
        if let Some(topic) = &map.gripper.state {
            report.warnings.push(format!(
                "topic {topic} is not in the bag: the gripper state is derived from the width"
            ));
        }
        (
            derive_gripper_states(&times, &widths, &map.gripper.derive),
            GripperStateSource::DerivedFromWidth,
        )
    } else {
        onto_header_clock(&mut collected.state, receive_delay);
        let topic = topic_of(Role::State);
        let state_stamps: Vec<i64> = collected.state.iter().map(|s| s.0).collect();
        let values: Vec<GripperState> = collected.state.iter().map(|s| s.1).collect();
        report.add("gripper state", topic.clone(), &state_stamps, false);
        (
            stamps
                .iter()
                .map(|&s| interpolate::held(&state_stamps, &values, s))
                .collect(),
            GripperStateSource::Topic(topic),
        )
    };

    let labels = if collected.label.is_empty() {
        None
    } else {
        onto_header_clock(&mut collected.label, receive_delay);
        let topic = topic_of(Role::Label);
        let label_stamps: Vec<i64> = collected.label.iter().map(|l| l.0).collect();
        let values: Vec<Skill> = collected.label.iter().map(|l| l.1).collect();
        let before = stamps.partition_point(|&s| s < label_stamps[0]);
        let wrench_period = report.topics[0].median_period_s.unwrap_or(0.0);
        if seconds(label_stamps[0].saturating_sub(origin)) > map.gap_periods * wrench_period
            && before > 0
        {
            report.warnings.push(format!(
                "topic {topic}: the first {before} sample(s) come before the first label and \
                 take it"
            ));
        }
        report.add("label", topic, &label_stamps, false);
        Some(
            stamps
                .iter()
                .map(|&s| interpolate::held(&label_stamps, &values, s))
                .collect::<Vec<_>>(),
        )
    };

    let samples: Vec<Sample> = collected
        .wrench
        .iter()
        .zip(&times)
        .zip(&poses)
        .zip(widths.iter().zip(&states))
        .map(
            |(((wrench, &time), (position, rotation)), (&width, &state))| Sample {
                time,
                position: *position,
                orientation: rotation.into_inner(),
                force: Vector3::from(wrench.force),
                torque: Vector3::from(wrench.torque),
                gripper_width: width,
                gripper_state: state,
            },
        )
        .collect();
    let labelled = labels.is_some();
    let meta = DemoMeta {
        source: path.display().to_string(),
        nominal_rate_hz: None,
    };
    let demonstration = Demonstration::new(meta, samples, labels)
        .map_err(|err| BagError::file(path, format!("the aligned samples are invalid: {err}")))?;
    Ok(BagDemonstration {
        demonstration,
        report: BagReport {
            path: path.to_owned(),
            files: summary.files,
            origin_stamp_ns: origin,
            receive_delay_s: seconds(receive_delay),
            topics: report.topics,
            gripper_state,
            labelled,
            warnings: report.warnings,
        },
    })
}
