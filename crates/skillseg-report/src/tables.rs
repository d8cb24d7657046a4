//! Markdown tables of evaluation results, one formatting for the CLI and the report.

use crate::{Recogniser, Totals};
use skillseg_core::Skill;
use skillseg_eval::{CONFUSION_LABELS, ConfusionMatrix, LineMatch};

/// The paper's per-class recall, the diagonal of Fig. 5 (five-fold cross-validation), for the
/// concrete skills in [`Skill::CONCRETE`] order.
pub const PAPER_RECALL: [(Skill, f64); 10] = [
    (Skill::Move, 0.98),
    (Skill::Press, 0.96),
    (Skill::Slide, 0.73),
    (Skill::Contour, 0.77),
    (Skill::PegInHole, 0.94),
    (Skill::User, 0.98),
    (Skill::Pick, 0.97),
    (Skill::Place, 0.96),
    (Skill::OpenGripper, 0.96),
    (Skill::CloseGripper, 0.97),
];

/// A Markdown table.
pub fn markdown(header: &[&str], rows: &[Vec<String>]) -> String {
    let mut out = format!("| {} |\n|", header.join(" | "));
    for _ in header {
        out.push_str("---|");
    }
    out.push('\n');
    for row in rows {
        out.push_str(&format!("| {} |\n", row.join(" | ")));
    }
    out
}

fn ratio(value: Option<f64>) -> String {
    value.map_or_else(|| "–".to_owned(), |v| format!("{v:.3}"))
}

/// Column names of [`metrics_row`].
pub const METRICS_HEADER: [&str; 10] = [
    "model",
    "recogniser",
    "files",
    "C",
    "C time-weighted",
    "line F1",
    "TP / FP / FN",
    "segments / true",
    "edit distance",
    "exact sequences",
];

/// One row of the metrics table: every metric of one recogniser of one model.
pub fn metrics_row(model: &str, recogniser: Recogniser, totals: &Totals) -> Vec<String> {
    vec![
        model.to_owned(),
        format!("{} {}", recogniser.stage(), recogniser.name()),
        totals.files.to_string(),
        format!("{:.3}", totals.accuracy()),
        format!("{:.3}", totals.time_weighted_accuracy()),
        format!("{:.3}", totals.f1()),
        lines_text(&totals.lines),
        format!("{} / {}", totals.predicted_segments, totals.true_segments),
        totals.edit_distance.to_string(),
        format!("{} / {}", totals.exact_sequences, totals.files),
    ]
}

/// The time-line representation's row of the metrics table: only line F1 applies.
pub fn timeline_row(lines: &LineMatch, files: usize) -> Vec<String> {
    let mut row = vec!["–".to_owned(); METRICS_HEADER.len()];
    row[1] = "time-line [51]".to_owned();
    row[2] = files.to_string();
    row[5] = format!("{:.3}", lines.f1());
    row[6] = lines_text(lines);
    row[7] = format!(
        "{} / {}",
        lines.true_positives + lines.false_positives + files,
        lines.true_positives + lines.false_negatives + files
    );
    row
}

fn lines_text(lines: &LineMatch) -> String {
    format!(
        "{} / {} / {}",
        lines.true_positives, lines.false_positives, lines.false_negatives
    )
}

/// Per-skill recall and precision, with the paper's recall beside them when `with_paper`.
pub fn per_skill_table(matrix: &ConfusionMatrix, with_paper: bool) -> String {
    let mut header = vec!["skill", "recall", "precision"];
    if with_paper {
        header.push("paper recall (Fig. 5)");
    }
    let rows: Vec<Vec<String>> = PAPER_RECALL
        .iter()
        .map(|&(skill, paper)| {
            let mut row = vec![
                skill.name().to_owned(),
                ratio(matrix.recall(skill)),
                ratio(matrix.precision(skill)),
            ];
            if with_paper {
                row.push(format!("{paper:.2}"));
            }
            row
        })
        .collect();
    markdown(&header, &rows)
}

/// The row-normalised confusion matrix as a table (rows: truth; columns: prediction). The
/// `contact` column appears only if something predicted it.
pub fn confusion_table(matrix: &ConfusionMatrix) -> String {
    let shares = matrix.row_normalised();
    let columns = if matrix.counts.iter().any(|row| row[10] > 0) {
        11
    } else {
        10
    };
    let mut header = vec!["truth \\ predicted"];
    header.extend(CONFUSION_LABELS.iter().take(columns).map(|s| s.name()));
    let rows: Vec<Vec<String>> = (0..10)
        .filter(|&i| matrix.counts[i].iter().any(|&c| c > 0))
        .map(|i| {
            let mut row = vec![CONFUSION_LABELS[i].name().to_owned()];
            row.extend(shares[i].iter().take(columns).map(|v| format!("{v:.2}")));
            row
        })
        .collect();
    markdown(&header, &rows)
}

/// A skill sequence as text, e.g. `move, pick, move`.
pub fn sequence_text(skills: &[Skill]) -> String {
    skills
        .iter()
        .map(|s| s.name())
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_markdown_table_has_a_rule_and_one_line_per_row() {
        let table = markdown(&["a", "b"], &[vec!["1".into(), "2".into()]]);
        assert_eq!(table, "| a | b |\n|---|---|\n| 1 | 2 |\n");
    }

    #[test]
    fn the_confusion_table_lists_rows_with_samples() {
        let mut matrix = ConfusionMatrix::default();
        matrix.add(&[Skill::Move, Skill::Press], &[Skill::Move, Skill::Contact]);
        let table = confusion_table(&matrix);
        assert!(table.contains("| contact |"));
        assert!(table.contains("| press | 0.00 | 0.00 |"));
        assert_eq!(table.lines().count(), 4);
    }
}
