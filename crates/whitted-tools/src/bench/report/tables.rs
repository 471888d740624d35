//! The markdown tables of the report: the wrapper over raw Embree, Embree over obvhs, each
//! scene's builds, renders and ray throughput, and the procedural series.

use super::{fmt_opt, mrays, ratio};
use crate::bench::{BenchReport, Mode, SceneResult, Subject, Workload};
use std::fmt::Write;

/// A table's header row and its rule: `| a | b |` and `|---|---|`.
pub(super) fn head(o: &mut String, columns: impl IntoIterator<Item = String>) {
    let (mut head, mut rule) = (String::from("|"), String::from("|"));
    for c in columns {
        let _ = write!(head, " {c} |");
        rule.push_str("---|");
    }
    let _ = writeln!(o, "{head}\n{rule}");
}

/// One table row: `| a | b |`.
pub(super) fn row(o: &mut String, cells: impl IntoIterator<Item = String>) {
    o.push('|');
    for c in cells {
        let _ = write!(o, " {c} |");
    }
    o.push('\n');
}

/// Paired wrapper/raw ratios of embree-medium, per scene and thread count.
pub(super) fn wrapper_table(o: &mut String, r: &BenchReport) {
    let _ = writeln!(
        o,
        "### Wrapper over raw Embree (throughput ratio, same rays, medium build)\n"
    );
    let _ = writeln!(
        o,
        "Batched: `intersect_batch`/`occluded_batch` (rays converted to packets and back inside \
         the call) against `rtcIntersect16`/`rtcOccluded16` (packets built beforehand); \
         packets: `intersect_packets`/`occluded_packets` (packets built beforehand, the \
         renderer's calls) against the same `rtcIntersect16`/`rtcOccluded16` passes; single: \
         `intersect`/`occluded` against `rtcIntersect1`/`rtcOccluded1`. Each cell is the median \
         of `t_raw / t_wrapper` over back-to-back pairs of passes (alternating which goes \
         first), with the interquartile range of the pairs in brackets.\n"
    );
    let columns = Workload::ALL
        .iter()
        .flat_map(|w| Mode::ALL.map(|m| format!("{} {}", w.name(), column_name(m))));
    head(
        o,
        ["scene".to_string(), "threads".to_string()]
            .into_iter()
            .chain(columns),
    );
    for s in &r.scenes {
        for t in s.thread_counts() {
            let mut cells = vec![s.name.clone(), t.to_string()];
            for w in Workload::ALL {
                for m in Mode::ALL {
                    cells.push(wrapper_cell(s, w, m, t));
                }
            }
            row(o, cells);
        }
    }
    o.push('\n');
}

/// A mode as the wrapper table's columns name it.
fn column_name(m: Mode) -> &'static str {
    match m {
        Mode::Batch => "batched",
        Mode::Packets => "packets",
        Mode::Single => "single",
    }
}

/// The paired ratio with its quartiles, or (without pairs) the ratio of the throughput
/// figures, raw Embree's in the mode that does the same work ([`Mode::raw_counterpart`]).
fn wrapper_cell(s: &SceneResult, w: Workload, m: Mode, t: usize) -> String {
    match s.paired(Subject::EMBREE_MEDIUM, w, m, t) {
        Some(p) => format!(
            "{:.3} [{:.3}–{:.3}]",
            p.median, p.quartiles.0, p.quartiles.1
        ),
        None => fmt_opt(
            ratio(
                mrays(s, Subject::EMBREE_MEDIUM, w, m, t),
                mrays(s, Subject::RAW_EMBREE_MEDIUM, w, m.raw_counterpart(), t),
            ),
            3,
        ),
    }
}

/// embree-medium's throughput over obvhs BVH2 and CWBVH medium, per scene (all threads,
/// batched).
pub(super) fn obvhs_table(o: &mut String, r: &BenchReport) {
    let all = r.env.threads.max(1);
    let _ = writeln!(
        o,
        "### Embree over obvhs (throughput ratio, {all} threads, batched calls)\n"
    );
    let _ = writeln!(
        o,
        "embree-medium over obvhs-bvh2-medium and obvhs-cwbvh-medium; above 1 Embree is faster.\n"
    );
    let columns = Workload::ALL.iter().flat_map(|w| {
        [
            format!("{} / BVH2", w.name()),
            format!("{} / CWBVH", w.name()),
        ]
    });
    head(o, std::iter::once("scene".to_string()).chain(columns));
    for s in &r.scenes {
        let mut cells = vec![s.name.clone()];
        for w in Workload::ALL {
            let e = mrays(s, Subject::EMBREE_MEDIUM, w, Mode::Batch, all);
            for c in [Subject::BVH2_MEDIUM, Subject::CWBVH_MEDIUM] {
                cells.push(fmt_opt(ratio(e, mrays(s, c, w, Mode::Batch, all)), 2));
            }
        }
        row(o, cells);
    }
    o.push('\n');
}

/// A scene's heading, its builds and renders table, and its throughput table.
pub(super) fn scene_tables(o: &mut String, s: &SceneResult) {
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
    builds_table(o, s);
    throughput_table(o, s);
}

/// Build time, memory and (where rendered) render time per thread count, Mrays/s and the
/// intersector's share on all threads.
fn builds_table(o: &mut String, s: &SceneResult) {
    let render_threads = s.render_thread_counts();
    let mut columns: Vec<String> = ["configuration", "build ms", "memory KiB"]
        .map(String::from)
        .to_vec();
    columns.extend(render_threads.iter().map(|t| format!("render s ({t} thr)")));
    if let Some(t) = render_threads.first() {
        columns.push(format!("render Mrays/s ({t} thr)"));
        columns.push("in intersector".into());
    }
    head(o, columns);
    for b in &s.builds {
        let mut cells = vec![
            b.subject.label(),
            format!("{:.1}", b.build_ms()),
            if b.memory_bytes > 0 {
                format!("{}", b.memory_bytes / 1024)
            } else {
                "–".into()
            },
        ];
        for &t in &render_threads {
            let secs = s.render(b.subject, t).map(|r| r.render_time.as_secs_f64());
            cells.push(fmt_opt(secs, 3));
        }
        if let Some(&t) = render_threads.first() {
            let r = s.render(b.subject, t);
            cells.push(fmt_opt(r.map(|r| r.mrays()), 1));
            cells.push(r.map_or("–".into(), |r| format!("{:.0}%", r.trace_percent())));
        }
        row(o, cells);
    }
    o.push('\n');
}

/// What a subject's calls are, in a mode, for the throughput table.
fn calls(c: Subject, m: Mode) -> &'static str {
    match (c.is_raw(), m) {
        (true, Mode::Single) => "rtc*1",
        (true, _) => "rtc*16",
        _ if !c.has_single_mode() => "batch (loop)",
        (_, Mode::Batch) => "batch (16-wide)",
        (_, Mode::Packets) => "packets (16-wide)",
        (_, Mode::Single) => "single",
    }
}

/// Mrays/s per subject and mode, per workload and thread count.
fn throughput_table(o: &mut String, s: &SceneResult) {
    let threads = s.thread_counts();
    let _ = writeln!(o, "Ray throughput, Mrays/s:\n");
    let mut columns = vec!["configuration".to_string(), "calls".to_string()];
    for w in Workload::ALL {
        columns.extend(threads.iter().map(|t| format!("{} {t} thr", w.name())));
    }
    head(o, columns);
    for c in s.subjects() {
        for m in Mode::ALL {
            if !s.throughput.iter().any(|t| t.subject == c && t.mode == m) {
                continue;
            }
            let mut cells = vec![c.label(), calls(c, m).to_string()];
            for w in Workload::ALL {
                cells.extend(threads.iter().map(|&t| fmt_opt(mrays(s, c, w, m, t), 1)));
            }
            row(o, cells);
        }
    }
    o.push('\n');
}

/// Thread scaling on the named scenes: for every configuration and kind of call, the speed-up
/// of the most threads over one per ray kind and scene; then the renders'; then the machine
/// check and the load of each scene.
pub(super) fn scaling_table(o: &mut String, r: &BenchReport) {
    let Some(first) = r.scenes.first() else {
        return;
    };
    let t = first.thread_counts();
    let (Some(&lo), Some(&hi)) = (t.first(), t.last()) else {
        return;
    };
    if lo == hi {
        return;
    }
    let _ = writeln!(
        o,
        "### Thread scaling ({hi} threads over {lo})\n\nHow many times faster {hi} threads ran \
         than {lo}: for ray throughput, the median over repetitions of the ratio of the two \
         samples taken back to back (camera / incoherent / shadow rays); for renders, of the \
         scene's Whitted frame rendered on both counts back to back. The goal is 1.9× or \
         better. \"machine check\": the same ratio for a loop of register arithmetic, one copy \
         per thread, in every repetition, what the cores themselves gave at the time; \
         \"waited\": the median share of their time the threads of the kept samples spent \
         runnable but waiting for a CPU another process held (a sample above 3% is taken \
         again, up to the `--tries` limit, and the least disturbed kept); \"load\": the \
         1-minute load average when the scene began.\n"
    );
    let scene_cols = r.scenes.iter().map(|s| s.name.clone());
    head(
        o,
        ["configuration".to_string(), "calls".to_string()]
            .into_iter()
            .chain(scene_cols),
    );
    for c in r.scene_subjects() {
        for m in Mode::ALL {
            if !first
                .throughput
                .iter()
                .any(|t| t.subject == c && t.mode == m)
            {
                continue;
            }
            let cells = r.scenes.iter().map(|s| {
                Workload::ALL
                    .iter()
                    .map(|&w| fmt_opt(s.thread_scaling(c, w, m).map(|k| k.median), 2))
                    .collect::<Vec<_>>()
                    .join(" / ")
            });
            row(
                o,
                [c.label(), calls(c, m).to_string()]
                    .into_iter()
                    .chain(cells),
            );
        }
    }
    for c in r.scene_subjects() {
        if !r.scenes.iter().any(|s| s.render_scaling(c).is_some()) {
            continue;
        }
        let cells = r
            .scenes
            .iter()
            .map(|s| fmt_opt(s.render_scaling(c).map(|k| k.median), 2));
        row(
            o,
            [c.label(), "render".to_string()].into_iter().chain(cells),
        );
    }
    row(
        o,
        ["machine check".to_string(), "arithmetic".to_string()]
            .into_iter()
            .chain(
                r.scenes
                    .iter()
                    .map(|s| fmt_opt(s.cpu_check().map(|k| k.median), 2)),
            ),
    );
    for t in [lo, hi] {
        row(
            o,
            ["waited".to_string(), format!("{t} thr")]
                .into_iter()
                .chain(r.scenes.iter().map(|s| super::series::percent(s.waited(t)))),
        );
    }
    row(
        o,
        ["load".to_string(), "1 min".to_string()]
            .into_iter()
            .chain(r.scenes.iter().map(|s| fmt_opt(s.load.map(|l| l[0]), 2))),
    );
    o.push('\n');
}
