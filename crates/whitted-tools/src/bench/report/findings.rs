//! The headline findings of a run, computed from its figures: the wrapper's overhead over raw
//! Embree, Embree against obvhs, where obvhs wins, and the intersector's share of render time.

use super::{fmt_opt, mrays, ratio};
use crate::bench::{BenchReport, Mode, SceneResult, Subject, Workload};
use crate::stats::median;
use std::fmt::Write;

/// The smallest and largest finite value of `v`, if any.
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

/// "`a` to `b`" with the given digits and unit, or "not measured".
fn fmt_range(r: Option<(f64, f64)>, digits: usize, suffix: &str) -> String {
    match r {
        Some((a, b)) => format!("{a:.digits$}{suffix} to {b:.digits$}{suffix}"),
        None => "not measured".into(),
    }
}

/// The figures the findings summarise, gathered over every named scene.
#[derive(Default)]
struct Gathered {
    /// Paired wrapper/raw medians of embree-medium, batched calls.
    wrapper: Vec<f64>,
    /// The same, packet calls (against raw Embree's batch).
    wrapper_packets: Vec<f64>,
    /// The same, single-ray calls.
    wrapper_single: Vec<f64>,
    /// embree-medium over obvhs-bvh2-medium, per workload (all threads, batched).
    vs_bvh2: [Vec<f64>; 3],
    /// embree-medium over obvhs-cwbvh-medium, per workload.
    vs_cwbvh: [Vec<f64>; 3],
    /// embree-medium's render time share inside the intersector, percent.
    share: Vec<f64>,
    /// The cases where an obvhs subject beats every Embree one, described.
    obvhs_wins: Vec<String>,
}

impl Gathered {
    fn of(r: &BenchReport) -> Self {
        let all = r.env.threads.max(1);
        let mut g = Self::default();
        for s in &r.scenes {
            for t in s.thread_counts() {
                for w in Workload::ALL {
                    if let Some(p) = s.paired(Subject::EMBREE_MEDIUM, w, Mode::Batch, t) {
                        g.wrapper.push(p.median);
                    }
                    if let Some(p) = s.paired(Subject::EMBREE_MEDIUM, w, Mode::Packets, t) {
                        g.wrapper_packets.push(p.median);
                    }
                    if let Some(p) = s.paired(Subject::EMBREE_MEDIUM, w, Mode::Single, t) {
                        g.wrapper_single.push(p.median);
                    }
                }
            }
            for (i, &w) in Workload::ALL.iter().enumerate() {
                let e = mrays(s, Subject::EMBREE_MEDIUM, w, Mode::Batch, all);
                if let Some(x) = ratio(e, mrays(s, Subject::BVH2_MEDIUM, w, Mode::Batch, all)) {
                    g.vs_bvh2[i].push(x);
                }
                if let Some(x) = ratio(e, mrays(s, Subject::CWBVH_MEDIUM, w, Mode::Batch, all)) {
                    g.vs_cwbvh[i].push(x);
                }
                g.obvhs_wins.extend(obvhs_win(s, w, all));
            }
            if let Some(x) = s.render(Subject::EMBREE_MEDIUM, all) {
                g.share.push(x.trace_percent());
            }
        }
        g
    }
}

/// Where the fastest obvhs subject beats the fastest wrapped Embree one on `w` (batched, `t`
/// threads), described; `None` elsewhere.
fn obvhs_win(s: &SceneResult, w: Workload, t: usize) -> Option<String> {
    let best = |of: &dyn Fn(Subject) -> bool| {
        s.subjects()
            .into_iter()
            .filter(|&c| of(c))
            .filter_map(|c| mrays(s, c, w, Mode::Batch, t).map(|m| (m, c)))
            .max_by(|a, b| a.0.total_cmp(&b.0))
    };
    let (eb, ec) = best(&|c| c.is_embree() && !c.is_raw())?;
    let (ob, oc) = best(&|c| !c.is_embree())?;
    (ob > eb).then(|| {
        format!(
            "{} {} rays ({} {:.1} vs {} {:.1} Mrays/s)",
            s.name,
            w.name(),
            oc,
            ob,
            ec,
            eb
        )
    })
}

/// The computed headline findings: wrapper overhead, Embree against obvhs, intersector share.
pub fn findings(r: &BenchReport) -> String {
    let mut o = String::new();
    let all = r.env.threads.max(1);
    let g = Gathered::of(r);
    // A run recorded before packet calls were measured has none: it says nothing of them.
    let packets = if g.wrapper_packets.is_empty() {
        String::new()
    } else {
        format!(
            "; packet calls over packets built beforehand (the renderer's, against the same \
             `rtc*16` passes) {} ({})",
            fmt_opt(Some(median(&g.wrapper_packets)), 3),
            fmt_range(range(&g.wrapper_packets), 3, "")
        )
    };
    let _ = writeln!(
        o,
        "- **Wrapper overhead** (embree-medium through the safe wrapper over raw-embree-medium, \
         same rays, throughput ratio from paired passes; median over every scene, workload and \
         thread count, with the range of the per-case medians): batched (16-wide packets) {} \
         ({}){packets}; single-ray calls {} ({}). 1.000 means no overhead; 0.970 is the 3% \
         target.",
        fmt_opt(Some(median(&g.wrapper)), 3),
        fmt_range(range(&g.wrapper), 3, ""),
        fmt_opt(Some(median(&g.wrapper_single)), 3),
        fmt_range(range(&g.wrapper_single), 3, "")
    );
    for (i, w) in Workload::ALL.iter().enumerate() {
        let _ = writeln!(
            o,
            "- **Embree / obvhs, {} rays** ({all} threads, batched, medium builds): {}× over \
             BVH2, {}× over CWBVH.",
            w.name(),
            fmt_range(range(&g.vs_bvh2[i]), 2, ""),
            fmt_range(range(&g.vs_cwbvh[i]), 2, "")
        );
    }
    if g.obvhs_wins.is_empty() {
        let _ = writeln!(
            o,
            "- **Where obvhs wins on ray throughput**: nowhere; the fastest Embree configuration \
             beats the fastest obvhs one on every scene and workload."
        );
    } else {
        let _ = writeln!(
            o,
            "- **Where obvhs wins on ray throughput**: {}.",
            g.obvhs_wins.join("; ")
        );
    }
    let _ = writeln!(
        o,
        "- **Share of render time inside intersection and occlusion calls** (embree-medium, \
         {all} threads, the scenes' own Whitted renders): {}.",
        fmt_range(range(&g.share), 0, "%")
    );
    thread_scaling(&mut o, r);
    o
}

/// Thread-scaling medians split by whether their samples were undisturbed, with a
/// description of each case.
#[derive(Default)]
pub(super) struct ScalingCases {
    /// Every case: scaling, undisturbed (if known), description.
    pub cases: Vec<(f64, Option<bool>, String)>,
}

impl ScalingCases {
    fn values(&self, quiet: Option<bool>) -> Vec<f64> {
        self.cases
            .iter()
            .filter(|c| quiet.is_none() || c.1 == quiet)
            .map(|c| c.0)
            .collect()
    }

    /// "median 1.84 (1.02 to 2.31), 40 of 60 at the 1.9× goal or better, lowest a 1.02, b
    /// 1.10, c 1.20" over the cases with `quiet` (every case for `None`).
    pub fn describe(&self, quiet: Option<bool>) -> String {
        let v = self.values(quiet);
        if v.is_empty() {
            return "none".into();
        }
        let mut worst: Vec<&(f64, Option<bool>, String)> = self
            .cases
            .iter()
            .filter(|c| quiet.is_none() || c.1 == quiet)
            .collect();
        worst.sort_by(|a, b| a.0.total_cmp(&b.0));
        let worst: Vec<String> = worst
            .iter()
            .take(3)
            .map(|(x, _, what)| format!("{what} {x:.2}"))
            .collect();
        format!(
            "median {} ({}), {} of {} at the 1.9× goal or better, lowest {}",
            fmt_opt(Some(median(&v)), 2),
            fmt_range(range(&v), 2, ""),
            v.iter().filter(|&&x| x >= 1.9).count(),
            v.len(),
            worst.join(", ")
        )
    }

    /// How many cases have `quiet`.
    pub fn count(&self, quiet: Option<bool>) -> usize {
        self.values(quiet).len()
    }
}

/// The thread-scaling finding over the named scenes: throughput and renders, over every case
/// and over the undisturbed ones, with the machine check and the waits.
fn thread_scaling(o: &mut String, r: &BenchReport) {
    let (mut rays, mut renders) = (ScalingCases::default(), ScalingCases::default());
    let mut cpu = Vec::new();
    for s in &r.scenes {
        for c in s.subjects() {
            for m in Mode::ALL {
                for w in Workload::ALL {
                    if let Some(k) = s.thread_scaling(c, w, m) {
                        rays.cases.push((
                            k.median,
                            s.undisturbed(c, w, m),
                            format!("{} {} {} {}", s.name, c, m.name(), w.name()),
                        ));
                    }
                }
            }
            if let Some(k) = s.render_scaling(c) {
                renders
                    .cases
                    .push((k.median, s.render_undisturbed(c), format!("{} {c}", s.name)));
            }
        }
        if let Some(k) = s.cpu_check() {
            cpu.push(k.median);
        }
    }
    if rays.cases.is_empty() {
        return;
    }
    let waits = |t: usize| -> Vec<f64> {
        r.scenes
            .iter()
            .filter_map(|s| s.waited(t).map(|w| 100.0 * w))
            .collect()
    };
    let _ = writeln!(
        o,
        "- **Thread scaling** ({} threads over 1, back-to-back samples). Ray throughput over \
         every scene, configuration, calls and ray kind: {}. Over the {} cases whose samples \
         waited under 3% of their time for a CPU on both thread counts: {}; over the {} \
         others (another process held a core): {}. Renders: {}; undisturbed: {}. The machine \
         check (register arithmetic) gave {} over the scenes; the kept samples' threads \
         waited {} of their time on one thread and {} on all (per-scene medians).",
        r.env.threads.max(1),
        rays.describe(None),
        rays.count(Some(true)),
        rays.describe(Some(true)),
        rays.count(Some(false)),
        rays.describe(Some(false)),
        renders.describe(None),
        renders.describe(Some(true)),
        fmt_range(range(&cpu), 2, ""),
        fmt_range(range(&waits(1)), 1, "%"),
        fmt_range(range(&waits(r.env.threads.max(1))), 1, "%")
    );
}
