//! The simulated robot under program control: the engine of the demonstrations with the
//! person's hand replaced by a Cartesian impedance controller (a stiff, critically damped
//! spring towards the commanded pose, no tremor, no hesitation), in the scene a recording was
//! made in. The executor (`skillseg-exec`) drives it step by step and reads the wrist sensor
//! as a controller would.

use crate::family::{Setup, SetupFamily, SetupParams, TeacherStyle};
use crate::scene::Scene;
use crate::sim::{Command, GRIPPER_OPEN, Sim};
use crate::style::UserStyle;
use nalgebra::{UnitQuaternion, Vector3};
use skillseg_core::{GripperState, Sample};

/// Translational stiffness of the impedance controller, N/m.
pub const IMPEDANCE_STIFFNESS: f64 = 2500.0;
/// Damping ratio of the impedance controller.
const IMPEDANCE_DAMPING_RATIO: f64 = 1.0;
/// Closed fingers below this opening at the start, m.
const CLOSED_WIDTH: f64 = 0.01;
/// How far outside an object's side the fingertips may be and still close on it, m.
const GRASP_MARGIN: f64 = 0.012;

/// The simulated robot in a recording's scene.
pub struct Robot {
    sim: Sim,
    /// The commanded sensor pose (what `step` was last asked for).
    target: (Vector3<f64>, UnitQuaternion<f64>),
}

/// The controller's "style": what the hand model needs, with a robot's values.
fn controller_style() -> UserStyle {
    UserStyle {
        speed: 0.2,
        force: 1.0,
        smoothness: 1.0,
        pause: 0.2,
        tremor_amplitude: 0.0,
        tremor_frequency: 10.0,
        hand_stiffness: IMPEDANCE_STIFFNESS,
        hand_damping_ratio: IMPEDANCE_DAMPING_RATIO,
        care: 1.0,
        wrist_turn: 0.0,
    }
}

impl Robot {
    /// The robot at the start pose of `scene`, with the sensor and physics of `setup` (a
    /// manifest entry's `setup`), its noise drawn from `seed`.
    pub fn new(scene: &Scene, setup: &SetupParams, seed: u64) -> Self {
        let style = controller_style();
        let mut sim = Sim::new(
            seed,
            style.clone(),
            setup.rate_hz,
            scene.start_position,
            scene.start_rotation,
        );
        sim.configure(&Setup {
            family: scene.family,
            teacher: TeacherStyle::Usual,
            style,
            randomised: (scene.family != SetupFamily::Bench).then(|| setup.clone()),
            rate_hz: setup.rate_hz,
        });
        sim.tcp = scene.tcp_offset;
        sim.fixed = scene.fixed.clone();
        sim.objects = scene.objects.clone();
        sim.latch = scene.latch.clone();
        if let Some((object, grasp_height)) = scene.held {
            sim.start_holding(object, grasp_height);
        } else if scene.gripper_width < CLOSED_WIDTH {
            sim.start_closed();
        }
        let rotation = scene.start_rotation;
        let position = scene.start_position - rotation * Vector3::new(0.0, 0.0, scene.tcp_offset);
        Robot {
            sim,
            target: (position, rotation),
        }
    }

    /// Length of one control step, s.
    pub fn dt(&self) -> f64 {
        self.sim.step_length()
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.sim.time()
    }

    /// One control step towards the sensor pose (`position` of the sensor origin, base
    /// frame; `rotation` of the sensor frame), as the impedance controller's set point.
    pub fn step(&mut self, position: Vector3<f64>, rotation: UnitQuaternion<f64>) {
        self.target = (position, rotation);
        let tcp = position + rotation * Vector3::new(0.0, 0.0, self.sim.tcp);
        let command = Command::at(tcp, rotation);
        self.sim
            .run_until(self.sim.step_length(), |_, _| command, |_| false);
    }

    /// The commanded sensor pose.
    pub fn target(&self) -> (Vector3<f64>, UnitQuaternion<f64>) {
        self.target
    }

    /// The samples the wrist sensor and gripper recorded so far (CSV v1 content).
    pub fn samples(&self) -> &[Sample] {
        self.sim.samples()
    }

    /// Number of samples recorded so far.
    pub fn recorded(&self) -> usize {
        self.sim.recorded()
    }

    /// The gripper's reported state.
    pub fn gripper_state(&self) -> GripperState {
        self.sim.gripper_state()
    }

    /// Whether an object is in the fingers.
    pub fn holding(&self) -> bool {
        self.sim.held_object().is_some()
    }

    /// Closes the fingers, on the object between them if there is one; returns whether there
    /// was one.
    pub fn close_gripper(&mut self) -> bool {
        let object = self.object_between_fingers();
        self.sim.close_gripper(object);
        object.is_some()
    }

    /// Opens the fingers to `width` (clamped to the stroke), releasing a held object.
    pub fn open_gripper(&mut self, width: f64) {
        self.sim.open_gripper(width.min(GRIPPER_OPEN));
    }

    /// The movable object whose side the open fingertips reach around, if any.
    fn object_between_fingers(&self) -> Option<usize> {
        let tcp = self.sim.tcp_position();
        let half = self.sim.gripper_width() / 2.0;
        self.sim.objects.iter().position(|o| {
            let radius = o.grip_width() / 2.0;
            let horizontal = Vector3::new(tcp.x - o.center.x, tcp.y - o.center.y, 0.0).norm();
            let vertical = (tcp.z - o.center.z).abs();
            horizontal < radius.max(o.size.x / 2.0)
                && vertical < o.size.z / 2.0 + 0.002
                && half + GRASP_MARGIN > radius
        })
    }
}
