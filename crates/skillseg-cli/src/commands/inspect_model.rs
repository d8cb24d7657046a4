//! `skillseg inspect-model`: what a model file holds: settings, training set per skill, and
//! lineage.

use crate::data;
use skillseg_recognize::ModelFile;
use std::path::PathBuf;

/// Arguments of `skillseg inspect-model`.
#[derive(clap::Args)]
pub struct Args {
    /// The model file.
    pub model: PathBuf,
    /// Print the settings as JSON (the `params` object of the file) instead of a summary.
    #[arg(long)]
    pub json: bool,
}

/// Prints the settings that set models apart.
fn print_settings(file: &ModelFile) {
    let params = &file.model.params;
    println!("settings:");
    println!("  search            {:?}", params.mode);
    println!(
        "  window            {} s at {} Hz, labels at the {} sample",
        params.window.length_s(),
        params.feature_rate_hz,
        if params.centre_window_labels {
            "middle"
        } else {
            "newest"
        }
    );
    for (name, svm) in [
        ("window SVM", &params.window_svm),
        ("segment SVM", &params.segment_svm),
    ] {
        println!(
            "  {name:<17} C = {}, γ = {}, probabilities {}",
            svm.c, svm.gamma, svm.probability
        );
    }
    println!(
        "  symbolic          force {} N, torque {} Nm",
        params.symbolic.force_threshold_n, params.symbolic.torque_threshold_nm
    );
    println!(
        "  support vectors   window {}, segment {}",
        file.model.window.support_vectors(),
        file.model.segment.support_vectors()
    );
}

/// Runs `skillseg inspect-model`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let file = data::load_model_file(&args.model)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&file.model.params)?);
        return Ok(());
    }
    println!(
        "{} (format {} version {})",
        args.model.display(),
        file.header.format,
        file.header.version
    );
    println!("trained on: {}", file.trained_on);
    print_settings(&file);
    match file.training_set() {
        Ok(set) => {
            println!("training set (distinct examples, and weighted where they differ):");
            println!("  {:<14} {:>16} {:>16}", "skill", "windows", "segments");
            for count in set.counts() {
                let name = count.skill.map_or("(mixed)", |s| s.name());
                let show = |distinct: usize, weighted: u64| {
                    if weighted == distinct as u64 {
                        distinct.to_string()
                    } else {
                        format!("{distinct} ({weighted})")
                    }
                };
                println!(
                    "  {name:<14} {:>16} {:>16}",
                    show(count.windows, count.weighted_windows),
                    show(count.segments, count.weighted_segments)
                );
            }
        }
        Err(err) => println!("training set: none ({err})"),
    }
    println!("lineage:");
    match &file.lineage.held_out {
        Some(spec) => println!(
            "  held out: {}",
            skillseg_report::adaptation::held_out_description(spec)
        ),
        None => println!("  held out: none recorded"),
    }
    if file.lineage.adaptations.is_empty() {
        println!("  not adapted");
    }
    for (number, adaptation) in file.lineage.adaptations.iter().enumerate() {
        println!(
            "  adaptation {}: {} of {} (sha256 {}), weights: {}",
            number + 1,
            adaptation.created,
            adaptation.base.name,
            adaptation.base.sha256,
            adaptation.weights
        );
        for demo in &adaptation.demonstrations {
            println!(
                "    + {} ({} samples, sha256 {})",
                demo.file, demo.samples, demo.sha256
            );
        }
        if let Some(check) = &adaptation.held_out {
            println!(
                "    held-out C {:.4} → {:.4} on {} ({} files){}",
                check.before,
                check.after,
                check.held_out,
                check.files,
                if check.harmful() { ", a drop" } else { "" }
            );
        }
    }
    Ok(())
}
