//! Executing the ground-truth programs of simulated demonstrations: every skill meets its
//! goal, the recording is labelled with the executed skills, an edited press force is the
//! executed peak, and GMR reproduces the demonstrated free motions.

use skillseg_core::{Skill, label_runs};
use skillseg_exec::{MotionModel, execute};
use skillseg_frontend::plain_program;
use skillseg_recognize::TaskProgram;
use skillseg_sim::{
    AssemblyStrategy, Robot, SimParams, SimulatedDemo, StampingStrategy, simulate_assembly,
    simulate_stamping,
};
use skillseg_skills::SkillSpec;

/// The program a perfect recogniser would find: the demonstration's own labels.
fn truth_program(demo: &SimulatedDemo) -> TaskProgram {
    let d = &demo.demonstration;
    plain_program(
        &label_runs(d.labels().expect("simulated demos are labelled")),
        d,
    )
}

fn run(demo: &SimulatedDemo) -> skillseg_exec::Execution {
    let scene = demo
        .scene
        .as_ref()
        .expect("the simulator records the scene");
    let robot = Robot::new(scene, &demo.setup, 7);
    let program = truth_program(demo);
    let execution = execute(&program, demo.demonstration.samples(), robot, 0).unwrap();
    for o in &execution.outcomes {
        eprintln!(
            "{} {:>2} {:<14} {} ({})",
            demo.name,
            o.segment,
            o.skill.name(),
            if o.success { "ok  " } else { "FAIL" },
            o.summary
        );
    }
    execution
}

#[test]
fn stamping_executes_with_every_skill_met_and_the_program_sequence() {
    let params = SimParams::default();
    let demo = simulate_stamping(&params, 4, Some(StampingStrategy::ExtraPress)).unwrap();
    let execution = run(&demo);
    assert!(execution.success());
    assert_eq!(execution.sequence(), demo.sequence());
    assert_eq!(execution.labels.len(), execution.samples.len());
    let presses: Vec<_> = execution
        .outcomes
        .iter()
        .filter(|o| o.skill == Skill::Press)
        .collect();
    assert!(presses.len() >= 2);
}

#[test]
fn assembly_executes_with_every_skill_met_and_the_program_sequence() {
    let params = SimParams::default();
    let demo =
        simulate_assembly(&params, 5, Some(AssemblyStrategy::ExtraPressClosedPress)).unwrap();
    let execution = run(&demo);
    assert!(execution.success());
    assert_eq!(execution.sequence(), demo.sequence());
}

#[test]
fn gmr_reproduces_demonstrated_free_motions_within_a_centimetre_rms() {
    let params = SimParams::default();
    let demo = simulate_stamping(&params, 6, None).unwrap();
    let samples = demo.demonstration.samples();
    let runs = label_runs(demo.demonstration.labels().unwrap());
    let mut checked = 0;
    for run in runs
        .iter()
        .filter(|r| r.label == Skill::Move && r.range.len() > 10)
    {
        let motion = &samples[run.range.clone()];
        let model = MotionModel::fit(&[motion], 0).unwrap();
        let t0 = motion[0].time;
        let squared: f64 = motion
            .iter()
            .map(|s| (model.at(s.time - t0).0 - s.position).norm_squared())
            .sum();
        let rms = (squared / motion.len() as f64).sqrt();
        eprintln!(
            "move of {:.2} s: GMR rms {:.2} mm",
            model.duration(),
            rms * 1000.0
        );
        assert!(rms < 0.01, "rms {rms}");
        checked += 1;
    }
    assert!(checked >= 3);
}

/// The largest contact force of the samples labelled `skill`'s `run`-th run, measured from the
/// recording alone: the base-frame force minus the one at the run's start, each a mean of three
/// samples against sensor spikes.
fn recorded_peak(execution: &skillseg_exec::Execution, skill: Skill, run: usize) -> f64 {
    let range = label_runs(&execution.labels)
        .into_iter()
        .filter(|r| r.label == skill)
        .nth(run)
        .expect("the run was executed")
        .range;
    let forces: Vec<_> = execution.samples[range]
        .iter()
        .map(|s| s.force_in_base())
        .collect();
    let baseline = forces[0];
    forces
        .windows(3)
        .map(|w| ((w[0] + w[1] + w[2]) / 3.0 - baseline).norm())
        .fold(0.0, f64::max)
}

#[test]
fn an_edited_press_force_is_the_executed_peak_within_15_percent() {
    let params = SimParams::default();
    let demo = simulate_stamping(&params, 5, None).unwrap();
    let scene = demo.scene.as_ref().unwrap();
    for force in [8.0, 30.0] {
        let mut program = truth_program(&demo);
        let mut edited = 0;
        for segment in &mut program.segments {
            if let Some(SkillSpec::Press(press)) = &mut segment.parameters.specific {
                press.target_force = force;
                edited += 1;
            }
        }
        assert!(edited >= 2);
        let robot = Robot::new(scene, &demo.setup, 3);
        let execution = execute(&program, demo.demonstration.samples(), robot, 0).unwrap();
        for run in 0..edited {
            let peak = recorded_peak(&execution, Skill::Press, run);
            eprintln!("press {run} edited to {force} N: executed peak {peak:.2} N");
            assert!(
                (peak - force).abs() <= 0.15 * force,
                "press {run}: peak {peak} N for {force} N"
            );
        }
    }
}

/// The demonstration where user 4 closes the gripper while lowering it onto the part and
/// presses from there, its ground-truth program, and the close_gripper run's samples.
fn closing_onto_the_part() -> (SimulatedDemo, TaskProgram, std::ops::Range<usize>) {
    let params = SimParams::default();
    let demo =
        simulate_assembly(&params, 4, Some(AssemblyStrategy::TwoSlidesCloseOntoPress)).unwrap();
    let program = truth_program(&demo);
    let closing = program
        .segments
        .iter()
        .find(|s| s.label == Skill::CloseGripper)
        .map(|s| s.start_index..s.end_index)
        .expect("the strategy closes the gripper onto the part");
    (demo, program, closing)
}

/// The executed close_gripper run's samples.
fn executed_closing(execution: &skillseg_exec::Execution) -> &[skillseg_core::Sample] {
    let run = label_runs(&execution.labels)
        .into_iter()
        .find(|r| r.label == Skill::CloseGripper)
        .expect("close_gripper was executed");
    &execution.samples[run.range]
}

#[test]
fn closing_the_gripper_lowers_the_tool_onto_the_part_as_demonstrated() {
    let (demo, program, closing) = closing_onto_the_part();
    let demonstrated = &demo.demonstration.samples()[closing];
    let descent = demonstrated[0].position.z - demonstrated[demonstrated.len() - 1].position.z;
    // The fingers close during a quick descent of about a centimetre onto the part.
    assert!(descent > 0.008, "demonstrated descent {descent} m");
    let robot = Robot::new(demo.scene.as_ref().unwrap(), &demo.setup, 7);
    let execution = execute(&program, demo.demonstration.samples(), robot, 0).unwrap();
    let executed = executed_closing(&execution);
    let end = executed[executed.len() - 1].position;
    let want = demonstrated[demonstrated.len() - 1].position;
    // The descent's own inertia is no contact: the tool goes all the way down.
    assert!(
        (end - want).norm() < 0.002,
        "closing ended {:.1} mm from the demonstrated pose",
        (end - want).norm() * 1000.0
    );
}

#[test]
fn closing_the_gripper_stops_at_a_contact_the_demonstration_did_not_make() {
    let (demo, program, closing) = closing_onto_the_part();
    // The same closing, but with a descent three times as deep: 2-3 cm into the part.
    let mut samples = demo.demonstration.samples().to_vec();
    let top = samples[closing.start].position.z;
    for sample in &mut samples[closing.clone()] {
        sample.position.z = top - 3.0 * (top - sample.position.z);
    }
    let robot = Robot::new(demo.scene.as_ref().unwrap(), &demo.setup, 7);
    let execution = execute(&program, &samples, robot, 0).unwrap();
    let executed = executed_closing(&execution);
    // The force the closing is left with (its last 0.2 s; the touchdown's impact is physics).
    let settled = |run: &[skillseg_core::Sample]| {
        let last = &run[run.len() - 10..];
        last.iter()
            .map(|s| (s.force_in_base() - run[0].force_in_base()).norm())
            .sum::<f64>()
            / last.len() as f64
    };
    let demonstrated = settled(&demo.demonstration.samples()[closing]);
    let pushed = settled(executed);
    // Followed to the end, the deeper descent would push with some 50 N (2.5 kN/m × 2 cm).
    assert!(
        pushed < demonstrated,
        "closing left pushing {pushed:.1} N (demonstrated {demonstrated:.1} N)"
    );
}

/// The largest contact force of a free motion `run`, N, measured from its middle sample
/// (in the air, carrying the held part's weight: its ends may still or already be loaded).
fn largest_contact(run: &[skillseg_core::Sample]) -> f64 {
    let in_the_air = run[run.len() / 2].force_in_base();
    run.iter()
        .map(|s| (s.force_in_base() - in_the_air).norm())
        .fold(0.0, f64::max)
}

#[test]
fn picking_follows_the_demonstrated_motion_so_the_part_is_set_down_as_demonstrated() {
    let params = SimParams::default();
    // User 5 moves the tool by about 3 mm while the fingers close on the stamp.
    let demo = simulate_stamping(&params, 5, Some(StampingStrategy::Instructed)).unwrap();
    let execution = run(&demo);
    let demonstrated = demo.demonstration.samples();
    // The move that sets the stamp down for the place.
    let runs = |labels: &[Skill]| {
        let runs = label_runs(labels);
        let place = runs.iter().position(|r| r.label == Skill::Place).unwrap();
        runs[place - 1].range.clone()
    };
    let into_place = runs(demo.demonstration.labels().unwrap());
    let executed_into_place = runs(&execution.labels);
    // Grasped where the demonstration grasped it, the stamp touches the table where the
    // demonstrated one did. Gripped 2 mm lower (the tool held still while the fingers closed),
    // it landed early and was dragged 4 mm over the table: 8.6 N.
    let pushed = largest_contact(&execution.samples[executed_into_place]);
    let demonstrated_push = largest_contact(&demonstrated[into_place]);
    assert!(
        pushed < demonstrated_push + 2.0,
        "the move into the place pushed {pushed:.1} N (demonstrated {demonstrated_push:.1} N)"
    );
}

#[test]
fn a_slide_lasts_as_long_as_the_demonstrated_one() {
    let (demo, _, _) = closing_onto_the_part();
    let execution = run(&demo);
    let durations = |samples: &[skillseg_core::Sample], labels: &[Skill]| -> Vec<f64> {
        label_runs(labels)
            .into_iter()
            .filter(|r| r.label == Skill::Slide)
            .map(|r| samples[r.range.end - 1].time - samples[r.range.start].time)
            .collect()
    };
    let demonstrated = durations(
        demo.demonstration.samples(),
        demo.demonstration.labels().unwrap(),
    );
    let executed = durations(&execution.samples, &execution.labels);
    assert_eq!(executed.len(), 2);
    // The executor's own loading and unloading take the place of the demonstrated ones
    // instead of adding to them (which made the slides 0.6 s longer and slower).
    for (executed, demonstrated) in executed.iter().zip(&demonstrated) {
        assert!(
            (executed - demonstrated).abs() < 0.25,
            "slide of {executed:.2} s for {demonstrated:.2} s demonstrated"
        );
    }
}

/// User 4's last press in `stray_presses` puts the open fingers on the glued surface beside
/// the placed part: a fingertip rubs along the part's side on the way down and up.
#[test]
fn a_press_beside_a_part_reaches_its_force_and_backs_off_as_demonstrated() {
    let params = SimParams::default();
    let demo = simulate_assembly(&params, 4, Some(AssemblyStrategy::StrayPresses)).unwrap();
    let execution = run(&demo);
    let press = execution
        .outcomes
        .iter()
        .rfind(|o| o.skill == Skill::Press)
        .unwrap();
    let (target, peak) = (press.target_force.unwrap(), press.achieved_force.unwrap());
    // The side neither stops the approach short of the surface nor adds its push to the peak.
    assert!(
        (peak - target).abs() <= 0.15 * target,
        "peak {peak} N for {target} N"
    );
    // It ends where the demonstrated press did, clear of the surface, not 3 cm below.
    assert!(press.final_pose_error < 0.01, "{press:?}");
    assert!(execution.success());
    assert_eq!(execution.sequence(), demo.sequence());
}
