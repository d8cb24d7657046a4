//! A small builder of hand-made sample sequences, and checks shared by the tests.

#![allow(dead_code)] // each test file uses a different part of the helpers

use skillseg_core::nalgebra::{Quaternion, UnitQuaternion, Vector3};
use skillseg_core::{GripperState, Sample, Skill};
use skillseg_symbolic::{
    Events, SymbolicEvent, SymbolicParams, SymbolicRecognizer, SymbolicSegment, recognize,
};

/// Builds a recording at a fixed rate. Forces are given in the base frame (+z up) as the wrench
/// the sensor flange exerts on the tool, the simulator's convention: a press into a surface below
/// reads along −z, a held object's weight along +z. Everything is rotated into the sensor frame.
pub struct Builder {
    period: f64,
    samples: Vec<Sample>,
    rotation: UnitQuaternion<f64>,
    /// How the sensor sits on the flange whose orientation is recorded.
    mount: UnitQuaternion<f64>,
    width: f64,
    state: GripperState,
    /// Weight currently carried by the gripper, newtons.
    payload: f64,
    noise: f64,
    rng: u64,
}

impl Builder {
    pub fn new(rate_hz: f64) -> Self {
        Builder {
            period: 1.0 / rate_hz,
            samples: Vec::new(),
            rotation: UnitQuaternion::identity(),
            mount: UnitQuaternion::identity(),
            width: 0.085,
            state: GripperState::NoObject,
            payload: 0.0,
            noise: 0.0,
            rng: 0x9E37_79B9_7F4A_7C15,
        }
    }

    /// Uniform noise of ± `amplitude` newtons on each force component (a tenth of it, in Nm, on
    /// torque).
    pub fn noise(mut self, amplitude: f64) -> Self {
        self.noise = amplitude;
        self
    }

    /// A sensor mounted off the flange by `mount`: it reads the wrench in its own, rotated frame
    /// while the recorded orientation stays the flange's.
    pub fn mounted_off_by(mut self, mount: UnitQuaternion<f64>) -> Self {
        self.mount = mount;
        self
    }

    /// Starts holding an object at finger width `width` with the sensor tared with its weight,
    /// as a recording that begins with a grasped object.
    pub fn holding_tared(mut self, width: f64) -> Self {
        self.state = GripperState::Holding;
        self.width = width;
        self
    }

    /// Index of the next sample.
    pub fn index(&self) -> usize {
        self.samples.len()
    }

    /// Time of the next sample.
    pub fn time(&self) -> f64 {
        self.samples.len() as f64 * self.period
    }

    pub fn rotate_to(&mut self, rotation: UnitQuaternion<f64>) -> &mut Self {
        self.rotation = rotation;
        self
    }

    fn uniform(&mut self) -> f64 {
        // xorshift64*: deterministic and good enough for test noise.
        self.rng ^= self.rng >> 12;
        self.rng ^= self.rng << 25;
        self.rng ^= self.rng >> 27;
        let bits = self.rng.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11;
        bits as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }

    fn emit(&mut self, force_base: Vector3<f64>, torque_sensor: Vector3<f64>) {
        let total = force_base + Vector3::z() * self.payload;
        let mut force = self.mount.inverse() * (self.rotation.inverse() * total);
        let mut torque = torque_sensor;
        for axis in 0..3 {
            force[axis] += self.noise * self.uniform();
            torque[axis] += 0.1 * self.noise * self.uniform();
        }
        let time = self.time();
        let orientation: Quaternion<f64> = *self.rotation.quaternion();
        self.samples.push(Sample {
            time,
            position: Vector3::new(0.4, 0.0, 0.3),
            orientation,
            force,
            torque,
            gripper_width: self.width,
            gripper_state: self.state,
        });
    }

    fn count(&self, seconds: f64) -> usize {
        (seconds / self.period).round() as usize
    }

    /// Free motion without any external wrench.
    pub fn free(&mut self, seconds: f64) -> &mut Self {
        self.wrench(seconds, |_| (Vector3::zeros(), Vector3::zeros()))
    }

    /// A general wrench: `f(t)` gives the base-frame force and sensor-frame torque, `t` in
    /// seconds from the start of this piece.
    pub fn wrench(
        &mut self,
        seconds: f64,
        mut f: impl FnMut(f64) -> (Vector3<f64>, Vector3<f64>),
    ) -> &mut Self {
        for k in 0..self.count(seconds) {
            let (force, torque) = f(k as f64 * self.period);
            self.emit(force, torque);
        }
        self
    }

    /// A press down into a surface of the given profile over `seconds`.
    pub fn press(&mut self, seconds: f64, mut newtons: impl FnMut(f64) -> f64) -> &mut Self {
        self.wrench(seconds, |t| (-Vector3::z() * newtons(t), Vector3::zeros()))
    }

    /// A smooth press: raised-cosine rise over `ramp` to `peak`, hold, raised-cosine fall.
    /// Returns the ground-truth lines: the index range of the whole piece.
    pub fn smooth_press(&mut self, ramp: f64, hold: f64, peak: f64) -> (usize, usize) {
        let start = self.index();
        let total = 2.0 * ramp + hold;
        self.press(total, |t| peak * bump(t, ramp, hold));
        (start, self.index())
    }

    /// The fingers move from the current width to `to_width` over `seconds`, then rest in
    /// `post`. Returns the index range of the moving samples.
    pub fn gripper(&mut self, seconds: f64, to_width: f64, post: GripperState) -> (usize, usize) {
        self.gripper_with(seconds, to_width, post, |_| Vector3::zeros())
    }

    /// Like [`Builder::gripper`], with an external base-frame force during the motion.
    pub fn gripper_with(
        &mut self,
        seconds: f64,
        to_width: f64,
        post: GripperState,
        mut force: impl FnMut(f64) -> Vector3<f64>,
    ) -> (usize, usize) {
        let start = self.index();
        let from = self.width;
        let n = self.count(seconds);
        self.state = GripperState::Moving;
        for k in 0..n {
            self.width = from + (to_width - from) * (k + 1) as f64 / n as f64;
            let t = k as f64 * self.period;
            self.emit(force(t), Vector3::zeros());
        }
        self.state = post;
        (start, self.index())
    }

    /// The carried weight changes linearly to `newtons` over `seconds` (lift-off or set-down),
    /// with no other wrench.
    pub fn carry(&mut self, seconds: f64, newtons: f64) -> &mut Self {
        let from = self.payload;
        let n = self.count(seconds).max(1);
        for k in 0..n {
            self.payload = from + (newtons - from) * (k + 1) as f64 / n as f64;
            self.emit(Vector3::zeros(), Vector3::zeros());
        }
        self
    }

    /// Sets the carried weight at once (an object released from the fingers).
    pub fn set_payload(&mut self, newtons: f64) -> &mut Self {
        self.payload = newtons;
        self
    }

    pub fn samples(&self) -> &[Sample] {
        &self.samples
    }

    pub fn build(self) -> Vec<Sample> {
        self.samples
    }
}

/// Raised-cosine bump: 0 → 1 over `ramp`, 1 for `hold`, 1 → 0 over `ramp`.
pub fn bump(t: f64, ramp: f64, hold: f64) -> f64 {
    let rise = |x: f64| 0.5 - 0.5 * (std::f64::consts::PI * x.clamp(0.0, 1.0)).cos();
    if t < ramp {
        rise(t / ramp)
    } else if t < ramp + hold {
        1.0
    } else {
        rise((2.0 * ramp + hold - t) / ramp)
    }
}

/// Offline recognition with default parameters, checked for coverage.
pub fn segments(samples: &[Sample]) -> Vec<SymbolicSegment> {
    segments_with(samples, &SymbolicParams::default())
}

pub fn segments_with(samples: &[Sample], params: &SymbolicParams) -> Vec<SymbolicSegment> {
    let segments = recognize(samples, params).expect("valid input");
    assert_tiles(&segments, samples.len());
    segments
}

/// Every sample is covered exactly once by contiguous, non-empty segments in order.
pub fn assert_tiles(segments: &[SymbolicSegment], len: usize) {
    if len == 0 {
        assert!(segments.is_empty());
        return;
    }
    assert_eq!(segments.first().map(|s| s.start), Some(0), "{segments:?}");
    assert_eq!(segments.last().map(|s| s.end), Some(len), "{segments:?}");
    for segment in segments {
        assert!(segment.start < segment.end, "empty segment {segment:?}");
        assert!(segment.start_time <= segment.end_time, "{segment:?}");
    }
    for pair in segments.windows(2) {
        assert_eq!(pair[0].end, pair[1].start, "{segments:?}");
        assert_eq!(pair[0].end_time, pair[1].start_time, "{segments:?}");
    }
}

pub fn labels(segments: &[SymbolicSegment]) -> Vec<Skill> {
    segments.iter().map(|s| s.skill).collect()
}

/// Pushes every sample through one recogniser, returning every event in order.
pub fn online_events(samples: &[Sample]) -> Vec<SymbolicEvent> {
    let mut recognizer = SymbolicRecognizer::new(SymbolicParams::default()).unwrap();
    let mut events = Vec::new();
    let mut keep = |batch: &Events| events.extend(batch.iter().copied());
    for sample in samples {
        keep(&recognizer.push(sample).unwrap());
    }
    keep(&recognizer.finish());
    events
}
