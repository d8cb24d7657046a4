//! `skillseg execute`: runs a task program on the simulated robot in the scene its
//! demonstration was recorded in, writes the robot's recording and reports per-skill outcomes;
//! with `--check`, recognises the recording again and compares it with the program.

use crate::commands::segment::model_for;
use crate::data;
use serde::Serialize;
use skillseg_core::{DemoMeta, Demonstration};
use skillseg_exec::{Check, SkillOutcome, check, execute, scene_of};
use skillseg_recognize::TaskProgram;
use skillseg_sim::Robot;
use std::path::PathBuf;
use std::sync::Arc;

/// Arguments of `skillseg execute`.
#[derive(clap::Args)]
pub struct Args {
    /// The task program: the JSON of `skillseg segment --json` (schema 1 or 2), possibly
    /// edited (e.g. a press's `target_force`).
    pub program: PathBuf,
    /// The demonstration the program was recognised from; its scene is read from the
    /// `manifest.json` beside it (written by `skillseg simulate`).
    #[arg(long)]
    pub scene: PathBuf,
    /// Where to write the robot's recording (CSV v1, labelled with the executed skills).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Print the outcomes (and the check) as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Recognise the execution again and compare its sequence with the program's.
    #[arg(long)]
    pub check: bool,
    /// Model for `--check`; without it, the built-in default model.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Seed of the robot's sensor noise and the trajectory models.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// What `--json` prints.
#[derive(Serialize)]
struct Report<'a> {
    success: bool,
    outcomes: &'a [SkillOutcome],
    #[serde(skip_serializing_if = "Option::is_none")]
    check: Option<&'a Check>,
}

/// Runs `skillseg execute`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let program: TaskProgram = skillseg_io::read_json(&args.program)?;
    if program.segments.is_empty() {
        anyhow::bail!("{}: the program has no segments", args.program.display());
    }
    let (scene, setup) = scene_of(&args.scene)?;
    let demo = data::read_demonstration(&args.scene)?;
    let robot = Robot::new(&scene, &setup, args.seed);
    let execution = execute(&program, demo.samples(), robot, args.seed)
        .map_err(|e| anyhow::anyhow!("{}: {e}", args.program.display()))?;
    let meta = DemoMeta {
        source: format!("skillseg execute {}", args.program.display()),
        nominal_rate_hz: Some(setup.rate_hz),
    };
    let recording = Demonstration::new(
        meta,
        execution.samples.clone(),
        Some(execution.labels.clone()),
    )
    .map_err(|e| anyhow::anyhow!("the execution's recording is invalid (a bug): {e}"))?;
    skillseg_io::write_demonstration(&args.output, &recording)?;
    let checked = if args.check {
        let model = Arc::new(model_for(args.model.as_ref(), None)?);
        Some(check(&model, &program, &execution)?)
    } else {
        None
    };
    if args.json {
        let report = Report {
            success: execution.success(),
            outcomes: &execution.outcomes,
            check: checked.as_ref(),
        };
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    println!("{:>3}  {:<14} {:<7} outcome", "#", "skill", "result");
    for o in &execution.outcomes {
        println!(
            "{:>3}  {:<14} {:<7} {}",
            o.segment + 1,
            o.skill.name(),
            if o.success { "ok" } else { "FAILED" },
            o.summary
        );
    }
    let met = execution.outcomes.iter().filter(|o| o.success).count();
    println!(
        "{met} of {} skills met their goals; recording written to {}",
        execution.outcomes.len(),
        args.output.display()
    );
    if let Some(c) = &checked {
        let names =
            |s: &[skillseg_core::Skill]| s.iter().map(|k| k.name()).collect::<Vec<_>>().join(" ");
        println!("program:    {}", names(&c.program));
        println!("recognised: {}", names(&c.recognised));
        println!(
            "sequence {}; C = {:.3}",
            if c.sequence_equal { "equal" } else { "DIFFERS" },
            c.accuracy
        );
    }
    Ok(())
}
