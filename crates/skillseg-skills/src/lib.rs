//! Skill parameters per skill type (paper §4.6: "skill implementations parameterised from each
//! data segment"): what a robot program needs to carry out one recognised segment again, taken
//! from the segment's samples. Move: via points and speeds; press: contact point, force
//! direction, target force, dwell; slide: path, normal force, speed; contour: path with its
//! normal-force profile; peg-in-hole: axis, depth, search amplitude, insertion force; pick and
//! place: pose and grasp width; the empty gripper skills: the width they end at.
//!
//! Units and frames: seconds since the segment's first sample, metres and unit quaternions
//! `[w, x, y, z]` of the sensor frame in the robot base frame (as in the CSV), forces in newtons
//! in the base frame. A contact force is the sensor's force rotated into the base frame minus
//! an unloaded reference force (a held object's weight, sensor bias): that of the sample just
//! before the segment where there is one (moved back over a touchdown the segment's start
//! missed by [`unloaded_reference`]), else of the segment's unloaded end (see
//! [`contact_forces`]). It points the way the tool pushes. Pure and deterministic; no I/O.

use serde::{Deserialize, Serialize};
use skillseg_core::nalgebra::{UnitQuaternion, Vector3};
use skillseg_core::{Sample, Skill};
use std::ops::Range;

/// Douglas-Peucker tolerance of via points, m: below the 1 cm a teacher can tell apart.
pub const VIA_POINT_TOLERANCE: f64 = 0.005;
/// A contact is "loaded" above this share of its peak force: the samples that say which way
/// the tool pushes and where.
const LOADED_SHARE: f64 = 0.5;
/// Share of the target force a press must hold to count as dwelling.
const DWELL_SHARE: f64 = 0.8;
/// A reference sample is on a touchdown's rise while the sample before it pushes less, the
/// way the segment pushes, by more than this share of the segment's peak force: well above the
/// sensor noise between two samples of a free motion, well below a touchdown's rise.
const TOUCHDOWN_SHARE: f64 = 0.1;

/// A pose on a path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ViaPoint {
    /// Seconds since the segment's first sample.
    pub time: f64,
    /// Sensor position, base frame, m.
    pub position: [f64; 3],
    /// Sensor orientation, unit quaternion `[w, x, y, z]`.
    pub orientation: [f64; 4],
}

/// `move`: free motion through via points.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MoveParams {
    /// Douglas-Peucker via points of the path ([`VIA_POINT_TOLERANCE`]), first and last
    /// sample included; their times give the speed profile.
    pub via_points: Vec<ViaPoint>,
    /// Mean speed between consecutive via points, m/s (one fewer than via points).
    pub speed_profile: Vec<f64>,
    /// Largest speed between consecutive samples, m/s.
    pub peak_speed: f64,
}

/// `press`: push the tool along a direction until a force is reached, hold it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PressParams {
    /// Mean sensor position while loaded (above half the target force), m.
    pub contact_point: [f64; 3],
    /// Unit direction the tool pushes, base frame.
    pub force_direction: [f64; 3],
    /// Peak contact force (3-sample mean against spikes), N.
    pub target_force: f64,
    /// Time the contact force stays above 80 % of the target, s.
    pub dwell_time: f64,
}

/// `slide`: keep a normal force while moving along a surface.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SlideParams {
    /// Via points of the path on the surface, in time as well as space
    /// ([`time_synchronous_douglas_peucker`]): their times give the demonstrated pace.
    pub path: Vec<ViaPoint>,
    /// Unit surface normal pointing into the surface (the way the tool pushes), base frame.
    pub normal: [f64; 3],
    /// Mean contact force along `normal` while loaded, N.
    pub normal_force: f64,
    /// Path length over duration, m/s.
    pub speed: f64,
}

/// `contour`: follow a curved outline with a varying normal force.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContourParams {
    /// Via points of the path, in time as well as space
    /// ([`time_synchronous_douglas_peucker`]).
    pub path: Vec<ViaPoint>,
    /// Contact force magnitude at each via point (3-sample mean), N.
    pub normal_force_profile: Vec<f64>,
}

/// `peg_in_hole`: insert along an axis, searching around it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PegInHoleParams {
    /// Sensor position at first contact, m.
    pub start_point: [f64; 3],
    /// Unit insertion direction (the way the tool pushes while loaded), base frame.
    pub axis: [f64; 3],
    /// Deepest advance along `axis` from the first contact, m.
    pub depth: f64,
    /// Largest distance from the axis line through the first contact, m.
    pub search_amplitude: f64,
    /// Peak contact force along `axis`, N.
    pub insertion_force: f64,
}

/// `pick` and `place`: where the fingers closed or opened, and how wide the object is.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GraspParams {
    /// Sensor position when the fingers started moving, m.
    pub position: [f64; 3],
    /// Sensor orientation then, `[w, x, y, z]`.
    pub orientation: [f64; 4],
    /// Finger opening on the object (pick: at the end; place: at the start), m.
    pub grasp_width: f64,
}

/// `open_gripper` and `close_gripper` without an object.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GripperParams {
    /// Finger opening at the end, m.
    pub width: f64,
}

/// The parameters of one segment, by skill type. `user` (the person, not the robot) and the
/// symbolic layer's abstract `contact` have none.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum SkillSpec {
    /// Free motion.
    Move(MoveParams),
    /// Press.
    Press(PressParams),
    /// Slide.
    Slide(SlideParams),
    /// Contour.
    Contour(ContourParams),
    /// Peg in hole.
    PegInHole(PegInHoleParams),
    /// Pick.
    Pick(GraspParams),
    /// Place.
    Place(GraspParams),
    /// Open the empty gripper.
    OpenGripper(GripperParams),
    /// Close the empty gripper.
    CloseGripper(GripperParams),
}

impl SkillSpec {
    /// The skill these parameters are for.
    pub fn skill(&self) -> Skill {
        match self {
            SkillSpec::Move(_) => Skill::Move,
            SkillSpec::Press(_) => Skill::Press,
            SkillSpec::Slide(_) => Skill::Slide,
            SkillSpec::Contour(_) => Skill::Contour,
            SkillSpec::PegInHole(_) => Skill::PegInHole,
            SkillSpec::Pick(_) => Skill::Pick,
            SkillSpec::Place(_) => Skill::Place,
            SkillSpec::OpenGripper(_) => Skill::OpenGripper,
            SkillSpec::CloseGripper(_) => Skill::CloseGripper,
        }
    }
}

/// The parameters of `skill` from a segment's samples; `None` for `user`, `contact` and an
/// empty segment. `reference` is the unloaded sample before the segment, if any (see
/// [`reference_index`]): contact forces are measured from it ([`contact_forces`]). Exchanging a skill type is extracting again
/// with the other skill.
pub fn extract(skill: Skill, samples: &[Sample], reference: Option<&Sample>) -> Option<SkillSpec> {
    let first = samples.first()?;
    let last = samples.last()?;
    let spec = match skill {
        Skill::Move => SkillSpec::Move(move_params(samples)),
        Skill::Press => SkillSpec::Press(press_params(samples, reference)),
        Skill::Slide => SkillSpec::Slide(slide_params(samples, reference)),
        Skill::Contour => {
            let forces = smoothed_magnitudes(&contact_forces(samples, reference));
            let keep = time_synchronous_douglas_peucker(samples, VIA_POINT_TOLERANCE);
            SkillSpec::Contour(ContourParams {
                path: via_points(samples, &keep),
                normal_force_profile: keep.iter().map(|&i| forces[i]).collect(),
            })
        }
        Skill::PegInHole => SkillSpec::PegInHole(peg_params(samples, reference)),
        Skill::Pick => SkillSpec::Pick(grasp(first, last.gripper_width)),
        Skill::Place => SkillSpec::Place(grasp(first, first.gripper_width)),
        Skill::OpenGripper => SkillSpec::OpenGripper(GripperParams {
            width: last.gripper_width,
        }),
        Skill::CloseGripper => SkillSpec::CloseGripper(GripperParams {
            width: last.gripper_width,
        }),
        Skill::User | Skill::Contact => return None,
    };
    Some(spec)
}

/// Index of the sample a segment starting at sample `start` measures its contact forces from
/// (the `reference` of [`extract`]): the one just before it, or, where gripper skills lead
/// into it, the one before them. A gripper may close onto a part while pushing it down, so the
/// sample before a press that follows the closing is already loaded; the free motion before
/// the closing is not. `preceding` are the label and start index of the segments before it,
/// in recording order and contiguous; `None` at a recording's start.
pub fn reference_index(
    start: usize,
    preceding: impl DoubleEndedIterator<Item = (Skill, usize)>,
) -> Option<usize> {
    let mut first = start;
    for (label, begin) in preceding.rev() {
        if !label.is_gripper() {
            break;
        }
        first = begin;
    }
    first.checked_sub(1)
}

/// [`reference_index`] moved back over a touchdown the segment's start missed: `reference`
/// (an index into `recording`, the whole recording) is stepped back while the sample before
/// it pushes less the way the tool pushes in `segment` (indices into `recording`), by more
/// than a tenth of the segment's peak force. A recogniser may start a contact segment a
/// sample or two after the touchdown (a move that touches down before a place, seen as a
/// slide), so the sample before it already carries part of the load, and every contact force
/// measured from it comes out that much too low (a 5 N slide read as 3.7 N).
pub fn unloaded_reference(recording: &[Sample], reference: usize, segment: Range<usize>) -> usize {
    let Some(samples) = recording.get(segment) else {
        return reference;
    };
    let Some(from) = recording.get(reference) else {
        return reference;
    };
    let forces = contact_forces(samples, Some(from));
    let (loaded, peak) = loaded(&smoothed_magnitudes(&forces));
    let Some(push) = loaded
        .iter()
        .map(|&i| forces[i])
        .sum::<Vector3<f64>>()
        .try_normalize(1e-12)
    else {
        return reference;
    };
    let load = |i: usize| recording[i].force_in_base().dot(&push);
    let mut reference = reference;
    while reference > 0 && load(reference) - load(reference - 1) > TOUCHDOWN_SHARE * peak {
        reference -= 1;
    }
    reference
}

/// Contact force of each sample: base-frame force minus an unloaded one, that is the weight
/// and the bias. The unloaded force is the `reference` sample's ([`reference_index`]): the
/// free motion that led into the contact. A contact segment runs from first to
/// last touch, so both its ends may be loaded: its first sample may carry the impact of
/// touching down, its last one a force not yet released, and measured from either a
/// demonstrated force comes out too low. Without a reference (a segment at the start of a
/// recording) the end whose force lies farther from the segment's mean is taken.
pub fn contact_forces(samples: &[Sample], reference: Option<&Sample>) -> Vec<Vector3<f64>> {
    let (Some(first), Some(last)) = (samples.first(), samples.last()) else {
        return Vec::new();
    };
    let baseline = match reference {
        Some(reference) => reference.force_in_base(),
        None => {
            let mean = samples
                .iter()
                .map(Sample::force_in_base)
                .sum::<Vector3<f64>>()
                / samples.len() as f64;
            let (first, last) = (first.force_in_base(), last.force_in_base());
            if (last - mean).norm() > (first - mean).norm() {
                last
            } else {
                first
            }
        }
    };
    samples
        .iter()
        .map(|s| s.force_in_base() - baseline)
        .collect()
}

/// Magnitudes averaged over each sample and its neighbours, so a single spike is no peak.
fn smoothed_magnitudes(forces: &[Vector3<f64>]) -> Vec<f64> {
    (0..forces.len())
        .map(|i| {
            let window = &forces[i.saturating_sub(1)..(i + 2).min(forces.len())];
            window.iter().map(|f| f.norm()).sum::<f64>() / window.len() as f64
        })
        .collect()
}

/// Indices of the loaded samples (above [`LOADED_SHARE`] of the peak) and the peak.
fn loaded(magnitudes: &[f64]) -> (Vec<usize>, f64) {
    let peak = magnitudes.iter().copied().fold(0.0, f64::max);
    let indices = (0..magnitudes.len())
        .filter(|&i| magnitudes[i] >= LOADED_SHARE * peak)
        .collect();
    (indices, peak)
}

fn unit_or(v: Vector3<f64>, fallback: Vector3<f64>) -> Vector3<f64> {
    v.try_normalize(1e-12).unwrap_or(fallback)
}

fn mean_position(samples: &[Sample], indices: &[usize]) -> Vector3<f64> {
    indices
        .iter()
        .map(|&i| samples[i].position)
        .sum::<Vector3<f64>>()
        / indices.len().max(1) as f64
}

fn move_params(samples: &[Sample]) -> MoveParams {
    let keep = douglas_peucker(samples, VIA_POINT_TOLERANCE);
    let via_points = via_points(samples, &keep);
    let speed_profile = keep
        .windows(2)
        .map(|w| {
            let (a, b) = (&samples[w[0]], &samples[w[1]]);
            path_length(&samples[w[0]..=w[1]]) / (b.time - a.time).max(1e-9)
        })
        .collect();
    let peak_speed = samples
        .windows(2)
        .map(|w| (w[1].position - w[0].position).norm() / (w[1].time - w[0].time).max(1e-9))
        .fold(0.0, f64::max);
    MoveParams {
        via_points,
        speed_profile,
        peak_speed,
    }
}

fn press_params(samples: &[Sample], reference: Option<&Sample>) -> PressParams {
    let forces = contact_forces(samples, reference);
    let magnitudes = smoothed_magnitudes(&forces);
    let (loaded, peak) = loaded(&magnitudes);
    let direction = unit_or(
        loaded.iter().map(|&i| forces[i]).sum(),
        samples[0].rotation() * Vector3::z(),
    );
    let dwell = samples
        .windows(2)
        .zip(&magnitudes)
        .filter(|(_, m)| **m >= DWELL_SHARE * peak)
        .map(|(w, _)| w[1].time - w[0].time)
        .sum();
    PressParams {
        contact_point: mean_position(samples, &loaded).into(),
        force_direction: direction.into(),
        target_force: peak,
        dwell_time: dwell,
    }
}

fn slide_params(samples: &[Sample], reference: Option<&Sample>) -> SlideParams {
    let forces = contact_forces(samples, reference);
    let (loaded, _) = loaded(&smoothed_magnitudes(&forces));
    let mean: Vector3<f64> = loaded.iter().map(|&i| forces[i]).sum();
    // The tool pushes into the surface and along its motion (against friction); what is left
    // of the mean push without its share along the net displacement is the normal.
    let along = unit_or(
        samples[samples.len() - 1].position - samples[0].position,
        Vector3::zeros(),
    );
    let normal = unit_or(mean - along * mean.dot(&along), -Vector3::z());
    let normal_force =
        loaded.iter().map(|&i| forces[i].dot(&normal)).sum::<f64>() / loaded.len().max(1) as f64;
    let duration = samples[samples.len() - 1].time - samples[0].time;
    SlideParams {
        path: via_points(
            samples,
            &time_synchronous_douglas_peucker(samples, VIA_POINT_TOLERANCE),
        ),
        normal: normal.into(),
        normal_force,
        speed: path_length(samples) / duration.max(1e-9),
    }
}

fn peg_params(samples: &[Sample], reference: Option<&Sample>) -> PegInHoleParams {
    let forces = contact_forces(samples, reference);
    let (loaded, _) = loaded(&smoothed_magnitudes(&forces));
    let axis = unit_or(loaded.iter().map(|&i| forces[i]).sum(), -Vector3::z());
    let start = samples[0].position;
    let (mut depth, mut amplitude) = (0.0f64, 0.0f64);
    for s in samples {
        let d = s.position - start;
        let advance = d.dot(&axis);
        depth = depth.max(advance);
        amplitude = amplitude.max((d - axis * advance).norm());
    }
    PegInHoleParams {
        start_point: start.into(),
        axis: axis.into(),
        depth,
        search_amplitude: amplitude,
        insertion_force: forces.iter().map(|f| f.dot(&axis)).fold(0.0, f64::max),
    }
}

fn grasp(at: &Sample, width: f64) -> GraspParams {
    GraspParams {
        position: at.position.into(),
        orientation: quaternion(&at.rotation()),
        grasp_width: width,
    }
}

/// `[w, x, y, z]` of a rotation.
pub fn quaternion(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

fn path_length(samples: &[Sample]) -> f64 {
    samples
        .windows(2)
        .map(|w| (w[1].position - w[0].position).norm())
        .sum()
}

fn via_points(samples: &[Sample], keep: &[usize]) -> Vec<ViaPoint> {
    let t0 = samples[0].time;
    keep.iter()
        .map(|&i| ViaPoint {
            time: samples[i].time - t0,
            position: samples[i].position.into(),
            orientation: quaternion(&samples[i].rotation()),
        })
        .collect()
}

/// Douglas-Peucker simplification of the positions: the indices of the samples kept, first
/// and last included, so that no sample lies farther than `tolerance` from the polyline.
pub fn douglas_peucker(samples: &[Sample], tolerance: f64) -> Vec<usize> {
    simplify(samples, tolerance, |p, a, b| {
        distance_to_segment(&p.position, &a.position, &b.position)
    })
}

/// Douglas-Peucker simplification in time as well as space (the synchronised Euclidean
/// distance of Meratnia and de By, 2004): no sample lies farther than `tolerance` from where
/// the via points, passed at their times at constant speed between them, put the tool at the
/// sample's time. The via points keep the demonstrated pace: where the tool waited loaded
/// before it began to slide, or slowed down on the way, the spatial simplification keeps
/// only the path's ends, and a path run at constant speed between them is a slower, longer
/// motion than the one demonstrated.
pub fn time_synchronous_douglas_peucker(samples: &[Sample], tolerance: f64) -> Vec<usize> {
    simplify(samples, tolerance, |p, a, b| {
        let span = b.time - a.time;
        let s = if span > 0.0 {
            ((p.time - a.time) / span).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (p.position - (a.position + (b.position - a.position) * s)).norm()
    })
}

/// The Douglas-Peucker recursion with `distance(sample, a, b)` of a sample from the piece
/// between kept samples `a` and `b`.
fn simplify(
    samples: &[Sample],
    tolerance: f64,
    distance: impl Fn(&Sample, &Sample, &Sample) -> f64,
) -> Vec<usize> {
    if samples.len() < 2 {
        return (0..samples.len()).collect();
    }
    let mut keep = vec![false; samples.len()];
    keep[0] = true;
    keep[samples.len() - 1] = true;
    // An explicit stack: long recordings would recurse deeply.
    let mut stack = vec![(0, samples.len() - 1)];
    while let Some((a, b)) = stack.pop() {
        let farthest = (a + 1..b)
            .map(|i| (i, distance(&samples[i], &samples[a], &samples[b])))
            .max_by(|x, y| x.1.total_cmp(&y.1));
        if let Some((i, d)) = farthest
            && d > tolerance
        {
            keep[i] = true;
            stack.push((a, i));
            stack.push((i, b));
        }
    }
    (0..samples.len()).filter(|&i| keep[i]).collect()
}

fn distance_to_segment(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let ab = b - a;
    let s = if ab.norm_squared() > 0.0 {
        ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * s)).norm()
}

#[cfg(test)]
mod tests {
    use super::*;
    use skillseg_core::GripperState;
    use skillseg_core::nalgebra::Quaternion;

    /// A sample with the tool pointing down (sensor z along base −z).
    fn sample(time: f64, position: Vector3<f64>, force_down: f64) -> Sample {
        Sample {
            time,
            position,
            // 180° about x: sensor z is base −z, so +force_z pushes down.
            orientation: Quaternion::new(0.0, 1.0, 0.0, 0.0),
            force: Vector3::new(0.0, 0.0, force_down),
            torque: Vector3::zeros(),
            gripper_width: 0.04,
            gripper_state: GripperState::Holding,
        }
    }

    #[test]
    fn douglas_peucker_keeps_the_corner_of_an_l_shaped_path() {
        let mut samples = Vec::new();
        for i in 0..=10 {
            samples.push(sample(
                i as f64 * 0.1,
                Vector3::new(i as f64 * 0.01, 0.0, 0.2),
                0.0,
            ));
        }
        for i in 1..=10 {
            samples.push(sample(
                1.0 + i as f64 * 0.1,
                Vector3::new(0.1, i as f64 * 0.01, 0.2),
                0.0,
            ));
        }
        assert_eq!(douglas_peucker(&samples, 0.001), vec![0, 10, 20]);
        let Some(SkillSpec::Move(m)) = extract(Skill::Move, &samples, None) else {
            panic!("a move has move parameters");
        };
        assert_eq!(m.via_points.len(), 3);
        assert!((m.via_points[1].time - 1.0).abs() < 1e-12);
        assert!(m.speed_profile.iter().all(|v| (v - 0.1).abs() < 1e-9));
    }

    #[test]
    fn a_slide_path_keeps_the_demonstrated_pace_where_the_tool_waits_before_moving() {
        // Loaded and still for 0.8 s, then 5 cm along x in 0.5 s, all at 10 Hz.
        let samples: Vec<Sample> = (0..=13)
            .map(|i| {
                let t = i as f64 * 0.1;
                let x = 0.4 + 0.1 * (t - 0.8).max(0.0);
                sample(t, Vector3::new(x, 0.1, 0.05), 6.0)
            })
            .collect();
        // In space alone the path is a straight line: its ends.
        assert_eq!(douglas_peucker(&samples, VIA_POINT_TOLERANCE), vec![0, 13]);
        // In time as well, the moment it starts to move is kept.
        assert_eq!(
            time_synchronous_douglas_peucker(&samples, VIA_POINT_TOLERANCE),
            vec![0, 8, 13]
        );
        let before = sample(-0.1, Vector3::new(0.4, 0.1, 0.06), 0.0);
        let Some(SkillSpec::Slide(slide)) = extract(Skill::Slide, &samples, Some(&before)) else {
            panic!("a slide has slide parameters");
        };
        let times: Vec<f64> = slide.path.iter().map(|v| v.time).collect();
        assert_eq!(times.len(), 3, "{times:?}");
        assert!((times[1] - 0.8).abs() < 1e-9, "{times:?}");
    }

    /// The press parameters of a press at one point, 10 Hz, pushing down with `profile` N on
    /// top of a held object's 2 N weight, without a reference sample.
    fn press_of(profile: &[f64]) -> PressParams {
        let samples: Vec<Sample> = profile
            .iter()
            .enumerate()
            .map(|(i, f)| sample(i as f64 * 0.1, Vector3::new(0.4, 0.1, 0.05), 2.0 + f))
            .collect();
        let Some(SkillSpec::Press(p)) = extract(Skill::Press, &samples, None) else {
            panic!("a press has press parameters");
        };
        p
    }

    #[test]
    fn press_reports_the_held_peak_its_direction_and_dwell() {
        // Weight of a held object (2 N) throughout; the press adds up to 20 N on top.
        let p = press_of(&[0.0, 5.0, 12.0, 19.0, 20.0, 20.0, 19.5, 12.0, 3.0, 0.0]);
        // The held weight is the baseline; the peak is a 3-sample mean.
        assert!(
            (p.target_force - (20.0 + 20.0 + 19.5) / 3.0).abs() < 1e-9,
            "{p:?}"
        );
        assert!((p.force_direction[2] + 1.0).abs() < 1e-9, "{p:?}");
        assert!(p.dwell_time > 0.25 && p.dwell_time < 0.55, "{p:?}");
        // The mean of the loaded positions, up to the rounding of summing them.
        let expected = [0.4, 0.1, 0.05];
        assert!(
            (0..3).all(|i| (p.contact_point[i] - expected[i]).abs() < 1e-12),
            "{p:?}"
        );
    }

    #[test]
    fn a_press_that_touches_down_loaded_is_measured_from_its_unloaded_end() {
        // The first sample already carries the impact of touching down.
        let p = press_of(&[9.0, 6.0, 12.0, 19.0, 20.0, 20.0, 19.5, 12.0, 3.0, 0.0]);
        assert!(
            (p.target_force - (20.0 + 20.0 + 19.5) / 3.0).abs() < 1e-9,
            "{p:?}"
        );
        assert!((p.force_direction[2] + 1.0).abs() < 1e-9, "{p:?}");
    }

    #[test]
    fn a_slide_loaded_at_both_ends_is_measured_from_the_free_motion_before_it() {
        // 1 N of held weight; the slide touches down with an impact and ends before release,
        // so neither of its ends is unloaded.
        let weight = 1.0;
        let profile = [3.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0, 4.0];
        let samples: Vec<Sample> = profile
            .iter()
            .enumerate()
            .map(|(i, f)| {
                let position = Vector3::new(0.4 + 0.01 * i as f64, 0.1, 0.05);
                sample(0.1 * (i + 1) as f64, position, weight + f)
            })
            .collect();
        let before = sample(0.0, Vector3::new(0.4, 0.1, 0.06), weight);
        let Some(SkillSpec::Slide(measured)) = extract(Skill::Slide, &samples, Some(&before))
        else {
            panic!("a slide has slide parameters");
        };
        // The mean over the loaded samples (above half the peak): all of them here.
        let loaded_mean = profile.iter().sum::<f64>() / profile.len() as f64;
        assert!(
            (measured.normal_force - loaded_mean).abs() < 1e-9,
            "{measured:?}"
        );
        assert!((measured.normal[2] + 1.0).abs() < 1e-9, "{measured:?}");
        // Without the reference the touchdown's 3 N is the baseline: under half the force.
        let Some(SkillSpec::Slide(unreferenced)) = extract(Skill::Slide, &samples, None) else {
            panic!("a slide has slide parameters");
        };
        assert!(
            unreferenced.normal_force < 0.5 * loaded_mean,
            "{unreferenced:?}"
        );
    }

    #[test]
    fn a_slide_whose_reference_is_on_the_touchdown_is_measured_from_before_it() {
        // 1 N of held weight in free motion; the tool touches down (1.2 N of it already on the
        // sample before the segment) and slides with 5 N, still loaded at the segment's end.
        let weight = 1.0;
        let mut recording: Vec<Sample> = (0..5)
            .map(|i| sample(0.1 * i as f64, Vector3::new(0.4, 0.1, 0.06), weight))
            .collect();
        recording.push(sample(0.5, Vector3::new(0.4, 0.1, 0.05), weight + 1.2));
        let profile = [4.0, 2.4, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0];
        for (i, f) in profile.iter().enumerate() {
            let position = Vector3::new(0.4 + 0.01 * i as f64, 0.1, 0.05);
            recording.push(sample(0.6 + 0.1 * i as f64, position, weight + f));
        }
        let segment = 6..recording.len();
        let before = reference_index(segment.start, [(Skill::Move, 0)].into_iter()).unwrap();
        assert_eq!(before, 5);
        let normal_force = |reference: usize| {
            let Some(SkillSpec::Slide(slide)) = extract(
                Skill::Slide,
                &recording[segment.clone()],
                Some(&recording[reference]),
            ) else {
                panic!("a slide has slide parameters");
            };
            slide.normal_force
        };
        // Measured from the touchdown, the load already on it is missing.
        // Every sample is loaded (its 3-sample mean above half the peak).
        let loaded_mean = profile.iter().sum::<f64>() / profile.len() as f64;
        assert!(normal_force(before) < loaded_mean - 1.0);
        // The unloaded reference is the free motion's last sample.
        let unloaded = unloaded_reference(&recording, before, segment.clone());
        assert_eq!(unloaded, 4);
        assert!(
            (normal_force(unloaded) - loaded_mean).abs() < 1e-9,
            "{} N for {loaded_mean} N",
            normal_force(unloaded)
        );
        // A reference already unloaded stays.
        assert_eq!(unloaded_reference(&recording, 4, segment), 4);
    }

    #[test]
    fn the_reference_skips_back_over_the_gripper_skills_leading_into_a_segment() {
        let runs = [
            (Skill::Move, 0),
            (Skill::Slide, 10),
            (Skill::CloseGripper, 20),
            (Skill::Pick, 25),
        ];
        // A press after closing and picking: the slide's last sample, before the gripper.
        assert_eq!(reference_index(30, runs.into_iter()), Some(19));
        // A segment after a contact skill: the sample just before it.
        assert_eq!(reference_index(20, runs[..2].iter().copied()), Some(19));
        assert_eq!(reference_index(10, runs[..1].iter().copied()), Some(9));
        // Gripper skills back to the recording's start leave no reference.
        let from_start = [(Skill::CloseGripper, 0)];
        assert_eq!(reference_index(5, from_start.into_iter()), None);
        assert_eq!(reference_index(0, std::iter::empty()), None);
    }

    #[test]
    fn peg_depth_and_search_follow_the_motion() {
        let samples: Vec<Sample> = (0..20)
            .map(|i| {
                let t = i as f64 * 0.05;
                let lateral = if i < 10 {
                    0.002 * (i as f64).sin()
                } else {
                    0.0
                };
                let down = if i < 10 { 0.0 } else { 0.001 * (i - 9) as f64 };
                sample(t, Vector3::new(0.5 + lateral, 0.0, 0.1 - down), 5.0)
            })
            .collect();
        let Some(SkillSpec::PegInHole(p)) = extract(Skill::PegInHole, &samples, None) else {
            panic!("peg parameters");
        };
        assert!((p.depth - 0.01).abs() < 1e-9, "{p:?}");
        assert!(p.search_amplitude > 0.0015 && p.search_amplitude <= 0.002);
    }

    #[test]
    fn user_and_empty_segments_have_no_parameters_and_json_is_tagged() {
        let samples = [sample(0.0, Vector3::zeros(), 0.0)];
        assert_eq!(extract(Skill::User, &samples, None), None);
        assert_eq!(extract(Skill::Move, &[], None), None);
        let spec = extract(Skill::Pick, &samples, None).unwrap();
        let json = serde_json::to_value(&spec).unwrap();
        assert_eq!(json["type"], "pick");
        assert_eq!(json["grasp_width"], 0.04);
        let back: SkillSpec = serde_json::from_value(json).unwrap();
        assert_eq!(back, spec);
    }
}
