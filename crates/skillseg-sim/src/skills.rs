//! How a person performs each skill with the robot in hand: the hand's reference motion and
//! force intent, fed to the physics in [`crate::sim`]. Labels come from what physically happens.

use crate::geometry::Solid;
use crate::motion::{Path, Quintic, min_jerk};
use crate::sim::{Command, GRIPPER_OPEN, Sim};
use crate::tasks::HOLED_BLOCK_HALF_SIZE;
use nalgebra::{UnitQuaternion, Vector2, Vector3};
use rand::RngExt;
use skillseg_core::{GripperState, Skill};
use std::f64::consts::{PI, TAU};

/// The tool pointing straight down, turned by `yaw` about the vertical.
pub(crate) fn tool_down(yaw: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI)
}

/// The tool pointing into a surface with outward `normal`, turned by `yaw`.
pub(crate) fn tool_into(normal: &Vector3<f64>, yaw: f64) -> UnitQuaternion<f64> {
    let align = UnitQuaternion::rotation_between(&Vector3::z(), normal)
        .unwrap_or_else(UnitQuaternion::identity);
    align * tool_down(yaw)
}

/// The yaw (about base z) of the tool's current reference orientation.
fn current_yaw(sim: &Sim) -> f64 {
    let x = sim.reference().rotation * Vector3::x();
    x.y.atan2(x.x)
}

/// A pause of the user's typical length.
pub(crate) fn pause(sim: &mut Sim) {
    let mean = sim.style.pause;
    let t = sim.rng.random_range(0.3..1.7) * mean;
    sim.hold(t);
}

/// A free motion of the hand to `target` with `rotation`, through a lifted via point for long
/// moves and, for less smooth users, an irregular extra via point.
pub(crate) fn move_to(sim: &mut Sim, target: Vector3<f64>, rotation: UnitQuaternion<f64>) {
    let start = sim.reference();
    let distance = (target - start.position).norm();
    let mut points = vec![start.position];
    if distance > 0.06 {
        let lift = sim.rng.random_range(0.02..0.07);
        let mid = (start.position + target) / 2.0;
        let top = start.position.z.max(target.z) + lift;
        let jitter = (1.0 - sim.style.smoothness) * 0.03;
        let dx = sim.rng.random_range(-1.0..1.0) * jitter;
        let dy = sim.rng.random_range(-1.0..1.0) * jitter;
        points.push(Vector3::new(mid.x + dx, mid.y + dy, top));
    }
    points.push(target);
    let speed = (sim.style.speed * sim.rng.random_range(0.7..1.3)).clamp(0.05, 0.4);
    // Short approach moves are slower than long transfers.
    let speed = speed * (distance / 0.15).clamp(0.35, 1.0);
    let path = Path::through(&points, speed.max(0.05), start.rotation, rotation, 0.3);
    sim.follow(&path);
}

/// A free move to `target` with a wrist turn of the user's habitual size around the current
/// orientation.
pub(crate) fn wander_to(sim: &mut Sim, target: Vector3<f64>) {
    let turn = sim.style.wrist_turn;
    let yaw = current_yaw(sim) + sim.rng.random_range(-turn..turn);
    let tilt_axis = Vector3::new(
        sim.rng.random_range(-1.0..1.0),
        sim.rng.random_range(-1.0..1.0),
        0.0,
    );
    let tilt = UnitQuaternion::from_scaled_axis(tilt_axis * (turn * 0.15));
    move_to(sim, target, tilt * tool_down(yaw));
}

/// Runs a quintic from the current reference to `to`, arriving with velocity `v1`, keeping
/// the orientation.
fn glide(sim: &mut Sim, to: Vector3<f64>, v1: Vector3<f64>, duration: f64) {
    let start = sim.reference();
    let segment = Quintic::new(start.position, Vector3::zeros(), to, v1, duration);
    let rotation = start.rotation;
    sim.run(duration, |t, _| Command::at(segment.at(t), rotation));
}

/// How far below the surface the hand aims so that its stiffness produces `force`.
fn depth_for(sim: &Sim, force: f64) -> f64 {
    force / sim.style.hand_stiffness
}

/// Parameters of one contact with a surface.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Surface {
    /// A point on the surface, base frame.
    pub point: Vector3<f64>,
    /// Outward unit normal.
    pub normal: Vector3<f64>,
    /// Kinetic friction coefficient (recorded with the interaction).
    pub mu: f64,
}

/// Where the TCP is when the tool's lowest point touches `surface` at its point.
fn touch_point(sim: &Sim, surface: &Surface) -> Vector3<f64> {
    surface.point + surface.normal * sim.tool_extension()
}

/// Brings the tool from free space into contact and loads it to `force` over `rise` seconds.
/// Returns the TCP touch point.
fn make_contact(sim: &mut Sim, surface: &Surface, force: f64, rise: f64, contact_speed: f64) {
    let touch = touch_point(sim, surface);
    let n = surface.normal;
    // Human estimate of where the surface is: a millimetre or two off.
    let guess = sim.rng.random_range(-0.0015..0.0015);
    let near = touch + n * (0.004 + guess);
    let approach_time = ((sim.reference().position - near).norm() / 0.04).max(0.3);
    glide(sim, near, -n * contact_speed, approach_time);
    let start = sim.reference().position;
    let depth = depth_for(sim, force);
    let target = touch - n * (depth - guess);
    let segment = Quintic::new(start, -n * contact_speed, target, Vector3::zeros(), rise);
    let rotation = sim.reference().rotation;
    sim.run(rise, |t, _| Command::at(segment.at(t), rotation));
}

/// Unloads over `fall` seconds (the hand eases back to where the surface is), then lifts off
/// by `lift` along the normal without hurry.
fn break_contact(sim: &mut Sim, normal: Vector3<f64>, force: f64, lift: f64, fall: f64) {
    let unloaded = sim.reference().position + normal * (depth_for(sim, force) + 0.001);
    glide(sim, unloaded, Vector3::zeros(), fall);
    let lift_time = sim.rng.random_range(0.4..0.8) * sim.style.care.sqrt();
    glide(sim, unloaded + normal * lift, Vector3::zeros(), lift_time);
}

/// Holds a pressing force for `duration` with the slow force fluctuation of a human arm.
fn hold_force(sim: &mut Sim, normal: &Vector3<f64>, duration: f64, fluctuation: f64) {
    let base = sim.reference();
    let f = sim.rng.random_range(0.5..1.5);
    let phase = sim.rng.random_range(0.0..TAU);
    let amp = fluctuation / sim.style.hand_stiffness;
    let n = *normal;
    sim.run(duration, |t, _| {
        let wave = (TAU * f * t + phase).sin() * min_jerk(t / 0.3);
        Command::at(base.position - n * (amp * wave), base.rotation)
    });
}

/// Rise time of a deliberate force ramp for this user, s.
fn ramp_time(sim: &mut Sim, low: f64, high: f64) -> f64 {
    (sim.rng.random_range(low..high) * sim.style.care).clamp(0.05, 2.0)
}

/// A nominal pressing force of this user in this setup (bench: within the 5-45 N press range).
pub(crate) fn press_force(sim: &mut Sim) -> f64 {
    sim.tuning().press.draw(&mut sim.rng, sim.style.force)
}

/// `press`: approach, load over ~0.3-2 s, hold, unload, lift off. With `release` the gripper
/// opens while still pressing (press-then-place): the contact ends because the fingers let go.
pub(crate) fn press(sim: &mut Sim, surface: &Surface, force: f64, release: bool) {
    let rotation = tool_into(&surface.normal, current_yaw(sim));
    let above = touch_point(sim, surface) + surface.normal * sim.rng.random_range(0.025..0.05);
    move_to(sim, above, rotation);
    sim.rest(0.1, 0.4);
    sim.begin(Skill::Press, surface.mu);
    let rise = ramp_time(sim, 0.3, 0.9);
    let speed = sim.rng.random_range(0.004..0.015);
    make_contact(sim, surface, force, rise, speed);
    let hold = sim.rng.random_range(0.3..1.4);
    hold_force(sim, &surface.normal, hold, force * 0.08);
    if release {
        release_in_contact(sim, surface.normal);
    } else {
        let fall = ramp_time(sim, 0.2, 0.7);
        let lift = sim.rng.random_range(0.02..0.05);
        break_contact(sim, surface.normal, force, lift, fall);
        sim.end();
    }
}

/// Opens the gripper while the tool is loaded: the person starts to ease off as they press the
/// button; the interaction ends when the fingers start to move (the gripper skill takes over).
pub(crate) fn release_in_contact(sim: &mut Sim, normal: Vector3<f64>) {
    sim.open_gripper(GRIPPER_OPEN);
    let start = sim.reference();
    let ease = sim.rng.random_range(0.25..0.5);
    let lift = sim.rng.random_range(0.03..0.06);
    let segment = Quintic::new(
        start.position,
        Vector3::zeros(),
        start.position + normal * lift,
        Vector3::zeros(),
        ease + 0.6,
    );
    let rotation = start.rotation;
    let mut elapsed = 0.0;
    elapsed += sim.run_until(
        2.0,
        |t, _| Command::at(segment.at(t), rotation),
        |s| s.gripper_state() == GripperState::Moving,
    );
    sim.end();
    let offset = elapsed;
    let done = sim.run_until(
        3.0,
        |t, _| Command::at(segment.at(t + offset), rotation),
        |s| s.gripper_state() != GripperState::Moving,
    );
    let rest = (ease + 0.6 - offset - done).max(0.0);
    let offset = offset + done;
    sim.run(rest, |t, _| Command::at(segment.at(t + offset), rotation));
}

/// `slide`: load to a moderate force, travel `length` along `direction` (tangent to the
/// surface, possibly curving), unload.
pub(crate) fn slide(
    sim: &mut Sim,
    surface: &Surface,
    direction: Vector3<f64>,
    length: f64,
    force: f64,
) {
    load_for_slide(sim, surface, force, (0.2, 0.6));
    let n = surface.normal;
    let along = (direction - n * n.dot(&direction)).normalize();
    let side = n.cross(&along);
    let curve = sim.rng.random_range(-0.1..0.1) * length;
    let peak = sim.rng.random_range(0.03..0.12) * (sim.style.speed / 0.2);
    let duration = (1.875 * length / peak.clamp(0.02, 0.2)).max(0.8);
    let base = sim.reference();
    let f = sim.rng.random_range(0.5..1.2);
    let wave_amp = force * 0.1 / sim.style.hand_stiffness;
    sim.run(duration, |t, _| {
        let s = min_jerk(t / duration);
        let bend = (s * PI).sin() * curve;
        let wave = (TAU * f * t).sin() * wave_amp;
        Command::at(
            base.position + along * (s * length) + side * bend - n * wave,
            base.rotation,
        )
    });
    unload_slide(sim, n, force, (0.15, 0.5));
}

/// Approaches `surface` above its point, begins a `slide` and loads it to `force` with a rise
/// time drawn from `rise` (scaled by the user's care).
fn load_for_slide(sim: &mut Sim, surface: &Surface, force: f64, rise: (f64, f64)) {
    let rotation = tool_into(&surface.normal, current_yaw(sim));
    let above = touch_point(sim, surface) + surface.normal * sim.rng.random_range(0.02..0.04);
    move_to(sim, above, rotation);
    sim.rest(0.1, 0.3);
    sim.begin(Skill::Slide, surface.mu);
    let rise = ramp_time(sim, rise.0, rise.1);
    let speed = sim.rng.random_range(0.005..0.02);
    make_contact(sim, surface, force, rise, speed);
    sim.rest(0.1, 0.4);
}

/// Ends a slide: a short rest, unloading over a time drawn from `fall`, lift-off along `n`.
fn unload_slide(sim: &mut Sim, n: Vector3<f64>, force: f64, fall: (f64, f64)) {
    sim.rest(0.05, 0.3);
    let fall = ramp_time(sim, fall.0, fall.1);
    let lift = sim.rng.random_range(0.02..0.04);
    break_contact(sim, n, force, lift, fall);
    sim.end();
}

/// Where and how long to wipe a flat face.
#[derive(Clone, Copy, Debug)]
pub(crate) struct WipeArea {
    /// The face: its centre, normal and friction.
    pub surface: Surface,
    /// Two unit vectors spanning the face.
    pub axes: [Vector3<f64>; 2],
    /// How far from the centre the tool may go, m.
    pub reach: f64,
    /// How long the wipe lasts, s.
    pub seconds: f64,
}

/// `slide` as a long wipe (the surface family): load the face with `force`, then circle
/// around its centre or stroke back and forth across it for `area.seconds`, spiralling out
/// from and back into the centre so the motion starts and ends at rest; unload.
pub(crate) fn wipe(sim: &mut Sim, area: &WipeArea, force: f64) {
    let n = area.surface.normal;
    load_for_slide(sim, &area.surface, force, (0.3, 0.8));
    let [u, v] = area.axes;
    let radius = area.reach * sim.rng.random_range(0.5..1.0);
    let speed = (sim.rng.random_range(0.06..0.18) * (sim.style.speed / 0.2)).clamp(0.03, 0.3);
    let omega = speed / radius.max(0.01);
    let phase = sim.rng.random_range(0.0..TAU);
    let spin = if sim.rng.random_bool(0.5) { 1.0 } else { -1.0 };
    let circular = sim.rng.random_bool(0.55);
    let stroke = u * phase.cos() + v * phase.sin();
    let f = sim.rng.random_range(0.3..1.0);
    let wave_amp = force * 0.12 / sim.style.hand_stiffness;
    let seconds = area.seconds;
    let ramp = 1.0_f64.min(seconds / 4.0);
    let base = sim.reference();
    sim.run(seconds, |t, _| {
        let envelope = min_jerk(t / ramp) * min_jerk((seconds - t) / ramp);
        let offset = if circular {
            let a = phase + spin * omega * t;
            (u * a.cos() + v * a.sin()) * (radius * envelope)
        } else {
            stroke * (radius * envelope * (omega * t).sin())
        };
        let wave = (TAU * f * t).sin() * wave_amp;
        Command::at(base.position + offset - n * wave, base.rotation)
    });
    unload_slide(sim, n, force, (0.2, 0.6));
}

/// Point and outward normal on the outline of a rounded rectangle (half extents `half`,
/// corner radius `radius`) at arc length `s` from the middle of its +x side, counter-clockwise.
fn outline_point(half: Vector2<f64>, radius: f64, s: f64) -> (Vector2<f64>, Vector2<f64>) {
    let sides = [half.y * 2.0, half.x * 2.0, half.y * 2.0, half.x * 2.0];
    let arc = radius * PI / 2.0;
    let perimeter: f64 = sides.iter().sum::<f64>() + 4.0 * arc;
    let mut rest = (s + half.y).rem_euclid(perimeter.max(1e-9));
    let corners = [
        Vector2::new(half.x, half.y),
        Vector2::new(-half.x, half.y),
        Vector2::new(-half.x, -half.y),
        Vector2::new(half.x, -half.y),
    ];
    for (i, side) in sides.iter().enumerate() {
        let angle0 = i as f64 * PI / 2.0;
        let dir = Vector2::new(-(angle0.sin()), angle0.cos());
        let normal = Vector2::new(angle0.cos(), angle0.sin());
        if rest <= *side {
            let start = corners[(i + 3) % 4];
            return (start + normal * radius + dir * rest, normal);
        }
        rest -= side;
        if rest <= arc {
            let a = angle0 + rest / radius.max(1e-9);
            let normal = Vector2::new(a.cos(), a.sin());
            return (corners[i] + normal * radius, normal);
        }
        rest -= arc;
    }
    (Vector2::new(half.x + radius, 0.0), Vector2::new(1.0, 0.0))
}

/// The outline of a vertical prism at the height the contour is followed (`center.z`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Outline {
    pub center: Vector3<f64>,
    pub yaw: f64,
    pub half: Vector2<f64>,
    pub radius: f64,
    /// Friction of its side (recorded with the interaction).
    pub mu: f64,
    /// How far the prism's top is above the contour height.
    pub height: f64,
}

/// `contour`: bring the fingertip against the side of a cylinder or a rounded box edge,
/// follow the outline with lateral force for `length` of arc, the tool turning with it; to
/// wipe a curved surface for about `wipe_seconds`, sweep back and forth along that arc.
pub(crate) fn contour(
    sim: &mut Sim,
    outline: &Outline,
    start: f64,
    length: f64,
    force: f64,
    wipe_seconds: Option<f64>,
) {
    let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), outline.yaw);
    let at = |s: f64| {
        let (p, n) = outline_point(outline.half, outline.radius, s);
        let p = outline.center + turn * Vector3::new(p.x, p.y, 0.0);
        let n = turn * Vector3::new(n.x, n.y, 0.0);
        (p, n)
    };
    let (p0, n0) = at(start);
    let yaw_of = |n: &Vector3<f64>| n.y.atan2(n.x) + PI / 2.0;
    let yaw_offset = sim.rng.random_range(-0.3..0.3);
    let reach = crate::sim::FINGERTIP_REACH;
    let rotation = tool_down(yaw_of(&n0) + yaw_offset);
    let above = p0 + n0 * (reach + 0.03) + Vector3::z() * 0.04;
    move_to(sim, above, rotation);
    glide(sim, p0 + n0 * (reach + 0.03), Vector3::zeros(), 0.6);
    sim.begin(Skill::Contour, outline.mu);
    let depth = depth_for(sim, force);
    let speed = sim.rng.random_range(0.005..0.02);
    // Lateral contact: the fingertip's side touches, so the "extension" is its radius.
    let near = p0 + n0 * (reach + 0.003);
    glide(sim, near, -n0 * speed, 0.6);
    let rise = ramp_time(sim, 0.2, 0.6);
    let from = sim.reference().position;
    let seg = Quintic::new(
        from,
        -n0 * speed,
        p0 + n0 * (reach - depth),
        Vector3::zeros(),
        rise,
    );
    sim.run(rise, |t, _| Command::at(seg.at(t), rotation));
    // Follow the outline by feel: the hand leads the fingertip along the outline, but never
    // more than a friction-overcoming distance ahead of where the fingertip actually is.
    let peak = sim.rng.random_range(0.03..0.1) * (sim.style.speed / 0.2);
    let duration = (1.875 * length / peak.clamp(0.02, 0.12)).max(1.0);
    let max_lead = outline.mu * 1.4 * depth + 0.005;
    let z = sim.reference().position.z;
    let progress = std::cell::Cell::new(start);
    let sweeps = wipe_seconds.map_or(1, |seconds| {
        ((seconds / duration).round() as u32).clamp(2, 8)
    });
    // Each sweep follows the outline from where the fingertip is, alternating direction.
    let began = sim.time();
    for sweep in 0..sweeps {
        if wipe_seconds.is_some_and(|seconds| sweep > 0 && sim.time() - began >= seconds) {
            break;
        }
        let direction = if sweep % 2 == 0 { 1.0 } else { -1.0 };
        let from = progress.get();
        let end = from + direction * length;
        sim.run_until(
            duration * 2.0 + 2.0,
            |t, s| {
                let x = s.tcp_position();
                // Where along the outline the fingertip is: search near the last estimate.
                let last = progress.get();
                let mut best = (f64::INFINITY, last);
                for i in -10..=30 {
                    let arc = last + f64::from(i) * 0.001 * direction;
                    let (p, n) = at(arc);
                    let d = (p + n * reach - x).xy().norm();
                    if d < best.0 {
                        best = (d, arc);
                    }
                }
                progress.set(best.1);
                let planned = from + direction * length * min_jerk(t / duration);
                let led = if direction > 0.0 {
                    planned.min(best.1 + max_lead)
                } else {
                    planned.max(best.1 - max_lead)
                };
                let (p, n) = at(led);
                let mut target = p + n * (reach - depth);
                target.z = z;
                Command::at(target, tool_down(yaw_of(&n) + yaw_offset))
            },
            |_| {
                if direction > 0.0 {
                    progress.get() >= end - 0.002
                } else {
                    progress.get() <= end + 0.002
                }
            },
        );
    }
    let normal_at = |p: &Vector3<f64>| {
        let local = turn.inverse() * (p - outline.center);
        let (_, g) = crate::geometry::rounded_rect(local.xy(), outline.half, outline.radius);
        turn * Vector3::new(g.x, g.y, 0.0)
    };
    let n1 = normal_at(&sim.tcp_position());
    let fall = ramp_time(sim, 0.15, 0.5);
    let away = sim.rng.random_range(0.02..0.04);
    break_contact(sim, n1, force, away, fall);
    sim.end();
    // Rise clear of the object before moving on.
    let clear = sim.reference().position + Vector3::z() * (outline.height + 0.03);
    let rise = sim.rng.random_range(0.5..0.9);
    glide(sim, clear, Vector3::zeros(), rise);
}

/// How the user looks for a hole.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Search {
    /// Touch down off-centre and spiral until the peg drops in.
    Spiral,
    /// Tilt the peg, land its leading edge inside the rim, then rotate it upright.
    Tilt,
    /// Land on the part's face beside the mouth and slide along it under load, rotating into
    /// alignment, until the peg drops in: how a part is guided along its mating face (and how
    /// position-controlled arms search, e.g. the HIRO snap assemblies), slow and straight.
    Slide,
}

/// A hole to insert a held peg into.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Hole {
    /// Centre of the hole's mouth.
    pub top: Vector3<f64>,
    pub radius: f64,
    pub depth: f64,
    pub mu: f64,
}

/// Runs up to `max` seconds with the hand steering the tool's lowest point to `plan(t)`
/// (target point, orientation). Laterally the hand adds integral action, as a person leans
/// into the motion until friction gives way; vertically it aims where the plan says.
fn steer_tip(
    sim: &mut Sim,
    max: f64,
    ext: f64,
    mut plan: impl FnMut(f64) -> (Vector3<f64>, UnitQuaternion<f64>),
    stop: impl FnMut(&Sim) -> bool,
) -> f64 {
    // Start from where the hand already is, so the reference never jumps.
    let (first, rotation) = plan(0.0);
    let current = sim.reference().position + rotation * Vector3::z() * ext;
    let mut integral = current - first;
    integral.z = 0.0;
    let mut last = 0.0;
    sim.run_until(
        max,
        |t, s| {
            let (desired, rotation) = plan(t);
            let down = rotation * Vector3::z();
            let tip = s.tcp_position() + down * ext;
            let mut error = desired - tip;
            error.z = 0.0;
            integral += error * (4.0 * (t - last));
            last = t;
            if integral.norm() > 0.01 {
                integral *= 0.01 / integral.norm();
            }
            Command::at(desired + integral - down * ext, rotation)
        },
        stop,
    )
}

/// Starts `peg_in_hole`: from above `point`, touches the peg down on the face around the hole
/// there, held at `rotation`, and presses with `force`.
fn land_peg(
    sim: &mut Sim,
    point: Vector3<f64>,
    rotation: UnitQuaternion<f64>,
    ext: f64,
    mu: f64,
    force: f64,
) {
    let above = point + Vector3::z() * 0.03 - rotation * Vector3::z() * ext;
    move_to(sim, above, rotation);
    sim.begin(Skill::PegInHole, mu);
    let surface = Surface {
        point,
        normal: Vector3::z(),
        mu,
    };
    let speed = sim.rng.random_range(0.005..0.015);
    let rise = ramp_time(sim, 0.2, 0.5);
    make_contact(sim, &surface, force, rise, speed);
}

/// `peg_in_hole` with the held peg: search, insert (possibly jamming and wiggling free), then
/// pull out, or let go of it in the hole (`release`).
pub(crate) fn peg_in_hole(sim: &mut Sim, hole: &Hole, search: Search, release: bool) {
    let ext = sim.tool_extension();
    let yaw = current_yaw(sim);
    let upright = tool_down(yaw);
    let azimuth = sim.rng.random_range(0.0..TAU);
    let u = Vector3::new(azimuth.cos(), azimuth.sin(), 0.0);
    let force = sim.tuning().peg_search.draw(&mut sim.rng, sim.style.force);
    let depth = depth_for(sim, force);
    let top = hole.top;
    let radius = hole.radius;
    let inside = move |s: &Sim| {
        let tip = s.tcp_position() - Vector3::z() * ext;
        (tip - top).xy().norm() < radius && tip.z < top.z - 0.002
    };
    // Where the user believes the hole is: within a millimetre.
    let belief = top
        + Vector3::new(
            sim.rng.random_range(-0.0008..0.0008),
            sim.rng.random_range(-0.0008..0.0008),
            0.0,
        );
    match search {
        Search::Spiral => {
            let miss = sim.rng.random_range(0.0015..0.004);
            let first = belief + u * miss;
            land_peg(sim, first, upright, ext, hole.mu, force);
            let turn_time = sim.rng.random_range(0.8..1.6);
            let shrink = sim.rng.random_range(4.0..8.0);
            steer_tip(
                sim,
                12.0,
                ext,
                |t| {
                    let angle = azimuth + TAU * t / turn_time;
                    let r = miss * (1.0 - 0.9 * (t / shrink).min(1.0));
                    let p = belief + Vector3::new(angle.cos(), angle.sin(), 0.0) * r;
                    (p - Vector3::z() * depth, upright)
                },
                inside,
            );
        }
        Search::Tilt => {
            let tilt = sim.rng.random_range(0.12..0.3);
            let axis = Vector3::z().cross(&u).normalize();
            // Tilted so that the peg's edge on the hole's side (-u) is the lowest point.
            let tilted = UnitQuaternion::from_scaled_axis(axis * tilt) * upright;
            let peg_r = held_peg_radius(sim);
            let land = belief
                + u * (peg_r * tilt.cos() - radius * 0.5)
                + Vector3::z() * (peg_r * tilt.sin());
            land_peg(sim, land, tilted, ext, hole.mu, force * 0.7);
            // Rotate upright about the caught edge while moving over the centre.
            let upright_time = ramp_time(sim, 0.8, 1.8);
            let start = sim.tcp_position() + tilted * Vector3::z() * ext;
            let goal = belief - Vector3::z() * (0.003 + depth);
            steer_tip(
                sim,
                upright_time + 2.0,
                ext,
                |t| {
                    let s = min_jerk(t / upright_time);
                    (start + (goal - start) * s, tilted.slerp(&upright, s))
                },
                |s| inside(s) && s.time() > 0.0,
            );
        }
        Search::Slide => {
            // Flat on the block's face, its near edge 2-15 mm outside the rim (a centre offset
            // alone would let a wide peg overhang the mouth and drop in at once, unloaded),
            // its centre on the block.
            let peg_r = held_peg_radius(sim);
            let offset = (radius + peg_r + sim.rng.random_range(0.002..0.015))
                .min(HOLED_BLOCK_HALF_SIZE - 0.002);
            let tilt = sim.rng.random_range(0.0..0.2);
            let axis = Vector3::z().cross(&u).normalize();
            let tilted = UnitQuaternion::from_scaled_axis(axis * tilt) * upright;
            let land = belief + u * offset;
            land_peg(sim, land, tilted, ext, hole.mu, force);
            let slide_speed = sim.rng.random_range(0.002..0.008);
            let slide_time = offset / slide_speed;
            steer_tip(
                sim,
                slide_time + 3.0,
                ext,
                |t| {
                    let s = (t / slide_time).min(1.0);
                    let p = land + (belief - land) * s;
                    (
                        p - Vector3::z() * depth,
                        tilted.slerp(&upright, min_jerk(s)),
                    )
                },
                inside,
            );
        }
    }
    let lift = if sim.latch.is_some() {
        snap_home(sim, hole, upright)
    } else {
        push_home(sim, hole, belief, ext, upright)
    };
    sim.rest(0.2, 0.8);
    if release {
        release_in_contact(sim, Vector3::z());
        return;
    }
    // Pull out straight up past the rim, then a little further.
    let out = sim.reference().position + Vector3::z() * lift;
    let duration = ramp_time(sim, 0.8, 1.6);
    glide(sim, out, Vector3::zeros(), duration);
    sim.end();
}

/// Radius of the peg in the fingers (5 mm if nothing is held).
fn held_peg_radius(sim: &Sim) -> f64 {
    sim.held_object()
        .map(|i| sim.objects[i].size.x / 2.0)
        .unwrap_or(0.005)
}

/// Pushes a peg that has found the hole down to depth, with a small residual tilt that may
/// jam (then the user wiggles it free). Returns how far to lift to pull it out.
fn push_home(
    sim: &mut Sim,
    hole: &Hole,
    belief: Vector3<f64>,
    ext: f64,
    upright: UnitQuaternion<f64>,
) -> f64 {
    let top = hole.top;
    let insert = (hole.depth - 0.003).clamp(0.008, 0.03) * sim.rng.random_range(0.7..1.0);
    let residual = sim.rng.random_range(0.0..0.03) * (1.0 - sim.style.smoothness * 0.5);
    let axis = Vector3::new(
        sim.rng.random_range(-1.0..1.0),
        sim.rng.random_range(-1.0..1.0),
        0.0,
    );
    let axis = if axis.norm() > 1e-6 {
        axis.normalize()
    } else {
        Vector3::x()
    };
    let skewed = UnitQuaternion::from_scaled_axis(axis * residual) * upright;
    // Real insertions take 10-40 N once the peg is in (cf. the recordings in shared/data/real).
    let push = sim.tuning().peg_push.draw(&mut sim.rng, sim.style.force);
    let push_depth = depth_for(sim, push);
    let start_rotation = sim.reference().rotation;
    let start = sim.tcp_position() + start_rotation * Vector3::z() * ext;
    let goal = belief - Vector3::z() * (insert + push_depth);
    let duration = ramp_time(sim, 1.0, 2.5);
    let wiggle_f = sim.rng.random_range(1.5..3.0);
    let wiggle_amp = sim.rng.random_range(0.01..0.03);
    let floor = top.z - insert + 0.0005;
    let mut last_z = f64::INFINITY;
    let mut stalled = 0.0;
    // Relative time until which the user wiggles the wrist to free a jammed peg.
    let wiggle_until = std::cell::Cell::new(0.0);
    let wiggle_time = sim.rng.random_range(0.6..1.4);
    let t_start = sim.time();
    let mut last_t = t_start;
    steer_tip(
        sim,
        duration + 4.0,
        ext,
        |t| {
            let s = min_jerk(t / duration);
            let mut rotation = start_rotation.slerp(&skewed, s);
            let since = t - (wiggle_until.get() - wiggle_time);
            if since > 0.0 && since < wiggle_time {
                // Jammed: wiggle the wrist while keeping the push, fading in and out.
                let envelope = pulse(since, wiggle_time);
                let angle = (TAU * wiggle_f * since).sin() * wiggle_amp * envelope;
                rotation = UnitQuaternion::from_scaled_axis(axis * angle) * rotation;
            }
            (start + (goal - start) * s, rotation)
        },
        |s| {
            let tip_z = s.tcp_position().z - ext;
            let t = s.time();
            if last_z - tip_z < 0.00002 {
                stalled += t - last_t;
            } else {
                stalled = 0.0;
            }
            if stalled > 0.4 && tip_z > floor + 0.002 && t - t_start > wiggle_until.get() {
                wiggle_until.set(t - t_start + wiggle_time);
                stalled = 0.0;
            }
            last_z = tip_z;
            last_t = t;
            // Done once the hand has pushed all the way and the peg is in: it then sits on
            // the hole's floor under the full push.
            tip_z <= floor && t - t_start >= duration
        },
    );
    insert + push_depth + 0.03
}

/// Pushes a peg that has found the hole through its snap fit, as people do with stiff snaps:
/// several slow pushes along the part, easing off and re-grasping in between, each harder
/// than the last, until the catch gives way (10-40 s in all); then seats it on the floor.
/// Returns how far to lift to pull it out.
fn snap_home(sim: &mut Sim, hole: &Hole, upright: UnitQuaternion<f64>) -> f64 {
    let Some((catch_depth, yield_force)) = sim.latch.as_ref().map(|l| (l.depth, l.yield_force))
    else {
        return 0.03;
    };
    let ext = sim.tool_extension();
    let stiffness = sim.style.hand_stiffness;
    let start = sim.reference().position;
    // The hand's aim for an axial force `f` with the tip held at height `z`.
    let aim = move |z: f64, f: f64| Vector3::new(start.x, start.y, z + ext - f / stiffness);
    let catch = hole.top.z - catch_depth;
    let total = sim.rng.random_range(11.0..34.0);
    let pushes = sim.rng.random_range(2..=5u32);
    let cycle = total / f64::from(pushes);
    // Rotate the part into alignment, slowly and under load, as the first push starts.
    let align = sim.reference().rotation;
    let align_time = sim.rng.random_range(3.0..9.0);
    let first = (cycle * sim.rng.random_range(0.25..0.4)).max(align_time);
    let target = aim(catch, yield_force * 0.3);
    let segment = Quintic::new(start, Vector3::zeros(), target, Vector3::zeros(), first);
    sim.run(first, |t, _| {
        Command::at(
            segment.at(t),
            align.slerp(&upright, min_jerk(t / align_time)),
        )
    });
    let mut level = yield_force * 0.3;
    let mut push = 0;
    while !sim.latch_passed() && push < pushes + 4 {
        let final_push = push + 1 >= pushes;
        level = if final_push {
            level.max(yield_force) * sim.rng.random_range(1.05..1.15)
        } else {
            let share = f64::from(push) / f64::from((pushes - 1).max(1));
            yield_force * (0.55 + 0.3 * share) * sim.rng.random_range(0.9..1.0)
        };
        let rise = cycle * sim.rng.random_range(0.25..0.4);
        let from = sim.reference().position;
        let segment = Quintic::new(
            from,
            Vector3::zeros(),
            aim(catch, level),
            Vector3::zeros(),
            rise,
        );
        let rotation = sim.reference().rotation;
        sim.run_until(
            rise,
            |t, _| Command::at(segment.at(t), rotation),
            Sim::latch_passed,
        );
        if sim.latch_passed() {
            break;
        }
        let hold = cycle * sim.rng.random_range(0.25..0.4);
        hold_force(sim, &Vector3::z(), hold, level * 0.06);
        if sim.latch_passed() {
            break;
        }
        // Ease off and re-grasp: the force drops to a few newtons, the part stays in contact.
        let low = sim.rng.random_range(1.0..4.0);
        let ease = cycle * sim.rng.random_range(0.1..0.2);
        glide(sim, aim(catch, low), Vector3::zeros(), ease);
        let loosened = sim.rng.random_range(0.6..0.9);
        sim.set_hand_firmness(loosened);
        sim.rest(0.3, 1.0);
        sim.set_hand_firmness(1.0);
        push += 1;
    }
    // Felt the snap: ease to a seating force on the floor and hold the part home, some
    // teachers lightly and briefly, others firmly for several seconds to be sure it is seated.
    sim.rest(0.15, 0.3);
    let seat = if sim.rng.random_bool(0.5) {
        sim.tuning().peg_push.draw(&mut sim.rng, sim.style.force)
    } else {
        yield_force * sim.rng.random_range(0.5..0.9)
    };
    let floor = hole.top.z - hole.depth;
    let settle = ramp_time(sim, 0.4, 0.9);
    glide(sim, aim(floor, seat), Vector3::zeros(), settle);
    let hold = sim.rng.random_range(1.0..10.0);
    hold_force(sim, &Vector3::z(), hold, seat * 0.08);
    hole.depth + seat / stiffness + 0.03
}

/// Ways a person interacts with the robot body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Touch {
    Push,
    Tap,
    Pull,
}

/// Raised-cosine pulse of `width` seconds starting at 0: smooth, non-negative, zero outside.
fn pulse(t: f64, width: f64) -> f64 {
    if t <= 0.0 || t >= width {
        0.0
    } else {
        0.5 - 0.5 * (TAU * t / width).cos()
    }
}

/// `user`: the robot is held still (the holding hand stiffens) while the person's other hand
/// pushes, taps or pulls the gripper body.
pub(crate) fn user_touch(sim: &mut Sim, touch: Touch) {
    let firmness = sim.rng.random_range(3.0..6.0);
    sim.set_hand_firmness(firmness);
    sim.rest(0.4, 0.8);
    let tcp = sim.tcp;
    let side = if sim.rng.random_bool(0.5) { 1.0 } else { -1.0 };
    let (point, direction_local) = match touch {
        Touch::Push | Touch::Tap => (
            Vector3::new(
                0.045 * side,
                sim.rng.random_range(-0.02..0.02),
                sim.rng.random_range(0.04..0.1),
            ),
            Vector3::new(
                -side,
                sim.rng.random_range(-0.4..0.4),
                sim.rng.random_range(-0.3..0.3),
            ),
        ),
        Touch::Pull => (
            Vector3::new(sim.rng.random_range(-0.02..0.02), 0.0, tcp - 0.02),
            Vector3::new(
                sim.rng.random_range(-0.6..0.6),
                sim.rng.random_range(-0.6..0.6),
                1.0,
            ),
        ),
    };
    let rotation = sim.reference().rotation;
    let direction = rotation * direction_local.normalize();
    let magnitude = sim.tuning().user.draw(&mut sim.rng, sim.style.force);
    let base = sim.reference();
    sim.begin(Skill::User, 0.0);
    match touch {
        Touch::Push | Touch::Pull => {
            let rise = ramp_time(sim, 0.2, 0.6);
            let hold = sim.rng.random_range(0.3..1.2);
            let total = 2.0 * rise + hold;
            sim.run(total, |t, _| {
                let level = if t < rise {
                    min_jerk(t / rise)
                } else if t < rise + hold {
                    1.0 + 0.06 * (TAU * 1.3 * t).sin()
                } else {
                    1.0 - min_jerk((t - rise - hold) / rise)
                };
                Command {
                    user_force: Some((point, direction * (magnitude * level))),
                    ..base
                }
            });
        }
        Touch::Tap => {
            let taps = sim.rng.random_range(1..=3);
            for i in 0..taps {
                let width = sim.rng.random_range(0.02..0.06);
                let gap = if i + 1 < taps {
                    sim.rng.random_range(0.15..0.4)
                } else {
                    0.0
                };
                let strength = magnitude * sim.rng.random_range(0.7..1.0);
                sim.run(width + gap, |t, _| Command {
                    user_force: Some((point, direction * (strength * pulse(t, width)))),
                    ..base
                });
            }
        }
    }
    sim.end();
    sim.rest(0.2, 0.5);
    sim.set_hand_firmness(1.0);
}

/// `pick`: move over `object`, descend around it, close the fingers, lift it off.
pub(crate) fn pick(sim: &mut Sim, object: usize) {
    if sim.gripper_state() != GripperState::NoObject {
        return;
    }
    let o = &sim.objects[object];
    let (_, _, object_yaw) = o.rotation.euler_angles();
    let bottom = o.center.z - o.size.z / 2.0;
    let grasp_height = (o.size.z * sim.rng.random_range(0.5..0.8)).max(0.008);
    let yaw = object_yaw + PI / 2.0;
    let xy = o.center;
    let grasp = Vector3::new(xy.x, xy.y, bottom + grasp_height);
    let above = grasp + Vector3::z() * (o.size.z - grasp_height + sim.rng.random_range(0.03..0.06));
    move_to(sim, above, tool_down(yaw));
    let descent = sim.rng.random_range(0.6..1.2);
    glide(sim, grasp, Vector3::zeros(), descent);
    sim.rest(0.15, 0.4);
    sim.close_gripper(Some(object));
    sim.wait_gripper(4.0);
    sim.rest(0.1, 0.3);
    let lift = grasp + Vector3::z() * sim.rng.random_range(0.04..0.08);
    let lift_time = sim.rng.random_range(0.6..1.1);
    glide(sim, lift, Vector3::zeros(), lift_time);
}

/// `place`: carry the held object over `spot` (a point on the supporting surface), set it
/// down gently, open the fingers, retreat.
pub(crate) fn place(sim: &mut Sim, spot: Vector3<f64>) {
    if sim.gripper_state() != GripperState::Holding {
        return;
    }
    let ext = sim.tool_extension();
    let rotation = tool_down(current_yaw(sim));
    // Put it down on whatever is there (the table, or a block an object was taken from).
    let spot = Vector3::new(spot.x, spot.y, sim.support_height(spot));
    let down = spot + Vector3::z() * (ext + 0.0005);
    let hover = sim.rng.random_range(0.03..0.06);
    move_to(sim, down + Vector3::z() * hover, rotation);
    let descent = sim.rng.random_range(0.6..1.2);
    glide(sim, down + Vector3::z() * 0.01, Vector3::zeros(), descent);
    // Setting down gently: creep the last centimetre and aim a little below the surface so
    // the table takes the weight.
    let settle = down - Vector3::z() * sim.rng.random_range(0.0005..0.002);
    let creep = sim.rng.random_range(0.6..1.1) * sim.style.care.sqrt();
    glide(sim, settle, Vector3::zeros(), creep);
    sim.rest(0.15, 0.4);
    let width = sim.rng.random_range(0.065..GRIPPER_OPEN);
    sim.open_gripper(width);
    sim.wait_gripper(4.0);
    sim.rest(0.1, 0.3);
    let up = sim.reference().position + Vector3::z() * sim.rng.random_range(0.05..0.09);
    let duration = sim.rng.random_range(0.6..1.0);
    glide(sim, up, Vector3::zeros(), duration);
}

/// `close_gripper` without an object, robot held still.
pub(crate) fn close_empty(sim: &mut Sim) {
    sim.close_gripper(None);
    sim.wait_gripper(4.0);
}

/// `open_gripper` without an object, robot held still.
pub(crate) fn open_empty(sim: &mut Sim) {
    sim.open_gripper(GRIPPER_OPEN);
    sim.wait_gripper(4.0);
}

/// Closes the empty fingers while lowering them onto `surface`, so the press begins before
/// the fingers have stopped (Table 3, subject 3: `close_gripper, press, open_gripper`).
pub(crate) fn close_onto_and_press(
    sim: &mut Sim,
    surface: &Surface,
    object_width: f64,
    force: f64,
) {
    let rotation = tool_into(&surface.normal, current_yaw(sim));
    let touch = surface.point + surface.normal * crate::sim::FINGERTIP_REACH;
    move_to(sim, touch + surface.normal * 0.012, rotation);
    sim.rest(0.2, 0.4);
    sim.close_gripper(None);
    sim.begin(Skill::Press, surface.mu);
    let hover = sim.reference();
    sim.run_until(
        3.0,
        |_, _| hover,
        |s| s.gripper_width() < object_width - 0.014,
    );
    let rise = ramp_time(sim, 0.3, 0.8);
    let from = sim.reference().position;
    let target = touch - surface.normal * depth_for(sim, force);
    let approach = 0.1;
    let mid = touch + surface.normal * 0.001;
    let a = Quintic::new(
        from,
        Vector3::zeros(),
        mid,
        -surface.normal * 0.03,
        approach,
    );
    sim.run(approach, |t, _| Command::at(a.at(t), rotation));
    let b = Quintic::new(mid, -surface.normal * 0.03, target, Vector3::zeros(), rise);
    sim.run(rise, |t, _| Command::at(b.at(t), rotation));
    let hold = sim.rng.random_range(0.4..1.0);
    hold_force(sim, &surface.normal, hold, force * 0.08);
    release_in_contact(sim, surface.normal);
}

/// The solid a press or slide site is made of, for scenes.
pub(crate) fn top_of(solid: &Solid) -> Option<Vector3<f64>> {
    match solid {
        Solid::Prism { pose, half_z, .. } => {
            Some(pose.translation.vector + pose.rotation * Vector3::z() * *half_z)
        }
        Solid::Holed { frame, .. } => Some(frame.translation.vector),
    }
}
