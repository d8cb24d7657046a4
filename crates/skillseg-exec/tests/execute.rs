//! Executing the ground-truth programs of simulated demonstrations: every skill meets its
//! goal, the recording is labelled with the executed skills, and GMR reproduces the
//! demonstrated free motions.

use skillseg_core::{Skill, label_runs};
use skillseg_exec::{MotionModel, execute};
use skillseg_recognize::TaskProgram;
use skillseg_recognize::task::{Stage, TASK_SCHEMA_VERSION, task_segments};
use skillseg_sim::{
    AssemblyStrategy, Robot, SimParams, SimulatedDemo, StampingStrategy, simulate_assembly,
    simulate_stamping,
};

/// The program a perfect recogniser would find: the demonstration's own labels.
fn truth_program(demo: &SimulatedDemo) -> TaskProgram {
    let d = &demo.demonstration;
    let runs = label_runs(d.labels().expect("simulated demos are labelled"));
    TaskProgram {
        schema_version: TASK_SCHEMA_VERSION,
        segments: task_segments(&runs, d.samples(), d.end_time(), Stage::Final),
    }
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
