//! Per-sample derived channels: velocities, base-frame wrench, magnitudes and powers.
//!
//! Everything here is causal: a [`DerivedSample`] depends only on its own [`Sample`] and the
//! ones before it, so the online recogniser (one [`KinematicsTracker::push`] per sample) and the
//! offline path ([`KinematicsTracker::derive`], built on `push`) give bit-identical values.

use skillseg_core::Sample;
use skillseg_core::nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// The channels derived from one sample and its predecessor, all in the robot base frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DerivedSample {
    /// Time of the sample, seconds.
    pub time: f64,
    /// Sensor frame origin in the base frame, metres, made continuous: a step between two
    /// input samples faster than [`MAX_TEACHING_SPEED`] is removed (see [`KinematicsTracker`]).
    pub position: Vector3<f64>,
    /// Linear velocity `v` in the base frame, m/s (backward difference).
    pub velocity: Vector3<f64>,
    /// Angular velocity `ω` in the base frame, rad/s (from consecutive orientations).
    pub angular_velocity: Vector3<f64>,
    /// Force rotated into the base frame, newtons.
    pub force_base: Vector3<f64>,
    /// Torque rotated into the base frame, newton-metres.
    pub torque_base: Vector3<f64>,
    /// `|v|`, m/s.
    pub speed: f64,
    /// `|ω|`, rad/s.
    pub angular_speed: f64,
    /// `|f|`, newtons (the same in every frame).
    pub force_norm: f64,
    /// `|τ|`, newton-metres (the same in every frame).
    pub torque_norm: f64,
    /// Translation power `f_base · v`, watts.
    pub translation_power: f64,
    /// Rotation power `τ_base · ω`, watts.
    pub rotation_power: f64,
    /// Whether the sample is on the feature grid. A sample between grid points carries the
    /// channels of the latest grid sample (only `time` is its own): see [`KinematicsTracker`].
    pub on_grid: bool,
}

impl DerivedSample {
    /// The same sample as a sensor reading `factor` times the wrench would give it: force,
    /// torque, their magnitudes and the powers scale, the motion does not. Training uses it
    /// to show the classifiers one contact at several force scales (another robot's sensor
    /// gain, a lighter or heavier-handed teacher), so that a skill is told by how force and
    /// motion relate rather than by how strong the contact is.
    pub fn with_wrench_scaled(&self, factor: f64) -> DerivedSample {
        DerivedSample {
            force_base: self.force_base * factor,
            torque_base: self.torque_base * factor,
            force_norm: self.force_norm * factor.abs(),
            torque_norm: self.torque_norm * factor.abs(),
            translation_power: self.translation_power * factor,
            rotation_power: self.rotation_power * factor,
            ..*self
        }
    }
}

/// Streaming computation of [`DerivedSample`]s, one sample at a time.
///
/// Definitions, for sample `k` with predecessor `k-1` and step `Δt = t_k - t_{k-1}`:
/// - `v_k = (p_k - p_{k-1}) / Δt`, a backward difference on the actual time step, so a
///   non-uniform grid or a dropped sample gives the mean velocity over the real interval.
/// - `ω_k = 2·log(q_k · q_{k-1}⁻¹) / Δt`: the rotation that carries the previous orientation
///   into the current one, applied in the base frame (`q_k = Δq · q_{k-1}`), as a rotation
///   vector per second. Both quaternions are normalised first, and `Δq` is replaced by `-Δq`
///   when its scalar part is negative, so a recorder flipping `q` to `-q` (the same rotation)
///   gives no spike and every step takes the shortest way round (steps below π).
/// - `f_base = R_k f`, `τ_base = R_k τ` with `R_k` the sensor orientation of sample `k`.
///
/// # Position discontinuities
/// A step between two consecutive input samples (on the grid or not) that would take more than
/// [`MAX_TEACHING_SPEED`] is not motion but a discontinuity of the recorded position: a frame
/// or offset change in the recorder, or a converter joining two logs. The step is replaced by
/// the motion of the step before it, and every later position is shifted by the difference,
/// so velocities, distances and depths stay those of the arm. Without this, one 5 cm jump in
/// 5 ms reads as an 11 m/s spike and a 5 cm insertion that never happened.
///
/// Odd but valid input: the first sample (or the first after [`KinematicsTracker::reset`]) has
/// `v = ω = 0`. A step `Δt ≤ 0` (repeated timestamp) or a non-finite step keeps the previous
/// velocities instead of dividing by zero. An orientation of zero or non-finite norm keeps the
/// previous orientation (identity at the start) instead of producing NaN.
///
/// # Feature grid
/// [`KinematicsTracker::on_grid`] reduces the stream to a fixed rate first, so that the
/// channels (and every feature computed from them) describe the motion the same way whatever
/// the sensor rate: a velocity differenced over 2 ms of a 500 Hz stream carries ten times the
/// noise of one over 20 ms, and the extremes of ten times as many noisy samples lie further
/// out. Grid points fall every `1/rate` seconds from the first sample; the first sample at or
/// less than 0.7 input periods (at most 0.7 grid periods) before the next grid point is taken.
/// So a 500 Hz stream and the same stream decimated to 50 Hz keep exactly the same samples, a
/// stream at the grid rate or slower keeps all of them despite jitter, and a dropped sample
/// does not shift the grid. The differences above are then taken between consecutive grid
/// samples. A sample between grid points still gets a [`DerivedSample`], with its own time and
/// the latest grid sample's channels, marked `on_grid: false`; [`crate::SlidingWindow`] and
/// [`crate::segment_features`] skip it, so a span's features are those of its grid samples.
#[derive(Clone, Debug, Default)]
pub struct KinematicsTracker {
    previous: Option<Previous>,
    /// The positions as recorded, made continuous.
    continuity: PositionContinuity,
    grid: Option<Grid>,
    /// Time of the latest sample pushed, on the grid or not.
    last_time: Option<f64>,
    /// The latest grid sample's channels.
    held: Option<DerivedSample>,
}

/// Running estimate of a stream's sample period, seconds: a slow running mean of the time
/// steps that follows a rate change within a fraction of a second but ignores jitter. A step
/// more than [`SamplePeriod::GAP_PERIODS`] typical periods long is a gap (a dropout) and does
/// not enter the estimate.
#[derive(Clone, Copy, Debug, Default)]
pub struct SamplePeriod {
    typical: Option<f64>,
}

impl SamplePeriod {
    /// How many typical periods long a step must be to count as a gap.
    pub const GAP_PERIODS: f64 = 10.0;

    /// Weight of a new step in the running mean.
    const SMOOTHING: f64 = 1.0 / 16.0;

    /// The typical period so far; `None` before the first step.
    pub fn typical(&self) -> Option<f64> {
        self.typical
    }

    /// Takes the next time step; returns the typical period if the step is a gap. A step that
    /// is not positive and finite is ignored.
    pub fn observe(&mut self, step: f64) -> Option<f64> {
        if !(step > 0.0 && step.is_finite()) {
            return None;
        }
        match self.typical {
            Some(typical) if step > Self::GAP_PERIODS * typical => Some(typical),
            Some(typical) => {
                self.typical = Some(typical + Self::SMOOTHING * (step - typical));
                None
            }
            None => {
                self.typical = Some(step);
                None
            }
        }
    }
}

/// Speed no arm reaches under a teacher's hand, m/s: people guide arms at well under 1.5 m/s
/// and collaborative arms cap Cartesian speed near 2 m/s (Franka: 1.7 m/s). Faster steps
/// between samples are discontinuities of the position signal (see [`KinematicsTracker`]).
pub const MAX_TEACHING_SPEED: f64 = 3.0;

/// Removes position steps faster than [`MAX_TEACHING_SPEED`] from a stream of positions.
#[derive(Clone, Copy, Debug, Default)]
struct PositionContinuity {
    /// The latest position as recorded.
    last_recorded: Option<Vector3<f64>>,
    /// What is subtracted from recorded positions: the sum of the removed steps.
    offset: Vector3<f64>,
    /// Velocity of the latest plausible step, which stands in for a removed one.
    velocity: Vector3<f64>,
}

impl PositionContinuity {
    /// The continuous position of a sample recorded at `recorded`, `step` seconds after the
    /// one before.
    fn push(&mut self, recorded: Vector3<f64>, step: f64) -> Vector3<f64> {
        if let Some(last) = self.last_recorded.replace(recorded) {
            let moved = recorded - last;
            if step > 0.0 && step.is_finite() && moved.iter().all(|x| x.is_finite()) {
                if moved.norm() > MAX_TEACHING_SPEED * step {
                    self.offset += moved - self.velocity * step;
                } else {
                    self.velocity = moved / step;
                }
            }
        }
        recorded - self.offset
    }
}

/// Grid points `anchor + n · period`, `n = 0, 1, …`, from the first sample.
#[derive(Clone, Copy, Debug)]
struct Grid {
    period: f64,
    /// Time of the first sample, once there is one.
    anchor: Option<f64>,
    /// Index of the next grid point to take a sample for.
    next: u64,
    /// The input's sample period.
    input_period: SamplePeriod,
}

/// How early, in input periods, a sample may come and still count for the next grid point:
/// a stream at the grid rate keeps every sample despite ±35 % jitter, and a 500 Hz stream
/// still waits for the sample on the grid point (the one 1 period early, at 0.1 grid periods,
/// is too early).
const GRID_EARLINESS: f64 = 0.7;

impl Grid {
    fn new(period: f64) -> Grid {
        Grid {
            period,
            anchor: None,
            next: 0,
            input_period: SamplePeriod::default(),
        }
    }

    /// Whether the sample at `time`, `step` seconds after the previous one, is the one to take
    /// for the next grid point (and if so, moves on to the grid point after the latest one it
    /// has reached). The grid keeps its phase: a dropped sample shifts no later grid point.
    fn admits(&mut self, time: f64, step: f64) -> bool {
        self.input_period.observe(step);
        let Some(anchor) = self.anchor else {
            self.anchor = Some(time);
            self.next = 1;
            return true;
        };
        let typical_step = self.input_period.typical().unwrap_or(0.0);
        let early = GRID_EARLINESS * typical_step.min(self.period);
        if time + early < anchor + self.next as f64 * self.period {
            return false;
        }
        // After a long step several grid points may have passed: this sample stands for the
        // latest of them.
        let reached = ((time - anchor) / self.period).floor() as u64;
        self.next = reached.max(self.next) + 1;
        true
    }
}

#[derive(Clone, Copy, Debug)]
struct Previous {
    time: f64,
    position: Vector3<f64>,
    rotation: UnitQuaternion<f64>,
    velocity: Vector3<f64>,
    angular_velocity: Vector3<f64>,
}

impl KinematicsTracker {
    /// A tracker with no history that takes every sample (no feature grid).
    pub fn new() -> Self {
        Self::default()
    }

    /// A tracker with no history on a feature grid of `rate_hz` (see the type's docs).
    ///
    /// # Panics
    /// If `rate_hz` is not a positive finite number; callers check configured rates first.
    pub fn on_grid(rate_hz: f64) -> Self {
        assert!(
            rate_hz > 0.0 && rate_hz.is_finite(),
            "feature grid rate {rate_hz} Hz is not a positive number"
        );
        Self {
            grid: Some(Grid::new(1.0 / rate_hz)),
            ..Self::default()
        }
    }

    /// Forgets the history, e.g. before the next demonstration; the grid restarts at the next
    /// sample.
    pub fn reset(&mut self) {
        self.previous = None;
        self.continuity = PositionContinuity::default();
        self.last_time = None;
        self.held = None;
        if let Some(grid) = &mut self.grid {
            *grid = Grid::new(grid.period);
        }
    }

    /// The derived channels of a whole recording, pushed one by one through this tracker (so
    /// the result equals the online path sample for sample).
    pub fn derive(mut self, samples: &[Sample]) -> Vec<DerivedSample> {
        samples.iter().map(|s| self.push(s)).collect()
    }

    /// Derives the channels of `sample` from it and the samples pushed before.
    pub fn push(&mut self, sample: &Sample) -> DerivedSample {
        let step = self
            .last_time
            .replace(sample.time)
            .map_or(0.0, |t| sample.time - t);
        let position = self.continuity.push(sample.position, step);
        let on_grid = match &mut self.grid {
            None => true,
            Some(grid) => grid.admits(sample.time, step),
        };
        if let (false, Some(held)) = (on_grid, self.held) {
            return DerivedSample {
                time: sample.time,
                on_grid: false,
                ..held
            };
        }
        let fallback_rotation = self
            .previous
            .map_or_else(UnitQuaternion::identity, |p| p.rotation);
        let rotation = normalised(sample.orientation).unwrap_or(fallback_rotation);

        let (velocity, angular_velocity) = match &self.previous {
            None => (Vector3::zeros(), Vector3::zeros()),
            Some(previous) => {
                let dt = sample.time - previous.time;
                if dt > 0.0 && dt.is_finite() {
                    (
                        (position - previous.position) / dt,
                        rotation_vector(rotation * previous.rotation.inverse()) / dt,
                    )
                } else {
                    (previous.velocity, previous.angular_velocity)
                }
            }
        };

        self.previous = Some(Previous {
            time: sample.time,
            position,
            rotation,
            velocity,
            angular_velocity,
        });

        let force_base = rotation * sample.force;
        let torque_base = rotation * sample.torque;
        let derived = DerivedSample {
            time: sample.time,
            position,
            velocity,
            angular_velocity,
            force_base,
            torque_base,
            speed: velocity.norm(),
            angular_speed: angular_velocity.norm(),
            force_norm: sample.force.norm(),
            torque_norm: sample.torque.norm(),
            translation_power: force_base.dot(&velocity),
            rotation_power: torque_base.dot(&angular_velocity),
            on_grid: true,
        };
        self.held = Some(derived);
        derived
    }
}

/// `q / |q|`, or `None` when `q` has no direction (zero, infinite or NaN norm).
fn normalised(q: Quaternion<f64>) -> Option<UnitQuaternion<f64>> {
    let norm = q.norm();
    (norm.is_finite() && norm > 0.0).then(|| UnitQuaternion::new_unchecked(q / norm))
}

/// The rotation vector (axis · angle, radians) of a unit quaternion, taking the shorter of the
/// two equivalent rotations `q` and `-q`.
fn rotation_vector(q: UnitQuaternion<f64>) -> Vector3<f64> {
    let (w, axis_part) = if q.w < 0.0 {
        (-q.w, -q.imag())
    } else {
        (q.w, q.imag())
    };
    let half_sine = axis_part.norm();
    if half_sine == 0.0 {
        return Vector3::zeros();
    }
    // atan2 rather than acos(w): accurate for the tiny angles of one sample period at 2 kHz.
    let angle = 2.0 * half_sine.atan2(w);
    axis_part * (angle / half_sine)
}

#[cfg(test)]
mod tests {
    use super::*;

    use skillseg_core::GripperState;
    use skillseg_core::nalgebra::Unit;

    fn sample(time: f64, position: Vector3<f64>, orientation: Quaternion<f64>) -> Sample {
        Sample {
            time,
            position,
            orientation,
            force: Vector3::zeros(),
            torque: Vector3::zeros(),
            gripper_width: 0.08,
            gripper_state: GripperState::NoObject,
        }
    }

    /// Times on an irregular grid: steps between 3 ms and 37 ms.
    fn irregular_times(count: usize) -> Vec<f64> {
        let mut t = 0.7;
        (0..count)
            .map(|k| {
                t += 0.003 + 0.034 * (((k * 7919) % 97) as f64 / 96.0);
                t
            })
            .collect()
    }

    #[test]
    fn constant_velocity_on_a_non_uniform_grid_is_recovered() {
        let velocity = Vector3::new(0.12, -0.05, 0.31);
        let start = Vector3::new(0.4, 0.1, 0.3);
        let times = irregular_times(200);
        let samples: Vec<Sample> = times
            .iter()
            .map(|&t| sample(t, start + velocity * t, Quaternion::identity()))
            .collect();
        let derived = KinematicsTracker::new().derive(&samples);
        assert_eq!(derived[0].velocity, Vector3::zeros());
        for d in &derived[1..] {
            assert!((d.velocity - velocity).norm() < 1e-9, "{:?}", d.velocity);
            assert!((d.speed - velocity.norm()).abs() < 1e-9);
            assert_eq!(d.angular_speed, 0.0);
        }
    }

    /// A recorder that shifts its position frame mid-stream (HIRO's converted trials jump
    /// 5.6 cm in 5 ms at contact) must not read as motion, at any rate and on the grid.
    #[test]
    fn a_position_jump_is_removed_and_real_fast_motion_kept() {
        let velocity = Vector3::new(0.08, 0.0, -0.02);
        let jump = Vector3::new(-0.007, -0.002, 0.055);
        for (rate_hz, tracker) in [
            (200.0, KinematicsTracker::new()),
            (1000.0, KinematicsTracker::on_grid(50.0)),
        ] {
            let samples: Vec<Sample> = (0..400)
                .map(|k| {
                    let t = k as f64 / rate_hz;
                    let shift = if k >= 150 { jump } else { Vector3::zeros() };
                    sample(t, velocity * t + shift, Quaternion::identity())
                })
                .collect();
            let derived = tracker.derive(&samples);
            let on_grid = derived
                .iter()
                .zip(&samples)
                .skip(1)
                .filter(|(d, _)| d.on_grid);
            for (d, s) in on_grid {
                assert!((d.velocity - velocity).norm() < 1e-9, "{rate_hz} Hz: {d:?}");
                let continuous = velocity * s.time;
                assert!(
                    (d.position - continuous).norm() < 1e-9,
                    "{rate_hz} Hz: {d:?}"
                );
            }
        }
        // 2.5 m/s is fast for a hand-guided arm, but possible: it stays motion.
        let fast = Vector3::new(2.5, 0.0, 0.0);
        let samples: Vec<Sample> = (0..50)
            .map(|k| {
                sample(
                    k as f64 * 0.02,
                    fast * (k as f64 * 0.02),
                    Quaternion::identity(),
                )
            })
            .collect();
        let derived = KinematicsTracker::new().derive(&samples);
        assert!((derived[49].position - samples[49].position).norm() < 1e-12);
        assert!((derived[49].velocity - fast).norm() < 1e-9);
    }

    #[test]
    fn known_rotation_rate_gives_its_angular_speed_and_axis() {
        let rate = 1.3; // rad/s
        let axis = Unit::new_normalize(Vector3::new(1.0, -2.0, 0.5));
        let base = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.1);
        let times = irregular_times(300);
        let samples: Vec<Sample> = times
            .iter()
            .map(|&t| {
                // Rotating about a base-frame axis: q(t) = exp(rate·t·axis) · q0.
                let q = UnitQuaternion::from_axis_angle(&axis, rate * t) * base;
                sample(t, Vector3::zeros(), q.into_inner())
            })
            .collect();
        let derived = KinematicsTracker::new().derive(&samples);
        for d in &derived[1..] {
            assert!((d.angular_speed - rate).abs() < 1e-9, "{}", d.angular_speed);
            assert!((d.angular_velocity - axis.into_inner() * rate).norm() < 1e-9);
        }
    }

    #[test]
    fn quaternion_sign_flip_and_scale_give_no_spike() {
        let rate = 0.8;
        let axis = Vector3::z_axis();
        let samples: Vec<Sample> = (0..100)
            .map(|k| {
                let t = k as f64 * 0.02;
                let q = UnitQuaternion::from_axis_angle(&axis, rate * t).into_inner();
                // Every third sample is recorded as -q, every fifth off unit length.
                let sign = if k % 3 == 0 { -1.0 } else { 1.0 };
                let scale = if k % 5 == 0 { 1.7 } else { 1.0 };
                sample(t, Vector3::zeros(), q * (sign * scale))
            })
            .collect();
        for d in &KinematicsTracker::new().derive(&samples)[1..] {
            assert!((d.angular_speed - rate).abs() < 1e-9, "{}", d.angular_speed);
        }
    }

    #[test]
    fn held_weight_appears_as_minus_m_g_z_in_the_base_frame() {
        let mass = 1.5;
        let weight_base = Vector3::new(0.0, 0.0, -mass * 9.81);
        for (roll, pitch, yaw) in [(0.0, 0.0, 0.0), (3.1, 0.2, -0.7), (-1.2, 1.0, 2.5)] {
            let rotation = UnitQuaternion::from_euler_angles(roll, pitch, yaw);
            // A wrist sensor reports the weight in its own frame: f_sensor = R⁻¹ · f_base.
            let mut s = sample(1.0, Vector3::zeros(), rotation.into_inner());
            s.force = rotation.inverse() * weight_base;
            let d = KinematicsTracker::new().push(&s);
            assert!(
                (d.force_base - weight_base).norm() < 1e-12,
                "{:?}",
                d.force_base
            );
            assert!((d.force_norm - mass * 9.81).abs() < 1e-12);
        }
    }

    #[test]
    fn powers_are_base_frame_dot_products() {
        let rotation = UnitQuaternion::from_euler_angles(0.4, -0.3, 0.9);
        let mut first = sample(0.0, Vector3::zeros(), rotation.into_inner());
        first.force = Vector3::new(1.0, 2.0, 3.0);
        let mut second = first;
        second.time = 0.5;
        second.position = Vector3::new(0.1, 0.0, -0.2);
        let mut tracker = KinematicsTracker::new();
        tracker.push(&first);
        let d = tracker.push(&second);
        let expected = (rotation * second.force).dot(&Vector3::new(0.2, 0.0, -0.4));
        assert!((d.translation_power - expected).abs() < 1e-12);
        assert_eq!(d.rotation_power, 0.0);
    }

    #[test]
    fn repeated_timestamp_and_zero_quaternion_give_no_nan() {
        let mut tracker = KinematicsTracker::new();
        let q = Quaternion::identity();
        tracker.push(&sample(0.0, Vector3::zeros(), q));
        let moving = tracker.push(&sample(0.1, Vector3::new(0.01, 0.0, 0.0), q));
        let repeated = tracker.push(&sample(0.1, Vector3::new(0.02, 0.0, 0.0), q));
        assert_eq!(repeated.velocity, moving.velocity);
        let degenerate = tracker.push(&sample(
            0.2,
            Vector3::zeros(),
            Quaternion::new(0.0, 0.0, 0.0, 0.0),
        ));
        assert!(degenerate.angular_speed == 0.0 && degenerate.speed.is_finite());
    }

    /// A moving, rotating, pushing sample at `t`, the same function of time at every rate.
    fn motion(t: f64) -> Sample {
        let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.9 * t).into_inner();
        let mut s = sample(t, Vector3::new(0.1 * t, (3.0 * t).sin() * 0.02, 0.3), q);
        s.force = Vector3::new(0.0, (7.0 * t).cos(), 4.0 + (11.0 * t).sin());
        s
    }

    #[test]
    fn on_a_grid_a_500_hz_stream_derives_what_its_50_hz_decimation_does() {
        let fast: Vec<Sample> = (0..5000).map(|k| motion(k as f64 / 500.0)).collect();
        let slow: Vec<Sample> = fast.iter().step_by(10).copied().collect();
        let fast_derived = KinematicsTracker::on_grid(50.0).derive(&fast);
        let slow_derived = KinematicsTracker::on_grid(50.0).derive(&slow);
        assert!(slow_derived.iter().all(|d| d.on_grid));
        let on_grid: Vec<DerivedSample> =
            fast_derived.iter().filter(|d| d.on_grid).copied().collect();
        assert_eq!(on_grid, slow_derived);
        // Between grid points a sample holds the latest grid sample's channels, at its own time.
        for (k, d) in fast_derived.iter().enumerate() {
            let grid = &fast_derived[k - k % 10];
            assert_eq!(d.time, fast[k].time);
            assert_eq!((d.velocity, d.force_norm), (grid.velocity, grid.force_norm));
        }
        // Features skip the held samples, so both rates describe a span identically.
        let (mut fast_features, mut slow_features) =
            ([0.0; crate::FEATURE_COUNT], [0.0; crate::FEATURE_COUNT]);
        crate::segment_features(&fast_derived[1200..3605], &mut fast_features);
        crate::segment_features(&slow_derived[120..361], &mut slow_features);
        assert_eq!(fast_features, slow_features);
        let mut window = crate::SlidingWindow::new(&crate::WindowConfig::default());
        let fast_window = fast_derived
            .iter()
            .map(|d| *window.push(*d))
            .last()
            .unwrap();
        window.reset();
        let slow_window = slow_derived
            .iter()
            .map(|d| *window.push(*d))
            .last()
            .unwrap();
        assert_eq!(fast_window, slow_window);
    }

    #[test]
    fn a_jittery_stream_at_the_grid_rate_or_slower_keeps_every_sample() {
        for rate in [50.0, 33.0, 7.5] {
            let samples: Vec<Sample> = (0..600)
                .map(|k| {
                    // ±30 % jitter of the period, deterministic.
                    let jitter = 0.3 * (((k * 7919) % 101) as f64 / 50.0 - 1.0);
                    motion((k as f64 + jitter) / rate)
                })
                .collect();
            let derived = KinematicsTracker::on_grid(50.0).derive(&samples);
            assert!(derived.iter().all(|d| d.on_grid), "{rate} Hz");
            assert_eq!(derived, KinematicsTracker::new().derive(&samples));
        }
    }

    #[test]
    fn after_a_gap_the_grid_takes_the_next_sample_and_keeps_its_phase() {
        let mut times: Vec<f64> = (0..50).map(|k| k as f64 / 1000.0).collect();
        // 0.7 s missing, then 1 kHz again from 0.7502 s.
        times.extend((0..100).map(|k| 0.7502 + k as f64 / 1000.0));
        let samples: Vec<Sample> = times.iter().map(|&t| motion(t)).collect();
        let taken: Vec<f64> = KinematicsTracker::on_grid(50.0)
            .derive(&samples)
            .iter()
            .filter(|d| d.on_grid)
            .map(|d| d.time)
            .collect();
        let expected = [
            0.0, 0.02, 0.04, 0.7502, 0.7602, 0.7802, 0.8002, 0.8202, 0.8402,
        ];
        assert_eq!(taken.len(), expected.len(), "{taken:?}");
        for (t, e) in taken.iter().zip(expected) {
            assert!((t - e).abs() < 1e-9, "{taken:?}");
        }
    }

    #[test]
    fn a_scaled_wrench_changes_the_force_channels_and_not_the_motion() {
        let samples: Vec<Sample> = (0..5)
            .map(|i| {
                let t = i as f64 * 0.02;
                Sample {
                    force: Vector3::new(1.0, -2.0, 4.0 + t),
                    torque: Vector3::new(0.1, 0.0, -0.2),
                    ..sample(t, Vector3::new(0.1 * t, 0.0, 0.3), Quaternion::identity())
                }
            })
            .collect();
        for derived in KinematicsTracker::new().derive(&samples) {
            let scaled = derived.with_wrench_scaled(3.0);
            assert_eq!(scaled.force_base, derived.force_base * 3.0);
            assert_eq!(scaled.torque_norm, derived.torque_norm * 3.0);
            assert_eq!(scaled.translation_power, derived.translation_power * 3.0);
            assert_eq!(scaled.velocity, derived.velocity);
            assert_eq!(scaled.position, derived.position);
            assert_eq!(scaled.time, derived.time);
        }
    }
}
