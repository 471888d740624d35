//! Every figure of a run as CSV, one table per kind: throughput, builds, paired ratios,
//! renders. Named scenes and the series share the files (the scene column tells them apart),
//! except renders, which the series has none of.

use super::series::{boundaries, cost_fit, region_fits, region_names};
use crate::bench::{BenchReport, Mode, Workload};
use std::fmt::Write;

/// Ray throughput as CSV, one row per (scene, configuration, workload, calls, threads), for
/// the named scenes and the series alike, with every kept sample and its wait share.
pub fn throughput_csv(r: &BenchReport) -> String {
    let mut o = String::from(
        "scene,triangles,config,workload,calls,threads,rays,median_s,mrays_per_s,ns_per_ray,hits,samples_s,waited\n",
    );
    for s in r.all_scenes() {
        for t in &s.throughput {
            let samples: Vec<String> = t.samples.iter().map(|x| format!("{x:.6}")).collect();
            let waited: Vec<String> = t.waited.iter().map(|x| format!("{x:.4}")).collect();
            let _ = writeln!(
                o,
                "{},{},{},{},{},{},{},{:.6},{:.3},{:.1},{},{},{}",
                s.name,
                s.triangles,
                t.subject,
                t.workload.name(),
                t.mode.name(),
                t.threads,
                t.rays,
                t.seconds,
                t.mrays(),
                t.ns_per_ray(),
                t.hits,
                samples.join(";"),
                waited.join(";")
            );
        }
    }
    o
}

/// Builds as CSV.
pub fn builds_csv(r: &BenchReport) -> String {
    let mut o = String::from(
        "scene,triangles,config,build_ms,memory_bytes,peak_rss_bytes,resident_rss_bytes,reps\n",
    );
    let opt = |v: Option<u64>| v.map_or(String::new(), |v| v.to_string());
    for s in r.all_scenes() {
        for b in &s.builds {
            let _ = writeln!(
                o,
                "{},{},{},{:.3},{},{},{},{}",
                s.name,
                s.triangles,
                b.subject,
                b.build_ms(),
                b.memory_bytes,
                opt(b.peak_bytes),
                opt(b.resident_bytes),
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
    for s in r.all_scenes() {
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
    let mut o = String::from(
        "scene,triangles,config,threads,render_s,rays,mrays_per_s,trace_share,reps,samples_s,others_share\n",
    );
    for s in &r.scenes {
        for x in &s.renders {
            let samples: Vec<String> = x.samples.iter().map(|v| format!("{v:.4}")).collect();
            let others: Vec<String> = x.waited.iter().map(|v| format!("{v:.4}")).collect();
            let _ = writeln!(
                o,
                "{},{},{},{},{:.4},{},{:.2},{:.4},{},{},{}",
                s.name,
                s.triangles,
                x.subject,
                x.threads,
                x.render_time.as_secs_f64(),
                x.rays,
                x.mrays(),
                x.trace_share,
                x.reps,
                samples.join(";"),
                others.join(";")
            );
        }
    }
    o
}

/// Thread scaling as CSV: one row per (scene, configuration, workload, calls) of ray
/// throughput, per (scene, configuration) of renders (workload `render`), and the machine
/// check per scene (configuration `machine-check`); the median and quartiles of the
/// per-repetition ratios.
pub fn scaling_csv(r: &BenchReport) -> String {
    let mut o = String::from(
        "scene,triangles,config,workload,calls,threads_lo,threads_hi,pairs,median,q1,q3\n",
    );
    let mut line =
        |s: &crate::bench::SceneResult, c: &str, w: &str, m: &str, k: crate::bench::Scaling| {
            let _ = writeln!(
                o,
                "{},{},{},{},{},{},{},{},{:.4},{:.4},{:.4}",
                s.name,
                s.triangles,
                c,
                w,
                m,
                k.threads.0,
                k.threads.1,
                k.pairs,
                k.median,
                k.quartiles.0,
                k.quartiles.1
            );
        };
    for s in r.all_scenes() {
        for c in s.subjects() {
            for m in Mode::ALL {
                for w in Workload::ALL {
                    if let Some(k) = s.thread_scaling(c, w, m) {
                        line(s, &c.label(), w.name(), m.name(), k);
                    }
                }
            }
            if let Some(k) = s.render_scaling(c) {
                line(s, &c.label(), "render", "render", k);
            }
        }
        if let Some(k) = s.cpu_check() {
            line(s, "machine-check", "arithmetic", "", k);
        }
    }
    o
}

/// The series' fitted slopes of per-ray cost against log2(triangles) as CSV: per series,
/// configuration, workload and thread count, over every size (`region` `all`) and within
/// each region of structure size (`≤ 2 MiB`, `2 MiB–16 MiB`, …; see `series::boundaries`).
pub fn slopes_csv(r: &BenchReport) -> String {
    let mut o = String::from(
        "series,config,workload,threads,region,points,slope_ns_per_doubling,intercept_ns,r2\n",
    );
    let bounds: Vec<u64> = boundaries(r).iter().map(|b| b.bytes).collect();
    let names = region_names(&bounds);
    for s in &r.series {
        for c in s.subjects() {
            for w in Workload::ALL {
                for t in s.thread_counts() {
                    let mut fits = vec![("all".to_string(), cost_fit(s, c, w, t))];
                    if !bounds.is_empty() {
                        fits.extend(names.iter().cloned().zip(region_fits(s, c, w, t, &bounds)));
                    }
                    for (region, f) in fits {
                        let Some(f) = f else { continue };
                        let _ = writeln!(
                            o,
                            "{},{},{},{},{},{},{:.3},{:.3},{:.4}",
                            s.kind.name(),
                            c,
                            w.name(),
                            t,
                            region,
                            f.points,
                            f.slope,
                            f.intercept,
                            f.r2
                        );
                    }
                }
            }
        }
    }
    o
}
