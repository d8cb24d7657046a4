use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use std::fmt;

/// The gripper status `h` of the paper: whether the fingers hold an object or are moving.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GripperState {
    /// `h = -1`: the fingers are at rest and hold nothing.
    NoObject,
    /// `h = 0`: the fingers are opening or closing.
    Moving,
    /// `h = 1`: the fingers are at rest on an object.
    Holding,
}

impl GripperState {
    /// The paper's numeric code: -1, 0 or 1.
    pub fn code(self) -> i8 {
        match self {
            GripperState::NoObject => -1,
            GripperState::Moving => 0,
            GripperState::Holding => 1,
        }
    }

    /// Parses the paper's numeric code.
    pub fn from_code(code: i64) -> Result<Self, InvalidGripperState> {
        match code {
            -1 => Ok(GripperState::NoObject),
            0 => Ok(GripperState::Moving),
            1 => Ok(GripperState::Holding),
            other => Err(InvalidGripperState(other)),
        }
    }
}

/// A gripper state code outside {-1, 0, 1}.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct InvalidGripperState(pub i64);

impl fmt::Display for InvalidGripperState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "gripper_state {} is not one of -1, 0, 1", self.0)
    }
}

impl std::error::Error for InvalidGripperState {}

/// One measurement `m = [p, o, f, q, g, h]` of the paper, with its timestamp.
///
/// Position and orientation are those of the force-torque sensor frame in the robot base frame;
/// force and torque are expressed **in the sensor frame**, as a wrist sensor reports them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Time in seconds since an arbitrary origin.
    pub time: f64,
    /// Sensor frame origin in the base frame, metres.
    pub position: Vector3<f64>,
    /// Orientation of the sensor frame in the base frame, as recorded. Kept raw (not normalised)
    /// so that a file round-trips exactly; use [`Sample::rotation`] for the rotation it denotes.
    /// `q` and `-q` denote the same rotation.
    pub orientation: Quaternion<f64>,
    /// Force in the sensor frame, newtons.
    pub force: Vector3<f64>,
    /// Torque in the sensor frame, newton-metres.
    pub torque: Vector3<f64>,
    /// Opening width between the fingers, metres.
    pub gripper_width: f64,
    /// The gripper status `h`.
    pub gripper_state: GripperState,
}

impl Sample {
    /// The rotation denoted by [`Sample::orientation`], normalised to unit length.
    pub fn rotation(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_quaternion(self.orientation)
    }

    /// The force expressed in the robot base frame.
    pub fn force_in_base(&self) -> Vector3<f64> {
        self.rotation() * self.force
    }

    /// `|f|`, the magnitude of the force, newtons.
    pub fn force_norm(&self) -> f64 {
        self.force.norm()
    }

    /// `|τ|`, the magnitude of the torque, newton-metres.
    pub fn torque_norm(&self) -> f64 {
        self.torque.norm()
    }
}
