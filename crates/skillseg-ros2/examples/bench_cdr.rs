//! Decoding speed of the hand-written CDR reader against the `cdr` crate (serde) on the
//! messages a bag holds most of: `WrenchStamped` (every sample) and `JointState`.
//!
//! `cargo run --release -p skillseg-ros2 --example bench_cdr`

use serde::Deserialize;
use skillseg_ros2::messages::{self, Header, JointState, WrenchStamped, encode};
use std::hint::black_box;
use std::time::Instant;

#[derive(Deserialize)]
struct Time {
    _sec: i32,
    _nanosec: u32,
}

#[derive(Deserialize)]
struct SerdeHeader {
    _stamp: Time,
    _frame_id: String,
}

#[derive(Deserialize)]
struct Wrench {
    _force: [f64; 3],
    _torque: [f64; 3],
}

#[derive(Deserialize)]
struct SerdeWrenchStamped {
    _header: SerdeHeader,
    _wrench: Wrench,
}

#[derive(Deserialize)]
struct SerdeJointState {
    _header: SerdeHeader,
    _name: Vec<String>,
    _position: Vec<f64>,
    _velocity: Vec<f64>,
    _effort: Vec<f64>,
}

/// Nanoseconds per call of `decode` over `rounds` calls.
fn time(rounds: u32, mut decode: impl FnMut()) -> f64 {
    let start = Instant::now();
    for _ in 0..rounds {
        decode();
    }
    start.elapsed().as_nanos() as f64 / f64::from(rounds)
}

fn main() {
    let header = Header {
        stamp_ns: 1_700_000_000_123_456_789,
        frame_id: "ft_sensor".into(),
    };
    let wrench = encode::wrench_stamped(&WrenchStamped {
        header: header.clone(),
        force: [1.0, 2.0, 3.0],
        torque: [0.1, 0.2, 0.3],
    });
    let joints = encode::joint_state(&JointState {
        header,
        name: vec!["left_finger_joint".into(), "right_finger_joint".into()],
        position: vec![0.02, 0.02],
    });
    let rounds = 2_000_000;
    let ours = time(rounds, || {
        black_box(messages::wrench_stamped(black_box(&wrench)).ok());
    });
    let theirs = time(rounds, || {
        black_box(cdr::deserialize::<SerdeWrenchStamped>(black_box(&wrench)).ok());
    });
    println!(
        "WrenchStamped ({} bytes): skillseg-ros2 {ours:.0} ns, cdr crate {theirs:.0} ns",
        wrench.len()
    );
    let ours = time(rounds, || {
        black_box(messages::joint_state(black_box(&joints)).ok());
    });
    let theirs = time(rounds, || {
        black_box(cdr::deserialize::<SerdeJointState>(black_box(&joints)).ok());
    });
    println!(
        "JointState ({} bytes): skillseg-ros2 {ours:.0} ns, cdr crate {theirs:.0} ns",
        joints.len()
    );
    // A corrupt length prefix: how each answers.
    let mut corrupt = joints.clone();
    corrupt[28..32].copy_from_slice(&u32::MAX.to_le_bytes());
    println!(
        "corrupt JointState: skillseg-ros2: {}",
        messages::joint_state(&corrupt).unwrap_err()
    );
    match cdr::deserialize::<SerdeJointState>(&corrupt) {
        Ok(_) => println!("corrupt JointState: cdr crate: accepted"),
        Err(err) => println!("corrupt JointState: cdr crate: {err}"),
    }
}
