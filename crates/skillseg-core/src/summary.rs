//! A compact description of a demonstration: timing, labels and signal ranges.

use crate::{Demonstration, GripperState, Sample, Skill};
use serde::Serialize;

/// The smallest and largest value of a signal.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ValueRange {
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

impl ValueRange {
    /// Widens the range to include `value`.
    fn including(self, value: f64) -> Self {
        ValueRange {
            min: self.min.min(value),
            max: self.max.max(value),
        }
    }
}

/// How regularly the samples are spaced. Needs at least two samples.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Timing {
    /// Samples per second over the whole recording: `(n - 1) / (last - first time)`.
    pub mean_rate_hz: f64,
    /// Median time step, seconds: the period, robust to dropped samples.
    pub median_period: f64,
    /// Standard deviation of the time steps, seconds.
    pub jitter: f64,
    /// The longest time step, seconds.
    pub largest_gap: f64,
    /// Time of the sample the longest step starts from, seconds.
    pub largest_gap_at: f64,
    /// Steps longer than 1.5 median periods: places where samples were dropped.
    pub long_steps: usize,
}

/// One maximal run of equal ground-truth labels.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RunSummary {
    /// The label of the run.
    pub label: Skill,
    /// Index of its first sample.
    pub first_sample: usize,
    /// Number of samples in it.
    pub samples: usize,
    /// Time of its first sample, seconds.
    pub start: f64,
    /// Length of its segment, seconds.
    pub duration: f64,
}

/// How many samples have each gripper state.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct GripperStateCounts {
    /// `h = -1`.
    pub no_object: usize,
    /// `h = 0`.
    pub moving: usize,
    /// `h = 1`.
    pub holding: usize,
}

/// Ranges of the wrench signals, sensor frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct WrenchRanges {
    /// Force x, y, z, newtons.
    pub force: [ValueRange; 3],
    /// Torque x, y, z, newton-metres.
    pub torque: [ValueRange; 3],
    /// `|f|`, newtons.
    pub force_norm: ValueRange,
    /// `|τ|`, newton-metres.
    pub torque_norm: ValueRange,
}

/// What `skillseg inspect` reports about a demonstration.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DemoSummary {
    /// Number of samples.
    pub samples: usize,
    /// Time of the first sample, seconds.
    pub start: f64,
    /// Time covered, seconds: from the first sample to the end of the last sample's period
    /// ([`Demonstration::end_time`]), so that the label runs' durations add up to it.
    pub duration: f64,
    /// Sample spacing; `None` with a single sample.
    pub timing: Option<Timing>,
    /// Ground-truth label runs in order, if labelled.
    pub label_runs: Option<Vec<RunSummary>>,
    /// Force and torque ranges.
    pub wrench: WrenchRanges,
    /// Range of the gripper opening width, metres.
    pub gripper_width: ValueRange,
    /// Samples per gripper state.
    pub gripper_states: GripperStateCounts,
}

impl DemoSummary {
    /// Summarises a demonstration; `None` if it has no samples.
    pub fn of(demo: &Demonstration) -> Option<Self> {
        let samples = demo.samples();
        let first = samples.first()?;
        let range = |signal: fn(&Sample) -> f64| {
            let start = ValueRange {
                min: signal(first),
                max: signal(first),
            };
            samples
                .iter()
                .map(signal)
                .fold(start, ValueRange::including)
        };
        let wrench = WrenchRanges {
            force: [
                range(|s| s.force.x),
                range(|s| s.force.y),
                range(|s| s.force.z),
            ],
            torque: [
                range(|s| s.torque.x),
                range(|s| s.torque.y),
                range(|s| s.torque.z),
            ],
            force_norm: range(Sample::force_norm),
            torque_norm: range(Sample::torque_norm),
        };
        let mut gripper_states = GripperStateCounts::default();
        for sample in samples {
            *match sample.gripper_state {
                GripperState::NoObject => &mut gripper_states.no_object,
                GripperState::Moving => &mut gripper_states.moving,
                GripperState::Holding => &mut gripper_states.holding,
            } += 1;
        }
        let label_runs = demo
            .label_runs()
            .zip(demo.segments())
            .map(|(runs, segments)| {
                runs.iter()
                    .zip(segments)
                    .map(|(run, segment)| RunSummary {
                        label: run.label,
                        first_sample: run.range.start,
                        samples: run.range.len(),
                        start: segment.start,
                        duration: segment.duration(),
                    })
                    .collect()
            });
        Some(DemoSummary {
            samples: samples.len(),
            start: first.time,
            duration: demo.end_time() - first.time,
            timing: timing(demo),
            label_runs,
            wrench,
            gripper_width: range(|s| s.gripper_width),
            gripper_states,
        })
    }

    /// Total samples and duration per skill, in [`Skill::CONCRETE`] order, skipping absent ones.
    pub fn label_totals(&self) -> Vec<(Skill, usize, f64)> {
        let runs = self.label_runs.as_deref().unwrap_or_default();
        Skill::CONCRETE
            .iter()
            .filter_map(|&skill| {
                let of_skill = runs.iter().filter(|run| run.label == skill);
                let samples: usize = of_skill.clone().map(|run| run.samples).sum();
                let duration: f64 = of_skill.map(|run| run.duration).sum();
                (samples > 0).then_some((skill, samples, duration))
            })
            .collect()
    }
}

fn timing(demo: &Demonstration) -> Option<Timing> {
    let samples = demo.samples();
    let median_period = demo.median_period()?;
    let steps = samples.windows(2).map(|pair| pair[1].time - pair[0].time);
    let count = (samples.len() - 1) as f64;
    let mean = steps.clone().sum::<f64>() / count;
    let variance = steps.clone().map(|step| (step - mean).powi(2)).sum::<f64>() / count;
    // The first of equally long steps, so that a uniform recording reports its start.
    let (gap_index, largest_gap) = steps
        .clone()
        .enumerate()
        .reduce(|best, step| if step.1 > best.1 { step } else { best })?;
    let span = samples[samples.len() - 1].time - samples[0].time;
    Some(Timing {
        mean_rate_hz: count / span,
        median_period,
        jitter: variance.sqrt(),
        largest_gap,
        largest_gap_at: samples[gap_index].time,
        long_steps: steps.filter(|&step| step > 1.5 * median_period).count(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::DemoMeta;
    use Skill::*;
    use nalgebra::{Quaternion, Vector3};

    fn sample(time: f64, force_z: f64, state: GripperState) -> Sample {
        Sample {
            time,
            position: Vector3::zeros(),
            orientation: Quaternion::identity(),
            force: Vector3::new(3.0, 0.0, force_z),
            torque: Vector3::new(0.0, -0.5, 0.0),
            gripper_width: 0.02 + time,
            gripper_state: state,
        }
    }

    fn demo(times: &[f64], labels: Option<Vec<Skill>>) -> Demonstration {
        let samples = times
            .iter()
            .enumerate()
            .map(|(i, &t)| {
                let state = if i == 1 {
                    GripperState::Moving
                } else {
                    GripperState::Holding
                };
                sample(t, -4.0 * i as f64, state)
            })
            .collect();
        Demonstration::new(DemoMeta::default(), samples, labels).unwrap()
    }

    #[test]
    fn timing_reports_rate_jitter_and_the_dropout() {
        let times = [0.0, 0.02, 0.04, 0.06, 1.0, 1.02];
        let summary = DemoSummary::of(&demo(&times, None)).unwrap();
        let timing = summary.timing.unwrap();
        assert!((timing.median_period - 0.02).abs() < 1e-12);
        assert!((timing.mean_rate_hz - 5.0 / 1.02).abs() < 1e-9);
        assert!((timing.largest_gap - 0.94).abs() < 1e-12);
        assert_eq!(timing.largest_gap_at, 0.06);
        assert_eq!(timing.long_steps, 1);
        // Steps 0.02 x4 and 0.94: mean 0.204, population std 0.368.
        assert!((timing.jitter - 0.368).abs() < 1e-9, "{}", timing.jitter);
        assert!((summary.duration - 1.04).abs() < 1e-12);
        assert_eq!(summary.label_runs, None);
    }

    #[test]
    fn uniform_sampling_has_no_jitter() {
        let times: Vec<f64> = (0..100).map(|i| f64::from(i) * 0.5).collect();
        let timing = DemoSummary::of(&demo(&times, None))
            .unwrap()
            .timing
            .unwrap();
        assert!(timing.jitter < 1e-12);
        assert_eq!(timing.long_steps, 0);
        assert!((timing.mean_rate_hz - 2.0).abs() < 1e-12);
    }

    #[test]
    fn label_runs_have_durations_that_tile_the_recording() {
        let times = [0.0, 0.1, 0.2, 0.3, 0.4];
        let summary =
            DemoSummary::of(&demo(&times, Some(vec![Move, Press, Press, Move, Move]))).unwrap();
        let runs = summary.label_runs.clone().unwrap();
        let shape: Vec<_> = runs
            .iter()
            .map(|r| (r.label, r.first_sample, r.samples))
            .collect();
        assert_eq!(shape, [(Move, 0, 1), (Press, 1, 2), (Move, 3, 2)]);
        assert!((runs[1].duration - 0.2).abs() < 1e-12);
        assert_eq!(runs[2].start, 0.3);
        let total: f64 = runs.iter().map(|r| r.duration).sum();
        assert!((total - summary.duration).abs() < 1e-12);
        let totals = summary.label_totals();
        assert_eq!(totals.len(), 2);
        assert_eq!((totals[0].0, totals[0].1), (Move, 3));
        assert!((totals[0].2 - 0.3).abs() < 1e-12);
    }

    #[test]
    fn ranges_and_gripper_counts() {
        let summary = DemoSummary::of(&demo(&[0.0, 0.5, 1.0], None)).unwrap();
        assert_eq!(
            summary.wrench.force[2],
            ValueRange {
                min: -8.0,
                max: 0.0
            }
        );
        assert_eq!(summary.wrench.force[0], ValueRange { min: 3.0, max: 3.0 });
        assert_eq!(
            summary.wrench.force_norm,
            ValueRange {
                min: 3.0,
                max: 73f64.sqrt()
            }
        );
        assert_eq!(
            summary.wrench.torque_norm,
            ValueRange { min: 0.5, max: 0.5 }
        );
        assert_eq!(
            summary.gripper_width,
            ValueRange {
                min: 0.02,
                max: 1.02
            }
        );
        assert_eq!(
            summary.gripper_states,
            GripperStateCounts {
                no_object: 0,
                moving: 1,
                holding: 2
            }
        );
    }

    #[test]
    fn empty_and_single_sample_demonstrations() {
        assert_eq!(DemoSummary::of(&Demonstration::default()), None);
        let single = DemoSummary::of(&demo(&[3.0], Some(vec![Pick]))).unwrap();
        assert_eq!(single.samples, 1);
        assert_eq!(single.timing, None);
        assert_eq!(single.duration, 0.0);
        assert_eq!(single.label_runs.unwrap()[0].samples, 1);
    }
}
