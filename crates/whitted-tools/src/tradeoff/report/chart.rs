//! The Pareto plots: render time against an error metric, log-log, one colour per knob, the
//! front joined by a line and its points labelled with their settings, the reference's noise
//! floor as labelled dashed lines; built as a [`Figure`] of the tools' chart module.

use super::io;
use crate::chart::{
    Axis, Figure, Layer, LegendEntry, Line, Panel, Point as Mark, Points, Rgb, Rule, RuleAt, Symbol,
};
use crate::tradeoff::knob::Knob;
use crate::tradeoff::metrics::ImageError;
use crate::tradeoff::sweep::{Point, SweepResult};
use crate::tradeoff::TradeoffError;
use std::path::Path;

pub(super) use crate::chart::significant as nice;

/// Smallest time and error drawn: log axes cannot show zero.
const MIN_TIME: f64 = 1e-4;
/// See [`MIN_TIME`].
const MIN_ERROR: f64 = 1e-7;

/// The axes extend this factor beyond the data on both sides.
const MARGIN: f64 = 1.5;

/// Radii of the points on the front and off it, pixels.
const FRONT_RADIUS: f64 = 7.0;
/// See [`FRONT_RADIUS`].
const RADIUS: f64 = 5.0;

fn colour(knob: Knob) -> Rgb {
    // The base point in black; every other knob its own colour of the shared palette.
    match Knob::ALL.iter().position(|k| *k == knob) {
        Some(0) | None => Rgb::BLACK,
        Some(i) => crate::palette::colour(i - 1),
    }
}

/// The smallest and largest of `values`.
fn extent(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values.fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)))
}

/// `name (log scale)`, or `name (unit, log scale)` when the name ends in a parenthesis.
fn log_title(name: &str) -> String {
    match name.strip_suffix(')') {
        Some(open) => format!("{open}, log scale)"),
        None => format!("{name} (log scale)"),
    }
}

/// A point's mark: its setting as key, its time and error as data, a label if on the front.
fn mark(p: &Point, metric_name: &str, error: f64, on_front: bool) -> Mark {
    let t = p.time();
    Mark {
        x: t,
        y: error,
        key: Some(p.label()),
        hover: format!(
            "{}: {} s, {metric_name} {}{}",
            p.label(),
            nice(t),
            nice(error),
            if on_front {
                " (on the Pareto front)"
            } else {
                ""
            }
        ),
        label: on_front.then(|| p.label()),
        radius: if on_front { FRONT_RADIUS } else { RADIUS },
    }
}

/// A log-log Pareto plot of time against `metric`: every point with its setting as
/// `data-key` and its time and metric as `data-x` and `data-y`, those on the front larger,
/// joined and labelled.
pub fn pareto_figure(
    r: &SweepResult,
    title: &str,
    metric_name: &str,
    metric: &dyn Fn(&ImageError) -> f64,
) -> Figure {
    let at = |p: &Point| (p.time().max(MIN_TIME), metric(&p.error).max(MIN_ERROR));
    let floors = [
        metric(&r.reference.noise.exact).max(MIN_ERROR),
        metric(&r.reference.noise.as_noisy).max(MIN_ERROR),
    ];
    let (x0, x1) = extent(r.points.iter().map(|p| at(p).0));
    let (y0, y1) = extent(r.points.iter().map(|p| at(p).1).chain(floors));
    let front = r.pareto_front(|e| metric(e));
    let on_front = |p: &Point| front.iter().any(|q| std::ptr::eq(*q, p));
    let runs = r.points.iter().map(|p| p.times.len()).max().unwrap_or(0);
    let mut layers = vec![
        // The lower floor's label below its line, the upper's above, so that they keep apart.
        Layer::Rule(Rule {
            at: RuleAt::Y(floors[1]),
            label: "as noisy as the reference".into(),
            colour: Rgb::grey(130),
            below: false,
            row: 0,
        }),
        Layer::Rule(Rule {
            at: RuleAt::Y(floors[0]),
            label: "noise floor (an exact image)".into(),
            colour: Rgb::grey(80),
            below: true,
            row: 0,
        }),
        Layer::Line(Line {
            points: front.iter().map(|p| at(p)).collect(),
            colour: Rgb::BLACK,
            width: 2.0,
            dashed: false,
        }),
    ];
    let mut legend = Vec::new();
    // Front points last, so that they are drawn over the others.
    for front_pass in [false, true] {
        for knob in Knob::ALL {
            let of_knob: Vec<&Point> = r.points.iter().filter(|p| p.knob == knob).collect();
            if !front_pass && !of_knob.is_empty() {
                legend.push(LegendEntry {
                    text: knob.name().into(),
                    colour: colour(knob),
                    symbol: Symbol::Dot,
                });
            }
            let marks: Vec<Mark> = of_knob
                .iter()
                .filter(|p| on_front(p) == front_pass)
                .map(|p| mark(p, metric_name, metric(&p.error), front_pass))
                .collect();
            if !marks.is_empty() {
                layers.push(Layer::Points(Points {
                    series: knob.name().into(),
                    colour: colour(knob),
                    points: marks,
                }));
            }
        }
    }
    legend.push(LegendEntry {
        text: "Pareto front".into(),
        colour: Rgb::BLACK,
        symbol: Symbol::Line,
    });
    Figure {
        width: 1000.0,
        title: title.into(),
        notes: vec![
            "Each point is one setting. On the front (large, labelled): no other setting is both faster and more accurate.".into(),
        ],
        panels: vec![Panel {
            title: None,
            x: Axis::log(
                format!(
                    "render time (s, median of {runs} run{}, log scale)",
                    if runs == 1 { "" } else { "s" }
                ),
                (x0 / MARGIN, x1 * MARGIN),
            ),
            y: Axis::log(log_title(metric_name), (y0 / MARGIN, y1 * MARGIN)),
            height: 500.0,
            layers,
            legend,
            legend_below: false,
        }],
    }
}

/// Writes [`pareto_figure`] to `path`.
pub fn pareto_plot(
    r: &SweepResult,
    title: &str,
    metric_name: &str,
    metric: &dyn Fn(&ImageError) -> f64,
    path: &Path,
) -> Result<(), TradeoffError> {
    pareto_figure(r, title, metric_name, metric)
        .write(path)
        .map_err(|e| io(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_titles_say_log_scale() {
        assert_eq!(log_title("mean FLIP error"), "mean FLIP error (log scale)");
        assert_eq!(
            log_title("RMSE (linear radiance)"),
            "RMSE (linear radiance, log scale)"
        );
    }
}
