//! The scene of a recording (fixed solids, movable objects, snap fit, tool) as it stood when
//! its script started, written to the manifest so that the same world can be set up again:
//! the executor runs a program in the scene its demonstration was recorded in.

use crate::family::SetupFamily;
use crate::geometry::Shape;
use crate::sim::{Latch, Object, Sim};
use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// The world of one recording before the teacher moved: opaque, serialisable, and set up
/// again by [`crate::Robot::new`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    /// The setup family (its contact rules, e.g. soft surfaces).
    pub(crate) family: SetupFamily,
    /// Sensor origin to fingertip centre along the sensor z axis, m.
    pub(crate) tcp_offset: f64,
    /// Tool centre point at the start, base frame, m.
    pub(crate) start_position: Vector3<f64>,
    /// Tool orientation at the start.
    pub(crate) start_rotation: UnitQuaternion<f64>,
    /// Finger opening at the start, m.
    pub(crate) gripper_width: f64,
    /// The object in the fingers at the start and the grasp height above its bottom, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) held: Option<(usize, f64)>,
    /// Fixed solids (table, blocks, holes) with their materials.
    pub(crate) fixed: Vec<Shape>,
    /// Movable objects where they lie.
    pub(crate) objects: Vec<Object>,
    /// The snap fit of the scene's hole, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) latch: Option<Latch>,
}

impl Scene {
    /// The scene of `sim` now.
    pub(crate) fn capture(sim: &Sim) -> Self {
        let held = sim.held_object().map(|i| {
            let o = &sim.objects[i];
            (i, o.size.z / 2.0 - (o.center.z - sim.tcp_position().z))
        });
        Scene {
            family: sim.family,
            tcp_offset: sim.tcp,
            start_position: sim.tcp_position(),
            start_rotation: sim.reference().rotation,
            gripper_width: sim.gripper_width(),
            held,
            fixed: sim.fixed.clone(),
            objects: sim.objects.clone(),
            latch: sim.latch.clone(),
        }
    }

    /// The setup family the scene belongs to.
    pub fn family(&self) -> SetupFamily {
        self.family
    }

    /// Number of movable objects.
    pub fn object_count(&self) -> usize {
        self.objects.len()
    }
}
