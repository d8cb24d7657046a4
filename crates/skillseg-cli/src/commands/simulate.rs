use crate::progress;
use skillseg_sim::{SimParams, parse_families, parse_kinds};
use std::path::PathBuf;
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
    /// Setup families to spread the recordings over: any of bench, precision, snap, surface,
    /// comma-separated. Each user's recordings rotate through them (see the manifest).
    #[arg(long, default_value = "bench,precision,snap,surface")]
    pub families: String,
    /// Sampling rate, Hz (20 to 2000); `random` draws each file's rate log-uniformly from
    /// 50 Hz to 1 kHz, `LOW..HIGH` from that range.
    #[arg(long, default_value = "50")]
    pub rate: String,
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
        let (rate_hz, rate_range) = skillseg_frontend::parse_rate(&self.rate)?;
        let params = SimParams {
            users: self.users,
            seed: self.seed,
            rate_hz,
            kinds: parse_kinds(&self.kinds)?,
            families: parse_families(&self.families)?,
            rate_range,
        };
        params.check()?;
        Ok(params)
    }
}

/// Runs `skillseg simulate`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let started = Instant::now();
    let params = args.params()?;
    let manifest = progress::with_bars(|bars| {
        skillseg_frontend::simulate_to_directory(&params, &args.out, args.gzip, bars)
    })?;
    let samples: usize = manifest.files.iter().map(|f| f.samples).sum();
    let seconds: f64 = manifest.files.iter().map(|f| f.duration_s).sum();
    let rate = match params.rate_range {
        Some(range) => format!("{}-{} Hz", range.min_hz, range.max_hz),
        None => format!("{} Hz", params.rate_hz),
    };
    let families: Vec<&str> = params.families.iter().map(|f| f.name()).collect();
    let families = families.join(",");
    println!(
        "wrote {} demonstrations ({} users, families {families}, {samples} samples, {:.1} min \
         of teaching at {rate}) and manifest.json to {} in {:.1} s",
        manifest.files.len(),
        params.users,
        seconds / 60.0,
        args.out.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
