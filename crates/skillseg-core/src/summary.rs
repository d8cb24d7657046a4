//! A compact description of a demonstration: timing, labels and signal ranges.

use crate::{Demonstration, GripperState, Sample, Skill};
use serde::{Deserialize, Serialize};

/// The smallest and largest value of a signal.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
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
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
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
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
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
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct GripperStateCounts {
    /// `h = -1`.
    pub no_object: usize,
    /// `h = 0`.
    pub moving: usize,
    /// `h = 1`.
    pub holding: usize,
}

/// Ranges of the wrench signals, sensor frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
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
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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
        let mut builder = SummaryBuilder::new(demo.meta.nominal_rate_hz);
        let labels = demo.labels();
        for (index, sample) in demo.samples().iter().enumerate() {
            builder.push(sample, labels.map(|labels| labels[index]));
        }
        builder.finish()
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

/// Builds a [`DemoSummary`] one sample at a time, so that a recording too large to load can be
/// summarised while it streams from disk.
///
/// It keeps 8 bytes per sample (the time steps, for an exact median period) instead of the
/// whole sample. Samples must come in strictly increasing time, as a [`Demonstration`] holds
/// them. Whether the summary is labelled is decided by the first sample; an unlabelled sample
/// after that is counted in the current run.
#[derive(Clone, Debug)]
pub struct SummaryBuilder {
    nominal_rate_hz: Option<f64>,
    running: Option<Running>,
}

#[derive(Clone, Debug)]
struct Running {
    samples: usize,
    start: f64,
    last_time: f64,
    steps: Vec<f64>,
    /// The longest step so far and the time it starts from.
    largest_gap: (f64, f64),
    wrench: WrenchRanges,
    gripper_width: ValueRange,
    gripper_states: GripperStateCounts,
    /// Runs so far; the last one's duration is set when it ends.
    runs: Option<Vec<RunSummary>>,
}

fn point(value: f64) -> ValueRange {
    ValueRange {
        min: value,
        max: value,
    }
}

impl SummaryBuilder {
    /// A builder for a recording made at `nominal_rate_hz`, if known (it sets the length of the
    /// last sample's period, as in [`Demonstration::end_time`]).
    pub fn new(nominal_rate_hz: Option<f64>) -> Self {
        SummaryBuilder {
            nominal_rate_hz,
            running: None,
        }
    }

    /// Adds the next sample and its label, if labelled.
    pub fn push(&mut self, sample: &Sample, label: Option<Skill>) {
        let Some(running) = &mut self.running else {
            self.running = Some(Running {
                samples: 1,
                start: sample.time,
                last_time: sample.time,
                steps: Vec::new(),
                largest_gap: (f64::NEG_INFINITY, sample.time),
                wrench: WrenchRanges {
                    force: [sample.force.x, sample.force.y, sample.force.z].map(point),
                    torque: [sample.torque.x, sample.torque.y, sample.torque.z].map(point),
                    force_norm: point(sample.force_norm()),
                    torque_norm: point(sample.torque_norm()),
                },
                gripper_width: point(sample.gripper_width),
                gripper_states: GripperStateCounts::default().counting(sample.gripper_state),
                runs: label.map(|label| {
                    vec![RunSummary {
                        label,
                        first_sample: 0,
                        samples: 1,
                        start: sample.time,
                        duration: 0.0,
                    }]
                }),
            });
            return;
        };
        let step = sample.time - running.last_time;
        running.steps.push(step);
        // Strictly longer: of equally long steps the first is reported.
        if step > running.largest_gap.0 {
            running.largest_gap = (step, running.last_time);
        }
        let wrench = &mut running.wrench;
        for axis in 0..3 {
            wrench.force[axis] = wrench.force[axis].including(sample.force[axis]);
            wrench.torque[axis] = wrench.torque[axis].including(sample.torque[axis]);
        }
        wrench.force_norm = wrench.force_norm.including(sample.force_norm());
        wrench.torque_norm = wrench.torque_norm.including(sample.torque_norm());
        running.gripper_width = running.gripper_width.including(sample.gripper_width);
        running.gripper_states = running.gripper_states.counting(sample.gripper_state);
        if let Some(runs) = &mut running.runs
            && let Some(current) = runs.last_mut()
        {
            match label {
                Some(label) if label != current.label => {
                    current.duration = sample.time - current.start;
                    runs.push(RunSummary {
                        label,
                        first_sample: running.samples,
                        samples: 1,
                        start: sample.time,
                        duration: 0.0,
                    });
                }
                _ => current.samples += 1,
            }
        }
        running.samples += 1;
        running.last_time = sample.time;
    }

    /// The summary of the samples pushed; `None` if there were none.
    pub fn finish(self) -> Option<DemoSummary> {
        let mut running = self.running?;
        let timing = timing(&mut running);
        // The same rule as `Demonstration::end_time`: one period after the last sample.
        let period = self
            .nominal_rate_hz
            .map(|rate| 1.0 / rate)
            .or(timing.map(|timing| timing.median_period))
            .unwrap_or(0.0);
        let end = running.last_time + period;
        if let Some(last) = running.runs.as_mut().and_then(|runs| runs.last_mut()) {
            last.duration = end - last.start;
        }
        Some(DemoSummary {
            samples: running.samples,
            start: running.start,
            duration: end - running.start,
            timing,
            label_runs: running.runs,
            wrench: running.wrench,
            gripper_width: running.gripper_width,
            gripper_states: running.gripper_states,
        })
    }
}

impl GripperStateCounts {
    fn counting(mut self, state: GripperState) -> Self {
        *match state {
            GripperState::NoObject => &mut self.no_object,
            GripperState::Moving => &mut self.moving,
            GripperState::Holding => &mut self.holding,
        } += 1;
        self
    }
}

fn timing(running: &mut Running) -> Option<Timing> {
    let steps = &mut running.steps;
    if steps.is_empty() {
        return None;
    }
    let count = steps.len() as f64;
    let mean = steps.iter().sum::<f64>() / count;
    let variance = steps.iter().map(|step| (step - mean).powi(2)).sum::<f64>() / count;
    let span = running.last_time - running.start;
    let (largest_gap, largest_gap_at) = running.largest_gap;
    // The median as `Demonstration::median_period` takes it.
    let mid = steps.len() / 2;
    let median_period = *steps.select_nth_unstable_by(mid, f64::total_cmp).1;
    Some(Timing {
        mean_rate_hz: count / span,
        median_period,
        jitter: variance.sqrt(),
        largest_gap,
        largest_gap_at,
        long_steps: steps
            .iter()
            .filter(|&&step| step > 1.5 * median_period)
            .count(),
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
    fn summary_agrees_with_the_demonstration_on_period_and_end() {
        let times = [0.0, 0.02, 0.05, 0.06, 0.5, 0.52, 0.54];
        let labels = vec![Move, Move, Pick, Pick, Move, Press, Press];
        let mut demonstration = demo(&times, Some(labels));
        for nominal_rate_hz in [None, Some(40.0)] {
            demonstration.meta.nominal_rate_hz = nominal_rate_hz;
            let summary = DemoSummary::of(&demonstration).unwrap();
            let timing = summary.timing.unwrap();
            assert_eq!(timing.median_period, demonstration.median_period().unwrap());
            assert_eq!(summary.start + summary.duration, demonstration.end_time());
            let segments = demonstration.segments().unwrap();
            let runs = summary.label_runs.unwrap();
            assert_eq!(runs.len(), segments.len());
            for (run, segment) in runs.iter().zip(&segments) {
                assert_eq!((run.label, run.start), (segment.label, segment.start));
                assert!((run.duration - segment.duration()).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn summary_round_trips_through_json() {
        let summary =
            DemoSummary::of(&demo(&[0.0, 0.1, 0.25], Some(vec![Move, Pick, Pick]))).unwrap();
        let json = serde_json::to_string(&summary).unwrap();
        assert!(json.contains("\"label\":\"pick\""), "{json}");
        // Field by field: serde_json's default float parsing may be off in the last bit.
        let back: DemoSummary = serde_json::from_str(&json).unwrap();
        assert_eq!(back.samples, summary.samples);
        assert_eq!(back.gripper_states, summary.gripper_states);
        let shape = |s: &DemoSummary| -> Vec<(Skill, usize, usize)> {
            let runs = s.label_runs.as_deref().unwrap_or_default();
            runs.iter()
                .map(|r| (r.label, r.first_sample, r.samples))
                .collect()
        };
        assert_eq!(shape(&back), shape(&summary));
        assert!((back.duration - summary.duration).abs() < 1e-12);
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
