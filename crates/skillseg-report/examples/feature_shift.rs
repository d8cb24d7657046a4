//! Where real contacts fall among the simulated ones, feature by feature: a diagnosis of
//! transfer, not a test.
//!
//! ```sh
//! cargo run --release -p skillseg-report --example feature_shift -- \
//!     --train SIM_DIR --real ../shared/data/real/hiro-snap [--skill peg_in_hole]
//! ```
//!
//! Every labelled run of a contact skill gives one row of segment features, as training sees
//! it. For each feature of the default feature set the table shows the real rows' median and,
//! per simulated skill (and per setup family for `--skill`), the median and the robust
//! distance `(real median − median) / IQR`: a large distance to the true skill and a small one
//! to another skill is a feature that carries the real contact over to the wrong label.

use skillseg_core::{Skill, label_runs};
use skillseg_features::{FEATURE_COUNT, FEATURE_NAMES, segment_features};
use skillseg_recognize::RecognizerParams;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

type Rows = Vec<[f64; FEATURE_COUNT]>;

/// Contact-skill rows of every labelled file in `dir`, keyed by (skill, family).
fn rows_of(
    dir: &Path,
    params: &RecognizerParams,
) -> Result<BTreeMap<(Skill, String), Rows>, Box<dyn std::error::Error>> {
    let families: BTreeMap<String, String> = std::fs::read_to_string(dir.join("manifest.json"))
        .ok()
        .and_then(|text| serde_json::from_str::<serde_json::Value>(&text).ok())
        .and_then(|manifest| manifest["files"].as_array().cloned())
        .unwrap_or_default()
        .into_iter()
        .filter_map(|entry| {
            Some((
                entry["file"].as_str()?.to_owned(),
                entry["family"].as_str().unwrap_or("bench").to_owned(),
            ))
        })
        .collect();
    let mut rows: BTreeMap<(Skill, String), Rows> = BTreeMap::new();
    for path in skillseg_io::list_demonstrations(dir)? {
        let demo = skillseg_io::read_demonstration(&path)?;
        let Some(labels) = demo.labels() else {
            continue;
        };
        let name = path.file_name().unwrap_or_default().to_string_lossy();
        let family = families
            .get(name.as_ref())
            .cloned()
            .unwrap_or("real".into());
        let derived = params.kinematics().derive(demo.samples());
        for run in label_runs(labels) {
            if !run.label.is_contact() || run.range.len() < 2 {
                continue;
            }
            let mut features = [0.0; FEATURE_COUNT];
            segment_features(&derived[run.range], &mut features);
            rows.entry((run.label, family.clone()))
                .or_default()
                .push(features);
        }
    }
    Ok(rows)
}

/// Median and interquartile range of one column.
fn median_iqr(rows: &[&[f64; FEATURE_COUNT]], column: usize) -> (f64, f64) {
    let mut values: Vec<f64> = rows.iter().map(|row| row[column]).collect();
    values.sort_by(f64::total_cmp);
    let at = |q: f64| values[((values.len() - 1) as f64 * q).round() as usize];
    (at(0.5), at(0.75) - at(0.25))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut train = PathBuf::new();
    let mut real = PathBuf::from("../shared/data/real/hiro-snap");
    let mut focus = Skill::PegInHole;
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        let mut value = || args.next().ok_or(format!("{arg} needs a value"));
        match arg.as_str() {
            "--train" => train = PathBuf::from(value()?),
            "--real" => real = PathBuf::from(value()?),
            "--skill" => focus = value()?.parse()?,
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    let params = RecognizerParams::default();
    let simulated = rows_of(&train, &params)?;
    let real_rows = rows_of(&real, &params)?;
    let real_focus: Vec<&[f64; FEATURE_COUNT]> = real_rows
        .iter()
        .filter(|((skill, _), _)| *skill == focus)
        .flat_map(|(_, rows)| rows)
        .collect();
    if real_focus.is_empty() {
        return Err(format!("no {focus} runs in {}", real.display()).into());
    }
    let mut groups: BTreeMap<String, Vec<&[f64; FEATURE_COUNT]>> = BTreeMap::new();
    for ((skill, family), rows) in &simulated {
        groups
            .entry(skill.name().to_owned())
            .or_default()
            .extend(rows);
        if *skill == focus {
            groups
                .entry(format!("{}@{family}", skill.name()))
                .or_default()
                .extend(rows);
        }
    }
    print!("| feature | real {focus} (n={}) |", real_focus.len());
    for (name, rows) in &groups {
        print!(" {name} (n={}) |", rows.len());
    }
    println!();
    for column in params.features.columns() {
        let (real_median, _) = median_iqr(&real_focus, column);
        print!("| {} | {real_median:.3} |", FEATURE_NAMES[column]);
        for rows in groups.values() {
            let (median, iqr) = median_iqr(rows, column);
            let distance = (real_median - median) / iqr.max(1e-9);
            print!(" {median:.3} ({distance:+.1}) |");
        }
        println!();
    }
    Ok(())
}
