//! rosbag2 recordings read into skillseg demonstrations.
//!
//! A bag is a directory with `metadata.yaml`, a bare `.mcap` file or a bare SQLite `.db3` file
//! ([`storage`]). Its messages are CDR ([`cdr`], [`messages`]); a [`TopicMap`] says which
//! topics hold the wrench, the pose (a topic or a tf lookup), the gripper joints, the optional
//! gripper state and the optional skill labels. [`read_bag`] resamples everything onto the
//! header stamps of the wrench ([`align`]) and returns the demonstration with a [`BagReport`]
//! of rates, gaps, late topics and a cut-off file; [`stream`] does the same for live topics,
//! a message at a time. [`write`] makes MCAP bags, for tests and
//! tools. The recognition crates never see any of
//! this: they get a [`skillseg_core::Demonstration`] as from a CSV file.

pub mod align;
pub mod cdr;
mod error;
pub mod interpolate;
#[cfg(feature = "live")]
pub mod live;
pub mod messages;
pub mod storage;
pub mod stream;
pub mod tf;
pub mod topics;
pub mod write;

pub use align::{BagDemonstration, BagReport, GripperStateSource, TopicStats, read_bag};
pub use error::BagError;
pub use storage::is_bag;
pub use stream::StreamAligner;
pub use topics::{GripperMap, PRESETS, TfLookup, TopicMap};
