//! Decimation of the signals the page plots, so that it stays smooth at 1 kHz input.

use serde::{Deserialize, Serialize};
use skillseg_core::Sample;

/// Width of one plotted bucket, seconds: 50 points per second whatever the input rate.
pub const BUCKET_SECONDS: f64 = 0.02;

/// One plotted point: the summary of the samples in one bucket. Serialised as the array
/// `[time, position_z, force_z, force_norm]` to keep the pushes small.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlotPoint(pub f64, pub f64, pub f64, pub f64);

/// Turns samples into [`PlotPoint`]s, one per [`BUCKET_SECONDS`]. Within a bucket the force
/// values of largest magnitude are kept, so that short force peaks still show.
#[derive(Clone, Debug, Default)]
pub struct Decimator {
    open: Option<(f64, PlotPoint)>,
    points: Vec<PlotPoint>,
}

impl Decimator {
    /// Adds one sample.
    pub fn push(&mut self, sample: &Sample) {
        let force_norm = sample.force_norm();
        let force_z = sample.force.z;
        let z = sample.position.z;
        match &mut self.open {
            Some((bucket_start, point)) if sample.time < *bucket_start + BUCKET_SECONDS => {
                point.1 = z;
                if force_z.abs() > point.2.abs() {
                    point.2 = force_z;
                }
                point.3 = point.3.max(force_norm);
            }
            _ => {
                if let Some((_, point)) = self.open.take() {
                    self.points.push(point);
                }
                self.open = Some((sample.time, PlotPoint(sample.time, z, force_z, force_norm)));
            }
        }
    }

    /// Closed points, in time order, followed by the bucket still open.
    pub fn points(&self) -> impl Iterator<Item = PlotPoint> + '_ {
        self.points
            .iter()
            .copied()
            .chain(self.open.map(|(_, point)| point))
    }

    /// Number of closed points; an open bucket is not counted until it closes.
    pub fn closed(&self) -> usize {
        self.points.len()
    }

    /// The closed points from `first` on.
    pub fn closed_from(&self, first: usize) -> &[PlotPoint] {
        self.points.get(first..).unwrap_or_default()
    }

    /// Closes the open bucket (at the end of a recording).
    pub fn finish(&mut self) {
        if let Some((_, point)) = self.open.take() {
            self.points.push(point);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use skillseg_core::GripperState;
    use skillseg_core::nalgebra::{Quaternion, Vector3};

    fn sample(time: f64, force_z: f64) -> Sample {
        Sample {
            time,
            position: Vector3::new(0.0, 0.0, time),
            orientation: Quaternion::new(1.0, 0.0, 0.0, 0.0),
            force: Vector3::new(0.0, 0.0, force_z),
            torque: Vector3::zeros(),
            gripper_width: 0.085,
            gripper_state: GripperState::NoObject,
        }
    }

    #[test]
    fn one_kilohertz_becomes_fifty_points_a_second_and_keeps_peaks() {
        let mut decimator = Decimator::default();
        for i in 0..1000 {
            let force = if i == 503 { -30.0 } else { -1.0 };
            decimator.push(&sample(i as f64 * 0.001, force));
        }
        decimator.finish();
        let points: Vec<_> = decimator.points().collect();
        assert!((49..=51).contains(&points.len()), "{} points", points.len());
        assert!(points.iter().any(|p| p.2 == -30.0 && p.3 == 30.0));
        assert!(points.windows(2).all(|w| w[0].0 < w[1].0));
    }
}
