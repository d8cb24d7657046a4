//! The column layout of demonstration CSV v1 and its number formatting.

use std::fmt;

/// The sixteen data columns of v1, in file order. An optional [`LABEL_COLUMN`] may follow.
pub const COLUMNS: [&str; 16] = [
    "time",
    "pos_x",
    "pos_y",
    "pos_z",
    "quat_w",
    "quat_x",
    "quat_y",
    "quat_z",
    "force_x",
    "force_y",
    "force_z",
    "torque_x",
    "torque_y",
    "torque_z",
    "gripper_width",
    "gripper_state",
];

/// The optional last column: the ground-truth skill of each sample.
pub const LABEL_COLUMN: &str = "label";

/// The header line of an unlabelled v1 file (a labelled one appends `,label`).
pub const HEADER: &str = "time,pos_x,pos_y,pos_z,quat_w,quat_x,quat_y,quat_z,force_x,force_y,\
                          force_z,torque_x,torque_y,torque_z,gripper_width,gripper_state";

/// How errors name the four quaternion columns, which are checked together.
pub const QUATERNION_COLUMNS: &str = "quat_w..quat_z";

/// The largest accepted `| |q| - 1 |`: covers values rounded to a few digits, catches a
/// quaternion in the wrong columns or a non-quaternion orientation.
pub const QUATERNION_TOLERANCE: f64 = 0.01;

/// Formats a float as the shortest text that parses back to the same bits.
///
/// Plain decimal notation in the usual range (`0.005`, `-12.5`, `3`), scientific notation for
/// very small or large magnitudes (`1.5e-7`) where decimals would be long runs of zeros.
pub struct Shortest(pub f64);

impl fmt::Display for Shortest {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let magnitude = self.0.abs();
        // Rust's float formatting without a precision is shortest round-trip in both styles.
        if magnitude == 0.0 || (1e-5..1e16).contains(&magnitude) {
            write!(f, "{}", self.0)
        } else {
            write!(f, "{:e}", self.0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_constant_matches_columns() {
        assert_eq!(HEADER, COLUMNS.join(","));
    }

    #[test]
    fn shortest_round_trips_and_stays_short() {
        for value in [
            0.0,
            -0.0,
            0.005,
            1.0,
            -12.5,
            0.1 + 0.2,
            1e-7,
            -2.5e-300,
            f64::MIN_POSITIVE,
            5e-324,
            1e16,
            f64::MAX,
            123456.789,
        ] {
            let text = Shortest(value).to_string();
            let back: f64 = text.parse().unwrap();
            assert_eq!(back.to_bits(), value.to_bits(), "{value} -> {text}");
            assert!(text.len() <= 24, "{text}");
        }
        assert_eq!(Shortest(0.005).to_string(), "0.005");
        assert_eq!(Shortest(1.0).to_string(), "1");
        assert_eq!(Shortest(1.5e-7).to_string(), "1.5e-7");
        assert_eq!(Shortest(-0.0).to_string(), "-0");
    }
}
