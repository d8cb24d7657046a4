//! Minimum-jerk trajectories: quintic segments through via points (Flash & Hogan), the shape of
//! human point-to-point reaching.

use nalgebra::{UnitQuaternion, Vector3};

/// The minimum-jerk time scaling `10s³ - 15s⁴ + 6s⁵` of a rest-to-rest motion, `s` in [0, 1].
pub(crate) fn min_jerk(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 + s * (-15.0 + 6.0 * s))
}

/// A quintic polynomial segment with given position, velocity and acceleration at both ends:
/// the minimum-jerk solution for those boundary conditions.
#[derive(Clone, Debug)]
pub(crate) struct Quintic {
    coeffs: [Vector3<f64>; 6],
    duration: f64,
}

impl Quintic {
    /// A segment of `duration` seconds from `(p0, v0)` to `(p1, v1)`, zero acceleration at the
    /// ends so that chained segments are continuous in acceleration.
    pub(crate) fn new(
        p0: Vector3<f64>,
        v0: Vector3<f64>,
        p1: Vector3<f64>,
        v1: Vector3<f64>,
        duration: f64,
    ) -> Self {
        let t = duration.max(1e-3);
        let d = p1 - p0;
        let coeffs = [
            p0,
            v0 * t,
            Vector3::zeros(),
            d * 10.0 - (v0 * 6.0 + v1 * 4.0) * t,
            d * -15.0 + (v0 * 8.0 + v1 * 7.0) * t,
            d * 6.0 - (v0 + v1) * 3.0 * t,
        ];
        Quintic {
            coeffs,
            duration: t,
        }
    }

    /// Position at time `t` since the segment start (held at the ends outside [0, duration]).
    pub(crate) fn at(&self, t: f64) -> Vector3<f64> {
        let s = (t / self.duration).clamp(0.0, 1.0);
        let c = &self.coeffs;
        c[0] + (c[1] + (c[2] + (c[3] + (c[4] + c[5] * s) * s) * s) * s) * s
    }

    pub(crate) fn duration(&self) -> f64 {
        self.duration
    }
}

/// A free motion through via points with continuous velocity, and a minimum-jerk turn of the
/// orientation over the whole motion.
#[derive(Clone, Debug)]
pub(crate) struct Path {
    segments: Vec<Quintic>,
    start_rotation: UnitQuaternion<f64>,
    end_rotation: UnitQuaternion<f64>,
    duration: f64,
}

impl Path {
    /// Plans a rest-to-rest motion through `points` (the first is the start) with the given peak
    /// speed. Via velocities follow the Catmull-Rom tangent, so the hand sweeps through via
    /// points without stopping.
    pub(crate) fn through(
        points: &[Vector3<f64>],
        peak_speed: f64,
        start_rotation: UnitQuaternion<f64>,
        end_rotation: UnitQuaternion<f64>,
        min_duration: f64,
    ) -> Self {
        let lengths: Vec<f64> = points.windows(2).map(|w| (w[1] - w[0]).norm()).collect();
        let total: f64 = lengths.iter().sum();
        // A single min-jerk segment peaks at 1.875 × mean speed.
        let duration = (1.875 * total / peak_speed.max(1e-3)).max(min_duration);
        let times: Vec<f64> = if total > 1e-9 {
            let mut acc = 0.0;
            std::iter::once(0.0)
                .chain(lengths.iter().map(|l| {
                    acc += l / total * duration;
                    acc
                }))
                .collect()
        } else {
            (0..points.len())
                .map(|i| i as f64 * duration / (points.len().max(2) - 1) as f64)
                .collect()
        };
        let n = points.len();
        let velocity = |i: usize| -> Vector3<f64> {
            if i == 0 || i + 1 >= n {
                Vector3::zeros()
            } else {
                (points[i + 1] - points[i - 1]) / (times[i + 1] - times[i - 1]).max(1e-3) * 0.9
            }
        };
        let segments = (0..n.saturating_sub(1))
            .map(|i| {
                Quintic::new(
                    points[i],
                    velocity(i),
                    points[i + 1],
                    velocity(i + 1),
                    times[i + 1] - times[i],
                )
            })
            .collect();
        Path {
            segments,
            start_rotation,
            end_rotation,
            duration,
        }
    }

    /// Total duration, s.
    pub(crate) fn duration(&self) -> f64 {
        self.duration
    }

    /// Pose at time `t` since the start.
    pub(crate) fn at(&self, t: f64) -> (Vector3<f64>, UnitQuaternion<f64>) {
        let mut rest = t.max(0.0);
        let mut position = self
            .segments
            .last()
            .map(|s| s.at(s.duration()))
            .unwrap_or_else(Vector3::zeros);
        for segment in &self.segments {
            if rest <= segment.duration() {
                position = segment.at(rest);
                break;
            }
            rest -= segment.duration();
        }
        let s = min_jerk(t / self.duration);
        let rotation = self
            .start_rotation
            .try_slerp(&self.end_rotation, s, 1e-9)
            .unwrap_or(self.end_rotation);
        (position, rotation)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn path_peaks_near_the_requested_speed_and_ends_at_rest() {
        let points = [Vector3::zeros(), Vector3::new(0.3, 0.0, 0.0)];
        let r = UnitQuaternion::identity();
        let path = Path::through(&points, 0.2, r, r, 0.1);
        let dt = 1e-3;
        let mut peak: f64 = 0.0;
        let mut t = 0.0;
        while t < path.duration() {
            let v = (path.at(t + dt).0 - path.at(t).0).norm() / dt;
            peak = peak.max(v);
            t += dt;
        }
        assert!((peak - 0.2).abs() < 0.01, "peak {peak}");
        assert!((path.at(path.duration()).0 - points[1]).norm() < 1e-9);
        assert!((path.at(path.duration() + 1.0).0 - points[1]).norm() < 1e-9);
    }

    #[test]
    fn via_points_are_passed_without_stopping() {
        let points = [
            Vector3::zeros(),
            Vector3::new(0.1, 0.1, 0.0),
            Vector3::new(0.2, 0.0, 0.0),
        ];
        let r = UnitQuaternion::identity();
        let path = Path::through(&points, 0.2, r, r, 0.1);
        let mid = path.duration() / 2.0;
        let v = (path.at(mid + 1e-3).0 - path.at(mid).0).norm() / 1e-3;
        assert!(v > 0.05, "speed at via point {v}");
    }
}
