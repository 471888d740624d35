//! The machine and run facts of a recorded run, which the CSV files do not hold: written as
//! `machine.toml` beside them ([`machine_toml`]) and read back from it by
//! [`read_dir`](super::read_dir), or, for a run recorded before that file existed, from the
//! "Machine and run" tables and the memory-latency table of its `results.md`.
//!
//! `machine.toml` holds the [`Environment`] (the caches as `[[cache]]` tables, the measured
//! latency as `[[latency]]`), the repetitions, the run times and the scenes skipped, and per
//! scene (`[[scene]]`) what its rows in the CSV files leave out: the camera-ray and render
//! image sizes, the load when it began, and the machine check's per-repetition ratios; per
//! series (`[[series]]`) what was skipped.

use super::BenchReport;
use crate::bench::{BenchError, Environment, SeriesKind};
use crate::machine::Cache;
use serde::{Deserialize, Serialize};

/// One cache, as in [`Cache`].
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct CacheEntry {
    level: u32,
    kind: String,
    bytes: u64,
    shared_by: usize,
}

/// One step of the latency profile.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct LatencyEntry {
    bytes: u64,
    ns: f64,
}

/// A scene the run skipped, and why.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SkippedEntry {
    scene: String,
    why: String,
}

/// What a scene's CSV rows leave out.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneEntry {
    name: String,
    ray_image: [u32; 2],
    render_image: [u32; 3],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    load: Option<[f64; 3]>,
    #[serde(default)]
    cpu_scaling: Vec<f64>,
}

/// What a series skipped.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SeriesEntry {
    name: String,
    #[serde(default)]
    skipped: Vec<String>,
}

/// The whole file.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct MachineFile {
    cpu: String,
    threads: usize,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    memory_bytes: Option<u64>,
    embree: String,
    whitted: String,
    command: String,
    date: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    load_start: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    load_end: Option<[f64; 3]>,
    /// Throughput, build and render repetitions.
    reps: [usize; 3],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    run_time_main_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    run_time_tessellation_s: Option<f64>,
    #[serde(default)]
    cache: Vec<CacheEntry>,
    #[serde(default)]
    latency: Vec<LatencyEntry>,
    #[serde(default)]
    skipped: Vec<SkippedEntry>,
    #[serde(default)]
    scene: Vec<SceneEntry>,
    #[serde(default)]
    series: Vec<SeriesEntry>,
}

/// `machine.toml` of a run: the machine and the run facts the CSV files do not hold (see the
/// module's documentation), read back by [`read_dir`](super::read_dir).
pub fn machine_toml(r: &BenchReport) -> Result<String, BenchError> {
    let e = &r.env;
    let file = MachineFile {
        cpu: e.cpu.clone(),
        threads: e.threads,
        memory_bytes: e.memory,
        embree: e.embree.clone(),
        whitted: e.whitted.clone(),
        command: e.command.clone(),
        date: e.date.clone(),
        load_start: e.load.0,
        load_end: e.load.1,
        reps: [r.reps.0, r.reps.1, r.reps.2],
        run_time_main_s: r.run_time.main,
        run_time_tessellation_s: r.run_time.tessellation,
        cache: e
            .caches
            .iter()
            .map(|c| CacheEntry {
                level: c.level,
                kind: c.kind.clone(),
                bytes: c.bytes,
                shared_by: c.shared_by,
            })
            .collect(),
        latency: e
            .latency
            .iter()
            .map(|&(bytes, ns)| LatencyEntry { bytes, ns })
            .collect(),
        skipped: r
            .skipped
            .iter()
            .map(|(scene, why)| SkippedEntry {
                scene: scene.clone(),
                why: why.clone(),
            })
            .collect(),
        scene: r
            .all_scenes()
            .map(|s| SceneEntry {
                name: s.name.clone(),
                ray_image: [s.ray_image.0, s.ray_image.1],
                render_image: [s.render_image.0, s.render_image.1, s.render_image.2],
                load: s.load,
                cpu_scaling: s.cpu_scaling.clone(),
            })
            .collect(),
        series: r
            .series
            .iter()
            .map(|s| SeriesEntry {
                name: s.kind.name().to_string(),
                skipped: s.skipped.clone(),
            })
            .collect(),
    };
    let body = toml::to_string(&file).map_err(|e| BenchError::MachineToml {
        reason: e.to_string(),
    })?;
    Ok(format!(
        "# The machine and the run, beside the CSV files of `whitted bench`: what they do not \
         hold.\n# reps: throughput, build, render repetitions; run times in seconds.\n{body}"
    ))
}

/// What [`read_machine_toml`] gives beside the [`Environment`]: the report's run-level
/// fields and the per-scene facts, for [`read_dir`](super::read::read_dir) to put in place.
#[derive(Debug, Default)]
pub(super) struct RunFacts {
    /// The environment.
    pub env: Environment,
    /// Repetitions, as [`BenchReport::reps`].
    pub reps: (usize, usize, usize),
    /// As [`BenchReport::run_time`].
    pub run_time: crate::bench::RunTime,
    /// As [`BenchReport::skipped`].
    pub skipped: Vec<(String, String)>,
    /// Per scene: name, camera-ray image, render image, load, machine-check ratios.
    pub scenes: Vec<SceneFacts>,
    /// Per series name, what it skipped.
    pub series_skipped: Vec<(String, Vec<String>)>,
    /// Per series, the camera-ray image of every size (from `results.md`, which has no
    /// per-size facts).
    pub series_ray_image: Vec<(SeriesKind, (u32, u32))>,
}

/// A scene's facts from `machine.toml`.
#[derive(Debug)]
pub(super) struct SceneFacts {
    pub name: String,
    pub ray_image: (u32, u32),
    pub render_image: (u32, u32, u32),
    pub load: Option<[f64; 3]>,
    pub cpu_scaling: Vec<f64>,
}

/// The 1-based line of byte `offset` in `text`.
fn line_of(text: &str, offset: usize) -> usize {
    1 + text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
}

/// Reads the text of a `machine.toml` ([`machine_toml`]); `path` names it in errors, with
/// the line and the key TOML's parser reports.
pub(super) fn read_machine_toml(path: &str, text: &str) -> Result<RunFacts, BenchError> {
    let f: MachineFile = toml::from_str(text).map_err(|e| BenchError::Parse {
        path: path.to_string(),
        line: e.span().map_or(1, |s| line_of(text, s.start)),
        reason: e.message().trim().to_string(),
    })?;
    let env = Environment {
        cpu: f.cpu,
        threads: f.threads,
        embree: f.embree,
        whitted: f.whitted,
        command: f.command,
        date: f.date,
        caches: f
            .cache
            .into_iter()
            .map(|c| Cache {
                level: c.level,
                kind: c.kind,
                bytes: c.bytes,
                shared_by: c.shared_by,
            })
            .collect(),
        memory: f.memory_bytes,
        load: (f.load_start, f.load_end),
        latency: f.latency.into_iter().map(|l| (l.bytes, l.ns)).collect(),
    };
    Ok(RunFacts {
        env,
        reps: (f.reps[0], f.reps[1], f.reps[2]),
        run_time: crate::bench::RunTime {
            main: f.run_time_main_s,
            tessellation: f.run_time_tessellation_s,
        },
        skipped: f.skipped.into_iter().map(|s| (s.scene, s.why)).collect(),
        scenes: f
            .scene
            .into_iter()
            .map(|s| SceneFacts {
                name: s.name,
                ray_image: (s.ray_image[0], s.ray_image[1]),
                render_image: (s.render_image[0], s.render_image[1], s.render_image[2]),
                load: s.load,
                cpu_scaling: s.cpu_scaling,
            })
            .collect(),
        series_skipped: f.series.into_iter().map(|s| (s.name, s.skipped)).collect(),
        series_ray_image: Vec::new(),
    })
}

/// An error at a line of `results.md`.
fn md_error(path: &str, line: usize, reason: impl Into<String>) -> BenchError {
    BenchError::Parse {
        path: path.to_string(),
        line,
        reason: reason.into(),
    }
}

/// A size as `machine::bytes_text` writes it ("48 KiB", "1.5 GiB"), in bytes (to the
/// precision it was written with: one decimal where the size is not whole in its unit).
fn parse_bytes_text(s: &str) -> Option<u64> {
    let (num, unit) = s.trim().split_once(' ')?;
    let mult: u64 = match unit {
        "B" => 1,
        "KiB" => 1 << 10,
        "MiB" => 1 << 20,
        "GiB" => 1 << 30,
        _ => return None,
    };
    let v: f64 = num.parse().ok()?;
    (v.is_finite() && v >= 0.0).then(|| (v * mult as f64).round() as u64)
}

/// A cache as `Cache::describe` writes it: "L1d 48 KiB (per CPU)", "L3 480 MiB (shared by
/// 2 CPUs)". "per CPU" reads as shared by 1 (the writer writes it for 0 and 1 alike).
fn parse_cache(s: &str) -> Option<Cache> {
    let s = s.trim().strip_prefix('L')?;
    let (head, rest) = s.split_once(' ')?;
    let digits = head.trim_end_matches(|c: char| c.is_ascii_alphabetic());
    let kind = match &head[digits.len()..] {
        "d" => "Data",
        "i" => "Instruction",
        "" => "Unified",
        _ => return None,
    };
    let (size, share) = rest.strip_suffix(')')?.split_once(" (")?;
    let shared_by = match share {
        "per CPU" => 1,
        s => s
            .strip_prefix("shared by ")?
            .strip_suffix(" CPUs")?
            .parse()
            .ok()?,
    };
    Some(Cache {
        level: digits.parse().ok()?,
        kind: kind.into(),
        bytes: parse_bytes_text(size)?,
        shared_by,
    })
}

/// Load averages as the report writes them ("0.82 / 1.58 / 1.70", or "–").
fn parse_load(s: &str) -> Option<Option<[f64; 3]>> {
    if s.trim() == "–" {
        return Some(None);
    }
    let v: Vec<f64> = s
        .split(" / ")
        .map(|x| x.trim().parse().ok())
        .collect::<Option<_>>()?;
    Some(Some(v.try_into().ok()?))
}

/// "12 min 5 s" or "40 s" (as the report's run-time row writes it), in seconds.
fn parse_duration(s: &str) -> Option<f64> {
    let (min, sec) = match s.split_once(" min ") {
        Some((m, rest)) => (m.trim().parse::<f64>().ok()?, rest),
        None => (0.0, s),
    };
    Some(min * 60.0 + sec.trim().strip_suffix(" s")?.trim().parse::<f64>().ok()?)
}

/// "362×362" as (362, 362).
fn parse_wh(s: &str) -> Option<(u32, u32)> {
    let (w, h) = s.split_once('×')?;
    Some((w.parse().ok()?, h.parse().ok()?))
}

/// A scene's camera-ray image (width, height) and render image (width, height, spp).
type Images = ((u32, u32), (u32, u32, u32));

/// The image sizes of a named scene's paragraph as `tables::scene_tables` writes it: "Rays:
/// 362×362 camera rays, … Render: the scene's own Whitted frame, 512×512 at 4 spp."
fn parse_scene_images(line: &str) -> Option<Images> {
    let rays = parse_wh(line.strip_prefix("Rays: ")?.split(' ').next()?)?;
    let (_, render) = line.rsplit_once("Whitted frame, ")?;
    let (wh, spp) = render.strip_suffix(" spp.")?.split_once(" at ")?;
    let (w, h) = parse_wh(wh)?;
    Some((rays, (w, h, spp.parse().ok()?)))
}

/// The cells of a markdown table row `| a | b |`; `None` for the header's rule `|---|---|`
/// and for a line that is no row.
fn cells(line: &str) -> Option<Vec<&str>> {
    let inner = line.trim().strip_prefix('|')?.strip_suffix('|')?;
    if inner.starts_with("---") {
        return None;
    }
    Some(inner.split(" | ").map(str::trim).collect())
}

/// The rows of the "Machine and run" table the report's `machine` writer writes.
const MACHINE_ROWS: [&str; 11] = [
    "CPU",
    "hardware threads",
    "caches (/sys)",
    "memory",
    "Embree",
    "whitted",
    "date",
    "load average (1 / 5 / 15 min, as `uptime`)",
    "repetitions",
    "run time",
    "command",
];

/// Sets the fact of one row of a "Machine and run" table; `None` when the value is not what
/// the writer writes. `run_time` is the section's run time.
fn machine_row(facts: &mut RunFacts, run_time: &mut Option<f64>, key: &str, v: &str) -> Option<()> {
    let e = &mut facts.env;
    match key {
        "CPU" => e.cpu = v.into(),
        "hardware threads" => e.threads = v.parse().ok()?,
        "caches (/sys)" => {
            e.caches = v.split(", ").map(parse_cache).collect::<Option<_>>()?;
        }
        "memory" => e.memory = Some(parse_bytes_text(v)?),
        "Embree" => e.embree = v.into(),
        "whitted" => e.whitted = v.into(),
        "date" => e.date = v.into(),
        "command" => e.command = v.strip_prefix('`')?.strip_suffix('`')?.into(),
        "repetitions" => {
            let n: Vec<usize> = v
                .split(", ")
                .take(3)
                .map(|p| p.split(' ').next()?.parse().ok())
                .collect::<Option<_>>()?;
            facts.reps = (*n.first()?, *n.get(1)?, *n.get(2)?);
        }
        "run time" => *run_time = Some(parse_duration(v.split(" for ").next()?)?),
        _ => {
            let (start, end) = v
                .strip_suffix(" at the end")?
                .split_once(" at the start, ")?;
            e.load = (parse_load(start)?, parse_load(end)?);
        }
    }
    Some(())
}

/// The machine and run facts from the text of a `results.md` (`path` names it in errors):
/// the first "Machine and run" table (the run time of each section from the table at its
/// head), the scenes skipped listed under it, and the memory-latency table. What the tables
/// round is read as rounded: memory and cache sizes to the digits `bytes_text` writes,
/// latencies to 0.1 ns, run times to the second. Also the image sizes of each named scene
/// (under its heading) and the camera-ray image of each series (one for all its sizes); the
/// other per-scene facts of `machine.toml` are not in it.
pub(super) fn read_results_md(path: &str, text: &str) -> Result<RunFacts, BenchError> {
    let mut facts = RunFacts::default();
    let lines: Vec<&str> = text.lines().collect();
    let mut tables = 0;
    let mut i = 0;
    while i < lines.len() {
        let heading = lines[i].trim();
        i += 1;
        if heading == "### Machine and run" {
            tables += 1;
            let mut run_time = None;
            while i < lines.len() && (lines[i].trim().is_empty() || lines[i].starts_with('|')) {
                let n = i + 1;
                let line = lines[i];
                i += 1;
                let Some(c) = cells(line) else { continue };
                if c.len() != 2 {
                    return Err(md_error(
                        path,
                        n,
                        "a row of the machine table needs 2 cells",
                    ));
                }
                if c[0].is_empty() {
                    continue;
                }
                if !MACHINE_ROWS.contains(&c[0]) {
                    return Err(md_error(
                        path,
                        n,
                        format!(
                            "unknown row '{}' of the machine table (accepted: {})",
                            c[0],
                            MACHINE_ROWS.join(", ")
                        ),
                    ));
                }
                if tables > 1 && c[0] != "run time" {
                    continue;
                }
                if machine_row(&mut facts, &mut run_time, c[0], c[1]).is_none() {
                    return Err(md_error(
                        path,
                        n,
                        format!(
                            "row '{}': '{}' is not what the report writes there",
                            c[0], c[1]
                        ),
                    ));
                }
            }
            while let Some(item) = lines.get(i).and_then(|l| l.strip_prefix("- skipped ")) {
                let (name, why) = item.split_once(": ").unwrap_or((item, ""));
                if tables == 1 {
                    facts.skipped.push((name.to_string(), why.to_string()));
                }
                i += 1;
            }
            // The section's findings heading follows its table: the tessellation section's
            // says so.
            let next = lines[i..].iter().find(|l| l.starts_with("### "));
            if next.is_some_and(|l| l.contains("tessellation series")) {
                facts.run_time.tessellation = run_time;
            } else {
                facts.run_time.main = run_time;
            }
        } else if let Some(kind) = SeriesKind::ALL
            .into_iter()
            .find(|k| heading == format!("### {}", k.title()))
        {
            // "Rays per size: 256×256 camera rays, …" after the paragraph of what it varies.
            let rays = lines[i..]
                .iter()
                .take_while(|l| !l.starts_with("### "))
                .find_map(|l| l.strip_prefix("Rays per size: "));
            if let Some(wh) = rays.and_then(|r| parse_wh(r.split(' ').next()?)) {
                facts.series_ray_image.push((kind, wh));
            }
        } else if let Some(name) = heading
            .strip_prefix("### ")
            .filter(|h| h.ends_with(" triangles)"))
            .and_then(|h| h.rsplit_once(" (").map(|(name, _)| name))
        {
            let Some((n, line)) = lines[i..]
                .iter()
                .enumerate()
                .find(|(_, l)| !l.trim().is_empty())
            else {
                continue;
            };
            let Some((ray_image, render_image)) = parse_scene_images(line) else {
                return Err(md_error(
                    path,
                    i + n + 1,
                    format!(
                        "expected the image sizes of {name} (\"Rays: 362×362 camera rays, … \
                         Render: …, 512×512 at 4 spp.\")"
                    ),
                ));
            };
            facts.scenes.push(SceneFacts {
                name: name.to_string(),
                ray_image,
                render_image,
                load: None,
                cpu_scaling: Vec::new(),
            });
        } else if heading == "### Memory latency on this machine" {
            facts.env.latency.clear();
            while i < lines.len() && !lines[i].starts_with("### ") {
                let n = i + 1;
                let line = lines[i];
                i += 1;
                let Some(c) = cells(line) else { continue };
                if c.first() == Some(&"buffer") {
                    continue;
                }
                let step = match c[..] {
                    [size, ns, _] => parse_bytes_text(size).zip(ns.parse::<f64>().ok()),
                    _ => None,
                };
                let Some(step) = step else {
                    return Err(md_error(
                        path,
                        n,
                        "a row of the memory latency table needs a size (\"16 KiB\"), ns per \
                         load and a ratio",
                    ));
                };
                facts.env.latency.push(step);
            }
        }
    }
    if tables == 0 {
        return Err(md_error(
            path,
            1,
            "no \"### Machine and run\" table (the machine facts of the run)",
        ));
    }
    Ok(facts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::machine::bytes_text;

    #[test]
    fn cache_descriptions_and_sizes_read_back() {
        for c in [
            Cache {
                level: 1,
                kind: "Data".into(),
                bytes: 48 << 10,
                shared_by: 1,
            },
            Cache {
                level: 1,
                kind: "Instruction".into(),
                bytes: 64 << 10,
                shared_by: 1,
            },
            Cache {
                level: 3,
                kind: "Unified".into(),
                bytes: 480 << 20,
                shared_by: 2,
            },
        ] {
            assert_eq!(parse_cache(&c.describe()), Some(c));
        }
        assert_eq!(parse_bytes_text(&bytes_text(3 << 29)), Some(3 << 29));
        assert_eq!(parse_bytes_text("23.5 GiB"), Some(47 << 29));
        assert_eq!(parse_duration("12 min 5 s"), Some(725.0));
        assert_eq!(parse_duration("40 s"), Some(40.0));
        assert_eq!(parse_load("–"), Some(None));
        assert_eq!(
            parse_load("1.00 / 2.50 / 3.25"),
            Some(Some([1.0, 2.5, 3.25]))
        );
    }
}
