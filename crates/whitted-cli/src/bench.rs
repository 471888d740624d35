//! `whitted bench`: the whole backend comparison in one process, printed as
//! markdown and written as CSV, SVG charts and (with `--doc`) a section of a markdown file.

use crate::args::whole;
use anyhow::Context;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::str::FromStr;
use std::time::Duration;
use whitted_tools::bench::{self, report, BenchOptions, BenchReport, Environment, Subject};

/// The scenes measured when none are named, relative to the current directory.
const DEFAULT_SCENES: [&str; 5] = [
    "scenes/cornell_box.toml",
    "scenes/bunny.toml",
    "scenes/dragon.toml",
    "scenes/buddha.toml",
    "scenes/kitchen.toml",
];

/// The default procedural series: triangle counts from 1e3 to 4e6.
const DEFAULT_SERIES: &str = "1e3,3e3,1e4,3e4,1e5,3e5,1e6,4e6";

/// Benchmark arguments.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Scene files; default: the five shipped scenes (Cornell box, bunny, dragon, buddha,
    /// kitchen). Scenes whose meshes are missing are skipped with a message.
    pub scenes: Vec<PathBuf>,
    /// Measure only the procedural series, no scene files.
    #[arg(long)]
    pub series_only: bool,
    /// Tiny sizes and one repetition: checks that everything runs, measures nothing useful.
    #[arg(long)]
    pub quick: bool,
    /// Repetitions of every throughput figure (interleaved; the median is reported).
    #[arg(long, default_value_t = 3, allow_negative_numbers = true, value_parser = whole::<usize>)]
    pub reps: usize,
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
    /// Configurations that also render on one thread (default: embree-medium,
    /// obvhs-cwbvh-medium).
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
    /// Triangle counts of the procedural series, comma-separated (1e3 style allowed), or
    /// "none".
    #[arg(long, default_value = DEFAULT_SERIES)]
    pub series: String,
    /// Camera rays per size of the procedural series.
    #[arg(long, default_value_t = 256 * 256, allow_negative_numbers = true, value_parser = whole::<usize>)]
    pub series_rays: usize,
    /// Configurations for the scenes, comma-separated labels such as embree-medium,
    /// embree-high-robust, raw-embree-medium, obvhs-cwbvh-fast (default: the full set).
    #[arg(long, value_delimiter = ',', value_parser = Subject::from_str)]
    pub configs: Option<Vec<Subject>>,
    /// Configurations for the procedural series.
    #[arg(long, value_delimiter = ',', value_parser = Subject::from_str)]
    pub series_configs: Option<Vec<Subject>>,
    /// Folder for CSV, SVG and the markdown report (created if missing).
    #[arg(long, default_value = "docs/benchmarks")]
    pub out: PathBuf,
    /// A markdown file whose `<!-- BEGIN RESULTS -->` … `<!-- END RESULTS -->` section is
    /// replaced by the report (appended when the markers are missing).
    #[arg(long)]
    pub doc: Option<PathBuf>,
}

/// The series' triangle counts from `--series`: comma-separated numbers, `1e5` style allowed,
/// or `none`.
fn parse_series(s: &str) -> anyhow::Result<Vec<usize>> {
    if s.trim() == "none" || s.trim().is_empty() {
        return Ok(Vec::new());
    }
    s.split(',')
        .map(|x| {
            let v: f64 = x
                .trim()
                .parse()
                .with_context(|| format!("--series: '{x}' is not a number (e.g. 1e5)"))?;
            anyhow::ensure!(
                (1.0..=1e8).contains(&v),
                "--series: {x} is outside 1 to 1e8 triangles"
            );
            Ok(v as usize)
        })
        .collect()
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
fn options(args: &BenchArgs) -> anyhow::Result<(BenchOptions, Vec<usize>)> {
    let mut opts = BenchOptions {
        reps: args.reps,
        build_reps: args.build_reps,
        render_reps: args.render_reps,
        render_max_pixels: args.render_pixels,
        max_camera_rays: args.rays,
        series_camera_rays: args.series_rays,
        ..Default::default()
    };
    let mut series = parse_series(&args.series)?;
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
            series = vec![1000, 5000];
        }
    }
    anyhow::ensure!(
        opts.reps > 0 && opts.build_reps > 0,
        "--reps and --build-reps must be at least 1"
    );
    // Thread counts are refused here, before anything is measured, as `render` refuses them.
    opts.check()?;
    Ok((opts, series))
}

/// `--quick`: one repetition, tiny sizes, no minimum sample time, no single-thread renders.
fn make_quick(opts: &mut BenchOptions) {
    opts.reps = 1;
    opts.build_reps = 1;
    opts.render_reps = opts.render_reps.min(1);
    opts.max_camera_rays = opts.max_camera_rays.min(32 * 32);
    // 0 means the scene's own size, which is not quick.
    opts.render_max_pixels = match opts.render_max_pixels {
        0 => 32 * 32,
        n => n.min(32 * 32),
    };
    opts.series_camera_rays = opts.series_camera_rays.min(16 * 16);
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
    scene_paths: &[PathBuf],
    series: &[usize],
    opts: &BenchOptions,
) -> anyhow::Result<()> {
    let log = |s: &str| eprintln!("bench: {s}");
    for path in scene_paths {
        let name = path
            .file_stem()
            .map_or("scene".into(), |s| s.to_string_lossy().into_owned());
        let loaded = match whitted::scene::load(path) {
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
    if !series.is_empty() {
        rep.series = bench::run_series(series, opts, &log)?;
    }
    Ok(())
}

/// Writes the report, the CSV files and the charts into `out`; returns the charts written.
fn write_files(out: &Path, rep: &BenchReport, md: &str) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    write(&out.join("results.md"), md)?;
    write(&out.join("throughput.csv"), &report::throughput_csv(rep))?;
    write(&out.join("builds.csv"), &report::builds_csv(rep))?;
    write(&out.join("paired.csv"), &report::paired_csv(rep))?;
    write(&out.join("renders.csv"), &report::renders_csv(rep))?;
    let plots = bench::plot::write_all(rep, out)?;
    for p in &plots {
        eprintln!("bench: wrote {}", p.display());
    }
    Ok(plots)
}

/// Replaces the results section of `doc` by the report and links to the charts.
fn update_doc(doc: &Path, md: &str, plots: &[PathBuf]) -> anyhow::Result<()> {
    let old = std::fs::read_to_string(doc).unwrap_or_default();
    let mut section = md.to_string();
    if !plots.is_empty() {
        section.push_str("### Charts\n\n");
        for p in plots {
            let rel = crate::paths::link_from(doc, p);
            section.push_str(&format!(
                "![{}]({})\n\n",
                p.file_stem().unwrap_or_default().to_string_lossy(),
                rel
            ));
        }
    }
    write(doc, &report::splice(&old, "RESULTS", &section))?;
    eprintln!("bench: updated {}", doc.display());
    Ok(())
}

/// `whitted bench`: measures, prints the markdown report and writes the files.
pub fn run(args: BenchArgs) -> anyhow::Result<ExitCode> {
    let (opts, series) = options(&args)?;
    let mut rep = BenchReport {
        env: environment(),
        reps: (opts.reps, opts.build_reps, opts.render_reps),
        ..Default::default()
    };
    measure(&mut rep, &scene_paths(&args), &series, &opts)?;
    let md = report::markdown(&rep);
    print!("{md}");
    let plots = write_files(&args.out, &rep, &md)?;
    if let Some(doc) = &args.doc {
        update_doc(doc, &md, &plots)?;
    }
    eprintln!(
        "bench: wrote {}/{{results.md,throughput.csv,builds.csv,paired.csv,renders.csv}}",
        args.out.display()
    );
    Ok(ExitCode::SUCCESS)
}
