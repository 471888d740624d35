//! The sections of the procedural series: builds and memory, what the rays hit, per-ray cost
//! on each thread count, the fitted slope of cost against log2(triangles) (overall and within
//! each cache level), where each structure outgrows the caches, Embree's lead over obvhs, and
//! thread scaling; and the computed findings of the tessellation series.

use super::fmt_opt;
use super::tables::{head, row};
use crate::bench::{BenchReport, Mode, SceneResult, Series, SeriesKind, Subject, Workload};
use crate::machine::{bytes_text, latency_steps, outer_caches, Cache};
use crate::stats::{fit_log2, fit_power, LineFit};
use std::fmt::Write;

/// The fit of `ns per ray = a + b · log2(triangles)` for a subject's batched calls on
/// `threads` over every size of the series.
pub fn cost_fit(s: &Series, c: Subject, w: Workload, threads: usize) -> Option<LineFit> {
    fit_log2(&s.cost_points(c, w, threads))
}

/// The fit of `build time = k · triangles^e` (`slope` is `e`) over the series.
pub fn build_fit(s: &Series, c: Subject) -> Option<LineFit> {
    fit_power(&s.points(|x| x.build(c).map(|b| b.build_ms())))
}

/// Bytes per triangle of a subject's structure at the largest size that reports it.
pub fn bytes_per_triangle(s: &Series, c: Subject) -> Option<f64> {
    s.sizes
        .iter()
        .rev()
        .filter_map(|x| {
            x.build(c)
                .filter(|b| b.memory_bytes > 0)
                .map(|b| b.memory_bytes as f64 / x.triangles as f64)
        })
        .next()
}

/// The triangle count at which a subject's structure grows past `cache_bytes` (from its bytes
/// per triangle: structures grow in proportion to the count).
pub fn crossing(s: &Series, c: Subject, cache_bytes: u64) -> Option<f64> {
    bytes_per_triangle(s, c).map(|b| cache_bytes as f64 / b)
}

/// A size a structure can outgrow: a cache as `/sys` names it, or a step of the measured load
/// latency (`machine::latency_steps`).
#[derive(Clone, Debug, PartialEq)]
pub struct Boundary {
    /// Bytes.
    pub bytes: u64,
    /// What it is, e.g. "L2 (2 MiB)" or "latency step (16 MiB)".
    pub name: String,
}

/// A latency step counts where the latency at the next size is at least this many times
/// that of the size before.
pub const LATENCY_STEP: f64 = 2.5;

/// The boundaries of the report's cache regions, ascending: the outer caches of `/sys` (L2,
/// L3) and every step of the measured latency from half the smallest of them up that is not
/// within a factor of 2.5 of one already there (on this virtual machine the latency steps
/// after 16 MiB although `/sys` says L3 is 480 MiB).
pub fn boundaries(r: &BenchReport) -> Vec<Boundary> {
    let mut v: Vec<Boundary> = outer_caches(&r.env.caches)
        .iter()
        .map(|c| Boundary {
            bytes: c.bytes,
            name: format!("L{} ({})", c.level, bytes_text(c.bytes)),
        })
        .collect();
    let floor = v.first().map_or(0, |b| b.bytes / 2);
    for s in latency_steps(&r.env.latency, LATENCY_STEP) {
        let near = v.iter().any(|b| {
            let (a, c) = (b.bytes.min(s) as f64, b.bytes.max(s) as f64);
            c / a < 2.5
        });
        if s >= floor && !near {
            v.push(Boundary {
                bytes: s,
                name: format!("latency step ({})", bytes_text(s)),
            });
        }
    }
    v.sort_by_key(|b| b.bytes);
    v
}

/// The names of the regions `bounds` cut sizes into: "≤ 2 MiB", "2 MiB–16 MiB", …, "> 480 MiB".
pub fn region_names(bounds: &[u64]) -> Vec<String> {
    let mut v = Vec::new();
    if let Some(&b) = bounds.first() {
        v.push(format!("≤ {}", bytes_text(b)));
    }
    for w in bounds.windows(2) {
        v.push(format!("{}–{}", bytes_text(w[0]), bytes_text(w[1])));
    }
    if let Some(&b) = bounds.last() {
        v.push(format!("> {}", bytes_text(b)));
    }
    v
}

/// Which region a structure of `bytes` falls in: 0 at or below the first of `bounds`, …,
/// `bounds.len()` above them all.
fn region(bytes: usize, bounds: &[u64]) -> usize {
    bounds
        .iter()
        .position(|&c| bytes as u64 <= c)
        .unwrap_or(bounds.len())
}

/// The fits of cost against log2(triangles) within each region (see `region`): the sizes
/// whose structure falls in it, together with the last size of the region before (so that a
/// region's slope includes the step into it). `None` where fewer than two sizes fall in.
pub fn region_fits(
    s: &Series,
    c: Subject,
    w: Workload,
    threads: usize,
    bounds: &[u64],
) -> Vec<Option<LineFit>> {
    let mut by_region: Vec<Vec<(f64, f64)>> = vec![Vec::new(); bounds.len() + 1];
    for x in &s.sizes {
        let (Some(b), Some(t)) = (x.build(c), x.find(c, w, Mode::Batch, threads)) else {
            continue;
        };
        if b.memory_bytes == 0 {
            continue;
        }
        by_region[region(b.memory_bytes, bounds)].push((x.triangles as f64, t.ns_per_ray()));
    }
    (0..by_region.len())
        .map(|k| {
            let mut pts = by_region[k].clone();
            if k > 0 && !pts.is_empty() {
                if let Some(prev) = by_region[..k].iter().rev().find_map(|v| v.last()) {
                    pts.insert(0, *prev);
                }
            }
            fit_log2(&pts)
        })
        .collect()
}

/// `"1.6e7"`-style short triangle counts for column heads.
pub fn short_count(n: f64) -> String {
    if n < 1000.0 {
        return format!("{n:.0}");
    }
    let e = n.log10().floor() as i32;
    let m = n / 10f64.powi(e);
    if (m - m.round()).abs() < 0.05 {
        format!("{:.0}e{e}", m.round())
    } else {
        format!("{m:.1}e{e}")
    }
}

/// Writes one series' section: heading, what it varies, what was skipped, and its tables.
pub fn section(o: &mut String, r: &BenchReport, s: &Series) {
    let _ = writeln!(o, "### {}\n\n{}\n", s.kind.title(), s.kind.varies());
    for why in &s.skipped {
        let _ = writeln!(o, "- skipped {why}");
    }
    if !s.skipped.is_empty() {
        o.push('\n');
    }
    let Some(first) = s.sizes.first() else {
        let _ = writeln!(o, "Nothing was measured.\n");
        return;
    };
    let _ = writeln!(
        o,
        "Rays per size: {}×{} camera rays, one bounce and one shadow ray per camera hit, in \
         chunks of {} that the threads take in turn. Per-ray cost is nanoseconds per ray per \
         thread (wall time × threads / rays) of batched calls; the figures are medians over \
         the repetitions.\n",
        first.ray_image.0,
        first.ray_image.1,
        crate::bench::CHUNK
    );
    builds(o, s);
    hits(o, s);
    costs(o, s);
    slopes(o, r, s);
    caches_table(o, r, s);
    lead(o, s);
    scaling(o, s);
}

/// Build time, the structure's size, and the build's peak, per subject and size.
fn builds(o: &mut String, s: &Series) {
    let subjects = s.subjects();
    let _ = writeln!(
        o,
        "Builds (all threads): build time in ms; the structure as the backend reports it \
         (Embree's memory monitor, which counts its copy of the mesh; obvhs: nodes and \
         triangles); the build's peak, how far the process's resident memory rose above its \
         level before the build (structure and the builder's scratch).\n"
    );
    head(
        o,
        ["triangles".to_string(), "measure".to_string()]
            .into_iter()
            .chain(subjects.iter().map(Subject::label)),
    );
    for x in &s.sizes {
        let cell = |f: &dyn Fn(&crate::bench::BuildResult) -> Option<String>| {
            subjects
                .iter()
                .map(|&c| x.build(c).and_then(f).unwrap_or_else(|| "–".into()))
                .collect::<Vec<_>>()
        };
        let rows: [(&str, Vec<String>); 4] = [
            ("build ms", cell(&|b| Some(format!("{:.1}", b.build_ms())))),
            (
                "structure MiB",
                cell(&|b| {
                    (b.memory_bytes > 0)
                        .then(|| format!("{:.1}", b.memory_bytes as f64 / 1048576.0))
                }),
            ),
            (
                "bytes / triangle",
                cell(&|b| {
                    (b.memory_bytes > 0)
                        .then(|| format!("{:.0}", b.memory_bytes as f64 / x.triangles as f64))
                }),
            ),
            (
                "build peak MiB",
                cell(&|b| b.peak_bytes.map(|p| format!("{:.1}", p as f64 / 1048576.0))),
            ),
        ];
        for (what, cells) in rows {
            row(
                o,
                [x.triangles.to_string(), what.to_string()]
                    .into_iter()
                    .chain(cells),
            );
        }
    }
    o.push('\n');
    let fits: Vec<String> = subjects
        .iter()
        .filter_map(|&c| build_fit(s, c).map(|f| format!("{c} {:.2}", f.slope)))
        .collect();
    if !fits.is_empty() {
        let _ = writeln!(
            o,
            "Build time grows as triangles^e, e fitted in log-log over the sizes: {}.\n",
            fits.join(", ")
        );
    }
}

/// The share of camera rays that hit, of bounce rays that hit, of shadow rays that are
/// occluded (first subject's figures on one thread): the same surfaces at every size.
fn hits(o: &mut String, s: &Series) {
    let Some(&c) = s.subjects().first() else {
        return;
    };
    let _ = writeln!(
        o,
        "What the rays do ({c}): the share of camera rays that hit, of bounce rays that hit \
         something, of shadow rays that are occluded, and the rays of each kind.\n"
    );
    head(
        o,
        [
            "triangles",
            "camera hit",
            "bounce hit",
            "shadow occluded",
            "rays (camera / bounce / shadow)",
        ]
        .map(String::from),
    );
    for x in &s.sizes {
        let t = x.thread_counts().first().copied().unwrap_or(1);
        let share = |w: Workload| {
            x.find(c, w, Mode::Batch, t)
                .map(|r| 100.0 * r.hits as f64 / r.rays.max(1) as f64)
        };
        let rays = |w: Workload| {
            x.find(c, w, Mode::Batch, t)
                .map_or("–".into(), |r| r.rays.to_string())
        };
        row(
            o,
            [
                x.triangles.to_string(),
                fmt_opt(share(Workload::Camera), 2) + "%",
                fmt_opt(share(Workload::Incoherent), 2) + "%",
                fmt_opt(share(Workload::Shadow), 2) + "%",
                format!(
                    "{} / {} / {}",
                    rays(Workload::Camera),
                    rays(Workload::Incoherent),
                    rays(Workload::Shadow)
                ),
            ],
        );
    }
    o.push('\n');
}

/// Per-ray cost per subject, size, ray kind and thread count.
fn costs(o: &mut String, s: &Series) {
    let subjects = s.subjects();
    let _ = writeln!(o, "Per-ray cost, ns per ray per thread (batched calls):\n");
    head(
        o,
        ["triangles".to_string(), "rays".to_string()]
            .into_iter()
            .chain(subjects.iter().map(Subject::label)),
    );
    for x in &s.sizes {
        for w in Workload::ALL {
            for t in x.thread_counts() {
                let cells = subjects
                    .iter()
                    .map(|&c| fmt_opt(x.find(c, w, Mode::Batch, t).map(|r| r.ns_per_ray()), 0));
                row(
                    o,
                    [x.triangles.to_string(), format!("{} {t} thr", w.name())]
                        .into_iter()
                        .chain(cells),
                );
            }
        }
    }
    o.push('\n');
}

/// The slope of cost against log2(triangles) per subject, ray kind and thread count, and
/// the growth from the smallest size to the largest; then the slopes within each cache level.
fn slopes(o: &mut String, r: &BenchReport, s: &Series) {
    let subjects = s.subjects();
    let threads = s.thread_counts();
    let (Some(lo), Some(hi)) = (s.sizes.first(), s.sizes.last()) else {
        return;
    };
    let _ = writeln!(
        o,
        "Fitted slope of per-ray cost against log2(triangles), ns per doubling of the count \
         (least squares over the sizes, batched calls), and the growth of the one-thread \
         cost from {} to {} triangles ({:.1} doublings):\n",
        lo.triangles,
        hi.triangles,
        (hi.triangles as f64 / lo.triangles as f64).log2()
    );
    let mut columns = vec!["configuration".to_string()];
    for w in Workload::ALL {
        columns.extend(threads.iter().map(|t| format!("{} {t} thr", w.name())));
        columns.push(format!("{} growth", w.name()));
    }
    head(o, columns);
    let t1 = threads.first().copied().unwrap_or(1);
    for &c in &subjects {
        let mut cells = vec![c.label()];
        for w in Workload::ALL {
            for &t in &threads {
                cells.push(cost_fit(s, c, w, t).map_or("–".into(), |f| format!("{:+.1}", f.slope)));
            }
            cells.push(fmt_opt(growth(s, c, w, t1), 2) + "×");
        }
        row(o, cells);
    }
    o.push('\n');
    let bounds = boundaries(r);
    if bounds.is_empty() {
        return;
    }
    let bytes: Vec<u64> = bounds.iter().map(|b| b.bytes).collect();
    let regions = region_names(&bytes);
    let _ = writeln!(
        o,
        "The same slope ({t1} thread) within each region of structure size, cut at {}: over \
         the sizes whose structure falls in the region, each with the last size before it (so \
         that the step over the boundary counts); – where fewer than two sizes fall in.\n",
        bounds
            .iter()
            .map(|b| b.name.clone())
            .collect::<Vec<_>>()
            .join(", ")
    );
    let mut columns = vec!["configuration".to_string()];
    for w in Workload::ALL {
        columns.extend(regions.iter().map(|g| format!("{} {g}", w.name())));
    }
    head(o, columns);
    for &c in &subjects {
        let mut cells = vec![c.label()];
        for w in Workload::ALL {
            for f in region_fits(s, c, w, t1, &bytes) {
                cells.push(f.map_or("–".into(), |f| format!("{:+.1}", f.slope)));
            }
        }
        row(o, cells);
    }
    o.push('\n');
}

/// Cost at the largest size over cost at the smallest (batched calls, `threads`).
pub fn growth(s: &Series, c: Subject, w: Workload, threads: usize) -> Option<f64> {
    let p = s.cost_points(c, w, threads);
    let (a, b) = (p.first()?, p.last()?);
    (p.len() >= 2 && a.1 > 0.0).then(|| b.1 / a.1)
}

/// Where each structure outgrows each boundary, with the machine's caches.
fn caches_table(o: &mut String, r: &BenchReport, s: &Series) {
    let bounds = boundaries(r);
    if bounds.is_empty() {
        let _ = writeln!(o, "The CPU's cache sizes are not known here (no /sys).\n");
        return;
    }
    let _ = writeln!(
        o,
        "Where each structure outgrows the caches. This CPU (from \
         `/sys/devices/system/cpu/cpu0/cache`): {}{}. The triangle count at which the \
         structure's size (its bytes per triangle at the largest size measured, times the \
         count) passes each:\n",
        r.env
            .caches
            .iter()
            .map(Cache::describe)
            .collect::<Vec<_>>()
            .join(", "),
        if bounds.iter().any(|b| b.name.starts_with("latency")) {
            "; and where the measured load latency steps up (see the memory latency table)"
        } else {
            ""
        }
    );
    head(
        o,
        ["configuration".to_string(), "bytes / triangle".to_string()]
            .into_iter()
            .chain(bounds.iter().map(|b| format!("past {}", b.name))),
    );
    for c in s.subjects() {
        let Some(b) = bytes_per_triangle(s, c) else {
            continue;
        };
        let cells = bounds
            .iter()
            .map(|k| crossing(s, c, k.bytes).map_or("–".into(), short_count));
        row(o, [c.label(), format!("{b:.0}")].into_iter().chain(cells));
    }
    o.push('\n');
}

/// The Embree subject the lead is measured from, and the obvhs ones it is measured against.
fn lead_subjects(s: &Series) -> Option<(Subject, Vec<Subject>)> {
    let subjects = s.subjects();
    let e = if subjects.contains(&Subject::EMBREE_MEDIUM) {
        Subject::EMBREE_MEDIUM
    } else {
        *subjects.iter().find(|c| c.is_embree() && !c.is_raw())?
    };
    let others: Vec<Subject> = [Subject::BVH2_MEDIUM, Subject::CWBVH_MEDIUM]
        .into_iter()
        .filter(|c| subjects.contains(c))
        .collect();
    (!others.is_empty()).then_some((e, others))
}

/// How many times Embree's per-ray cost an obvhs subject's is, at one size.
pub fn lead_at(x: &SceneResult, e: Subject, other: Subject, w: Workload, t: usize) -> Option<f64> {
    let a = x.find(e, w, Mode::Batch, t)?.ns_per_ray();
    let b = x.find(other, w, Mode::Batch, t)?.ns_per_ray();
    (a > 0.0).then(|| b / a)
}

/// Embree's lead over obvhs per size: obvhs's per-ray cost over embree-medium's.
fn lead(o: &mut String, s: &Series) {
    let Some((e, others)) = lead_subjects(s) else {
        return;
    };
    let threads = s.thread_counts();
    let _ = writeln!(
        o,
        "Embree's lead: the per-ray cost of obvhs over that of {e} (above 1 Embree is \
         faster), per size, ray kind and thread count:\n"
    );
    let mut columns = vec!["triangles".to_string()];
    for w in Workload::ALL {
        for &c in &others {
            for &t in &threads {
                columns.push(format!(
                    "{} {} {t} thr",
                    w.name(),
                    c.label()
                        .trim_start_matches("obvhs-")
                        .trim_end_matches("-medium")
                ));
            }
        }
    }
    head(o, columns);
    for x in &s.sizes {
        let mut cells = vec![x.triangles.to_string()];
        for w in Workload::ALL {
            for &c in &others {
                for &t in &threads {
                    cells.push(fmt_opt(lead_at(x, e, c, w, t), 2));
                }
            }
        }
        row(o, cells);
    }
    o.push('\n');
}

/// Thread scaling per subject and ray kind at every size, with the machine check and the
/// load average of each size.
fn scaling(o: &mut String, s: &Series) {
    let threads = s.thread_counts();
    let (Some(&lo), Some(&hi)) = (threads.first(), threads.last()) else {
        return;
    };
    if lo == hi {
        return;
    }
    let _ = writeln!(
        o,
        "Thread scaling: how many times faster {hi} threads ran than {lo} (batched calls; \
         median over repetitions of the ratio of samples taken back to back). \"machine \
         check\": the same ratio for a loop of register arithmetic, one copy per thread, \
         measured in every repetition: what the cores gave at that moment. \"waited\": the \
         median share of their time the threads of the kept samples spent runnable but \
         waiting for a CPU that another process held (a sample above 3% is taken again, up \
         to the `--tries` limit, and the least disturbed kept). \"load\": the 1-minute load \
         average when the size began.\n"
    );
    head(
        o,
        ["configuration".to_string(), "rays".to_string()]
            .into_iter()
            .chain(s.sizes.iter().map(|x| short_count(x.triangles as f64))),
    );
    for c in s.subjects() {
        for w in Workload::ALL {
            let cells = s
                .sizes
                .iter()
                .map(|x| fmt_opt(x.thread_scaling(c, w, Mode::Batch).map(|k| k.median), 2));
            row(
                o,
                [c.label(), w.name().to_string()].into_iter().chain(cells),
            );
        }
    }
    row(
        o,
        ["machine check".to_string(), "arithmetic".to_string()]
            .into_iter()
            .chain(
                s.sizes
                    .iter()
                    .map(|x| fmt_opt(x.cpu_check().map(|k| k.median), 2)),
            ),
    );
    for t in [lo, hi] {
        row(
            o,
            ["waited".to_string(), format!("{t} thr")]
                .into_iter()
                .chain(s.sizes.iter().map(|x| percent(x.waited(t)))),
        );
    }
    row(
        o,
        ["load".to_string(), "1 min".to_string()]
            .into_iter()
            .chain(s.sizes.iter().map(|x| fmt_opt(x.load.map(|l| l[0]), 2))),
    );
    o.push('\n');
}

/// A share as "1.2%", or a dash.
pub fn percent(v: Option<f64>) -> String {
    v.map_or("–".into(), |v| format!("{:.1}%", 100.0 * v))
}

/// The machine's load latency against buffer size, where the run measured it.
pub fn latency(o: &mut String, r: &BenchReport) {
    let l = &r.env.latency;
    let Some(&(_, first)) = l.first() else {
        return;
    };
    let _ = writeln!(
        o,
        "### Memory latency on this machine\n\nOne dependent load per step of a random \
         cycle through a buffer (one pointer per 64-byte line; `machine::latency_profile`): \
         what a traversal pays per node it does not find in a nearer cache, TLB misses \
         included. The structures of the series below are this large at the triangle counts \
         of the cache table.\n"
    );
    head(
        o,
        ["buffer", "ns per load", "× the smallest"].map(String::from),
    );
    for &(bytes, ns) in l {
        row(
            o,
            [
                bytes_text(bytes),
                format!("{ns:.1}"),
                format!("{:.1}", ns / first.max(1e-9)),
            ],
        );
    }
    o.push('\n');
}

/// The range of `v`'s finite values as "a to b", or "not measured".
fn span(v: &[f64], digits: usize, suffix: &str) -> String {
    let v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return "not measured".into();
    }
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    format!("{lo:.digits$}{suffix} to {hi:.digits$}{suffix}")
}

/// The computed findings of the tessellation series: cost growth, slopes, against the
/// scattered series, Embree's lead at the ends, thread scaling.
pub fn findings(o: &mut String, r: &BenchReport) {
    let scattered = r.series_of(SeriesKind::Scattered);
    for s in r.series.iter().filter(|s| s.kind.is_tessellation()) {
        let (Some(lo), Some(hi)) = (s.sizes.first(), s.sizes.last()) else {
            continue;
        };
        let t1 = s.thread_counts().first().copied().unwrap_or(1);
        let subjects = s.subjects();
        let mut parts = Vec::new();
        for w in Workload::ALL {
            let (mut embree, mut obvhs) = (Vec::new(), Vec::new());
            let (mut se, mut so) = (Vec::new(), Vec::new());
            for &c in &subjects {
                let (g, f) = (growth(s, c, w, t1), cost_fit(s, c, w, t1));
                let (gv, fv) = if c.is_embree() {
                    (&mut embree, &mut se)
                } else {
                    (&mut obvhs, &mut so)
                };
                gv.extend(g);
                fv.extend(f.map(|f| f.slope));
            }
            parts.push(format!(
                "{} rays ×{} on Embree (slopes {} ns per doubling), ×{} on obvhs ({})",
                w.name(),
                span(&embree, 2, ""),
                span(&se, 1, ""),
                span(&obvhs, 2, ""),
                span(&so, 1, "")
            ));
        }
        let _ = writeln!(
            o,
            "- **{}: per-ray cost from {} to {} triangles** ({:.0}× the count, {t1} thread, \
             batched): {}.",
            s.kind.name(),
            lo.triangles,
            hi.triangles,
            hi.triangles as f64 / lo.triangles as f64,
            parts.join("; ")
        );
        if let Some(sc) = scattered.filter(|x| x.sizes.len() >= 2) {
            let (a, b) = (&sc.sizes[0], &sc.sizes[sc.sizes.len() - 1]);
            let t = sc.thread_counts().first().copied().unwrap_or(1);
            let cmp: Vec<String> = Workload::ALL
                .iter()
                .filter_map(|&w| {
                    let c = Subject::EMBREE_MEDIUM;
                    let here = cost_fit(s, c, w, t1)?;
                    let there = cost_fit(sc, c, w, t)?;
                    Some(format!(
                        "{} {:+.1} here against {:+.1} there (×{} against ×{})",
                        w.name(),
                        here.slope,
                        there.slope,
                        fmt_opt(growth(s, c, w, t1), 1),
                        fmt_opt(growth(sc, c, w, t), 1)
                    ))
                })
                .collect();
            if !cmp.is_empty() {
                let _ = writeln!(
                    o,
                    "- **{} against the scattered series** (embree-medium, ns per doubling \
                     and growth over each series' range; scattered: {} to {} triangles): {}.",
                    s.kind.name(),
                    a.triangles,
                    b.triangles,
                    cmp.join("; ")
                );
            }
        }
        if let Some((e, others)) = lead_subjects(s) {
            let mut parts = Vec::new();
            for w in Workload::ALL {
                for &c in &others {
                    parts.push(format!(
                        "{} over {}: {} → {}",
                        w.name(),
                        c.label(),
                        fmt_opt(lead_at(lo, e, c, w, t1), 2),
                        fmt_opt(lead_at(hi, e, c, w, t1), 2)
                    ));
                }
            }
            let _ = writeln!(
                o,
                "- **{}: Embree's lead** ({e}'s speed over obvhs's, {t1} thread, smallest → \
                 largest size): {}.",
                s.kind.name(),
                parts.join("; ")
            );
        }
        let mut cases = super::findings::ScalingCases::default();
        for x in &s.sizes {
            for c in x.subjects() {
                for w in Workload::ALL {
                    if let Some(k) = x.thread_scaling(c, w, Mode::Batch) {
                        cases.cases.push((
                            k.median,
                            x.undisturbed(c, w, Mode::Batch),
                            format!("{} {c} {}", x.name, w.name()),
                        ));
                    }
                }
            }
        }
        if cases.count(None) > 0 {
            let tn = s.thread_counts().last().copied().unwrap_or(1);
            let cpu: Vec<f64> = s
                .sizes
                .iter()
                .filter_map(|x| x.cpu_check().map(|k| k.median))
                .collect();
            let waits = |t: usize| -> Vec<f64> {
                s.sizes
                    .iter()
                    .filter_map(|x| x.waited(t).map(|w| 100.0 * w))
                    .collect()
            };
            let _ = writeln!(
                o,
                "- **{}: thread scaling** ({tn} threads over {t1}) over every configuration, ray \
                 kind and size: {}. Over the {} cases whose samples waited under 3% of their \
                 time for a CPU on both thread counts: {}; over the {} others: {}. The machine \
                 check gave {} over the sizes; the kept samples' threads waited {} of their \
                 time on {t1} thread and {} on {tn} (per-size medians).",
                s.kind.name(),
                cases.describe(None),
                cases.count(Some(true)),
                cases.describe(Some(true)),
                cases.count(Some(false)),
                cases.describe(Some(false)),
                span(&cpu, 2, ""),
                span(&waits(t1), 1, "%"),
                span(&waits(tn), 1, "%")
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::{BuildResult, ThroughputResult};
    use std::time::Duration;

    /// A series of one subject whose cost is exactly `20 + 3 · log2(n)` ns on one thread
    /// and whose structure takes 100 bytes per triangle.
    fn synthetic() -> Series {
        let c = Subject::EMBREE_MEDIUM;
        let sizes = (0..6)
            .map(|k| {
                let n = 1000usize << (2 * k);
                let ns = 20.0 + 3.0 * (n as f64).log2();
                let rays = 1000;
                SceneResult {
                    name: format!("sphere-{n}"),
                    triangles: n,
                    ray_image: (32, 32),
                    render_image: (32, 32, 1),
                    builds: vec![BuildResult {
                        subject: c,
                        build_time: Duration::from_micros(n as u64),
                        memory_bytes: 100 * n,
                        reps: 1,
                        peak_bytes: Some(150 * n as u64),
                        resident_bytes: Some(100 * n as u64),
                        waited: Some(0.0),
                    }],
                    throughput: Workload::ALL
                        .iter()
                        .map(|&w| ThroughputResult {
                            subject: c,
                            workload: w,
                            mode: Mode::Batch,
                            threads: 1,
                            rays,
                            seconds: ns * 1e-9 * rays as f64,
                            samples: vec![ns * 1e-9 * rays as f64],
                            hits: 10,
                            waited: vec![0.0],
                        })
                        .collect(),
                    renders: Vec::new(),
                    paired: Vec::new(),
                    cpu_scaling: Vec::new(),
                    load: None,
                }
            })
            .collect();
        Series {
            kind: SeriesKind::Sphere,
            sizes,
            skipped: Vec::new(),
        }
    }

    fn cache(level: u32, bytes: u64) -> Cache {
        Cache {
            level,
            kind: "Unified".into(),
            bytes,
            shared_by: 1,
        }
    }

    #[test]
    fn the_fits_recover_the_slope_the_growth_and_the_crossings() {
        let s = synthetic();
        let c = Subject::EMBREE_MEDIUM;
        let f = cost_fit(&s, c, Workload::Shadow, 1).unwrap();
        assert!(
            (f.slope - 3.0).abs() < 1e-6 && (f.intercept - 20.0).abs() < 1e-4,
            "{f:?}"
        );
        // Build time is proportional to the count.
        assert!((build_fit(&s, c).unwrap().slope - 1.0).abs() < 1e-6);
        let g = growth(&s, c, Workload::Camera, 1).unwrap();
        let expect = (20.0 + 3.0 * (1000f64 * 1024.0).log2()) / (20.0 + 3.0 * 1000f64.log2());
        assert!((g - expect).abs() < 1e-9);
        assert_eq!(bytes_per_triangle(&s, c), Some(100.0));
        assert_eq!(crossing(&s, c, 2 << 20), Some((2 << 20) as f64 / 100.0));
        // Structures of 100 kB … 102 MB against caches of 2 MiB and 64 MiB: the first two
        // sizes (100 kB, 400 kB) and 1.6 MB fit in L2, 6.4 and 25.6 MB in L3, 102 MB in none.
        let fits = region_fits(&s, c, Workload::Camera, 1, &[2 << 20, 64 << 20]);
        assert_eq!(fits.len(), 3);
        let counts: Vec<usize> = fits.iter().map(|f| f.map_or(0, |f| f.points)).collect();
        assert_eq!(counts, vec![3, 3, 2]);
        for f in fits.into_iter().flatten() {
            assert!((f.slope - 3.0).abs() < 1e-6);
        }
        assert_eq!(short_count(16_000_000.0), "1.6e7");
        assert_eq!(short_count(1000.0), "1e3");
        assert_eq!(short_count(999.0), "999");
    }

    #[test]
    fn boundaries_add_the_measured_latency_steps() {
        let mut r = BenchReport::default();
        r.env.caches = vec![cache(2, 2 << 20), cache(3, 480 << 20)];
        // Steps after 32 KiB (below L2: no boundary), 1 MiB (L2's own), 16 MiB (new).
        r.env.latency = vec![
            (32 << 10, 1.4),
            (64 << 10, 4.5),
            (1 << 20, 5.9),
            (2 << 20, 22.6),
            (16 << 20, 48.6),
            (32 << 20, 169.4),
        ];
        let b: Vec<(u64, String)> = boundaries(&r)
            .into_iter()
            .map(|b| (b.bytes, b.name))
            .collect();
        assert_eq!(
            b,
            vec![
                (2 << 20, "L2 (2 MiB)".to_string()),
                (16 << 20, "latency step (16 MiB)".to_string()),
                (480 << 20, "L3 (480 MiB)".to_string()),
            ]
        );
        assert_eq!(
            region_names(&[2 << 20, 16 << 20, 480 << 20]),
            ["≤ 2 MiB", "2 MiB–16 MiB", "16 MiB–480 MiB", "> 480 MiB"]
        );
    }

    #[test]
    fn the_section_has_every_table() {
        let s = synthetic();
        let r = BenchReport {
            env: crate::bench::Environment {
                caches: vec![cache(2, 2 << 20), cache(3, 64 << 20)],
                ..Default::default()
            },
            series: vec![s.clone()],
            ..Default::default()
        };
        let mut o = String::new();
        section(&mut o, &r, &s);
        for part in [
            "### Scaling, one bumpy sphere",
            "build peak MiB",
            "camera hit",
            "| 1000 | camera 1 thr | 50 |",
            "| embree-medium | +3.0 | 1.",
            "camera ≤ 2 MiB | camera 2 MiB–64 MiB | camera > 64 MiB",
            "| configuration | bytes / triangle | past L2 (2 MiB) | past L3 (64 MiB) |",
            "| embree-medium | 100 | 2.1e4 | 6.7e5 |",
        ] {
            assert!(o.contains(part), "{part}\n{o}");
        }
        let mut f = String::new();
        findings(&mut f, &r);
        assert!(
            f.contains("sphere: per-ray cost from 1000 to 1024000 triangles"),
            "{f}"
        );
    }
}
