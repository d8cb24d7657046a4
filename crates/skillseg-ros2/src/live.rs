//! Live ROS 2 topics (cargo feature `live`): subscribes to a topic map's wrench, pose, joint
//! state and gripper state topics through `ros2-client` (RustDDS, pure Rust, no ROS
//! installation), aligns them onto the wrench stamps with [`StreamAligner`] and hands the
//! samples on; publishes the recognised task as `std_msgs/msg/String` JSON.
//!
//! A recording starts with the first wrench message and ends when no wrench has come for
//! [`LiveOptions::idle`]; the next wrench starts another.

use crate::align::Decoded;
use crate::messages;
use crate::stream::StreamAligner;
use crate::topics::TopicMap;
use ros2_client::{
    Context, ContextOptions, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher,
    QosProfile, Subscription,
    qos::{Durability, History, WhenFull},
};
use serde::{Deserialize, Serialize};
use skillseg_core::Sample;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// The topic the recognised task is published on.
pub const TASK_TOPIC: &str = "/skillseg/task";

/// How often the subscriptions are looked at when nothing came.
const POLL_EVERY: Duration = Duration::from_millis(1);

/// Messages kept per subscription between two looks: a second of a 1 kHz sensor.
const QUEUE_DEPTH: usize = 1000;

/// How to join the ROS 2 network.
#[derive(Clone, Debug)]
pub struct LiveOptions {
    /// The DDS domain (`ROS_DOMAIN_ID`).
    pub domain_id: u16,
    /// A recording ends after this long without a wrench message.
    pub idle: Duration,
    /// The node's name.
    pub node_name: String,
}

impl Default for LiveOptions {
    fn default() -> Self {
        LiveOptions {
            domain_id: std::env::var("ROS_DOMAIN_ID")
                .ok()
                .and_then(|id| id.parse().ok())
                .unwrap_or(0),
            idle: Duration::from_secs(2),
            node_name: "skillseg".into(),
        }
    }
}

/// What the subscriptions bring.
#[derive(Clone, Debug, PartialEq)]
pub enum LiveEvent {
    /// A recording started: its first sample follows.
    Started,
    /// An aligned sample of the running recording (time 0 at its first wrench stamp).
    Sample(Sample),
    /// No wrench for the idle time: the recording ended.
    Ended,
    /// A message that could not be used, and why (the stream goes on).
    Warning(String),
}

/// The ROS 2 message types, as `ros2-client` serialises them (CDR through serde), field for
/// field as in their `.msg` files.
pub mod wire {
    use super::*;

    /// `builtin_interfaces/msg/Time`.
    #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
    pub struct Time {
        /// Seconds.
        pub sec: i32,
        /// Nanoseconds within the second.
        pub nanosec: u32,
    }

    /// `std_msgs/msg/Header`.
    #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
    pub struct Header {
        /// Stamp.
        pub stamp: Time,
        /// Frame.
        pub frame_id: String,
    }

    impl Header {
        /// A header stamped `stamp_ns` in `frame_id`.
        pub fn new(stamp_ns: i64, frame_id: &str) -> Header {
            Header {
                stamp: Time {
                    sec: i32::try_from(stamp_ns.div_euclid(1_000_000_000)).unwrap_or(i32::MAX),
                    nanosec: stamp_ns.rem_euclid(1_000_000_000) as u32,
                },
                frame_id: frame_id.into(),
            }
        }

        fn decoded(self) -> messages::Header {
            messages::Header {
                stamp_ns: i64::from(self.stamp.sec) * 1_000_000_000 + i64::from(self.stamp.nanosec),
                frame_id: self.frame_id,
            }
        }
    }

    /// `geometry_msgs/msg/Vector3` (also `Point`, which has the same fields).
    #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
    pub struct Vector3 {
        /// x.
        pub x: f64,
        /// y.
        pub y: f64,
        /// z.
        pub z: f64,
    }

    impl From<[f64; 3]> for Vector3 {
        fn from([x, y, z]: [f64; 3]) -> Self {
            Vector3 { x, y, z }
        }
    }

    impl Vector3 {
        fn array(&self) -> [f64; 3] {
            [self.x, self.y, self.z]
        }
    }

    /// `geometry_msgs/msg/Wrench`.
    #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
    pub struct Wrench {
        /// Force, N.
        pub force: Vector3,
        /// Torque, N m.
        pub torque: Vector3,
    }

    /// `geometry_msgs/msg/WrenchStamped`.
    #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
    pub struct WrenchStamped {
        /// Stamp and sensor frame.
        pub header: Header,
        /// The wrench.
        pub wrench: Wrench,
    }

    /// `geometry_msgs/msg/Quaternion`.
    #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
    pub struct Quaternion {
        /// x.
        pub x: f64,
        /// y.
        pub y: f64,
        /// z.
        pub z: f64,
        /// w.
        pub w: f64,
    }

    /// `geometry_msgs/msg/Pose`.
    #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
    pub struct Pose {
        /// Position (a `Point`), m.
        pub position: Vector3,
        /// Orientation.
        pub orientation: Quaternion,
    }

    /// `geometry_msgs/msg/PoseStamped`.
    #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
    pub struct PoseStamped {
        /// Stamp and base frame.
        pub header: Header,
        /// The pose.
        pub pose: Pose,
    }

    /// `sensor_msgs/msg/JointState`.
    #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
    pub struct JointState {
        /// Stamp.
        pub header: Header,
        /// Joint names.
        pub name: Vec<String>,
        /// Positions, one per name.
        pub position: Vec<f64>,
        /// Velocities (unused).
        pub velocity: Vec<f64>,
        /// Efforts (unused).
        pub effort: Vec<f64>,
    }

    /// `std_msgs/msg/Int8`.
    #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
    pub struct Int8 {
        /// The value.
        pub data: i8,
    }

    /// `std_msgs/msg/String`.
    #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
    pub struct RosString {
        /// The text.
        pub data: String,
    }

    pub(super) fn wrench(message: WrenchStamped) -> Decoded {
        Decoded::Wrench(messages::WrenchStamped {
            header: message.header.decoded(),
            force: message.wrench.force.array(),
            torque: message.wrench.torque.array(),
        })
    }

    pub(super) fn pose(message: PoseStamped) -> Decoded {
        let q = message.pose.orientation;
        Decoded::Pose(messages::PoseStamped {
            header: message.header.decoded(),
            position: message.pose.position.array(),
            orientation_xyzw: [q.x, q.y, q.z, q.w],
        })
    }

    pub(super) fn joints(message: JointState) -> Decoded {
        Decoded::Joints(messages::JointState {
            header: message.header.decoded(),
            name: message.name,
            position: message.position,
        })
    }
}

/// A ROS 2 type name (`package/msg/Type`) as `ros2-client` names it.
fn type_name(ros_name: &str) -> MessageTypeName {
    let (package, name) = ros_name.split_once("/msg/").unwrap_or(("", ros_name));
    MessageTypeName::new(package, name)
}

fn topic_name(topic: &str) -> Result<Name, String> {
    let (namespace, base) = topic.rsplit_once('/').unwrap_or(("", topic));
    let namespace = if namespace.is_empty() { "/" } else { namespace };
    Name::new(namespace, base).map_err(|err| format!("topic {topic}: not a ROS 2 name: {err:?}"))
}

/// A ROS 2 node with its subscriptions to a topic map's topics.
pub struct Live {
    node: Node,
    map: TopicMap,
    idle: Duration,
    wrench: (String, Subscription<wire::WrenchStamped>),
    pose: (String, Subscription<wire::PoseStamped>),
    joints: (String, Subscription<wire::JointState>),
    state: (String, Subscription<wire::Int8>),
    // Dropped last: the node and its entities belong to it.
    _context: Context,
}

/// Publishes the recognised task on [`TASK_TOPIC`]; cheap to clone and to share.
#[derive(Clone)]
pub struct TaskPublisher(Arc<Publisher<wire::RosString>>);

impl TaskPublisher {
    /// Publishes `json` (the task in the engine's schema).
    pub fn publish(&self, json: String) -> Result<(), String> {
        self.0
            .publish(wire::RosString { data: json })
            .map_err(|err| format!("cannot publish on {TASK_TOPIC}: {err:?}"))
    }
}

/// The QoS of the subscriptions: best effort (it matches both reliable publishers and sensor
/// drivers' best-effort ones), a deep queue.
fn subscription_qos() -> QosProfile {
    QosProfile::subscription_default()
        .reliability_best_effort()
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: QUEUE_DEPTH })
}

/// The QoS of the task topic and of test publishers: reliable, the last messages kept for
/// late subscribers.
pub fn publisher_qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: QUEUE_DEPTH })
}

/// Joins the network as a node: a context on the options' domain.
pub fn node(options: &LiveOptions) -> Result<(Context, Node), String> {
    let context = Context::with_options(ContextOptions::new().domain_id(options.domain_id))
        .map_err(|err| format!("cannot join ROS 2 domain {}: {err:?}", options.domain_id))?;
    let name = NodeName::new("/", &options.node_name)
        .map_err(|err| format!("node name {}: {err:?}", options.node_name))?;
    let mut node = context
        .new_node(name, NodeOptions::new())
        .map_err(|err| format!("cannot create the ROS 2 node: {err:?}"))?;
    // The spinner keeps the ROS graph (matched publishers and subscribers) up to date.
    let spinner = node
        .spinner()
        .map_err(|err| format!("cannot start the ROS 2 node: {err:?}"))?;
    std::thread::Builder::new()
        .name("ros2-spinner".into())
        .spawn(move || futures::executor::block_on(spinner.spin()))
        .map_err(|err| format!("cannot start a thread: {err}"))?;
    Ok((context, node))
}

/// A publisher of `ros_type` messages on `topic` from `node`.
pub fn publisher<M: Serialize>(
    node: &mut Node,
    topic: &str,
    ros_type: &str,
) -> Result<Publisher<M>, String> {
    let ros_topic = node
        .create_topic(&topic_name(topic)?, type_name(ros_type), &publisher_qos())
        .map_err(|err| format!("topic {topic}: {err:?}"))?;
    node.create_publisher(&ros_topic, None)
        .map_err(|err| format!("topic {topic}: cannot publish: {err:?}"))
}

/// A best-effort subscription to `ros_type` messages on `topic` from `node`, with the topic.
pub fn subscription<M: 'static>(
    node: &mut Node,
    topic: &str,
    ros_type: &str,
) -> Result<(String, Subscription<M>), String> {
    let ros_topic = node
        .create_topic(
            &topic_name(topic)?,
            type_name(ros_type),
            &subscription_qos(),
        )
        .map_err(|err| format!("topic {topic}: {err:?}"))?;
    let subscription = node
        .create_subscription(&ros_topic, Some(subscription_qos()))
        .map_err(|err| format!("topic {topic}: cannot subscribe: {err:?}"))?;
    Ok((topic.to_owned(), subscription))
}

impl Live {
    /// Joins the network and subscribes to the map's topics (see [`StreamAligner::new`] for
    /// the maps live topics can follow).
    pub fn open(map: &TopicMap, options: &LiveOptions) -> Result<Live, String> {
        StreamAligner::new(map)?;
        let (context, mut node) = node(options)?;
        let state_topic = map.gripper.state.as_deref().unwrap_or_default();
        let pose_topic = map.pose.as_deref().unwrap_or_default();
        Ok(Live {
            wrench: subscription(&mut node, &map.wrench, messages::WRENCH_STAMPED)?,
            pose: subscription(&mut node, pose_topic, messages::POSE_STAMPED)?,
            joints: subscription(&mut node, &map.gripper.joint_states, messages::JOINT_STATE)?,
            state: subscription(&mut node, state_topic, messages::INT8)?,
            node,
            map: map.clone(),
            idle: options.idle,
            _context: context,
        })
    }

    /// A publisher of the recognised task on [`TASK_TOPIC`].
    pub fn task_publisher(&mut self) -> Result<TaskPublisher, String> {
        let publisher = publisher(&mut self.node, TASK_TOPIC, messages::STRING)?;
        Ok(TaskPublisher(Arc::new(publisher)))
    }

    /// Receives until `stop` is set, handing every event to `on_event`.
    pub fn run(self, stop: &AtomicBool, on_event: &mut dyn FnMut(LiveEvent)) {
        let mut recording: Option<StreamAligner> = None;
        let mut last_wrench = Instant::now();
        let clock = Instant::now();
        // Receive times on one monotonic clock; only differences to the stamps matter.
        let now_ns = || i64::try_from(clock.elapsed().as_nanos()).unwrap_or(i64::MAX);
        let mut counts = [0u64; 4];
        while !stop.load(Ordering::Relaxed) {
            let mut messages: Vec<(&str, Decoded, i64)> = Vec::new();
            drain(&self.wrench, &mut messages, &now_ns, wire::wrench, on_event);
            drain(&self.pose, &mut messages, &now_ns, wire::pose, on_event);
            drain(&self.joints, &mut messages, &now_ns, wire::joints, on_event);
            drain(
                &self.state,
                &mut messages,
                &now_ns,
                |m: wire::Int8| Decoded::State(m.data),
                on_event,
            );
            let got_wrench = messages
                .iter()
                .any(|(_, decoded, _)| matches!(decoded, Decoded::Wrench(_)));
            if got_wrench {
                last_wrench = Instant::now();
                if recording.is_none() {
                    on_event(LiveEvent::Started);
                    counts = [0; 4];
                    let aligner = StreamAligner::new(&self.map).expect("checked in open");
                    recording = Some(aligner);
                }
            }
            if let Some(aligner) = recording.as_mut() {
                for (topic, decoded, received) in messages {
                    let slot = [&self.wrench.0, &self.pose.0, &self.joints.0, &self.state.0]
                        .iter()
                        .position(|name| *name == topic)
                        .unwrap_or(0);
                    counts[slot] += 1;
                    if let Err(problem) = aligner.push(topic, decoded, received) {
                        on_event(LiveEvent::Warning(format!(
                            "topic {topic}, message {}: {problem}",
                            counts[slot]
                        )));
                    }
                }
                let ended = last_wrench.elapsed() >= self.idle;
                for sample in aligner.ready(ended) {
                    on_event(LiveEvent::Sample(sample));
                }
                if ended {
                    if aligner.dropped > 0 {
                        on_event(LiveEvent::Warning(format!(
                            "topic {}: dropped {} message(s) repeating an earlier stamp or \
                             before any pose and joint state",
                            self.wrench.0, aligner.dropped
                        )));
                    }
                    on_event(LiveEvent::Ended);
                    recording = None;
                }
            }
            std::thread::sleep(POLL_EVERY);
        }
        if let Some(mut aligner) = recording {
            for sample in aligner.ready(true) {
                on_event(LiveEvent::Sample(sample));
            }
            on_event(LiveEvent::Ended);
        }
    }
}

/// Takes every message waiting on a subscription.
fn drain<'a, M: 'static + serde::de::DeserializeOwned>(
    (topic, subscription): &'a (String, Subscription<M>),
    out: &mut Vec<(&'a str, Decoded, i64)>,
    now_ns: &dyn Fn() -> i64,
    decode: impl Fn(M) -> Decoded,
    on_event: &mut dyn FnMut(LiveEvent),
) {
    loop {
        match subscription.take() {
            Ok(Some((message, _info))) => out.push((topic, decode(message), now_ns())),
            Ok(None) => return,
            Err(err) => {
                on_event(LiveEvent::Warning(format!(
                    "topic {topic}: cannot read a message: {err:?}"
                )));
                return;
            }
        }
    }
}
