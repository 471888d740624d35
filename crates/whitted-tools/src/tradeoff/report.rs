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

/// The CSV of every point, then two rows for the reference itself (knob `reference`): its
/// noise floor (`noise-floor`: what an exact image would measure) and the error of an image
/// as noisy as it (`as-noisy-as-reference`), with the reference's render time and rays.
pub fn csv(r: &SweepResult) -> String {
    let mut s = String::from(
        "knob,value,median_seconds,build_seconds,rays,rmse,mean_relative_error,flip,runs,at_noise_floor\n",
    );
    let mut row = |knob: &str,
                   value: &str,
                   t: f64,
                   b: f64,
                   rays: u64,
                   e: &ImageError,
                   runs: usize,
                   floor: &str| {
        let _ = writeln!(
            s,
            "{knob},{value},{t:.6},{b:.6},{rays},{:.6e},{:.6e},{:.6},{runs},{floor}",
            e.rmse, e.mean_relative, e.flip
        );
    };
    for p in &r.points {
        row(
            p.knob,
            &p.value,
            p.time(),
            p.build_time,
            p.rays,
            &p.error,
            p.times.len(),
            if r.at_floor(p) { "true" } else { "false" },
        );
    }
    let (t, rays) = (r.reference.render_time.as_secs_f64(), r.reference.rays);
    row(
        "reference",
        "noise-floor",
        t,
        0.0,
        rays,
        &r.reference.noise.exact,
        1,
        "",
    );
    row(
        "reference",
        "as-noisy-as-reference",
        t,
        0.0,
        rays,
        &r.reference.noise.as_noisy,
        1,
        "",
    );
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
        Some(i) => crate::palette::colour(i - 1),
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
    let floors = [
        metric(&r.reference.noise.exact).max(1e-7),
        metric(&r.reference.noise.as_noisy).max(1e-7),
    ];
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y, _) in &pts {
        x0 = x0.min(*x);
        x1 = x1.max(*x);
        y0 = y0.min(*y);
        y1 = y1.max(*y);
    }
    for y in floors {
        y0 = y0.min(y);
        y1 = y1.max(y);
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
    // The reference's noise floor: below the upper line a setting is as close as this
    // reference can tell; the lower one is what an exact image would measure.
    let (fx0, fx1) = (x0 / 1.5, x1 * 1.5);
    for (y, shade) in floors
        .iter()
        .zip([RGBColor(120, 120, 120), RGBColor(170, 170, 170)])
    {
        chart
            .draw_series(DashedLineSeries::new(
                [(fx0, *y), (fx1, *y)],
                6,
                4,
                shade.stroke_width(1),
            ))
            .map_err(|e| io(path, e))?;
    }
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
        legend
            .draw(&Text::new(
                text.to_string(),
                (8, 40 + (FAMILIES.len() + k) as i32 * 22),
                ("sans-serif", 13).into_font(),
            ))
            .map_err(|e| io(path, e))?;
    }
    root.present().map_err(|e| io(path, e))?;
    Ok(())
}

/// `[test | reference | FLIP error]` side by side, as one PNG.
pub fn error_image(
    r: &SweepResult,
    label: &str,
    test: &whitted::film::Film,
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

/// FLIP changes smaller than this fraction are not counted as a change: at the sweep's image
/// sizes, timing and sampling noise move FLIP by about that much between equal settings.
const MEASURABLE: f64 = 0.05;

/// Per knob: how the error changes with each step and what the step costs; where returns
/// vanish (no later step from above the noise floor cuts FLIP by 5%), and where the knob
/// reaches the noise floor.
fn knob_reading(r: &SweepResult, knob: &str) -> Option<String> {
    let pts: Vec<&Point> = r.points.iter().filter(|p| p.knob == knob).collect();
    if pts.len() < 2 {
        return None;
    }
    let mut s = String::new();
    let mut best_rate = (0.0f64, String::new());
    // The last step that still cut FLIP by 5% from a point above the noise floor (a step
    // between two points at the floor is the reference's noise, not a return).
    let mut last_paying: Option<usize> = None;
    for (k, w) in pts.windows(2).enumerate() {
        let (a, b) = (w[0], w[1]);
        let de = a.error.flip - b.error.flip;
        let dt = b.time() - a.time();
        if dt > 0.0 && de / dt > best_rate.0 {
            best_rate = (de / dt, format!("{} → {}", a.value, b.value));
        }
        if b.error.flip <= a.error.flip * (1.0 - MEASURABLE) && !r.at_floor(a) {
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
    // From which value on every point is at the floor.
    let from = (0..pts.len())
        .find(|&i| pts[i..].iter().all(|p| r.at_floor(p)))
        .map(|i| pts[i]);
    match from {
        Some(p) => {
            let _ = write!(
                s,
                " At the noise floor from {knob} = {} on: this reference cannot rank them.",
                p.value
            );
        }
        // Only sampling knobs approach the floor; for the others the distance says nothing.
        None if matches!(knob, "spp" | "area") => {
            let best = pts
                .iter()
                .min_by(|a, b| a.error.flip.total_cmp(&b.error.flip))?;
            let _ = write!(
                s,
                " Its best, {knob} = {}, is still {:.1}× the noise floor.",
                best.value,
                best.error.flip / r.reference.noise.as_noisy.flip.max(1e-12)
            );
        }
        None => {}
    }
    Some(s)
}

/// The time budgets of the recommendations, as multiples of the base setting's time.
pub const BUDGETS: &[f64] = &[1.0, 2.0, 10.0];

/// The recommended setting at each of [`BUDGETS`]: among the points no slower than the
/// budget, the lowest FLIP, with ties (FLIP within 5% of it, or both at the noise floor)
/// going to the fastest. A pick that does not cut FLIP by 5% below the previous one (the
/// base for the first budget) gives way to it, and nothing replaces a pick at the noise
/// floor: time that buys no measurable accuracy is not spent.
pub fn budget_recommendations(r: &SweepResult) -> Vec<(f64, &Point)> {
    let Some(base) = r.points.first() else {
        return Vec::new();
    };
    let mut out = Vec::new();
    let mut prev = base;
    for &factor in BUDGETS {
        let limit = base.time() * factor;
        let within: Vec<&Point> = r.points.iter().filter(|p| p.time() <= limit).collect();
        let best = within.iter().map(|p| p.error.flip).fold(f64::MAX, f64::min);
        let tie = if best <= r.reference.noise.as_noisy.flip {
            r.reference.noise.as_noisy.flip
        } else {
            best * (1.0 + MEASURABLE)
        };
        let pick = within
            .iter()
            .copied()
            .filter(|p| p.error.flip <= tie)
            .min_by(|a, b| a.time().total_cmp(&b.time()))
            .unwrap_or(prev);
        if !r.at_floor(prev) && pick.error.flip <= prev.error.flip * (1.0 - MEASURABLE) {
            prev = pick;
        }
        out.push((factor, prev));
    }
    out
}

/// `a`, `a and b`, `a, b and c`.
fn and_list(items: &[String]) -> String {
    match items {
        [] => String::new(),
        [one] => one.clone(),
        [init @ .., last] => format!("{} and {last}", init.join(", ")),
    }
}

/// `1×`, `2×`, `10×`.
fn times(f: f64) -> String {
    format!("{}×", nice(f))
}

/// One generated paragraph for the scene's class: what to spend time on first, which knobs
/// do not matter, what each time budget buys (when `with_budgets`: the scene's section lists
/// them just above) and where the noise floor is.
pub fn class_reading(r: &SweepResult, with_budgets: bool) -> String {
    let Some(base) = r.points.first() else {
        return String::new();
    };
    let mut parts: Vec<String> = Vec::new();
    // The marginal rate at the base: each sampling knob's step up from the base's own value.
    let b = &r.base;
    let step_up = |knob: &str, at: &dyn Fn(&Point) -> bool| -> Option<(&Point, &Point)> {
        let pts: Vec<&Point> = r.points.iter().filter(|p| p.knob == knob).collect();
        let i = pts.iter().position(|p| at(p))?;
        Some((pts[i], *pts.get(i + 1)?))
    };
    let mut steps = vec![("spp", step_up("spp", &|p| p.settings.spp == b.spp))];
    if r.has_area_lights {
        steps.push((
            "area samples",
            step_up("area", &|p| {
                p.settings.area_lights == b.area_lights
                    && p.settings.area_light_samples == b.area_light_samples
            }),
        ));
    }
    steps.push((
        "depth",
        step_up("depth", &|p| p.settings.max_depth == b.max_depth),
    ));
    let rate =
        |(a, c): (&Point, &Point)| (a.error.flip - c.error.flip) / (c.time() - a.time()).max(1e-9);
    let best = steps
        .iter()
        .filter_map(|(name, st)| Some((*name, (*st)?)))
        .filter(|(_, (a, c))| c.error.flip <= a.error.flip * (1.0 - MEASURABLE))
        .max_by(|x, y| rate(x.1).total_cmp(&rate(y.1)));
    parts.push(match best {
        Some((name, (a, c))) => format!(
            "from the scene's settings, more {name} buys the most accuracy per second ({} → {}: FLIP {:.4} → {:.4} for {:+.3}s)",
            a.value,
            c.value,
            a.error.flip,
            c.error.flip,
            c.time() - a.time()
        ),
        None => "from the scene's settings, no single step up in spp, area samples or depth cuts FLIP by 5%".into(),
    });
    // Knobs whose whole range stays within 5% of the base's FLIP.
    let spread = |knob: &str| -> Option<f64> {
        let pts: Vec<&Point> = r.points.iter().filter(|p| p.knob == knob).collect();
        (pts.len() > 1).then(|| {
            pts.iter()
                .map(|p| (p.error.flip / base.error.flip.max(1e-12) - 1.0).abs())
                .fold(0.0, f64::max)
        })
    };
    let (mut free, mut matter) = (Vec::new(), Vec::new());
    // Depth is a knob with a threshold: the smallest depth within 5% of the deepest swept.
    let depths: Vec<&Point> = r.points.iter().filter(|p| p.knob == "depth").collect();
    if let (Some(first), Some(deepest)) = (depths.first(), depths.last()) {
        let close =
            |p: &Point| (p.error.flip / deepest.error.flip.max(1e-12) - 1.0).abs() < MEASURABLE;
        match (0..depths.len()).find(|&i| depths[i..].iter().all(|p| close(p))) {
            Some(0) => free.push("depth".to_string()),
            Some(i) => parts.push(format!(
                "depth {} is enough (FLIP {:.4} at depth {}, within 5% of the deepest from {} on)",
                depths[i].value, first.error.flip, first.value, depths[i].value
            )),
            None => matter.push("depth".to_string()),
        }
    }
    for knob in ["precision", "robust", "quality", "backend"] {
        match spread(knob) {
            Some(d) if d < MEASURABLE => free.push(knob.to_string()),
            Some(d) => matter.push(format!("{knob} (up to {:.0}%)", 100.0 * d)),
            None => {}
        }
    }
    if !free.is_empty() {
        parts.push(format!(
            "{} {} FLIP by under 5% over {} range, so choose {} for speed",
            and_list(&free),
            if free.len() == 1 { "changes" } else { "change" },
            if free.len() == 1 { "its" } else { "their" },
            if free.len() == 1 { "it" } else { "them" },
        ));
    }
    if !matter.is_empty() {
        parts.push(format!("FLIP does depend on {}", and_list(&matter)));
    }
    if let Some(p) = r
        .points
        .iter()
        .find(|p| p.knob == "area" && p.value == "point")
    {
        parts.push(format!(
            "the point approximation of the emitters has {:.1}× the base's FLIP, a bias no sample count removes",
            p.error.flip / base.error.flip.max(1e-12)
        ));
    }
    let recs = budget_recommendations(r);
    if with_budgets && !recs.is_empty() {
        let list: Vec<String> = recs
            .iter()
            .map(|(f, p)| {
                format!(
                    "within {} the base time `{}` (FLIP {:.4})",
                    times(*f),
                    p.label(),
                    p.error.flip
                )
            })
            .collect();
        parts.push(list.join(", "));
    }
    let floor = r.reference.noise.as_noisy.flip;
    let fastest_at_floor = r
        .points
        .iter()
        .filter(|p| r.at_floor(p))
        .min_by(|a, b| a.time().total_cmp(&b.time()));
    parts.push(match fastest_at_floor {
        Some(p) => format!(
            "the fastest setting at the noise floor (FLIP ≤ {floor:.4}) is `{}`, {:.3}s ({:.1}× the base time)",
            p.label(),
            p.time(),
            p.time() / base.time().max(1e-9)
        ),
        None => {
            let best = r
                .points
                .iter()
                .min_by(|a, b| a.error.flip.total_cmp(&b.error.flip))
                .unwrap_or(base);
            format!(
                "no swept setting reaches the noise floor (FLIP {floor:.4}); the most accurate, `{}`, is {:.1}× it, so the reference still ranks every setting",
                best.label(),
                best.error.flip / floor.max(1e-12)
            )
        }
    });
    let mut text = parts.join("; ");
    if let Some(c) = text.get(..1) {
        text = c.to_uppercase() + &text[1..];
    }
    text + "."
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
    let mut ratios = format!(
        "{:.1}× the most samples per pixel swept ({})",
        rs.spp as f64 / r.max_spp().max(1) as f64,
        r.max_spp()
    );
    if let Some(n) = r.max_light_samples() {
        let ours = super::sweep::light_samples(rs);
        let _ = write!(
            ratios,
            "; {ours} shadow samples per pixel and emitter, {:.1}× the most swept ({n})",
            ours as f64 / n.max(1) as f64
        );
    }
    let (fe, fa) = (&r.reference.noise.exact, &r.reference.noise.as_noisy);
    let _ = writeln!(
        md,
        "Sweep at {}×{}. Reference: {} spp as two independent halves of {} (own seeds), depth {}, f64 shading, backend {}{}{}, rendered in {:.1} s{}; {ratios}.\n",
        r.reference.film.width,
        r.reference.film.height,
        rs.spp,
        rs.spp / 2,
        rs.max_depth,
        rs.backend.kind,
        if rs.backend.is_robust_embree() { " (robust)" } else { "" },
        if r.has_area_lights { format!(", area lights by Monte Carlo with {} samples per emitter", rs.area_light_samples) } else { String::new() },
        r.reference.render_time.as_secs_f64(),
        if r.reference.cached { " (cached)" } else { "" }
    );
    let at_floor = r.points.iter().filter(|p| r.at_floor(p)).count();
    let _ = writeln!(
        md,
        "Noise floor of the reference (from its halves): an exact image would measure FLIP {:.4}, RMSE {:.3e}, mean rel. error {:.3e} against it; an image as noisy as the reference measures FLIP {:.4}, RMSE {:.3e}, mean rel. error {:.3e}. Settings with FLIP up to the latter are *at the noise floor* (✓ in the table): their own error is no larger than the reference's, so this reference cannot rank them; {at_floor} of {} are. The floor covers sampling noise only, not the bias the reference shares with every setting (its depth, its model).\n",
        fe.flip, fe.rmse, fe.mean_relative, fa.flip, fa.rmse, fa.mean_relative,
        r.points.len()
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
    let recs: Vec<String> = budget_recommendations(r)
        .iter()
        .map(|(f, p)| {
            format!(
                "within {} ({:.3}s): `{}` — {:.3}s, FLIP {:.4}{}",
                times(*f),
                r.points[0].time() * f,
                p.label(),
                p.time(),
                p.error.flip,
                if r.at_floor(p) {
                    ", at the noise floor"
                } else {
                    ""
                }
            )
        })
        .collect();
    let _ = writeln!(
        md,
        "- **Recommended at a time budget** (a multiple of the base time; the lowest FLIP no slower, ties within 5% or at the noise floor going to the fastest, and the smaller budget's pick kept unless FLIP falls by 5%): {}.",
        recs.join("; ")
    );
    let _ = writeln!(
        md,
        "- **For the scene class** ({}): {}",
        r.class(),
        class_reading(r, false)
    );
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
        "| setting | median time (s) | rays | RMSE | mean rel. error | FLIP | at floor |"
    );
    let _ = writeln!(md, "|---|---:|---:|---:|---:|---:|:---:|");
    for p in &r.points {
        let _ = writeln!(
            md,
            "| `{}` | {:.3} | {} | {:.3e} | {:.3e} | {:.4} | {} |",
            p.label(),
            p.time(),
            p.rays,
            p.error.rmse,
            p.error.mean_relative,
            p.error.flip,
            if r.at_floor(p) { "✓" } else { "" }
        );
    }
    for (name, e) in [
        ("reference: noise floor", fe),
        ("reference: as noisy as it", fa),
    ] {
        let _ = writeln!(
            md,
            "| *{name}* | {:.3} | {} | {:.3e} | {:.3e} | {:.4} | |",
            r.reference.render_time.as_secs_f64(),
            r.reference.rays,
            e.rmse,
            e.mean_relative,
            e.flip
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
