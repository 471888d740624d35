//! Markdown tables and CSV from a [`BenchReport`]: every number in them comes from the
//! measurements, none is typed by hand.

use super::{BenchReport, Config, Mode, SceneResult, Workload};
use std::fmt::Write;
use whitted::accel::{EmbreeQuality, ObvhsPreset};

const EMBREE_MEDIUM: Config = Config::Embree {
    quality: EmbreeQuality::Medium,
    robust: false,
};
const RAW_MEDIUM: Config = Config::RawEmbree {
    quality: EmbreeQuality::Medium,
    robust: false,
};
const BVH2_MEDIUM: Config = Config::Obvhs {
    wide: false,
    preset: ObvhsPreset::Medium,
};
const CWBVH_MEDIUM: Config = Config::Obvhs {
    wide: true,
    preset: ObvhsPreset::Medium,
};

/// The thread counts present in a scene's results, ascending.
fn thread_counts(s: &SceneResult) -> Vec<usize> {
    let mut t: Vec<usize> = s.throughput.iter().map(|t| t.threads).collect();
    t.sort_unstable();
    t.dedup();
    t
}

/// The configurations of a scene, in the order they were given.
fn configs(s: &SceneResult) -> Vec<Config> {
    s.builds.iter().map(|b| b.config).collect()
}

fn fmt_opt(v: Option<f64>, digits: usize) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:.digits$}"),
        _ => "–".into(),
    }
}

/// Throughput of a configuration's best (batched) mode.
fn mrays(s: &SceneResult, c: Config, w: Workload, m: Mode, t: usize) -> Option<f64> {
    s.find(c, w, m, t).map(|r| r.mrays())
}

fn ratio(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) if b > 0.0 => Some(a / b),
        _ => None,
    }
}

fn range(v: &[f64]) -> Option<(f64, f64)> {
    let v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    Some((
        v.iter().copied().fold(f64::INFINITY, f64::min),
        v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    ))
}

fn fmt_range(r: Option<(f64, f64)>, digits: usize, suffix: &str) -> String {
    match r {
        Some((a, b)) => format!("{a:.digits$}{suffix} to {b:.digits$}{suffix}"),
        None => "not measured".into(),
    }
}

/// The computed headline findings: wrapper overhead, Embree against obvhs, intersector share.
pub fn findings(r: &BenchReport) -> String {
    let mut o = String::new();
    let all = r.env.threads.max(1);
    let mut wrapper = Vec::new();
    let mut wrapper_single = Vec::new();
    let mut vs_bvh2: [Vec<f64>; 3] = Default::default();
    let mut vs_cwbvh: [Vec<f64>; 3] = Default::default();
    let mut share = Vec::new();
    let mut obvhs_wins = Vec::new();
    for s in &r.scenes {
        for t in thread_counts(s) {
            for w in Workload::ALL {
                if let Some(p) = s.paired(EMBREE_MEDIUM, w, Mode::Batch, t) {
                    wrapper.push(p.median);
                }
                if let Some(p) = s.paired(EMBREE_MEDIUM, w, Mode::Single, t) {
                    wrapper_single.push(p.median);
                }
            }
        }
        for (i, w) in Workload::ALL.iter().enumerate() {
            let e = mrays(s, EMBREE_MEDIUM, *w, Mode::Batch, all);
            if let Some(x) = ratio(e, mrays(s, BVH2_MEDIUM, *w, Mode::Batch, all)) {
                vs_bvh2[i].push(x);
            }
            if let Some(x) = ratio(e, mrays(s, CWBVH_MEDIUM, *w, Mode::Batch, all)) {
                vs_cwbvh[i].push(x);
            }
            // Where any obvhs configuration beats the fastest Embree one.
            let best = |embree: bool| {
                configs(s)
                    .into_iter()
                    .filter(|c| c.is_embree() == embree && !matches!(c, Config::RawEmbree { .. }))
                    .filter_map(|c| mrays(s, c, *w, Mode::Batch, all).map(|m| (m, c)))
                    .max_by(|a, b| a.0.total_cmp(&b.0))
            };
            if let (Some((eb, ec)), Some((ob, oc))) = (best(true), best(false)) {
                if ob > eb {
                    obvhs_wins.push(format!(
                        "{} {} rays ({} {:.1} vs {} {:.1} Mrays/s)",
                        s.name,
                        w.name(),
                        oc,
                        ob,
                        ec,
                        eb
                    ));
                }
            }
        }
        if let Some(x) = s.render(EMBREE_MEDIUM, all) {
            share.push(100.0 * x.trace_share);
        }
    }
    let _ =
        writeln!(
        o,
        "- **Wrapper overhead** (embree-medium through the safe wrapper over raw-embree-medium, \
         same rays, throughput ratio from paired passes; median over every scene, workload and \
         thread count, with the range of the per-case medians): batched (16-wide packets) {} \
         ({}); single-ray calls {} ({}). 1.000 means no overhead; 0.970 is the 3% target.",
        fmt_opt((!wrapper.is_empty()).then(|| crate::stats::median(&wrapper)), 3),
        fmt_range(range(&wrapper), 3, ""),
        fmt_opt((!wrapper_single.is_empty()).then(|| crate::stats::median(&wrapper_single)), 3),
        fmt_range(range(&wrapper_single), 3, "")
    );
    for (i, w) in Workload::ALL.iter().enumerate() {
        let _ = writeln!(
            o,
            "- **Embree / obvhs, {} rays** ({all} threads, batched, medium builds): {}× over \
             BVH2, {}× over CWBVH.",
            w.name(),
            fmt_range(range(&vs_bvh2[i]), 2, ""),
            fmt_range(range(&vs_cwbvh[i]), 2, "")
        );
    }
    if obvhs_wins.is_empty() {
        let _ = writeln!(
            o,
            "- **Where obvhs wins on ray throughput**: nowhere; the fastest Embree configuration \
             beats the fastest obvhs one on every scene and workload."
        );
    } else {
        let _ = writeln!(
            o,
            "- **Where obvhs wins on ray throughput**: {}.",
            obvhs_wins.join("; ")
        );
    }
    let _ = writeln!(
        o,
        "- **Share of render time inside intersection and occlusion calls** (embree-medium, \
         {all} threads, the scenes' own Whitted renders): {}.",
        fmt_range(range(&share), 0, "%")
    );
    o
}

/// The markdown report: machine, findings, per-scene tables, ratio tables, the series.
pub fn markdown(r: &BenchReport) -> String {
    let mut o = String::new();
    let e = &r.env;
    let _ = writeln!(o, "### Machine and run\n");
    let _ = writeln!(o, "| | |\n|---|---|");
    let _ = writeln!(o, "| CPU | {} |", e.cpu);
    let _ = writeln!(o, "| hardware threads | {} |", e.threads);
    let _ = writeln!(o, "| Embree | {} |", e.embree);
    let _ = writeln!(o, "| whitted | {} |", e.whitted);
    let _ = writeln!(o, "| date | {} |", e.date);
    let _ = writeln!(
        o,
        "| repetitions | {} per throughput figure, {} per build, {} per render (medians, interleaved) |",
        r.reps.0, r.reps.1, r.reps.2
    );
    let _ = writeln!(o, "| command | `{}` |\n", e.command);
    for (name, why) in &r.skipped {
        let _ = writeln!(o, "- skipped {name}: {why}");
    }
    if !r.skipped.is_empty() {
        o.push('\n');
    }

    let _ = writeln!(o, "### Findings (computed from the tables below)\n");
    o.push_str(&findings(r));
    o.push('\n');

    if !r.scenes.is_empty() {
        ratio_tables(&mut o, r);
    }
    for s in &r.scenes {
        scene_tables(&mut o, s);
    }
    if !r.series.is_empty() {
        series_table(&mut o, r);
    }
    o
}

fn ratio_tables(o: &mut String, r: &BenchReport) {
    let all = r.env.threads.max(1);
    let _ = writeln!(
        o,
        "### Wrapper over raw Embree (throughput ratio, same rays, medium build)\n"
    );
    let _ = writeln!(
        o,
        "Batched: `intersect_batch`/`occluded_batch` against `rtcIntersect16`/`rtcOccluded16`; \
         single: `intersect`/`occluded` against `rtcIntersect1`/`rtcOccluded1`. Each cell is the \
         median of `t_raw / t_wrapper` over back-to-back pairs of passes (alternating which goes \
         first), with the interquartile range of the pairs in brackets.\n"
    );
    let mut head = String::from("| scene | threads |");
    let mut rule = String::from("|---|---|");
    for w in Workload::ALL {
        let _ = write!(head, " {} batched | {} single |", w.name(), w.name());
        rule.push_str("---|---|");
    }
    let _ = writeln!(o, "{head}\n{rule}");
    for s in &r.scenes {
        for t in thread_counts(s) {
            let _ = write!(o, "| {} | {t} |", s.name);
            for w in Workload::ALL {
                for m in [Mode::Batch, Mode::Single] {
                    let cell = match s.paired(EMBREE_MEDIUM, w, m, t) {
                        Some(p) => format!(
                            "{:.3} [{:.3}–{:.3}]",
                            p.median, p.quartiles.0, p.quartiles.1
                        ),
                        None => fmt_opt(
                            ratio(
                                mrays(s, EMBREE_MEDIUM, w, m, t),
                                mrays(s, RAW_MEDIUM, w, m, t),
                            ),
                            3,
                        ),
                    };
                    let _ = write!(o, " {cell} |");
                }
            }
            o.push('\n');
        }
    }
    o.push('\n');

    let _ = writeln!(
        o,
        "### Embree over obvhs (throughput ratio, {all} threads, batched calls)\n"
    );
    let _ = writeln!(
        o,
        "embree-medium over obvhs-bvh2-medium and obvhs-cwbvh-medium; above 1 Embree is faster.\n"
    );
    let mut head = String::from("| scene |");
    let mut rule = String::from("|---|");
    for w in Workload::ALL {
        let _ = write!(head, " {} / BVH2 | {} / CWBVH |", w.name(), w.name());
        rule.push_str("---|---|");
    }
    let _ = writeln!(o, "{head}\n{rule}");
    for s in &r.scenes {
        let _ = write!(o, "| {} |", s.name);
        for w in Workload::ALL {
            let e = mrays(s, EMBREE_MEDIUM, w, Mode::Batch, all);
            for c in [BVH2_MEDIUM, CWBVH_MEDIUM] {
                let _ = write!(
                    o,
                    " {} |",
                    fmt_opt(ratio(e, mrays(s, c, w, Mode::Batch, all)), 2)
                );
            }
        }
        o.push('\n');
    }
    o.push('\n');
}

fn scene_tables(o: &mut String, s: &SceneResult) {
    let threads = thread_counts(s);
    let _ = writeln!(
        o,
        "### {} ({} triangles)\n\nRays: {}×{} camera rays, one bounce and one shadow ray per camera hit. \
         Render: the scene's own Whitted frame, {}×{} at {} spp.\n",
        s.name,
        s.triangles,
        s.ray_image.0,
        s.ray_image.1,
        s.render_image.0,
        s.render_image.1,
        s.render_image.2
    );
    let render_threads: Vec<usize> = {
        let mut t: Vec<usize> = s.renders.iter().map(|r| r.threads).collect();
        t.sort_unstable();
        t.dedup();
        t.reverse();
        t
    };
    let mut head = String::from("| configuration | build ms | memory KiB |");
    let mut rule = String::from("|---|---|---|");
    for t in &render_threads {
        let _ = write!(head, " render s ({t} thr) |");
        rule.push_str("---|");
    }
    if let Some(t) = render_threads.first() {
        let _ = write!(head, " render Mrays/s ({t} thr) | in intersector |");
        rule.push_str("---|---|");
    }
    let _ = writeln!(o, "{head}\n{rule}");
    for b in &s.builds {
        let _ = write!(
            o,
            "| {} | {:.1} | {} |",
            b.config,
            b.build_time.as_secs_f64() * 1e3,
            if b.memory_bytes > 0 {
                format!("{}", b.memory_bytes / 1024)
            } else {
                "–".into()
            }
        );
        for &t in &render_threads {
            let _ = write!(
                o,
                " {} |",
                fmt_opt(
                    s.render(b.config, t).map(|r| r.render_time.as_secs_f64()),
                    3
                )
            );
        }
        if let Some(&t) = render_threads.first() {
            let r = s.render(b.config, t);
            let _ = write!(
                o,
                " {} | {} |",
                fmt_opt(r.map(|r| r.mrays()), 1),
                r.map_or("–".into(), |r| format!("{:.0}%", 100.0 * r.trace_share))
            );
        }
        o.push('\n');
    }
    o.push('\n');

    let _ = writeln!(o, "Ray throughput, Mrays/s:\n");
    let mut head = String::from("| configuration | calls |");
    let mut rule = String::from("|---|---|");
    for w in Workload::ALL {
        for t in &threads {
            let _ = write!(head, " {} {t} thr |", w.name());
            rule.push_str("---|");
        }
    }
    let _ = writeln!(o, "{head}\n{rule}");
    for c in configs(s) {
        for m in [Mode::Batch, Mode::Single] {
            if !s.throughput.iter().any(|t| t.config == c && t.mode == m) {
                continue;
            }
            let calls = match (c, m) {
                (Config::RawEmbree { .. }, Mode::Batch) => "rtc*16",
                (Config::RawEmbree { .. }, Mode::Single) => "rtc*1",
                (Config::Obvhs { .. }, _) => "batch (loop)",
                (_, Mode::Batch) => "batch (16-wide)",
                (_, Mode::Single) => "single",
            };
            let _ = write!(o, "| {c} | {calls} |");
            for w in Workload::ALL {
                for &t in &threads {
                    let _ = write!(o, " {} |", fmt_opt(mrays(s, c, w, m, t), 1));
                }
            }
            o.push('\n');
        }
    }
    o.push('\n');
}

fn series_table(o: &mut String, r: &BenchReport) {
    let t = r
        .series
        .first()
        .and_then(|s| thread_counts(s).first().copied())
        .unwrap_or(1);
    let _ = writeln!(
        o,
        "### Scaling: procedural spheres\n\nBuild time (ms, all threads) and per-ray cost \
         (ns per ray on {t} thread, batched calls) against triangle count.\n"
    );
    let cfgs = r.series.first().map(configs).unwrap_or_default();
    let mut head = String::from("| triangles | measure |");
    let mut rule = String::from("|---|---|");
    for c in &cfgs {
        let _ = write!(head, " {c} |");
        rule.push_str("---|");
    }
    let _ = writeln!(o, "{head}\n{rule}");
    for s in &r.series {
        let _ = write!(o, "| {} | build ms |", s.triangles);
        for &c in &cfgs {
            let _ = write!(
                o,
                " {} |",
                fmt_opt(s.build(c).map(|b| b.build_time.as_secs_f64() * 1e3), 1)
            );
        }
        o.push('\n');
        for w in Workload::ALL {
            let _ = write!(o, "| {} | {} ns/ray |", s.triangles, w.name());
            for &c in &cfgs {
                let _ = write!(
                    o,
                    " {} |",
                    fmt_opt(s.find(c, w, Mode::Batch, t).map(|x| x.ns_per_ray()), 0)
                );
            }
            o.push('\n');
        }
    }
    o.push('\n');
}

/// Ray throughput as CSV, one row per (scene, configuration, workload, calls, threads), for
/// the named scenes and the series alike.
pub fn throughput_csv(r: &BenchReport) -> String {
    let mut o = String::from(
        "scene,triangles,config,workload,calls,threads,rays,median_s,mrays_per_s,ns_per_ray,hits,samples_s\n",
    );
    for s in r.scenes.iter().chain(&r.series) {
        for t in &s.throughput {
            let samples: Vec<String> = t.samples.iter().map(|x| format!("{x:.6}")).collect();
            let _ = writeln!(
                o,
                "{},{},{},{},{},{},{},{:.6},{:.3},{:.1},{},{}",
                s.name,
                s.triangles,
                t.config,
                t.workload.name(),
                t.mode.name(),
                t.threads,
                t.rays,
                t.seconds,
                t.mrays(),
                t.ns_per_ray(),
                t.hits,
                samples.join(";")
            );
        }
    }
    o
}

/// Builds as CSV.
pub fn builds_csv(r: &BenchReport) -> String {
    let mut o = String::from("scene,triangles,config,build_ms,memory_bytes,reps\n");
    for s in r.scenes.iter().chain(&r.series) {
        for b in &s.builds {
            let _ = writeln!(
                o,
                "{},{},{},{:.3},{},{}",
                s.name,
                s.triangles,
                b.config,
                b.build_time.as_secs_f64() * 1e3,
                b.memory_bytes,
                b.reps
            );
        }
    }
    o
}

/// Paired wrapper/raw ratios as CSV.
pub fn paired_csv(r: &BenchReport) -> String {
    let mut o = String::from(
        "scene,triangles,wrapper,raw,workload,calls,threads,pairs,median_ratio,q1,q3\n",
    );
    for s in r.scenes.iter().chain(&r.series) {
        for p in &s.paired {
            let _ = writeln!(
                o,
                "{},{},{},{},{},{},{},{},{:.4},{:.4},{:.4}",
                s.name,
                s.triangles,
                p.wrapper,
                p.raw,
                p.workload.name(),
                p.mode.name(),
                p.threads,
                p.pairs,
                p.median,
                p.quartiles.0,
                p.quartiles.1
            );
        }
    }
    o
}

/// Renders as CSV.
pub fn renders_csv(r: &BenchReport) -> String {
    let mut o =
        String::from("scene,triangles,config,threads,render_s,rays,mrays_per_s,trace_share,reps\n");
    for s in &r.scenes {
        for x in &s.renders {
            let _ = writeln!(
                o,
                "{},{},{},{},{:.4},{},{:.2},{:.4},{}",
                s.name,
                s.triangles,
                x.config,
                x.threads,
                x.render_time.as_secs_f64(),
                x.rays,
                x.mrays(),
                x.trace_share,
                x.reps
            );
        }
    }
    o
}

/// Replaces the text between `<!-- BEGIN {tag} -->` and `<!-- END {tag} -->` in `doc` with
/// `content` (markers kept); appends a marked section when the markers are absent.
pub fn splice(doc: &str, tag: &str, content: &str) -> String {
    let begin = format!("<!-- BEGIN {tag} -->");
    let end = format!("<!-- END {tag} -->");
    match (doc.find(&begin), doc.find(&end)) {
        (Some(b), Some(e)) if e > b => format!(
            "{}{begin}\n{}\n{}",
            &doc[..b],
            content.trim_end(),
            &doc[e..]
        ),
        _ => format!(
            "{}\n{begin}\n{}\n{end}\n",
            doc.trim_end(),
            content.trim_end()
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splice_replaces_between_markers_and_appends_otherwise() {
        let doc = "a\n<!-- BEGIN X -->\nold\n<!-- END X -->\nb\n";
        let s = splice(doc, "X", "new");
        assert_eq!(s, "a\n<!-- BEGIN X -->\nnew\n<!-- END X -->\nb\n");
        let t = splice("intro\n", "Y", "body\n");
        assert_eq!(t, "intro\n<!-- BEGIN Y -->\nbody\n<!-- END Y -->\n");
        assert_eq!(
            splice(&t, "Y", "other"),
            "intro\n<!-- BEGIN Y -->\nother\n<!-- END Y -->\n"
        );
    }
}
