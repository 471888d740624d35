//! Markdown tables and CSV from a [`BenchReport`]: every number in them comes from the
//! measurements, none is typed by hand.
//!
//! [`markdown`] is the whole report: the machine, the [`findings()`], the comparison tables
//! ([`tables`]); [`csv`] has every figure, one file per kind, and [`machine_file`] the
//! machine and run facts beside them; [`read`] reads such a directory back; [`splice`] puts
//! the report into a section of a longer document.

pub mod csv;
pub mod findings;
pub mod machine_file;
pub mod read;
pub mod series;
pub mod tables;

pub use csv::{builds_csv, paired_csv, renders_csv, scaling_csv, slopes_csv, throughput_csv};
pub use findings::findings;
pub use machine_file::machine_toml;
pub use read::read_dir;

use super::{BenchReport, Mode, SceneResult, SeriesKind, Subject, Workload};
use crate::machine::{bytes_text, Cache};
use std::fmt::Write;

/// `v` with the given digits, or a dash when it is missing or not finite.
fn fmt_opt(v: Option<f64>, digits: usize) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:.digits$}"),
        _ => "–".into(),
    }
}

/// Mrays/s of a throughput figure, if measured.
fn mrays(s: &SceneResult, c: Subject, w: Workload, m: Mode, t: usize) -> Option<f64> {
    s.find(c, w, m, t).map(|r| r.mrays())
}

/// `a / b` when both are there and `b` is positive.
fn ratio(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) if b > 0.0 => Some(a / b),
        _ => None,
    }
}

/// Load averages as "0.82 / 1.58 / 1.70".
fn load_text(l: Option<[f64; 3]>) -> String {
    l.map_or("–".into(), |l| {
        format!("{:.2} / {:.2} / {:.2}", l[0], l[1], l[2])
    })
}

/// Seconds as "12 min 5 s" (or "40 s" under a minute).
fn duration_text(seconds: f64) -> String {
    let s = seconds.round() as u64;
    if s < 60 {
        format!("{s} s")
    } else {
        format!("{} min {} s", s / 60, s % 60)
    }
}

/// The machine and the run, as a two-column table, then the scenes skipped. `seconds`:
/// how long the run took to measure what the section holds.
fn machine(o: &mut String, r: &BenchReport, seconds: Option<f64>) {
    let e = &r.env;
    let _ = writeln!(o, "### Machine and run\n");
    let _ = writeln!(o, "| | |\n|---|---|");
    let _ = writeln!(o, "| CPU | {} |", e.cpu);
    let _ = writeln!(o, "| hardware threads | {} |", e.threads);
    if !e.caches.is_empty() {
        let caches: Vec<String> = e.caches.iter().map(Cache::describe).collect();
        let _ = writeln!(o, "| caches (/sys) | {} |", caches.join(", "));
    }
    if let Some(m) = e.memory {
        let _ = writeln!(o, "| memory | {} |", bytes_text(m));
    }
    let _ = writeln!(o, "| Embree | {} |", e.embree);
    let _ = writeln!(o, "| whitted | {} |", e.whitted);
    let _ = writeln!(o, "| date | {} |", e.date);
    let _ = writeln!(
        o,
        "| load average (1 / 5 / 15 min, as `uptime`) | {} at the start, {} at the end |",
        load_text(e.load.0),
        load_text(e.load.1)
    );
    let _ = writeln!(
        o,
        "| repetitions | {} per throughput figure, {} per build, {} per render (medians, interleaved) |",
        r.reps.0, r.reps.1, r.reps.2
    );
    if let Some(t) = seconds {
        let _ = writeln!(
            o,
            "| run time | {} for this section's measurements (retried samples included) |",
            duration_text(t)
        );
    }
    let _ = writeln!(o, "| command | `{}` |\n", e.command);
    for (name, why) in &r.skipped {
        let _ = writeln!(o, "- skipped {name}: {why}");
    }
    if !r.skipped.is_empty() {
        o.push('\n');
    }
}

/// The main results: machine, findings, the comparison tables, thread scaling, per-scene
/// tables, the scattered series. Empty when the run measured none of them.
pub fn main_section(r: &BenchReport) -> String {
    let mut o = String::new();
    if !r.has_main_results() {
        return o;
    }
    machine(&mut o, r, r.run_time.main);
    let _ = writeln!(o, "### Findings (computed from the tables below)\n");
    o.push_str(&findings(r));
    o.push('\n');
    if !r.scenes.is_empty() {
        tables::wrapper_table(&mut o, r);
        tables::obvhs_table(&mut o, r);
        tables::scaling_table(&mut o, r);
    }
    for s in &r.scenes {
        tables::scene_tables(&mut o, s);
    }
    if let Some(s) = r.series_of(SeriesKind::Scattered) {
        series::section(&mut o, r, s);
    }
    o
}

/// The tessellation series: machine, findings, the sphere's and the bunny's sections. Empty
/// when the run measured neither.
pub fn tessellation_section(r: &BenchReport) -> String {
    let mut o = String::new();
    if !r.has_tessellation() {
        return o;
    }
    machine(&mut o, r, r.run_time.tessellation);
    let _ = writeln!(
        o,
        "### Findings of the tessellation series (computed from the tables below)\n"
    );
    series::findings(&mut o, r);
    o.push('\n');
    series::latency(&mut o, r);
    for s in r.series.iter().filter(|s| s.kind.is_tessellation()) {
        series::section(&mut o, r, s);
    }
    o
}

/// The markdown report: the [main section](main_section), then the
/// [tessellation section](tessellation_section), each where measured.
pub fn markdown(r: &BenchReport) -> String {
    let mut o = main_section(r);
    o.push_str(&tessellation_section(r));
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
