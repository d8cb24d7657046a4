//! The rosbag2 reader on arbitrary bytes: the CDR decoders of every message type, and whole
//! MCAP and SQLite files read with the default topic map. Never a panic; an error or a
//! demonstration.
#![no_main]

use libfuzzer_sys::fuzz_target;
use skillseg_ros2::{TopicMap, messages, read_bag};

fuzz_target!(|data: &[u8]| {
    // The first byte chooses what the rest is.
    let Some((&choice, bytes)) = data.split_first() else {
        return;
    };
    match choice % 8 {
        0 => drop(messages::wrench_stamped(bytes)),
        1 => drop(messages::pose_stamped(bytes)),
        2 => drop(messages::tf_message(bytes)),
        3 => drop(messages::joint_state(bytes)),
        4 => drop(messages::int8(bytes)),
        5 => drop(messages::string(bytes)),
        kind => {
            let directory = tempfile::tempdir().expect("a temporary directory");
            let name = if kind == 6 { "fuzz.mcap" } else { "fuzz.db3" };
            let path = directory.path().join(name);
            std::fs::write(&path, bytes).expect("writing the input");
            if let Ok(bag) = read_bag(&path, &TopicMap::default()) {
                assert!(!bag.demonstration.is_empty());
            }
        }
    }
});
