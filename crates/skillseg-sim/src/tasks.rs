//! Scenes and scripts of the recordings: skill batches (§3.1), the stamping and assembly tasks
//! of the user study (§4.2, Table 3) and random skill sequences.

use crate::family::SetupFamily;
use crate::geometry::{Material, Shape, Solid};
use crate::params::{SimError, TaskKind};
use crate::sim::{Latch, Object, ObjectShape, Sim};
use crate::skills::{
    self, Hole, Outline, Search, Surface, Touch, WipeArea, close_empty, contour, open_empty, pause,
    pick, place, press, press_force, slide, tool_down, user_touch, wander_to, wipe,
};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector2, Vector3};
use rand::RngExt;
use serde::{Deserialize, Serialize};
use skillseg_core::{GripperState, Skill};

/// Home pose of the tool centre point, above the middle of the table.
fn home() -> Vector3<f64> {
    Vector3::new(0.45, 0.0, 0.32)
}

/// The wooden table top at z = 0.
fn table(sim: &mut Sim) {
    let mu = sim.rng.random_range(0.3..0.5);
    sim.fixed.push(Shape {
        solid: Solid::cuboid(
            Vector3::new(0.5, 0.0, -0.025),
            UnitQuaternion::identity(),
            Vector3::new(1.2, 1.2, 0.05),
        ),
        material: Material::new(3e6, mu, 1.3),
    });
}

/// A box on the table (or tilted, as a ramp); returns its index in `sim.fixed`.
fn add_block(
    sim: &mut Sim,
    center_xy: Vector2<f64>,
    size: Vector3<f64>,
    tilt: f64,
    material: Material,
) -> usize {
    let yaw = sim.rng.random_range(-0.15..0.15);
    let rotation = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), tilt);
    // Sink tilted boxes so that their low edge rests in the table.
    let lift = size.z / 2.0 + (size.y / 2.0) * tilt.abs().sin() * 0.5;
    sim.fixed.push(Shape {
        solid: Solid::cuboid(Vector3::new(center_xy.x, center_xy.y, lift), rotation, size),
        material,
    });
    sim.fixed.len() - 1
}

/// A random point on the top face of fixed box `index` (within `margin` of its edges) and the
/// face's normal.
fn top_surface(sim: &mut Sim, index: usize, margin: f64) -> Surface {
    let shape = &sim.fixed[index];
    let mu = shape.material.mu_kinetic;
    let Solid::Prism {
        pose,
        half_xy,
        half_z,
        ..
    } = shape.solid
    else {
        return Surface {
            point: skills::top_of(&shape.solid).unwrap_or_else(Vector3::zeros),
            normal: Vector3::z(),
            mu,
        };
    };
    let u = (half_xy.x - margin).max(0.0);
    let v = (half_xy.y - margin).max(0.0);
    let local = Vector3::new(
        sim.rng.random_range(-1.0..=1.0) * u,
        sim.rng.random_range(-1.0..=1.0) * v,
        half_z,
    );
    Surface {
        point: pose.transform_point(&local.into()).coords,
        normal: pose.rotation * Vector3::z(),
        mu,
    }
}

/// A random point on the side of fixed box `index` facing the robot (a wall) and its normal.
fn side_surface(sim: &mut Sim, index: usize) -> Surface {
    let shape = &sim.fixed[index];
    let mu = shape.material.mu_kinetic;
    let Solid::Prism {
        pose,
        half_xy,
        half_z,
        ..
    } = shape.solid
    else {
        return top_surface(sim, index, 0.0);
    };
    let local = Vector3::new(
        -half_xy.x,
        sim.rng.random_range(-0.5..0.5) * half_xy.y,
        sim.rng.random_range(0.0..0.4) * half_z,
    );
    Surface {
        point: pose.transform_point(&local.into()).coords,
        normal: pose.rotation * -Vector3::x(),
        mu,
    }
}

/// A movable object lying on the table at `xy`.
fn add_object(
    sim: &mut Sim,
    xy: Vector2<f64>,
    size: Vector3<f64>,
    shape: ObjectShape,
    mass: f64,
    material: Material,
) -> usize {
    let yaw = sim.rng.random_range(-0.5..0.5);
    sim.objects.push(Object {
        mass,
        size,
        shape,
        material,
        center: Vector3::new(xy.x, xy.y, size.z / 2.0),
        rotation: UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
        between_fingers: false,
    });
    sim.objects.len() - 1
}

fn free_point(sim: &mut Sim) -> Vector3<f64> {
    Vector3::new(
        sim.rng.random_range(0.3..0.65),
        sim.rng.random_range(-0.25..0.25),
        sim.rng.random_range(0.15..0.3),
    )
}

/// A free move somewhere and a pause: the separation between repetitions.
fn free_motion(sim: &mut Sim) {
    let target = free_point(sim);
    wander_to(sim, target);
    pause(sim);
}

/// Press and slide sites of batch and random scenes: a block, a ramp and a wall.
struct Sites {
    block: usize,
    ramp: usize,
    wall: usize,
}

fn add_sites(sim: &mut Sim) -> Sites {
    let mu = sim.rng.random_range(0.25..0.6);
    let block = add_block(
        sim,
        Vector2::new(0.55, -0.15),
        Vector3::new(0.2, 0.16, 0.04),
        0.0,
        Material::new(2e6, mu, 1.25),
    );
    let tilt = sim.rng.random_range(0.17..0.44);
    let mu = sim.rng.random_range(0.2..0.5);
    let ramp = add_block(
        sim,
        Vector2::new(0.4, 0.18),
        Vector3::new(0.2, 0.16, 0.03),
        tilt,
        Material::new(3e6, mu, 1.3),
    );
    let mu = sim.rng.random_range(0.3..0.6);
    let wall = add_block(
        sim,
        Vector2::new(0.75, -0.05),
        Vector3::new(0.04, 0.25, 0.25),
        0.0,
        Material::new(4e6, mu, 1.2),
    );
    Sites { block, ramp, wall }
}

fn press_anywhere(sim: &mut Sim, sites: &Sites, release: bool) {
    let choice = sim.rng.random_range(0.0..1.0);
    let surface = if choice < 0.55 {
        top_surface(sim, sites.block, 0.04)
    } else if choice < 0.85 || sim.held_object().is_some() {
        top_surface(sim, sites.ramp, 0.04)
    } else {
        side_surface(sim, sites.wall)
    };
    let force = press_force(sim);
    press(sim, &surface, force, release);
}

/// How a slide or contour is taught.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stroking {
    /// One stroke: the task asks to bring something somewhere.
    Once,
    /// As the teacher likes: some scrub back and forth or in circles ([`crate::family::Tuning::scrub`]).
    Free,
}

/// How long a slide or contour wipes, s, or `None` for one stroke: the surface family always
/// wipes; elsewhere a free stroke is a scrub with the family's scrub share.
fn wipe_seconds(sim: &mut Sim, stroking: Stroking) -> Option<f64> {
    let tuning = sim.tuning();
    let (shortest, longest) = match (tuning.wipe_seconds, stroking) {
        (Some(range), _) => range,
        (None, Stroking::Free) if sim.rng.random_bool(tuning.scrub.0) => tuning.scrub.1,
        (None, _) => return None,
    };
    Some(sim.rng.random_range(shortest..longest))
}

fn slide_anywhere(sim: &mut Sim, sites: &Sites, stroking: Stroking) {
    let site = if sim.rng.random_bool(0.65) {
        sites.block
    } else {
        sites.ramp
    };
    let mut surface = top_surface(sim, site, 0.06);
    // Start near one end so the slide stays on the face.
    let Solid::Prism {
        pose,
        half_xy,
        half_z,
        ..
    } = sim.fixed[site].solid
    else {
        return;
    };
    let axis = pose.rotation * Vector3::x();
    let sign = if sim.rng.random_bool(0.5) { 1.0 } else { -1.0 };
    // Stay on the face even with a held object sticking out around the tool.
    let length = sim
        .rng
        .random_range(0.05..(half_xy.x * 2.0 - 0.1).max(0.06));
    let center = pose.translation.vector + pose.rotation * Vector3::new(0.0, 0.0, half_z);
    let lateral = (surface.point - center).dot(&(pose.rotation * Vector3::y()));
    surface.point =
        center - axis * (sign * length / 2.0) + pose.rotation * Vector3::y() * (lateral * 0.5);
    if let Some(seconds) = wipe_seconds(sim, stroking) {
        let force = sim.tuning().slide.draw(&mut sim.rng, sim.style.force);
        // Wipe around the middle of the face, keeping the tool (and anything held) on it.
        let margin = sim.held_object().map_or(0.012, |i| {
            let size = sim.objects[i].size;
            size.x.max(size.y) / 2.0 + 0.008
        });
        let area = WipeArea {
            surface: Surface {
                point: center,
                ..surface
            },
            axes: [axis, pose.rotation * Vector3::y()],
            reach: (half_xy.x.min(half_xy.y) - margin).max(0.015),
            seconds,
        };
        wipe(sim, &area, force);
        return;
    }
    let angle = sim.rng.random_range(-0.15..0.15);
    let direction =
        UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(surface.normal), angle)
            * axis
            * sign;
    let force = sim.tuning().slide.draw(&mut sim.rng, sim.style.force);
    slide(sim, &surface, direction, length, force);
}

/// Cylinders and rounded boxes for contours.
fn add_outlines(sim: &mut Sim) -> Vec<Outline> {
    let mut outlines = Vec::new();
    let specs = [
        (Vector2::new(0.35, -0.2), true),
        (Vector2::new(0.6, 0.28), false),
    ];
    // Wiped curved surfaces are soft-covered (a foam or rubber skin).
    let wiped = sim.tuning().wipe_seconds.is_some();
    for (xy, round) in specs {
        let height = sim.rng.random_range(0.06..0.1);
        let mu = if wiped {
            sim.rng.random_range(0.3..0.6)
        } else {
            sim.rng.random_range(0.2..0.5)
        };
        let stiffness = if wiped {
            sim.rng.random_range(1e5..6e5)
        } else {
            3e6
        };
        let (half, radius) = if round {
            (Vector2::zeros(), sim.rng.random_range(0.03..0.08))
        } else {
            (
                Vector2::new(
                    sim.rng.random_range(0.03..0.06),
                    sim.rng.random_range(0.03..0.06),
                ),
                sim.rng.random_range(0.008..0.025),
            )
        };
        let yaw = sim.rng.random_range(-0.5..0.5);
        sim.fixed.push(Shape {
            solid: Solid::Prism {
                pose: Isometry3::from_parts(
                    Translation3::new(xy.x, xy.y, height / 2.0),
                    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
                ),
                half_xy: half,
                radius,
                half_z: height / 2.0,
            },
            material: Material::new(stiffness, mu, 1.3),
        });
        let level = height * sim.rng.random_range(0.35..0.65);
        outlines.push(Outline {
            center: Vector3::new(xy.x, xy.y, level),
            yaw,
            half,
            radius,
            mu,
            height: height - level,
        });
    }
    outlines
}

fn contour_anywhere(sim: &mut Sim, outlines: &[Outline], stroking: Stroking) {
    let index = sim.rng.random_range(0..outlines.len());
    let outline = outlines[index];
    let start = sim.rng.random_range(0.0..1.0);
    let length = sim.rng.random_range(0.08..0.22);
    let force = sim.tuning().contour.draw(&mut sim.rng, sim.style.force);
    // A wipe of a curved surface sweeps back and forth along the arc for its duration.
    let wipe = wipe_seconds(sim, stroking);
    contour(sim, &outline, start, length, force, wipe);
}

/// Share of the insertions that do not tilt which slide along the part's face into the hole
/// rather than spiral around the mouth.
const SLIDE_SEARCH_SHARE: f64 = 0.35;

/// Half the side of the square block a hole is drilled in, m.
pub(crate) const HOLED_BLOCK_HALF_SIZE: f64 = 0.04;

/// A block with a hole, and the peg that fits it with sub-millimetre clearance.
fn add_hole_and_peg(sim: &mut Sim, peg_xy: Vector2<f64>) -> (Hole, usize) {
    let tuning = sim.tuning();
    let peg_radius = sim
        .rng
        .random_range(tuning.peg_radius.0..tuning.peg_radius.1);
    let clearance = sim
        .rng
        .random_range(tuning.peg_clearance.0..tuning.peg_clearance.1);
    let depth = sim
        .rng
        .random_range(tuning.hole_depth.0..tuning.hole_depth.1);
    let height = depth + 0.01;
    let mu = sim.rng.random_range(0.15..0.4);
    let top = Vector3::new(0.5, 0.05, height);
    sim.fixed.push(Shape {
        solid: Solid::Holed {
            frame: Isometry3::translation(top.x, top.y, top.z),
            half_size: HOLED_BLOCK_HALF_SIZE,
            height,
            radius: peg_radius + clearance,
            depth,
            edge: 0.0005,
        },
        material: Material::new(4e6, mu, 1.3),
    });
    let peg_mass = sim.rng.random_range(tuning.peg_mass.0..tuning.peg_mass.1);
    let peg = add_object(
        sim,
        peg_xy,
        Vector3::new(peg_radius * 2.0, peg_radius * 2.0, 0.06),
        ObjectShape::Peg,
        peg_mass,
        Material::new(2e6, mu, 1.3),
    );
    let hole = Hole {
        top,
        radius: peg_radius + clearance,
        depth,
        mu,
    };
    if let Some((weakest, strongest)) = tuning.snap_yield {
        // The catch sits partway down (above where the fingers would meet the block); it
        // deflects 1-2 mm before it gives way.
        let catch_depth = depth * sim.rng.random_range(0.4..0.7);
        let yield_force = sim.rng.random_range(weakest..strongest);
        let deflection: f64 = sim.rng.random_range(0.001..0.002);
        let stiffness = yield_force / deflection.powf(1.5);
        sim.latch = Some(Latch::new(
            top,
            hole.radius,
            catch_depth,
            Material::new(stiffness, mu, 1.3),
            yield_force,
        ));
    }
    (hole, peg)
}

/// A block of random size and mass (tens of grams to half a kilogram) lying at `xy`.
fn add_block_object(sim: &mut Sim, xy: Vector2<f64>) -> usize {
    let size = Vector3::new(
        sim.rng.random_range(0.04..0.07),
        sim.rng.random_range(0.035..0.06),
        sim.rng.random_range(0.03..0.05),
    );
    let mass = sim.rng.random_range(0.03..0.5) * sim.tuning().mass_scale;
    let mu = sim.rng.random_range(0.3..0.6);
    add_object(
        sim,
        xy,
        size,
        ObjectShape::Block,
        mass,
        Material::new(3e6, mu, 1.25),
    )
}

/// Starts with a soft sponge in the fingers: the compliant tool of the surface family.
fn hold_sponge(sim: &mut Sim) {
    let size = Vector3::new(
        sim.rng.random_range(0.06..0.08),
        sim.rng.random_range(0.045..0.06),
        sim.rng.random_range(0.03..0.045),
    );
    let mass = sim.rng.random_range(0.03..0.1);
    let stiffness = sim.rng.random_range(2e4..1.5e5);
    let sponge = add_object(
        sim,
        Vector2::new(0.2, 0.3),
        size,
        ObjectShape::Block,
        mass,
        Material::new(stiffness, 0.8, 1.2),
    );
    let grasp = size.z * sim.rng.random_range(0.55..0.8);
    sim.start_holding(sponge, grasp);
}

fn start_and_end_rest(sim: &mut Sim) {
    // The first rest starts the script: the scene is set up.
    if sim.scene.is_none() {
        sim.scene = Some(crate::scene::Scene::capture(sim));
    }
    sim.rest(0.5, 1.5);
}

/// Ten repetitions of `skill` separated by free motion (§3.1). Gripper skills need their
/// counterpart in between (a pick batch also places, a close batch also opens).
pub(crate) fn batch(sim: &mut Sim, skill: Skill) {
    table(sim);
    match skill {
        Skill::Press | Skill::Slide => {
            let sites = add_sites(sim);
            if sim.family == SetupFamily::Surface {
                hold_sponge(sim);
            }
            start_and_end_rest(sim);
            for _ in 0..10 {
                if skill == Skill::Press {
                    press_anywhere(sim, &sites, false);
                } else {
                    slide_anywhere(sim, &sites, Stroking::Free);
                }
                free_motion(sim);
            }
        }
        Skill::Contour => {
            let outlines = add_outlines(sim);
            sim.start_closed();
            start_and_end_rest(sim);
            for _ in 0..10 {
                contour_anywhere(sim, &outlines, Stroking::Free);
                free_motion(sim);
            }
        }
        Skill::PegInHole => {
            let (hole, peg) = add_hole_and_peg(sim, Vector2::new(0.3, 0.2));
            let grasp = sim.rng.random_range(0.02..0.035);
            sim.start_holding(peg, grasp);
            start_and_end_rest(sim);
            let least = sim.tuning().min_tilt_share;
            let tilt_share = least + (1.0 - least) * sim.rng.random_range(0.0..1.0);
            for _ in 0..10 {
                let search = if sim.rng.random_bool(tilt_share) {
                    Search::Tilt
                } else if sim.rng.random_bool(SLIDE_SEARCH_SHARE) {
                    Search::Slide
                } else {
                    Search::Spiral
                };
                skills::peg_in_hole(sim, &hole, search, false);
                free_motion(sim);
            }
        }
        Skill::User => {
            start_and_end_rest(sim);
            for i in 0..10 {
                let touch =
                    [Touch::Push, Touch::Tap, Touch::Pull][(i + sim.rng.random_range(0..3)) % 3];
                free_motion(sim);
                user_touch(sim, touch);
            }
            free_motion(sim);
        }
        Skill::Pick | Skill::Place => {
            let spots = [
                Vector2::new(0.35, -0.15),
                Vector2::new(0.6, -0.15),
                Vector2::new(0.35, 0.15),
                Vector2::new(0.6, 0.15),
            ];
            let objects: Vec<usize> = spots[..2]
                .iter()
                .map(|&xy| add_block_object(sim, xy))
                .collect();
            let mut free = vec![spots[2], spots[3]];
            start_and_end_rest(sim);
            for i in 0..10 {
                let object = objects[i % 2];
                let from = sim.objects[object].center.xy();
                pick(sim, object);
                free_motion(sim);
                let to = free.remove(sim.rng.random_range(0..free.len()));
                place(sim, Vector3::new(to.x, to.y, 0.0));
                free.push(from);
                free_motion(sim);
            }
        }
        Skill::CloseGripper | Skill::OpenGripper => {
            start_and_end_rest(sim);
            for _ in 0..10 {
                free_motion(sim);
                close_empty(sim);
                pause(sim);
                free_motion(sim);
                open_empty(sim);
                pause(sim);
            }
        }
        Skill::Move | Skill::Contact => {
            start_and_end_rest(sim);
            for _ in 0..10 {
                free_motion(sim);
            }
        }
    }
    back_home(sim);
}

fn back_home(sim: &mut Sim) {
    let rotation = tool_down(sim.rng.random_range(-0.3..0.3));
    skills::move_to(sim, home(), rotation);
    start_and_end_rest(sim);
}

/// How a subject solved the stamping task (Table 3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StampingStrategy {
    /// Subjects 1, 2, 3, 5: ink pad, target, place.
    Instructed,
    /// Subject 4: presses the target a second time and opens the gripper while pressing.
    ExtraPress,
    /// Subject 6: inks the stamp but never presses it on the target.
    MissingPress,
}

impl StampingStrategy {
    /// Every strategy.
    pub const ALL: [StampingStrategy; 3] = [
        StampingStrategy::Instructed,
        StampingStrategy::ExtraPress,
        StampingStrategy::MissingPress,
    ];

    /// The strategy's name in manifests, e.g. `extra_press`.
    pub fn name(self) -> &'static str {
        match self {
            StampingStrategy::Instructed => "instructed",
            StampingStrategy::ExtraPress => "extra_press",
            StampingStrategy::MissingPress => "missing_press",
        }
    }

    /// The strategy of `user`: Table 3's subject of the same number, repeating every six.
    pub fn for_user(user: u32) -> Self {
        match (user.max(1) - 1) % 6 + 1 {
            4 => StampingStrategy::ExtraPress,
            6 => StampingStrategy::MissingPress,
            _ => StampingStrategy::Instructed,
        }
    }

    /// The ground-truth skill sequence of Table 3 for this strategy.
    pub fn expected(self) -> Vec<Skill> {
        use Skill::*;
        match self {
            StampingStrategy::Instructed => {
                vec![Move, Pick, Move, Press, Move, Press, Move, Place, Move]
            }
            StampingStrategy::ExtraPress => {
                vec![
                    Move, Pick, Move, Press, Move, Press, Move, Press, Place, Move,
                ]
            }
            StampingStrategy::MissingPress => vec![Move, Pick, Move, Press, Move, Place, Move],
        }
    }
}

impl std::str::FromStr for StampingStrategy {
    type Err = SimError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        StampingStrategy::ALL
            .into_iter()
            .find(|strategy| strategy.name() == s)
            .ok_or_else(|| SimError::UnknownStrategy {
                kind: TaskKind::Stamping,
                name: s.to_owned(),
            })
    }
}

/// How a subject solved the assembly task (Table 3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AssemblyStrategy {
    /// Subject 1: glue, place the stick, press the object on and open while pressing.
    Instructed,
    /// Subject 2: also presses the glue stick, and presses again with the closed gripper.
    ExtraPressClosedPress,
    /// Subject 3: two slides; places the object, closes onto it and presses, opens in contact.
    TwoSlidesCloseOntoPress,
    /// Subject 4: a stray press with the glue stick and one with the open fingers.
    StrayPresses,
    /// Subject 5: places the object, closes the empty gripper, presses it on.
    ClosedGripperPress,
    /// Subject 6: places the object without pressing it on.
    MissingPress,
}

impl AssemblyStrategy {
    /// Every strategy.
    pub const ALL: [AssemblyStrategy; 6] = [
        AssemblyStrategy::Instructed,
        AssemblyStrategy::ExtraPressClosedPress,
        AssemblyStrategy::TwoSlidesCloseOntoPress,
        AssemblyStrategy::StrayPresses,
        AssemblyStrategy::ClosedGripperPress,
        AssemblyStrategy::MissingPress,
    ];

    /// The strategy's name in manifests, e.g. `closed_gripper_press`.
    pub fn name(self) -> &'static str {
        match self {
            AssemblyStrategy::Instructed => "instructed",
            AssemblyStrategy::ExtraPressClosedPress => "extra_press_closed_press",
            AssemblyStrategy::TwoSlidesCloseOntoPress => "two_slides_close_onto_press",
            AssemblyStrategy::StrayPresses => "stray_presses",
            AssemblyStrategy::ClosedGripperPress => "closed_gripper_press",
            AssemblyStrategy::MissingPress => "missing_press",
        }
    }

    /// The strategy of `user`: Table 3's subject of the same number, repeating every six.
    pub fn for_user(user: u32) -> Self {
        AssemblyStrategy::ALL[((user.max(1) - 1) % 6) as usize]
    }

    /// The ground-truth skill sequence of Table 3 for this strategy.
    pub fn expected(self) -> Vec<Skill> {
        use Skill::*;
        match self {
            AssemblyStrategy::Instructed => vec![
                Move, Pick, Move, Slide, Move, Place, Move, Pick, Move, Press, Place, Move,
            ],
            AssemblyStrategy::ExtraPressClosedPress => vec![
                Move,
                Pick,
                Move,
                Slide,
                Move,
                Press,
                Move,
                Place,
                Move,
                Pick,
                Move,
                Press,
                Place,
                Move,
                CloseGripper,
                Move,
                Press,
                Move,
            ],
            AssemblyStrategy::TwoSlidesCloseOntoPress => vec![
                Move,
                Pick,
                Move,
                Slide,
                Move,
                Slide,
                Move,
                Place,
                Move,
                Pick,
                Move,
                Place,
                Move,
                CloseGripper,
                Press,
                OpenGripper,
                Move,
            ],
            AssemblyStrategy::StrayPresses => vec![
                Move, Pick, Move, Slide, Move, Press, Move, Place, Move, Pick, Move, Place, Move,
                Press, Move,
            ],
            AssemblyStrategy::ClosedGripperPress => vec![
                Move,
                Pick,
                Move,
                Slide,
                Move,
                Place,
                Move,
                Pick,
                Move,
                Place,
                Move,
                CloseGripper,
                Move,
                Press,
                Move,
            ],
            AssemblyStrategy::MissingPress => vec![
                Move, Pick, Move, Slide, Move, Place, Move, Pick, Move, Place, Move,
            ],
        }
    }
}

impl std::str::FromStr for AssemblyStrategy {
    type Err = SimError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        AssemblyStrategy::ALL
            .into_iter()
            .find(|strategy| strategy.name() == s)
            .ok_or_else(|| SimError::UnknownStrategy {
                kind: TaskKind::Assembly,
                name: s.to_owned(),
            })
    }
}

/// The stamping task (Fig. 8): pick the stamp, press it into the ink pad and onto the target,
/// put it back, return home.
pub(crate) fn stamping(sim: &mut Sim, strategy: StampingStrategy) {
    table(sim);
    let stamp_xy = Vector2::new(0.35, sim.rng.random_range(-0.2..-0.1));
    let stamp_size = Vector3::new(
        sim.rng.random_range(0.03..0.045),
        0.0,
        sim.rng.random_range(0.05..0.07),
    );
    let stamp_mass = sim.rng.random_range(0.08..0.35) * sim.tuning().mass_scale;
    let stamp = add_object(
        sim,
        stamp_xy,
        stamp_size,
        ObjectShape::Disk,
        stamp_mass,
        Material::new(8e5, 0.8, 1.2),
    );
    let pad_xy = Vector2::new(0.5, sim.rng.random_range(0.0..0.1));
    let pad = add_block(
        sim,
        pad_xy,
        Vector3::new(0.1, 0.07, 0.015),
        0.0,
        Material::new(4e4, 0.9, 1.2),
    );
    let target_xy = Vector2::new(0.65, sim.rng.random_range(-0.15..0.05));
    let target = add_block(
        sim,
        target_xy,
        Vector3::new(0.21, 0.15, 0.002),
        0.0,
        Material::new(1.5e6, 0.5, 1.2),
    );
    start_and_end_rest(sim);
    pick(sim, stamp);
    let ink = top_surface(sim, pad, 0.025);
    let f = press_force(sim);
    press(sim, &ink, f, false);
    if strategy != StampingStrategy::MissingPress {
        let paper = top_surface(sim, target, 0.04);
        let f = press_force(sim);
        press(sim, &paper, f, false);
    }
    if strategy == StampingStrategy::ExtraPress {
        let paper = top_surface(sim, target, 0.04);
        let f = press_force(sim);
        press(sim, &paper, f, true);
    } else {
        place(sim, Vector3::new(stamp_xy.x, stamp_xy.y, 0.0));
    }
    back_home(sim);
}

/// The assembly task (Fig. 10): pick the glue stick, slide it over the contact surface, put it
/// back; pick the object and press it onto the glued surface; return home.
pub(crate) fn assembly(sim: &mut Sim, strategy: AssemblyStrategy) {
    use AssemblyStrategy::*;
    table(sim);
    let glue_xy = Vector2::new(0.33, sim.rng.random_range(0.12..0.2));
    let glue_size = Vector3::new(
        sim.rng.random_range(0.02..0.026),
        0.0,
        sim.rng.random_range(0.08..0.1),
    );
    let glue_mass = sim.rng.random_range(0.02..0.05) * sim.tuning().mass_scale;
    let glue = add_object(
        sim,
        glue_xy,
        glue_size,
        ObjectShape::Disk,
        glue_mass,
        Material::new(6e5, 0.6, 1.2),
    );
    let object_xy = Vector2::new(0.33, sim.rng.random_range(-0.2..-0.12));
    let object = add_block_object(sim, object_xy);
    let mu = sim.rng.random_range(0.3..0.6);
    let surface_xy = Vector2::new(0.6, sim.rng.random_range(-0.05..0.05));
    let surface = add_block(
        sim,
        surface_xy,
        Vector3::new(0.18, 0.14, 0.02),
        0.0,
        Material::new(2e6, mu, 1.3),
    );
    let sites = Sites {
        block: surface,
        ramp: surface,
        wall: surface,
    };
    start_and_end_rest(sim);
    pick(sim, glue);
    slide_anywhere(sim, &sites, Stroking::Once);
    if strategy == TwoSlidesCloseOntoPress {
        slide_anywhere(sim, &sites, Stroking::Once);
    }
    if matches!(strategy, ExtraPressClosedPress | StrayPresses) {
        let s = top_surface(sim, surface, 0.03);
        let f = press_force(sim);
        press(sim, &s, f, false);
    }
    place(sim, Vector3::new(glue_xy.x, glue_xy.y, 0.0));
    pick(sim, object);
    let mount = top_surface(sim, surface, 0.05);
    if matches!(strategy, Instructed | ExtraPressClosedPress) {
        let f = press_force(sim);
        press(sim, &mount, f, true);
    } else {
        place(sim, mount.point);
    }
    let object_top = |sim: &Sim| {
        let o = &sim.objects[object];
        Surface {
            point: o.center + Vector3::z() * (o.size.z / 2.0),
            normal: Vector3::z(),
            mu: o.material.mu_kinetic,
        }
    };
    match strategy {
        ExtraPressClosedPress | ClosedGripperPress => {
            let above = sim.reference().position + Vector3::z() * 0.04;
            wander_to(sim, above);
            close_empty(sim);
            let top = object_top(sim);
            let f = press_force(sim);
            press(sim, &top, f, false);
        }
        TwoSlidesCloseOntoPress => {
            let top = object_top(sim);
            let width = sim.objects[object].grip_width();
            let f = press_force(sim);
            skills::close_onto_and_press(sim, &top, width, f);
        }
        StrayPresses => {
            // The open fingers touch the glued surface beside the object.
            let stray = top_surface(sim, surface, 0.03);
            let f = press_force(sim) * 0.6;
            press(sim, &stray, f, false);
        }
        Instructed | MissingPress => {}
    }
    back_home(sim);
}

/// The next free spot on the table to put an object down.
fn take_spot(spots: &mut Vec<Vector2<f64>>) -> Vector3<f64> {
    let spot = if spots.is_empty() {
        Vector2::new(0.45, -0.3)
    } else {
        spots.remove(0)
    };
    Vector3::new(spot.x, spot.y, 0.0)
}

/// A plausible random sequence of 10-16 skills that respects the gripper preconditions (no
/// place without holding, no pick while holding or closed).
pub(crate) fn random(sim: &mut Sim) {
    table(sim);
    let sites = add_sites(sim);
    let outlines = add_outlines(sim);
    let (hole, peg) = add_hole_and_peg(sim, Vector2::new(0.3, 0.0));
    // Laid out so that no two things overlap whatever their random sizes.
    let blocks = [
        add_block_object(sim, Vector2::new(0.2, -0.05)),
        add_block_object(sim, Vector2::new(0.62, 0.0)),
    ];
    let mut spots = vec![
        Vector2::new(0.2, 0.1),
        Vector2::new(0.7, -0.3),
        Vector2::new(0.2, -0.3),
    ];
    let mut peg_available = true;
    start_and_end_rest(sim);
    let count = sim.rng.random_range(10..=16);
    let mut done = 0;
    while done < count {
        let holding = sim.held_object();
        let closed = sim.gripper_state() == GripperState::NoObject && sim.gripper_width() < 0.06;
        let roll = sim.rng.random_range(0.0..1.0);
        match holding {
            Some(object) if object == peg => {
                if roll < 0.5 {
                    let search = if sim.rng.random_bool(SLIDE_SEARCH_SHARE) {
                        Search::Slide
                    } else {
                        Search::Spiral
                    };
                    skills::peg_in_hole(sim, &hole, search, false);
                } else if roll < 0.65 {
                    skills::peg_in_hole(sim, &hole, Search::Tilt, true);
                    peg_available = false;
                } else if roll < 0.9 {
                    let spot = take_spot(&mut spots);
                    place(sim, spot);
                } else {
                    user_touch(sim, Touch::Tap);
                }
            }
            Some(_) => {
                if roll < 0.3 {
                    press_anywhere(sim, &sites, false);
                } else if roll < 0.45 {
                    // Press it onto a free spot of the table and let go while pressing, so the
                    // press sites stay clear for later slides.
                    let spot = take_spot(&mut spots);
                    let surface = Surface {
                        point: Vector3::new(spot.x, spot.y, sim.support_height(spot)),
                        normal: Vector3::z(),
                        mu: sim.fixed[0].material.mu_kinetic,
                    };
                    let force = press_force(sim);
                    press(sim, &surface, force, true);
                } else if roll < 0.6 {
                    slide_anywhere(sim, &sites, Stroking::Free);
                } else if roll < 0.9 {
                    let spot = take_spot(&mut spots);
                    place(sim, spot);
                } else {
                    user_touch(sim, Touch::Push);
                }
            }
            None if closed => {
                if roll < 0.35 {
                    open_empty(sim);
                } else if roll < 0.55 {
                    press_anywhere(sim, &sites, false);
                } else if roll < 0.85 {
                    contour_anywhere(sim, &outlines, Stroking::Free);
                } else {
                    user_touch(sim, Touch::Pull);
                }
            }
            None => {
                let mut candidates: Vec<usize> = blocks.to_vec();
                if peg_available {
                    candidates.push(peg);
                }
                if roll < 0.4 && !candidates.is_empty() {
                    let object = candidates[sim.rng.random_range(0..candidates.len())];
                    let from = sim.objects[object].center.xy();
                    pick(sim, object);
                    if sim.held_object() == Some(object) {
                        spots.push(from);
                    }
                } else if roll < 0.55 {
                    press_anywhere(sim, &sites, false);
                } else if roll < 0.7 {
                    slide_anywhere(sim, &sites, Stroking::Free);
                } else if roll < 0.88 {
                    close_empty(sim);
                } else {
                    user_touch(sim, Touch::Tap);
                }
            }
        }
        done += 1;
        free_motion(sim);
    }
    if sim.held_object().is_some() {
        let spot = take_spot(&mut spots);
        place(sim, spot);
    }
    back_home(sim);
}

/// The start pose of every recording: at home, tool down.
pub(crate) fn start_pose() -> (Vector3<f64>, UnitQuaternion<f64>) {
    (home(), tool_down(0.0))
}
