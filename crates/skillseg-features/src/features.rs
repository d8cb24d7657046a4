//! The features of a window or segment and the batch computation over a slice: the paper's 35
//! and the contact descriptors that carry over between robots (see the crate docs).
//!
//! Both the batch path ([`segment_features`]) and the incremental [`crate::SlidingWindow`]
//! reduce their samples to the same [`Summary`] and turn it into features with
//! [`Summary::write_features`], so every definition lives in exactly one place.

use crate::DerivedSample;
use skillseg_core::nalgebra::Vector3;

/// Number of features computed per window or segment: the paper's [`PAPER_FEATURE_COUNT`]
/// followed by the transfer descriptors. A classifier uses a subset ([`crate::FeatureSet`]).
pub const FEATURE_COUNT: usize = 54;

/// The paper's features (28 tsfresh statistics and the seven of Table 1) come first.
pub const PAPER_FEATURE_COUNT: usize = 35;

/// The rate the paper was designed for; "sum of values" is normalised to it.
pub const DESIGN_RATE_HZ: f64 = 50.0;

/// The four magnitude channels the seven statistics are computed on, in feature order:
/// `|v|`, `|ω|`, `|f|` (index [`FORCE`]), `|τ|` (index [`TORQUE`]).
pub(crate) const CHANNEL_COUNT: usize = 4;
pub(crate) const FORCE: usize = 2;
pub(crate) const TORQUE: usize = 3;

/// The magnitudes `[|v|, |ω|, |f|, |τ|]` of a sample, indexed by channel.
pub(crate) fn channels(sample: &DerivedSample) -> [f64; CHANNEL_COUNT] {
    [
        sample.speed,
        sample.angular_speed,
        sample.force_norm,
        sample.torque_norm,
    ]
}

/// Feature names in output order: `<channel>__<statistic>` for the 28 tsfresh features (as
/// tsfresh names its columns), then the seven of Table 1. See the crate docs for definitions.
pub const FEATURE_NAMES: [&str; FEATURE_COUNT] = [
    "speed__standard_deviation",
    "speed__sum_values",
    "speed__maximum",
    "speed__median",
    "speed__minimum",
    "speed__variance",
    "speed__mean",
    "angular_speed__standard_deviation",
    "angular_speed__sum_values",
    "angular_speed__maximum",
    "angular_speed__median",
    "angular_speed__minimum",
    "angular_speed__variance",
    "angular_speed__mean",
    "force__standard_deviation",
    "force__sum_values",
    "force__maximum",
    "force__median",
    "force__minimum",
    "force__variance",
    "force__mean",
    "torque__standard_deviation",
    "torque__sum_values",
    "torque__maximum",
    "torque__median",
    "torque__minimum",
    "torque__variance",
    "torque__mean",
    "mean_translation_power",
    "mean_rotation_power",
    "slope_to_max_force",
    "slope_from_max_force",
    "duration",
    "distance",
    "force_torque_r2",
    "force_motion_alignment",
    "force_direction_spread",
    "path_straightness",
    "lateral_reversal",
    "log_depth_along_force",
    "force_mean_over_peak",
    "force_deviation_over_peak",
    "peak_force_time_fraction",
    "log_duration",
    "log_distance",
    "log_path_length",
    "log_peak_force",
    "log_mean_force",
    "log_force_deviation",
    "log_peak_torque",
    "log_mean_speed",
    "log_mean_angular_speed",
    "normal_direction_spread",
    "normal_motion_share",
];

/// Reference scales of the logarithmic features, `ln(1 + x / scale)`: each about the smallest
/// value that still means something physically, so the log is linear below and compresses the
/// long tail above (a 25 s insertion is 3.3 log-seconds, not 60 standard deviations).
mod log_scale {
    /// Seconds.
    pub const DURATION: f64 = 1.0;
    /// Metres: a millimetre.
    pub const LENGTH: f64 = 1e-3;
    /// Newtons.
    pub const FORCE: f64 = 1.0;
    /// Newton-metres.
    pub const TORQUE: f64 = 0.1;
    /// Metres per second: a millimetre per second.
    pub const SPEED: f64 = 1e-3;
    /// Radians per second.
    pub const ANGULAR_SPEED: f64 = 0.01;
}

/// `ln(1 + max(x, 0) / scale)`.
fn log_feature(x: f64, scale: f64) -> f64 {
    (x.max(0.0) / scale).ln_1p()
}

/// `numerator / denominator`, 0 when the denominator is not positive.
fn ratio(numerator: f64, denominator: f64) -> f64 {
    if denominator > 0.0 {
        numerator / denominator
    } else {
        0.0
    }
}

/// The per-sample terms of the directional descriptors, summed over a window or segment:
/// how motion relates to the direction of the contact force. All in the base frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct DirectionalTerms {
    /// `f`, N.
    pub force: Vector3<f64>,
    /// `v`, m/s.
    pub velocity: Vector3<f64>,
    /// `|v · f|`, W.
    pub aligned_power: f64,
    /// `|v| |f|`, W.
    pub power_scale: f64,
    /// `|f| v⊥` with `v⊥` the velocity across the force direction, W.
    pub lateral: Vector3<f64>,
    /// `|f| |v⊥|`, W.
    pub lateral_norm: f64,
    /// `f∥n = f − (f·v̂) v̂`: the force without its component along the motion, which is
    /// where friction acts, so what is left points along the surface normal. N.
    pub normal: Vector3<f64>,
    /// `|f∥n|`, N.
    pub normal_norm: f64,
    /// `v vᵀ / |v|` (xx, yy, zz, xy, xz, yz; 0 at rest), m/s: with it the speed-weighted
    /// motion along any direction known only at the end (the mean normal) is a sum, and its
    /// trace is `|v|`.
    pub velocity_moments: [f64; 6],
}

impl DirectionalTerms {
    /// The terms of one sample.
    pub fn of(sample: &DerivedSample) -> Self {
        let force = sample.force_base;
        let velocity = sample.velocity;
        let along = velocity.dot(&force);
        let force_norm = sample.force_norm;
        // |f| v⊥ = |f| v − (v·f) f / |f|, which stays finite as |f| → 0.
        let lateral = if force_norm > 0.0 {
            velocity * force_norm - force * (along / force_norm)
        } else {
            Vector3::zeros()
        };
        let normal = if sample.speed > 0.0 {
            force - velocity * (along / (sample.speed * sample.speed))
        } else {
            force
        };
        DirectionalTerms {
            force,
            velocity,
            aligned_power: along.abs(),
            power_scale: sample.speed * force_norm,
            lateral,
            lateral_norm: lateral.norm(),
            normal,
            normal_norm: normal.norm(),
            velocity_moments: if sample.speed > 0.0 {
                let unit = velocity / sample.speed;
                [
                    velocity.x * unit.x,
                    velocity.y * unit.y,
                    velocity.z * unit.z,
                    velocity.x * unit.y,
                    velocity.x * unit.z,
                    velocity.y * unit.z,
                ]
            } else {
                [0.0; 6]
            },
        }
    }
}

/// [`DirectionalTerms`] summed with compensation, so a sliding window that adds and removes
/// the same terms for hours does not drift.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct DirectionalSums {
    sums: [CompensatedSum; 22],
}

impl DirectionalSums {
    /// Adds (`sign = 1`) or removes (`sign = -1`) a sample's terms.
    pub fn add(&mut self, terms: &DirectionalTerms, sign: f64) {
        let values = [
            terms.force.x,
            terms.force.y,
            terms.force.z,
            terms.velocity.x,
            terms.velocity.y,
            terms.velocity.z,
            terms.aligned_power,
            terms.power_scale,
            terms.lateral.x,
            terms.lateral.y,
            terms.lateral.z,
            terms.lateral_norm,
            terms.normal.x,
            terms.normal.y,
            terms.normal.z,
            terms.normal_norm,
            terms.velocity_moments[0],
            terms.velocity_moments[1],
            terms.velocity_moments[2],
            terms.velocity_moments[3],
            terms.velocity_moments[4],
            terms.velocity_moments[5],
        ];
        for (sum, value) in self.sums.iter_mut().zip(values) {
            sum.add(sign * value);
        }
    }

    /// The current totals.
    pub fn totals(&self) -> DirectionalTerms {
        let v = |i: usize| self.sums[i].value();
        DirectionalTerms {
            force: Vector3::new(v(0), v(1), v(2)),
            velocity: Vector3::new(v(3), v(4), v(5)),
            aligned_power: v(6).max(0.0),
            power_scale: v(7).max(0.0),
            lateral: Vector3::new(v(8), v(9), v(10)),
            lateral_norm: v(11).max(0.0),
            normal: Vector3::new(v(12), v(13), v(14)),
            normal_norm: v(15).max(0.0),
            velocity_moments: [
                v(16).max(0.0),
                v(17).max(0.0),
                v(18).max(0.0),
                v(19),
                v(20),
                v(21),
            ],
        }
    }
}

/// Statistics of one channel over the samples of a window or segment.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct ChannelSummary {
    pub mean: f64,
    /// Sum of squared deviations from the mean.
    pub squared_deviations: f64,
    pub minimum: f64,
    pub maximum: f64,
    pub median: f64,
}

impl ChannelSummary {
    /// Exactly constant: decided on the exact extremes, so the batch and the incremental path
    /// agree on it bit for bit, and rounding noise in the running sums cannot fake a spread.
    fn is_constant(&self) -> bool {
        self.maximum == self.minimum
    }

    /// The mean, pinned to the extremes (a constant channel gets its value exactly).
    fn clean_mean(&self) -> f64 {
        if self.is_constant() {
            self.maximum
        } else {
            // Not `clamp`, which panics on NaN bounds (invalid input must not panic).
            self.mean.max(self.minimum).min(self.maximum)
        }
    }

    /// Population variance (numpy's `var`, ddof 0); exactly 0 for a constant channel.
    fn variance(&self, count: usize) -> f64 {
        if self.is_constant() {
            0.0
        } else {
            (self.squared_deviations / count as f64).max(0.0)
        }
    }
}

/// Everything the features need from a non-empty run of samples.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Summary {
    pub count: usize,
    pub first_time: f64,
    pub last_time: f64,
    pub first_position: Vector3<f64>,
    pub last_position: Vector3<f64>,
    pub first_force: f64,
    pub last_force: f64,
    /// Time of the first sample where `|f|` reaches its maximum.
    pub max_force_time: f64,
    pub channels: [ChannelSummary; CHANNEL_COUNT],
    pub mean_translation_power: f64,
    pub mean_rotation_power: f64,
    /// Sum of `(|f| - mean)(|τ| - mean)`.
    pub force_torque_codeviation: f64,
    /// Sums of the directional terms.
    pub directional: DirectionalTerms,
}

impl Summary {
    /// The mean time step: the span over the number of steps, or the design period when the
    /// samples give no step (a single sample, or all at one timestamp).
    fn mean_step(&self) -> f64 {
        let span = self.last_time - self.first_time;
        if self.count >= 2 && span > 0.0 {
            span / (self.count - 1) as f64
        } else {
            1.0 / DESIGN_RATE_HZ
        }
    }

    /// Writes the features in [`FEATURE_NAMES`] order.
    pub fn write_features(&self, out: &mut [f64; FEATURE_COUNT]) {
        let mean_step = self.mean_step();
        let design_samples = self.count as f64 * DESIGN_RATE_HZ * mean_step;
        for (channel, chunk) in self.channels.iter().zip(out.chunks_exact_mut(7)) {
            let mean = channel.clean_mean();
            let variance = channel.variance(self.count);
            chunk.copy_from_slice(&[
                variance.sqrt(),
                mean * design_samples,
                channel.maximum,
                channel.median,
                channel.minimum,
                variance,
                mean,
            ]);
        }
        let force = &self.channels[FORCE];
        let torque = &self.channels[TORQUE];
        out[28] = self.mean_translation_power;
        out[29] = self.mean_rotation_power;
        out[30] = slope(
            self.first_force,
            force.maximum,
            self.max_force_time - self.first_time,
        );
        out[31] = slope(
            force.maximum,
            self.last_force,
            self.last_time - self.max_force_time,
        );
        out[32] = self.count as f64 * mean_step;
        out[33] = (self.last_position - self.first_position).norm();
        out[34] = if force.is_constant() || torque.is_constant() {
            0.0
        } else {
            let denominator = force.squared_deviations * torque.squared_deviations;
            if denominator > 0.0 {
                (self.force_torque_codeviation.powi(2) / denominator).clamp(0.0, 1.0)
            } else {
                0.0
            }
        };
        self.write_transfer_features(out);
    }

    /// The descriptors after the paper's 35 (crate docs, "Transfer features"): ratios that do
    /// not depend on a robot's force scale or a teacher's pace, and logarithms of what grows
    /// with a skill's length or strength.
    fn write_transfer_features(&self, out: &mut [f64; FEATURE_COUNT]) {
        let force = &self.channels[FORCE];
        let speed = &self.channels[0];
        let terms = &self.directional;
        let n = self.count as f64;
        let duration = out[32];
        let force_deviation = out[14];
        let mean_force = force.clean_mean();
        let mean_direction = terms
            .force
            .try_normalize(0.0)
            .unwrap_or_else(Vector3::zeros);
        let displacement = self.last_position - self.first_position;
        let path_length = speed.clean_mean() * duration;
        let span = self.last_time - self.first_time;
        let transfer = [
            ratio(terms.aligned_power, terms.power_scale).min(1.0),
            (1.0 - ratio(terms.force.norm(), mean_force * n)).clamp(0.0, 1.0),
            ratio(terms.velocity.norm(), speed.clean_mean() * n).min(1.0),
            (1.0 - ratio(terms.lateral.norm(), terms.lateral_norm)).clamp(0.0, 1.0),
            log_feature(displacement.dot(&mean_direction).abs(), log_scale::LENGTH),
            ratio(mean_force, force.maximum),
            ratio(force_deviation, force.maximum),
            ratio(self.max_force_time - self.first_time, span).clamp(0.0, 1.0),
            log_feature(duration, log_scale::DURATION),
            log_feature(out[33], log_scale::LENGTH),
            log_feature(path_length, log_scale::LENGTH),
            log_feature(force.maximum, log_scale::FORCE),
            log_feature(mean_force, log_scale::FORCE),
            log_feature(force_deviation, log_scale::FORCE),
            log_feature(self.channels[TORQUE].maximum, log_scale::TORQUE),
            log_feature(speed.clean_mean(), log_scale::SPEED),
            log_feature(self.channels[1].clean_mean(), log_scale::ANGULAR_SPEED),
            (1.0 - ratio(terms.normal.norm(), terms.normal_norm)).clamp(0.0, 1.0),
            normal_motion_share(terms),
        ];
        out[PAPER_FEATURE_COUNT..].copy_from_slice(&transfer);
    }
}

/// How much of the motion runs along the mean surface normal `n̂` (the direction of `Σf∥n`):
/// `sqrt(Σ |v| cos²θ / Σ |v|)` with `θ` the angle between `v` and `n̂`, the speed-weighted
/// root-mean-square cosine. A slide or a wipe travels across the normal (near 0, on any
/// robot and at any length or force); an insertion into the part and a contour around it move
/// along it. 0 without motion or without a normal; a straight push along the force has none
/// of its own (`f∥n` is 0 while the motion runs along the force), so a press or an insertion
/// counts by its samples at rest and where its motion turns (a search).
fn normal_motion_share(terms: &DirectionalTerms) -> f64 {
    let [xx, yy, zz, xy, xz, yz] = terms.velocity_moments;
    let Some(normal) = terms.normal.try_normalize(0.0) else {
        return 0.0;
    };
    let (x, y, z) = (normal.x, normal.y, normal.z);
    let along = x * x * xx + y * y * yy + z * z * zz + 2.0 * (x * y * xy + x * z * xz + y * z * yz);
    ratio(along.max(0.0), xx + yy + zz).min(1.0).sqrt()
}

/// Change per second from `from` to `to` over `interval` seconds; 0 over no interval.
fn slope(from: f64, to: f64, interval: f64) -> f64 {
    if interval > 0.0 {
        (to - from) / interval
    } else {
        0.0
    }
}

/// Neumaier's compensated sum: adding and later subtracting the same values leaves an error
/// of the order of the rounding of the current sum, not of everything that passed through.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct CompensatedSum {
    sum: f64,
    compensation: f64,
}

impl CompensatedSum {
    pub fn add(&mut self, value: f64) {
        let total = self.sum + value;
        if self.sum.abs() >= value.abs() {
            self.compensation += (self.sum - total) + value;
        } else {
            self.compensation += (value - total) + self.sum;
        }
        self.sum = total;
    }

    pub fn value(&self) -> f64 {
        self.sum + self.compensation
    }
}

/// The features of a segment (or one window) of derived samples; see the crate docs for
/// the definitions. A segment of one sample is valid (spreads and slopes are 0, the duration
/// one design period); an empty slice gives all zeros.
///
/// Only samples on the feature grid ([`DerivedSample::on_grid`]) count: the others repeat the
/// latest grid sample. A slice between two grid points is described by its first sample,
/// which holds the channels of the grid sample before it.
pub fn segment_features(samples: &[DerivedSample], out: &mut [f64; FEATURE_COUNT]) {
    let on_grid = samples.iter().filter(|sample| sample.on_grid);
    match on_grid.clone().count() {
        0 => summarise(samples.iter().take(1), samples.len().min(1), out),
        count => summarise(on_grid, count, out),
    }
}

/// [`segment_features`] of the `count` samples `samples` yields.
fn summarise<'a>(
    samples: impl Iterator<Item = &'a DerivedSample> + Clone,
    count: usize,
    out: &mut [f64; FEATURE_COUNT],
) {
    let (Some(first), Some(last)) = (samples.clone().next(), samples.clone().last()) else {
        *out = [0.0; FEATURE_COUNT];
        return;
    };
    let n = count as f64;

    // Median scratch: on the stack for window-sized inputs, on the heap for long segments.
    const STACK_SCRATCH: usize = 64;
    let mut stack = [0.0; STACK_SCRATCH];
    let mut heap = Vec::new();
    let scratch: &mut [f64] = if count <= STACK_SCRATCH {
        &mut stack[..count]
    } else {
        heap.resize(count, 0.0);
        &mut heap
    };

    let mut summary = Summary {
        count,
        first_time: first.time,
        last_time: last.time,
        first_position: first.position,
        last_position: last.position,
        first_force: first.force_norm,
        last_force: last.force_norm,
        max_force_time: first.time,
        ..Summary::default()
    };
    for channel in 0..CHANNEL_COUNT {
        let mut total = CompensatedSum::default();
        let (mut minimum, mut maximum) = (f64::INFINITY, f64::NEG_INFINITY);
        for (slot, sample) in scratch.iter_mut().zip(samples.clone()) {
            let x = channels(sample)[channel];
            *slot = x;
            total.add(x);
            minimum = minimum.min(x);
            if x > maximum {
                maximum = x;
                if channel == FORCE {
                    summary.max_force_time = sample.time;
                }
            }
        }
        let mean = total.value() / n;
        // Corrected two-pass: the second term removes the rounding error of the mean.
        let (mut squares, mut deviations) = (CompensatedSum::default(), CompensatedSum::default());
        for &x in scratch.iter() {
            squares.add((x - mean) * (x - mean));
            deviations.add(x - mean);
        }
        let squared_deviations = squares.value() - deviations.value().powi(2) / n;
        summary.channels[channel] = ChannelSummary {
            mean,
            squared_deviations,
            minimum,
            maximum,
            median: median(scratch),
        };
    }

    let force_mean = summary.channels[FORCE].mean;
    let torque_mean = summary.channels[TORQUE].mean;
    let (mut translation, mut rotation, mut codeviation) = (
        CompensatedSum::default(),
        CompensatedSum::default(),
        CompensatedSum::default(),
    );
    let mut directional = DirectionalSums::default();
    for sample in samples {
        directional.add(&DirectionalTerms::of(sample), 1.0);
        translation.add(sample.translation_power);
        rotation.add(sample.rotation_power);
        codeviation.add((sample.force_norm - force_mean) * (sample.torque_norm - torque_mean));
    }
    summary.mean_translation_power = translation.value() / n;
    summary.mean_rotation_power = rotation.value() / n;
    summary.force_torque_codeviation = codeviation.value();
    summary.directional = directional.totals();
    summary.write_features(out);
}

/// numpy's median of a non-empty slice (reordering it): the middle value, or the mean of the
/// two middle values for an even length.
fn median(values: &mut [f64]) -> f64 {
    let is_odd = values.len() % 2 == 1;
    let (lower, upper, _) = values.select_nth_unstable_by(values.len() / 2, f64::total_cmp);
    if is_odd {
        *upper
    } else {
        let below = lower.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (below + *upper) / 2.0
    }
}
