//! The k-shot curve of adaptation on real recordings, for several weights: how the default
//! weight of `skillseg adapt` was chosen.
//!
//! ```sh
//! cargo run --release -p skillseg-report --example k_shot -- \
//!     --real ../shared/data/real/hiro-snap --window-weights 1,3 --weights 1,10,30 --ks 0,1,2,3
//! ```
//!
//! The base model is the built-in default's recipe (simulated users 1-3, seed 42, every task
//! kind, default parameters), its training set passed through the model file's f32 encoding as
//! `skillseg adapt` sees it. For every k and weight: C (mean and worst split), line F1, exact
//! sequences, and for k = 1 C on the held-out simulated users 4-6. `--weights` are those of
//! the segment examples, `--window-weights` those of the window examples; every pair is run.
//! `--paper-features` trains the base model on the paper's features only.

use skillseg_core::Demonstration;
use skillseg_recognize::HeldOutSimulation;
use skillseg_recognize::{
    ExampleWeights, RecognizerParams, StoredTrainingSet, WeightedTrainingSet,
};
use skillseg_report::adaptation::{KShotSettings, k_shot_curve, simulate_held_out};
use skillseg_sim::{SetupFamily, SimParams, TaskKind};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

fn list<T: std::str::FromStr>(text: &str) -> Vec<T> {
    text.split(',')
        .filter_map(|part| part.trim().parse().ok())
        .collect()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut real = PathBuf::from("../shared/data/real/hiro-snap");
    let defaults = skillseg_report::adaptation::DEFAULT_WEIGHTS;
    let mut weights: Vec<u32> = vec![defaults.segments];
    let mut window_weights: Vec<u32> = vec![defaults.windows];
    let mut settings = KShotSettings::default();
    let mut held_out = true;
    let mut params = RecognizerParams::default();
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        let mut value = || args.next().ok_or(format!("{arg} needs a value"));
        match arg.as_str() {
            "--real" => real = PathBuf::from(value()?),
            "--weights" => weights = list(&value()?),
            "--window-weights" => window_weights = list(&value()?),
            "--ks" => settings.ks = list(&value()?),
            "--max-splits" => settings.max_splits = value()?.parse()?,
            "--no-held-out" => held_out = false,
            // The paper's 35 features instead of the default transfer set: a base model that
            // does not transfer to the robot by itself.
            "--paper-features" => params.features = skillseg_recognize::FeatureSet::Paper,
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    let started = Instant::now();
    let recordings: Vec<(String, Demonstration)> = skillseg_io::list_demonstrations(&real)?
        .into_iter()
        .map(|file| {
            let name = file
                .file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
            Ok((name, skillseg_io::read_demonstration(&file)?))
        })
        .collect::<Result<_, skillseg_io::ReadError>>()?;
    let simulation = SimParams {
        users: 3,
        seed: 42,
        rate_hz: 50.0,
        kinds: TaskKind::ALL.to_vec(),
        families: SetupFamily::ALL.to_vec(),
        rate_range: None,
    };
    let training: Vec<Demonstration> = skillseg_sim::simulate(&simulation, &|_, _| {})?
        .into_iter()
        .map(|demo| demo.demonstration)
        .collect();
    let set = params.training_set(&training, &|_, _, _| {})?;
    let base_model = Arc::new(params.fit_set(&set, &|_, _, _| {})?);
    let base = StoredTrainingSet::encode(&WeightedTrainingSet::new(&set)).decode()?;
    let spec = HeldOutSimulation {
        seed: 42,
        rate_hz: 50.0,
        users: vec![4, 5, 6],
        kinds: TaskKind::ALL.iter().map(|k| k.name().to_owned()).collect(),
        families: SetupFamily::ALL
            .iter()
            .map(|f| f.name().to_owned())
            .collect(),
    };
    let held_out_demos = if held_out {
        simulate_held_out(&spec, &|_, _, _| {})?
    } else {
        Vec::new()
    };
    let held_out_named: Vec<(String, &Demonstration)> = held_out_demos
        .iter()
        .map(|d| (d.name.clone(), &d.demonstration))
        .collect();
    if held_out {
        let before = skillseg_report::adaptation::combined_accuracy(
            &base_model,
            &held_out_named,
            &settings.eval,
            "",
            &|_, _, _| {},
        )?;
        println!(
            "held-out simulated users 4-6 ({} files): C {before:.4} before adapting",
            held_out_named.len()
        );
    }
    println!(
        "{} real recordings from {}; base model ready in {:.0} s",
        recordings.len(),
        real.display(),
        started.elapsed().as_secs_f64()
    );
    println!(
        "w_win w_seg  k  splits  C mean  C worst  F1 mean  exact      held-out C worst  s/split"
    );
    let grid = window_weights.iter().flat_map(|&windows| {
        weights
            .iter()
            .map(move |&segments| ExampleWeights { windows, segments })
    });
    for weights in grid {
        let run = KShotSettings {
            weights,
            ..settings.clone()
        };
        let clock = Instant::now();
        let splits = k_shot_curve(
            &params,
            &base_model,
            &base,
            &recordings,
            held_out.then_some(held_out_named.as_slice()),
            &run,
            &|_, _, _| {},
        )?;
        let seconds = clock.elapsed().as_secs_f64() / splits.len().max(1) as f64;
        for &k in &run.ks {
            let of_k: Vec<_> = splits.iter().filter(|s| s.k == k).collect();
            let n = of_k.len().max(1) as f64;
            let mean_c = of_k.iter().map(|s| s.accuracy).sum::<f64>() / n;
            let worst_c = of_k.iter().map(|s| s.accuracy).fold(1.0, f64::min);
            let mean_f1 = of_k.iter().map(|s| s.f1).sum::<f64>() / n;
            let exact: usize = of_k.iter().map(|s| s.exact).sum();
            let files: usize = of_k.iter().map(|s| s.files).sum();
            let held = of_k
                .iter()
                .filter_map(|s| s.held_out)
                .reduce(f64::min)
                .map_or_else(|| "–".to_owned(), |c| format!("{c:.4}"));
            println!(
                "{:>5} {:>5} {k:>2} {:>7} {mean_c:>7.3} {worst_c:>8.3} {mean_f1:>8.3} {:>9} {held:>17} {seconds:>8.1}",
                weights.windows,
                weights.segments,
                of_k.len(),
                format!("{exact}/{files}"),
            );
            if k == 1 {
                for split in &of_k {
                    println!(
                        "          {}: C {:.3}, F1 {:.3}, exact {}/{}",
                        split.trained_on.join(", "),
                        split.accuracy,
                        split.f1,
                        split.exact,
                        split.files
                    );
                }
            }
        }
    }
    println!("done in {:.0} s", started.elapsed().as_secs_f64());
    Ok(())
}
