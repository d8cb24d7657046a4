//! The physics engine: a gravity-compensated robot arm guided by a compliant human hand, a tool
//! with contact probes against signed-distance solids, a two-finger gripper, and the wrist
//! force-torque sensor between robot and gripper.
//!
//! Sign convention: the recorded wrench is the one the sensor flange exerts on everything below
//! it (gripper, fingers, held object). Pressing the tool into a surface therefore reads as force
//! along the tool's +z axis, and a held object's weight as `+m·g` upwards in the base frame.

use crate::family::{Setup, SetupFamily, SetupParams, Tuning};
use crate::geometry::{Material, Shape, Solid};
use crate::motion::Path;
use crate::style::UserStyle;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};
use skillseg_core::{GripperState, Sample, Skill};

/// Gravity in the base frame, m/s².
pub(crate) const GRAVITY: Vector3<f64> = Vector3::new(0.0, 0.0, -9.81);
/// Robotiq 2F-85 stroke, m.
pub(crate) const GRIPPER_OPEN: f64 = 0.085;
/// Gripper mass below the sensor (Robotiq 2F-85 with coupling), kg.
const GRIPPER_MASS: f64 = 0.925;
/// Centre of mass of the gripper along the sensor z axis, m.
const GRIPPER_COM_Z: f64 = 0.065;
/// Half thickness of a finger pad: the fingertip probes sit this far outside the opening.
const FINGER_PAD: f64 = 0.004;
/// Radius of the rounded fingertip, m.
const FINGERTIP_RADIUS: f64 = 0.005;
/// How far the fingertip surface reaches beyond the fingertip centre (the TCP), m.
pub(crate) const FINGERTIP_REACH: f64 = FINGERTIP_RADIUS;
/// Hunt-Crossley stiffness of a silicone finger pad with the finger's own compliance.
const FINGERTIP_STIFFNESS: f64 = 1.5e6;

/// What the hand commands at one instant.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Command {
    /// Where the hand wants the tool centre point, base frame.
    pub position: Vector3<f64>,
    /// How the hand holds the tool.
    pub rotation: UnitQuaternion<f64>,
    /// A force the person applies to the gripper body: (point in the sensor frame, force in
    /// the base frame). Only in the `user` skill.
    pub user_force: Option<(Vector3<f64>, Vector3<f64>)>,
}

impl Command {
    pub(crate) fn at(position: Vector3<f64>, rotation: UnitQuaternion<f64>) -> Self {
        Command {
            position,
            rotation,
            user_force: None,
        }
    }
}

/// How a movable object touches things while held.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub(crate) enum ObjectShape {
    /// A box of the object's size; contacts at its bottom corners and centre.
    Block,
    /// A vertical cylinder (stamp, glue stick); contacts around its bottom rim and centre.
    Disk,
    /// A cylindrical peg for a hole; contacts densely around its bottom rim and along its side.
    Peg,
}

/// A movable object of the scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Object {
    pub mass: f64,
    /// Full size; for disks and pegs `x` is the diameter.
    pub size: Vector3<f64>,
    pub shape: ObjectShape,
    pub material: Material,
    /// Centre of the object, base frame (updated when it is put down).
    pub center: Vector3<f64>,
    pub rotation: UnitQuaternion<f64>,
    /// Fingertips ignore it while it sits between the open fingers (grasp and release).
    pub between_fingers: bool,
}

impl Object {
    /// The width the closing fingers stop at.
    pub(crate) fn grip_width(&self) -> f64 {
        match self.shape {
            ObjectShape::Block => self.size.y,
            ObjectShape::Disk | ObjectShape::Peg => self.size.x,
        }
    }

    fn solid(&self) -> Solid {
        match self.shape {
            ObjectShape::Block => Solid::cuboid(self.center, self.rotation, self.size),
            ObjectShape::Disk | ObjectShape::Peg => Solid::cylinder(
                self.center - Vector3::z() * self.size.z / 2.0,
                self.size.x / 2.0,
                self.size.z,
            ),
        }
    }

    /// Contact points on the object's underside, object frame relative to its centre.
    fn probe_points(&self) -> Vec<Vector3<f64>> {
        let bottom = -self.size.z / 2.0;
        match self.shape {
            ObjectShape::Block => {
                let (hx, hy) = (self.size.x / 2.0 - 0.002, self.size.y / 2.0 - 0.002);
                vec![
                    Vector3::new(hx, hy, bottom),
                    Vector3::new(-hx, hy, bottom),
                    Vector3::new(hx, -hy, bottom),
                    Vector3::new(-hx, -hy, bottom),
                    Vector3::new(0.0, 0.0, bottom),
                ]
            }
            ObjectShape::Disk | ObjectShape::Peg => {
                let n = if self.shape == ObjectShape::Peg {
                    24
                } else {
                    6
                };
                let r = self.size.x / 2.0;
                let mut points: Vec<Vector3<f64>> = (0..n)
                    .map(|i| {
                        let a = i as f64 / n as f64 * std::f64::consts::TAU;
                        Vector3::new(r * a.cos(), r * a.sin(), bottom)
                    })
                    .collect();
                points.push(Vector3::new(0.0, 0.0, bottom));
                points
            }
        }
    }
}

/// Friction memory of one contact point: where it stuck, and whether it is sliding.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Slot {
    anchor: Option<Vector3<f64>>,
    sliding: bool,
}

/// The object in the fingers, fixed in the sensor frame.
#[derive(Clone, Debug)]
struct Held {
    object: usize,
    /// Object centre in the sensor frame.
    center: Vector3<f64>,
    /// Object orientation relative to the sensor frame.
    rotation: UnitQuaternion<f64>,
    probes: Vec<Vector3<f64>>,
    slots: Vec<Slot>,
    /// Slot for the peg's side against a hole rim.
    side_slot: Slot,
    /// Share of the object's load carried by the fingers: 1 when gripped, falling to 0 while
    /// the fingers open.
    grip: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Actuation {
    Idle,
    Closing,
    Opening,
}

/// A Robotiq 2F-85: position-controlled fingers with a detection latency.
#[derive(Clone, Debug)]
struct Gripper {
    width: f64,
    state: GripperState,
    actuation: Actuation,
    /// Time for a full stroke, s.
    stroke_time: f64,
    from: f64,
    to: f64,
    elapsed: f64,
    /// Delay between the button and the fingers moving, s.
    delay: f64,
    /// Width at which closing fingers meet an object, if one is between them.
    blocked_at: Option<f64>,
    /// Time left before the controller reports the new state after the fingers stop.
    report_in: Option<f64>,
    /// The skill this actuation performs (for ground truth).
    skill: Skill,
}

impl Gripper {
    fn step(&mut self, dt: f64) {
        if let Some(left) = self.report_in.as_mut() {
            *left -= dt;
            if *left <= 0.0 {
                self.report_in = None;
                self.state = match self.actuation {
                    Actuation::Closing if self.blocked_at.is_some() => GripperState::Holding,
                    _ => GripperState::NoObject,
                };
                self.actuation = Actuation::Idle;
            }
            return;
        }
        if self.actuation == Actuation::Idle {
            return;
        }
        self.elapsed += dt;
        if self.elapsed < self.delay {
            return;
        }
        self.state = GripperState::Moving;
        // Short strokes still take a good part of the full-stroke time (acceleration, force
        // build-up), so every actuation lasts about 0.4-1.5 s.
        let share = (self.to - self.from).abs() / GRIPPER_OPEN;
        let duration = self.stroke_time * (0.5 + 0.5 * share);
        let s = crate::motion::min_jerk((self.elapsed - self.delay) / duration);
        let mut width = self.from + (self.to - self.from) * s;
        let mut done = s >= 1.0;
        if let Some(stop) = self.blocked_at
            && self.actuation == Actuation::Closing
            && width <= stop
        {
            // Fingers meet the object and squeeze its surface by a fraction of a millimetre.
            width = width.max(stop - 0.0008);
            done = width <= stop - 0.0008 + 1e-9 || s >= 1.0;
        }
        self.width = width;
        if done {
            self.report_in = Some(0.04);
        }
    }
}

/// Narrow-band physiological tremor: a sinusoid whose amplitude and frequency wander.
#[derive(Clone, Debug)]
struct Tremor {
    phase: Vector3<f64>,
    frequency: f64,
    amplitude: f64,
    modulation: Vector3<f64>,
}

/// The wrist force-torque sensor's imperfections.
#[derive(Clone, Debug)]
struct Sensor {
    force_noise: f64,
    torque_noise: f64,
    force_bias: Vector3<f64>,
    torque_bias: Vector3<f64>,
    /// Stationary standard deviation of the bias drift, N.
    drift: f64,
    /// Spikes per second.
    spike_rate: f64,
    /// Gripper mass error of the gravity compensation, kg.
    mass_error: f64,
    /// Centre-of-mass error of the gravity compensation, sensor frame, m.
    com_error: Vector3<f64>,
}

/// A snap fit inside a hole: a latch the held peg's bottom rests on until the push along the
/// hole's axis exceeds its yield force, then the peg snaps past it (and the latch re-arms once
/// the peg has left the hole).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Latch {
    /// Centre of the hole's mouth; the hole's axis is vertical.
    pub top: Vector3<f64>,
    /// Hole radius, m.
    pub radius: f64,
    /// Depth of the latch below the mouth, m.
    pub depth: f64,
    /// Contact stiffness of the latch's catch.
    pub material: Material,
    /// Axial force at which the catch gives way, N.
    pub yield_force: f64,
    /// Whether the peg is past the catch.
    pub passed: bool,
    #[serde(skip)]
    slot: Slot,
}

impl Latch {
    pub(crate) fn new(
        top: Vector3<f64>,
        radius: f64,
        depth: f64,
        material: Material,
        yield_force: f64,
    ) -> Self {
        Latch {
            top,
            radius,
            depth,
            material,
            yield_force,
            passed: false,
            slot: Slot::default(),
        }
    }
}

/// How the sensor is mounted and filtered, beyond its noise: only outside the bench family.
#[derive(Clone, Debug)]
struct Mounting {
    /// Rotation from the tool frame to the sensor frame.
    to_sensor: UnitQuaternion<f64>,
    /// Smoothing factor of the first-order low-pass at the recording rate, if filtered.
    lowpass_alpha: Option<f64>,
    /// The filter's state: (force, torque) in the sensor frame.
    filtered: Option<(Vector3<f64>, Vector3<f64>)>,
}

/// Per-sample bookkeeping from which labels and physical truth are derived.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SampleInfo {
    pub interaction: Option<u32>,
    pub contact: bool,
    pub gripper_skill: Option<Skill>,
    pub normal_force: f32,
    pub tangential_force: f32,
    pub held_mass: f32,
}

/// One scripted interaction: its skill and physical parameters.
#[derive(Clone, Debug)]
pub(crate) struct InteractionRecord {
    pub skill: Skill,
    pub mu_kinetic: f64,
}

/// The simulated world, robot, hand, gripper and sensor, and the recording so far.
pub(crate) struct Sim {
    pub rng: ChaCha8Rng,
    pub style: UserStyle,
    dt: f64,
    substeps: u64,
    rate: f64,
    pub fixed: Vec<Shape>,
    pub objects: Vec<Object>,
    /// Distance from the sensor origin to the fingertip centre along sensor z, m.
    pub tcp: f64,
    mass: f64,
    x: Vector3<f64>,
    v: Vector3<f64>,
    acc: Vector3<f64>,
    rot: UnitQuaternion<f64>,
    reference: Command,
    /// Where the hand actually is: the reference after the hand's own lag.
    hand: Vector3<f64>,
    ref_velocity: Vector3<f64>,
    hand_scale: f64,
    hand_scale_target: f64,
    wobble: Vector3<f64>,
    wobble_rate: Vector3<f64>,
    tremor: Tremor,
    gripper: Gripper,
    held: Option<Held>,
    finger_slots: [Slot; 2],
    sensor: Sensor,
    step_index: u64,
    quat_sign: f64,
    last_quat: Quaternion<f64>,
    samples: Vec<Sample>,
    info: Vec<SampleInfo>,
    interactions: Vec<InteractionRecord>,
    current: Option<u32>,
    contact_now: bool,
    pending_grasp: Option<usize>,
    /// The setup family: which skill tuning the scripts use.
    pub family: SetupFamily,
    stiffness_scale: f64,
    friction_scale: f64,
    /// Whether contacts may sink deeper than the rigid-contact cap (soft setups).
    compliant: bool,
    mounting: Option<Mounting>,
    hesitations_per_second: f64,
    /// The snap fit of the scene's hole, if it has one.
    pub latch: Option<Latch>,
    /// The scene as it stood when the script started (for the manifest).
    pub scene: Option<crate::scene::Scene>,
}

fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
}

fn gaussian3(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    Vector3::new(gaussian(rng), gaussian(rng), gaussian(rng))
}

/// Series combination of two Hunt-Crossley springs with exponent 1.5.
fn series(k1: f64, k2: f64) -> f64 {
    (k1.powf(-2.0 / 3.0) + k2.powf(-2.0 / 3.0)).powf(-1.5)
}

/// Result of one contact point this step.
struct PointForce {
    /// Force of the environment on the tool, base frame.
    force: Vector3<f64>,
    normal: f64,
    tangential: Vector3<f64>,
    normal_dir: Vector3<f64>,
}

impl Sim {
    /// A robot at rest at `start` holding the tool with `rotation`, with nothing in the
    /// fingers (open), in an empty world.
    pub(crate) fn new(
        seed: u64,
        style: UserStyle,
        rate: f64,
        start: Vector3<f64>,
        rotation: UnitQuaternion<f64>,
    ) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let substeps = (1000.0 / rate).ceil().max(1.0) as u64;
        let dt = 1.0 / (rate * substeps as f64);
        let sensor = Sensor {
            force_noise: rng.random_range(0.02..0.045),
            torque_noise: rng.random_range(0.0008..0.002),
            force_bias: gaussian3(&mut rng) * 0.08,
            torque_bias: gaussian3(&mut rng) * 0.004,
            drift: rng.random_range(0.03..0.15),
            spike_rate: rng.random_range(0.005..0.05),
            mass_error: gaussian(&mut rng) * 0.01,
            com_error: gaussian3(&mut rng) * 0.0005,
        };
        let tremor = Tremor {
            phase: Vector3::new(
                rng.random_range(0.0..6.3),
                rng.random_range(0.0..6.3),
                rng.random_range(0.0..6.3),
            ),
            frequency: style.tremor_frequency,
            amplitude: style.tremor_amplitude,
            modulation: Vector3::new(1.0, 1.0, 1.0),
        };
        let gripper = Gripper {
            width: GRIPPER_OPEN,
            state: GripperState::NoObject,
            actuation: Actuation::Idle,
            stroke_time: rng.random_range(0.7..1.5),
            from: GRIPPER_OPEN,
            to: GRIPPER_OPEN,
            elapsed: 0.0,
            delay: 0.05,
            blocked_at: None,
            report_in: None,
            skill: Skill::OpenGripper,
        };
        Sim {
            tcp: rng.random_range(0.13..0.17),
            mass: rng.random_range(2.0..3.0),
            rng,
            style,
            dt,
            substeps,
            rate,
            fixed: Vec::new(),
            objects: Vec::new(),
            x: start,
            v: Vector3::zeros(),
            acc: Vector3::zeros(),
            rot: rotation,
            reference: Command::at(start, rotation),
            hand: start,
            ref_velocity: Vector3::zeros(),
            hand_scale: 1.0,
            hand_scale_target: 1.0,
            wobble: Vector3::zeros(),
            wobble_rate: Vector3::zeros(),
            tremor,
            gripper,
            held: None,
            finger_slots: [Slot::default(); 2],
            sensor,
            step_index: 0,
            quat_sign: 1.0,
            last_quat: *rotation.quaternion(),
            samples: Vec::new(),
            info: Vec::new(),
            interactions: Vec::new(),
            current: None,
            contact_now: false,
            pending_grasp: None,
            family: SetupFamily::Bench,
            stiffness_scale: 1.0,
            friction_scale: 1.0,
            compliant: false,
            mounting: None,
            hesitations_per_second: 0.0,
            latch: None,
            scene: None,
        }
    }

    /// Applies a demonstration's setup: its family's tuning and, outside the bench, the
    /// randomised sensor and physics. The bench is left exactly as [`Sim::new`] made it.
    pub(crate) fn configure(&mut self, setup: &Setup) {
        self.family = setup.family;
        self.hesitations_per_second = setup.teacher.hesitations_per_second();
        let Some(params) = &setup.randomised else {
            return;
        };
        self.stiffness_scale = params.stiffness_scale;
        self.friction_scale = params.friction_scale;
        self.compliant = true;
        let sensor = &mut self.sensor;
        // Rescale the bias already drawn, so no extra draws shift the engine's random stream.
        let bias_scale = params.force_bias_n / 0.08;
        sensor.force_bias *= bias_scale;
        sensor.torque_bias *= bias_scale;
        sensor.force_noise = params.force_noise_n;
        sensor.torque_noise = params.force_noise_n * 0.04;
        sensor.drift = params.drift_n;
        let to_sensor = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), params.mount_yaw_rad)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), params.mount_tilt_rad);
        let lowpass_alpha = params
            .lowpass_hz
            .map(|cutoff| 1.0 - (-std::f64::consts::TAU * cutoff / self.rate).exp());
        self.mounting = Some(Mounting {
            to_sensor,
            lowpass_alpha,
            filtered: None,
        });
    }

    /// The sensor as configured, for the manifest: the bench reports what [`Sim::new`] drew.
    pub(crate) fn setup_params(&self, setup: &Setup) -> SetupParams {
        setup.randomised.clone().unwrap_or(SetupParams {
            rate_hz: self.rate,
            stiffness_scale: 1.0,
            friction_scale: 1.0,
            force_noise_n: self.sensor.force_noise,
            force_bias_n: 0.08,
            drift_n: self.sensor.drift,
            lowpass_hz: None,
            mount_yaw_rad: 0.0,
            mount_tilt_rad: 0.0,
        })
    }

    /// The force levels and part sizes of this setup family.
    pub(crate) fn tuning(&self) -> &'static Tuning {
        Tuning::of(self.family)
    }

    /// Whether the held peg is past the scene's snap fit.
    pub(crate) fn latch_passed(&self) -> bool {
        self.latch.as_ref().is_some_and(|l| l.passed)
    }

    /// A surface's material as this setup's stiffness and friction make it.
    fn scaled(&self, material: Material) -> Material {
        Material {
            stiffness: material.stiffness * self.stiffness_scale,
            mu_kinetic: material.mu_kinetic * self.friction_scale,
            mu_static: material.mu_static * self.friction_scale,
            ..material
        }
    }

    /// How deep a contact may sink: rigid contacts are capped at 4 mm for stability; soft
    /// setups allow the depth at which the contact carries 200 N.
    fn depth_cap(&self, surface: f64, probe: f64) -> f64 {
        if self.compliant {
            (200.0 / series(surface, probe).max(1.0))
                .powf(2.0 / 3.0)
                .max(0.004)
        } else {
            0.004
        }
    }

    /// Simulated time, s.
    pub(crate) fn time(&self) -> f64 {
        self.step_index as f64 * self.dt
    }

    /// Length of one physics step, s.
    pub(crate) fn step_length(&self) -> f64 {
        self.dt
    }

    /// The hand's current reference pose.
    pub(crate) fn reference(&self) -> Command {
        self.reference
    }

    /// The tool centre point's actual position.
    pub(crate) fn tcp_position(&self) -> Vector3<f64> {
        self.x
    }

    /// Number of samples recorded so far.
    pub(crate) fn recorded(&self) -> usize {
        self.samples.len()
    }

    /// The samples recorded so far.
    pub(crate) fn samples(&self) -> &[Sample] {
        &self.samples
    }

    /// The gripper's opening width, m.
    pub(crate) fn gripper_width(&self) -> f64 {
        self.gripper.width
    }

    /// Starts with the fingers closed on nothing.
    pub(crate) fn start_closed(&mut self) {
        self.gripper.width = 0.0004;
        self.gripper.from = self.gripper.width;
        self.gripper.to = self.gripper.width;
    }

    /// Starts with `object` already in the fingers, `grasp_height` above its bottom.
    pub(crate) fn start_holding(&mut self, object: usize, grasp_height: f64) {
        let yaw = {
            let x = self.rot * Vector3::x();
            x.y.atan2(x.x)
        };
        let o = &mut self.objects[object];
        o.center = self.x + Vector3::z() * (o.size.z / 2.0 - grasp_height);
        o.rotation = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw - std::f64::consts::FRAC_PI_2);
        o.between_fingers = true;
        self.gripper.width = o.grip_width() - 0.0008;
        self.gripper.from = self.gripper.width;
        self.gripper.to = self.gripper.width;
        self.gripper.state = GripperState::Holding;
        self.attach(object);
    }

    /// The gripper's reported state.
    pub(crate) fn gripper_state(&self) -> GripperState {
        self.gripper.state
    }

    /// Distance of the lowest point of the tool (held object or fingertips) below the
    /// fingertip centre, m: how far a held object sticks out.
    pub(crate) fn tool_extension(&self) -> f64 {
        match &self.held {
            Some(held) => held
                .probes
                .iter()
                .map(|p| p.z - self.tcp)
                .fold(0.0, f64::max),
            None => FINGERTIP_RADIUS,
        }
    }

    /// The held object, if any.
    pub(crate) fn held_object(&self) -> Option<usize> {
        self.held.as_ref().map(|h| h.object)
    }

    /// Sets how firmly the hand holds the robot relative to the user's usual stiffness; the
    /// change takes effect smoothly over a few tenths of a second.
    pub(crate) fn set_hand_firmness(&mut self, scale: f64) {
        self.hand_scale_target = scale;
    }

    /// Starts a scripted contact interaction; its label covers its physical contact.
    pub(crate) fn begin(&mut self, skill: Skill, mu_kinetic: f64) {
        let mu_kinetic = mu_kinetic * self.friction_scale;
        self.interactions
            .push(InteractionRecord { skill, mu_kinetic });
        self.current = Some(self.interactions.len() as u32 - 1);
    }

    /// Ends the current interaction.
    pub(crate) fn end(&mut self) {
        self.current = None;
    }

    /// Runs `duration` seconds, asking `command` for the hand's pose at each step (time since
    /// the start of this run).
    pub(crate) fn run(&mut self, duration: f64, mut command: impl FnMut(f64, &Sim) -> Command) {
        self.run_until(duration, &mut command, |_| false);
    }

    /// Runs until `stop` holds or `max` seconds of the script have passed; returns the script
    /// time taken. A hesitant teacher freezes the script now and then (stop-and-go): the hand
    /// holds its last command, and the run lasts that much longer.
    pub(crate) fn run_until(
        &mut self,
        max: f64,
        mut command: impl FnMut(f64, &Sim) -> Command,
        mut stop: impl FnMut(&Sim) -> bool,
    ) -> f64 {
        let steps = (max / self.dt).round().max(0.0) as u64;
        let mut done = 0;
        let mut paused = 0u64;
        let mut last = None;
        while done < steps {
            if paused == 0
                && self.hesitations_per_second > 0.0
                && self
                    .rng
                    .random_bool((self.hesitations_per_second * self.dt).min(1.0))
            {
                paused = (self.rng.random_range(0.3..1.2) / self.dt) as u64;
            }
            let cmd = match last {
                Some(held) if paused > 0 => {
                    paused -= 1;
                    held
                }
                _ => {
                    done += 1;
                    command(done as f64 * self.dt, self)
                }
            };
            last = Some(cmd);
            self.step(cmd);
            if stop(self) {
                break;
            }
        }
        done as f64 * self.dt
    }

    /// Holds the current reference pose for `duration` seconds.
    pub(crate) fn hold(&mut self, duration: f64) {
        let cmd = Command::at(self.reference.position, self.reference.rotation);
        self.run(duration, |_, _| cmd);
    }

    /// Holds still for a random time between `low` and `high` seconds.
    pub(crate) fn rest(&mut self, low: f64, high: f64) {
        let duration = self.rng.random_range(low..high);
        self.hold(duration);
    }

    /// Follows a planned free motion to its end.
    pub(crate) fn follow(&mut self, path: &Path) {
        let duration = path.duration();
        self.run(duration, |t, _| {
            let (position, rotation) = path.at(t);
            Command::at(position, rotation)
        });
    }

    /// Presses the gripper button: closes the fingers (on `object` if one is between them).
    pub(crate) fn close_gripper(&mut self, object: Option<usize>) {
        let blocked_at = object.map(|i| self.objects[i].grip_width());
        if let Some(i) = object {
            self.objects[i].between_fingers = true;
        }
        self.actuate(Actuation::Closing, 0.0004, blocked_at, object);
    }

    /// Presses the gripper button: opens the fingers, releasing any held object.
    pub(crate) fn open_gripper(&mut self, to: f64) {
        let to = to.clamp(self.gripper.width, GRIPPER_OPEN);
        self.actuate(Actuation::Opening, to, None, None);
    }

    fn actuate(
        &mut self,
        actuation: Actuation,
        to: f64,
        blocked_at: Option<f64>,
        object: Option<usize>,
    ) {
        let holding = self.gripper.state == GripperState::Holding;
        let skill = match actuation {
            Actuation::Closing if object.is_some() => Skill::Pick,
            Actuation::Closing => Skill::CloseGripper,
            _ if holding => Skill::Place,
            _ => Skill::OpenGripper,
        };
        self.gripper.actuation = actuation;
        self.gripper.from = self.gripper.width;
        self.gripper.to = to;
        self.gripper.elapsed = 0.0;
        self.gripper.delay = self.rng.random_range(0.03..0.09);
        self.gripper.blocked_at = blocked_at;
        self.gripper.report_in = None;
        self.gripper.skill = skill;
        self.pending_grasp = object;
    }

    /// Waits until the gripper reports a state other than moving (at most `max` s).
    pub(crate) fn wait_gripper(&mut self, max: f64) {
        let cmd = Command::at(self.reference.position, self.reference.rotation);
        let mut started = false;
        self.run_until(
            max,
            |_, _| cmd,
            |sim| {
                started |= sim.gripper.state == GripperState::Moving;
                started && sim.gripper.actuation == Actuation::Idle
            },
        );
    }
}

/// One contact point's force: Hunt-Crossley normal force whose damping scales with the
/// elastic force (so forces rise from zero, never step), and Coulomb friction through an
/// elastic stick anchor that breaks loose above `μs·Fn` and slides at `μk·Fn` (stick-slip).
fn point_force(
    slot: &mut Slot,
    p: &Vector3<f64>,
    vel: &Vector3<f64>,
    depth: f64,
    n: &Vector3<f64>,
    material: &Material,
    probe_stiffness: f64,
) -> PointForce {
    let k = series(material.stiffness, probe_stiffness);
    let root = depth.sqrt();
    let elastic = k * depth * root;
    let k_lin = 1.5 * k * root;
    let damping = 1.5 * material.dissipation * elastic;
    let approach = -n.dot(vel);
    let normal = (elastic + damping * approach).max(0.0);
    let anchor = slot.anchor.get_or_insert(*p);
    let offset = *p - *anchor;
    let offset_t = offset - n * n.dot(&offset);
    let v_t = vel - n * n.dot(vel);
    let k_t = 0.8 * k_lin;
    let c_t = 0.5 * damping;
    let trial = -offset_t * k_t - v_t * c_t;
    let limit = if slot.sliding {
        material.mu_kinetic
    } else {
        material.mu_static
    } * normal;
    let trial_norm = trial.norm();
    let tangential = if trial_norm <= limit {
        slot.sliding = false;
        trial
    } else {
        slot.sliding = true;
        let dir = trial / trial_norm.max(1e-12);
        let slide = material.mu_kinetic * normal;
        // Move the anchor so the spring carries exactly the kinetic friction force.
        *anchor = *p + dir * (slide / k_t.max(1e-9));
        dir * slide
    };
    PointForce {
        force: n * normal + tangential,
        normal,
        tangential,
        normal_dir: *n,
    }
}

/// The recording of a finished simulation.
pub(crate) struct Recording {
    pub samples: Vec<Sample>,
    pub labels: Vec<Skill>,
    pub info: Vec<SampleInfo>,
    pub interactions: Vec<InteractionRecord>,
}

/// Accumulated wrench of the environment on the tool this step.
#[derive(Default)]
struct Wrench {
    force: Vector3<f64>,
    /// About the sensor origin, base frame.
    torque: Vector3<f64>,
    normal: Vector3<f64>,
    tangential: Vector3<f64>,
    contact: bool,
}

impl Wrench {
    fn add(&mut self, pf: &PointForce, lever: &Vector3<f64>, share: f64) {
        if pf.normal <= 0.0 || share <= 0.0 {
            return;
        }
        let f = pf.force * share;
        self.force += f;
        self.torque += lever.cross(&f);
        self.normal += pf.normal_dir * pf.normal * share;
        self.tangential += pf.tangential * share;
        self.contact = true;
    }
}

impl Sim {
    /// Nearest surface to `p` among fixed shapes and lying objects, if a sphere of `radius`
    /// at `p` penetrates it: (depth, outward normal, material).
    fn nearest(
        &self,
        p: &Vector3<f64>,
        radius: f64,
        fingers: bool,
        held: Option<usize>,
    ) -> Option<(f64, Vector3<f64>, Material)> {
        let mut best: Option<(f64, Vector3<f64>, Material)> = None;
        let mut consider = |d: f64, n: Vector3<f64>, m: Material| {
            let depth = radius - d;
            if depth > 0.0 && best.is_none_or(|(b, _, _)| depth > b) {
                best = Some((depth, n, m));
            }
        };
        for shape in &self.fixed {
            let (d, n) = shape.solid.distance(p);
            consider(d, n, shape.material);
        }
        for (i, object) in self.objects.iter().enumerate() {
            if Some(i) == held || (fingers && object.between_fingers) {
                continue;
            }
            let (d, n) = object.solid().distance(p);
            consider(d, n, object.material);
        }
        best
    }

    /// Signed distance from `p` to the nearest fixed solid or lying object other than
    /// `exclude`.
    fn clearance(&self, p: &Vector3<f64>, exclude: usize) -> f64 {
        let fixed = self.fixed.iter().map(|shape| shape.solid.distance(p).0);
        let lying = self
            .objects
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != exclude)
            .map(|(_, o)| o.solid().distance(p).0);
        fixed.chain(lying).fold(f64::INFINITY, f64::min)
    }

    /// Height of whatever supports a point dropped at `xy` (ignoring the held object), m.
    pub(crate) fn support_height(&self, xy: Vector3<f64>) -> f64 {
        let exclude = self.held_object().unwrap_or(usize::MAX);
        let mut p = Vector3::new(xy.x, xy.y, 0.5);
        for _ in 0..100 {
            let d = self.clearance(&p, exclude);
            if d.abs() < 1e-5 {
                break;
            }
            p.z -= d.clamp(-0.01, 0.3);
        }
        p.z
    }

    fn sensor_origin(&self) -> Vector3<f64> {
        self.x - self.rot * Vector3::new(0.0, 0.0, self.tcp)
    }

    fn fingertips(&self) -> [Vector3<f64>; 2] {
        let half = self.gripper.width / 2.0 + FINGER_PAD;
        [
            Vector3::new(half, 0.0, self.tcp),
            Vector3::new(-half, 0.0, self.tcp),
        ]
    }

    /// Contact forces of the fingertips and the held object this step.
    fn contacts(&mut self, omega: &Vector3<f64>) -> Wrench {
        let mut wrench = Wrench::default();
        let s = self.sensor_origin();
        let mut finger_slots = self.finger_slots;
        for (slot, local) in finger_slots.iter_mut().zip(self.fingertips()) {
            let p = s + self.rot * local;
            match self.nearest(&p, FINGERTIP_RADIUS, true, self.held_object()) {
                Some((depth, n, material)) => {
                    let vel = self.v + omega.cross(&(p - self.x));
                    let material = self.scaled(material);
                    let cap = self.depth_cap(material.stiffness, FINGERTIP_STIFFNESS);
                    let pf = point_force(
                        slot,
                        &p,
                        &vel,
                        depth.min(cap),
                        &n,
                        &material,
                        FINGERTIP_STIFFNESS,
                    );
                    wrench.add(&pf, &(p - s), 1.0);
                }
                None => *slot = Slot::default(),
            }
        }
        self.finger_slots = finger_slots;
        if let Some(mut held) = self.held.take() {
            let object = &self.objects[held.object];
            let share = held.grip;
            let material = self.scaled(object.material);
            let n_probes = held.probes.len() as f64;
            let per_probe = material.stiffness / n_probes.sqrt();
            for (slot, local) in held.slots.iter_mut().zip(&held.probes) {
                let p = s + self.rot * local;
                match self.nearest(&p, 0.0, false, Some(held.object)) {
                    Some((depth, n, surface)) => {
                        let vel = self.v + omega.cross(&(p - self.x));
                        let surface = self.scaled(surface);
                        let cap = self.depth_cap(surface.stiffness, per_probe);
                        let pf =
                            point_force(slot, &p, &vel, depth.min(cap), &n, &surface, per_probe);
                        wrench.add(&pf, &(p - s), share);
                    }
                    None => *slot = Slot::default(),
                }
            }
            if object.shape == ObjectShape::Peg {
                match self.peg_side_point(&held, object) {
                    Some(p) => match self.nearest(&p, 0.0, false, Some(held.object)) {
                        Some((depth, n, surface)) => {
                            let vel = self.v + omega.cross(&(p - self.x));
                            let surface = self.scaled(surface);
                            let cap = self.depth_cap(surface.stiffness, material.stiffness);
                            let pf = point_force(
                                &mut held.side_slot,
                                &p,
                                &vel,
                                depth.min(cap),
                                &n,
                                &surface,
                                material.stiffness,
                            );
                            wrench.add(&pf, &(p - s), share);
                        }
                        None => held.side_slot = Slot::default(),
                    },
                    None => held.side_slot = Slot::default(),
                }
                if let Some(pf) = self.latch_contact(&held, omega) {
                    wrench.add(&pf.0, &(pf.1 - s), share);
                }
            }
            self.held = Some(held);
        }
        wrench
    }

    /// The force of the snap fit's catch on the held peg's bottom centre, and that point, while
    /// the peg rests on the catch; the catch gives way above its yield force.
    fn latch_contact(
        &mut self,
        held: &Held,
        omega: &Vector3<f64>,
    ) -> Option<(PointForce, Vector3<f64>)> {
        let object = &self.objects[held.object];
        let size_z = object.size.z;
        let peg_stiffness = self.scaled(object.material).stiffness;
        let bottom = self.sensor_origin()
            + self.rot * (held.center - held.rotation * Vector3::z() * size_z / 2.0);
        let vel = self.v + omega.cross(&(bottom - self.x));
        let latch = self.latch.as_mut()?;
        if bottom.z > latch.top.z + 0.005 {
            latch.passed = false;
            latch.slot = Slot::default();
            return None;
        }
        let catch = latch.top.z - latch.depth;
        let inside = (bottom - latch.top).xy().norm() < latch.radius;
        if latch.passed || !inside || bottom.z >= catch {
            latch.slot = Slot::default();
            return None;
        }
        let depth = (catch - bottom.z).min(0.004);
        let pf = point_force(
            &mut latch.slot,
            &bottom,
            &vel,
            depth,
            &Vector3::z(),
            &latch.material,
            peg_stiffness,
        );
        if pf.normal > latch.yield_force {
            latch.passed = true;
        }
        Some((pf, bottom))
    }

    /// The point of a held peg's side that faces away from a hole's axis at the height of the
    /// hole's rim: where a tilted or off-centre peg touches the rim.
    fn peg_side_point(&self, held: &Held, object: &Object) -> Option<Vector3<f64>> {
        let s = self.sensor_origin();
        // The peg's own axis, pointing from its bottom towards the fingers.
        let axis = self.rot * (held.rotation * Vector3::z());
        let bottom =
            s + self.rot * (held.center - held.rotation * Vector3::z() * object.size.z / 2.0);
        let radius = object.size.x / 2.0;
        for shape in &self.fixed {
            if let Solid::Holed { frame, .. } = &shape.solid {
                let top = frame.translation.vector;
                let up = frame.rotation * Vector3::z();
                let along = axis.dot(&up);
                if along < 0.5 {
                    continue;
                }
                // Distance up the peg from its bottom to the rim plane.
                let height = (top - bottom).dot(&up) / along;
                if height <= 0.0 || height >= object.size.z {
                    continue;
                }
                let at_rim = bottom + axis * height;
                let offset = at_rim - top;
                let lateral = offset - up * up.dot(&offset);
                if lateral.norm() < 1e-6 {
                    return None;
                }
                return Some(at_rim + lateral.normalize() * radius);
            }
        }
        None
    }

    fn attach(&mut self, index: usize) {
        let s = self.sensor_origin();
        let object = &self.objects[index];
        let center = self.rot.inverse() * (object.center - s);
        let rotation = self.rot.inverse() * object.rotation;
        let probes: Vec<Vector3<f64>> = object
            .probe_points()
            .iter()
            .map(|p| center + rotation * p)
            .collect();
        let slots = vec![Slot::default(); probes.len()];
        self.held = Some(Held {
            object: index,
            center,
            rotation,
            probes,
            slots,
            side_slot: Slot::default(),
            grip: 1.0,
        });
    }

    /// Leaves the released object where it is, upright, resting on whatever is below it.
    fn detach(&mut self) {
        let Some(held) = self.held.take() else {
            return;
        };
        let s = self.sensor_origin();
        let world_rotation = self.rot * held.rotation;
        let (_, _, yaw) = world_rotation.euler_angles();
        let mut center = s + self.rot * held.center;
        let half = self.objects[held.object].size.z / 2.0;
        // Sphere-trace the bottom centre down to the surface below (or up out of it).
        for _ in 0..60 {
            let bottom = center - Vector3::z() * half;
            let d = self.clearance(&bottom, held.object);
            if d.abs() < 1e-5 {
                break;
            }
            center.z -= d.clamp(-0.01, 0.3);
        }
        let object = &mut self.objects[held.object];
        object.center = center;
        object.rotation = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw);
        object.between_fingers = true;
    }

    fn step(&mut self, cmd: Command) {
        let dt = self.dt;
        self.step_index += 1;
        let t = self.time();
        // A hand cannot jump: it follows the intended reference with ~20 ms of lag.
        let previous = self.hand;
        self.hand += (cmd.position - self.hand) * (dt / 0.02).min(1.0);
        self.ref_velocity = (self.hand - previous) / dt;
        self.reference = cmd;
        self.hand_scale += (self.hand_scale_target - self.hand_scale) * (dt / 0.3).min(1.0);

        // Slow hand wobble: a second-order random process near 1.2 Hz whose amplitude grows
        // as the user's smoothness falls.
        let amplitude = 0.0003 + (1.0 - self.style.smoothness) * 0.0015;
        let w = std::f64::consts::TAU * 1.2;
        let sigma = amplitude * (4.0 * 0.7 * w * w * w).sqrt();
        let noise = gaussian3(&mut self.rng) * (sigma * dt.sqrt());
        self.wobble_rate +=
            (-self.wobble * (w * w) - self.wobble_rate * (2.0 * 0.7 * w)) * dt + noise;
        self.wobble += self.wobble_rate * dt;

        // Tremor: narrow-band 8-12 Hz with slowly wandering amplitude.
        let tw = std::f64::consts::TAU * self.tremor.frequency;
        self.tremor.phase += Vector3::new(tw, tw * 1.013, tw * 0.987) * dt;
        let phase = self.tremor.phase;
        self.tremor.modulation = Vector3::new(
            0.7 + 0.3 * (0.31 * t + phase.y * 0.0).sin(),
            0.7 + 0.3 * (0.23 * t + 1.0).sin(),
            0.7 + 0.3 * (0.37 * t + 2.0).sin(),
        );
        let tremor = Vector3::new(phase.x.sin(), phase.y.sin(), phase.z.sin())
            .component_mul(&self.tremor.modulation)
            * self.tremor.amplitude;

        let held_mass = self
            .held
            .as_ref()
            .map(|h| self.objects[h.object].mass * h.grip)
            .unwrap_or(0.0);
        let mass = self.mass + held_mass;
        let stiffness = self.style.hand_stiffness * self.hand_scale;
        let damping = 2.0 * self.style.hand_damping_ratio * (stiffness * mass).sqrt();

        let rot_old = self.rot;
        let wrist = UnitQuaternion::from_scaled_axis(tremor * 2.0);
        self.rot = cmd.rotation * wrist;
        let omega = (self.rot * rot_old.inverse()).scaled_axis() / dt;

        let wrench = self.contacts(&omega);
        let user = cmd
            .user_force
            .map(|(_, f)| f)
            .unwrap_or_else(Vector3::zeros);
        // Tremor and wobble displace the hand; the arm's inertia filters what reaches the tool.
        let hand = (self.hand + self.wobble + tremor - self.x) * stiffness
            + (self.ref_velocity - self.v) * damping;
        // Gravity-compensated arm with joint friction; the held object's weight is not
        // compensated.
        let total = hand + wrench.force + user + GRAVITY * held_mass - self.v * 8.0;
        self.acc = total / mass;
        self.v += self.acc * dt;
        self.x += self.v * dt;
        self.contact_now = wrench.contact || cmd.user_force.is_some_and(|(_, f)| f.norm() > 0.0);

        self.gripper.step(dt);
        self.update_grasp();

        if self.step_index.is_multiple_of(self.substeps) {
            self.record(&cmd, &wrench, held_mass);
        }
    }

    fn update_grasp(&mut self) {
        if let Some(index) = self.pending_grasp
            && let Some(stop) = self.gripper.blocked_at
            && self.gripper.width <= stop
        {
            self.pending_grasp = None;
            self.attach(index);
        }
        if self.gripper.actuation == Actuation::Opening
            && self.gripper.state == GripperState::Moving
            && let Some(held) = self.held.as_mut()
        {
            // The grip loosens over the first two millimetres of opening.
            held.grip = (1.0 - (self.gripper.width - self.gripper.from) / 0.002).clamp(0.0, 1.0);
            if held.grip <= 0.0 {
                self.detach();
            }
        }
        if self.gripper.actuation == Actuation::Idle && self.step_index.is_multiple_of(20) {
            let s = self.sensor_origin();
            let tips = self.fingertips().map(|l| s + self.rot * l);
            for object in self.objects.iter_mut().filter(|o| o.between_fingers) {
                let solid = object.solid();
                if tips.iter().all(|p| solid.distance(p).0 > 0.012) {
                    object.between_fingers = false;
                }
            }
        }
    }

    fn record(&mut self, cmd: &Command, wrench: &Wrench, held_mass: f64) {
        let period = 1.0 / self.rate;
        // Drivers drop the odd sample.
        if !self.samples.is_empty() && self.rng.random_bool(0.0005) {
            return;
        }
        let s = self.sensor_origin();
        let r = self.rot;
        let a = self.acc;
        let mut force = -wrench.force + a * GRIPPER_MASS + (a - GRAVITY) * held_mass;
        let mut torque =
            -wrench.torque + (r * Vector3::new(0.0, 0.0, GRIPPER_COM_Z)).cross(&(a * GRIPPER_MASS));
        if let Some(held) = &self.held {
            torque += (r * held.center).cross(&((a - GRAVITY) * held_mass));
        }
        if let Some((point, f)) = cmd.user_force {
            force -= f;
            torque -= (r * point).cross(&f);
        }
        // Residual of the gripper's gravity compensation.
        let sensor = &self.sensor;
        force += GRAVITY * sensor.mass_error;
        torque += (r * (Vector3::new(0.0, 0.0, GRIPPER_COM_Z) + sensor.com_error))
            .cross(&(GRAVITY * sensor.mass_error))
            - (r * sensor.com_error).cross(&(GRAVITY * GRIPPER_MASS));
        let mut force = r.inverse() * force;
        let mut torque = r.inverse() * torque;
        if let Some(mounting) = &self.mounting {
            let to_sensor = mounting.to_sensor.inverse();
            force = to_sensor * force;
            torque = to_sensor * torque;
        }

        // Slow bias drift (Ornstein-Uhlenbeck, 40 s), white noise, rare spikes.
        let tau = 40.0;
        let drift = self.sensor.drift * (2.0 * period / tau).sqrt();
        let db = gaussian3(&mut self.rng) * drift - self.sensor.force_bias * (period / tau);
        self.sensor.force_bias += db;
        let dq =
            gaussian3(&mut self.rng) * (drift * 0.05) - self.sensor.torque_bias * (period / tau);
        self.sensor.torque_bias += dq;
        if let Some(mounting) = self.mounting.as_mut()
            && let Some(alpha) = mounting.lowpass_alpha
        {
            // The sensor's own filter smooths the wrench; its electronics add noise after it.
            force += self.sensor.force_bias;
            torque += self.sensor.torque_bias;
            let (f, t) = mounting.filtered.get_or_insert((force, torque));
            *f += (force - *f) * alpha;
            *t += (torque - *t) * alpha;
            force = *f + gaussian3(&mut self.rng) * self.sensor.force_noise;
            torque = *t + gaussian3(&mut self.rng) * self.sensor.torque_noise;
        } else {
            force += self.sensor.force_bias + gaussian3(&mut self.rng) * self.sensor.force_noise;
            torque += self.sensor.torque_bias + gaussian3(&mut self.rng) * self.sensor.torque_noise;
        }
        if self
            .rng
            .random_bool((self.sensor.spike_rate * period).min(1.0))
        {
            let axis = self.rng.random_range(0..3);
            let size = self.rng.random_range(0.5..3.0)
                * if self.rng.random_bool(0.5) { 1.0 } else { -1.0 };
            force[axis] += size;
            torque[(axis + 1) % 3] += size * 0.02;
        }

        // Quaternion as the driver writes it: unit length, sign kept continuous except for the
        // occasional flip (a driver re-canonicalising after a reconnect).
        let mut q = *r.quaternion() * self.quat_sign;
        if q.coords.dot(&self.last_quat.coords) < 0.0 {
            self.quat_sign = -self.quat_sign;
            q = -q;
        }
        self.last_quat = q;
        if self.rng.random_bool((0.01 * period).min(1.0)) {
            self.quat_sign = -self.quat_sign;
            q = -q;
        }

        let jitter = self.rng.random_range(-0.08..0.08) * period;
        let step = GRIPPER_OPEN / 255.0;
        let width = (self.gripper.width / step).round() * step;
        self.samples.push(Sample {
            time: self.time() + jitter,
            position: s,
            orientation: q,
            force,
            torque,
            gripper_width: width.max(0.0),
            gripper_state: self.gripper.state,
        });
        let contact = self.contact_now;
        self.info.push(SampleInfo {
            interaction: self.current,
            contact,
            gripper_skill: (self.gripper.state == GripperState::Moving)
                .then_some(self.gripper.skill),
            normal_force: wrench.normal.norm() as f32,
            tangential_force: wrench.tangential.norm() as f32,
            held_mass: held_mass as f32,
        });
    }

    /// Ends the simulation and derives the ground truth: a gripper skill on every sample while
    /// the fingers move; otherwise a contact skill from the first to the last sample of physical
    /// contact within its interaction; otherwise `move`.
    pub(crate) fn finish(self) -> Recording {
        let n = self.samples.len();
        let mut labels = vec![Skill::Move; n];
        let mut span: Vec<Option<(usize, usize)>> = vec![None; self.interactions.len()];
        for (i, info) in self.info.iter().enumerate() {
            if let (Some(id), true) = (info.interaction, info.contact) {
                let entry = &mut span[id as usize];
                *entry = Some(entry.map_or((i, i), |(a, _)| (a, i)));
            }
        }
        for (record, range) in self.interactions.iter().zip(&span) {
            if let Some((a, b)) = range {
                labels[*a..=*b].fill(record.skill);
            }
        }
        for (label, info) in labels.iter_mut().zip(&self.info) {
            if let Some(skill) = info.gripper_skill {
                *label = skill;
            }
        }
        Recording {
            samples: self.samples,
            labels,
            info: self.info,
            interactions: self.interactions,
        }
    }
}
