//! SVG figures of demonstrations and their segmentations, drawn with plotters.
//!
//! [`demonstration_figure`] draws the paper's Fig. 9: position z above, force z and `|f|` below,
//! both shaded with the ground-truth skills, and under them one band row per segmentation (the
//! ground truth first, then e.g. what a recogniser found) so that prediction and truth line up.
//! [`skill_color`] is the one palette of the project; the web UI reuses it.
//!
//! Text is written as SVG `<text>` and shaped by whatever displays the figure. plotters is built
//! without its `ttf`/`ab_glyph` font features, so it estimates text extents itself: no font
//! file is embedded and no system font library (fontconfig, freetype) is needed at run time.

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use skillseg_core::{Demonstration, Sample, Segment, Skill};
use std::ops::Range;
use thiserror::Error;

/// The colour of a skill everywhere in skillseg (figures, web UI), as RGB.
///
/// Based on the Okabe-Ito palette, which stays distinguishable with the common colour vision
/// deficiencies; `move`, the background activity, is a neutral grey.
pub fn skill_color(skill: Skill) -> (u8, u8, u8) {
    match skill {
        Skill::Move => (190, 190, 190),
        Skill::Press => (0, 114, 178),
        Skill::Slide => (86, 180, 233),
        Skill::Contour => (0, 158, 115),
        Skill::PegInHole => (213, 94, 0),
        Skill::User => (204, 121, 167),
        Skill::Pick => (230, 159, 0),
        Skill::Place => (240, 228, 66),
        Skill::OpenGripper => (140, 86, 75),
        Skill::CloseGripper => (127, 60, 141),
        Skill::Contact => (68, 68, 68),
    }
}

/// One row of coloured skill bands under the signal panels.
#[derive(Clone, Copy, Debug)]
pub struct BandRow<'a> {
    /// Shown at the left of the row, e.g. `recognised`.
    pub name: &'a str,
    /// The segments to colour; parts outside the demonstration's time span are cut off.
    pub segments: &'a [Segment],
}

/// Size and title of a figure.
#[derive(Clone, Debug, PartialEq)]
pub struct FigureOptions {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Title; the demonstration's source if `None`.
    pub title: Option<String>,
}

impl Default for FigureOptions {
    fn default() -> Self {
        FigureOptions {
            width: 1200,
            height: 720,
            title: None,
        }
    }
}

/// Why a figure could not be drawn.
#[derive(Debug, Error)]
pub enum PlotError {
    /// There is nothing to plot.
    #[error("the demonstration has no samples to plot")]
    NoSamples,
    /// plotters failed while drawing.
    #[error("cannot draw the figure: {0}")]
    Drawing(String),
}

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for PlotError {
    fn from(err: DrawingAreaErrorKind<E>) -> Self {
        PlotError::Drawing(err.to_string())
    }
}

const FONT: &str = "sans-serif";
const TITLE_HEIGHT: u32 = 36;
const BAND_ROW_HEIGHT: u32 = 30;
const LEGEND_HEIGHT: u32 = 40;
/// Left and right margins and the y-label area are the same for every panel and band row, so
/// that one time maps to one x pixel in all of them.
const MARGIN_LEFT: u32 = 10;
const MARGIN_RIGHT: u32 = 24;
const Y_LABEL_AREA: u32 = 90;
const X_LABEL_AREA: u32 = 40;
/// Font size of the band row names and the legend, pixels (plotters' sizes are 1.24x the SVG's).
const NAME_SIZE: u32 = 17;
/// Opacity of the label shading behind the signals: visible, but the lines stay readable.
const SHADE_OPACITY: f64 = 0.22;
const FORCE_Z_COLOR: RGBColor = RGBColor(0, 90, 160);
const FORCE_NORM_COLOR: RGBColor = RGBColor(20, 20, 20);
const POSITION_COLOR: RGBColor = RGBColor(170, 30, 30);

/// A panel or band row: time in seconds against a value.
type TimeChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

fn rgb(skill: Skill) -> RGBColor {
    let (r, g, b) = skill_color(skill);
    RGBColor(r, g, b)
}

/// Draws the demonstration figure as an SVG document.
///
/// Panels: position z (m) and force z with `|f|` (N, sensor frame) over time, shaded with the
/// ground-truth labels if there are any. Band rows: `truth` (if labelled), then `rows` in order.
/// The legend names every skill that appears.
pub fn demonstration_figure(
    demo: &Demonstration,
    rows: &[BandRow<'_>],
    options: &FigureOptions,
) -> Result<String, PlotError> {
    let samples = demo.samples();
    let Some(first) = samples.first() else {
        return Err(PlotError::NoSamples);
    };
    // A single sample has no period, hence no time span: give it one second.
    let end = demo.end_time();
    let span = first.time..if end > first.time {
        end
    } else {
        first.time + 1.0
    };
    let truth = demo.segments();
    let all_rows: Vec<BandRow<'_>> = truth
        .as_deref()
        .map(|segments| BandRow {
            name: "truth",
            segments,
        })
        .into_iter()
        .chain(rows.iter().copied())
        .collect();
    let shading = truth.as_deref().unwrap_or_default();

    let mut svg = String::new();
    {
        let root =
            SVGBackend::with_string(&mut svg, (options.width, options.height)).into_drawing_area();
        root.fill(&WHITE)?;
        let (title_area, rest) = root.split_vertically(TITLE_HEIGHT);
        let title = options.title.as_deref().unwrap_or(&demo.meta.source);
        title_area.draw_text(title, &(FONT, 20).into_font().color(&BLACK), (14, 10))?;

        let rows_height = BAND_ROW_HEIGHT * all_rows.len() as u32;
        let panels_height = rest
            .dim_in_pixel()
            .1
            .saturating_sub(rows_height + LEGEND_HEIGHT);
        let (panels, rest) = rest.split_vertically(panels_height);
        let (bands_area, legend_area) = rest.split_vertically(rows_height);
        // The lower panel carries the time axis, so it gets that much more height.
        let (position_area, force_area) =
            panels.split_vertically((panels_height.saturating_sub(X_LABEL_AREA)) / 2);

        draw_position_panel(&position_area, samples, &span, shading, options.width)?;
        draw_force_panel(&force_area, samples, &span, shading, options.width)?;
        let row_areas = bands_area.split_evenly((all_rows.len().max(1), 1));
        for (row, area) in all_rows.iter().zip(row_areas) {
            draw_band_row(&area, row, &span)?;
        }
        draw_legend(&legend_area, &all_rows)?;
        root.present()?;
    }
    Ok(svg)
}

/// Keeps, for every pixel column, the lowest and highest point, so that a long recording
/// plots as the same picture with a bounded number of points.
fn decimate(
    samples: &[Sample],
    signal: impl Fn(&Sample) -> f64,
    span: &Range<f64>,
    columns: usize,
) -> Vec<(f64, f64)> {
    let points = samples.iter().map(|s| (s.time, signal(s)));
    if samples.len() <= 4 * columns {
        return points.collect();
    }
    let width = (span.end - span.start) / columns as f64;
    let mut kept = Vec::with_capacity(2 * columns + 2);
    // The current pixel column and its lowest and highest point so far.
    let mut column = usize::MAX;
    let (mut low, mut high) = ((0.0, 0.0), (0.0, 0.0));
    let mut flush = |low: (f64, f64), high: (f64, f64)| {
        // In time order, so the polyline does not double back.
        if low.0 <= high.0 {
            kept.extend([low, high]);
        } else {
            kept.extend([high, low]);
        }
    };
    for point in points {
        let point_column = ((point.0 - span.start) / width) as usize;
        if point_column != column {
            if column != usize::MAX {
                flush(low, high);
            }
            (column, low, high) = (point_column, point, point);
        } else if point.1 < low.1 {
            low = point;
        } else if point.1 > high.1 {
            high = point;
        }
    }
    if column != usize::MAX {
        flush(low, high);
    }
    kept
}

/// A y range that contains `values` with a little headroom, and is never empty.
fn padded_range(values: impl Iterator<Item = f64>) -> Range<f64> {
    let (low, high) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    let pad = ((high - low) * 0.06).max(1e-3);
    (low - pad)..(high + pad)
}

fn plot_columns(width: u32) -> usize {
    width
        .saturating_sub(MARGIN_LEFT + MARGIN_RIGHT + Y_LABEL_AREA)
        .max(1) as usize
}

fn shade<DB: DrawingBackend>(
    chart: &mut TimeChart<'_, DB>,
    segments: &[Segment],
    span: &Range<f64>,
    y: &Range<f64>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    // `move` is the background activity: leaving it unshaded makes the skills stand out.
    let shaded = clipped(segments, span).filter(|(skill, _, _)| *skill != Skill::Move);
    chart.draw_series(shaded.map(|(skill, start, end)| {
        Rectangle::new(
            [(start, y.start), (end, y.end)],
            rgb(skill).mix(SHADE_OPACITY).filled(),
        )
    }))?;
    Ok(())
}

/// The segments' parts inside `span`, as (skill, start, end).
fn clipped<'a>(
    segments: &'a [Segment],
    span: &'a Range<f64>,
) -> impl Iterator<Item = (Skill, f64, f64)> + 'a {
    segments.iter().filter_map(|segment| {
        let start = segment.start.max(span.start);
        let end = segment.end.min(span.end);
        (start < end).then_some((segment.label, start, end))
    })
}

fn panel_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    span: &Range<f64>,
    y: &Range<f64>,
    x_label_area: u32,
) -> Result<TimeChart<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    ChartBuilder::on(area)
        .margin_left(MARGIN_LEFT)
        .margin_right(MARGIN_RIGHT)
        .margin_top(8)
        .y_label_area_size(Y_LABEL_AREA)
        .x_label_area_size(x_label_area)
        .build_cartesian_2d(span.clone(), y.clone())
}

fn draw_position_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    samples: &[Sample],
    span: &Range<f64>,
    shading: &[Segment],
    width: u32,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let y = padded_range(samples.iter().map(|s| s.position.z));
    let mut chart = panel_chart(area, span, &y, 0)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .y_desc("position z [m]")
        .y_labels(5)
        .light_line_style(TRANSPARENT)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 16))
        .draw()?;
    shade(&mut chart, shading, span, &y)?;
    let points = decimate(samples, |s| s.position.z, span, plot_columns(width));
    chart.draw_series(LineSeries::new(points, POSITION_COLOR.stroke_width(2)))?;
    Ok(())
}

fn draw_force_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    samples: &[Sample],
    span: &Range<f64>,
    shading: &[Segment],
    width: u32,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let y = padded_range(
        samples
            .iter()
            .flat_map(|s| [s.force.z, s.force_norm(), 0.0]),
    );
    let mut chart = panel_chart(area, span, &y, X_LABEL_AREA)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_desc("time [s]")
        .y_desc("force [N]")
        .y_labels(5)
        .light_line_style(TRANSPARENT)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 16))
        .draw()?;
    shade(&mut chart, shading, span, &y)?;
    let columns = plot_columns(width);
    for (name, color, signal) in [
        (
            "force z",
            FORCE_Z_COLOR,
            (|s: &Sample| s.force.z) as fn(&Sample) -> f64,
        ),
        ("|f|", FORCE_NORM_COLOR, Sample::force_norm),
    ] {
        chart
            .draw_series(LineSeries::new(
                decimate(samples, signal, span, columns),
                color.stroke_width(2),
            ))?
            .label(name)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 22, y)], color.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .label_font((FONT, 15))
        .draw()?;
    Ok(())
}

fn draw_band_row<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    row: &BandRow<'_>,
    span: &Range<f64>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let mut chart = ChartBuilder::on(area)
        .margin_left(MARGIN_LEFT)
        .margin_right(MARGIN_RIGHT)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(span.clone(), 0.0..1.0)?;
    chart.draw_series(clipped(row.segments, span).map(|(skill, start, end)| {
        Rectangle::new([(start, 0.12), (end, 0.88)], rgb(skill).filled())
    }))?;
    chart.draw_series(std::iter::once(Rectangle::new(
        [(span.start, 0.12), (span.end, 0.88)],
        BLACK.mix(0.35),
    )))?;
    let height = area.dim_in_pixel().1 as i32;
    area.draw_text(
        row.name,
        &(FONT, NAME_SIZE).into_font().color(&BLACK),
        (MARGIN_LEFT as i32 + 4, height / 2 - 8),
    )?;
    Ok(())
}

fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    rows: &[BandRow<'_>],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let shown: Vec<Skill> = Skill::CONCRETE
        .iter()
        .chain([&Skill::Contact])
        .copied()
        .filter(|skill| {
            rows.iter()
                .any(|row| row.segments.iter().any(|s| s.label == *skill))
        })
        .collect();
    let style = (FONT, NAME_SIZE).into_font().color(&BLACK);
    let mut x = (MARGIN_LEFT + Y_LABEL_AREA) as i32;
    for skill in shown {
        area.draw(&Rectangle::new(
            [(x, 14), (x + 16, 30)],
            rgb(skill).filled(),
        ))?;
        area.draw_text(skill.name(), &style, (x + 22, 15))?;
        // A generous estimate of the name's width: the viewer's font decides the real one.
        x += 22 + 9 * skill.name().len() as i32 + 22;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_skill_has_its_own_color() {
        let skills: Vec<Skill> = Skill::CONCRETE
            .iter()
            .chain([&Skill::Contact])
            .copied()
            .collect();
        for (i, a) in skills.iter().enumerate() {
            for b in &skills[i + 1..] {
                assert_ne!(skill_color(*a), skill_color(*b), "{a} and {b}");
            }
        }
    }
}
