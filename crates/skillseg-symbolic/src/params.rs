use skillseg_core::nalgebra::Vector3;
use std::fmt;

/// Hyper-parameters of the symbolic recogniser. All durations are in seconds, so the same values
/// work at any sample rate. Check them once with [`SymbolicParams::check`] (the recogniser's
/// constructor does).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SymbolicParams {
    /// Contact threshold on the force deviation `|Δf|`, newtons (paper: 5 N).
    pub force_threshold_n: f64,
    /// Contact threshold on the torque deviation `|Δτ|`, newton-metres (paper: 2 Nm).
    pub torque_threshold_nm: f64,
    /// Hysteresis as a fraction of the thresholds: a contact is released only once the wrench
    /// falls below `(1 - hysteresis) ×` threshold, so noise around the threshold does not chatter.
    pub hysteresis: f64,
    /// How long the wrench must stay past a threshold (above the release level for a rising
    /// edge, below the threshold for a falling edge) before the edge counts, seconds. Rejects
    /// single-sample spikes and short dips.
    pub debounce_s: f64,
    /// Time constant of a first-order low-pass on the wrench before its deviation is measured,
    /// seconds; 0 measures the raw samples. Sensor noise is white per sample, so without it a
    /// 500 Hz stream gives ten times as many noisy samples the chance to cross a threshold
    /// within the debounce time as the same motion at 50 Hz; 10 ms evens that out while
    /// delaying a real edge by about as much. Model files written before this setting existed
    /// load with the default.
    #[serde(default = "default_wrench_smoothing_s")]
    pub wrench_smoothing_s: f64,
    /// The baseline band as a fraction of the thresholds: a confirmed contact starts where the
    /// wrench deviation last rose above `onset_level ×` threshold and ends where it first drops
    /// back below it. Also the "quiet" gate below which the baseline may adapt.
    pub onset_level: f64,
    /// How far the onset may be moved back from the threshold crossing, and how long after the
    /// falling edge the recogniser waits for the wrench to return to its baseline, seconds.
    pub max_refine_s: f64,
    /// A contact that starts within this time after the previous one ended (with no gripper
    /// motion between) continues it, seconds; 0 reports every contact on its own.
    pub merge_gap_s: f64,
    /// Time constant of the baseline's slow tracking of sensor drift during quiet free motion,
    /// seconds.
    pub baseline_time_constant_s: f64,
    /// How long the wrench may sit off its baseline (above the onset band) in free motion
    /// without becoming a contact before the baseline is moved there, seconds.
    pub baseline_recovery_s: f64,
    /// Length of the initial baseline acquisition (a per-component median), seconds. Contact
    /// detection starts after it.
    pub baseline_warmup_s: f64,
    /// The heaviest held object's weight, newtons (0.5 kg ≈ 4.9 N). While an object picked up
    /// during the recording is held, a force up to this size along `payload_direction_base` is
    /// attributed to it.
    pub max_payload_n: f64,
    /// The heaviest held object whose weight is *measured*, newtons; 0 measures none. An object
    /// heavier than `max_payload_n` (a 1.3 kg part is 13 N) would otherwise read as contact from
    /// lift-off to release, and every skill done while holding it would vanish into that one
    /// contact. After a pick, the force along `payload_direction_base` is followed upwards as
    /// the object leaves the table, and once it has risen beyond `max_payload_n` and then not
    /// risen for [`PAYLOAD_SETTLE_S`], the weight it reached is held as the object's until the
    /// place. Model files written before this setting existed measured none.
    #[serde(default)]
    pub max_measured_payload_n: f64,
    /// The direction in the robot base frame along which a held object's weight reads (the
    /// opposite of where a push on the tool from below reads). The sign depends on the sensor's
    /// convention; the default, up (+z), is that of a sensor reporting the wrench its flange
    /// exerts on the tool, as the simulator does. Only its direction matters.
    pub payload_direction_base: Vector3<f64>,
    /// Finger opening at or below which empty fingers count as closed, metres.
    pub closed_width_m: f64,
    /// Highest sample rate the history buffers are sized for, Hz. Above it the onset refinement
    /// reaches back proportionally less far.
    pub max_rate_hz: f64,
    /// A force threshold that follows the recording's own free-motion noise, below
    /// `force_threshold_n`; `None` keeps `force_threshold_n` throughout (the paper, and model
    /// files written before this setting existed).
    #[serde(default)]
    pub noise_floor: Option<NoiseFloor>,
}

/// Lowers the force threshold of a quiet recording towards its noise floor, as a radar's
/// constant-false-alarm-rate detector does: the threshold is `multiple` times the running
/// median of the force deviation in free motion, between `min_threshold_n` and the fixed
/// `force_threshold_n` (where it starts). A light sensor on a light tool shows a 1.5 N search
/// against 0.3 N of free-motion noise plainly; a fixed threshold that must also stay clear of a
/// heavy tool's inertia misses it.
///
/// The median is tracked multiplicatively, a factor `exp(±dt / time_constant_s)` a sample
/// towards the deviation, and only while no contact is open or being confirmed: a light contact
/// that never crosses the threshold raises it by at most `exp(duration / time_constant_s)`
/// while it lasts, and the median of free motion returns after it.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NoiseFloor {
    /// The threshold in units of the free-motion median deviation.
    pub multiple: f64,
    /// The lowest threshold, newtons: about a sensor's resolution under a moving tool. In effect
    /// never above `force_threshold_n`, nor so low that a contact's release level would lie in
    /// the onset band (see [`NoiseFloor::lowest_threshold_n`]).
    pub min_threshold_n: f64,
    /// How fast the median follows the deviation, seconds.
    pub time_constant_s: f64,
}

impl NoiseFloor {
    /// The lowest threshold in effect with `params`, newtons: `min_threshold_n`, raised to where
    /// the release level `(1 - hysteresis)` of it clears the onset band
    /// (`onset_level × force_threshold_n`), so that a light contact still begins and ends outside
    /// the band the onset refinement walks back to; at most `force_threshold_n`.
    pub fn lowest_threshold_n(&self, params: &SymbolicParams) -> f64 {
        let onset_band_n = params.onset_level * params.force_threshold_n;
        self.min_threshold_n
            .max(onset_band_n / (1.0 - params.hysteresis))
            .min(params.force_threshold_n)
    }
}

impl Default for NoiseFloor {
    /// Five times the median (in the free motion of every simulated setup family the
    /// deviation's 99th percentile is 4-6 times its median: what exceeds five times it for the
    /// debounce time is rarely noise), at least 1 N, following over 10 s.
    fn default() -> Self {
        NoiseFloor {
            multiple: 5.0,
            min_threshold_n: 1.0,
            time_constant_s: 10.0,
        }
    }
}

fn default_wrench_smoothing_s() -> f64 {
    0.01
}

/// The contact threshold of the default (exact) recogniser, newtons. The paper's 5 N misses light
/// contacts: clearance pegs searched at 1.5-4 N and pushed home at 3-6 N, light presses and user
/// touches. Free motion stays clear of 3 N: the force deviation's 99.9th percentile in free
/// motion is 1.4-2.1 N in every simulated setup family (tool inertia, noise, drift and bias
/// together), and the real HIRO approaches reach at most 2.7 N.
pub const LIGHT_CONTACT_THRESHOLD_N: f64 = 3.0;

/// The heaviest held object the default recogniser measures, newtons: about the rated payload
/// of a collaborative arm (5 kg).
pub const MAX_MEASURED_PAYLOAD_N: f64 = 50.0;

/// How long a held object's weight must have stopped rising before it is taken as measured,
/// seconds: longer than a lift-off (the part leaves the table within a few tenths of a second
/// of the arm starting upwards), short against the carry that follows.
pub const PAYLOAD_SETTLE_S: f64 = 1.0;

impl SymbolicParams {
    /// The paper's settings with the contact threshold at [`LIGHT_CONTACT_THRESHOLD_N`], lowered
    /// towards a quiet recording's noise floor ([`NoiseFloor::default`]): what the default
    /// recogniser uses.
    pub fn light_contact() -> Self {
        SymbolicParams {
            force_threshold_n: LIGHT_CONTACT_THRESHOLD_N,
            noise_floor: Some(NoiseFloor::default()),
            max_measured_payload_n: MAX_MEASURED_PAYLOAD_N,
            ..SymbolicParams::default()
        }
    }
}

impl Default for SymbolicParams {
    /// The paper's settings (5 N, 2 Nm).
    fn default() -> Self {
        SymbolicParams {
            force_threshold_n: 5.0,
            torque_threshold_nm: 2.0,
            hysteresis: 0.2,
            debounce_s: 0.02,
            wrench_smoothing_s: default_wrench_smoothing_s(),
            onset_level: 0.15,
            max_refine_s: 2.0,
            merge_gap_s: 0.5,
            baseline_time_constant_s: 5.0,
            baseline_recovery_s: 5.0,
            baseline_warmup_s: 0.2,
            max_payload_n: 5.0,
            max_measured_payload_n: 0.0,
            payload_direction_base: Vector3::z(),
            closed_width_m: 0.01,
            max_rate_hz: 2000.0,
            noise_floor: None,
        }
    }
}

/// A [`SymbolicParams`] field with an unusable value.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamError {
    /// The field's name.
    pub field: &'static str,
    /// Its value.
    pub value: f64,
    /// What it must satisfy.
    pub requirement: &'static str,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "symbolic parameter {} = {} must be {}",
            self.field, self.value, self.requirement
        )
    }
}

impl std::error::Error for ParamError {}

/// The largest history the buffers may hold, samples: keeps a mistyped rate from reserving
/// gigabytes.
const MAX_HISTORY_SAMPLES: f64 = 1.0e7;

impl SymbolicParams {
    /// Checks every field; the first unusable one is reported.
    pub fn check(&self) -> Result<(), ParamError> {
        let require = |field, value: f64, ok: bool, requirement| {
            if value.is_finite() && ok {
                Ok(())
            } else {
                Err(ParamError {
                    field,
                    value,
                    requirement,
                })
            }
        };
        let p = self;
        require(
            "force_threshold_n",
            p.force_threshold_n,
            p.force_threshold_n > 0.0,
            "finite and > 0",
        )?;
        require(
            "torque_threshold_nm",
            p.torque_threshold_nm,
            p.torque_threshold_nm > 0.0,
            "finite and > 0",
        )?;
        require(
            "hysteresis",
            p.hysteresis,
            (0.0..1.0).contains(&p.hysteresis),
            "in [0, 1)",
        )?;
        require(
            "debounce_s",
            p.debounce_s,
            p.debounce_s >= 0.0,
            "finite and >= 0",
        )?;
        require(
            "wrench_smoothing_s",
            p.wrench_smoothing_s,
            p.wrench_smoothing_s >= 0.0,
            "finite and >= 0",
        )?;
        require(
            "onset_level",
            p.onset_level,
            p.onset_level > 0.0 && p.onset_level < 1.0 - p.hysteresis,
            "> 0 and below the release level 1 - hysteresis",
        )?;
        require(
            "max_refine_s",
            p.max_refine_s,
            p.max_refine_s >= 0.0,
            "finite and >= 0",
        )?;
        require(
            "merge_gap_s",
            p.merge_gap_s,
            p.merge_gap_s >= 0.0,
            "finite and >= 0",
        )?;
        require(
            "baseline_time_constant_s",
            p.baseline_time_constant_s,
            p.baseline_time_constant_s > 0.0,
            "finite and > 0",
        )?;
        require(
            "baseline_recovery_s",
            p.baseline_recovery_s,
            p.baseline_recovery_s > 0.0,
            "finite and > 0",
        )?;
        require(
            "baseline_warmup_s",
            p.baseline_warmup_s,
            p.baseline_warmup_s >= 0.0,
            "finite and >= 0",
        )?;
        require(
            "max_payload_n",
            p.max_payload_n,
            p.max_payload_n >= 0.0,
            "finite and >= 0",
        )?;
        require(
            "max_measured_payload_n",
            p.max_measured_payload_n,
            p.max_measured_payload_n >= 0.0,
            "finite and >= 0",
        )?;
        let direction = p.payload_direction_base.norm();
        require(
            "payload_direction_base",
            direction,
            direction > 1e-9,
            "a finite, non-zero vector (its length is shown)",
        )?;
        require(
            "closed_width_m",
            p.closed_width_m,
            p.closed_width_m >= 0.0,
            "finite and >= 0",
        )?;
        require(
            "max_rate_hz",
            p.max_rate_hz,
            p.max_rate_hz > 0.0
                && (p.max_refine_s + p.debounce_s + p.baseline_warmup_s) * p.max_rate_hz
                    <= MAX_HISTORY_SAMPLES,
            "> 0, with (max_refine_s + debounce_s + baseline_warmup_s) × max_rate_hz \
             at most 1e7 samples",
        )?;
        if let Some(floor) = &p.noise_floor {
            require(
                "noise_floor.multiple",
                floor.multiple,
                floor.multiple > 0.0,
                "finite and > 0",
            )?;
            require(
                "noise_floor.min_threshold_n",
                floor.min_threshold_n,
                floor.min_threshold_n > 0.0,
                "finite and > 0",
            )?;
            require(
                "noise_floor.time_constant_s",
                floor.time_constant_s,
                floor.time_constant_s > 0.0,
                "finite and > 0",
            )?;
        }
        Ok(())
    }

    /// Samples the history ring must hold: the refinement reach plus the debounce span, at the
    /// highest rate, with room for rounding.
    pub(crate) fn history_capacity(&self) -> usize {
        samples_for(self.max_refine_s + self.debounce_s, self.max_rate_hz)
    }

    /// Samples the warm-up buffer must hold.
    pub(crate) fn warmup_capacity(&self) -> usize {
        samples_for(self.baseline_warmup_s, self.max_rate_hz)
    }
}

fn samples_for(seconds: f64, rate_hz: f64) -> usize {
    // `check` bounds the product, so the cast cannot overflow.
    (seconds * rate_hz).ceil() as usize + 2
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_follow_the_paper_and_pass_the_check() {
        let p = SymbolicParams::default();
        assert_eq!(p.force_threshold_n, 5.0);
        assert_eq!(p.torque_threshold_nm, 2.0);
        assert!(p.check().is_ok());
        assert!(SymbolicParams::light_contact().check().is_ok());
    }

    #[test]
    fn bad_values_are_named() {
        let p = SymbolicParams {
            hysteresis: 1.0,
            ..SymbolicParams::default()
        };
        let err = p.check().unwrap_err();
        assert_eq!(err.field, "hysteresis");
        assert!(err.to_string().contains("hysteresis = 1"));

        let p = SymbolicParams {
            onset_level: 0.9,
            ..SymbolicParams::default()
        };
        assert_eq!(p.check().unwrap_err().field, "onset_level");

        let p = SymbolicParams {
            force_threshold_n: f64::NAN,
            ..SymbolicParams::default()
        };
        assert_eq!(p.check().unwrap_err().field, "force_threshold_n");

        let p = SymbolicParams {
            max_rate_hz: 1e9,
            ..SymbolicParams::default()
        };
        assert_eq!(p.check().unwrap_err().field, "max_rate_hz");

        let p = SymbolicParams {
            noise_floor: Some(NoiseFloor {
                min_threshold_n: 0.0,
                ..NoiseFloor::default()
            }),
            ..SymbolicParams::light_contact()
        };
        assert_eq!(p.check().unwrap_err().field, "noise_floor.min_threshold_n");
    }

    #[test]
    fn the_lowest_threshold_keeps_a_release_level_above_the_onset_band() {
        let floor = NoiseFloor::default();
        // 3 N: the 0.45 N band allows the 1 N minimum (released at 0.8 N).
        assert_eq!(
            floor.lowest_threshold_n(&SymbolicParams::light_contact()),
            1.0
        );
        // A noisy sensor's 7.5 N: the band is 1.125 N, so the threshold stops at 1.40625 N.
        let noisy = SymbolicParams {
            force_threshold_n: 7.5,
            ..SymbolicParams::light_contact()
        };
        assert!(noisy.check().is_ok());
        assert!((floor.lowest_threshold_n(&noisy) - 1.125 / 0.8).abs() < 1e-12);
        // Below the minimum, the fixed threshold is the lowest.
        let sensitive = SymbolicParams {
            force_threshold_n: 0.8,
            ..SymbolicParams::light_contact()
        };
        assert!(sensitive.check().is_ok());
        assert_eq!(floor.lowest_threshold_n(&sensitive), 0.8);
    }
}
