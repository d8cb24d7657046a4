//! Kinematics, window and segment features, and the feature scaler of skillseg (paper §2.3,
//! Table 1). Pure computation: no I/O.
//!
//! # Pipeline
//! 1. [`KinematicsTracker::push`] turns each [`skillseg_core::Sample`] into a
//!    [`DerivedSample`]: velocities by causal finite differences, the wrench in the base frame,
//!    magnitudes and powers ([`KinematicsTracker::derive`] does a whole recording the same way).
//!    [`KinematicsTracker::on_grid`] first reduces the stream to a fixed feature rate, so that
//!    the features of a 500 Hz stream equal those of the same motion at 50 Hz.
//! 2. [`SlidingWindow::push`] keeps the [`FEATURE_COUNT`] features of the last `W` seconds
//!    (default 0.4 s) up to date at sensor rate, incrementally; [`segment_features`] computes
//!    the same on any slice (a window, or a whole segment candidate). The first 35 are the
//!    paper's; a classifier uses the subset its [`FeatureSet`] names.
//! 3. [`StandardScaler::fit`] learns per-feature mean and standard deviation on training rows;
//!    [`Scaler::transform`] standardises a row.
//!
//! ```
//! use skillseg_core::nalgebra::{Quaternion, Vector3};
//! use skillseg_core::{GripperState, Sample};
//! use skillseg_features::{KinematicsTracker, SlidingWindow, StandardScaler, WindowConfig};
//!
//! let mut tracker = KinematicsTracker::new();
//! let mut window = SlidingWindow::new(&WindowConfig::default()); // W = 0.4 s
//! let mut rows = Vec::new();
//! for k in 0..100 {
//!     let sample = Sample {
//!         time: k as f64 / 50.0,
//!         position: Vector3::new(0.001 * k as f64, 0.0, 0.3),
//!         orientation: Quaternion::identity(),
//!         force: Vector3::new(0.0, 0.0, (k % 7) as f64),
//!         torque: Vector3::zeros(),
//!         gripper_width: 0.08,
//!         gripper_state: GripperState::NoObject,
//!     };
//!     rows.push(*window.push(tracker.push(&sample)));
//! }
//! let scaler = StandardScaler.fit(&rows)?;
//! let mut latest = rows[99];
//! scaler.transform(&mut latest)?;
//! # Ok::<(), skillseg_features::ScalerError>(())
//! ```
//!
//! # Derived channels (per sample `k`, `Δt = t_k − t_{k−1}`)
//! | channel | definition |
//! |---|---|
//! | `v` | `(p_k − p_{k−1}) / Δt`, base frame, m/s |
//! | `ω` | `2·log(q_k · q_{k−1}⁻¹) / Δt`, base frame, rad/s; quaternions normalised, `Δq` taken with a non-negative scalar part so `q ↔ −q` flips give no spike |
//! | `f_base`, `τ_base` | `R_k f`, `R_k τ`: sensor-frame wrench rotated by the sample's orientation |
//! | `\|v\|`, `\|ω\|`, `\|f\|`, `\|τ\|` | Euclidean norms |
//! | translation power | `f_base · v`, W |
//! | rotation power | `τ_base · ω`, W |
//!
//! The first sample has `v = ω = 0`; a step `Δt ≤ 0` keeps the previous velocities.
//!
//! # Features ([`FEATURE_NAMES`] order)
//! Over the `n ≥ 1` samples `x_1 … x_n` of a window or segment, with times `t_1 … t_n`. The mean
//! step is `Δt̄ = (t_n − t_1)/(n − 1)`, or the design period `1/50 s` when `n = 1` or all samples
//! share one timestamp. `r = 50 Hz` is [`DESIGN_RATE_HZ`].
//!
//! Indices 0–27: for each channel `|v|` (0–6), `|ω|` (7–13), `|f|` (14–20), `|τ|` (21–27) the
//! seven statistics of tsfresh's minimal set, each equal to tsfresh on a uniform 50 Hz series
//! (checked against golden values written by `tools/oracle/tsfresh_golden.py`):
//!
//! | feature | definition |
//! |---|---|
//! | `standard_deviation` | `√variance` |
//! | `sum_values` | `Σ x_i · (r·Δt̄)`: tsfresh's `Σ x_i` at 50 Hz, and at any other uniform rate the sum of the 50 Hz samples the same time span would hold, so it does not scale with the input rate |
//! | `maximum`, `minimum` | `max x_i`, `min x_i` |
//! | `median` | the middle value, or the mean of the two middle values for even `n` (numpy) |
//! | `variance` | `(1/n) Σ (x_i − mean)²` (population, ddof 0, as numpy/tsfresh); exactly 0 when `max = min` |
//! | `mean` | `(1/n) Σ x_i` |
//!
//! Indices 28–34: Table 1 of the paper, with times in seconds instead of samples so that the
//! values do not depend on the input rate:
//!
//! | # | feature | definition |
//! |---|---|---|
//! | 28 | `mean_translation_power` | `(1/n) Σ f_base,i · v_i`, W |
//! | 29 | `mean_rotation_power` | `(1/n) Σ τ_base,i · ω_i`, W |
//! | 30 | `slope_to_max_force` | `(max\|f\| − \|f\|_1) / (t_m − t_1)` with `m` the first index of the maximum of `\|f\|`; 0 if `t_m = t_1`; N/s |
//! | 31 | `slope_from_max_force` | `(\|f\|_n − max\|f\|) / (t_n − t_m)`; 0 if `t_m = t_n`; N/s |
//! | 32 | `duration` | `n · Δt̄`, s: the time the `n` samples cover (0.4 s for a full 0.4 s window at any uniform rate) |
//! | 33 | `distance` | `\|p_n − p_1\|`, m |
//! | 34 | `force_torque_r2` | `R²` of the least-squares line `\|f\| ≈ a + b·\|τ\|`, i.e. `cov(\|f\|,\|τ\|)² / (var\|f\| · var\|τ\|)` in `[0, 1]`; 0 when either series is constant (`max = min`), including `n = 1` |
//!
//! # Transfer features (indices 35–52)
//! The paper's features describe a skill in the units of the robot it was recorded on: a
//! 40 N snap fit or a 25 s insertion lies far outside a simulator's 10 N, 2 s pegs, and
//! `sum_values`, `duration` and `distance` grow without bound with a skill's length. These
//! descriptors mean the same on any robot. With `f` the base-frame force, `v` the velocity,
//! `v⊥ = v − (v·f̂) f̂` the velocity across the force, and sums over the samples:
//!
//! | # | feature | definition | why |
//! |---|---|---|---|
//! | 35 | `force_motion_alignment` | `Σ\|v·f\| / Σ\|v\|\|f\|` in `[0, 1]` | press and peg travel along the force, slide and contour across it |
//! | 36 | `force_direction_spread` | `1 − \|Σf\| / Σ\|f\|` in `[0, 1]` | the force turns with a contour, holds its direction in a slide or press |
//! | 37 | `path_straightness` | `\|Σv\| / Σ\|v\|` in `[0, 1]` | a slide goes straight, a contour bends, a search wiggles |
//! | 38 | `lateral_reversal` | `1 − \|Σ\|f\|v⊥\| / Σ\|f\|\|v⊥\|` in `[0, 1]` | lateral micro-motion that comes back (an insertion's search) against steady sliding |
//! | 39 | `log_depth_along_force` | `ln(1 + \|(p_n − p_1)·f̄̂\| / 1 mm)`, `f̄` the mean force | travel along the force axis: insertion depth |
//! | 40 | `force_mean_over_peak` | `mean\|f\| / max\|f\|` | shape of the force profile, independent of its scale |
//! | 41 | `force_deviation_over_peak` | `std\|f\| / max\|f\|` | |
//! | 42 | `peak_force_time_fraction` | `(t_m − t_1) / (t_n − t_1)` | when the force peaks: at the end of an insertion, in the middle of a press |
//! | 43–51 | `log_duration`, `log_distance`, `log_path_length`, `log_peak_force`, `log_mean_force`, `log_force_deviation`, `log_peak_torque`, `log_mean_speed`, `log_mean_angular_speed` | `ln(1 + x / s)` with `s` = 1 s, 1 mm, 1 mm, 1 N, 1 N, 1 N, 0.1 Nm, 1 mm/s, 0.01 rad/s | a robot's force scale or a teacher's pace becomes a shift, and a long skill stays near the short ones |
//!
//! | 52 | `normal_direction_spread` | `1 − \|Σf∥n\| / Σ\|f∥n\|`, `f∥n = f − (f·v̂) v̂` | the force without its share along the motion (friction) points along the surface normal: it holds still on a flat wipe, however the wipe circles, and turns around a contour |
//! | 53 | `normal_motion_share` | `sqrt(Σ\|v\| cos²θ / Σ\|v\|)`, `θ` the angle of `v` to `n̂ = Σf∥n / \|Σf∥n\|` | how much of the motion runs along the surface normal: near 0 for a slide or wipe on any setup and at any length, about 0.5 for insertions and contours, which move into or around the part (measured on simulated demonstrations: slides 0.03–0.14 at the 10th–90th percentile in every setup family, insertions and contours 0.36–0.80, the real HIRO snap insertions 0.44–0.51) |
//!
//! The path length is `mean\|v\| · duration`. Every ratio is 0 when its denominator is 0.
//! [`FeatureGroup`] names the groups of the ablation; [`FeatureSet::Transfer`] is the paper's
//! bounded statistics (without sums, duration and distance) plus all of the above but the path
//! shape (`path_straightness`, `lateral_reversal`): those tell one stroke from a scrub and a
//! searching wiggle from a straight push, which is how a teacher or robot moves, not which
//! skill it is. With them, a scrubbed wipe looked like a simulated search and a straight real
//! HIRO insertion like a slide, and the HIRO label flipped with small changes of the training
//! set (3 of 5 training seeds fell to 8/10 trials).
//!
//! # Incremental window
//! [`SlidingWindow`] keeps monotonic queues for minimum, maximum and the first maximum of `|f|`,
//! a sorted copy of each channel for the median (binary search plus tail shift), and
//! compensated (Neumaier) sums of `x − K`, `(x − K)²`, the powers, the force-torque
//! cross-products and the directional terms, with `K` a shift near the data. When the window mean drifts more than 100
//! standard deviations from `K` (e.g. after a loud stretch leaves a quiet window), the sums are
//! recomputed exactly around the current median; this happens for well under 1% of samples.
//! The incremental features equal [`segment_features`] to about 1e-11 relative.
//!
//! Degenerate input never yields NaN: a one-sample segment gives spreads, slopes and `R²` of 0,
//! a duration of one design period, and `sum_values = x_1`; an empty slice gives all zeros.

mod feature_set;
mod features;
mod kinematics;
mod scaler;
mod window;

pub use feature_set::{FeatureGroup, FeatureSet};
pub use features::{
    DESIGN_RATE_HZ, FEATURE_COUNT, FEATURE_NAMES, PAPER_FEATURE_COUNT, segment_features,
};
pub use kinematics::{DerivedSample, KinematicsTracker, MAX_TEACHING_SPEED, SamplePeriod};
pub use scaler::{Scaler, ScalerError, StandardScaler};
pub use window::{SlidingWindow, WindowConfig, WindowConfigError};
