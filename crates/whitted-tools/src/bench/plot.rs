//! SVG charts of a [`BenchReport`] with `plotters`: ray throughput per subject per
//! scene (one chart per workload), and build time and per-ray cost against triangle count
//! (log-log) for the procedural series. SVG keeps text as text, so no font files are needed.

use super::{BenchError, BenchReport, Mode, SceneResult, Subject, Workload};
use crate::palette::colour;
use plotters::coord::combinators::IntoLogRange;
use plotters::coord::Shift;
use plotters::prelude::*;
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

/// The points of one subject's line over the series: (triangles, `y`) where `y` is positive
/// and finite, as a log scale needs.
fn points(
    r: &BenchReport,
    c: Subject,
    y: &dyn Fn(&SceneResult, Subject) -> Option<f64>,
) -> Vec<(f64, f64)> {
    r.series
        .iter()
        .filter_map(|s| {
            y(s, c)
                .filter(|v| *v > 0.0 && v.is_finite())
                .map(|v| (s.triangles as f64, v))
        })
        .collect()
}

/// Log-log lines over the series: `y(s, c)` for each subject.
fn series_chart(
    r: &BenchReport,
    title: &str,
    y_desc: &str,
    path: &Path,
    y: &dyn Fn(&SceneResult, Subject) -> Option<f64>,
) -> Result<(), BenchError> {
    let subjects = r.series_subjects();
    let pts: Vec<Vec<(f64, f64)>> = subjects.iter().map(|&c| points(r, c, y)).collect();
    let all: Vec<(f64, f64)> = pts.iter().flatten().copied().collect();
    if all.is_empty() {
        return Ok(());
    }
    let (xmin, xmax) = all
        .iter()
        .fold((f64::INFINITY, 0f64), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (ymin, ymax) = all
        .iter()
        .fold((f64::INFINITY, 0f64), |(a, b), p| (a.min(p.1), b.max(p.1)));
    let root = SVGBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d(
            (xmin / 1.5..xmax * 1.5).log_scale(),
            (ymin / 1.5..ymax * 1.5).log_scale(),
        )
        .map_err(|e| plot_err(path, e))?;
    chart
        .configure_mesh()
        .x_desc("triangles")
        .y_desc(y_desc)
        .x_label_formatter(&|x| format!("{x:.0e}"))
        .y_label_formatter(&|y| {
            if *y >= 1.0 {
                format!("{y:.0}")
            } else {
                format!("{y:.2}")
            }
        })
        .draw()
        .map_err(|e| plot_err(path, e))?;
    for (ci, (c, p)) in subjects.iter().zip(&pts).enumerate() {
        let col = colour(ci);
        chart
            .draw_series(LineSeries::new(p.clone(), col.stroke_width(2)))
            .map_err(|e| plot_err(path, e))?
            .label(c.label())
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
        .draw()
        .map_err(|e| plot_err(path, e))?;
    root.present().map_err(|e| plot_err(path, e))?;
    Ok(())
}

/// Writes every chart into `dir` (which must exist); returns the files written.
pub fn write_all(r: &BenchReport, dir: &Path) -> Result<Vec<PathBuf>, BenchError> {
    let mut out = Vec::new();
    if !r.scenes.is_empty() {
        for w in Workload::ALL {
            let p = dir.join(format!("throughput_{}.svg", w.name()));
            throughput_chart(r, w, &p)?;
            out.push(p);
        }
    }
    if !r.series.is_empty() {
        let p = dir.join("series_build_time.svg");
        series_chart(
            r,
            "build time against triangle count (all threads)",
            "build time, ms",
            &p,
            &|s, c| s.build(c).map(|b| b.build_ms()),
        )?;
        out.push(p);
        let t = r.series_threads();
        for w in Workload::ALL {
            let p = dir.join(format!("series_ray_cost_{}.svg", w.name()));
            series_chart(
                r,
                &format!(
                    "{} rays: cost per ray against triangle count ({t} thread, batched)",
                    w.name()
                ),
                "ns per ray",
                &p,
                &|s, c| s.find(c, w, Mode::Batch, t).map(|x| x.ns_per_ray()),
            )?;
            out.push(p);
        }
    }
    Ok(out)
}
