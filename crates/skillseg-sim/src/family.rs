//! Setup families and per-demonstration domain randomisation: physically different robots,
//! sensors, objects and teachers, so that a model trained on some of them can be tested on one
//! it never saw (leave-one-family-out).

use crate::params::SimError;
use crate::style::{UserStyle, derive_seed};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::fmt;
use std::str::FromStr;

/// A physically different robot/sensor/object setup. Every contact skill (press, slide,
/// contour, peg_in_hole, user) occurs in every family, with that family's physics.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum SetupFamily {
    /// The original simulator, bit for bit: the in-domain setup of the paper's experiments.
    #[default]
    Bench,
    /// Small, light parts: pegs with 0.3-1 mm clearance inserted with 3-10 N, light presses,
    /// slides and contours, a stiff low-noise sensor.
    Precision,
    /// Snap fits and heavy parts: insertions of 10-40 s that snap at 25-45 N after the teacher
    /// pushed along the part, eased off and pushed again; strong presses.
    Snap,
    /// Wiping: long (5-30 s) circular or back-and-forth wipes with a held sponge on flat,
    /// high-friction surfaces (slide) and long sweeps along soft curved ones (contour), 10-30 N.
    Surface,
}

impl SetupFamily {
    /// Every family, in the order the CLI lists them.
    pub const ALL: [SetupFamily; 4] = [
        SetupFamily::Bench,
        SetupFamily::Precision,
        SetupFamily::Snap,
        SetupFamily::Surface,
    ];

    /// The name used on the command line and in manifests.
    pub fn name(self) -> &'static str {
        match self {
            SetupFamily::Bench => "bench",
            SetupFamily::Precision => "precision",
            SetupFamily::Snap => "snap",
            SetupFamily::Surface => "surface",
        }
    }
}

impl fmt::Display for SetupFamily {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for SetupFamily {
    type Err = SimError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        SetupFamily::ALL
            .into_iter()
            .find(|family| family.name() == s.trim())
            .ok_or_else(|| SimError::UnknownFamily(s.to_owned()))
    }
}

/// Parses a comma-separated list of families such as `bench,snap` (the CLI's `--families`).
/// Duplicates are dropped; order follows [`SetupFamily::ALL`].
pub fn parse_families(list: &str) -> Result<Vec<SetupFamily>, SimError> {
    crate::params::parse_list(list, SimError::NoFamilies)
}

/// How the teacher of one demonstration behaves, on top of the user's persistent
/// [`UserStyle`].
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum TeacherStyle {
    /// The user's own style, unchanged (always so in the bench family).
    #[default]
    Usual,
    /// Half the speed, slower force ramps, longer pauses.
    Slow,
    /// Up to twice the speed, quick ramps, short pauses.
    Fast,
    /// Stop-and-go: frequent pauses in the middle of motions and contacts.
    Hesitant,
    /// Several times the tremor and a jerky hand.
    Restless,
}

impl TeacherStyle {
    /// Every style.
    pub const ALL: [TeacherStyle; 5] = [
        TeacherStyle::Usual,
        TeacherStyle::Slow,
        TeacherStyle::Fast,
        TeacherStyle::Hesitant,
        TeacherStyle::Restless,
    ];

    /// The name used in manifests.
    pub fn name(self) -> &'static str {
        match self {
            TeacherStyle::Usual => "usual",
            TeacherStyle::Slow => "slow",
            TeacherStyle::Fast => "fast",
            TeacherStyle::Hesitant => "hesitant",
            TeacherStyle::Restless => "restless",
        }
    }

    /// The user's style as this teacher shows it in one demonstration.
    pub(crate) fn apply(self, style: &UserStyle, rng: &mut ChaCha8Rng) -> UserStyle {
        let mut style = style.clone();
        match self {
            TeacherStyle::Usual | TeacherStyle::Hesitant => {}
            TeacherStyle::Slow => {
                style.speed *= rng.random_range(0.4..0.65);
                style.care = (style.care * rng.random_range(1.3..1.8)).min(3.0);
                style.pause *= rng.random_range(1.3..2.0);
            }
            TeacherStyle::Fast => {
                style.speed = (style.speed * rng.random_range(1.4..2.0)).min(0.45);
                style.care *= rng.random_range(0.5..0.75);
                style.pause *= rng.random_range(0.4..0.7);
            }
            TeacherStyle::Restless => {
                style.tremor_amplitude *= rng.random_range(2.0..4.0);
                style.smoothness *= rng.random_range(0.0..0.4);
            }
        }
        style
    }

    /// Mean number of stop-and-go pauses per second of teaching.
    pub(crate) fn hesitations_per_second(self) -> f64 {
        match self {
            TeacherStyle::Hesitant => 0.25,
            _ => 0.0,
        }
    }
}

impl fmt::Display for TeacherStyle {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Log-uniform sample rates, drawn per demonstration (`--rate random`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RateRange {
    /// Lowest rate, Hz.
    pub min_hz: f64,
    /// Highest rate, Hz.
    pub max_hz: f64,
}

impl RateRange {
    /// 50 Hz to 1 kHz: the sensors kinesthetic-teaching setups record with.
    pub const TYPICAL: RateRange = RateRange {
        min_hz: 50.0,
        max_hz: 1000.0,
    };

    fn draw(self, rng: &mut ChaCha8Rng) -> f64 {
        let (lo, hi) = (self.min_hz.ln(), self.max_hz.ln());
        if hi > lo {
            rng.random_range(lo..hi).exp()
        } else {
            self.min_hz
        }
    }
}

/// The randomised sensor and physics of one demonstration, as recorded in the manifest.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SetupParams {
    /// Sampling rate of this recording, Hz.
    pub rate_hz: f64,
    /// Factor on every contact stiffness.
    pub stiffness_scale: f64,
    /// Factor on every friction coefficient.
    pub friction_scale: f64,
    /// Standard deviation of the sensor's white force noise, N.
    pub force_noise_n: f64,
    /// Standard deviation of the sensor's initial force bias per axis, N.
    pub force_bias_n: f64,
    /// Stationary standard deviation of the slow bias drift, N.
    pub drift_n: f64,
    /// Cut-off of the sensor's first-order low-pass filter, Hz (none: unfiltered).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lowpass_hz: Option<f64>,
    /// Rotation of the sensor frame about the tool axis, rad.
    pub mount_yaw_rad: f64,
    /// Tilt of the sensor frame away from the tool axis, rad.
    pub mount_tilt_rad: f64,
}

/// Everything drawn for one demonstration before its physics runs.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Setup {
    pub family: SetupFamily,
    pub teacher: TeacherStyle,
    /// The user's style as this demonstration's teacher shows it.
    pub style: UserStyle,
    /// `None` in the bench family, whose sensor the engine draws as it always did.
    pub randomised: Option<SetupParams>,
    pub rate_hz: f64,
}

impl Setup {
    /// The setup of one demonstration, from its own random stream (so the engine's stream, and
    /// with it the bench family, is untouched).
    pub(crate) fn draw(
        family: SetupFamily,
        user_style: &UserStyle,
        rate_hz: f64,
        rate_range: Option<RateRange>,
        seed_parts: &[u64],
    ) -> Self {
        let mut parts = seed_parts.to_vec();
        parts.push(0x00FA_4175);
        let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(&parts));
        let rate_hz = rate_range.map_or(rate_hz, |range| range.draw(&mut rng));
        if family == SetupFamily::Bench {
            return Setup {
                family,
                teacher: TeacherStyle::Usual,
                style: user_style.clone(),
                randomised: None,
                rate_hz,
            };
        }
        let teacher = TeacherStyle::ALL[rng.random_range(0..TeacherStyle::ALL.len())];
        let style = teacher.apply(user_style, &mut rng);
        let log_uniform = |rng: &mut ChaCha8Rng, lo: f64, hi: f64| -> f64 {
            rng.random_range(lo.ln()..hi.ln()).exp()
        };
        let (stiffness, noise) = match family {
            // A stiff sensor and stiff small parts; low noise.
            SetupFamily::Precision => (log_uniform(&mut rng, 1.0, 4.0), (0.004, 0.02)),
            SetupFamily::Snap => (log_uniform(&mut rng, 0.5, 3.0), (0.02, 0.2)),
            _ => (log_uniform(&mut rng, 0.3, 3.0), (0.02, 0.15)),
        };
        let friction = match family {
            SetupFamily::Surface => rng.random_range(1.0..1.6),
            _ => rng.random_range(0.6..1.5),
        };
        let force_noise_n = log_uniform(&mut rng, noise.0, noise.1);
        let force_bias_n = rng.random_range(0.05..0.8);
        let drift_n = log_uniform(&mut rng, 0.02, 0.5);
        let lowpass_hz = rng
            .random_bool(0.6)
            .then(|| log_uniform(&mut rng, 5.0, 80.0).min(0.4 * rate_hz));
        let mount_yaw_rad = rng.random_range(-PI..PI);
        let mount_tilt_rad = rng.random_range(0.0..0.12);
        Setup {
            family,
            teacher,
            style,
            randomised: Some(SetupParams {
                rate_hz,
                stiffness_scale: stiffness,
                friction_scale: friction,
                force_noise_n,
                force_bias_n,
                drift_n,
                lowpass_hz,
                mount_yaw_rad,
                mount_tilt_rad,
            }),
            rate_hz,
        }
    }
}

/// A teacher's force for one skill: `U(low, high)` times the user's force scale, clamped to
/// `min..=max`, N.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ForceRange {
    pub low: f64,
    pub high: f64,
    pub min: f64,
    pub max: f64,
}

impl ForceRange {
    const fn new(low: f64, high: f64, min: f64, max: f64) -> Self {
        ForceRange {
            low,
            high,
            min,
            max,
        }
    }

    /// A force of a user with force scale `scale`.
    pub(crate) fn draw(&self, rng: &mut ChaCha8Rng, scale: f64) -> f64 {
        (rng.random_range(self.low..self.high) * scale).clamp(self.min, self.max)
    }
}

/// What a setup family changes in the scenes and scripts: force levels, part sizes, and which
/// special physics (snap fits, sponge wipes) it has.
#[derive(Clone, Debug)]
pub(crate) struct Tuning {
    pub press: ForceRange,
    pub slide: ForceRange,
    pub contour: ForceRange,
    pub user: ForceRange,
    /// Force while searching for a hole.
    pub peg_search: ForceRange,
    /// Force pushing a peg home (in snap fits: seating it after the snap).
    pub peg_push: ForceRange,
    /// Peg radius range, m.
    pub peg_radius: (f64, f64),
    /// Radial clearance of the hole range, m.
    pub peg_clearance: (f64, f64),
    /// Hole depth range, m.
    pub hole_depth: (f64, f64),
    /// Peg mass range, kg.
    pub peg_mass: (f64, f64),
    /// Factor on the mass of blocks, stamps and glue sticks.
    pub mass_scale: f64,
    /// Yield force range of a snap fit in the hole, N; `None`: a plain hole.
    pub snap_yield: Option<(f64, f64)>,
    /// Lowest share of tilted hole searches in a batch (the rest spiral).
    pub min_tilt_share: f64,
    /// Duration range of a wipe, s; `None`: slides and contours of the bench's length.
    pub wipe_seconds: Option<(f64, f64)>,
    /// Share of the freely taught slides and contours that a teacher scrubs (strokes back and
    /// forth or circles for a while) instead of making one stroke, and the scrub's duration
    /// range, s. How a teacher slides depends on the teacher and the task, not on the setup,
    /// so every family has some; where the family wipes (`wipe_seconds`), every slide does.
    pub scrub: (f64, (f64, f64)),
}

/// A quarter of the free slides and contours are scrubs of 2.5-8 s.
const SCRUB: (f64, (f64, f64)) = (0.25, (2.5, 8.0));

const BENCH: Tuning = Tuning {
    press: ForceRange::new(9.0, 28.0, 7.0, 36.0),
    slide: ForceRange::new(5.0, 18.0, 4.0, 25.0),
    contour: ForceRange::new(4.0, 14.0, 3.0, 20.0),
    user: ForceRange::new(6.0, 22.0, 5.0, 30.0),
    peg_search: ForceRange::new(3.0, 7.0, 2.5, 9.0),
    peg_push: ForceRange::new(10.0, 28.0, 8.0, 35.0),
    peg_radius: (0.006, 0.012),
    peg_clearance: (0.0001, 0.0005),
    hole_depth: (0.02, 0.035),
    peg_mass: (0.03, 0.12),
    mass_scale: 1.0,
    snap_yield: None,
    min_tilt_share: 0.0,
    wipe_seconds: None,
    scrub: SCRUB,
};

const PRECISION: Tuning = Tuning {
    press: ForceRange::new(3.0, 10.0, 2.5, 14.0),
    slide: ForceRange::new(2.0, 7.0, 1.5, 9.0),
    contour: ForceRange::new(2.0, 6.0, 1.5, 8.0),
    user: ForceRange::new(3.0, 10.0, 2.5, 12.0),
    peg_search: ForceRange::new(1.5, 3.5, 1.2, 4.0),
    peg_push: ForceRange::new(3.0, 5.5, 3.0, 6.0),
    peg_radius: (0.003, 0.006),
    peg_clearance: (0.0003, 0.001),
    hole_depth: (0.012, 0.025),
    peg_mass: (0.005, 0.03),
    mass_scale: 0.3,
    snap_yield: None,
    min_tilt_share: 0.0,
    wipe_seconds: None,
    scrub: SCRUB,
};

const SNAP: Tuning = Tuning {
    press: ForceRange::new(22.0, 42.0, 18.0, 50.0),
    slide: ForceRange::new(10.0, 26.0, 8.0, 32.0),
    contour: ForceRange::new(8.0, 20.0, 6.0, 26.0),
    user: ForceRange::new(12.0, 30.0, 8.0, 38.0),
    peg_search: ForceRange::new(5.0, 10.0, 4.0, 14.0),
    peg_push: ForceRange::new(8.0, 16.0, 6.0, 20.0),
    peg_radius: (0.008, 0.014),
    peg_clearance: (0.0002, 0.0006),
    hole_depth: (0.025, 0.035),
    peg_mass: (0.08, 0.25),
    mass_scale: 3.0,
    snap_yield: Some((27.0, 38.0)),
    min_tilt_share: 0.6,
    wipe_seconds: None,
    scrub: SCRUB,
};

const SURFACE: Tuning = Tuning {
    slide: ForceRange::new(10.0, 28.0, 8.0, 32.0),
    contour: ForceRange::new(10.0, 24.0, 8.0, 30.0),
    wipe_seconds: Some((5.0, 28.0)),
    ..BENCH
};

impl Tuning {
    /// The tuning of `family`.
    pub(crate) fn of(family: SetupFamily) -> &'static Tuning {
        match family {
            SetupFamily::Bench => &BENCH,
            SetupFamily::Precision => &PRECISION,
            SetupFamily::Snap => &SNAP,
            SetupFamily::Surface => &SURFACE,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn families_parse_from_a_comma_list_and_round_trip() {
        assert_eq!(
            parse_families("surface,bench,surface").unwrap(),
            vec![SetupFamily::Bench, SetupFamily::Surface]
        );
        for family in SetupFamily::ALL {
            assert_eq!(family.name().parse::<SetupFamily>(), Ok(family));
        }
        let err = parse_families("bench,lunar").unwrap_err();
        assert!(err.to_string().contains("\"lunar\""), "{err}");
        assert_eq!(parse_families(" "), Err(SimError::NoFamilies));
        assert_eq!(
            serde_json::to_string(&SetupFamily::Snap).unwrap(),
            "\"snap\""
        );
    }

    #[test]
    fn bench_draws_nothing_and_other_families_randomise() {
        let style = UserStyle::draw(1, 1);
        let bench = Setup::draw(SetupFamily::Bench, &style, 50.0, None, &[1, 2]);
        assert_eq!(bench.randomised, None);
        assert_eq!(bench.teacher, TeacherStyle::Usual);
        let snap = Setup::draw(SetupFamily::Snap, &style, 50.0, None, &[1, 2]);
        assert_eq!(
            snap,
            Setup::draw(SetupFamily::Snap, &style, 50.0, None, &[1, 2])
        );
        assert_ne!(
            snap,
            Setup::draw(SetupFamily::Snap, &style, 50.0, None, &[1, 3])
        );
        let params = snap.randomised.expect("snap is randomised");
        assert_eq!(bench.style, style);
        assert_eq!(params.rate_hz, 50.0);
        assert!(params.lowpass_hz.is_none_or(|f| f <= 20.0));
    }
}
