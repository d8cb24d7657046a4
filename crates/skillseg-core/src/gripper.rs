//! The gripper state `h` derived from the finger width alone, for recordings that log the width
//! but not the gripper's own status (most robot drivers): shared by every reader that has to
//! reconstruct it, so that a bag and a CSV column map agree.

use crate::GripperState;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// Thresholds of [`derive_gripper_states`]. The defaults suit a parallel gripper with fingers
/// moving at 20 mm/s or faster and a width resolution better than 0.5 mm (Robotiq 2F-85,
/// Franka Hand).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GripperThresholds {
    /// The fingers are moving at a sample when the width varies by more than this, metres,
    /// within [`GripperThresholds::motion_window_s`] around it. Above the sensor's noise.
    pub motion_tolerance_m: f64,
    /// Length of the window centred on each sample, seconds; it always reaches at least the
    /// neighbouring samples, so slow recordings still see a change.
    pub motion_window_s: f64,
    /// Fingers that stopped after closing hold an object only if they stopped wider than this,
    /// metres; closed on nothing, they reach (nearly) zero.
    pub min_holding_width_m: f64,
}

impl Default for GripperThresholds {
    fn default() -> Self {
        GripperThresholds {
            motion_tolerance_m: 0.0005,
            motion_window_s: 0.06,
            min_holding_width_m: 0.003,
        }
    }
}

impl GripperThresholds {
    /// Checks that every threshold is a finite, non-negative number (the window positive).
    pub fn check(&self) -> Result<(), String> {
        let fields = [
            ("motion_tolerance_m", self.motion_tolerance_m),
            ("motion_window_s", self.motion_window_s),
            ("min_holding_width_m", self.min_holding_width_m),
        ];
        for (name, value) in fields {
            if !value.is_finite() || value < 0.0 {
                return Err(format!("{name} = {value} must be a finite number >= 0"));
            }
        }
        if self.motion_window_s == 0.0 {
            return Err("motion_window_s must be positive".into());
        }
        Ok(())
    }
}

/// The gripper state of every sample from its finger width: *moving* while the width changes
/// (by more than the tolerance within the window), *holding* after the fingers stopped closing
/// wider than the minimum width, *no object* otherwise, including before the first motion
/// (a recording cannot show that it started holding something).
///
/// `times` must increase and have the length of `widths`.
pub fn derive_gripper_states(
    times: &[f64],
    widths: &[f64],
    thresholds: &GripperThresholds,
) -> Vec<GripperState> {
    assert_eq!(times.len(), widths.len(), "one width per time");
    let moving = moving_flags(times, widths, thresholds);
    let mut states = Vec::with_capacity(widths.len());
    let mut at_rest = GripperState::NoObject;
    let mut run_start_width = None;
    for (index, &is_moving) in moving.iter().enumerate() {
        if is_moving {
            run_start_width.get_or_insert(widths[index.saturating_sub(1)]);
            states.push(GripperState::Moving);
            continue;
        }
        if let Some(start) = run_start_width.take() {
            let width = widths[index];
            let closed = width < start - thresholds.motion_tolerance_m;
            at_rest = if closed && width > thresholds.min_holding_width_m {
                GripperState::Holding
            } else if closed || width > start + thresholds.motion_tolerance_m {
                GripperState::NoObject
            } else {
                // Moved and came back: whatever was held before still is.
                at_rest
            };
        }
        states.push(at_rest);
    }
    states
}

/// Whether the width varies by more than the tolerance in the window around each sample.
/// Sliding minimum and maximum (monotonic queues) keep it linear in the number of samples.
fn moving_flags(times: &[f64], widths: &[f64], thresholds: &GripperThresholds) -> Vec<bool> {
    let half = thresholds.motion_window_s / 2.0;
    let mut minima: VecDeque<usize> = VecDeque::new();
    let mut maxima: VecDeque<usize> = VecDeque::new();
    let mut start = 0;
    let mut end = 0;
    let mut flags = Vec::with_capacity(widths.len());
    for (index, &time) in times.iter().enumerate() {
        while times[start] < time - half {
            start += 1;
        }
        let first = start.min(index.saturating_sub(1));
        while end < times.len() && (times[end] <= time + half || end <= index + 1) {
            while minima.back().is_some_and(|&j| widths[j] >= widths[end]) {
                minima.pop_back();
            }
            minima.push_back(end);
            while maxima.back().is_some_and(|&j| widths[j] <= widths[end]) {
                maxima.pop_back();
            }
            maxima.push_back(end);
            end += 1;
        }
        while minima.front().is_some_and(|&j| j < first) {
            minima.pop_front();
        }
        while maxima.front().is_some_and(|&j| j < first) {
            maxima.pop_front();
        }
        let spread = match (minima.front(), maxima.front()) {
            (Some(&low), Some(&high)) => widths[high] - widths[low],
            _ => 0.0,
        };
        flags.push(spread > thresholds.motion_tolerance_m);
    }
    flags
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Widths at 100 Hz: open at 0.08, close to `closed_at` from 1 s to 2 s, rest, then open
    /// again from 3 s to 4 s.
    fn close_and_open(closed_at: f64) -> (Vec<f64>, Vec<f64>) {
        let times: Vec<f64> = (0..500).map(|i| f64::from(i) * 0.01).collect();
        let widths = times
            .iter()
            .map(|&t| {
                let closing = (t - 1.0).clamp(0.0, 1.0);
                let opening = (t - 3.0).clamp(0.0, 1.0);
                0.08 - (0.08 - closed_at) * (closing - opening)
            })
            .collect();
        (times, widths)
    }

    fn state_at(times: &[f64], states: &[GripperState], time: f64) -> GripperState {
        states[times.iter().position(|&t| t >= time).unwrap()]
    }

    #[test]
    fn closing_on_an_object_holds_it_until_opening() {
        let (times, widths) = close_and_open(0.03);
        let states = derive_gripper_states(&times, &widths, &GripperThresholds::default());
        assert_eq!(state_at(&times, &states, 0.5), GripperState::NoObject);
        assert_eq!(state_at(&times, &states, 1.5), GripperState::Moving);
        assert_eq!(state_at(&times, &states, 2.5), GripperState::Holding);
        assert_eq!(state_at(&times, &states, 3.5), GripperState::Moving);
        assert_eq!(state_at(&times, &states, 4.5), GripperState::NoObject);
        // Moving exactly while the width changes, give or take half the window.
        let moving = states
            .iter()
            .filter(|&&s| s == GripperState::Moving)
            .count();
        assert!((195..=210).contains(&moving), "{moving} moving samples");
    }

    #[test]
    fn closing_on_nothing_holds_no_object() {
        let (times, widths) = close_and_open(0.0);
        let states = derive_gripper_states(&times, &widths, &GripperThresholds::default());
        assert_eq!(state_at(&times, &states, 2.5), GripperState::NoObject);
    }

    #[test]
    fn slow_recordings_still_see_motion() {
        // 10 Hz: the window holds only the sample itself, so the neighbours count.
        let times: Vec<f64> = (0..40).map(|i| f64::from(i) * 0.1).collect();
        let widths: Vec<f64> = times
            .iter()
            .map(|&t| 0.08 - 0.05 * (t - 1.0).clamp(0.0, 1.0))
            .collect();
        let states = derive_gripper_states(&times, &widths, &GripperThresholds::default());
        assert_eq!(state_at(&times, &states, 1.5), GripperState::Moving);
        assert_eq!(state_at(&times, &states, 3.0), GripperState::Holding);
    }

    #[test]
    fn thresholds_are_checked() {
        assert!(GripperThresholds::default().check().is_ok());
        let bad = GripperThresholds {
            motion_window_s: 0.0,
            ..GripperThresholds::default()
        };
        assert!(bad.check().is_err());
    }
}
