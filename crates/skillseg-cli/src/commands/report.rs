use crate::progress::StageBars;
use skillseg_report::{ReportSettings, write_report};
use std::path::PathBuf;

/// Arguments of `skillseg report`.
#[derive(clap::Args)]
pub struct Args {
    /// Directory to write `report.md` and its SVG figures into.
    #[arg(long, short)]
    pub out: PathBuf,
    /// The small setting: two training users with batches only, two test users with the
    /// stamping and assembly tasks, two real recordings.
    #[arg(long)]
    pub quick: bool,
    /// Simulation seed.
    #[arg(long, default_value_t = 42)]
    pub seed: u64,
    /// Directory of the real HIRO recordings; by default `../shared/data/real/hiro-snap` next to
    /// the repository (or the current directory).
    #[arg(long)]
    pub real_data: Option<PathBuf>,
}

/// Where the real recordings live when not given: beside the repository the binary was built
/// from, else relative to the current directory. The first candidate that exists, else the
/// repository's, so that the report names where it looked.
fn default_real_data() -> PathBuf {
    let relative = PathBuf::from("../shared/data/real/hiro-snap");
    let beside_repository = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(&relative);
    [beside_repository.clone(), relative]
        .into_iter()
        .find(|candidate| candidate.is_dir())
        .map_or(beside_repository, |found| {
            found.canonicalize().unwrap_or(found)
        })
}

/// Runs `skillseg report`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let real_data = args.real_data.unwrap_or_else(default_real_data);
    if !real_data.is_dir() {
        eprintln!(
            "warning: the real recordings are absent ({} does not exist); the report says so",
            real_data.display()
        );
    }
    let settings = ReportSettings {
        seed: args.seed,
        ..ReportSettings::new(args.quick, Some(real_data))
    };
    let bars = StageBars::default();
    let outcome = write_report(&settings, &args.out, &|stage, done, total| {
        bars.update(stage, done, total);
    });
    bars.finish();
    let outcome = outcome?;
    for target in &outcome.targets {
        let verdict = match target.met {
            Some(true) => "met",
            Some(false) => "NOT met",
            None => "not measured",
        };
        println!("{:<60} {:<40} {verdict}", target.target, target.measured);
    }
    println!(
        "wrote {} and {} figures",
        outcome.report.display(),
        outcome.figures.len()
    );
    Ok(())
}
