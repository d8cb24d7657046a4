//! The wrench baseline that contact is measured against.
//!
//! The reference is the wrench of the *empty* gripper in free motion: force in the robot base
//! frame (where gravity, and with it a held object's weight, is constant whatever the
//! orientation), torque in the sensor frame (where the sensor's bias lives; a held object's
//! torque is a small lever-arm effect well below the torque threshold).
//!
//! * It is acquired at the start as a per-component median over a short warm-up (a median, so
//!   that a sensor spike among the first samples does not bias it).
//! * It then follows slow sensor drift with an exponential average, but only while the wrench is
//!   quiet (deviation below the onset band), no contact is open and the fingers are at rest. A
//!   slowly rising press leaves the quiet band long before it reaches the threshold, so at most
//!   the part of it inside the band, for as long as it stays there, leaks into the baseline.
//! * If the wrench instead settles off the baseline but below contact for `baseline_recovery_s`
//!   (a sensor offset after a heavy load, a contact that never fully released), the baseline
//!   jumps to the mean of that stretch, so it cannot stay stuck outside the quiet band. A press
//!   that takes longer than that to climb from the band to the threshold is lost this way; the
//!   default (5 s) is well beyond a careful press (1-2 s).
//! * A held object is **not** absorbed into it. After a pick the object rests on the table until
//!   lift-off, then its weight (and inertia) appear; instead of re-taring, a force of up to the
//!   object's weight along the weight's direction is attributed to the object while it is held:
//!   up to `max_payload_n`, or the weight measured as the object left the table if that is more
//!   (see [`SymbolicParams::max_measured_payload_n`]). This keeps the natural meaning of a press
//!   with a held object — the table's push beyond the object's weight — and setting the object
//!   down gently reads as no contact at all, where a re-tared baseline would read the object's
//!   whole weight as a push.
//! * A recording that starts already holding an object acquires its baseline with the object
//!   (its weight, if any, is then part of the reference, as a tared sensor would have it); after
//!   that object is placed, the empty-gripper baseline is acquired afresh.
//!
//! The direction in which a held object's weight reads is a parameter, since sensors differ in
//! sign convention (by default up, as for the wrench the sensor flange exerts on the tool).

use crate::{PAYLOAD_SETTLE_S, SymbolicParams};
use skillseg_core::nalgebra::Vector3;
use skillseg_core::{GripperState, Sample};

/// The wrench a sample is measured by: force in the base frame, torque in the sensor frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Wrench {
    pub(crate) force_base: Vector3<f64>,
    pub(crate) torque_sensor: Vector3<f64>,
}

/// A first-order low-pass of the wrench with a time constant in seconds (see
/// [`SymbolicParams::wrench_smoothing_s`]), on the actual time steps.
#[derive(Clone, Debug, Default)]
pub(crate) struct WrenchFilter {
    state: Option<Wrench>,
}

impl WrenchFilter {
    pub(crate) fn reset(&mut self) {
        self.state = None;
    }

    /// The filtered wrench, given the next raw one `step` seconds after the previous.
    pub(crate) fn push(&mut self, raw: Wrench, step: f64, time_constant: f64) -> Wrench {
        let filtered = match self.state {
            Some(state) if time_constant > 0.0 => {
                let alpha = 1.0 - (-step / time_constant).exp();
                Wrench {
                    force_base: state.force_base + (raw.force_base - state.force_base) * alpha,
                    torque_sensor: state.torque_sensor
                        + (raw.torque_sensor - state.torque_sensor) * alpha,
                }
            }
            _ => raw,
        };
        self.state = Some(filtered);
        filtered
    }
}

/// A sample's deviation from the baseline.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Deviation {
    /// Force deviation in the base frame, after the payload allowance, newtons.
    pub(crate) force: Vector3<f64>,
    /// Torque deviation in the sensor frame, newton-metres.
    pub(crate) torque: Vector3<f64>,
    /// The contact level: `max(|Δf| / f_th, |Δτ| / τ_th)`, the larger deviation in units of its
    /// threshold (1 = at the threshold).
    pub(crate) level: f64,
}

/// A run of samples off the baseline but below contact.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Offset {
    since: f64,
    samples: usize,
    force: Vector3<f64>,
    torque: Vector3<f64>,
}

/// The free-motion median a recording starts from: the one at which the noise floor's threshold
/// is the fixed threshold, so that a recording is measured as without it until its free motion
/// has shown how quiet it is.
fn initial_free_motion_median(params: &SymbolicParams) -> f64 {
    params
        .noise_floor
        .map_or(0.0, |floor| params.force_threshold_n / floor.multiple)
}

/// The weight of a held object, measured as it leaves the table: the force along the weight's
/// direction is followed upwards (a lift-off only adds weight, and the inertia of the lift a
/// little more), and once it has risen beyond the fixed allowance and then not risen for
/// [`PAYLOAD_SETTLE_S`], the weight is settled. A later pull along the weight's direction (a
/// hand, a part that sticks) is then measured as contact, not taken for more weight. Objects
/// lighter than the fixed allowance never settle: the allowance covers them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct PayloadScale {
    /// The highest force along the weight's direction so far, newtons.
    weight_n: f64,
    /// When it last rose, seconds.
    last_rise: f64,
    settled: bool,
}

impl PayloadScale {
    /// Takes the force along the weight's direction of a held sample at `time`.
    fn observe(&mut self, along: f64, time: f64, params: &SymbolicParams) {
        if self.settled || along > params.max_measured_payload_n {
            return;
        }
        if along > self.weight_n {
            self.weight_n = along;
            self.last_rise = time;
        } else if self.weight_n > params.max_payload_n && time - self.last_rise >= PAYLOAD_SETTLE_S
        {
            self.settled = true;
        }
    }
}

/// How far across the weight's direction a held object's weight may read, as a share of the
/// weight (0.2: about 11°): a sensor mounted a few degrees off the flange, and its bias turning
/// with the wrist, read a 12 N weight with 1-2 N across the vertical, a contact on a quiet
/// sensor.
const PAYLOAD_CROSS_SHARE: f64 = 0.2;

/// Tracks the reference wrench and measures a sample's deviation from it.
#[derive(Clone, Debug)]
pub(crate) struct WrenchBaseline {
    force_base: Vector3<f64>,
    torque_sensor: Vector3<f64>,
    /// Warm-up samples `[f_base; τ_sensor]`, capacity fixed at construction.
    warmup: Vec<[f64; 6]>,
    /// Sorting space for the warm-up median, capacity fixed at construction.
    scratch: Vec<f64>,
    /// Time of the first warm-up sample, while acquiring.
    warmup_start: Option<f64>,
    acquiring: bool,
    /// The baseline was acquired while already holding an object.
    includes_payload: bool,
    /// An object picked up during the recording is held: its weight is excused.
    payload_excused: bool,
    /// The held object's weight as measured so far (see [`PayloadScale`]).
    payload: PayloadScale,
    /// The run of offset samples in progress.
    offset: Option<Offset>,
    /// Unit vector along which a held object's weight reads, base frame.
    payload_direction: Vector3<f64>,
    /// The force threshold in effect, newtons: `force_threshold_n`, or lower as the noise floor
    /// allows.
    force_threshold_n: f64,
    /// Running median of the force deviation in free motion, newtons (see [`NoiseFloor`]).
    ///
    /// [`NoiseFloor`]: crate::NoiseFloor
    free_motion_median_n: f64,
}

impl WrenchBaseline {
    pub(crate) fn new(params: &SymbolicParams) -> Self {
        let warmup = Vec::with_capacity(params.warmup_capacity());
        WrenchBaseline {
            force_base: Vector3::zeros(),
            torque_sensor: Vector3::zeros(),
            scratch: Vec::with_capacity(warmup.capacity()),
            warmup,
            warmup_start: None,
            acquiring: true,
            includes_payload: false,
            payload_excused: false,
            payload: PayloadScale::default(),
            offset: None,
            payload_direction: params.payload_direction_base.normalize(),
            force_threshold_n: params.force_threshold_n,
            free_motion_median_n: initial_free_motion_median(params),
        }
    }

    /// Starts over as for a new recording, keeping the buffers.
    pub(crate) fn reset(&mut self, params: &SymbolicParams) {
        self.restart_acquisition();
        self.payload_excused = false;
        self.payload = PayloadScale::default();
        self.includes_payload = false;
        self.force_threshold_n = params.force_threshold_n;
        self.free_motion_median_n = initial_free_motion_median(params);
    }

    /// The level a contact starts above: the force threshold in effect in units of the fixed
    /// one (1 without a noise floor). Levels stay measured against the fixed threshold, so that
    /// the onset band, and with it the baseline's tracking and the onset refinement, do not sink
    /// into the noise with the threshold.
    pub(crate) fn trigger_level(&self, params: &SymbolicParams) -> f64 {
        self.force_threshold_n / params.force_threshold_n
    }

    /// Moves the free-motion median a step `dt` towards a sample's deviation while no contact is
    /// open or being confirmed, and the threshold with it.
    pub(crate) fn note_free_motion(
        &mut self,
        deviation: &Deviation,
        dt: f64,
        params: &SymbolicParams,
    ) {
        let Some(floor) = &params.noise_floor else {
            return;
        };
        let lowest_n = floor.lowest_threshold_n(params);
        let factor = (dt / floor.time_constant_s).exp();
        let magnitude = deviation.force.norm();
        if magnitude > self.free_motion_median_n {
            self.free_motion_median_n = (self.free_motion_median_n * factor).min(magnitude);
        } else {
            // Below where the threshold reaches its minimum the median no longer matters; held
            // there, it cannot shrink to zero on noiseless data, from where no factor brings it back.
            self.free_motion_median_n = (self.free_motion_median_n / factor)
                .max(magnitude)
                .max(lowest_n / floor.multiple);
        }
        self.force_threshold_n =
            (floor.multiple * self.free_motion_median_n).clamp(lowest_n, params.force_threshold_n);
    }

    fn restart_acquisition(&mut self) {
        self.offset = None;
        self.warmup.clear();
        self.warmup_start = None;
        self.acquiring = true;
    }

    /// Whether the baseline is still being acquired (no contact can be measured yet).
    pub(crate) fn is_acquiring(&self) -> bool {
        self.acquiring
    }

    /// Feeds a sample to the warm-up while acquiring; completes the acquisition once the warm-up
    /// time has passed or the buffer is full.
    pub(crate) fn acquire(&mut self, sample: &Sample, wrench: &Wrench, params: &SymbolicParams) {
        let start = *self.warmup_start.get_or_insert(sample.time);
        if self.warmup.len() < self.warmup.capacity() {
            let (f, t) = (&wrench.force_base, &wrench.torque_sensor);
            self.warmup.push([f.x, f.y, f.z, t.x, t.y, t.z]);
        }
        let done = sample.time - start >= params.baseline_warmup_s
            || self.warmup.len() == self.warmup.capacity();
        if done {
            let mut median = [0.0; 6];
            for (component, value) in median.iter_mut().enumerate() {
                self.scratch.clear();
                self.scratch
                    .extend(self.warmup.iter().map(|w| w[component]));
                let mid = self.scratch.len() / 2;
                let (_, m, _) = self.scratch.select_nth_unstable_by(mid, f64::total_cmp);
                *value = *m;
            }
            self.force_base = Vector3::new(median[0], median[1], median[2]);
            self.torque_sensor = Vector3::new(median[3], median[4], median[5]);
            self.includes_payload =
                sample.gripper_state == GripperState::Holding && !self.payload_excused;
            self.acquiring = false;
        }
    }

    /// The deviation of a sample's wrench from the baseline, with a held object's weight
    /// excused.
    pub(crate) fn deviation(
        &self,
        sample: &Sample,
        wrench: &Wrench,
        params: &SymbolicParams,
    ) -> Deviation {
        let mut force = wrench.force_base - self.force_base;
        if self.payload_excused && sample.gripper_state == GripperState::Holding {
            let direction = self.payload_direction;
            let along = force.dot(&direction);
            if along > 0.0 {
                let excused = along.min(params.max_payload_n.max(self.payload.weight_n));
                force -= direction * excused;
                let across = force - direction * force.dot(&direction);
                let slack = PAYLOAD_CROSS_SHARE * excused;
                let across_n = across.norm();
                if across_n > 0.0 {
                    force -= across * (across_n.min(slack) / across_n);
                }
            }
        }
        let torque = wrench.torque_sensor - self.torque_sensor;
        Deviation {
            force,
            torque,
            level: (force.norm() / params.force_threshold_n)
                .max(torque.norm() / params.torque_threshold_nm),
        }
    }

    /// Weighs a held object on a sample's wrench (before [`WrenchBaseline::deviation`]): while
    /// an object picked up during the recording is held and its weight is not yet settled, the
    /// measured weight follows the force along the weight's direction upwards.
    pub(crate) fn weigh_payload(
        &mut self,
        sample: &Sample,
        wrench: &Wrench,
        params: &SymbolicParams,
    ) {
        if self.payload_excused && sample.gripper_state == GripperState::Holding {
            let force = wrench.force_base - self.force_base;
            self.payload
                .observe(force.dot(&self.payload_direction), sample.time, params);
        }
    }

    /// Moves the baseline a step `dt` towards a quiet sample in free motion (an exponential
    /// average). It moves by the deviation *after* the payload allowance, so a held object's
    /// weight never leaks into the empty-gripper reference.
    pub(crate) fn track(&mut self, deviation: &Deviation, dt: f64, params: &SymbolicParams) {
        let alpha = 1.0 - (-dt / params.baseline_time_constant_s).exp();
        self.force_base += deviation.force * alpha;
        self.torque_sensor += deviation.torque * alpha;
        self.offset = None;
    }

    /// Accumulates a sample in free motion that is neither quiet nor a contact. Once such samples
    /// have lasted `baseline_recovery_s` without a break, the baseline has shifted (a sensor
    /// offset after a load, say) and jumps by their mean deviation. Returns whether it did.
    pub(crate) fn note_offset(
        &mut self,
        deviation: &Deviation,
        time: f64,
        params: &SymbolicParams,
    ) -> bool {
        let offset = self.offset.get_or_insert(Offset {
            since: time,
            samples: 0,
            force: Vector3::zeros(),
            torque: Vector3::zeros(),
        });
        offset.samples += 1;
        offset.force += deviation.force;
        offset.torque += deviation.torque;
        if time - offset.since < params.baseline_recovery_s {
            return false;
        }
        let count = offset.samples as f64;
        self.force_base += offset.force / count;
        self.torque_sensor += offset.torque / count;
        self.offset = None;
        true
    }

    /// Breaks a run of offset samples (a contact, moving fingers).
    pub(crate) fn interrupt_offset(&mut self) {
        self.offset = None;
    }

    /// A pick finished: its object's weight will appear at lift-off and is excused from then on.
    /// An object held since before the baseline was acquired is already part of it.
    pub(crate) fn on_pick(&mut self) {
        if !self.includes_payload {
            self.payload_excused = true;
            self.payload = PayloadScale::default();
        }
    }

    /// A place finished: nothing is held any more. A baseline that contained the object is
    /// acquired again.
    pub(crate) fn on_place(&mut self) {
        self.payload_excused = false;
        self.payload = PayloadScale::default();
        if self.includes_payload {
            self.includes_payload = false;
            self.restart_acquisition();
        }
    }
}
