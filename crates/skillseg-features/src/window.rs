//! The sliding window at sensor rate, updated incrementally as samples arrive.

use crate::DerivedSample;
use crate::features::{
    CHANNEL_COUNT, ChannelSummary, CompensatedSum, DirectionalSums, DirectionalTerms,
    FEATURE_COUNT, FORCE, Summary, TORQUE, channels,
};
use serde::{Deserialize, Serialize};
use skillseg_core::nalgebra::Vector3;
use std::collections::VecDeque;
use std::fmt;

/// A sample this close to exactly `W` old counts as `W` old, so timestamps with rounding noise
/// still give `W · rate` samples per window. Far below any sensor period (0.5 ms at 2 kHz).
const EDGE_TOLERANCE_S: f64 = 1e-6;

/// The running sums are recomputed exactly once the mean has moved more than this many
/// standard deviations from the shift they are taken around (see [`ShiftedSums`]).
const MAX_SHIFT_IN_STD: f64 = 100.0;

/// Length and sizing of a [`SlidingWindow`], checked once on construction (and when loaded
/// from a model file, through serde).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "WindowConfigFields")]
pub struct WindowConfig {
    length_s: f64,
    max_rate_hz: f64,
}

/// The serialised form, validated into a [`WindowConfig`] on load.
#[derive(Deserialize)]
struct WindowConfigFields {
    length_s: f64,
    max_rate_hz: f64,
}

impl TryFrom<WindowConfigFields> for WindowConfig {
    type Error = WindowConfigError;

    fn try_from(fields: WindowConfigFields) -> Result<Self, Self::Error> {
        Self::new(fields.length_s, fields.max_rate_hz)
    }
}

impl Default for WindowConfig {
    /// The paper's `W = 0.4 s`, sized for input up to 2 kHz.
    fn default() -> Self {
        Self {
            length_s: 0.4,
            max_rate_hz: 2000.0,
        }
    }
}

/// A [`WindowConfig`] that cannot be used.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WindowConfigError {
    /// The window length is not a positive finite number of seconds.
    Length(f64),
    /// The maximum input rate is not a positive finite number of hertz.
    Rate(f64),
}

impl fmt::Display for WindowConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Length(s) => write!(f, "window length {s} s is not a positive number"),
            Self::Rate(hz) => write!(f, "maximum sample rate {hz} Hz is not a positive number"),
        }
    }
}

impl std::error::Error for WindowConfigError {}

impl WindowConfig {
    /// A window of `length_s` seconds whose buffers are preallocated for input up to
    /// `max_rate_hz`.
    pub fn new(length_s: f64, max_rate_hz: f64) -> Result<Self, WindowConfigError> {
        if !(length_s > 0.0 && length_s.is_finite()) {
            return Err(WindowConfigError::Length(length_s));
        }
        if !(max_rate_hz > 0.0 && max_rate_hz.is_finite()) {
            return Err(WindowConfigError::Rate(max_rate_hz));
        }
        Ok(Self {
            length_s,
            max_rate_hz,
        })
    }

    /// The window length `W`, seconds.
    pub fn length_s(&self) -> f64 {
        self.length_s
    }

    /// The highest input rate the buffers are sized for, hertz.
    pub fn max_rate_hz(&self) -> f64 {
        self.max_rate_hz
    }

    /// Samples a window holds at the maximum rate, plus slack for timestamp jitter: what its
    /// buffers are sized for.
    pub fn capacity(&self) -> usize {
        (self.length_s * self.max_rate_hz).ceil() as usize + 2
    }
}

/// What the window keeps of each sample.
#[derive(Clone, Copy, Debug)]
struct Entry {
    time: f64,
    position: Vector3<f64>,
    channels: [f64; CHANNEL_COUNT],
    translation_power: f64,
    rotation_power: f64,
    directional: DirectionalTerms,
}

/// Sums of `x - K` and `(x - K)²` for a shift `K` near the data.
///
/// Plain sums of `x` and `x²` lose the variance to cancellation when the mean is large against
/// the spread (a 20 N baseline with 0.01 N of noise), and sliding Welford updates accumulate
/// drift when a loud stretch leaves the window. Here the sums are compensated, so adding and
/// later removing a term cancels to the rounding of the current sum, and the shift keeps the
/// final `Σ(x-K)² - (Σ(x-K))²/n` well conditioned as long as `|mean - K|` stays within a few
/// standard deviations. When it does not, the window re-syncs: `K` becomes the current median
/// (which is within one standard deviation of the mean) and the sums are recomputed exactly.
#[derive(Clone, Copy, Debug, Default)]
struct ShiftedSums {
    shift: f64,
    first: CompensatedSum,
    second: CompensatedSum,
}

impl ShiftedSums {
    fn add(&mut self, x: f64) {
        let d = x - self.shift;
        self.first.add(d);
        self.second.add(d * d);
    }

    fn remove(&mut self, x: f64) {
        let d = x - self.shift;
        self.first.add(-d);
        self.second.add(-d * d);
    }

    /// Mean and sum of squared deviations of the `count` values added.
    fn moments(&self, count: f64) -> (f64, f64) {
        let first = self.first.value();
        (
            self.shift + first / count,
            self.second.value() - first * first / count,
        )
    }

    /// Whether the shift has drifted so far from the mean that the moments lose precision, or
    /// a non-finite value (invalid input) has poisoned the sums, which only a recomputation
    /// clears once that value has left the window.
    fn is_stale(&self, count: f64) -> bool {
        let first = self.first.value();
        let squared_deviations = self.second.value() - first * first / count;
        !(first.is_finite() && squared_deviations.is_finite())
            || first * first > MAX_SHIFT_IN_STD * MAX_SHIFT_IN_STD * count * squared_deviations
    }
}

/// A sorted copy of the window's values of one channel, for the median.
///
/// Insertion and removal are a binary search plus a shift of the tail (a `memmove` of at most
/// the window, no comparisons), which at window sizes up to thousands of samples is faster than
/// two heaps with lazy deletion and simpler to get exactly right.
#[derive(Clone, Debug)]
struct SortedValues(Vec<f64>);

impl SortedValues {
    fn insert(&mut self, x: f64) {
        let at = self.0.partition_point(|v| v.total_cmp(&x).is_lt());
        self.0.insert(at, x);
    }

    fn remove(&mut self, x: f64) {
        let at = self.0.partition_point(|v| v.total_cmp(&x).is_lt());
        self.0.remove(at);
    }

    /// numpy's median: the middle value, or the mean of the two middle values.
    fn median(&self) -> f64 {
        let n = self.0.len();
        if n % 2 == 1 {
            self.0[n / 2]
        } else {
            (self.0[n / 2 - 1] + self.0[n / 2]) / 2.0
        }
    }
}

/// Indices of the window's samples whose value could still become the extreme, for an
/// O(1)-amortised sliding minimum or maximum. For the maximum the earliest of equal values is
/// kept in front, matching numpy's `argmax`.
#[derive(Clone, Debug)]
struct MonotonicQueue {
    indices: VecDeque<u64>,
    is_maximum: bool,
}

impl MonotonicQueue {
    fn new(capacity: usize, is_maximum: bool) -> Self {
        Self {
            indices: VecDeque::with_capacity(capacity),
            is_maximum,
        }
    }

    fn push(&mut self, index: u64, value: f64, value_of: impl Fn(u64) -> f64) {
        while let Some(&back) = self.indices.back() {
            let dominated = if self.is_maximum {
                value_of(back) < value
            } else {
                value_of(back) > value
            };
            if !dominated {
                break;
            }
            self.indices.pop_back();
        }
        self.indices.push_back(index);
    }

    fn evict(&mut self, index: u64) {
        if self.indices.front() == Some(&index) {
            self.indices.pop_front();
        }
    }

    fn front(&self) -> u64 {
        self.indices[0]
    }
}

/// The features of the last `W` seconds, updated in O(1) amortised work per sample (the
/// median: a binary search and a tail shift) instead of recomputing the window.
///
/// Window membership: after a sample at time `t` is pushed, the window holds the samples with
/// `t - t_i < W` (a sample exactly `W` old, within 1 µs, is out), so at rate `r` it holds
/// `W · r` samples; after a gap longer than `W` it holds only the new sample. Samples must come
/// in time order: a sample earlier than its predecessor (or with a NaN time) starts a new
/// window. The features equal [`crate::segment_features`] on the same samples up to rounding.
///
/// Allocation-free after construction as long as the window never holds more samples than
/// [`WindowConfig`] sized it for (`W · max_rate + 2`); faster input, or many samples with one
/// timestamp, grows the buffers once to the new size rather than dropping samples.
#[derive(Clone, Debug)]
pub struct SlidingWindow {
    length_s: f64,
    entries: VecDeque<Entry>,
    /// Index (counting every sample pushed) of `entries[0]`.
    first_index: u64,
    maxima: [MonotonicQueue; CHANNEL_COUNT],
    minima: [MonotonicQueue; CHANNEL_COUNT],
    sorted: [SortedValues; CHANNEL_COUNT],
    sums: [ShiftedSums; CHANNEL_COUNT],
    /// `Σ(|f| - K_f)(|τ| - K_τ)` with the shifts of the force and torque sums.
    force_torque_product: CompensatedSum,
    translation_power: CompensatedSum,
    rotation_power: CompensatedSum,
    directional: DirectionalSums,
    resyncs: u64,
    features: [f64; FEATURE_COUNT],
}

impl SlidingWindow {
    /// An empty window with all buffers allocated.
    pub fn new(config: &WindowConfig) -> Self {
        let capacity = config.capacity();
        Self {
            length_s: config.length_s,
            entries: VecDeque::with_capacity(capacity),
            first_index: 0,
            maxima: std::array::from_fn(|_| MonotonicQueue::new(capacity, true)),
            minima: std::array::from_fn(|_| MonotonicQueue::new(capacity, false)),
            sorted: std::array::from_fn(|_| SortedValues(Vec::with_capacity(capacity))),
            sums: [ShiftedSums::default(); CHANNEL_COUNT],
            force_torque_product: CompensatedSum::default(),
            translation_power: CompensatedSum::default(),
            rotation_power: CompensatedSum::default(),
            directional: DirectionalSums::default(),
            resyncs: 0,
            features: [0.0; FEATURE_COUNT],
        }
    }

    /// Empties the window, keeping its buffers, e.g. before the next demonstration.
    pub fn reset(&mut self) {
        self.first_index += self.entries.len() as u64;
        self.entries.clear();
        for queue in self.maxima.iter_mut().chain(&mut self.minima) {
            queue.indices.clear();
        }
        for sorted in &mut self.sorted {
            sorted.0.clear();
        }
        self.sums = [ShiftedSums::default(); CHANNEL_COUNT];
        self.force_torque_product = CompensatedSum::default();
        self.translation_power = CompensatedSum::default();
        self.rotation_power = CompensatedSum::default();
        self.directional = DirectionalSums::default();
    }

    /// Number of samples in the window.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether no sample has been pushed since construction or [`SlidingWindow::reset`].
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// How often the running sums were recomputed exactly to restore precision (a diagnostic:
    /// it should stay a small fraction of the samples pushed).
    pub fn resync_count(&self) -> u64 {
        self.resyncs
    }

    /// The features of the window as of the last push (all zeros before the first).
    pub fn features(&self) -> &[f64; FEATURE_COUNT] {
        &self.features
    }

    /// Adds a sample, drops those now `W` or more seconds old, and returns the window's
    /// features in [`crate::FEATURE_NAMES`] order. A sample off the feature grid
    /// ([`DerivedSample::on_grid`] false) only repeats the latest grid sample and is skipped,
    /// as in [`crate::segment_features`].
    pub fn push(&mut self, sample: DerivedSample) -> &[f64; FEATURE_COUNT] {
        if !sample.on_grid {
            return &self.features;
        }
        let entry = Entry {
            time: sample.time,
            position: sample.position,
            channels: channels(&sample),
            translation_power: sample.translation_power,
            rotation_power: sample.rotation_power,
            directional: DirectionalTerms::of(&sample),
        };
        if self
            .entries
            .back()
            .is_some_and(|last| entry.time < last.time || entry.time.is_nan())
        {
            self.reset();
        }
        while let Some(oldest) = self.entries.front() {
            if entry.time - oldest.time < self.length_s - EDGE_TOLERANCE_S {
                break;
            }
            self.evict_oldest();
        }
        self.append(entry);

        let count = self.entries.len() as f64;
        if self.sums.iter().any(|sums| sums.is_stale(count)) {
            self.resync();
        }
        self.summary().write_features(&mut self.features);
        &self.features
    }

    fn value(&self, channel: usize, index: u64) -> f64 {
        self.entries[(index - self.first_index) as usize].channels[channel]
    }

    fn append(&mut self, entry: Entry) {
        let index = self.first_index + self.entries.len() as u64;
        self.entries.push_back(entry);
        for channel in 0..CHANNEL_COUNT {
            let x = entry.channels[channel];
            let entries = &self.entries;
            let first_index = self.first_index;
            let value_of = |i: u64| entries[(i - first_index) as usize].channels[channel];
            self.maxima[channel].push(index, x, value_of);
            self.minima[channel].push(index, x, value_of);
            self.sorted[channel].insert(x);
            self.sums[channel].add(x);
        }
        self.add_cross_terms(&entry, 1.0);
    }

    fn evict_oldest(&mut self) {
        let Some(entry) = self.entries.pop_front() else {
            return;
        };
        for channel in 0..CHANNEL_COUNT {
            let x = entry.channels[channel];
            self.maxima[channel].evict(self.first_index);
            self.minima[channel].evict(self.first_index);
            self.sorted[channel].remove(x);
            self.sums[channel].remove(x);
        }
        self.add_cross_terms(&entry, -1.0);
        self.first_index += 1;
    }

    /// Adds (`sign = 1`) or removes (`sign = -1`) an entry's power and force-torque terms.
    fn add_cross_terms(&mut self, entry: &Entry, sign: f64) {
        let force = entry.channels[FORCE] - self.sums[FORCE].shift;
        let torque = entry.channels[TORQUE] - self.sums[TORQUE].shift;
        self.force_torque_product.add(sign * (force * torque));
        self.translation_power.add(sign * entry.translation_power);
        self.rotation_power.add(sign * entry.rotation_power);
        self.directional.add(&entry.directional, sign);
    }

    /// Recomputes every running sum from the entries, around the current medians.
    fn resync(&mut self) {
        self.resyncs += 1;
        for channel in 0..CHANNEL_COUNT {
            let mut sums = ShiftedSums {
                shift: self.sorted[channel].median(),
                ..ShiftedSums::default()
            };
            for entry in &self.entries {
                sums.add(entry.channels[channel]);
            }
            self.sums[channel] = sums;
        }
        self.force_torque_product = CompensatedSum::default();
        self.translation_power = CompensatedSum::default();
        self.rotation_power = CompensatedSum::default();
        self.directional = DirectionalSums::default();
        for i in 0..self.entries.len() {
            let entry = self.entries[i];
            self.add_cross_terms(&entry, 1.0);
        }
    }

    fn summary(&self) -> Summary {
        let count = self.entries.len();
        let n = count as f64;
        let first = self.entries[0];
        let last = self.entries[count - 1];
        let channels = std::array::from_fn(|channel| {
            let (mean, squared_deviations) = self.sums[channel].moments(n);
            ChannelSummary {
                mean,
                squared_deviations,
                minimum: self.value(channel, self.minima[channel].front()),
                maximum: self.value(channel, self.maxima[channel].front()),
                median: self.sorted[channel].median(),
            }
        });
        let force_first = self.sums[FORCE].first.value();
        let torque_first = self.sums[TORQUE].first.value();
        let max_force_index = self.maxima[FORCE].front();
        Summary {
            count,
            first_time: first.time,
            last_time: last.time,
            first_position: first.position,
            last_position: last.position,
            first_force: first.channels[FORCE],
            last_force: last.channels[FORCE],
            max_force_time: self.entries[(max_force_index - self.first_index) as usize].time,
            channels,
            mean_translation_power: self.translation_power.value() / n,
            mean_rotation_power: self.rotation_power.value() / n,
            force_torque_codeviation: self.force_torque_product.value()
                - force_first * torque_first / n,
            directional: self.directional.totals(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn config_is_checked_on_construction_and_on_load() {
        assert_eq!(
            WindowConfig::new(0.0, 50.0),
            Err(WindowConfigError::Length(0.0))
        );
        assert!(WindowConfig::new(0.4, f64::INFINITY).is_err());
        let config = WindowConfig::default();
        let json = serde_json::to_string(&config).unwrap();
        assert_eq!(json, r#"{"length_s":0.4,"max_rate_hz":2000.0}"#);
        assert_eq!(serde_json::from_str::<WindowConfig>(&json).unwrap(), config);
        let bad = serde_json::from_str::<WindowConfig>(r#"{"length_s":-1.0,"max_rate_hz":50.0}"#);
        assert!(bad.unwrap_err().to_string().contains("window length -1 s"));
    }
}
