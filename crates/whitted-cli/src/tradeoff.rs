//! `whitted tradeoff`: sweep the settings that trade accuracy for time, per scene, against a
//! cached reference, and write CSV, tables, Pareto plots, error images and a markdown report.

use crate::args::{load_scene, Overrides};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;
use whitted_tools::tradeoff::reference::ReferencePlan;
use whitted_tools::tradeoff::report;
use whitted_tools::tradeoff::sweep::{self, SweepOptions};

/// Arguments of `whitted tradeoff`.
#[derive(clap::Args, Debug)]
pub struct TradeoffArgs {
    /// Scene files (at least one).
    #[arg(required = true)]
    pub scenes: Vec<PathBuf>,
    /// Folder for each scene's CSV, plots and images (a subfolder per scene).
    #[arg(long, default_value = OUT)]
    pub out: PathBuf,
    /// Also write a markdown report with every scene's section here.
    #[arg(long)]
    pub doc: Option<PathBuf>,
    /// The sweep image's larger side in pixels (the scene's aspect ratio is kept).
    #[arg(long, default_value_t = SIZE)]
    pub size: u32,
    /// Timed renders per setting (the median is reported).
    #[arg(long, default_value_t = RUNS)]
    pub runs: usize,
    /// Fewer values per knob.
    #[arg(long)]
    pub quick: bool,
    /// Reference samples per pixel (at least; split over two independent halves, each
    /// rounded up to a perfect square: 1024 gives 2 × 529).
    #[arg(long, default_value_t = REFERENCE_SPP)]
    pub reference_spp: u32,
    /// Reference area-light samples per emitter.
    #[arg(long, default_value_t = REFERENCE_AREA_SAMPLES)]
    pub reference_area_samples: u32,
    /// Where reference renders are cached.
    #[arg(long, default_value = "target/whitted-cache")]
    pub cache_dir: PathBuf,
    /// Render threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
}

/// What the summary table shows of one scene.
struct Summary {
    name: String,
    class: &'static str,
    /// Median time (s) and FLIP of the scene's own settings.
    base: (f64, f64),
    /// Per budget: the pick's label, its FLIP, and whether it is at the noise floor.
    budgets: Vec<(String, f64, bool)>,
    /// FLIP of an image as noisy as the reference.
    floor: f64,
    /// The reference's samples per pixel over the most swept, and its shadow samples per
    /// pixel over the most swept (when emitters light the scene).
    ratios: (f64, Option<f64>),
    /// The reference's samples per pixel and render time (s).
    reference: (u32, f64),
    /// The generated paragraph for the scene's class.
    reading: String,
}

// The defaults, named so that the doc's command line can list only the flags that differ.
const OUT: &str = "docs/tradeoffs";
const SIZE: u32 = 256;
const RUNS: usize = 3;
const REFERENCE_SPP: u32 = 1024;
const REFERENCE_AREA_SAMPLES: u32 = 16;

fn machine() -> String {
    let cpu = whitted_tools::machine::cpu_model().unwrap_or_else(|| "unknown CPU".into());
    let threads = whitted_tools::machine::default_threads();
    format!("{cpu}, {threads} hardware threads")
}

pub fn run(args: TradeoffArgs) -> anyhow::Result<ExitCode> {
    let mut sections = Vec::new();
    let mut summary = Vec::new();
    for path in &args.scenes {
        let (scene, _, name) = load_scene(Some(path), &Overrides::default())?;
        let (w, h) = (scene.camera.width as f32, scene.camera.height as f32);
        let scale = args.size as f32 / w.max(h);
        let opts = SweepOptions {
            width: ((w * scale).round() as u32).max(1),
            height: ((h * scale).round() as u32).max(1),
            runs: args.runs,
            quick: args.quick,
            reference: ReferencePlan {
                spp: args.reference_spp,
                area_samples: args.reference_area_samples,
                ..Default::default()
            },
            cache_dir: args.cache_dir.clone(),
            threads: args.threads,
        };
        eprintln!(
            "tradeoff: {} at {}x{}",
            path.display(),
            opts.width,
            opts.height
        );
        let result = sweep::run(&scene, &opts, &|msg| eprintln!("  {msg}"))?;
        let dir = args.out.join(&name);
        let link = match &args.doc {
            Some(doc) => relative_link(doc, &dir),
            None => dir.display().to_string(),
        };
        let md = report::write(&result, &name, scene.render.exposure, &dir, &link)?;
        let base = &result.points[0];
        summary.push(Summary {
            name: name.clone(),
            class: result.class(),
            base: (base.time(), base.error.flip),
            budgets: report::budget_recommendations(&result)
                .into_iter()
                .map(|(_, p)| (p.label(), p.error.flip, result.at_floor(p)))
                .collect(),
            floor: result.reference.noise.as_noisy.flip,
            ratios: (
                result.reference.settings.spp as f64 / result.max_spp().max(1) as f64,
                result.max_light_samples().map(|n| {
                    whitted_tools::tradeoff::sweep::light_samples(&result.reference.settings) as f64
                        / n.max(1) as f64
                }),
            ),
            reference: (
                result.reference.settings.spp,
                result.reference.render_time.as_secs_f64(),
            ),
            reading: report::class_reading(&result, true),
        });
        eprintln!("tradeoff: wrote {}", dir.display());
        sections.push(md);
    }
    if let Some(doc) = &args.doc {
        let mut md = String::new();
        let _ = writeln!(md, "# What accuracy costs in time\n");
        let mut flags = String::new();
        if args.out != std::path::Path::new(OUT) {
            let _ = write!(flags, " --out {}", args.out.display());
        }
        if args.quick {
            flags.push_str(" --quick");
        }
        for (name, value, default) in [
            ("--size", args.size, SIZE),
            ("--runs", args.runs as u32, RUNS as u32),
            ("--reference-spp", args.reference_spp, REFERENCE_SPP),
            (
                "--reference-area-samples",
                args.reference_area_samples,
                REFERENCE_AREA_SAMPLES,
            ),
        ] {
            if value != default {
                let _ = write!(flags, " {name} {value}");
            }
        }
        let _ = writeln!(
            md,
            "Generated by `whitted tradeoff {} --doc {}{flags}` on {}. Do not edit by hand: rerun the command.\n",
            args.scenes.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(" "),
            doc.display(),
            machine()
        );
        let spp_ratio = summary.iter().map(|s| s.ratios.0).fold(f64::MAX, f64::min);
        let light_ratio = summary
            .iter()
            .filter_map(|s| s.ratios.1)
            .fold(f64::MAX, f64::min);
        let ratios = if light_ratio < f64::MAX {
            format!("its samples per pixel are at least {spp_ratio:.1}× the most any swept setting uses, and its shadow samples per pixel and emitter at least {light_ratio:.1}× (each section gives its own ratios)")
        } else {
            format!("its samples per pixel are at least {spp_ratio:.1}× the most any swept setting uses")
        };
        let _ = writeln!(
            md,
            "Each scene is rendered at its own settings (`base`), then with one knob changed at a time, then in combinations; every setting is rendered {} time{}, interleaved, and the median time is reported (render only; acceleration structures are built once per backend configuration and their build times are in the CSV). The error is against a reference: the same scene at {} spp or more, depth 12, f64 shading, brute force (up to 100 triangles) or Embree robust, and where emissive meshes light the scene, the reflection equation over them by Monte Carlo ({} samples per emitter); {ratios}. The reference is rendered as two independent halves (their own seeds) and is their mean; the halves' difference measures its own noise: the *noise floor* is the error an exact image would show against it, and a setting whose FLIP is no more than that of an image exactly as noisy as the reference is *at the noise floor*: this reference cannot rank it against an exact image. Metrics: RMSE and mean relative error (|a−b|/(b+ε), ε = 1% of the mean) in linear radiance, and mean FLIP (NVIDIA, via `nv-flip`) of the tone-mapped 8-bit images. RMSE is dominated by rare bright outliers (Monte Carlo samples of an area light very close to its edge, where 1/d² is huge), so it jumps between neighbouring settings; FLIP and the mean relative error are the steadier measures and the ones the readings use.\n",
            args.runs,
            if args.runs == 1 { "" } else { "s" },
            args.reference_spp,
            args.reference_area_samples
        );
        let _ = writeln!(
            md,
            "Recommended settings at a time budget (a multiple of each scene's base time): the lowest FLIP no slower than the budget, ties (FLIP within 5%, or at the noise floor) going to the fastest, and the smaller budget's pick kept unless FLIP falls by 5%. ✓: at the noise floor.\n"
        );
        let head: Vec<String> = report::BUDGETS
            .iter()
            .map(|f| format!("within {f}× base time (FLIP)"))
            .collect();
        let _ = writeln!(
            md,
            "| scene (class) | base time (s) | base FLIP | {} | noise floor FLIP | reference spp, time (s) |",
            head.join(" | ")
        );
        let _ = writeln!(
            md,
            "|---|---:|---:|{}---:|---:|",
            "---|".repeat(report::BUDGETS.len())
        );
        for s in &summary {
            let cells: Vec<String> = s
                .budgets
                .iter()
                .map(|(l, f, floor)| format!("`{l}` ({f:.4}{})", if *floor { " ✓" } else { "" }))
                .collect();
            let _ = writeln!(
                md,
                "| {} ({}) | {:.3} | {:.4} | {} | {:.4} | {}, {:.1} |",
                s.name,
                s.class,
                s.base.0,
                s.base.1,
                cells.join(" | "),
                s.floor,
                s.reference.0,
                s.reference.1
            );
        }
        let _ = writeln!(md, "\n### Recommendations per scene class\n");
        let mut classes: Vec<&str> = summary.iter().map(|s| s.class).collect();
        classes.dedup();
        let mut seen = Vec::new();
        for c in classes {
            if seen.contains(&c) {
                continue;
            }
            seen.push(c);
            let _ = writeln!(md, "- **{c}**:");
            for s in summary.iter().filter(|s| s.class == c) {
                let _ = writeln!(md, "  - `{}`: {}", s.name, s.reading);
            }
        }
        md.push('\n');
        for s in &sections {
            md.push_str(s);
        }
        if let Some(parent) = doc.parent() {
            std::fs::create_dir_all(parent)?;
        }
        std::fs::write(doc, md)?;
        eprintln!("tradeoff: wrote {}", doc.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// `dir` as seen from the folder of `doc` (both relative to the working directory).
fn relative_link(doc: &std::path::Path, dir: &std::path::Path) -> String {
    let base = doc.parent().unwrap_or(std::path::Path::new(""));
    match dir.strip_prefix(base) {
        Ok(rel) => rel.display().to_string(),
        Err(_) => dir.display().to_string(),
    }
}
