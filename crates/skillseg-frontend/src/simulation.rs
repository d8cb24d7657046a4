//! Simulated demonstrations: in memory, or written to a directory with its manifest.

use crate::Progress;
use anyhow::Context;
use rayon::prelude::*;
use skillseg_sim::{Manifest, ManifestEntry, RateRange, SimParams, SimulatedDemo};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Simulates demonstrations, reporting progress as stage `simulating`.
pub fn simulate(params: &SimParams, progress: &dyn Progress) -> anyhow::Result<Vec<SimulatedDemo>> {
    simulate_users(params, |_| true, progress)
}

/// Simulates the demonstrations of the users `keep` accepts, as [`simulate`] does.
pub fn simulate_users(
    params: &SimParams,
    keep: impl Fn(u32) -> bool,
    progress: &dyn Progress,
) -> anyhow::Result<Vec<SimulatedDemo>> {
    Ok(skillseg_sim::simulate_where(
        params,
        |spec| keep(spec.user),
        &|done, total| progress.update("simulating", done, total),
    )?)
}

/// A rate as `skillseg simulate --rate` takes it: a fixed rate in Hz, `random` (50 Hz to
/// 1 kHz) or a range `LOW..HIGH`. A range's files still carry the fixed rate's slot in the
/// manifest as its lower end.
pub fn parse_rate(text: &str) -> anyhow::Result<(f64, Option<RateRange>)> {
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

/// Simulates every recording `params` asks for and writes each file as soon as it is made (so
/// memory holds only the recordings in flight, even at 1 kHz), then the manifest; returns the
/// manifest.
pub fn simulate_to_directory(
    params: &SimParams,
    out: &Path,
    gzip: bool,
    progress: &dyn Progress,
) -> anyhow::Result<Manifest> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let specs = skillseg_sim::plan(params)?;
    let extension = if gzip { "csv.gz" } else { "csv" };
    let done = AtomicUsize::new(0);
    progress.update("simulating", 0, specs.len());
    let entries = specs
        .par_iter()
        .map(|spec| {
            let demo = skillseg_sim::simulate_spec(params, spec)?;
            let file = format!("{}.{extension}", demo.name);
            skillseg_io::write_demonstration(out.join(&file), &demo.demonstration)?;
            let done = done.fetch_add(1, Ordering::Relaxed) + 1;
            progress.update("simulating", done, specs.len());
            Ok(ManifestEntry::new(&demo, file))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let manifest = Manifest::from_entries(params, entries);
    skillseg_io::write_json(out.join("manifest.json"), &manifest)?;
    Ok(manifest)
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
