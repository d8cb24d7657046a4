use crate::progress;
use anyhow::Context;
use rayon::prelude::*;
use skillseg_sim::{
    Manifest, ManifestEntry, RateRange, SimParams, SimulatedDemo, parse_families, parse_kinds,
};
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
        let (rate_hz, rate_range) = parse_rate(&self.rate)?;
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

/// `--rate`: a fixed rate, `random` (50 Hz to 1 kHz) or a range `LOW..HIGH`. A range's
/// files still carry the fixed rate's slot in the manifest as its lower end.
fn parse_rate(text: &str) -> anyhow::Result<(f64, Option<RateRange>)> {
    let number = |s: &str| -> anyhow::Result<f64> {
        s.trim()
            .parse::<f64>()
            .map_err(|_| anyhow::anyhow!("--rate {text:?}: expected Hz, `random` or LOW..HIGH"))
    };
    let text = text.trim();
    if text == "random" {
        return Ok((RateRange::TYPICAL.min_hz, Some(RateRange::TYPICAL)));
    }
    if let Some((low, high)) = text.split_once("..") {
        let range = RateRange {
            min_hz: number(low)?,
            max_hz: number(high)?,
        };
        return Ok((range.min_hz, Some(range)));
    }
    Ok((number(text)?, None))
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_parse_as_fixed_random_or_a_range() {
        assert_eq!(parse_rate("200").unwrap(), (200.0, None));
        assert_eq!(
            parse_rate("random").unwrap(),
            (50.0, Some(RateRange::TYPICAL))
        );
        let (_, range) = parse_rate("100..400").unwrap();
        assert_eq!(
            range,
            Some(RateRange {
                min_hz: 100.0,
                max_hz: 400.0
            })
        );
        assert!(parse_rate("fast").is_err());
    }
}
