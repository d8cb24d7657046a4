//! Runs a task program on the simulated robot (paper §4.1 step 9, §4.6): each recognised
//! skill carried out with the parameters of its segment, in the scene the demonstration was
//! recorded in.
//!
//! * `move`: the demonstrated motion as GMR over a GMM of (time, pose) ([`MotionModel`]),
//!   followed by the Cartesian impedance controller of [`skillseg_sim::Robot`]; the motion
//!   starts where the robot is and blends into the demonstrated path (minimum jerk).
//! * contact skills: force-controlled phases. The set point moves along the force direction
//!   by an integral force controller on the measured contact force (the wrist force in the base
//!   frame minus the force before contact): `press` approaches, ramps to the target force,
//!   dwells, releases; `slide` loads to the normal force and follows the demonstrated path
//!   on the surface; `contour` follows the path and the normal-force profile; `peg_in_hole`
//!   pushes along the axis with the insertion force while spiralling with the search
//!   amplitude until the depth is reached.
//! * gripper skills actuate the simulated gripper and wait for its report; while the fingers
//!   close (`pick`, `close_gripper`) the tool moves as it did in the demonstration.
//!
//! The execution is recorded as the robot's own demonstration, every sample labelled with the
//! skill being executed, with a [`SkillOutcome`] per skill. Deterministic for a seed.

mod check;
mod scene;
mod trajectory;

pub use check::{Check, check};
pub use scene::{MANIFEST_FILE, SceneError, manifest_beside, scene_of};
pub use trajectory::MotionModel;

use serde::Serialize;
use skillseg_core::nalgebra::{UnitQuaternion, Vector3};
use skillseg_core::{GripperState, Sample, Skill};
use skillseg_recognize::TaskProgram;
use skillseg_sim::Robot;
use skillseg_skills::{
    ContourParams, PegInHoleParams, PressParams, SkillSpec, SlideParams, ViaPoint,
};
use std::fmt;

/// Contact is made once the contact force along the approach exceeds this, N.
const CONTACT_FORCE: f64 = 1.0;
/// Contact is left once the contact force falls below this, N.
const RELEASE_FORCE: f64 = 0.5;
/// Approach speed towards a contact, m/s: slow enough that touching is no impact.
const APPROACH_SPEED: f64 = 0.02;
/// Farthest approach before a missing contact is a failure, m.
const APPROACH_LIMIT: f64 = 0.05;
/// Integral gain of the force controller, m/(N·s): with the 2.5 kN/m impedance a time
/// constant of 0.1 s.
const FORCE_GAIN: f64 = 0.004;
/// Fastest set-point motion of the force controller, m/s.
const FORCE_SPEED_LIMIT: f64 = 0.05;
/// Rise and fall time of a contact force, s.
const FORCE_RAMP: f64 = 0.3;
/// Shortest dwell at a press's target force, s.
const MIN_DWELL: f64 = 0.2;
/// A press's force has settled once within this share of the target.
const SETTLED_SHARE: f64 = 0.03;
/// Longest a press waits for its force to settle before the dwell, s.
const SETTLE_TIMEOUT: f64 = 2.0;
/// How far apart in time an executed and a demonstrated force may be and still be the same
/// event, s: the impedance controller's lag behind the demonstrated motion, with margin.
const TOUCH_WINDOW: f64 = 0.1;
/// Longest wait for the gripper, s.
const GRIPPER_TIMEOUT: f64 = 4.0;
/// Relative force tolerance of a press (the issue's ±15 %).
pub const PRESS_TOLERANCE: f64 = 0.15;
/// Relative tolerance of a slide's mean normal force.
const SLIDE_FORCE_TOLERANCE: f64 = 0.25;
/// Share of the demonstrated path a slide must travel.
const SLIDE_PATH_SHARE: f64 = 0.7;
/// Share of the demonstrated depth an insertion must reach.
const INSERT_DEPTH_SHARE: f64 = 0.8;
/// Largest final position error of a move, m.
const MOVE_TOLERANCE: f64 = 0.01;
/// Longest insertion, s.
const INSERT_TIMEOUT: f64 = 8.0;
/// Period of the insertion search spiral, s.
const SEARCH_PERIOD: f64 = 1.5;

/// Why a program cannot be executed.
#[derive(Clone, Debug, PartialEq)]
pub enum ExecError {
    /// A segment's sample range lies outside the demonstration.
    OutOfRange {
        /// Segment index in the program (from 0).
        segment: usize,
        /// Its end index.
        end_index: usize,
        /// Samples of the demonstration.
        samples: usize,
    },
    /// A segment's motion model could not be fitted.
    Motion {
        /// Segment index in the program (from 0).
        segment: usize,
        /// Why.
        reason: String,
    },
    /// The recogniser rejected the execution's recording (a bug: the robot records valid
    /// samples).
    Recognition(String),
}

impl fmt::Display for ExecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ExecError::OutOfRange {
                segment,
                end_index,
                samples,
            } => write!(
                f,
                "segment {}: end_index {end_index} is beyond the demonstration's {samples} \
                 samples (is it the program of this demonstration?)",
                segment + 1
            ),
            ExecError::Motion { segment, reason } => {
                write!(f, "segment {}: motion model: {reason}", segment + 1)
            }
            ExecError::Recognition(reason) => {
                write!(f, "recognising the execution: {reason}")
            }
        }
    }
}

impl std::error::Error for ExecError {}

/// What became of one skill of the program.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SkillOutcome {
    /// Index of the segment in the program (from 0).
    pub segment: usize,
    /// The skill.
    pub skill: Skill,
    /// Whether the skill's goal was met (below).
    pub success: bool,
    /// The goal and what was reached, in words.
    pub summary: String,
    /// Press: target force; slide: normal force; peg-in-hole: insertion force, N.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target_force: Option<f64>,
    /// Press: executed peak; slide: mean normal force while sliding, N.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub achieved_force: Option<f64>,
    /// Peg-in-hole: depth reached along the axis, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub depth: Option<f64>,
    /// Pick: object in the fingers afterwards; place: object released.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub grasped: Option<bool>,
    /// Distance of the sensor from the pose the skill ends at in the program, m.
    pub final_pose_error: f64,
    /// First sample of the skill in the execution.
    pub start_index: usize,
    /// One past its last sample.
    pub end_index: usize,
}

/// A program as executed.
#[derive(Clone, Debug)]
pub struct Execution {
    /// The robot's recording.
    pub samples: Vec<Sample>,
    /// The skill being executed at each sample.
    pub labels: Vec<Skill>,
    /// One outcome per executed skill, in program order.
    pub outcomes: Vec<SkillOutcome>,
}

impl Execution {
    /// Whether every skill met its goal.
    pub fn success(&self) -> bool {
        self.outcomes.iter().all(|o| o.success)
    }

    /// The executed skill sequence (consecutive repeats collapsed), as a recogniser should
    /// find it again.
    pub fn sequence(&self) -> Vec<Skill> {
        let mut sequence: Vec<Skill> = Vec::new();
        for &label in &self.labels {
            if sequence.last() != Some(&label) {
                sequence.push(label);
            }
        }
        sequence
    }
}

/// Executes `program` on `robot`. `demonstration` is the recording the program was
/// recognised from: its samples give the free motions their GMR models, and the parameters of
/// segments without them (version-1 programs). `seed` fixes the k-means++ draws.
pub fn execute(
    program: &TaskProgram,
    demonstration: &[Sample],
    robot: Robot,
    seed: u64,
) -> Result<Execution, ExecError> {
    let mut exec = Executor {
        robot,
        labels: Vec::new(),
        label: Skill::Move,
        outcomes: Vec::new(),
    };
    for (index, segment) in program.segments.iter().enumerate() {
        let samples = demonstration
            .get(segment.start_index..segment.end_index)
            .ok_or(ExecError::OutOfRange {
                segment: index,
                end_index: segment.end_index,
                samples: demonstration.len(),
            })?;
        let spec = segment.parameters.specific.clone().or_else(|| {
            let preceding = program.segments[..index]
                .iter()
                .map(|s| (s.label, s.start_index));
            let reference =
                skillseg_skills::reference_index(segment.start_index, preceding).map(|i| {
                    let range = segment.start_index..segment.end_index;
                    skillseg_skills::unloaded_reference(demonstration, i, range)
                });
            skillseg_skills::extract(
                segment.label,
                samples,
                reference.and_then(|i| demonstration.get(i)),
            )
        });
        let end_pose = samples.last().map(|s| s.position);
        let start = exec.robot.recorded();
        exec.label = if segment.label == Skill::User {
            // The person's skill: the robot holds still where the person would push it.
            Skill::Move
        } else {
            segment.label
        };
        let mut outcome = match spec {
            Some(SkillSpec::Move(_)) | None => {
                let model = MotionModel::fit(&[samples], seed).map_err(|e| ExecError::Motion {
                    segment: index,
                    reason: e.to_string(),
                })?;
                exec.follow(&model);
                Goal::Pose
            }
            Some(SkillSpec::Press(p)) => exec.press(&p, end_pose),
            Some(SkillSpec::Slide(p)) => exec.slide(&p),
            Some(SkillSpec::Contour(p)) => exec.contour(&p),
            Some(SkillSpec::PegInHole(p)) => exec.insert(&p),
            Some(SkillSpec::Pick(_)) => {
                exec.robot.close_gripper();
                exec.close_along(samples);
                Goal::Grasp(true)
            }
            Some(SkillSpec::Place(_)) => {
                exec.robot
                    .open_gripper(segment.parameters.end_gripper_width);
                exec.wait_gripper();
                Goal::Grasp(false)
            }
            Some(SkillSpec::OpenGripper(g)) => {
                exec.robot.open_gripper(g.width);
                exec.wait_gripper();
                Goal::Pose
            }
            Some(SkillSpec::CloseGripper(_)) => {
                let object = exec.robot.close_gripper();
                exec.close_along(samples);
                Goal::Grasp(object).empty()
            }
        }
        .judge(&exec, start);
        outcome.segment = index;
        outcome.skill = segment.label;
        outcome.final_pose_error = match (end_pose, exec.robot.samples().last()) {
            (Some(want), Some(got)) => (got.position - want).norm(),
            _ => 0.0,
        };
        if matches!(outcome.skill, Skill::Move) {
            outcome.success = outcome.final_pose_error <= MOVE_TOLERANCE;
            outcome.summary = format!(
                "ended {:.1} mm from the demonstrated pose (goal ≤ {:.0} mm)",
                outcome.final_pose_error * 1000.0,
                MOVE_TOLERANCE * 1000.0
            );
        }
        exec.outcomes.push(outcome);
    }
    let samples = exec.robot.samples().to_vec();
    let mut labels = exec.labels;
    labels.resize(samples.len(), exec.label);
    Ok(Execution {
        samples,
        labels,
        outcomes: exec.outcomes,
    })
}

/// What a skill was to achieve, with the figures to judge it by.
enum Goal {
    /// Reach the end pose (moves, the empty gripper).
    Pose,
    /// Hold an object afterwards (pick) or not (place).
    Grasp(bool),
    /// Close on nothing.
    Empty(bool),
    /// Reach a peak force.
    Force { target: f64 },
    /// Keep a normal force over a path.
    Slide {
        target: f64,
        achieved: f64,
        travelled: f64,
        demonstrated: f64,
    },
    /// Reach a depth.
    Depth {
        target: f64,
        reached: f64,
        force: f64,
    },
    /// No contact was found within the approach limit.
    NoContact,
}

impl Goal {
    fn empty(self) -> Goal {
        match self {
            Goal::Grasp(object) => Goal::Empty(!object),
            other => other,
        }
    }

    fn judge(self, exec: &Executor, start: usize) -> SkillOutcome {
        let end = exec.robot.recorded();
        let mut outcome = SkillOutcome {
            segment: 0,
            skill: Skill::Move,
            success: true,
            summary: String::new(),
            target_force: None,
            achieved_force: None,
            depth: None,
            grasped: None,
            final_pose_error: 0.0,
            start_index: start,
            end_index: end,
        };
        match self {
            Goal::Pose => outcome.summary = "done".into(),
            Goal::Grasp(want) => {
                let holding = exec.robot.holding();
                outcome.grasped = Some(holding);
                outcome.success = holding == want;
                outcome.summary = match (want, holding) {
                    (true, true) => "object grasped".into(),
                    (true, false) => "nothing between the fingers".into(),
                    (false, false) => "object released".into(),
                    (false, true) => "object still held".into(),
                };
            }
            Goal::Empty(empty) => {
                outcome.success = empty;
                outcome.summary = if empty {
                    "closed on nothing".into()
                } else {
                    "closed on an object".into()
                };
            }
            Goal::Force { target } => {
                let recorded = exec.robot.samples();
                let reference = start.checked_sub(1).map(|i| &recorded[i]);
                let peak = match skillseg_skills::extract(
                    Skill::Press,
                    &recorded[start..end],
                    reference,
                ) {
                    Some(SkillSpec::Press(p)) => p.target_force,
                    _ => 0.0,
                };
                outcome.target_force = Some(target);
                outcome.achieved_force = Some(peak);
                outcome.success = (peak - target).abs() <= PRESS_TOLERANCE * target;
                outcome.summary = format!(
                    "peak {peak:.1} N for a target of {target:.1} N (goal ±{:.0} %)",
                    PRESS_TOLERANCE * 100.0
                );
            }
            Goal::Slide {
                target,
                achieved,
                travelled,
                demonstrated,
            } => {
                outcome.target_force = Some(target);
                outcome.achieved_force = Some(achieved);
                outcome.success = (achieved - target).abs() <= SLIDE_FORCE_TOLERANCE * target
                    && travelled >= SLIDE_PATH_SHARE * demonstrated;
                outcome.summary = format!(
                    "normal force {achieved:.1} N for {target:.1} N, {:.0} of {:.0} mm along \
                     the surface",
                    travelled * 1000.0,
                    demonstrated * 1000.0
                );
            }
            Goal::Depth {
                target,
                reached,
                force,
            } => {
                outcome.target_force = Some(force);
                outcome.depth = Some(reached);
                outcome.success = reached >= INSERT_DEPTH_SHARE * target;
                outcome.summary = format!(
                    "inserted {:.1} of {:.1} mm",
                    reached * 1000.0,
                    target * 1000.0
                );
            }
            Goal::NoContact => {
                outcome.success = false;
                outcome.summary = format!(
                    "no contact within {:.0} mm of approach",
                    APPROACH_LIMIT * 1000.0
                );
            }
        }
        outcome
    }
}

/// The robot with the labels of what it executes.
struct Executor {
    robot: Robot,
    labels: Vec<Skill>,
    label: Skill,
    outcomes: Vec<SkillOutcome>,
}

fn min_jerk(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
}

fn vector(v: [f64; 3]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

/// The position along `path` at `t`, linear between via points.
fn path_at(path: &[ViaPoint], t: f64) -> Vector3<f64> {
    let Some(last) = path.last() else {
        return Vector3::zeros();
    };
    let next = path
        .iter()
        .position(|v| v.time >= t)
        .unwrap_or(path.len() - 1);
    if next == 0 || t >= last.time {
        return vector(path[next].position);
    }
    let (a, b) = (&path[next - 1], &path[next]);
    let s = (t - a.time) / (b.time - a.time).max(1e-9);
    vector(a.position) + (vector(b.position) - vector(a.position)) * s
}

impl Executor {
    /// One control step towards a set point, labelling the samples it records.
    fn step(&mut self, position: Vector3<f64>, rotation: UnitQuaternion<f64>) {
        self.robot.step(position, rotation);
        let recorded = self.robot.recorded();
        if self.labels.len() < recorded {
            self.labels.resize(recorded, self.label);
        }
    }

    fn steps(&self, seconds: f64) -> usize {
        (seconds / self.robot.dt()).round().max(0.0) as usize
    }

    /// The latest base-frame force, N.
    fn force(&self) -> Vector3<f64> {
        self.robot
            .samples()
            .last()
            .map_or_else(Vector3::zeros, Sample::force_in_base)
    }

    /// Follows a free motion, blending from the current set point into it.
    fn follow(&mut self, model: &MotionModel) {
        let (p0, q0) = self.robot.target();
        let (m0, r0) = model.at(0.0);
        let offset = p0 - m0;
        let turn = q0 * r0.inverse();
        let duration = model.duration();
        let n = self.steps(duration);
        let dt = self.robot.dt();
        for k in 1..=n {
            let t = k as f64 * dt;
            let keep = 1.0 - min_jerk(t / duration.max(1e-9));
            let (p, q) = model.at(t);
            let blend = UnitQuaternion::identity().slerp(&turn, keep);
            self.step(p + offset * keep, blend * q);
        }
    }

    /// Moves the set point along `direction` until the contact force along it exceeds
    /// [`CONTACT_FORCE`]; returns the force before contact (the baseline), or `None`.
    ///
    /// With [`Across::Yield`] the tool gives way to a force across the approach, and a contact
    /// counts only once the force along it also outweighs the force across it: a side the tool
    /// rubs past (a fingertip along a part beside the press point) pushes back mostly across
    /// the motion, its friction along it being less than that (μ < 1), while a surface in the
    /// way pushes back along it. Stopped at the side, a press would ramp there, centimetres
    /// short of its surface.
    fn approach(&mut self, direction: &Vector3<f64>, across: Across) -> Option<Vector3<f64>> {
        let baseline = self.force();
        let (mut p, q) = self.robot.target();
        let dt = self.robot.dt();
        let mut travelled = 0.0;
        while travelled < APPROACH_LIMIT {
            let contact = self.force() - baseline;
            let along = contact.dot(direction);
            let sideways = tangential(contact, direction).norm();
            if along > CONTACT_FORCE && (across == Across::Free || along > sideways) {
                return Some(baseline);
            }
            p += self.give_way(&contact, direction, across) * dt;
            p += direction * (APPROACH_SPEED * dt);
            travelled += APPROACH_SPEED * dt;
            self.step(p, q);
        }
        None
    }

    /// One step of the force controller: moves `p` along `direction` so that the contact
    /// force along it approaches `want`, and with [`Across::Yield`] across it so that the
    /// force across it approaches zero; returns the force measured along `direction`.
    fn regulate(
        &mut self,
        p: &mut Vector3<f64>,
        baseline: &Vector3<f64>,
        direction: &Vector3<f64>,
        want: f64,
        across: Across,
    ) -> f64 {
        let dt = self.robot.dt();
        let contact = self.force() - baseline;
        let measured = contact.dot(direction);
        *p += (clamped(FORCE_GAIN * direction * (want - measured))
            + self.give_way(&contact, direction, across))
            * dt;
        measured
    }

    /// The set-point velocity across `direction` that gives way to the `contact` force
    /// across it ([`Across::Yield`]), m/s.
    fn give_way(
        &self,
        contact: &Vector3<f64>,
        direction: &Vector3<f64>,
        across: Across,
    ) -> Vector3<f64> {
        match across {
            Across::Free => Vector3::zeros(),
            Across::Yield => -clamped(FORCE_GAIN * tangential(*contact, direction)),
        }
    }

    /// Backs the tool off against `direction`, giving way across it, until it is level with
    /// `end` along it. A demonstrated press runs from where the tool starts towards the
    /// surface to where it is back off it: left at the surface, the move that follows starts
    /// from there what the teacher did from higher up (past a part's side beside the press
    /// point, it sweeps the fingers into it).
    fn retreat(&mut self, baseline: &Vector3<f64>, direction: &Vector3<f64>, end: &Vector3<f64>) {
        let (mut p, q) = self.robot.target();
        let Some(tool) = self.robot.samples().last().map(|s| s.position) else {
            return;
        };
        let dt = self.robot.dt();
        for _ in 0..self.steps((tool - end).dot(direction).max(0.0) / APPROACH_SPEED) {
            let contact = self.force() - baseline;
            p += self.give_way(&contact, direction, Across::Yield) * dt;
            p -= direction * (APPROACH_SPEED * dt);
            self.step(p, q);
        }
    }

    /// Lowers the force to zero and backs off until contact is left.
    fn unload(
        &mut self,
        baseline: &Vector3<f64>,
        direction: &Vector3<f64>,
        from: f64,
        across: Across,
    ) {
        let (mut p, q) = self.robot.target();
        let n = self.steps(FORCE_RAMP);
        for k in 1..=n {
            let want = from * (1.0 - k as f64 / n as f64);
            self.regulate(&mut p, baseline, direction, want, across);
            self.step(p, q);
        }
        for _ in 0..self.steps(1.0) {
            if (self.force() - baseline).dot(direction) < RELEASE_FORCE {
                break;
            }
            p -= direction * (APPROACH_SPEED * self.robot.dt());
            self.step(p, q);
        }
    }

    /// Presses as `params` say; `end` is where the demonstrated press ended.
    fn press(&mut self, params: &PressParams, end: Option<Vector3<f64>>) -> Goal {
        let direction = vector(params.force_direction);
        let target = params.target_force;
        let Some(baseline) = self.approach(&direction, Across::Yield) else {
            return Goal::NoContact;
        };
        let (mut p, q) = self.robot.target();
        let rise = self.steps(FORCE_RAMP);
        for k in 1..=rise {
            let want = target * k as f64 / rise as f64;
            self.regulate(&mut p, &baseline, &direction, want, Across::Yield);
            self.step(p, q);
        }
        // The dwell counts once the force has settled at the target: on a soft contact the
        // force lags the ramp, and a dwell from the ramp's end would release it short.
        let dwell = self.steps(params.dwell_time.max(MIN_DWELL));
        let mut settled_for = 0;
        for _ in 0..dwell + self.steps(SETTLE_TIMEOUT) {
            if settled_for >= dwell {
                break;
            }
            let measured = self.regulate(&mut p, &baseline, &direction, target, Across::Yield);
            if settled_for > 0 || (measured - target).abs() <= SETTLED_SHARE * target {
                settled_for += 1;
            }
            self.step(p, q);
        }
        self.unload(&baseline, &direction, target, Across::Yield);
        if let Some(end) = end {
            self.retreat(&baseline, &direction, &end);
        }
        Goal::Force { target }
    }

    fn slide(&mut self, params: &SlideParams) -> Goal {
        let normal = vector(params.normal);
        let target = params.normal_force;
        let Some(baseline) = self.approach(&normal, Across::Free) else {
            return Goal::NoContact;
        };
        let (mut p, q) = self.robot.target();
        for k in 1..=self.steps(FORCE_RAMP) {
            let want = target * k as f64 / self.steps(FORCE_RAMP) as f64;
            self.regulate(&mut p, &baseline, &normal, want, Across::Free);
            self.step(p, q);
        }
        // The path on the surface: the demonstrated offsets without their normal share.
        let first = params
            .path
            .first()
            .map_or_else(Vector3::zeros, |v| vector(v.position));
        let duration = params.path.last().map_or(0.0, |v| v.time);
        // The demonstrated segment's time includes its own loading and unloading; here they
        // take a force ramp each, so the path is travelled in the time left and the slide
        // lasts as long as demonstrated. Travelled over the whole time, it was 0.6 s longer
        // and slower than demonstrated, and at times re-recognised as a contour. A short
        // slide keeps at least half its time: its speed at most doubles.
        let travel = (duration - 2.0 * FORCE_RAMP).max(duration / 2.0);
        let dt = self.robot.dt();
        let from = self.robot.recorded();
        let mut forces = Vec::new();
        for k in 1..=self.steps(travel) {
            let t = duration * (k as f64 * dt / travel);
            let along = tangential(path_at(&params.path, t) - first, &normal);
            // `p` is the pressed point at the path's start; the path is laid over it.
            forces.push(self.regulate(&mut p, &baseline, &normal, target, Across::Free));
            self.step(p + along, q);
        }
        let travelled = self.surface_length(from, &normal);
        self.unload(&baseline, &normal, target, Across::Free);
        let demonstrated = params
            .path
            .windows(2)
            .map(|w| tangential(vector(w[1].position) - vector(w[0].position), &normal).norm())
            .sum();
        Goal::Slide {
            target,
            achieved: forces.iter().sum::<f64>() / forces.len().max(1) as f64,
            travelled,
            demonstrated,
        }
    }

    /// Length along the surface with `normal` of the path recorded since sample `from`
    /// (Douglas-Peucker simplified as the demonstrated path is).
    fn surface_length(&self, from: usize, normal: &Vector3<f64>) -> f64 {
        let samples = &self.robot.samples()[from.min(self.robot.recorded())..];
        let keep = skillseg_skills::douglas_peucker(samples, skillseg_skills::VIA_POINT_TOLERANCE);
        keep.windows(2)
            .map(|w| tangential(samples[w[1]].position - samples[w[0]].position, normal).norm())
            .sum()
    }

    fn contour(&mut self, params: &ContourParams) -> Goal {
        let profile = &params.normal_force_profile;
        let force_at = |t: f64| {
            let i = params.path.iter().position(|v| v.time >= t).unwrap_or(0);
            profile.get(i).copied().unwrap_or(0.0)
        };
        let (_, q) = self.robot.target();
        let dt = self.robot.dt();
        let duration = params.path.last().map_or(0.0, |v| v.time);
        let baseline = self.force();
        let (mut correction, mut direction) = (0.0, Vector3::zeros());
        for k in 1..=self.steps(duration) {
            let t = k as f64 * dt;
            let contact = self.force() - baseline;
            if let Some(d) = contact.try_normalize(1e-9)
                && contact.norm() > CONTACT_FORCE
            {
                direction = d;
            }
            let error = force_at(t) - contact.norm();
            correction += (FORCE_GAIN * error).clamp(-FORCE_SPEED_LIMIT, FORCE_SPEED_LIMIT) * dt;
            self.step(path_at(&params.path, t) + direction * correction, q);
        }
        Goal::Pose
    }

    fn insert(&mut self, params: &PegInHoleParams) -> Goal {
        let axis = vector(params.axis);
        let force = params.insertion_force.max(3.0);
        let Some(baseline) = self.approach(&axis, Across::Free) else {
            return Goal::NoContact;
        };
        let (mut p, q) = self.robot.target();
        let start = self.robot.samples().last().map_or(p, |s| s.position);
        // Two axes across the insertion for the search spiral.
        let across = axis
            .cross(&Vector3::x())
            .try_normalize(1e-6)
            .unwrap_or_else(|| axis.cross(&Vector3::y()).normalize());
        let across2 = axis.cross(&across);
        let dt = self.robot.dt();
        let limit = self.steps(INSERT_TIMEOUT);
        let mut reached = 0.0f64;
        for k in 1..=limit {
            let t = k as f64 * dt;
            let want = force * (t / FORCE_RAMP).min(1.0);
            let mut axial = p;
            self.regulate(&mut axial, &baseline, &axis, want, Across::Free);
            p = axial;
            let radius = params.search_amplitude * ((t % SEARCH_PERIOD) / SEARCH_PERIOD);
            let angle = std::f64::consts::TAU * t / (SEARCH_PERIOD / 3.0);
            let spiral = (across * angle.cos() + across2 * angle.sin()) * radius;
            self.step(p + spiral, q);
            if let Some(s) = self.robot.samples().last() {
                reached = reached.max((s.position - start).dot(&axis));
            }
            if reached >= params.depth {
                break;
            }
        }
        self.unload(&baseline, &axis, force, Across::Free);
        Goal::Depth {
            target: params.depth,
            reached,
            force,
        }
    }

    /// Waits for the closing fingers while the tool moves as it did in the demonstration
    /// (`demonstrated`, offsets from its first sample, at its pace) until it touches. A
    /// teacher may close the gripper while lowering it onto the part, and a press that follows
    /// starts there; left for the press's approach, that descent re-recognises as a move. And
    /// the height a part is gripped at is where the tool is when the fingers meet it: held
    /// still while the teacher's hand moved on, the part sits lower in the fingers and is set
    /// down early, then dragged over the table (a slide that was never demonstrated).
    ///
    /// It touches where its contact force exceeds the largest the demonstration had within
    /// [`TOUCH_WINDOW`] of the same moment by [`CONTACT_FORCE`]: the sensor also reads the
    /// tool's own inertia (a quick descent reads like a push of a newton or two, with the
    /// opposite sign as it stops), which the demonstration had as well, shifted in time by the
    /// impedance controller's lag.
    fn close_along(&mut self, demonstrated: &[Sample]) {
        let Some(first) = demonstrated.first() else {
            return self.wait_gripper();
        };
        let (p, q) = self.robot.target();
        let baseline = self.force();
        // The most the demonstration pushed within the window around `t` seconds in.
        let mut demonstrated_peak = WindowMax::new(
            demonstrated
                .iter()
                .map(|s| {
                    let contact = (s.force_in_base() - first.force_in_base()).norm();
                    (s.time - first.time, contact)
                })
                .collect(),
            TOUCH_WINDOW,
        );
        let dt = self.robot.dt();
        let (mut offset, mut touched, mut moved) = (Vector3::zeros(), false, false);
        let duration = demonstrated.last().map_or(0.0, |s| s.time - first.time);
        for k in 1..=self.steps(GRIPPER_TIMEOUT.max(duration)) {
            let state = self.robot.gripper_state();
            moved |= state == GripperState::Moving;
            let t = k as f64 * dt;
            if moved && state != GripperState::Moving && t >= duration {
                break;
            }
            // The latest measurement is of the step before this one.
            if !touched
                && (self.force() - baseline).norm() > demonstrated_peak.at(t - dt) + CONTACT_FORCE
            {
                touched = true;
                // The set point leads the tool by the controller's lag: held there, it would
                // push on with the spring's force; it stays where the tool touched instead.
                if let Some(at) = self.robot.samples().last() {
                    offset = at.position - p;
                }
            }
            if !touched {
                let at = demonstrated
                    .iter()
                    .find(|s| s.time - first.time >= t)
                    .unwrap_or(&demonstrated[demonstrated.len() - 1]);
                offset = at.position - first.position;
            }
            self.step(p + offset, q);
        }
    }

    /// Holds the set point until the gripper has moved and reported (at most
    /// [`GRIPPER_TIMEOUT`]).
    fn wait_gripper(&mut self) {
        let (p, q) = self.robot.target();
        let mut moved = false;
        for _ in 0..self.steps(GRIPPER_TIMEOUT) {
            let state = self.robot.gripper_state();
            moved |= state == GripperState::Moving;
            if moved && state != GripperState::Moving {
                break;
            }
            self.step(p, q);
        }
    }
}

/// The largest value within a time window around a moment that only moves forward, over
/// values in time order: a sliding maximum (a deque of the values that may still be the
/// largest, decreasing), each value entering and leaving once. Scanning the whole series at
/// every control step made closing the gripper quadratic in the demonstrated segment's length.
struct WindowMax {
    /// `(time, value)` in time order.
    series: Vec<(f64, f64)>,
    /// Half width of the window, s.
    half_width: f64,
    /// The next entry of `series` to enter the window.
    next: usize,
    /// Indices into `series` of the window's candidates, values decreasing.
    candidates: std::collections::VecDeque<usize>,
}

impl WindowMax {
    fn new(series: Vec<(f64, f64)>, half_width: f64) -> Self {
        WindowMax {
            series,
            half_width,
            next: 0,
            candidates: std::collections::VecDeque::new(),
        }
    }

    /// The largest value at times within `half_width` of `t`, 0 if there is none; `t` must
    /// not decrease from one call to the next.
    fn at(&mut self, t: f64) -> f64 {
        while let Some(&(time, value)) = self.series.get(self.next)
            && time - t <= self.half_width
        {
            while self
                .candidates
                .back()
                .is_some_and(|&i| self.series[i].1 <= value)
            {
                self.candidates.pop_back();
            }
            self.candidates.push_back(self.next);
            self.next += 1;
        }
        while self
            .candidates
            .front()
            .is_some_and(|&i| t - self.series[i].0 > self.half_width)
        {
            self.candidates.pop_front();
        }
        self.candidates
            .front()
            .map_or(0.0, |&i| self.series[i].1.max(0.0))
    }
}

/// What the force controller does across its direction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Across {
    /// Nothing: the set point moves along the direction only. A slide's friction and an
    /// insertion's search lie across theirs.
    Free,
    /// Gives way until no force is left across it, so the tool pushes along the direction
    /// alone (a press: its direction is the demonstrated force's). Moving the set point along
    /// a direction that is not quite the surface's or a side's, the impedance spring would
    /// push the tool into it ever harder (2.5 N per mm of drift) and the friction of that push
    /// would add to the force along the direction.
    Yield,
}

/// `v` shortened to at most [`FORCE_SPEED_LIMIT`]: a set-point velocity, m/s.
fn clamped(v: Vector3<f64>) -> Vector3<f64> {
    let norm = v.norm();
    if norm > FORCE_SPEED_LIMIT {
        v * (FORCE_SPEED_LIMIT / norm)
    } else {
        v
    }
}

/// `v` without its share along the unit `normal`.
fn tangential(v: Vector3<f64>, normal: &Vector3<f64>) -> Vector3<f64> {
    v - normal * v.dot(normal)
}

#[cfg(test)]
mod tests {
    use super::WindowMax;

    #[test]
    fn the_sliding_maximum_is_the_largest_value_within_the_window() {
        // Uneven times and values that rise and fall, with repeats.
        let series: Vec<(f64, f64)> = (0..200)
            .map(|i| {
                let time = i as f64 * 0.02 + 0.007 * ((i * 7) % 3) as f64;
                let value = ((i * 37) % 23) as f64 * 0.3 - 1.0;
                (time, value)
            })
            .collect();
        let half_width = 0.1;
        let mut window = WindowMax::new(series.clone(), half_width);
        for k in 0..500 {
            let t = k as f64 * 0.009 - 0.2;
            let expected = series
                .iter()
                .filter(|(time, _)| (time - t).abs() <= half_width)
                .map(|(_, v)| *v)
                .fold(0.0, f64::max);
            assert_eq!(window.at(t), expected, "at {t} s");
        }
    }
}
