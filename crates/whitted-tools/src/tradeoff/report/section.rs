//! The markdown section of one scene: how the reference was made and how noisy it is, the
//! reading of the results, the table of every point and the error images.

use super::readings::knob_lines;
use super::recommend::{budget_recommendations, class_reading};
use super::{percent, slug, times, MEASURABLE};
use crate::html::markdown::target;
use crate::tradeoff::sweep::{light_samples, SweepResult};
use std::fmt::Write as _;

/// The section of the scene, its images and raw numbers linked under `link_prefix`.
pub(super) fn markdown(r: &SweepResult, scene_name: &str, link_prefix: &str) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "## {scene_name}\n");
    let _ = writeln!(md, "{}\n", reference_paragraph(r));
    let _ = writeln!(md, "{}\n", noise_paragraph(r));
    let link = |file: &str| target(&format!("{link_prefix}/{file}"));
    let _ = writeln!(md, "![Pareto: FLIP]({})\n", link("pareto-flip.svg"));
    let _ = writeln!(md, "Reading (generated from the numbers below):\n");
    md.push_str(&knob_lines(r));
    let _ = writeln!(md, "{}", recommendations_line(r));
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
    md.push_str(&table(r));
    let _ = writeln!(
        md,
        "\nSelected settings (left), the reference (middle) and the FLIP error map (right):\n"
    );
    for (p, _) in r.shown() {
        let label = p.label();
        let _ = writeln!(
            md,
            "`{label}`\n\n![{label}]({})\n",
            link(&format!("{}.png", slug(&label)))
        );
    }
    let _ = writeln!(
        md,
        "Raw numbers: [{link_prefix}/sweep.csv]({}); RMSE plot: [{link_prefix}/pareto-rmse.svg]({}).\n",
        link("sweep.csv"),
        link("pareto-rmse.svg")
    );
    md
}

/// The sweep's size and how the reference was made, with its samples against the most any
/// swept setting uses.
fn reference_paragraph(r: &SweepResult) -> String {
    let rs = &r.reference.settings;
    let mut ratios = format!(
        "{:.1}× the most samples per pixel swept ({})",
        r.spp_ratio(),
        r.max_spp()
    );
    if let (Some(n), Some(ratio)) = (r.max_light_samples(), r.light_ratio()) {
        let _ = write!(
            ratios,
            "; {} shadow samples per pixel and emitter, {ratio:.1}× the most swept ({n})",
            light_samples(rs)
        );
    }
    let area = if r.has_area_lights {
        format!(
            ", area lights by Monte Carlo with {} samples per emitter",
            rs.area_light_samples
        )
    } else {
        String::new()
    };
    format!(
        "Sweep at {}×{}. Reference: {} spp as two independent halves of {} (own seeds), depth {}, {} shading, backend {}{}{area}, rendered in {:.1} s{}; {ratios}.",
        r.reference.film.width,
        r.reference.film.height,
        rs.spp,
        rs.spp / 2,
        rs.max_depth,
        rs.precision,
        rs.backend.kind,
        if rs.backend.is_robust_embree() { " (robust)" } else { "" },
        r.reference.render_time.as_secs_f64(),
        if r.reference.cached { " (cached)" } else { "" }
    )
}

/// The reference's noise floor and how many settings are at it.
fn noise_paragraph(r: &SweepResult) -> String {
    let (fe, fa) = (&r.reference.noise.exact, &r.reference.noise.as_noisy);
    let at_floor = r.points.iter().filter(|p| r.at_floor(p)).count();
    format!(
        "Noise floor of the reference (from its halves): an exact image would measure FLIP {:.4}, RMSE {:.3e}, mean rel. error {:.3e} against it; an image as noisy as the reference measures FLIP {:.4}, RMSE {:.3e}, mean rel. error {:.3e}. Settings with FLIP up to the latter are *at the noise floor* (✓ in the table): their own error is no larger than the reference's, so this reference cannot rank them; {at_floor} of {} are. The floor covers sampling noise only, not the bias the reference shares with every setting (its depth, its model).",
        fe.flip, fe.rmse, fe.mean_relative, fa.flip, fa.rmse, fa.mean_relative,
        r.points.len()
    )
}

/// The recommended setting at each time budget, as one bullet.
fn recommendations_line(r: &SweepResult) -> String {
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
    let m = percent(MEASURABLE);
    format!(
        "- **Recommended at a time budget** (a multiple of the base time; the lowest FLIP no slower, ties within {m} or at the noise floor going to the fastest, and the smaller budget's pick kept unless FLIP falls by {m}): {}.",
        recs.join("; ")
    )
}

/// Every point's numbers, then the reference's own two rows.
fn table(r: &SweepResult) -> String {
    let mut md = String::new();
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
    let noise = &r.reference.noise;
    for (name, e) in [
        ("reference: noise floor", &noise.exact),
        ("reference: as noisy as it", &noise.as_noisy),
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
    md
}
