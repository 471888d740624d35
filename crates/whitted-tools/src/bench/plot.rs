//! SVG charts of a [`BenchReport`] with `plotters`: ray throughput per subject per
//! scene (one chart per workload); for each procedural series, per-ray cost against triangle
//! count (log x axis, linear cost, so that a logarithmic growth is a straight line; Embree
//! and obvhs in separate panels, each line with its fitted slope in the legend and the
//! triangle counts where the structures outgrow the caches marked) and build time against
//! triangle count (log-log, with the fitted exponent). SVG keeps text as text, so no font
//! files are needed.

use super::report::series::{boundaries, build_fit, cost_fit, crossing, Boundary};
use super::{BenchError, BenchReport, Mode, SceneResult, Series, Subject, Workload};
use crate::machine::Cache;
use crate::palette::colour;
use crate::stats::median;
use plotters::coord::combinators::IntoLogRange;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};

fn plot_err(path: &Path, e: impl std::fmt::Display) -> BenchError {
    BenchError::Plot {
        path: path.display().to_string(),
        reason: e.to_string(),
    }
}

/// Grouped bars: one group per scene, one bar per subject (batched calls, all threads).
fn throughput_chart(r: &BenchReport, w: Workload, path: &Path) -> Result<(), BenchError> {
    let threads = r.env.threads.max(1);
    let subjects = r.scene_subjects();
    let n = r.scenes.len();
    let value = |s: &SceneResult, c: Subject| {
        s.find(c, w, Mode::Batch, threads)
            .map(|t| t.mrays())
            .unwrap_or(0.0)
    };
    let ymax = r
        .scenes
        .iter()
        .flat_map(|s| subjects.iter().map(move |&c| value(s, c)))
        .fold(0.0, f64::max)
        .max(1e-3)
        * 1.1;
    let root = SVGBackend::new(path, (1100, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
    let (chart_area, legend_area) = root.split_horizontally(860);
    let names: Vec<String> = r.scenes.iter().map(|s| s.name.clone()).collect();
    let mut chart = ChartBuilder::on(&chart_area)
        .caption(
            format!(
                "{} rays: Mrays/s, {threads} threads, batched calls",
                w.name()
            ),
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d(-0.5f64..(n as f64 - 0.5), 0f64..ymax)
        .map_err(|e| plot_err(path, e))?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(n.max(1))
        .x_label_formatter(&|x| {
            let k = x.round();
            if (x - k).abs() < 1e-6 && k >= 0.0 {
                names.get(k as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .y_desc("Mrays/s")
        .draw()
        .map_err(|e| plot_err(path, e))?;
    let width = 0.8 / subjects.len().max(1) as f64;
    for (ci, &c) in subjects.iter().enumerate() {
        let bars = r.scenes.iter().enumerate().map(|(si, s)| {
            let x0 = si as f64 - 0.4 + ci as f64 * width;
            Rectangle::new(
                [(x0, 0.0), (x0 + width * 0.9, value(s, c))],
                colour(ci).filled(),
            )
        });
        chart.draw_series(bars).map_err(|e| plot_err(path, e))?;
    }
    legend(&legend_area, &subjects, path)?;
    root.present().map_err(|e| plot_err(path, e))?;
    Ok(())
}

/// The legend of the bar chart, drawn by hand beside it so that it never hides a bar.
fn legend(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    subjects: &[Subject],
    path: &Path,
) -> Result<(), BenchError> {
    for (ci, c) in subjects.iter().enumerate() {
        let y = 40 + ci as i32 * 22;
        area.draw(&Rectangle::new(
            [(10, y), (26, y + 14)],
            colour(ci).filled(),
        ))
        .map_err(|e| plot_err(path, e))?;
        area.draw(&Text::new(
            c.label(),
            (34, y + 1),
            ("sans-serif", 14).into_font(),
        ))
        .map_err(|e| plot_err(path, e))?;
    }
    Ok(())
}

/// The colour of a subject in the series' charts: by its place in `all`, so that a subject
/// keeps its colour across panels and charts.
fn colour_of(all: &[Subject], c: Subject) -> RGBColor {
    colour(all.iter().position(|&x| x == c).unwrap_or(0))
}

/// The log-scaled x range around the series' triangle counts.
fn x_range(s: &Series) -> Option<(f64, f64)> {
    let lo = s.sizes.first()?.triangles as f64;
    let hi = s.sizes.last()?.triangles as f64;
    Some((lo / 1.4, hi * 1.4))
}

/// "1e3", "1.6e7" tick labels.
fn count_label(x: f64) -> String {
    super::report::series::short_count(x)
}

/// One panel of a cost chart: the subjects' lines (one thread, batched), their fits dashed,
/// the cache crossings of their structures as vertical lines.
#[allow(clippy::too_many_arguments)]
fn cost_panel(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    s: &Series,
    all: &[Subject],
    subjects: &[Subject],
    w: Workload,
    threads: usize,
    bounds: &[Boundary],
    title: &str,
    path: &Path,
) -> Result<(), BenchError> {
    let Some((xmin, xmax)) = x_range(s) else {
        return Ok(());
    };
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
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 17))
        .margin(10)
        .x_label_area_size(38)
        .y_label_area_size(56)
        .build_cartesian_2d((xmin..xmax).log_scale(), 0f64..ymax)
        .map_err(|e| plot_err(path, e))?;
    chart
        .configure_mesh()
        .x_desc("triangles (log scale)")
        .y_desc("ns per ray")
        .x_label_formatter(&|x| count_label(*x))
        .y_label_formatter(&|y| format!("{y:.0}"))
        .draw()
        .map_err(|e| plot_err(path, e))?;
    // Where the panel's structures outgrow each cache: the median over its subjects.
    for (k, bound) in bounds.iter().enumerate() {
        let xs: Vec<f64> = subjects
            .iter()
            .filter_map(|&c| crossing(s, c, bound.bytes))
            .collect();
        if xs.is_empty() {
            continue;
        }
        let x = median(&xs);
        if !(xmin..=xmax).contains(&x) {
            continue;
        }
        let grey = RGBColor(120, 120, 120);
        chart
            .draw_series(DashedLineSeries::new(
                [(x, 0.0), (x, ymax)],
                5,
                4,
                grey.stroke_width(1),
            ))
            .map_err(|e| plot_err(path, e))?;
        // The label right of the line, or left of it near the right edge.
        let text = format!("structures pass {}", bound.name);
        let right = (xmax / x).log2() > 0.45 * (xmax / xmin).log2();
        let style = ("sans-serif", 12).into_font().color(&grey);
        let style = if right {
            style
        } else {
            style.pos(Pos::new(HPos::Right, VPos::Top))
        };
        let at = if right { x * 1.05 } else { x / 1.05 };
        chart
            .draw_series(std::iter::once(Text::new(
                text,
                (at, ymax * (0.97 - 0.06 * k as f64)),
                style,
            )))
            .map_err(|e| plot_err(path, e))?;
    }
    for (&c, p) in subjects.iter().zip(&pts) {
        if p.is_empty() {
            continue;
        }
        let col = colour_of(all, c);
        let label = match cost_fit(s, c, w, threads) {
            Some(f) => {
                // Sampled geometrically, so that the line is straight on the log axis (a dashed
                // series interpolates between its points in data space).
                let line: Vec<(f64, f64)> = (0..=64)
                    .map(|k| {
                        let x = xmin * (xmax / xmin).powf(k as f64 / 64.0);
                        (x, f.at(x.log2()))
                    })
                    .filter(|p| (0.0..=ymax).contains(&p.1))
                    .collect();
                chart
                    .draw_series(DashedLineSeries::new(
                        line,
                        4,
                        4,
                        col.mix(0.6).stroke_width(1),
                    ))
                    .map_err(|e| plot_err(path, e))?;
                format!("{c}: {:+.1} ns/doubling", f.slope)
            }
            None => c.label(),
        };
        chart
            .draw_series(LineSeries::new(p.clone(), col.stroke_width(2)))
            .map_err(|e| plot_err(path, e))?
            .label(label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2)));
        chart
            .draw_series(p.iter().map(|&q| Circle::new(q, 3, col.filled())))
            .map_err(|e| plot_err(path, e))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 12))
        .draw()
        .map_err(|e| plot_err(path, e))?;
    Ok(())
}

/// Per-ray cost of one ray kind against triangle count for a series: an Embree panel and an
/// obvhs panel (where both are measured).
fn cost_chart(r: &BenchReport, s: &Series, w: Workload, path: &Path) -> Result<(), BenchError> {
    let all = s.subjects();
    let threads = s.thread_counts().first().copied().unwrap_or(1);
    let bounds = boundaries(r);
    let groups: Vec<(&str, Vec<Subject>)> = [
        (
            "Embree",
            all.iter()
                .copied()
                .filter(Subject::is_embree)
                .collect::<Vec<_>>(),
        ),
        (
            "obvhs",
            all.iter().copied().filter(|c| !c.is_embree()).collect(),
        ),
    ]
    .into_iter()
    .filter(|(_, v)| !v.is_empty())
    .collect();
    if groups.is_empty() {
        return Ok(());
    }
    let height = 440 * groups.len() as u32 + 40;
    let root = SVGBackend::new(path, (980, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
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
    let root = root
        .titled(
            &format!(
                "{} series, {} rays: cost per ray against triangles ({threads} thread, batched); {cache_text}",
                s.kind.name(),
                w.name()
            ),
            ("sans-serif", 18),
        )
        .map_err(|e| plot_err(path, e))?;
    let panels = root.split_evenly((groups.len(), 1));
    for ((name, subjects), area) in groups.iter().zip(&panels) {
        cost_panel(
            area,
            s,
            &all,
            subjects,
            w,
            threads,
            &bounds,
            &format!("{name} (dashed: fitted a + b·log2 triangles)"),
            path,
        )?;
    }
    root.present().map_err(|e| plot_err(path, e))?;
    Ok(())
}

/// Build time against triangle count for a series, log-log, with each line's fitted
/// exponent.
fn build_chart(s: &Series, path: &Path) -> Result<(), BenchError> {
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
    let Some((xmin, xmax)) = x_range(s) else {
        return Ok(());
    };
    let ys: Vec<f64> = pts.iter().flatten().map(|p| p.1).collect();
    if ys.is_empty() {
        return Ok(());
    }
    let ymin = ys.iter().copied().fold(f64::INFINITY, f64::min) / 1.5;
    let ymax = ys.iter().copied().fold(0.0, f64::max) * 1.5;
    let root = SVGBackend::new(path, (980, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "{} series: build time against triangles (all threads; fitted exponent e of time ∝ triangles^e)",
                s.kind.name()
            ),
            ("sans-serif", 17),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d((xmin..xmax).log_scale(), (ymin..ymax).log_scale())
        .map_err(|e| plot_err(path, e))?;
    chart
        .configure_mesh()
        .x_desc("triangles (log scale)")
        .y_desc("build time, ms (log scale)")
        .x_label_formatter(&|x| count_label(*x))
        .y_label_formatter(&|y| {
            if *y >= 1.0 {
                format!("{y:.0}")
            } else {
                format!("{y:.2}")
            }
        })
        .draw()
        .map_err(|e| plot_err(path, e))?;
    for (&c, p) in all.iter().zip(&pts) {
        if p.is_empty() {
            continue;
        }
        let col = colour_of(&all, c);
        let label = build_fit(s, c).map_or(c.label(), |f| format!("{c}: e = {:.2}", f.slope));
        chart
            .draw_series(LineSeries::new(p.clone(), col.stroke_width(2)))
            .map_err(|e| plot_err(path, e))?
            .label(label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2)));
        chart
            .draw_series(p.iter().map(|&q| Circle::new(q, 3, col.filled())))
            .map_err(|e| plot_err(path, e))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 12))
        .draw()
        .map_err(|e| plot_err(path, e))?;
    root.present().map_err(|e| plot_err(path, e))?;
    Ok(())
}

/// A chart written, and whether it belongs to the tessellation section of the document.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Chart {
    /// The SVG file.
    pub path: PathBuf,
    /// Whether it shows a tessellation series (else the named scenes or the scattered series).
    pub tessellation: bool,
}

/// Writes every chart into `dir` (which must exist): the named scenes' throughput, then for
/// each series with sizes its build-time chart and one cost chart per ray kind
/// (`{series}_build_time.svg`, `{series}_ray_cost_{workload}.svg`); returns the charts
/// written.
pub fn write_all(r: &BenchReport, dir: &Path) -> Result<Vec<Chart>, BenchError> {
    let mut out = Vec::new();
    if !r.scenes.is_empty() {
        for w in Workload::ALL {
            let p = dir.join(format!("throughput_{}.svg", w.name()));
            throughput_chart(r, w, &p)?;
            out.push(Chart {
                path: p,
                tessellation: false,
            });
        }
    }
    for s in r.series.iter().filter(|s| !s.sizes.is_empty()) {
        let tessellation = s.kind.is_tessellation();
        let p = dir.join(format!("{}_build_time.svg", s.kind.name()));
        build_chart(s, &p)?;
        out.push(Chart {
            path: p,
            tessellation,
        });
        for w in Workload::ALL {
            let p = dir.join(format!("{}_ray_cost_{}.svg", s.kind.name(), w.name()));
            cost_chart(r, s, w, &p)?;
            out.push(Chart {
                path: p,
                tessellation,
            });
        }
    }
    Ok(out)
}
