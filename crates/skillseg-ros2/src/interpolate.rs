//! Resampling a stamped series at other stamps: linear for vectors, slerp for rotations, hold
//! for discrete values.

use skillseg_core::nalgebra::{UnitQuaternion, Vector3};

/// Where a query stamp falls in a sorted series of stamps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Place {
    /// Before the first stamp: hold the first value.
    Before,
    /// After the last stamp: hold the last value.
    After,
    /// Between `index` and `index + 1`, at `fraction` of the way (0 exactly at `index`).
    Between {
        /// The stamp at or before the query.
        index: usize,
        /// From 0 (at `index`) towards 1 (at `index + 1`).
        fraction: f64,
    },
}

/// Locates `stamp` in `stamps` (sorted, strictly increasing, not empty).
pub fn locate(stamps: &[i64], stamp: i64) -> Place {
    let after = stamps.partition_point(|&s| s <= stamp);
    if after == 0 {
        return Place::Before;
    }
    let index = after - 1;
    if stamps[index] == stamp {
        return Place::Between {
            index,
            fraction: 0.0,
        };
    }
    if after == stamps.len() {
        return Place::After;
    }
    let span = (stamps[after] - stamps[index]) as f64;
    Place::Between {
        index,
        fraction: (stamp - stamps[index]) as f64 / span,
    }
}

/// The value held at `stamp`: the last one at or before it (the first before the series).
pub fn held<T: Copy>(stamps: &[i64], values: &[T], stamp: i64) -> T {
    let after = stamps.partition_point(|&s| s <= stamp);
    values[after.saturating_sub(1)]
}

/// The series blended at `stamp` between the values around it, held outside the series; a
/// stamp of the series gives its value exactly.
fn resample<T: Copy>(
    stamps: &[i64],
    values: &[T],
    stamp: i64,
    blend: impl Fn(&T, &T, f64) -> T,
) -> T {
    match locate(stamps, stamp) {
        Place::Before => values[0],
        Place::After => values[values.len() - 1],
        Place::Between {
            index,
            fraction: 0.0,
        } => values[index],
        Place::Between { index, fraction } => blend(&values[index], &values[index + 1], fraction),
    }
}

/// A vector linearly interpolated at `stamp`, held outside the series.
pub fn linear(stamps: &[i64], values: &[Vector3<f64>], stamp: i64) -> Vector3<f64> {
    resample(stamps, values, stamp, |a, b, fraction| a.lerp(b, fraction))
}

/// A scalar linearly interpolated at `stamp`, held outside the series.
pub fn linear_scalar(stamps: &[i64], values: &[f64], stamp: i64) -> f64 {
    resample(stamps, values, stamp, |a, b, fraction| {
        a + (b - a) * fraction
    })
}

/// A rotation slerped at `stamp` along the shorter arc, held outside the series.
pub fn slerp(stamps: &[i64], values: &[UnitQuaternion<f64>], stamp: i64) -> UnitQuaternion<f64> {
    resample(stamps, values, stamp, slerp_pair)
}

/// Slerp of two rotations; exactly opposite ones (no unique arc) give the nearer end rather
/// than nalgebra's panic.
pub fn slerp_pair(
    from: &UnitQuaternion<f64>,
    to: &UnitQuaternion<f64>,
    fraction: f64,
) -> UnitQuaternion<f64> {
    from.try_slerp(to, fraction, 1e-9)
        .unwrap_or(if fraction < 0.5 { *from } else { *to })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn places_and_values() {
        let stamps = [10, 20, 40];
        assert_eq!(locate(&stamps, 5), Place::Before);
        assert_eq!(locate(&stamps, 50), Place::After);
        assert_eq!(
            locate(&stamps, 40),
            Place::Between {
                index: 2,
                fraction: 0.0
            }
        );
        assert_eq!(
            locate(&stamps, 30),
            Place::Between {
                index: 1,
                fraction: 0.5
            }
        );
        let values = [1.0, 2.0, 4.0];
        assert_eq!(linear_scalar(&stamps, &values, 30), 3.0);
        assert_eq!(held(&stamps, &values, 39), 2.0);
        assert_eq!(held(&stamps, &values, 0), 1.0);
        let half_turn = UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::PI);
        let quarter = slerp(&stamps[..2], &[UnitQuaternion::identity(), half_turn], 15);
        assert!((quarter.angle() - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    }

    #[test]
    fn slerp_takes_the_short_arc_across_the_double_cover() {
        let a = UnitQuaternion::from_euler_angles(0.0, 0.0, 0.1);
        let b = UnitQuaternion::new_unchecked(
            -UnitQuaternion::from_euler_angles(0.0, 0.0, 0.3).into_inner(),
        );
        let mid = slerp_pair(&a, &b, 0.5);
        assert!((mid.angle() - 0.2).abs() < 1e-9, "{}", mid.angle());
    }
}
