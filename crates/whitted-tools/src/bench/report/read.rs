//! Reading a recorded run back: [`read_dir`] rebuilds a [`BenchReport`] from the CSV files
//! the [`csv`](super::csv) writers produce and the machine facts beside them
//! ([`machine_file`](super::machine_file)), so that its charts can be drawn again without
//! measuring again.

use super::machine_file::{read_machine_toml, read_results_md, RunFacts};
use crate::bench::{
    BenchError, BenchReport, BuildResult, Mode, PairedRatio, RenderResult, SceneResult, Series,
    SeriesKind, Subject, ThroughputResult, Workload,
};
use std::collections::HashMap;
use std::path::Path;
use std::str::FromStr;
use std::time::Duration;

/// One CSV file: its name for errors, its header and its rows with their line numbers.
struct Table {
    path: String,
    header: Vec<String>,
    rows: Vec<(usize, Vec<String>)>,
}

/// One row of a [`Table`], to take fields from by column name.
struct Row<'a> {
    table: &'a Table,
    line: usize,
    fields: &'a [String],
}

impl Table {
    /// Parses `text` (comma-separated, no quoting, as the writers write it), checking that
    /// the header has every column of `required` and every row as many fields as the header.
    /// Blank lines are skipped.
    fn parse(path: String, text: &str, required: &[&str]) -> Result<Self, BenchError> {
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l))
            .filter(|(_, l)| !l.trim().is_empty());
        let Some((hline, h)) = lines.next() else {
            return Err(BenchError::Parse {
                path,
                line: 1,
                reason: format!("empty file (expected the header {})", required.join(",")),
            });
        };
        let header: Vec<String> = h.split(',').map(|c| c.trim().to_string()).collect();
        for c in required {
            if !header.iter().any(|h| h == c) {
                return Err(BenchError::Parse {
                    path,
                    line: hline,
                    reason: format!(
                        "the header has no column `{c}` (it needs {})",
                        required.join(",")
                    ),
                });
            }
        }
        let mut rows = Vec::new();
        for (n, l) in lines {
            let fields: Vec<String> = l.split(',').map(|c| c.trim().to_string()).collect();
            if fields.len() != header.len() {
                return Err(BenchError::Parse {
                    path,
                    line: n,
                    reason: format!(
                        "{} fields, the header has {} ({})",
                        fields.len(),
                        header.len(),
                        header.join(",")
                    ),
                });
            }
            rows.push((n, fields));
        }
        Ok(Self { path, header, rows })
    }

    /// The rows.
    fn rows(&self) -> impl Iterator<Item = Row<'_>> {
        self.rows.iter().map(|(line, fields)| Row {
            table: self,
            line: *line,
            fields,
        })
    }
}

impl Row<'_> {
    /// An error at this row, in column `col`.
    fn error(&self, col: &str, reason: String) -> BenchError {
        BenchError::Parse {
            path: self.table.path.clone(),
            line: self.line,
            reason: format!("column `{col}`: {reason}"),
        }
    }

    /// The text of column `col`; `None` when the file has no such column (an optional one).
    fn opt(&self, col: &str) -> Option<&str> {
        let i = self.table.header.iter().position(|h| h == col)?;
        Some(self.fields[i].as_str())
    }

    /// The text of a column [`Table::parse`] required.
    fn text(&self, col: &str) -> &str {
        self.opt(col).unwrap_or_default()
    }

    /// Column `col` as a number of type `T`; `what` says what would be accepted.
    fn num<T: FromStr>(&self, col: &str, what: &str) -> Result<T, BenchError> {
        let v = self.text(col);
        v.parse()
            .map_err(|_| self.error(col, format!("'{v}' is not {what}")))
    }

    /// A whole number.
    fn whole<T: FromStr>(&self, col: &str) -> Result<T, BenchError> {
        self.num(col, "a whole number")
    }

    /// A decimal number (`NaN` too: the writers write an undefined ratio so).
    fn real(&self, col: &str) -> Result<f64, BenchError> {
        self.num(col, "a number")
    }

    /// A whole number, or nothing (an empty field).
    fn opt_whole(&self, col: &str) -> Result<Option<u64>, BenchError> {
        if self.text(col).is_empty() {
            Ok(None)
        } else {
            self.whole(col).map(Some)
        }
    }

    /// Numbers separated by `;` (empty: none); an absent optional column is none too.
    fn list(&self, col: &str) -> Result<Vec<f64>, BenchError> {
        let v = self.opt(col).unwrap_or_default();
        if v.is_empty() {
            return Ok(Vec::new());
        }
        v.split(';')
            .map(|x| {
                x.trim().parse::<f64>().map_err(|_| {
                    self.error(
                        col,
                        format!("'{x}' is not a number (numbers separated by ;)"),
                    )
                })
            })
            .collect()
    }

    /// A configuration label.
    fn subject(&self, col: &str) -> Result<Subject, BenchError> {
        Subject::from_str(self.text(col)).map_err(|e| self.error(col, e.to_string()))
    }

    /// A workload name.
    fn workload(&self) -> Result<Workload, BenchError> {
        let v = self.text("workload");
        Workload::ALL
            .into_iter()
            .find(|w| w.name() == v)
            .ok_or_else(|| {
                self.error(
                    "workload",
                    format!("'{v}' is not camera, incoherent or shadow"),
                )
            })
    }

    /// A calls (mode) name.
    fn mode(&self) -> Result<Mode, BenchError> {
        let v = self.text("calls");
        Mode::ALL
            .into_iter()
            .find(|m| m.name() == v)
            .ok_or_else(|| self.error("calls", format!("'{v}' is not batch, packets or single")))
    }

    /// Seconds, from a column of seconds or (`scale` 1e-3) milliseconds.
    fn duration(&self, col: &str, scale: f64) -> Result<Duration, BenchError> {
        let v = self.real(col)?;
        Duration::try_from_secs_f64(v * scale)
            .map_err(|_| self.error(col, format!("'{v}' is not a time of 0 or more")))
    }
}

/// The scenes of a run by name, in the order they first appear, each with the file and line
/// that gave its triangle count (to name both when another row disagrees).
#[derive(Default)]
struct Scenes {
    list: Vec<SceneResult>,
    index: HashMap<String, (usize, String)>,
}

impl Scenes {
    /// The scene of a row (its `scene` and `triangles` columns), added when new.
    fn of(&mut self, row: &Row<'_>) -> Result<&mut SceneResult, BenchError> {
        let name = row.text("scene").to_string();
        if name.is_empty() {
            return Err(row.error("scene", "empty (expected the scene's name)".into()));
        }
        let triangles: usize = row.whole("triangles")?;
        let here = format!("{}:{}", row.table.path, row.line);
        let (i, first) = self.index.entry(name.clone()).or_insert_with(|| {
            self.list.push(SceneResult {
                name,
                triangles,
                ray_image: (0, 0),
                render_image: (0, 0, 0),
                builds: Vec::new(),
                throughput: Vec::new(),
                renders: Vec::new(),
                paired: Vec::new(),
                cpu_scaling: Vec::new(),
                load: None,
            });
            (self.list.len() - 1, here)
        });
        let s = &mut self.list[*i];
        if s.triangles != triangles {
            return Err(row.error(
                "triangles",
                format!(
                    "{triangles} for {}, which has {} at {first}",
                    s.name, s.triangles
                ),
            ));
        }
        Ok(s)
    }
}

/// The series a scene's name puts it in: `{series}-{triangles}` (`SeriesKind::name`, as the
/// series name their sizes), with the scene's own triangle count.
fn series_of(s: &SceneResult) -> Option<SeriesKind> {
    SeriesKind::ALL.into_iter().find(|k| {
        s.name
            .strip_prefix(k.name())
            .and_then(|r| r.strip_prefix('-'))
            == Some(&s.triangles.to_string())
    })
}

/// Reads `dir/name`; `Ok(None)` when it does not exist.
fn read_optional(dir: &Path, name: &str) -> Result<Option<(String, String)>, BenchError> {
    let path = dir.join(name);
    let shown = path.display().to_string();
    match std::fs::read_to_string(&path) {
        Ok(t) => Ok(Some((shown, t))),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(BenchError::ReadFile {
            path: shown,
            reason: e.to_string(),
        }),
    }
}

/// Parses `dir/name` as a table with the `required` columns (`scene` and `triangles` first);
/// `Ok(None)` when the file does not exist.
fn table(dir: &Path, name: &str, required: &[&str]) -> Result<Option<Table>, BenchError> {
    read_optional(dir, name)?
        .map(|(path, text)| Table::parse(path, &text, required))
        .transpose()
}

/// The columns [`read_dir`] reads of each file (a file may have more; the writers' derived
/// columns, such as Mrays/s, are recomputed from these).
const THROUGHPUT: [&str; 10] = [
    "scene",
    "triangles",
    "config",
    "workload",
    "calls",
    "threads",
    "rays",
    "median_s",
    "hits",
    "samples_s",
];
const BUILDS: [&str; 8] = [
    "scene",
    "triangles",
    "config",
    "build_ms",
    "memory_bytes",
    "peak_rss_bytes",
    "resident_rss_bytes",
    "reps",
];
const PAIRED: [&str; 11] = [
    "scene",
    "triangles",
    "wrapper",
    "raw",
    "workload",
    "calls",
    "threads",
    "pairs",
    "median_ratio",
    "q1",
    "q3",
];
const RENDERS: [&str; 8] = [
    "scene",
    "triangles",
    "config",
    "threads",
    "render_s",
    "rays",
    "trace_share",
    "reps",
];

/// Rebuilds the report of a run from the files `whitted bench` wrote into `dir`.
///
/// Read: `throughput.csv` (required; with every sample, and the per-sample wait shares where
/// the file has its `waited` column), `builds.csv` (required), `paired.csv` and `renders.csv`
/// (each where present; the renders' wait shares from `others_share` where present). Scenes
/// keep the order they first appear in; a scene named `{series}-{triangles}`, with `{series}`
/// one of [`SeriesKind::name`] and its own triangle count, is a size of that series (the
/// series in the order they first appear, sizes in file order), every other scene a named
/// one. `scaling.csv` and `slopes.csv` are not read: the report computes them from the
/// samples.
///
/// The machine and run facts come from `machine.toml` (see
/// [`machine_toml`](super::machine_toml)); for a run recorded before that file existed,
/// from the `results.md` beside the CSV files: its "Machine and run" tables (the
/// environment, caches from their "caches (/sys)" row, repetitions, run times, skipped
/// scenes), its memory-latency table, and the image sizes under each scene's and series'
/// heading, read as rounded there (memory and cache sizes as `bytes_text` writes them,
/// latency to 0.1 ns, run times to the second). One of the two must be there: the charts need
/// the thread count and the caches.
///
/// Not in the files, so left empty: each build's wait share ([`BuildResult::waited`], `None`)
/// and the wait shares of files written before their `waited` / `others_share` columns
/// existed; without `machine.toml`, also each scene's load (`None`), the machine check's
/// per-repetition ratios ([`SceneResult::cpu_scaling`], empty: `scaling.csv` has only their
/// median and quartiles), what each series skipped (and a series with no size measured at
/// all), and the render image of the series' sizes (0; they render nothing). Figures are as
/// rounded by the writers (seconds per pass to the microsecond, build times to the
/// microsecond, ratios and shares to 4 digits, render seconds to 0.1 ms).
///
/// A file that cannot be read, a line that does not have the header's columns, or a field
/// that is not what its writer writes is an error naming the file, the line and the column.
pub fn read_dir(dir: &Path) -> Result<BenchReport, BenchError> {
    let missing = |name: &str| BenchError::ReadFile {
        path: dir.join(name).display().to_string(),
        reason: "not found (a run's directory has throughput.csv and builds.csv)".into(),
    };
    let throughput =
        table(dir, "throughput.csv", &THROUGHPUT)?.ok_or_else(|| missing("throughput.csv"))?;
    let builds = table(dir, "builds.csv", &BUILDS)?.ok_or_else(|| missing("builds.csv"))?;
    let facts = machine_facts(dir)?;
    let mut scenes = Scenes::default();
    for r in throughput.rows() {
        let t = ThroughputResult {
            subject: r.subject("config")?,
            workload: r.workload()?,
            mode: r.mode()?,
            threads: r.whole("threads")?,
            rays: r.whole("rays")?,
            seconds: r.real("median_s")?,
            samples: r.list("samples_s")?,
            hits: r.whole("hits")?,
            waited: r.list("waited")?,
        };
        scenes.of(&r)?.throughput.push(t);
    }
    for r in builds.rows() {
        let b = BuildResult {
            subject: r.subject("config")?,
            build_time: r.duration("build_ms", 1e-3)?,
            memory_bytes: r.whole("memory_bytes")?,
            reps: r.whole("reps")?,
            peak_bytes: r.opt_whole("peak_rss_bytes")?,
            resident_bytes: r.opt_whole("resident_rss_bytes")?,
            waited: None,
        };
        scenes.of(&r)?.builds.push(b);
    }
    if let Some(paired) = table(dir, "paired.csv", &PAIRED)? {
        for r in paired.rows() {
            let p = PairedRatio {
                wrapper: r.subject("wrapper")?,
                raw: r.subject("raw")?,
                workload: r.workload()?,
                mode: r.mode()?,
                threads: r.whole("threads")?,
                median: r.real("median_ratio")?,
                quartiles: (r.real("q1")?, r.real("q3")?),
                pairs: r.whole("pairs")?,
            };
            scenes.of(&r)?.paired.push(p);
        }
    }
    if let Some(renders) = table(dir, "renders.csv", &RENDERS)? {
        for r in renders.rows() {
            let x = RenderResult {
                subject: r.subject("config")?,
                threads: r.whole("threads")?,
                render_time: r.duration("render_s", 1.0)?,
                rays: r.whole("rays")?,
                trace_share: r.real("trace_share")?,
                reps: r.whole("reps")?,
                samples: r.list("samples_s")?,
                waited: r.list("others_share")?,
            };
            scenes.of(&r)?.renders.push(x);
        }
    }
    Ok(assemble(scenes.list, facts))
}

/// The machine facts of the run in `dir`: `machine.toml`, else `results.md`.
fn machine_facts(dir: &Path) -> Result<RunFacts, BenchError> {
    if let Some((path, text)) = read_optional(dir, "machine.toml")? {
        return read_machine_toml(&path, &text);
    }
    if let Some((path, text)) = read_optional(dir, "results.md")? {
        return read_results_md(&path, &text);
    }
    Err(BenchError::ReadFile {
        path: dir.join("machine.toml").display().to_string(),
        reason: "not found, nor results.md: the machine facts the charts need (threads, \
                 caches) are in one of them"
            .into(),
    })
}

/// The report of `scenes` (named and series sizes together) and `facts`.
fn assemble(scenes: Vec<SceneResult>, facts: RunFacts) -> BenchReport {
    let mut r = BenchReport {
        env: facts.env,
        reps: facts.reps,
        skipped: facts.skipped,
        run_time: facts.run_time,
        ..Default::default()
    };
    for mut s in scenes {
        if let Some(f) = facts.scenes.iter().find(|f| f.name == s.name) {
            s.ray_image = f.ray_image;
            s.render_image = f.render_image;
            s.load = f.load;
            s.cpu_scaling.clone_from(&f.cpu_scaling);
        }
        let kind = series_of(&s);
        if let Some((_, wh)) = facts.series_ray_image.iter().find(|x| Some(x.0) == kind) {
            s.ray_image = *wh;
        }
        match kind {
            None => r.scenes.push(s),
            Some(kind) => match r.series.iter_mut().find(|x| x.kind == kind) {
                Some(x) => x.sizes.push(s),
                None => r.series.push(Series {
                    kind,
                    sizes: vec![s],
                    skipped: Vec::new(),
                }),
            },
        }
    }
    // `machine.toml` lists the series in the order they were measured, with those whose
    // every size was skipped (so in no CSV file).
    let mut listed = Vec::new();
    for (name, skipped) in facts.series_skipped {
        let Some(kind) = SeriesKind::ALL.into_iter().find(|k| k.name() == name) else {
            continue;
        };
        let mut s = match r.series.iter().position(|x| x.kind == kind) {
            Some(i) => r.series.remove(i),
            None => Series {
                kind,
                sizes: Vec::new(),
                skipped: Vec::new(),
            },
        };
        s.skipped = skipped;
        listed.push(s);
    }
    listed.append(&mut r.series);
    r.series = listed;
    r
}
