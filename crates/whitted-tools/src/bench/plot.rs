//! The charts of a [`BenchReport`], as [`Figure`]s of the tools' chart module: ray
//! throughput per subject per scene (one chart per workload); for each procedural series,
//! per-ray cost against triangle count (log x axis, linear cost, so that a logarithmic
//! growth is a straight line; Embree and obvhs in separate panels, each line with its fitted
//! slope in the legend and the triangle counts where the structures outgrow the caches
//! marked) and build time against triangle count (log-log, with the fitted exponent).
//! [`figures`] builds them, [`write_all`] writes them as SVG files.

use super::report::series::{boundaries, build_fit, cost_fit, crossing, Boundary};
use super::{BenchError, BenchReport, Mode, SceneResult, Series, Subject, Workload};
use crate::chart::{
    count, significant, Axis, Bar, Bars, Figure, Layer, LegendEntry, Line, Panel, Point, Points,
    Rgb, Rule, RuleAt, Symbol,
};
use crate::machine::Cache;
use crate::palette::colour;
use crate::stats::median;
use std::path::{Path, PathBuf};

/// Width of every bench chart, pixels: room for the plot and a legend of long labels.
const WIDTH: f64 = 1100.0;
/// Radius of the measured points, pixels: large enough to hover.
const RADIUS: f64 = 5.0;
/// Grey of the cache lines and the fits' legend entry.
const GREY: Rgb = Rgb::grey(105);

/// Grouped bars: one group per scene, one bar per subject (batched calls, all threads).
fn throughput_figure(r: &BenchReport, w: Workload) -> Figure {
    let threads = r.env.threads.max(1);
    let subjects = r.scene_subjects();
    let value = |s: &SceneResult, c: Subject| s.find(c, w, Mode::Batch, threads).map(|t| t.mrays());
    let ymax = r
        .scenes
        .iter()
        .flat_map(|s| subjects.iter().filter_map(move |&c| value(s, c)))
        .fold(0.0, f64::max)
        .max(1e-3)
        * 1.1;
    let names: Vec<String> = r.scenes.iter().map(|s| s.name.clone()).collect();
    let layers = subjects
        .iter()
        .enumerate()
        .map(|(ci, &c)| {
            Layer::Bars(Bars {
                series: c.label(),
                colour: colour(ci),
                slot: ci,
                slots: subjects.len(),
                bars: r
                    .scenes
                    .iter()
                    .enumerate()
                    .filter_map(|(si, s)| {
                        let v = value(s, c)?;
                        Some(Bar {
                            category: si,
                            value: v,
                            key: Some(format!("{}/{}", s.name, c.label())),
                            hover: format!("{}, {c}: {} Mrays/s", s.name, significant(v)),
                        })
                    })
                    .collect(),
            })
        })
        .collect();
    Figure {
        width: WIDTH,
        title: format!("{} rays: throughput with {threads} threads", w.name()),
        notes: vec![format!(
            "Million rays per second of each subject on each scene (batched calls, all {threads} threads); higher is faster."
        )],
        panels: vec![Panel {
            x: Axis::categories("scene", names),
            y: Axis::linear("throughput (Mrays/s)", (0.0, ymax)),
            height: 420.0,
            layers,
            legend: subjects
                .iter()
                .enumerate()
                .map(|(ci, c)| LegendEntry {
                    text: c.label(),
                    colour: colour(ci),
                    symbol: Symbol::Swatch,
                })
                .collect(),
            ..Panel::default()
        }],
    }
}

/// The colour of a subject in the series' charts: by its place in `all`, so that a subject
/// keeps its colour across panels and charts.
fn colour_of(all: &[Subject], c: Subject) -> Rgb {
    colour(all.iter().position(|&x| x == c).unwrap_or(0))
}

/// The log-scaled x range around the series' triangle counts.
fn x_range(s: &Series) -> (f64, f64) {
    let lo = s.sizes.first().map_or(1.0, |x| x.triangles as f64).max(1.0);
    let hi = s.sizes.last().map_or(1.0, |x| x.triangles as f64).max(lo);
    (lo / 1.4, hi * 1.4)
}

/// A subject's measured points, each with its data and hover text (`unit` after the value).
fn points(c: Subject, colour: Rgb, pts: &[(f64, f64)], unit: &str) -> Layer {
    Layer::Points(Points {
        series: c.label(),
        colour,
        points: pts
            .iter()
            .map(|&(x, y)| Point {
                x,
                y,
                key: Some(c.label()),
                hover: format!("{c}, {} triangles: {} {unit}", count(x), significant(y)),
                label: None,
                radius: RADIUS,
            })
            .collect(),
    })
}

/// A subject's measured points joined by a line.
fn line(colour: Rgb, pts: &[(f64, f64)]) -> Layer {
    Layer::Line(Line {
        points: pts.to_vec(),
        colour,
        width: 2.5,
        dashed: false,
    })
}

/// One panel of a cost chart: the subjects' lines (one thread, batched), their fits dashed,
/// the cache crossings of their structures as vertical lines.
fn cost_panel(
    s: &Series,
    all: &[Subject],
    (name, subjects): &(&str, Vec<Subject>),
    w: Workload,
    threads: usize,
    bounds: &[Boundary],
) -> Panel {
    let (xmin, xmax) = x_range(s);
    let pts: Vec<Vec<(f64, f64)>> = subjects
        .iter()
        .map(|&c| s.cost_points(c, w, threads))
        .collect();
    let ymax = pts
        .iter()
        .flatten()
        .map(|p| p.1)
        .fold(0.0, f64::max)
        .max(1e-3)
        * 1.15;
    let mut layers = Vec::new();
    // Where the panel's structures outgrow each cache: the median over its subjects.
    for (k, bound) in bounds.iter().enumerate() {
        let xs: Vec<f64> = subjects
            .iter()
            .filter_map(|&c| crossing(s, c, bound.bytes))
            .collect();
        if xs.is_empty() {
            continue;
        }
        layers.push(Layer::Rule(Rule {
            at: RuleAt::X(median(&xs)),
            label: format!("structures pass {}", bound.name),
            colour: GREY,
            below: false,
            row: k,
        }));
    }
    let mut legend = Vec::new();
    for (&c, p) in subjects.iter().zip(&pts) {
        if p.is_empty() {
            continue;
        }
        let col = colour_of(all, c);
        let text = match cost_fit(s, c, w, threads) {
            Some(f) => {
                // Straight on the log axis: its two ends are the whole line.
                let ends = [xmin, xmax].map(|x| (x, f.at(x.log2())));
                layers.push(Layer::Line(Line {
                    points: ends.to_vec(),
                    colour: col.lighter(0.65),
                    width: 1.5,
                    dashed: true,
                }));
                format!("{c}: {:+.1} ns/doubling", f.slope)
            }
            None => c.label(),
        };
        layers.push(line(col, p));
        layers.push(points(c, col, p, "ns per ray"));
        legend.push(LegendEntry {
            text,
            colour: col,
            symbol: Symbol::LineDot,
        });
    }
    legend.push(LegendEntry {
        text: "fit a + b·log2(triangles)".into(),
        colour: GREY,
        symbol: Symbol::Dashed,
    });
    Panel {
        title: Some(name.to_string()),
        x: Axis::log("triangles (log scale)", (xmin, xmax)).counts(),
        y: Axis::linear("ns per ray", (0.0, ymax)),
        height: 330.0,
        layers,
        legend,
        legend_below: false,
    }
}

/// Per-ray cost of one ray kind against triangle count for a series: an Embree panel and an
/// obvhs panel (where both are measured).
fn cost_figure(r: &BenchReport, s: &Series, w: Workload) -> Figure {
    let all = s.subjects();
    let threads = s.thread_counts().first().copied().unwrap_or(1);
    let bounds = boundaries(r);
    let (embree, obvhs): (Vec<Subject>, Vec<Subject>) =
        all.iter().copied().partition(Subject::is_embree);
    let groups: Vec<(&str, Vec<Subject>)> = [("Embree", embree), ("obvhs", obvhs)]
        .into_iter()
        .filter(|(_, v)| !v.is_empty())
        .collect();
    let cache_text = if r.env.caches.is_empty() {
        "caches unknown".to_string()
    } else {
        r.env
            .caches
            .iter()
            .filter(|c| c.holds_data())
            .map(Cache::describe)
            .collect::<Vec<_>>()
            .join(", ")
    };
    let thread_word = if threads == 1 { "thread" } else { "threads" };
    Figure {
        width: WIDTH,
        title: format!(
            "{} series, {} rays: cost per ray against triangles",
            s.kind.name(),
            w.name()
        ),
        notes: vec![
            format!("{threads} {thread_word}, batched calls; lower is faster. Caches: {cache_text}."),
            "Dashed: the fitted line a + b·log2(triangles), its slope b in the legend; grey verticals: where the structures outgrow a cache.".into(),
        ],
        panels: groups
            .iter()
            .map(|g| cost_panel(s, &all, g, w, threads, &bounds))
            .collect(),
    }
}

/// Build time against triangle count for a series, log-log, with each line's fitted
/// exponent.
fn build_figure(s: &Series) -> Figure {
    let all = s.subjects();
    let pts: Vec<Vec<(f64, f64)>> = all
        .iter()
        .map(|&c| {
            s.points(|x| x.build(c).map(|b| b.build_ms()))
                .into_iter()
                .filter(|p| p.1 > 0.0)
                .collect()
        })
        .collect();
    let ys: Vec<f64> = pts.iter().flatten().map(|p| p.1).collect();
    let ymin = ys.iter().copied().fold(f64::INFINITY, f64::min);
    let ymax = ys.iter().copied().fold(0.0, f64::max);
    let yrange = if ys.is_empty() {
        (0.1, 10.0)
    } else {
        (ymin / 1.5, ymax * 1.5)
    };
    let mut layers = Vec::new();
    let mut legend = Vec::new();
    for (&c, p) in all.iter().zip(&pts) {
        if p.is_empty() {
            continue;
        }
        let col = colour_of(&all, c);
        layers.push(line(col, p));
        layers.push(points(c, col, p, "ms"));
        legend.push(LegendEntry {
            text: build_fit(s, c).map_or(c.label(), |f| format!("{c}: e = {:.2}", f.slope)),
            colour: col,
            symbol: Symbol::LineDot,
        });
    }
    Figure {
        width: WIDTH,
        title: format!("{} series: build time against triangles", s.kind.name()),
        notes: vec![
            "All threads; e in the legend is the fitted exponent of time ∝ triangles^e (1: linear)."
                .into(),
        ],
        panels: vec![Panel {
            x: Axis::log("triangles (log scale)", x_range(s)).counts(),
            y: Axis::log("build time (ms, log scale)", yrange),
            height: 440.0,
            layers,
            legend,
            ..Panel::default()
        }],
    }
}

/// Every chart of the report, unwritten: its file name, the figure, and whether it belongs
/// to the tessellation section of the document. The named scenes' throughput first
/// (`throughput_{workload}.svg`), then for each series with sizes its build-time chart and
/// one cost chart per ray kind (`{series}_build_time.svg`, `{series}_ray_cost_{workload}.svg`).
pub fn figures(r: &BenchReport) -> Vec<(String, Figure, bool)> {
    let mut out = Vec::new();
    if !r.scenes.is_empty() {
        for w in Workload::ALL {
            out.push((
                format!("throughput_{}.svg", w.name()),
                throughput_figure(r, w),
                false,
            ));
        }
    }
    for s in r.series.iter().filter(|s| !s.sizes.is_empty()) {
        let tessellation = s.kind.is_tessellation();
        let name = s.kind.name();
        out.push((
            format!("{name}_build_time.svg"),
            build_figure(s),
            tessellation,
        ));
        for w in Workload::ALL {
            out.push((
                format!("{name}_ray_cost_{}.svg", w.name()),
                cost_figure(r, s, w),
                tessellation,
            ));
        }
    }
    out
}

/// A chart written, and whether it belongs to the tessellation section of the document.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Chart {
    /// The SVG file.
    pub path: PathBuf,
    /// Whether it shows a tessellation series (else the named scenes or the scattered series).
    pub tessellation: bool,
}

/// Writes every chart of [`figures`] into `dir` (which must exist); returns the charts
/// written.
pub fn write_all(r: &BenchReport, dir: &Path) -> Result<Vec<Chart>, BenchError> {
    figures(r)
        .into_iter()
        .map(|(name, figure, tessellation)| {
            let path = dir.join(name);
            figure.write(&path).map_err(|e| BenchError::Plot {
                path: path.display().to_string(),
                reason: e.to_string(),
            })?;
            Ok(Chart { path, tessellation })
        })
        .collect()
}
