//! `whitted bench`: the whole backend comparison in one process, printed as
//! markdown and written as CSV, SVG charts and (with `--doc`) a section of a markdown file;
//! with `--replot`, the charts of a recorded run drawn again from its files.

use crate::args::whole;
use anyhow::Context;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::str::FromStr;
use std::time::Duration;
use whitted_tools::bench::plot::Chart;
use whitted_tools::bench::{self, report, BenchOptions, BenchReport, Environment, Subject};

/// The scenes measured when none are named, relative to the current directory.
const DEFAULT_SCENES: [&str; 5] = [
    "scenes/cornell_box.toml",
    "scenes/bunny.toml",
    "scenes/dragon.toml",
    "scenes/buddha.toml",
    "scenes/kitchen.toml",
];

/// The default scattered series: triangle counts from 1e3 to 4e6.
const DEFAULT_SERIES: &str = "1e3,3e3,1e4,3e4,1e5,3e5,1e6,4e6";

/// The default sizes of the tessellation series' sphere: about 1e3 to 1.6e7 triangles, 4×
/// apart.
const DEFAULT_SPHERE: &str = "1e3,4e3,1.6e4,6.4e4,2.6e5,1e6,4e6,1.6e7";

/// The default subdivision levels of the tessellation series' bunny: 69 453 to about 1.8e7
/// triangles.
const DEFAULT_BUNNY_LEVELS: &str = "0,1,2,3,4";

/// The scene the bunny series refines.
const BUNNY_SCENE: &str = "scenes/bunny.toml";

/// Benchmark arguments.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Scene files; default: the five shipped scenes (Cornell box, bunny, dragon, buddha,
    /// kitchen). Scenes whose meshes are missing are skipped with a message.
    pub scenes: Vec<PathBuf>,
    /// Measure only the procedural series (the scattered one, and with --tessellation the
    /// tessellation series), no scene files.
    #[arg(long)]
    pub series_only: bool,
    /// Also measure the tessellation series, in which only the triangle count changes: a
    /// bumpy sphere tessellated from about 1e3 to 1.6e7 triangles and the bunny scene refined
    /// by midpoint subdivision to about 1.8e7 (about 22 minutes more on 2 cores; the bunny is
    /// skipped with a message when the shared meshes are absent).
    #[arg(long)]
    pub tessellation: bool,
    /// Triangle counts of the tessellation series' sphere, comma-separated (1e3 style
    /// allowed), or "none".
    #[arg(long, default_value = DEFAULT_SPHERE)]
    pub sphere_sizes: String,
    /// Subdivision levels of the tessellation series' bunny (0: the scene as it is; each
    /// level 4× the triangles), comma-separated, or "none".
    #[arg(long, default_value = DEFAULT_BUNNY_LEVELS)]
    pub bunny_levels: String,
    /// The scene the bunny series refines.
    #[arg(long, default_value = BUNNY_SCENE)]
    pub bunny_scene: PathBuf,
    /// Tiny sizes and one repetition: checks that everything runs, measures nothing useful.
    #[arg(long)]
    pub quick: bool,
    /// Repetitions of every throughput figure (interleaved; the median is reported).
    #[arg(long, default_value_t = 3, allow_negative_numbers = true, value_parser = whole::<usize>)]
    pub reps: usize,
    /// Attempts per timed sample and render: one whose threads waited for a CPU more than 3%
    /// of their time (another process held a core) is taken again, up to this many times in
    /// all, and the least disturbed kept; 1 takes every sample once.
    #[arg(long, default_value_t = 3, allow_negative_numbers = true, value_parser = whole::<usize>)]
    pub tries: usize,
    /// Repetitions of every build.
    #[arg(long, default_value_t = 3, allow_negative_numbers = true, value_parser = whole::<usize>)]
    pub build_reps: usize,
    /// Repetitions of every render; 0 skips the end-to-end renders.
    #[arg(long, default_value_t = 3, allow_negative_numbers = true, value_parser = whole::<usize>)]
    pub render_reps: usize,
    /// Configurations that render each scene's Whitted frame (all threads), comma-separated
    /// (default: embree low, medium, high, medium-robust, obvhs BVH2 and CWBVH medium).
    #[arg(long, value_delimiter = ',', value_parser = Subject::from_str)]
    pub render_configs: Option<Vec<Subject>>,
    /// Configurations that also render on one thread, for the renders' thread scaling
    /// (default: every render configuration).
    #[arg(long, value_delimiter = ',', value_parser = Subject::from_str)]
    pub render_single_thread: Option<Vec<Subject>>,
    /// Renders are scaled down to at most this many pixels (aspect kept; depth, spp and
    /// effects stay the scene's); 0 renders at the scene's own resolution.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true, value_parser = whole::<usize>)]
    pub render_pixels: usize,
    /// Thread counts for ray throughput, comma-separated (default: 1 and all).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true, value_parser = whole::<usize>)]
    pub threads: Option<Vec<usize>>,
    /// Camera rays per scene at most (the scene's image is scaled down to fit).
    #[arg(long, default_value_t = 256 * 512, allow_negative_numbers = true, value_parser = whole::<usize>)]
    pub rays: usize,
    /// Triangle counts of the scattered series, comma-separated (1e3 style allowed), or
    /// "none".
    #[arg(long, default_value = DEFAULT_SERIES)]
    pub series: String,
    /// Camera rays per size of the scattered series.
    #[arg(long, default_value_t = 256 * 256, allow_negative_numbers = true, value_parser = whole::<usize>)]
    pub series_rays: usize,
    /// Configurations for the scenes, comma-separated labels such as embree-medium,
    /// embree-high-robust, raw-embree-medium, obvhs-cwbvh-fast (default: the full set).
    #[arg(long, value_delimiter = ',', value_parser = Subject::from_str)]
    pub configs: Option<Vec<Subject>>,
    /// Configurations for the scattered series.
    #[arg(long, value_delimiter = ',', value_parser = Subject::from_str)]
    pub series_configs: Option<Vec<Subject>>,
    /// Configurations for the tessellation series (default: embree low, medium, high with
    /// and without robust, obvhs BVH2 and CWBVH medium).
    #[arg(long, value_delimiter = ',', value_parser = Subject::from_str)]
    pub tessellation_configs: Option<Vec<Subject>>,
    /// Camera rays per size of the tessellation series.
    #[arg(long, default_value_t = 256 * 256, allow_negative_numbers = true, value_parser = whole::<usize>)]
    pub tessellation_rays: usize,
    /// Folder for CSV, SVG and the markdown report (created if missing).
    #[arg(long, default_value = "docs/benchmarks")]
    pub out: PathBuf,
    /// A markdown file whose `<!-- BEGIN RESULTS -->` … `<!-- END RESULTS -->` section is
    /// replaced by the report of the scenes and the scattered series, and whose
    /// `<!-- BEGIN TESSELLATION -->` … `<!-- END TESSELLATION -->` section by that of the
    /// tessellation series, each only when the run measured it (appended when the markers
    /// are missing). With `--replot` it is only read, for its HTML page.
    #[arg(long)]
    pub doc: Option<PathBuf>,
    /// Also write the report as one HTML page here: `--doc`'s document (else the run's
    /// `results.md`) with its charts inline, values shown on hover, and sortable tables
    /// (default with `--doc`: beside it, `.html` for `.md`).
    #[arg(long)]
    pub html: Option<PathBuf>,
    /// Measure nothing: read the run recorded in this folder (its CSV files, and machine.toml
    /// or, for older runs, results.md) and draw its charts again into it, then write the
    /// HTML page as a run would (`--doc`, `--html`).
    #[arg(long, value_name = "DIR", conflicts_with_all = MEASURING)]
    pub replot: Option<PathBuf>,
}

/// The options that say what to measure or where to write a new run: meaningless with
/// `--replot`.
const MEASURING: [&str; 23] = [
    "scenes",
    "series_only",
    "tessellation",
    "sphere_sizes",
    "bunny_levels",
    "bunny_scene",
    "quick",
    "reps",
    "tries",
    "build_reps",
    "render_reps",
    "render_configs",
    "render_single_thread",
    "render_pixels",
    "threads",
    "rays",
    "series",
    "series_rays",
    "configs",
    "series_configs",
    "tessellation_configs",
    "tessellation_rays",
    "out",
];

/// `whitted bench --replot DIR`: reads the recorded run and writes its charts again, into
/// the same folder, naming each.
fn replot(dir: &Path, args: &BenchArgs) -> anyhow::Result<ExitCode> {
    let rep = report::read_dir(dir)?;
    let plots = bench::plot::write_all(&rep, dir)?;
    for p in &plots {
        eprintln!("bench: wrote {}", p.path.display());
    }
    eprintln!(
        "bench: redrew {} charts of {} scenes and {} series from {}",
        plots.len(),
        rep.scenes.len(),
        rep.series.len(),
        dir.display()
    );
    write_page(args, dir)?;
    Ok(ExitCode::SUCCESS)
}

/// Triangle counts from a `--series`-style list: comma-separated numbers, `1e5` style
/// allowed, or `none`; `flag` names the option in errors.
fn parse_sizes(flag: &str, s: &str) -> anyhow::Result<Vec<usize>> {
    if s.trim() == "none" || s.trim().is_empty() {
        return Ok(Vec::new());
    }
    s.split(',')
        .map(|x| {
            let v: f64 = x
                .trim()
                .parse()
                .with_context(|| format!("{flag}: '{x}' is not a number (e.g. 1e5)"))?;
            anyhow::ensure!(
                (1.0..=1e8).contains(&v),
                "{flag}: {x} is outside 1 to 1e8 triangles"
            );
            Ok(v as usize)
        })
        .collect()
}

/// Subdivision levels from `--bunny-levels`: comma-separated whole numbers up to 6, or
/// `none`.
fn parse_levels(s: &str) -> anyhow::Result<Vec<u32>> {
    if s.trim() == "none" || s.trim().is_empty() {
        return Ok(Vec::new());
    }
    s.split(',')
        .map(|x| {
            let v: u32 = x
                .trim()
                .parse()
                .with_context(|| format!("--bunny-levels: '{x}' is not a whole number"))?;
            // Level 6 is 69 453 · 4096 ≈ 2.8e8 triangles, far past any machine's memory.
            anyhow::ensure!(v <= 6, "--bunny-levels: {v} is above 6");
            Ok(v)
        })
        .collect()
}

/// The sizes of every series a run measures.
struct Sizes {
    scattered: Vec<usize>,
    sphere: Vec<usize>,
    bunny: Vec<u32>,
}

/// `git describe` of the working directory, when it is a repository.
fn git_commit() -> Option<String> {
    let out = std::process::Command::new("git")
        .args(["describe", "--always", "--dirty"])
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// The date and time now, in UTC, to the minute.
fn utc_now() -> String {
    // `date` is everywhere the benchmark runs; no time crate is needed for one line.
    std::process::Command::new("date")
        .args(["-u", "+%Y-%m-%d %H:%M UTC"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_default()
}

/// Writes `text` to `path`, naming the file in the error.
fn write(path: &Path, text: &str) -> anyhow::Result<()> {
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}

/// The options `args` ask for, and the series' sizes.
fn options(args: &BenchArgs) -> anyhow::Result<(BenchOptions, Sizes)> {
    let mut opts = BenchOptions {
        reps: args.reps,
        build_reps: args.build_reps,
        render_reps: args.render_reps,
        render_max_pixels: args.render_pixels,
        max_camera_rays: args.rays,
        series_camera_rays: args.series_rays,
        tessellation_camera_rays: args.tessellation_rays,
        tries: args.tries,
        ..Default::default()
    };
    let mut sizes = Sizes {
        scattered: parse_sizes("--series", &args.series)?,
        sphere: parse_sizes("--sphere-sizes", &args.sphere_sizes)?,
        bunny: parse_levels(&args.bunny_levels)?,
    };
    if !args.tessellation {
        sizes.sphere.clear();
        sizes.bunny.clear();
    }
    if let Some(t) = &args.threads {
        anyhow::ensure!(
            !t.is_empty() && !t.contains(&0),
            "--threads needs counts of at least 1"
        );
        opts.threads = t.clone();
    }
    opts.threads.sort_unstable();
    opts.threads.dedup();
    let given = [
        (&args.configs, &mut opts.subjects),
        (&args.series_configs, &mut opts.series_subjects),
        (&args.tessellation_configs, &mut opts.tessellation_subjects),
        (&args.render_configs, &mut opts.render_subjects),
        (&args.render_single_thread, &mut opts.render_single_thread),
    ];
    for (arg, subjects) in given {
        if let Some(c) = arg {
            subjects.clone_from(c);
        }
    }
    if args.quick {
        make_quick(&mut opts);
        if args.series == DEFAULT_SERIES {
            sizes.scattered = vec![1000, 5000];
        }
        if args.tessellation && args.sphere_sizes == DEFAULT_SPHERE {
            sizes.sphere = vec![500, 2000];
        }
        if args.tessellation && args.bunny_levels == DEFAULT_BUNNY_LEVELS {
            sizes.bunny = vec![0];
        }
    }
    anyhow::ensure!(
        opts.reps > 0 && opts.build_reps > 0 && opts.tries > 0,
        "--reps, --build-reps and --tries must be at least 1"
    );
    // Thread counts are refused here, before anything is measured, as `render` refuses them.
    opts.check()?;
    Ok((opts, sizes))
}

/// `--quick`: one repetition, tiny sizes, no minimum sample time, no single-thread renders.
fn make_quick(opts: &mut BenchOptions) {
    opts.reps = 1;
    opts.build_reps = 1;
    opts.tries = 1;
    opts.render_reps = opts.render_reps.min(1);
    opts.max_camera_rays = opts.max_camera_rays.min(32 * 32);
    // 0 means the scene's own size, which is not quick.
    opts.render_max_pixels = match opts.render_max_pixels {
        0 => 32 * 32,
        n => n.min(32 * 32),
    };
    opts.series_camera_rays = opts.series_camera_rays.min(16 * 16);
    opts.tessellation_camera_rays = opts.tessellation_camera_rays.min(16 * 16);
    opts.min_sample = Duration::ZERO;
    opts.render_single_thread.clear();
}

/// The machine, with whitted's version and commit, the command line and the date.
fn environment() -> Environment {
    let mut env = Environment::detect();
    env.whitted = format!(
        "{}{}",
        env!("CARGO_PKG_VERSION"),
        git_commit().map_or(String::new(), |c| format!(" ({c})"))
    );
    // argv[0] is wherever cargo put the binary; the command is what a reader types.
    env.command = std::iter::once("whitted".to_string())
        .chain(std::env::args().skip(1))
        .map(|a| if a.contains(' ') { format!("'{a}'") } else { a })
        .collect::<Vec<_>>()
        .join(" ");
    env.date = utc_now();
    env
}

/// The scene files `args` name: none with `--series-only`, the shipped ones when none are
/// given.
fn scene_paths(args: &BenchArgs) -> Vec<PathBuf> {
    if args.series_only {
        Vec::new()
    } else if args.scenes.is_empty() {
        DEFAULT_SCENES.iter().map(PathBuf::from).collect()
    } else {
        args.scenes.clone()
    }
}

/// Measures the scene files (skipping those that do not load) and the series into `rep`.
fn measure(
    rep: &mut BenchReport,
    args: &BenchArgs,
    sizes: &Sizes,
    opts: &BenchOptions,
) -> anyhow::Result<()> {
    let start = std::time::Instant::now();
    let log = |s: &str| {
        let t = start.elapsed().as_secs();
        eprintln!("bench: [{}:{:02}] {s}", t / 60, t % 60);
    };
    for path in scene_paths(args) {
        let name = path
            .file_stem()
            .map_or("scene".into(), |s| s.to_string_lossy().into_owned());
        let loaded = match whitted::scene::load(&path) {
            Ok(l) => l,
            Err(e) => {
                // Usually the shared meshes beside the repository are absent.
                eprintln!("bench: skipped {name}: {e}");
                rep.skipped.push((name, e.to_string()));
                continue;
            }
        };
        let r = bench::run_scene(
            &name,
            &loaded.scene,
            &opts.subjects,
            opts,
            opts.max_camera_rays,
            &log,
        )?;
        rep.scenes.push(r);
    }
    if !sizes.scattered.is_empty() {
        rep.series
            .push(bench::run_series(&sizes.scattered, opts, &log)?);
    }
    if rep.has_main_results() {
        rep.run_time.main = Some(start.elapsed().as_secs_f64());
    }
    let tessellation_start = std::time::Instant::now();
    if !sizes.sphere.is_empty() || !sizes.bunny.is_empty() {
        // Where the caches end, as the series' structures see it: dependent loads over
        // buffers up to 1 GiB (16 KiB only with --quick), a few seconds.
        let max = if args.quick { 16 << 10 } else { 1 << 30 };
        log("memory latency against buffer size");
        rep.env.latency = whitted_tools::machine::latency_profile(max);
    }
    if !sizes.sphere.is_empty() {
        rep.series
            .push(bench::run_sphere_series(&sizes.sphere, opts, &log)?);
    }
    if !sizes.bunny.is_empty() {
        rep.series.push(bench::run_bunny_series(
            &args.bunny_scene,
            &sizes.bunny,
            opts,
            &log,
        )?);
    }
    if rep.has_tessellation() {
        rep.run_time.tessellation = Some(tessellation_start.elapsed().as_secs_f64());
    }
    Ok(())
}

/// Writes the report, the CSV files and the charts into `out`; returns the charts written.
fn write_files(out: &Path, rep: &BenchReport, md: &str) -> anyhow::Result<Vec<Chart>> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    write(&out.join("results.md"), md)?;
    write(&out.join("throughput.csv"), &report::throughput_csv(rep))?;
    write(&out.join("builds.csv"), &report::builds_csv(rep))?;
    write(&out.join("paired.csv"), &report::paired_csv(rep))?;
    write(&out.join("renders.csv"), &report::renders_csv(rep))?;
    write(&out.join("scaling.csv"), &report::scaling_csv(rep))?;
    write(&out.join("slopes.csv"), &report::slopes_csv(rep))?;
    write(&out.join("machine.toml"), &report::machine_toml(rep)?)?;
    let plots = bench::plot::write_all(rep, out)?;
    for p in &plots {
        eprintln!("bench: wrote {}", p.path.display());
    }
    Ok(plots)
}

/// `section` followed by links to `charts`.
fn with_charts(doc: &Path, section: &str, charts: &[&Chart]) -> String {
    let mut section = section.to_string();
    if !charts.is_empty() {
        section.push_str("### Charts\n\n");
        for c in charts {
            let rel = crate::paths::link_from(doc, &c.path);
            section.push_str(&format!(
                "![{}]({})\n\n",
                c.path.file_stem().unwrap_or_default().to_string_lossy(),
                whitted_tools::html::markdown::target(&rel)
            ));
        }
    }
    section
}

/// Replaces the sections of `doc` that the run measured by the report and links to the
/// charts: RESULTS (named scenes, scattered series), TESSELLATION (the tessellation series).
fn update_doc(doc: &Path, rep: &BenchReport, plots: &[Chart]) -> anyhow::Result<()> {
    let mut text = std::fs::read_to_string(doc).unwrap_or_default();
    let main = report::main_section(rep);
    if !main.is_empty() {
        let charts: Vec<&Chart> = plots.iter().filter(|c| !c.tessellation).collect();
        text = report::splice(&text, "RESULTS", &with_charts(doc, &main, &charts));
    }
    let tess = report::tessellation_section(rep);
    if !tess.is_empty() {
        let charts: Vec<&Chart> = plots.iter().filter(|c| c.tessellation).collect();
        text = report::splice(&text, "TESSELLATION", &with_charts(doc, &tess, &charts));
    }
    write(doc, &text)?;
    eprintln!("bench: updated {}", doc.display());
    Ok(())
}

/// Writes the HTML page of `--doc` (or of the `results.md` of the run in `run_dir`) where
/// `--html` says, or beside `--doc`; nothing without either.
fn write_page(args: &BenchArgs, run_dir: &Path) -> anyhow::Result<()> {
    let page = match (&args.html, &args.doc) {
        (Some(p), _) => p.clone(),
        (None, Some(doc)) => doc.with_extension("html"),
        (None, None) => return Ok(()),
    };
    let source = args
        .doc
        .clone()
        .unwrap_or_else(|| run_dir.join("results.md"));
    let md = std::fs::read_to_string(&source)
        .with_context(|| format!("reading {}", source.display()))?;
    let title = md
        .lines()
        .find_map(|l| l.strip_prefix("# "))
        .unwrap_or("whitted bench")
        .trim()
        .to_string();
    let html = whitted_tools::html::document(
        &title,
        &md,
        &crate::paths::folder(&source),
        &crate::paths::folder(&page),
    );
    whitted_tools::html::write(&page, &html)
        .with_context(|| format!("writing {}", page.display()))?;
    eprintln!("bench: wrote {}", page.display());
    Ok(())
}

/// `whitted bench`: measures, prints the markdown report and writes the files.
pub fn run(args: BenchArgs) -> anyhow::Result<ExitCode> {
    if let Some(dir) = &args.replot {
        return replot(dir, &args);
    }
    let (opts, sizes) = options(&args)?;
    let mut rep = BenchReport {
        env: environment(),
        reps: (opts.reps, opts.build_reps, opts.render_reps),
        ..Default::default()
    };
    measure(&mut rep, &args, &sizes, &opts)?;
    rep.env.load.1 = whitted_tools::machine::load_average();
    let md = report::markdown(&rep);
    print!("{md}");
    let plots = write_files(&args.out, &rep, &md)?;
    if let Some(doc) = &args.doc {
        update_doc(doc, &rep, &plots)?;
    }
    write_page(&args, &args.out)?;
    eprintln!(
        "bench: wrote {}/{{results.md,throughput.csv,builds.csv,paired.csv,renders.csv,scaling.csv,slopes.csv,machine.toml}}",
        args.out.display()
    );
    Ok(ExitCode::SUCCESS)
}
