//! What a sweep writes: CSV, a markdown section with tables and a reading of the results,
//! Pareto plots (SVG, `plotters`) and error images next to the reference (PNG).

use super::metrics::{flip, ImageError};
use super::sweep::{Point, SweepResult};
use super::TradeoffError;
use plotters::coord::combinators::IntoLogRange;
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::Path;

fn io(path: &Path, e: impl std::fmt::Display) -> TradeoffError {
    TradeoffError::Io {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

/// File-name-safe form of a label.
pub fn slug(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The CSV of every point.
pub fn csv(r: &SweepResult) -> String {
    let mut s = String::from(
        "knob,value,median_seconds,build_seconds,rays,rmse,mean_relative_error,flip,runs\n",
    );
    for p in &r.points {
        let _ = writeln!(
            s,
            "{},{},{:.6},{:.6},{},{:.6e},{:.6e},{:.6},{}",
            p.knob,
            p.value,
            p.time(),
            p.build_time,
            p.rays,
            p.error.rmse,
            p.error.mean_relative,
            p.error.flip,
            p.times.len()
        );
    }
    s
}

const FAMILIES: &[&str] = &[
    "base",
    "spp",
    "depth",
    "area",
    "model",
    "precision",
    "robust",
    "quality",
    "backend",
    "spp×area",
    "spp×depth",
];

fn colour(knob: &str) -> RGBColor {
    // The base point in black; every knob family its own colour of the shared palette.
    match FAMILIES.iter().position(|f| *f == knob) {
        Some(0) | None => BLACK,
        Some(i) => crate::bench::plot::colour(i - 1),
    }
}

/// A short tick label: three significant digits, no float noise.
fn nice(v: f64) -> String {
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
        .map(|p| (p.time().max(1e-4), metric(&p.error).max(1e-7), p))
        .collect();
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y, _) in &pts {
        x0 = x0.min(*x);
        x1 = x1.max(*x);
        y0 = y0.min(*y);
        y1 = y1.max(*y);
    }
    let root = SVGBackend::new(path, (960, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| io(path, e))?;
    let (area, legend) = root.split_horizontally(760);
    let mut chart = ChartBuilder::on(&area)
        .caption(title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d(
            (x0 / 1.5..x1 * 1.5).log_scale(),
            (y0 / 1.5..y1 * 1.5).log_scale(),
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
    let front = r.pareto_front(|e| metric(e));
    chart
        .draw_series(LineSeries::new(
            front
                .iter()
                .map(|p| (p.time().max(1e-4), metric(&p.error).max(1e-7))),
            BLACK.stroke_width(2),
        ))
        .map_err(|e| io(path, e))?;
    for (x, y, p) in &pts {
        let on_front = front.iter().any(|q| std::ptr::eq(*q, *p));
        let c = colour(p.knob);
        let size = if on_front { 6 } else { 4 };
        chart
            .draw_series(std::iter::once(Circle::new((*x, *y), size, c.filled())))
            .map_err(|e| io(path, e))?;
        if on_front {
            chart
                .draw_series(std::iter::once(Text::new(
                    p.label(),
                    (*x, *y),
                    ("sans-serif", 11).into_font(),
                )))
                .map_err(|e| io(path, e))?;
        }
    }
    for (i, f) in FAMILIES.iter().enumerate() {
        if !r.points.iter().any(|p| p.knob == *f) {
            continue;
        }
        let y = 40 + i as i32 * 22;
        legend
            .draw(&Circle::new((16, y), 5, colour(f).filled()))
            .map_err(|e| io(path, e))?;
        legend
            .draw(&Text::new(
                f.to_string(),
                (28, y - 7),
                ("sans-serif", 14).into_font(),
            ))
            .map_err(|e| io(path, e))?;
    }
    legend
        .draw(&Text::new(
            "black line: Pareto front",
            (8, 40 + FAMILIES.len() as i32 * 22),
            ("sans-serif", 13).into_font(),
        ))
        .map_err(|e| io(path, e))?;
    root.present().map_err(|e| io(path, e))?;
    Ok(())
}

/// `[test | reference | FLIP error]` side by side, as one PNG.
pub fn error_image(
    r: &SweepResult,
    label: &str,
    test: &crate::film::Film,
    exposure: f32,
    path: &Path,
) -> Result<(), TradeoffError> {
    let (w, h) = (test.width, test.height);
    let a = test.to_srgb8(exposure);
    let b = r.reference.film.to_srgb8(exposure);
    let (_, map) = flip(test, &r.reference.film, exposure);
    let mut out = image::RgbImage::new(3 * w + 8, h);
    for (k, src) in [&a, &b, &map].iter().enumerate() {
        for y in 0..h {
            for x in 0..w {
                let i = ((y * w + x) * 3) as usize;
                out.put_pixel(
                    k as u32 * (w + 4) + x,
                    y,
                    image::Rgb([src[i], src[i + 1], src[i + 2]]),
                );
            }
        }
    }
    out.save(path)
        .map_err(|e| io(path, format!("{label}: {e}")))
}

/// Per knob: how the error changes with each step and what the step costs; where returns
/// vanish (a step that buys less than a 5% error reduction).
fn knob_reading(r: &SweepResult, knob: &str) -> Option<String> {
    let pts: Vec<&Point> = r.points.iter().filter(|p| p.knob == knob).collect();
    if pts.len() < 2 {
        return None;
    }
    let mut s = String::new();
    let mut best_rate = (0.0f64, String::new());
    // The last step that still cut FLIP by at least 5%: after its value, returns vanish.
    let mut last_paying: Option<usize> = None;
    for (k, w) in pts.windows(2).enumerate() {
        let (a, b) = (w[0], w[1]);
        let de = a.error.flip - b.error.flip;
        let dt = b.time() - a.time();
        if dt > 0.0 && de / dt > best_rate.0 {
            best_rate = (de / dt, format!("{} → {}", a.value, b.value));
        }
        if b.error.flip <= a.error.flip * 0.95 {
            last_paying = Some(k + 1);
        }
    }
    let vanished = match last_paying {
        Some(k) if k + 1 < pts.len() => Some(pts[k].value.clone()),
        Some(_) => None,
        None => Some(pts[0].value.clone()),
    };
    let first = pts.first()?;
    let last = pts.last()?;
    let _ = write!(
        s,
        "- **{knob}** {} → {}: FLIP {:.4} → {:.4}, time {:.3}s → {:.3}s.",
        first.value,
        last.value,
        first.error.flip,
        last.error.flip,
        first.time(),
        last.time()
    );
    if best_rate.0 > 0.0 {
        let _ = write!(
            s,
            " Most FLIP per second: {} ({:.3} per s).",
            best_rate.1, best_rate.0
        );
    }
    match vanished {
        Some(v) => {
            let _ = write!(
                s,
                " Returns vanish after {knob} = {v} (no later step cuts FLIP by 5%)."
            );
        }
        None => {
            let _ = write!(s, " Every step still pays.");
        }
    }
    Some(s)
}

/// The recommended settings for accuracy: the cheapest Pareto point within 25% of the best
/// FLIP.
pub fn recommendation(r: &SweepResult) -> Option<&Point> {
    let best = r
        .points
        .iter()
        .map(|p| p.error.flip)
        .fold(f64::MAX, f64::min);
    r.pareto_front(|e| e.flip)
        .into_iter()
        .find(|p| p.error.flip <= best * 1.25 + 1e-6)
}

/// The recommended settings for the scene's own time budget: the lowest FLIP among the
/// points no slower than the base setting (same time, the most accuracy it can buy), or the
/// base itself when nothing that fast cuts its FLIP by 5%.
pub fn same_time_recommendation(r: &SweepResult) -> Option<&Point> {
    let base = r.points.first()?;
    let best = r
        .points
        .iter()
        .filter(|p| p.time() <= base.time())
        .min_by(|a, b| {
            a.error
                .flip
                .total_cmp(&b.error.flip)
                .then(a.time().total_cmp(&b.time()))
        })?;
    // Only a setting that cuts FLIP by 5% counts; otherwise the scene's own settings stand.
    Some(if best.error.flip <= base.error.flip * 0.95 {
        best
    } else {
        base
    })
}

/// Writes CSV, plots and images into `dir` and returns the markdown section for the scene
/// (image links relative to `link_prefix`).
pub fn write(
    r: &SweepResult,
    scene_name: &str,
    exposure: f32,
    dir: &Path,
    link_prefix: &str,
) -> Result<String, TradeoffError> {
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    let csv_path = dir.join("sweep.csv");
    std::fs::write(&csv_path, csv(r)).map_err(|e| io(&csv_path, e))?;
    pareto_plot(
        r,
        &format!("{scene_name}: FLIP against render time"),
        "mean FLIP error",
        &|e| e.flip,
        &dir.join("pareto-flip.svg"),
    )?;
    pareto_plot(
        r,
        &format!("{scene_name}: RMSE against render time"),
        "RMSE (linear radiance)",
        &|e| e.rmse,
        &dir.join("pareto-rmse.svg"),
    )?;
    for (label, film) in &r.films {
        error_image(
            r,
            label,
            film,
            exposure,
            &dir.join(format!("{}.png", slug(label))),
        )?;
    }

    let mut md = String::new();
    let rs = &r.reference.settings;
    let _ = writeln!(md, "## {scene_name}\n");
    let _ = writeln!(
        md,
        "Sweep at {}×{}. Reference: {} spp, depth {}, f64 shading, backend {}{}{}, rendered in {:.1} s{}.\n",
        r.reference.film.width,
        r.reference.film.height,
        rs.spp,
        rs.max_depth,
        rs.backend,
        if rs.backend_options.embree_robust && rs.backend == crate::accel::BackendKind::Embree { " (robust)" } else { "" },
        if r.has_area_lights { format!(", area lights by Monte Carlo with {} samples per emitter", rs.area_light_samples) } else { String::new() },
        r.reference.render_time.as_secs_f64(),
        if r.reference.cached { " (cached)" } else { "" }
    );
    let _ = writeln!(md, "![Pareto: FLIP]({link_prefix}/pareto-flip.svg)\n");
    let _ = writeln!(md, "Reading (generated from the numbers below):\n");
    for k in ["spp", "depth", "area"] {
        if let Some(line) = knob_reading(r, k) {
            let _ = writeln!(md, "{line}");
        }
    }
    for k in ["spp×area", "spp×depth"] {
        // Combinations vary two knobs, so steps between them mean nothing: name the one
        // that buys the most FLIP per second over the base, and the most accurate.
        let pts: Vec<&Point> = r.points.iter().filter(|p| p.knob == k).collect();
        let base = &r.points[0];
        let gain = |p: &Point| (base.error.flip - p.error.flip) / p.time().max(1e-6);
        let best_rate = pts
            .iter()
            .copied()
            .filter(|p| p.error.flip < base.error.flip)
            .max_by(|a, b| gain(a).total_cmp(&gain(b)));
        let best = pts
            .iter()
            .copied()
            .min_by(|a, b| a.error.flip.total_cmp(&b.error.flip));
        if let (Some(b), Some(best)) = (best_rate, best) {
            let _ = writeln!(
                md,
                "- **{k}**: below the base FLIP, `{}` buys the most per second ({:.3}s, FLIP {:.4}); the most accurate is `{}` ({:.3}s, FLIP {:.4}).",
                b.label(),
                b.time(),
                b.error.flip,
                best.label(),
                best.time(),
                best.error.flip
            );
        }
    }
    let pair = |knob: &str, a: &str, b: &str| -> Option<String> {
        let pa = r.points.iter().find(|p| p.knob == knob && p.value == a)?;
        let pb = r.points.iter().find(|p| p.knob == knob && p.value == b)?;
        Some(format!(
            "- **{knob}**: {b} costs {:+.0}% time against {a} and changes FLIP from {:.4} to {:.4} (RMSE {:.3e} → {:.3e}).",
            100.0 * (pb.time() / pa.time().max(1e-9) - 1.0),
            pa.error.flip,
            pb.error.flip,
            pa.error.rmse,
            pb.error.rmse
        ))
    };
    for (k, a, b) in [
        ("precision", "f32", "f64"),
        ("model", "phong", "blinn"),
        ("robust", "false", "true"),
        ("quality", "low", "high"),
        ("backend", "embree", "obvhs-cwbvh"),
    ] {
        if let Some(line) = pair(k, a, b) {
            let _ = writeln!(md, "{line}");
        }
    }
    if let Some(p) = r
        .points
        .iter()
        .find(|p| p.knob == "area" && p.value == "point")
    {
        let _ = writeln!(
            md,
            "- **point-light approximation** of the area light: FLIP {:.4} in {:.3}s, the error that no number of pixel samples removes (it is bias, not noise).",
            p.error.flip,
            p.time()
        );
    }
    if let Some(p) = same_time_recommendation(r) {
        let _ = writeln!(
            md,
            "- **Recommended at the scene's own time** (lowest FLIP no slower than `base`): `{}` — {:.3}s, FLIP {:.4} (base: {:.4}).",
            p.label(),
            p.time(),
            p.error.flip,
            r.points[0].error.flip
        );
    }
    if let Some(p) = recommendation(r) {
        let _ = writeln!(
            md,
            "- **Recommended for accuracy** (cheapest setting within 25% of the best FLIP): `{}` — {:.3}s, FLIP {:.4}.",
            p.label(),
            p.time(),
            p.error.flip
        );
    }
    let front: Vec<String> = r
        .pareto_front(|e| e.flip)
        .iter()
        .map(|p| format!("`{}`", p.label()))
        .collect();
    let _ = writeln!(
        md,
        "- Pareto front (FLIP), fastest first: {}.\n",
        front.join(", ")
    );

    let _ = writeln!(
        md,
        "| setting | median time (s) | rays | RMSE | mean rel. error | FLIP |"
    );
    let _ = writeln!(md, "|---|---:|---:|---:|---:|---:|");
    for p in &r.points {
        let _ = writeln!(
            md,
            "| `{}` | {:.3} | {} | {:.3e} | {:.3e} | {:.4} |",
            p.label(),
            p.time(),
            p.rays,
            p.error.rmse,
            p.error.mean_relative,
            p.error.flip
        );
    }
    let _ = writeln!(
        md,
        "\nSelected settings (left), the reference (middle) and the FLIP error map (right):\n"
    );
    for (label, _) in &r.films {
        let _ = writeln!(
            md,
            "`{label}`\n\n![{label}]({link_prefix}/{}.png)\n",
            slug(label)
        );
    }
    let _ = writeln!(md, "Raw numbers: [{link_prefix}/sweep.csv]({link_prefix}/sweep.csv); RMSE plot: [{link_prefix}/pareto-rmse.svg]({link_prefix}/pareto-rmse.svg).\n");
    Ok(md)
}
