use crate::commands::evaluate::ScoringArgs;
use crate::commands::segment::model_for;
use crate::commands::train::SearchChoice;
use skillseg_core::Skill;
use skillseg_eval::{Timeline, match_lines, segmentation_lines, skill_sequence};
use skillseg_recognize::expand;
use skillseg_report::tables::{markdown, sequence_text};
use skillseg_report::{ComparisonRow, FileEvaluation, Recogniser, comparison_svg, segments_of};
use std::path::PathBuf;
use std::sync::Arc;

/// Arguments of `skillseg compare`.
#[derive(clap::Args)]
pub struct Args {
    /// Demonstration CSV (or .csv.gz); with labels, every row is scored.
    pub file: PathBuf,
    /// Model file; without it, the built-in default model.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Override the model's search of the segments pool.
    #[arg(long, value_enum)]
    pub search: Option<SearchChoice>,
    #[command(flatten)]
    pub scoring: ScoringArgs,
    /// The SVG to write; `<file stem>-compare.svg` in the current directory by default.
    #[arg(long, short)]
    pub output: Option<PathBuf>,
}

/// Runs `skillseg compare`: the symbolic (1a), window (1b) and combined (4) recognisers side by
/// side as in the paper's Fig. 7, with the time-line representation of \[51\] under them.
pub fn run(args: Args) -> anyhow::Result<()> {
    let settings = args.scoring.settings()?;
    let demo = crate::data::read_demonstration(&args.file)?;
    let model = Arc::new(model_for(args.model.as_ref(), args.search)?);
    let name = args
        .file
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let stem = name
        .trim_end_matches(".gz")
        .trim_end_matches(".csv")
        .to_owned();
    let output = args
        .output
        .unwrap_or_else(|| PathBuf::from(format!("{stem}-compare.svg")));
    let timeline = Timeline::of(demo.samples(), settings.timeline_epsilon);

    // Per recogniser: its labels and, for a labelled file, its metrics.
    let (labels, evaluation): ([Vec<Skill>; 3], Option<FileEvaluation>) = if demo.labels().is_some()
    {
        let evaluation = FileEvaluation::compute(&model, &name, &demo, &settings)?;
        (evaluation.predictions.clone(), Some(evaluation))
    } else {
        let recognition = model
            .recognize(demo.samples())
            .map_err(|err| anyhow::anyhow!("{}: {err}", args.file.display()))?;
        (Recogniser::ALL.map(|r| expand(&r.runs(&recognition))), None)
    };

    let mut rows = Vec::new();
    if let Some(truth) = demo.labels() {
        rows.push(ComparisonRow {
            name: "truth".into(),
            segments: segments_of(&demo, truth),
        });
    }
    let mut table = Vec::new();
    for (recogniser, predicted) in Recogniser::ALL.iter().zip(&labels) {
        let row_name = format!("{} {}", recogniser.stage(), recogniser.name());
        rows.push(ComparisonRow {
            name: row_name.clone(),
            segments: segments_of(&demo, predicted),
        });
        let sequence = skill_sequence(predicted);
        let mut row = vec![row_name, sequence.len().to_string()];
        if let Some(evaluation) = &evaluation {
            let m = evaluation.metrics(*recogniser);
            row.extend([
                format!("{:.3}", m.accuracy),
                format!("{:.3}", m.lines.f1()),
                m.sequence_edit_distance.to_string(),
            ]);
        }
        row.push(sequence_text(&sequence));
        table.push(row);
    }
    let mut timeline_row = vec![
        "time-line [51]".to_owned(),
        (timeline.lines().len() + 1).to_string(),
    ];
    if let Some(truth) = demo.labels() {
        let lines = match_lines(
            &segmentation_lines(&demo.times(), truth),
            &timeline.lines(),
            settings.tolerance,
        );
        timeline_row.extend(["–".to_owned(), format!("{:.3}", lines.f1()), "–".to_owned()]);
    }
    timeline_row.push(format!(
        "{} notable points, {} gripper events",
        timeline.notable_points.len(),
        timeline.gripper_events.len()
    ));
    table.push(timeline_row);
    let header: &[&str] = if evaluation.is_some() {
        &[
            "recogniser",
            "segments",
            "C",
            "line F1",
            "edit distance",
            "sequence",
        ]
    } else {
        &["recogniser", "segments", "sequence"]
    };
    if let Some(truth) = demo.labels() {
        let sequence = skill_sequence(truth);
        println!(
            "{name}: truth has {} segments: {}\n",
            sequence.len(),
            sequence_text(&sequence)
        );
    }
    println!("{}", markdown(header, &table));
    let svg = comparison_svg(
        &demo,
        &rows,
        &timeline,
        &format!("{name}: recognisers and time-line"),
    )?;
    skillseg_io::write_atomic(&output, |out| out.write_all(svg.as_bytes()))?;
    eprintln!("wrote {}", output.display());
    Ok(())
}
