//! Free-motion trajectories as in the paper's reference [49]: a GMM over (time, pose) of the
//! demonstrated motion, regressed on time (GMR). Poses are the sensor position and the
//! rotation vector of the orientation relative to the motion's first orientation, so the
//! regression never meets the quaternion sign flip.

use skillseg_core::Sample;
use skillseg_core::nalgebra::{UnitQuaternion, Vector3};
use skillseg_gmm::{Gmm, GmmError, GmmParams};

/// Seconds of motion per mixture component. Short: where a rest turns into a lift-off, GMR
/// blends the rest's component with the lift's line extended back in time, and with 0.35 s
/// components that dipped 3 mm below the rest, pushing a just-grasped part into the table (a
/// contact the demonstration never had, re-recognised as a press).
const SECONDS_PER_COMPONENT: f64 = 0.12;
/// Most components of one motion (a 6 s move still gets one per 0.125 s).
const MAX_COMPONENTS: usize = 48;
/// Fewest samples per component, so every covariance is estimated from enough data.
const SAMPLES_PER_COMPONENT: usize = 8;

/// A free motion to execute: GMR over a GMM of its demonstrations.
#[derive(Clone, Debug)]
pub struct MotionModel {
    gmm: Option<Gmm>,
    duration: f64,
    reference: UnitQuaternion<f64>,
    /// A motion too short for a mixture is a straight line between these.
    ends: [(Vector3<f64>, UnitQuaternion<f64>); 2],
}

impl MotionModel {
    /// Fits the motion demonstrated by `demonstrations` (the samples of the same move in each
    /// demonstration; their times are scaled to the first one's duration). `seed` fixes the
    /// k-means++ draws.
    pub fn fit(demonstrations: &[&[Sample]], seed: u64) -> Result<Self, GmmError> {
        let first =
            demonstrations
                .first()
                .filter(|d| !d.is_empty())
                .ok_or(GmmError::TooFewSamples {
                    samples: 0,
                    components: 1,
                })?;
        let duration = span(first);
        let reference = first[0].rotation();
        let last = first[first.len() - 1];
        let ends = [
            (first[0].position, reference),
            (last.position, last.rotation()),
        ];
        let mut rows = Vec::new();
        for demo in demonstrations.iter().filter(|d| !d.is_empty()) {
            let scale = if span(demo) > 0.0 {
                duration / span(demo)
            } else {
                0.0
            };
            rows.extend(demo.iter().map(|s| {
                let r = (reference.inverse() * s.rotation()).scaled_axis();
                vec![
                    (s.time - demo[0].time) * scale,
                    s.position.x,
                    s.position.y,
                    s.position.z,
                    r.x,
                    r.y,
                    r.z,
                ]
            }));
        }
        let components = ((duration / SECONDS_PER_COMPONENT).ceil() as usize)
            .clamp(1, MAX_COMPONENTS)
            .min(rows.len() / SAMPLES_PER_COMPONENT);
        let gmm = if components >= 1 {
            Some(
                GmmParams {
                    seed,
                    // Positions vary by millimetres: the default 1e-6 would swamp them.
                    reg_covar: 1e-9,
                    ..GmmParams::new(components)
                }
                .fit(&rows)?,
            )
        } else {
            None
        };
        Ok(MotionModel {
            gmm,
            duration,
            reference,
            ends,
        })
    }

    /// Length of the motion, s.
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// The sensor pose at `t` seconds into the motion.
    pub fn at(&self, t: f64) -> (Vector3<f64>, UnitQuaternion<f64>) {
        let t = t.clamp(0.0, self.duration);
        if let Some(y) = self.gmm.as_ref().and_then(|g| g.regress(&[t]).ok()) {
            let rotation =
                self.reference * UnitQuaternion::from_scaled_axis(Vector3::new(y[3], y[4], y[5]));
            return (Vector3::new(y[0], y[1], y[2]), rotation);
        }
        let s = if self.duration > 0.0 {
            t / self.duration
        } else {
            1.0
        };
        let [(p0, q0), (p1, q1)] = self.ends;
        (p0 + (p1 - p0) * s, q0.slerp(&q1, s))
    }
}

fn span(samples: &[Sample]) -> f64 {
    samples.last().map_or(0.0, |l| l.time) - samples.first().map_or(0.0, |f| f.time)
}

#[cfg(test)]
mod tests {
    use super::*;
    use skillseg_core::GripperState;
    use skillseg_core::nalgebra::Quaternion;

    /// A move after a grasp at 50 Hz: the tool rests 0.4 s with the part on the table, then
    /// lifts 10 cm (minimum jerk over 1.5 s) and carries it 30 cm sideways.
    fn rest_then_lift() -> Vec<Sample> {
        (0..150)
            .map(|k| {
                let t = k as f64 / 50.0;
                let s = ((t - 0.4) / 1.5).clamp(0.0, 1.0);
                let s = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
                Sample {
                    time: t,
                    position: Vector3::new(0.3 + 0.3 * s, 0.1, 0.2 + 0.1 * s),
                    orientation: Quaternion::identity(),
                    force: Vector3::zeros(),
                    torque: Vector3::zeros(),
                    gripper_width: 0.02,
                    gripper_state: GripperState::Holding,
                }
            })
            .collect()
    }

    #[test]
    fn a_lift_off_after_a_rest_is_not_regressed_into_the_table() {
        let motion = rest_then_lift();
        let model = MotionModel::fit(&[&motion], 0).unwrap();
        // Anything below the rest height pushes the held part into the table: a contact the
        // demonstration never had.
        let lowest = (0..=150)
            .map(|k| model.at(k as f64 / 50.0).0.z)
            .fold(f64::INFINITY, f64::min);
        assert!(lowest > 0.2 - 0.0005, "GMR dips to {lowest}");
        let worst = motion
            .iter()
            .map(|s| (model.at(s.time).0 - s.position).norm())
            .fold(0.0, f64::max);
        assert!(worst < 0.002, "largest GMR error {worst} m");
    }
}
