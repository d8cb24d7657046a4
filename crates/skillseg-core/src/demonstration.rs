use crate::{LabelRun, Sample, Segment, Skill, label_runs, runs_to_segments};
use serde::{Deserialize, Serialize};
use std::fmt;

/// Where a demonstration came from and how it was sampled.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DemoMeta {
    /// Free-form origin, e.g. a file path or `sim:user3/stamping/seed42`.
    pub source: String,
    /// The rate the recording was made at, if known, Hz. Samples may still jitter around it.
    pub nominal_rate_hz: Option<f64>,
}

/// A recorded (or simulated) kinesthetic demonstration: samples in strictly increasing time,
/// with optional per-sample ground-truth labels.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Demonstration {
    /// Origin and sampling information.
    pub meta: DemoMeta,
    samples: Vec<Sample>,
    labels: Option<Vec<Skill>>,
}

/// Why a set of samples and labels does not form a valid demonstration.
#[derive(Clone, Debug, PartialEq)]
pub enum DemonstrationError {
    /// Sample `index` is not later than the one before it.
    TimeNotIncreasing {
        /// Index of the offending sample.
        index: usize,
        /// Its timestamp.
        time: f64,
        /// The previous sample's timestamp.
        previous: f64,
    },
    /// A value of sample `index` is NaN or infinite.
    NonFinite {
        /// Index of the offending sample.
        index: usize,
    },
    /// The label vector does not have one label per sample.
    LabelCount {
        /// Number of samples.
        samples: usize,
        /// Number of labels.
        labels: usize,
    },
}

impl fmt::Display for DemonstrationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DemonstrationError::TimeNotIncreasing {
                index,
                time,
                previous,
            } => write!(
                f,
                "sample {index}: time {time} is not after the previous sample's time {previous}"
            ),
            DemonstrationError::NonFinite { index } => {
                write!(f, "sample {index}: a value is NaN or infinite")
            }
            DemonstrationError::LabelCount { samples, labels } => {
                write!(f, "{labels} labels for {samples} samples")
            }
        }
    }
}

impl std::error::Error for DemonstrationError {}

fn is_finite(sample: &Sample) -> bool {
    sample.time.is_finite()
        && sample.position.iter().all(|v| v.is_finite())
        && sample.orientation.coords.iter().all(|v| v.is_finite())
        && sample.force.iter().all(|v| v.is_finite())
        && sample.torque.iter().all(|v| v.is_finite())
        && sample.gripper_width.is_finite()
}

impl Demonstration {
    /// Builds a demonstration, checking that timestamps strictly increase, every value is finite
    /// and, when labels are given, that there is one per sample.
    pub fn new(
        meta: DemoMeta,
        samples: Vec<Sample>,
        labels: Option<Vec<Skill>>,
    ) -> Result<Self, DemonstrationError> {
        for (index, sample) in samples.iter().enumerate() {
            if !is_finite(sample) {
                return Err(DemonstrationError::NonFinite { index });
            }
            if index > 0 && sample.time <= samples[index - 1].time {
                return Err(DemonstrationError::TimeNotIncreasing {
                    index,
                    time: sample.time,
                    previous: samples[index - 1].time,
                });
            }
        }
        if let Some(labels) = &labels
            && labels.len() != samples.len()
        {
            return Err(DemonstrationError::LabelCount {
                samples: samples.len(),
                labels: labels.len(),
            });
        }
        Ok(Demonstration {
            meta,
            samples,
            labels,
        })
    }

    /// The samples, in strictly increasing time.
    pub fn samples(&self) -> &[Sample] {
        &self.samples
    }

    /// Ground-truth labels, one per sample, if the demonstration is labelled.
    pub fn labels(&self) -> Option<&[Skill]> {
        self.labels.as_deref()
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// The sample timestamps.
    pub fn times(&self) -> Vec<f64> {
        self.samples.iter().map(|s| s.time).collect()
    }

    /// The median time step, seconds: a robust estimate of the sample period that tolerates
    /// jitter and dropped samples. `None` with fewer than two samples.
    pub fn median_period(&self) -> Option<f64> {
        if self.samples.len() < 2 {
            return None;
        }
        let mut steps: Vec<f64> = self
            .samples
            .windows(2)
            .map(|w| w[1].time - w[0].time)
            .collect();
        let mid = steps.len() / 2;
        let (_, median, _) = steps.select_nth_unstable_by(mid, f64::total_cmp);
        Some(*median)
    }

    /// End of the demonstration's time span: the last timestamp plus one sample period (the
    /// nominal one if known, else the median step), so that segments tile a half-open interval.
    pub fn end_time(&self) -> f64 {
        let Some(last) = self.samples.last() else {
            return 0.0;
        };
        let period = self
            .meta
            .nominal_rate_hz
            .map(|rate| 1.0 / rate)
            .or_else(|| self.median_period())
            .unwrap_or(0.0);
        last.time + period
    }

    /// Ground-truth label runs, if labelled.
    pub fn label_runs(&self) -> Option<Vec<LabelRun>> {
        self.labels().map(label_runs)
    }

    /// Ground-truth segments, if labelled.
    pub fn segments(&self) -> Option<Vec<Segment>> {
        let runs = self.label_runs()?;
        Some(runs_to_segments(&runs, &self.times(), self.end_time()))
    }

    /// The same recording at `rate_hz`: the samples (and their labels) lying within half a
    /// median period of every `1/rate_hz` seconds from the first sample, as if a slower sensor
    /// had sampled the same motion. A grid point whose sample was dropped stays empty, so
    /// dropped samples do not shift the ones after them (as taking every n-th sample would).
    /// A rate at or above the recording's keeps every sample.
    pub fn decimated(&self, rate_hz: f64) -> Demonstration {
        let (Some(first), Some(period)) = (self.samples.first(), self.median_period()) else {
            return self.clone();
        };
        let step = 1.0 / rate_hz;
        if step <= period || !step.is_finite() {
            return self.clone();
        }
        let keep = |sample: &Sample| {
            let ticks = (sample.time - first.time) / step;
            (ticks - ticks.round()).abs() * step < 0.5 * period
        };
        let kept: Vec<usize> = (0..self.samples.len())
            .filter(|&i| keep(&self.samples[i]))
            .collect();
        Demonstration {
            meta: DemoMeta {
                source: self.meta.source.clone(),
                nominal_rate_hz: Some(rate_hz),
            },
            samples: kept.iter().map(|&i| self.samples[i]).collect(),
            labels: self
                .labels
                .as_ref()
                .map(|labels| kept.iter().map(|&i| labels[i]).collect()),
        }
    }

    /// Takes the demonstration apart into its metadata, samples and labels.
    pub fn into_parts(self) -> (DemoMeta, Vec<Sample>, Option<Vec<Skill>>) {
        (self.meta, self.samples, self.labels)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::GripperState;
    use nalgebra::{Quaternion, Vector3};

    fn sample(time: f64) -> Sample {
        Sample {
            time,
            position: Vector3::zeros(),
            orientation: Quaternion::identity(),
            force: Vector3::zeros(),
            torque: Vector3::zeros(),
            gripper_width: 0.085,
            gripper_state: GripperState::NoObject,
        }
    }

    #[test]
    fn rejects_time_that_does_not_increase() {
        let err = Demonstration::new(
            DemoMeta::default(),
            vec![sample(0.0), sample(0.1), sample(0.1)],
            None,
        )
        .unwrap_err();
        assert_eq!(
            err,
            DemonstrationError::TimeNotIncreasing {
                index: 2,
                time: 0.1,
                previous: 0.1
            }
        );
    }

    #[test]
    fn rejects_non_finite_values_and_label_count_mismatch() {
        let mut bad = sample(0.0);
        bad.force.x = f64::NAN;
        assert_eq!(
            Demonstration::new(DemoMeta::default(), vec![bad], None).unwrap_err(),
            DemonstrationError::NonFinite { index: 0 }
        );
        assert!(matches!(
            Demonstration::new(DemoMeta::default(), vec![sample(0.0)], Some(vec![])),
            Err(DemonstrationError::LabelCount { .. })
        ));
    }

    #[test]
    fn median_period_ignores_a_dropout() {
        let times = [0.0, 0.02, 0.04, 0.06, 1.0, 1.02, 1.04];
        let demo = Demonstration::new(
            DemoMeta::default(),
            times.iter().map(|&t| sample(t)).collect(),
            None,
        )
        .unwrap();
        assert!((demo.median_period().unwrap() - 0.02).abs() < 1e-12);
        assert!((demo.end_time() - 1.06).abs() < 1e-12);
    }

    #[test]
    fn decimation_keeps_the_samples_on_the_slower_clock_despite_a_dropped_one() {
        // 500 Hz with ±0.1 ms jitter, the sample at 60 ms dropped; labelled move then press.
        let mut samples = Vec::new();
        let mut labels = Vec::new();
        for k in (0..100).filter(|&k| k != 30) {
            let jitter = if k % 2 == 0 { 1e-4 } else { -1e-4 };
            samples.push(sample(k as f64 * 0.002 + jitter));
            labels.push(if k < 50 { Skill::Move } else { Skill::Press });
        }
        let demo = Demonstration::new(DemoMeta::default(), samples, Some(labels)).unwrap();
        let slow = demo.decimated(50.0);
        let times: Vec<f64> = slow
            .samples()
            .iter()
            .map(|s| (s.time * 1e3).round())
            .collect();
        assert_eq!(
            times,
            [0.0, 20.0, 40.0, 80.0, 100.0, 120.0, 140.0, 160.0, 180.0]
        );
        assert_eq!(slow.labels().unwrap()[3], Skill::Move);
        assert_eq!(slow.labels().unwrap()[4], Skill::Press);
        assert_eq!(slow.meta.nominal_rate_hz, Some(50.0));
        // No faster than it is: unchanged.
        assert_eq!(demo.decimated(1000.0), demo);
    }
}
