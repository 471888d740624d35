//! Every figure of a run as CSV, one table per kind: throughput, builds, paired ratios,
//! renders. Named scenes and the series share the files (the scene column tells them apart),
//! except renders, which the series has none of.

use crate::bench::BenchReport;
use std::fmt::Write;

/// Ray throughput as CSV, one row per (scene, configuration, workload, calls, threads), for
/// the named scenes and the series alike.
pub fn throughput_csv(r: &BenchReport) -> String {
    let mut o = String::from(
        "scene,triangles,config,workload,calls,threads,rays,median_s,mrays_per_s,ns_per_ray,hits,samples_s\n",
    );
    for s in r.all_scenes() {
        for t in &s.throughput {
            let samples: Vec<String> = t.samples.iter().map(|x| format!("{x:.6}")).collect();
            let _ = writeln!(
                o,
                "{},{},{},{},{},{},{},{:.6},{:.3},{:.1},{},{}",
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
                samples.join(";")
            );
        }
    }
    o
}

/// Builds as CSV.
pub fn builds_csv(r: &BenchReport) -> String {
    let mut o = String::from("scene,triangles,config,build_ms,memory_bytes,reps\n");
    for s in r.all_scenes() {
        for b in &s.builds {
            let _ = writeln!(
                o,
                "{},{},{},{:.3},{},{}",
                s.name,
                s.triangles,
                b.subject,
                b.build_ms(),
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
    let mut o =
        String::from("scene,triangles,config,threads,render_s,rays,mrays_per_s,trace_share,reps\n");
    for s in &r.scenes {
        for x in &s.renders {
            let _ = writeln!(
                o,
                "{},{},{},{},{:.4},{},{:.2},{:.4},{}",
                s.name,
                s.triangles,
                x.subject,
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
