use crate::progress;
use anyhow::Context;
use rayon::prelude::*;
use skillseg_sim::{Manifest, ManifestEntry, SimParams, SimulatedDemo, parse_kinds};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `skillseg simulate`.
#[derive(clap::Args)]
pub struct Args {
    /// Directory to write the demonstrations and `manifest.json` to (created if missing).
    #[arg(long, short)]
    pub out: PathBuf,
    /// Number of simulated teachers.
    #[arg(long, default_value_t = 6)]
    pub users: u32,
    /// Which recordings: any of batches, stamping, assembly, random, comma-separated.
    #[arg(long, default_value = "batches,stamping,assembly,random")]
    pub kinds: String,
    /// Sampling rate, Hz (20 to 2000).
    #[arg(long, default_value_t = 50.0)]
    pub rate: f64,
    /// Master seed: the same seed gives the same data, bit for bit.
    #[arg(long, default_value_t = 42)]
    pub seed: u64,
    /// Write gzip-compressed `.csv.gz` files.
    #[arg(long)]
    pub gzip: bool,
}

impl Args {
    /// The simulation parameters these arguments ask for.
    pub fn params(&self) -> anyhow::Result<SimParams> {
        let params = SimParams {
            users: self.users,
            seed: self.seed,
            rate_hz: self.rate,
            kinds: parse_kinds(&self.kinds)?,
        };
        params.check()?;
        Ok(params)
    }
}

/// Simulates demonstrations with a progress bar.
pub fn simulate_with_progress(params: &SimParams) -> anyhow::Result<Vec<SimulatedDemo>> {
    let bar = progress::bar("simulating", 0);
    let demos = skillseg_sim::simulate(params, &|done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    })?;
    bar.finish_and_clear();
    Ok(demos)
}

/// Simulates every recording `params` asks for and writes each file as soon as it is made (so
/// memory holds only the recordings in flight, even at 1 kHz), then the manifest; returns the
/// manifest.
pub fn simulate_to_directory(
    params: &SimParams,
    out: &Path,
    gzip: bool,
) -> anyhow::Result<Manifest> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let specs = skillseg_sim::plan(params)?;
    let extension = if gzip { "csv.gz" } else { "csv" };
    let bar = progress::bar("simulating", specs.len());
    let entries = specs
        .par_iter()
        .map(|spec| {
            let demo = skillseg_sim::simulate_spec(params, spec)?;
            let file = format!("{}.{extension}", demo.name);
            skillseg_io::write_demonstration(out.join(&file), &demo.demonstration)?;
            bar.inc(1);
            Ok(ManifestEntry::new(&demo, file))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    bar.finish_and_clear();
    let manifest = Manifest::from_entries(params, entries);
    skillseg_io::write_json(out.join("manifest.json"), &manifest)?;
    Ok(manifest)
}

/// Runs `skillseg simulate`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let started = Instant::now();
    let params = args.params()?;
    let manifest = simulate_to_directory(&params, &args.out, args.gzip)?;
    let samples: usize = manifest.files.iter().map(|f| f.samples).sum();
    let seconds: f64 = manifest.files.iter().map(|f| f.duration_s).sum();
    println!(
        "wrote {} demonstrations ({} users, {samples} samples, {:.1} min of teaching at {} Hz) \
         and manifest.json to {} in {:.1} s",
        manifest.files.len(),
        params.users,
        seconds / 60.0,
        params.rate_hz,
        args.out.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
