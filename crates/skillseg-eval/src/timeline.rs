//! The time-line task representation of \[51\] (paper §4.4), the baseline the skill-based
//! representation is compared with: unlabelled notable points of the trajectory, found by
//! Douglas-Peucker line simplification, together with the gripper events.
//!
//! Its segmentation lines are scored with the same [`crate::match_lines`] as every recogniser,
//! which tells how much of the segmentation quality is owed to skill knowledge.

use skillseg_core::Sample;

/// Distance from `point` to the segment `a`-`b` (to `a` if the segment is a point).
fn distance_to_segment(point: &[f64; 3], a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let ab: [f64; 3] = std::array::from_fn(|k| b[k] - a[k]);
    let ap: [f64; 3] = std::array::from_fn(|k| point[k] - a[k]);
    let length_squared: f64 = ab.iter().map(|v| v * v).sum();
    let along = if length_squared > 0.0 {
        (ab.iter().zip(&ap).map(|(u, v)| u * v).sum::<f64>() / length_squared).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ap.iter()
        .zip(&ab)
        .map(|(p, d)| (p - along * d).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// Douglas-Peucker simplification of a polyline: the indices of the points kept, in order,
/// always including the first and the last. A point is kept when it lies more than `epsilon`
/// from the chord of the part it splits. Iterative, so long recordings cannot overflow the stack.
pub fn douglas_peucker(points: &[[f64; 3]], epsilon: f64) -> Vec<usize> {
    match points.len() {
        0 => return Vec::new(),
        1 => return vec![0],
        _ => {}
    }
    let mut keep = vec![false; points.len()];
    keep[0] = true;
    keep[points.len() - 1] = true;
    let mut pending = vec![(0, points.len() - 1)];
    while let Some((first, last)) = pending.pop() {
        let farthest = (first + 1..last)
            .map(|i| {
                (
                    i,
                    distance_to_segment(&points[i], &points[first], &points[last]),
                )
            })
            .max_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((index, distance)) = farthest
            && distance > epsilon
        {
            keep[index] = true;
            pending.push((first, index));
            pending.push((index, last));
        }
    }
    (0..points.len()).filter(|&i| keep[i]).collect()
}

/// The time-line representation of one demonstration.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Timeline {
    /// Times of the notable trajectory points (Douglas-Peucker, without the two end points).
    pub notable_points: Vec<f64>,
    /// Times at which the gripper state changes (a grasp or release starts or ends).
    pub gripper_events: Vec<f64>,
}

impl Timeline {
    /// Builds the time-line of `samples` from the sensor-frame positions, simplified with a
    /// tolerance of `epsilon` metres.
    pub fn of(samples: &[Sample], epsilon: f64) -> Timeline {
        let points: Vec<[f64; 3]> = samples
            .iter()
            .map(|s| [s.position.x, s.position.y, s.position.z])
            .collect();
        let kept = douglas_peucker(&points, epsilon);
        let interior = kept.len().saturating_sub(1);
        let notable_points = kept
            .iter()
            .take(interior)
            .skip(1)
            .map(|&i| samples[i].time)
            .collect();
        let gripper_events = samples
            .windows(2)
            .filter(|w| w[0].gripper_state != w[1].gripper_state)
            .map(|w| w[1].time)
            .collect();
        Timeline {
            notable_points,
            gripper_events,
        }
    }

    /// All segmentation lines of the time-line, sorted: notable points and gripper events.
    pub fn lines(&self) -> Vec<f64> {
        let mut lines: Vec<f64> = self
            .notable_points
            .iter()
            .chain(&self.gripper_events)
            .copied()
            .collect();
        lines.sort_by(f64::total_cmp);
        lines
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use skillseg_core::GripperState;

    #[test]
    fn a_straight_line_keeps_only_its_ends() {
        let points: Vec<[f64; 3]> = (0..10).map(|i| [i as f64, 2.0 * i as f64, 0.0]).collect();
        assert_eq!(douglas_peucker(&points, 0.01), vec![0, 9]);
    }

    #[test]
    fn a_corner_is_kept_and_noise_below_epsilon_is_not() {
        // Down 0.1 m and back up, with 1 mm wiggles on the way.
        let mut points = Vec::new();
        for i in 0..=10 {
            let wiggle = if i % 2 == 0 { 0.001 } else { -0.001 };
            points.push([i as f64 * 0.01, wiggle, -0.01 * i as f64]);
        }
        for i in 1..=10 {
            points.push([0.1 + i as f64 * 0.01, 0.0, -0.1 + 0.01 * i as f64]);
        }
        assert_eq!(douglas_peucker(&points, 0.005), vec![0, 10, 20]);
        // With a tolerance below the wiggle every wiggle becomes notable.
        assert!(douglas_peucker(&points, 0.0005).len() > 3);
    }

    #[test]
    fn the_farthest_point_splits_first() {
        // A step: two corners, each more than epsilon off every chord.
        let points = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [2.0, 1.0, 0.0],
        ];
        assert_eq!(douglas_peucker(&points, 0.1), vec![0, 1, 2, 3]);
        assert_eq!(douglas_peucker(&points, 1.0), vec![0, 3]);
    }

    #[test]
    fn degenerate_inputs() {
        assert_eq!(douglas_peucker(&[], 0.1), Vec::<usize>::new());
        assert_eq!(douglas_peucker(&[[1.0, 1.0, 1.0]], 0.1), vec![0]);
        // Repeated points: the chord has zero length, distances are to the point itself.
        let same = [[0.0; 3], [0.0, 0.0, 0.5], [0.0; 3]];
        assert_eq!(douglas_peucker(&same, 0.1), vec![0, 1, 2]);
    }

    #[test]
    fn the_timeline_has_the_corner_and_the_gripper_events() {
        let mut samples = Vec::new();
        for i in 0..40 {
            let t = i as f64 * 0.1;
            // Down until 2 s, then up; the gripper closes between 3.0 s and 3.5 s.
            let z = if t < 2.0 {
                0.5 - 0.1 * t
            } else {
                0.1 * t + 0.1
            };
            let gripper_state = match t {
                t if t < 2.95 => GripperState::NoObject,
                t if t < 3.45 => GripperState::Moving,
                _ => GripperState::Holding,
            };
            samples.push(Sample {
                time: t,
                position: [0.3, 0.0, z].into(),
                orientation: skillseg_core::nalgebra::Quaternion::identity(),
                force: skillseg_core::nalgebra::Vector3::zeros(),
                torque: skillseg_core::nalgebra::Vector3::zeros(),
                gripper_width: 0.05,
                gripper_state,
            });
        }
        let timeline = Timeline::of(&samples, 0.01);
        assert_eq!(timeline.notable_points.len(), 1);
        assert!((timeline.notable_points[0] - 2.0).abs() < 1e-9);
        assert_eq!(timeline.gripper_events.len(), 2);
        assert!((timeline.gripper_events[0] - 3.0).abs() < 1e-9);
        assert!((timeline.gripper_events[1] - 3.5).abs() < 1e-9);
        let lines = timeline.lines();
        assert_eq!(lines.len(), 3);
        assert!(lines.windows(2).all(|w| w[0] <= w[1]));
    }
}
