//! Aligning topics as their messages arrive (live topics): the bag reader's checks and
//! resampling, a sample at a time.
//!
//! Each wrench message becomes a sample once the pose and the joint states have a message at
//! or after its header stamp, so it can be interpolated as in a bag; when one of them lags by
//! more than [`StreamAligner::max_wait_ns`] behind the newest wrench, its last value is held
//! instead, so a stalled topic delays the samples by that much at most. The gripper state is
//! held from the last `Int8`, whose receive time is moved onto the header clock by the
//! smallest delay between a wrench's receive time and its stamp seen so far (the bag reader
//! uses the median of the whole recording, which a live stream does not have yet).

use crate::align::{Collected, Decoded, Role, roles};
use crate::interpolate;
use crate::topics::TopicMap;
use skillseg_core::nalgebra::Vector3;
use skillseg_core::{GripperState, Sample};

/// How long a wrench waits for the other topics by default: 0.2 s of its own stamps.
pub const DEFAULT_MAX_WAIT_NS: i64 = 200_000_000;

/// Turns a live stream of messages into samples on the wrench's header stamps.
pub struct StreamAligner {
    map: TopicMap,
    collected: Collected,
    /// The first stamp emitted: time 0 of the recording.
    origin: Option<i64>,
    /// The last stamp emitted; an older or repeated wrench is dropped.
    last_emitted: Option<i64>,
    /// Smallest receive time minus stamp of the wrench so far.
    delay: Option<i64>,
    /// How far (in wrench stamps) a sample waits for a lagging pose or joint state.
    pub max_wait_ns: i64,
    /// Wrench messages dropped: repeated or older stamps, or before any pose or joint state.
    pub dropped: usize,
}

impl StreamAligner {
    /// An aligner for the map's wrench, pose and gripper topics. Live alignment needs a pose
    /// topic (not a tf lookup) and a gripper state topic (the state is not derived from the
    /// width while streaming: the derivation looks ahead).
    pub fn new(map: &TopicMap) -> Result<StreamAligner, String> {
        map.check()
            .map_err(|problem| format!("topic map: {problem}"))?;
        if map.pose.is_none() {
            return Err(
                "topic map: live topics need a pose topic (`pose = ...`); a tf lookup \
                        (`pose_tf`) is read from bags only"
                    .into(),
            );
        }
        if map.gripper.state.is_none() {
            return Err(
                "topic map: live topics need a gripper state topic (`[gripper] state \
                        = ...`); deriving the state from the width is done for bags only"
                    .into(),
            );
        }
        Ok(StreamAligner {
            map: map.clone(),
            collected: Collected::default(),
            origin: None,
            last_emitted: None,
            delay: None,
            max_wait_ns: DEFAULT_MAX_WAIT_NS,
            dropped: 0,
        })
    }

    /// The topics to subscribe to with their message types: wrench, pose, joint states,
    /// gripper state.
    pub fn topics(&self) -> Vec<(String, &'static str)> {
        roles(&self.map)
            .into_iter()
            .filter(|(_, role)| live_role(*role))
            .map(|(topic, role)| (topic.to_owned(), role.type_name()))
            .collect()
    }

    /// Adds a message of `topic` received at `receive_ns` (the local clock, ns); the error
    /// says what is wrong with it.
    pub(crate) fn push(
        &mut self,
        topic: &str,
        decoded: Decoded,
        receive_ns: i64,
    ) -> Result<(), String> {
        let Some((_, role)) = roles(&self.map)
            .into_iter()
            .find(|(name, role)| *name == topic && live_role(*role))
        else {
            return Ok(());
        };
        let receive_ns = match (&decoded, self.delay) {
            (Decoded::State(_), Some(delay)) => receive_ns.saturating_sub(delay),
            // Before any wrench, a state holds from the start.
            (Decoded::State(_), None) => i64::MIN,
            _ => receive_ns,
        };
        let wrench_before = self.collected.wrench.len();
        self.collected.add(&self.map, role, decoded, receive_ns)?;
        if let Some(wrench) = self.collected.wrench.get(wrench_before) {
            let delay = wrench.receive_delay;
            self.delay = Some(self.delay.map_or(delay, |known| known.min(delay)));
        }
        // Within a topic messages come in order; across publishers they may not.
        sort_by_stamp(&mut self.collected.pose, |p| p.0);
        sort_by_stamp(&mut self.collected.joints, |j| j.0);
        sort_by_stamp(&mut self.collected.state, |s| s.0);
        sort_by_stamp(&mut self.collected.wrench, |w| w.stamp);
        Ok(())
    }

    /// The samples that can be made now, in stamp order; with `flush` (the stream ended) every
    /// waiting wrench is made into one, holding the other topics' last values.
    pub fn ready(&mut self, flush: bool) -> Vec<Sample> {
        let mut out = Vec::new();
        let newest = self.collected.wrench.last().map(|w| w.stamp);
        let mut used = 0;
        for wrench in &self.collected.wrench {
            let stamp = wrench.stamp;
            if self.last_emitted.is_some_and(|last| stamp <= last) {
                used += 1;
                self.dropped += 1;
                continue;
            }
            let waited = flush || newest.is_some_and(|n| n - stamp >= self.max_wait_ns);
            let covers = |last: Option<i64>| last.is_some_and(|last| last >= stamp);
            let pose_last = self.collected.pose.last().map(|p| p.0);
            let joints_last = self.collected.joints.last().map(|j| j.0);
            let have_both = pose_last.is_some() && joints_last.is_some();
            if !(covers(pose_last) && covers(joints_last) || waited) {
                break;
            }
            used += 1;
            if !have_both {
                self.dropped += 1;
                continue;
            }
            let origin = *self.origin.get_or_insert(stamp);
            let pose_stamps: Vec<i64> = self.collected.pose.iter().map(|p| p.0).collect();
            let positions: Vec<Vector3<f64>> = self.collected.pose.iter().map(|p| p.1).collect();
            let rotations: Vec<_> = self.collected.pose.iter().map(|p| p.2).collect();
            let joint_stamps: Vec<i64> = self.collected.joints.iter().map(|j| j.0).collect();
            let widths: Vec<f64> = self.collected.joints.iter().map(|j| j.1).collect();
            let state_stamps: Vec<i64> = self.collected.state.iter().map(|s| s.0).collect();
            let states: Vec<GripperState> = self.collected.state.iter().map(|s| s.1).collect();
            out.push(Sample {
                time: (stamp - origin) as f64 * 1e-9,
                position: interpolate::linear(&pose_stamps, &positions, stamp),
                orientation: interpolate::slerp(&pose_stamps, &rotations, stamp).into_inner(),
                force: Vector3::from(wrench.force),
                torque: Vector3::from(wrench.torque),
                gripper_width: interpolate::linear_scalar(&joint_stamps, &widths, stamp),
                gripper_state: if states.is_empty() {
                    GripperState::NoObject
                } else {
                    interpolate::held(&state_stamps, &states, stamp)
                },
            });
            self.last_emitted = Some(stamp);
        }
        self.collected.wrench.drain(..used);
        if let Some(last) = self.last_emitted {
            // Keep only what later stamps can still need: the last message at or before the
            // last sample, and everything after it.
            trim_before(&mut self.collected.pose, last, |p| p.0);
            trim_before(&mut self.collected.joints, last, |j| j.0);
            trim_before(&mut self.collected.state, last, |s| s.0);
        }
        out
    }
}

/// Whether live alignment uses a role (labels are ground truth, for bags only).
fn live_role(role: Role) -> bool {
    matches!(role, Role::Wrench | Role::Pose | Role::Joints | Role::State)
}

/// Sorts a series that is almost in order (the newest message out of place at most), keeping
/// the first of repeated stamps.
fn sort_by_stamp<T>(series: &mut Vec<T>, stamp: impl Fn(&T) -> i64) {
    if series
        .windows(2)
        .any(|pair| stamp(&pair[0]) >= stamp(&pair[1]))
    {
        series.sort_by_key(&stamp);
        series.dedup_by(|later, earlier| stamp(later) == stamp(earlier));
    }
}

fn trim_before<T>(series: &mut Vec<T>, last: i64, stamp: impl Fn(&T) -> i64) {
    let at_or_before = series.partition_point(|item| stamp(item) <= last);
    series.drain(..at_or_before.saturating_sub(1));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::write::{BagMessage, default_topic_messages};
    use skillseg_sim::{SimParams, simulate_stamping};

    const ORIGIN_NS: i64 = 1_700_000_000_000_000_000;

    /// A simulated demonstration and its messages on the default topics, pose and joints
    /// thinned to a third of the samples, as a bag would hold them.
    fn recording() -> (skillseg_core::Demonstration, Vec<BagMessage>) {
        let demo = simulate_stamping(&SimParams::default(), 1, None)
            .unwrap()
            .demonstration;
        let mut count = 0;
        let messages = default_topic_messages(&demo, ORIGIN_NS, 2_000_000)
            .into_iter()
            .filter(|m| {
                let thinned = m.topic == "/ee_pose" || m.topic == "/gripper/joint_states";
                count += usize::from(thinned);
                !thinned || count % 6 < 2
            })
            .collect();
        (demo, messages)
    }

    /// The messages decoded as a subscriber gets them.
    fn decoded(messages: &[BagMessage]) -> Vec<(String, Decoded, i64)> {
        let map = TopicMap::default();
        let roles = roles(&map);
        messages
            .iter()
            .filter_map(|m| {
                let role = roles.iter().find(|(topic, _)| *topic == m.topic)?.1;
                let decoded = Decoded::read(role, &m.data).unwrap();
                Some((m.topic.clone(), decoded, m.log_time_ns))
            })
            .collect()
    }

    #[test]
    fn streamed_samples_are_the_bag_readers() {
        let (demo, messages) = recording();
        let directory = tempfile::tempdir().unwrap();
        let bag = directory.path().join("thinned.mcap");
        crate::write::write_mcap(&bag, &messages, None).unwrap();
        let offline = crate::read_bag(&bag, &TopicMap::default()).unwrap();

        let mut aligner = StreamAligner::new(&TopicMap::default()).unwrap();
        let mut live = Vec::new();
        for (topic, decoded, receive) in decoded(&messages) {
            aligner.push(&topic, decoded, receive).unwrap();
            live.extend(aligner.ready(false));
        }
        // Before the end, the last samples wait for a pose after them.
        assert!(live.len() < demo.len());
        live.extend(aligner.ready(true));
        assert_eq!(aligner.dropped, 0);
        assert_eq!(live, offline.demonstration.samples());
    }

    #[test]
    fn a_stalled_topic_delays_samples_by_the_wait_at_most_and_is_held() {
        let (demo, messages) = recording();
        let mut aligner = StreamAligner::new(&TopicMap::default()).unwrap();
        let mut live = Vec::new();
        // The pose stops after 5 s of stamps.
        let stop = ORIGIN_NS + 5_000_000_000;
        for (topic, decoded, receive) in decoded(&messages) {
            if topic == "/ee_pose" && receive > stop {
                continue;
            }
            aligner.push(&topic, decoded, receive).unwrap();
            live.extend(aligner.ready(false));
        }
        let end = demo.samples().last().unwrap().time;
        let lag = end - live.last().unwrap().time;
        let samples = demo.samples();
        let step = samples.windows(2).map(|p| p[1].time - p[0].time);
        let largest_step = step.fold(0.0, f64::max);
        // The newest wrench is at most one step past the wait.
        assert!(
            lag <= 0.2 + largest_step && lag >= 0.2 - largest_step,
            "samples lag the wrench by {lag} s"
        );
        let held = live.iter().filter(|s| s.time > 6.0).map(|s| s.position);
        let last = live.last().unwrap().position;
        assert!(held.clone().count() > 100 && held.into_iter().all(|p| p == last));
    }

    #[test]
    fn maps_live_topics_cannot_follow_are_refused() {
        let mut map = TopicMap::default();
        map.gripper.state = None;
        let refused = StreamAligner::new(&map).err().unwrap_or_default();
        assert!(refused.contains("gripper state"), "{refused}");
        let topics = StreamAligner::new(&TopicMap::default()).unwrap().topics();
        assert_eq!(topics.len(), 4, "{topics:?}");
    }
}
