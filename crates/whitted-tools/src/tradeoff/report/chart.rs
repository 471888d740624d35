//! The Pareto plots: render time against an error metric, log-log, one colour per knob, the
//! front drawn as a line and the reference's noise floor as dashed lines (SVG, `plotters`).

use super::io;
use crate::tradeoff::knob::Knob;
use crate::tradeoff::metrics::ImageError;
use crate::tradeoff::sweep::{Point, SweepResult};
use crate::tradeoff::TradeoffError;
use plotters::coord::combinators::{IntoLogRange, LogCoord};
use plotters::prelude::*;
use std::path::Path;

/// The plotting area: log time across, log error up.
type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<LogCoord<f64>, LogCoord<f64>>>;

/// The legend beside the chart, in pixels.
type Legend<'b> = DrawingArea<SVGBackend<'b>, plotters::coord::Shift>;

/// Smallest time and error drawn: log axes cannot show zero.
const MIN_TIME: f64 = 1e-4;
/// See [`MIN_TIME`].
const MIN_ERROR: f64 = 1e-7;

/// The axes extend this factor beyond the data on both sides.
const MARGIN: f64 = 1.5;

/// The legend's first line, and the height of each.
const LEGEND_TOP: i32 = 40;
/// See [`LEGEND_TOP`].
const LEGEND_LINE: i32 = 22;

fn colour(knob: Knob) -> RGBColor {
    // The base point in black; every other knob its own colour of the shared palette.
    match Knob::ALL.iter().position(|k| *k == knob) {
        Some(0) | None => BLACK,
        Some(i) => crate::palette::colour(i - 1),
    }
}

/// A short tick label: three significant digits, no float noise.
pub(super) fn nice(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if !(1e-3..1e4).contains(&v.abs()) {
        return format!("{v:.0e}");
    }
    let digits = (2 - v.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// The smallest and largest of `values`.
fn extent(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values.fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)))
}

/// A log-log Pareto plot of time against `metric`, the front drawn as a line.
pub fn pareto_plot(
    r: &SweepResult,
    title: &str,
    metric_name: &str,
    metric: &dyn Fn(&ImageError) -> f64,
    path: &Path,
) -> Result<(), TradeoffError> {
    let pts: Vec<(f64, f64, &Point)> = r
        .points
        .iter()
        .map(|p| (p.time().max(MIN_TIME), metric(&p.error).max(MIN_ERROR), p))
        .collect();
    let floors = [
        metric(&r.reference.noise.exact).max(MIN_ERROR),
        metric(&r.reference.noise.as_noisy).max(MIN_ERROR),
    ];
    let (x0, x1) = extent(pts.iter().map(|p| p.0));
    let (y0, y1) = extent(pts.iter().map(|p| p.1).chain(floors));
    let x = x0 / MARGIN..x1 * MARGIN;
    let root = SVGBackend::new(path, (960, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| io(path, e))?;
    let (area, legend) = root.split_horizontally(760);
    let mut chart = ChartBuilder::on(&area)
        .caption(title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d(
            x.clone().log_scale(),
            (y0 / MARGIN..y1 * MARGIN).log_scale(),
        )
        .map_err(|e| io(path, e))?;
    chart
        .configure_mesh()
        .x_desc("render time, seconds (median)")
        .y_desc(metric_name)
        .x_labels(8)
        .y_labels(8)
        .x_label_formatter(&|v| nice(*v))
        .y_label_formatter(&|v| nice(*v))
        .light_line_style(WHITE)
        .draw()
        .map_err(|e| io(path, e))?;
    draw_floors(&mut chart, floors, x).map_err(|e| io(path, e))?;
    let front = r.pareto_front(|e| metric(e));
    draw_points(&mut chart, &pts, &front, metric).map_err(|e| io(path, e))?;
    draw_legend(&legend, r).map_err(|e| io(path, e))?;
    root.present().map_err(|e| io(path, e))?;
    Ok(())
}

type DrawResult = Result<(), DrawingAreaErrorKind<std::io::Error>>;

/// The reference's noise floor across the whole time axis: below the upper line a setting
/// is as close as this reference can tell; the lower one is what an exact image would
/// measure.
fn draw_floors(chart: &mut Chart, floors: [f64; 2], x: std::ops::Range<f64>) -> DrawResult {
    for (y, shade) in floors
        .iter()
        .zip([RGBColor(120, 120, 120), RGBColor(170, 170, 170)])
    {
        chart.draw_series(DashedLineSeries::new(
            [(x.start, *y), (x.end, *y)],
            6,
            4,
            shade.stroke_width(1),
        ))?;
    }
    Ok(())
}

/// The front as a line, then every point, those on the front larger and labelled.
fn draw_points(
    chart: &mut Chart,
    pts: &[(f64, f64, &Point)],
    front: &[&Point],
    metric: &dyn Fn(&ImageError) -> f64,
) -> DrawResult {
    chart.draw_series(LineSeries::new(
        front
            .iter()
            .map(|p| (p.time().max(MIN_TIME), metric(&p.error).max(MIN_ERROR))),
        BLACK.stroke_width(2),
    ))?;
    for (x, y, p) in pts {
        let on_front = front.iter().any(|q| std::ptr::eq(*q, *p));
        let size = if on_front { 6 } else { 4 };
        chart.draw_series(std::iter::once(Circle::new(
            (*x, *y),
            size,
            colour(p.knob).filled(),
        )))?;
        if on_front {
            chart.draw_series(std::iter::once(Text::new(
                p.label(),
                (*x, *y),
                ("sans-serif", 11).into_font(),
            )))?;
        }
    }
    Ok(())
}

/// Every knob the sweep measured with its colour (each knob keeps its line, so legends of
/// different sweeps line up), then what the lines mean.
fn draw_legend(legend: &Legend, r: &SweepResult) -> DrawResult {
    for (i, knob) in Knob::ALL.iter().enumerate() {
        if !r.points.iter().any(|p| p.knob == *knob) {
            continue;
        }
        let y = LEGEND_TOP + i as i32 * LEGEND_LINE;
        legend.draw(&Circle::new((16, y), 5, colour(*knob).filled()))?;
        legend.draw(&Text::new(
            knob.name().to_string(),
            (28, y - 7),
            ("sans-serif", 14).into_font(),
        ))?;
    }
    for (k, text) in [
        "black line: Pareto front",
        "dashed, light: as noisy as",
        "  the reference (at the floor below)",
        "dashed, dark: noise floor",
        "  (what an exact image measures)",
    ]
    .iter()
    .enumerate()
    {
        legend.draw(&Text::new(
            text.to_string(),
            (8, LEGEND_TOP + (Knob::ALL.len() + k) as i32 * LEGEND_LINE),
            ("sans-serif", 13).into_font(),
        ))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(nice(0.0), "0");
        assert_eq!(nice(0.012345), "0.0123");
        assert_eq!(nice(2.0), "2");
        assert_eq!(nice(1e-5), "1e-5");
    }
}
