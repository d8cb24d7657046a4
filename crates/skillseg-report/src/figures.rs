//! The report's own figures: the confusion matrix heat map (Fig. 5) and the comparison of the
//! recognisers with the time-line representation (Fig. 7, Fig. 12). The task plots with skill
//! bands (Figs. 9 and 11) come from `skillseg-plot`.

use crate::ReportError;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use skillseg_core::{Demonstration, Segment, Skill, label_runs, runs_to_segments};
use skillseg_eval::{CONFUSION_LABELS, ConfusionMatrix, Timeline};
use skillseg_plot::skill_color;
use std::ops::Range;

const FONT: &str = "sans-serif";

fn drawing_error<E: std::error::Error + Send + Sync>(err: DrawingAreaErrorKind<E>) -> ReportError {
    ReportError::Figure(err.to_string())
}

fn rgb(skill: Skill) -> RGBColor {
    let (r, g, b) = skill_color(skill);
    RGBColor(r, g, b)
}

/// The row-normalised confusion matrix as a heat map (paper Fig. 5): true labels down, predicted
/// labels across, each cell the share of the row's samples, written in the cell. The abstract
/// `contact` column appears only if something predicted it; true labels without samples are
/// drawn as an empty grey row.
pub fn confusion_svg(matrix: &ConfusionMatrix, title: &str) -> Result<String, ReportError> {
    let shares = matrix.row_normalised();
    let contact_predicted = matrix.counts.iter().any(|row| row[10] > 0);
    let columns = if contact_predicted { 11 } else { 10 };
    let rows = 10;
    let cell = 62i32;
    let left = 140i32;
    let top = 60i32;
    let width = (left + cell * columns as i32 + 30) as u32;
    let height = (top + cell * rows + 120) as u32;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(drawing_error)?;
        let text = |size: u32| (FONT, size).into_font().color(&BLACK);
        root.draw_text(title, &text(20), (14, 14))
            .map_err(drawing_error)?;
        for (i, row) in shares.iter().take(rows as usize).enumerate() {
            let y = top + cell * i as i32;
            let has_samples = matrix.counts[i].iter().any(|&c| c > 0);
            root.draw(&Text::new(
                CONFUSION_LABELS[i].name(),
                (left - 8, y + cell / 2),
                text(15).pos(Pos::new(HPos::Right, VPos::Center)),
            ))
            .map_err(drawing_error)?;
            for (j, &share) in row.iter().take(columns).enumerate() {
                let x = left + cell * j as i32;
                // White to dark blue by share; rows without samples stay grey.
                let fill = if has_samples {
                    let t = share.clamp(0.0, 1.0);
                    RGBColor(
                        (255.0 - 225.0 * t) as u8,
                        (255.0 - 175.0 * t) as u8,
                        (255.0 - 95.0 * t) as u8,
                    )
                } else {
                    RGBColor(225, 225, 225)
                };
                root.draw(&Rectangle::new(
                    [(x, y), (x + cell, y + cell)],
                    fill.filled(),
                ))
                .map_err(drawing_error)?;
                root.draw(&Rectangle::new(
                    [(x, y), (x + cell, y + cell)],
                    BLACK.mix(0.15),
                ))
                .map_err(drawing_error)?;
                if has_samples {
                    let color = if share > 0.55 { WHITE } else { BLACK };
                    root.draw(&Text::new(
                        format!("{share:.2}"),
                        (x + cell / 2, y + cell / 2),
                        (FONT, 15)
                            .into_font()
                            .color(&color)
                            .pos(Pos::new(HPos::Center, VPos::Center)),
                    ))
                    .map_err(drawing_error)?;
                }
            }
        }
        // Column names, rotated so that long names fit under narrow cells.
        let bottom = top + cell * rows;
        for (j, skill) in CONFUSION_LABELS.iter().take(columns).enumerate() {
            let x = left + cell * j as i32 + cell / 2;
            root.draw(&Text::new(
                skill.name(),
                (x, bottom + 8),
                (FONT, 15)
                    .into_font()
                    .transform(FontTransform::Rotate90)
                    .color(&BLACK)
                    .pos(Pos::new(HPos::Left, VPos::Center)),
            ))
            .map_err(drawing_error)?;
        }
        root.draw(&Text::new(
            "rows: ground truth, columns: prediction",
            (left, top - 14),
            text(14),
        ))
        .map_err(drawing_error)?;
        root.present().map_err(drawing_error)?;
    }
    Ok(svg)
}

/// The time segments of per-sample labels of `demo`, for band rows.
pub fn segments_of(demo: &Demonstration, labels: &[Skill]) -> Vec<Segment> {
    runs_to_segments(&label_runs(labels), &demo.times(), demo.end_time())
}

/// One band row of the comparison figure.
#[derive(Clone, Debug)]
pub struct ComparisonRow {
    /// Shown at the left, e.g. `1a symbolic`.
    pub name: String,
    /// The segments to colour.
    pub segments: Vec<Segment>,
}

const ROW_HEIGHT: u32 = 34;
const PANEL_HEIGHT: u32 = 170;
const NAME_AREA: u32 = 190;
const MARGIN_RIGHT: u32 = 20;

type TimeChart<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// A chart of time against a value whose x axis lines up with every other one of the figure.
fn time_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    span: &Range<f64>,
    y: Range<f64>,
    x_labels: u32,
) -> Result<TimeChart<'a, DB>, ReportError> {
    ChartBuilder::on(area)
        .margin_right(MARGIN_RIGHT)
        .margin_top(4)
        .y_label_area_size(NAME_AREA)
        .x_label_area_size(x_labels)
        .build_cartesian_2d(span.clone(), y)
        .map_err(drawing_error)
}

/// The comparison of recognisers on one demonstration (paper Fig. 7) with the time-line
/// representation of \[51\] under it (Fig. 12, top): position z with the notable points marked,
/// one band row per recogniser, and a row of the time-line's unlabelled lines (black) and
/// gripper events (purple).
pub fn comparison_svg(
    demo: &Demonstration,
    rows: &[ComparisonRow],
    timeline: &Timeline,
    title: &str,
) -> Result<String, ReportError> {
    let samples = demo.samples();
    let Some(first) = samples.first() else {
        return Err(ReportError::Figure(
            "the demonstration has no samples".into(),
        ));
    };
    let span = first.time..demo.end_time().max(first.time + 1.0);
    let width = 1300u32;
    let legend_height = 44u32;
    let height = 40 + PANEL_HEIGHT + 40 + ROW_HEIGHT * (rows.len() as u32 + 1) + legend_height;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(drawing_error)?;
        let (title_area, rest) = root.split_vertically(40);
        title_area
            .draw_text(title, &(FONT, 20).into_font().color(&BLACK), (14, 10))
            .map_err(drawing_error)?;
        let (panel, rest) = rest.split_vertically(PANEL_HEIGHT + 40);
        let (bands, legend) = rest.split_vertically(ROW_HEIGHT * (rows.len() as u32 + 1));

        let (low, high) = samples.iter().fold((f64::MAX, f64::MIN), |(lo, hi), s| {
            (lo.min(s.position.z), hi.max(s.position.z))
        });
        let pad = ((high - low) * 0.08).max(1e-3);
        let mut chart = time_chart(&panel, &span, low - pad..high + pad, 40)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .light_line_style(TRANSPARENT)
            .x_desc("time [s]")
            .y_desc("position z [m]")
            .y_labels(4)
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 15))
            .draw()
            .map_err(drawing_error)?;
        // At most two points per pixel column keep a long recording's figure small.
        let stride = (samples.len() / 2400).max(1);
        chart
            .draw_series(LineSeries::new(
                samples
                    .iter()
                    .step_by(stride)
                    .map(|s| (s.time, s.position.z)),
                RGBColor(170, 30, 30).stroke_width(2),
            ))
            .map_err(drawing_error)?;
        let z_at = |t: f64| {
            let i = samples
                .partition_point(|s| s.time < t)
                .min(samples.len() - 1);
            samples[i].position.z
        };
        chart
            .draw_series(
                timeline
                    .notable_points
                    .iter()
                    .map(|&t| Circle::new((t, z_at(t)), 4, BLACK.filled())),
            )
            .map_err(drawing_error)?;

        let row_areas = bands.split_evenly((rows.len() + 1, 1));
        for (row, area) in rows.iter().zip(&row_areas) {
            let mut chart = time_chart(area, &span, 0.0..1.0, 0)?;
            chart
                .draw_series(row.segments.iter().filter_map(|s| {
                    let (start, end) = (s.start.max(span.start), s.end.min(span.end));
                    (start < end)
                        .then(|| Rectangle::new([(start, 0.1), (end, 0.9)], rgb(s.label).filled()))
                }))
                .map_err(drawing_error)?;
            chart
                .draw_series(row.segments.iter().skip(1).map(|s| {
                    PathElement::new([(s.start, 0.1), (s.start, 0.9)], WHITE.stroke_width(1))
                }))
                .map_err(drawing_error)?;
            area.draw_text(&row.name, &(FONT, 16).into_font().color(&BLACK), (8, 9))
                .map_err(drawing_error)?;
        }
        if let Some(area) = row_areas.last() {
            let mut chart = time_chart(area, &span, 0.0..1.0, 0)?;
            chart
                .draw_series(std::iter::once(PathElement::new(
                    [(span.start, 0.5), (span.end, 0.5)],
                    BLACK.mix(0.5).stroke_width(1),
                )))
                .map_err(drawing_error)?;
            chart
                .draw_series(
                    timeline
                        .notable_points
                        .iter()
                        .map(|&t| PathElement::new([(t, 0.15), (t, 0.85)], BLACK.stroke_width(2))),
                )
                .map_err(drawing_error)?;
            chart
                .draw_series(timeline.gripper_events.iter().map(|&t| {
                    PathElement::new(
                        [(t, 0.0), (t, 1.0)],
                        rgb(Skill::CloseGripper).stroke_width(3),
                    )
                }))
                .map_err(drawing_error)?;
            area.draw_text(
                "time-line [51]",
                &(FONT, 16).into_font().color(&BLACK),
                (8, 9),
            )
            .map_err(drawing_error)?;
        }

        let shown: Vec<Skill> = CONFUSION_LABELS
            .iter()
            .copied()
            .filter(|skill| {
                rows.iter()
                    .any(|row| row.segments.iter().any(|s| s.label == *skill))
            })
            .collect();
        let mut x = NAME_AREA as i32;
        for skill in shown {
            legend
                .draw(&Rectangle::new(
                    [(x, 14), (x + 16, 30)],
                    rgb(skill).filled(),
                ))
                .map_err(drawing_error)?;
            legend
                .draw_text(
                    skill.name(),
                    &(FONT, 15).into_font().color(&BLACK),
                    (x + 22, 14),
                )
                .map_err(drawing_error)?;
            x += 30 + 9 * skill.name().len() as i32;
        }
        root.present().map_err(drawing_error)?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use Skill::*;

    #[test]
    fn the_heat_map_writes_every_share() {
        let mut matrix = ConfusionMatrix::default();
        matrix.add(
            &[Slide, Slide, Slide, Contour],
            &[Slide, Contour, Slide, Contour],
        );
        let svg = confusion_svg(&matrix, "test").unwrap();
        assert!(svg.starts_with("<svg"));
        assert!(svg.contains("0.67") && svg.contains("0.33") && svg.contains("1.00"));
        assert!(svg.contains("peg_in_hole"));
        // Nobody predicted the abstract contact, so it has no column.
        assert!(!svg.contains(">contact<"));
    }
}
