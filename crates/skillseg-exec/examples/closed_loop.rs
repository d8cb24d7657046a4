//! The closed loop of issue 12, measured on held-out teachers: the simulated stamping and
//! assembly demonstrations of users 4-6 in every strategy are recognised, their programs run
//! on the simulated robot in the demonstration's scene, and each execution is recognised again.
//! Prints per demonstration and in total:
//!
//! * the share of programs whose every skill met its goal (per-skill outcomes),
//! * the share whose re-recognised sequence equals the program's, and the executions' C,
//! * the same for the demonstrations' own labels as programs (the executor without
//!   recognition errors),
//! * presses whose target force was edited to F: the share whose executed peak is F ± 15 %.
//!
//! ```text
//! cargo run [--release] -p skillseg-exec --example closed_loop [-- --model MODEL.json]
//! ```
//! Without `--model`, the built-in default model (trained on 21 simulated teachers, never
//! users 4-6; cached).

use skillseg_core::{Skill, label_runs};
use skillseg_exec::{Execution, PRESS_TOLERANCE, check, execute};
use skillseg_frontend::default_model::{HELD_OUT_USERS, default_model};
use skillseg_frontend::plain_program;
use skillseg_recognize::{RecognizerModel, TaskProgram};
use skillseg_sim::{
    AssemblyStrategy, Robot, SimParams, SimulatedDemo, StampingStrategy, simulate_assembly,
    simulate_stamping,
};
use skillseg_skills::SkillSpec;
use std::sync::Arc;

/// Seed of the robot's sensor noise and the trajectory models.
const SEED: u64 = 1;
/// The edited press forces, as multiples of the demonstrated one.
const PRESS_SCALES: [f64; 2] = [0.6, 1.6];

/// Tallies of one kind of program.
#[derive(Default)]
struct Tally {
    programs: usize,
    executed: usize,
    sequence_equal: usize,
    accuracy_sum: f64,
}

impl Tally {
    fn add(&mut self, success: bool, sequence_equal: bool, accuracy: f64) {
        self.programs += 1;
        self.executed += usize::from(success);
        self.sequence_equal += usize::from(sequence_equal);
        self.accuracy_sum += accuracy;
    }

    fn print(&self, what: &str) {
        let share = |n: usize| 100.0 * n as f64 / self.programs.max(1) as f64;
        println!(
            "{what}: {} programs; executed successfully {} ({:.1} %); re-recognised sequence \
             equal {} ({:.1} %); mean C {:.3}",
            self.programs,
            self.executed,
            share(self.executed),
            self.sequence_equal,
            share(self.sequence_equal),
            self.accuracy_sum / self.programs.max(1) as f64
        );
    }
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let model = Arc::new(match args.as_slice() {
        [] => default_model(true, &skillseg_frontend::Quiet)?,
        [flag, path] if flag == "--model" => skillseg_frontend::load_model(path.as_ref())?,
        _ => anyhow::bail!("usage: closed_loop [--model MODEL.json]"),
    });
    let params = SimParams::default();
    let mut demos = Vec::new();
    for user in HELD_OUT_USERS {
        for strategy in StampingStrategy::ALL {
            demos.push(simulate_stamping(&params, user, Some(strategy))?);
        }
        for strategy in AssemblyStrategy::ALL {
            demos.push(simulate_assembly(&params, user, Some(strategy))?);
        }
    }

    let (mut recognised, mut truth) = (Tally::default(), Tally::default());
    let (mut presses, mut presses_within, mut worst_press) = (0, 0, 0.0f64);
    println!(
        "{:<40} {:>6} {:>9} {:>6}  {:>9} {:>6}  failed skills (recognised program)",
        "demonstration", "skills", "executed", "C", "truth exe", "C"
    );
    for demo in &demos {
        let name = format!(
            "{} {}",
            demo.name,
            demo.strategy.as_deref().unwrap_or_default()
        );
        let program = model
            .recognize(demo.demonstration.samples())
            .map_err(|e| anyhow::anyhow!("{name}: {e}"))?
            .task;
        let (execution, closed) = run_and_check(&model, &program, demo)?;
        recognised.add(execution.success(), closed.sequence_equal, closed.accuracy);
        let own = truth_program(demo);
        let (own_execution, own_closed) = run_and_check(&model, &own, demo)?;
        truth.add(
            own_execution.success(),
            own_closed.sequence_equal,
            own_closed.accuracy,
        );
        let failed: Vec<String> = execution
            .outcomes
            .iter()
            .filter(|o| !o.success)
            .map(|o| format!("{} {}: {}", o.segment + 1, o.skill.name(), o.summary))
            .collect();
        let mark = |ok: bool, equal: bool| match (ok, equal) {
            (true, true) => "ok  =",
            (true, false) => "ok  ≠",
            (false, true) => "FAIL=",
            (false, false) => "FAIL≠",
        };
        println!(
            "{name:<40} {:>6} {:>9} {:>6.3}  {:>9} {:>6.3}  {}",
            program.segments.len(),
            mark(execution.success(), closed.sequence_equal),
            closed.accuracy,
            mark(own_execution.success(), own_closed.sequence_equal),
            own_closed.accuracy,
            failed.join("; ")
        );
        if !closed.sequence_equal {
            println!("    program    {}", names(&closed.program));
            println!("    recognised {}", names(&closed.recognised));
        }

        for scale in PRESS_SCALES {
            let (edited, targets) = with_press_forces_scaled(&program, scale);
            if targets.is_empty() {
                continue;
            }
            let robot = robot_for(demo);
            let execution = execute(&edited, demo.demonstration.samples(), robot, SEED)
                .map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
            for outcome in execution
                .outcomes
                .iter()
                .filter(|o| o.skill == Skill::Press)
            {
                let (Some(target), Some(peak)) = (outcome.target_force, outcome.achieved_force)
                else {
                    continue;
                };
                let error = (peak - target).abs() / target;
                if error > PRESS_TOLERANCE {
                    println!(
                        "    press {} ×{scale}: peak {peak:.1} N for {target:.1} N",
                        outcome.segment + 1
                    );
                }
                presses += 1;
                presses_within += usize::from(error <= PRESS_TOLERANCE);
                worst_press = worst_press.max(error);
            }
        }
    }
    println!();
    recognised.print("recognised programs (the model's)");
    truth.print("demonstration labels as programs");
    println!(
        "edited presses (target ×{PRESS_SCALES:?} of the demonstrated): {presses_within} of \
         {presses} peak within ±{:.0} % ({:.1} %); worst error {:.1} %",
        PRESS_TOLERANCE * 100.0,
        100.0 * presses_within as f64 / presses.max(1) as f64,
        worst_press * 100.0
    );
    Ok(())
}

fn robot_for(demo: &SimulatedDemo) -> Robot {
    let scene = demo
        .scene
        .as_ref()
        .expect("the simulator records the scene");
    Robot::new(scene, &demo.setup, SEED)
}

fn run_and_check(
    model: &Arc<RecognizerModel>,
    program: &TaskProgram,
    demo: &SimulatedDemo,
) -> anyhow::Result<(Execution, skillseg_exec::Check)> {
    let execution = execute(program, demo.demonstration.samples(), robot_for(demo), SEED)
        .map_err(|e| anyhow::anyhow!("{}: {e}", demo.name))?;
    let closed = check(model, program, &execution)?;
    Ok((execution, closed))
}

/// The program a perfect recogniser would find: the demonstration's own labels.
fn truth_program(demo: &SimulatedDemo) -> TaskProgram {
    let d = &demo.demonstration;
    plain_program(
        &label_runs(d.labels().expect("simulated demonstrations are labelled")),
        d,
    )
}

/// `program` with every press's target force scaled by `scale`, and the new targets.
fn with_press_forces_scaled(program: &TaskProgram, scale: f64) -> (TaskProgram, Vec<f64>) {
    let mut edited = program.clone();
    let mut targets = Vec::new();
    for segment in &mut edited.segments {
        if let Some(SkillSpec::Press(press)) = &mut segment.parameters.specific {
            press.target_force *= scale;
            targets.push(press.target_force);
        }
    }
    (edited, targets)
}

fn names(skills: &[Skill]) -> String {
    skills
        .iter()
        .map(|s| s.name())
        .collect::<Vec<_>>()
        .join(" ")
}
