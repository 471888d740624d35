//! The command line's arguments: subcommands, the scene overrides they share, and loading a
//! scene with them.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;
use whitted::accel::{BackendKind, EmbreeQuality, ObvhsPreset};

/// A Whitted-style ray tracer on Embree 4.
#[derive(Parser, Debug)]
#[command(name = "whitted", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Render a scene file (or the built-in Cornell box) to PNG or EXR, or one part of it
    /// (--part K/N, --crop) to an EXR part file.
    Render(RenderArgs),
    /// Put part files together into the whole frame (byte for byte the whole-frame render).
    Merge(crate::merge::MergeArgs),
    /// Sweep the settings that trade accuracy for time against a cached reference; write
    /// CSV, tables, Pareto plots, error images, a markdown report and its HTML page.
    Tradeoff(crate::tradeoff::TradeoffArgs),
    /// How far two renders are apart, pixel by pixel (exit code 1 when beyond
    /// --max-relative; by default any difference).
    Compare(crate::compare::CompareArgs),
    /// Print a scene's meshes, materials, lights and effects analysis without rendering.
    Info {
        /// The scene file or model file (.gltf, .glb, .obj); the built-in scene when omitted.
        scene: Option<PathBuf>,
        #[command(flatten)]
        overrides: Overrides,
    },
    /// Compare the intersectors (Embree qualities, robust, raw Embree, obvhs presets): builds,
    /// ray throughput, renders; markdown, CSV and SVG charts.
    Bench(crate::bench::BenchArgs),
    /// Write a direct-lighting version of a scene for whitted and Mitsuba 3 (peer benchmark).
    ExportDirect(crate::export::ExportArgs),
    /// Render a scene on request from standard input (for scripts/peer-bench).
    #[command(hide = true)]
    PeerWorker(crate::export::WorkerArgs),
}

/// Overrides of a scene's settings shared by several subcommands.
#[derive(clap::Args, Debug, Default, Clone)]
pub struct Overrides {
    /// Intersector: embree, obvhs-bvh2, obvhs-cwbvh or brute.
    #[arg(long)]
    pub backend: Option<BackendKind>,
    /// Embree build quality: low, medium or high.
    #[arg(long)]
    pub embree_quality: Option<EmbreeQuality>,
    /// Embree's robust (watertight-leaning) mode.
    #[arg(long)]
    pub robust: bool,
    /// obvhs build preset: fastest, very-fast, fast, medium, slow, very-slow.
    #[arg(long)]
    pub obvhs_preset: Option<ObvhsPreset>,
    /// Samples per pixel.
    #[arg(long, allow_negative_numbers = true, value_parser = whole::<u32>)]
    pub spp: Option<u32>,
    /// Maximum recursion depth.
    #[arg(long, allow_negative_numbers = true, value_parser = whole::<u32>)]
    pub depth: Option<u32>,
    /// Seed for the sample jitter.
    #[arg(long, allow_negative_numbers = true, value_parser = whole::<u64>)]
    pub seed: Option<u64>,
    /// Image width (with --height).
    #[arg(long, requires = "height", allow_negative_numbers = true, value_parser = whole::<u32>)]
    pub width: Option<u32>,
    /// Image height (with --width).
    #[arg(long, requires = "width", allow_negative_numbers = true, value_parser = whole::<u32>)]
    pub height: Option<u32>,
    /// How emissive meshes light the scene: off, point or sampled.
    #[arg(long)]
    pub area_lights: Option<whitted::scene::AreaLightMode>,
    /// Area-light samples per emitter and shading point (implies --area-lights sampled).
    #[arg(long, allow_negative_numbers = true, value_parser = whole::<u32>)]
    pub area_samples: Option<u32>,
    /// Shading precision: f32 or f64.
    #[arg(long)]
    pub precision: Option<whitted::scene::Precision>,
    /// Shading model: phong or blinn.
    #[arg(long)]
    pub model: Option<whitted::scene::ShadingModel>,
    /// Largest scene, OBJ or MTL file to read, in bytes (default 512 MiB).
    #[arg(long, allow_negative_numbers = true, value_parser = whole::<u64>)]
    pub max_file_size: Option<u64>,
    /// Most triangles over all meshes (default 50 million).
    #[arg(long, allow_negative_numbers = true, value_parser = whole::<u64>)]
    pub max_triangles: Option<u64>,
    /// Most camera samples, width × height × spp (default 2^33).
    #[arg(long, allow_negative_numbers = true, value_parser = whole::<u64>)]
    pub max_samples: Option<u64>,
    /// For a model file (.gltf, .glb): render from its camera N (glTF `cameras[N]`) instead
    /// of the first one its node tree places.
    #[arg(long, allow_negative_numbers = true, value_parser = whole::<usize>)]
    pub camera: Option<usize>,
}

/// A whole number ≥ 0 for a count or a seed. Parsed here, not by clap's default, so that
/// `-1` gets this message rather than advice to write `-- -1` (the flag also needs
/// `allow_negative_numbers = true`, or clap takes `-1` for a flag before this sees it).
/// Every subcommand's counts use it.
pub fn whole<T: std::str::FromStr>(s: &str) -> Result<T, String>
where
    T::Err: std::fmt::Display,
{
    if s.trim_start().starts_with('-') {
        return Err(format!("must be a whole number >= 0, not {s}"));
    }
    s.parse::<T>()
        .map_err(|e| format!("must be a whole number >= 0 ({e})"))
}

/// Exposure in stops: any finite number, as in a scene file (NaN would give a black image).
fn stops(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(v) => Err(format!("must be a finite number of stops, not {v}")),
        Err(e) => Err(format!("must be a finite number of stops ({e})")),
    }
}

impl Overrides {
    /// The resource caps, defaults raised (or lowered) by the flags.
    pub fn limits(&self) -> whitted::scene::Limits {
        let d = whitted::scene::Limits::default();
        whitted::scene::Limits {
            max_file_bytes: self.max_file_size.unwrap_or(d.max_file_bytes),
            max_triangles: self.max_triangles.unwrap_or(d.max_triangles),
            max_samples: self.max_samples.unwrap_or(d.max_samples),
        }
    }

    /// Applies the overrides to a loaded scene.
    pub fn apply(&self, scene: &mut whitted::scene::Scene) {
        let b = &mut scene.render.backend;
        if let Some(k) = self.backend {
            b.kind = k;
        }
        if let Some(q) = self.embree_quality {
            b.embree.quality = q;
        }
        if self.robust {
            b.embree.robust = true;
        }
        if let Some(p) = self.obvhs_preset {
            b.obvhs_preset = p;
        }
        let r = &mut scene.render;
        if let Some(n) = self.spp {
            r.spp = n;
        }
        if let Some(d) = self.depth {
            r.max_depth = d;
        }
        if let Some(s) = self.seed {
            r.seed = s;
        }
        if let Some(a) = self.area_lights {
            r.area_lights = a;
        }
        if let Some(n) = self.area_samples {
            r.area_light_samples = n;
            r.area_lights = whitted::scene::AreaLightMode::Sampled;
        }
        if let Some(p) = self.precision {
            r.precision = p;
        }
        if let Some(m) = self.model {
            r.model = m;
        }
        if let (Some(w), Some(h)) = (self.width, self.height) {
            scene.camera.width = w;
            scene.camera.height = h;
        }
    }
}

/// Render arguments.
#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// The scene file, or a model file (.gltf, .glb, .obj) rendered with its own camera and
    /// lights or framed by a default camera and light; the built-in Cornell box when omitted.
    pub scene: Option<PathBuf>,
    /// Output image (.png or .exr); defaults to the scene's name with .png.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Worker threads (default: one per core).
    #[arg(long, allow_negative_numbers = true, value_parser = whole::<usize>)]
    pub threads: Option<usize>,
    /// Exposure in stops for PNG output (overrides the scene's).
    #[arg(long, allow_negative_numbers = true, value_parser = stops)]
    pub exposure: Option<f32>,
    /// Write depth, normal and albedo layers (EXR output only).
    #[arg(long)]
    pub aovs: bool,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
    /// Render only part K of N (0-based): every N-th tile of the image's 16-pixel tiles,
    /// from tile K, as an EXR part file for `whitted merge` (default name
    /// <scene>.part-K-of-N.exr).
    #[arg(long, value_name = "K/N", conflicts_with = "crop")]
    pub part: Option<String>,
    /// Render only the pixels x0 <= x < x1, y0 <= y < y1, as an EXR part file for
    /// `whitted merge` (default name <scene>.crop-x0-y0-x1-y1.exr).
    #[arg(long, value_name = "X0,Y0,X1,Y1")]
    pub crop: Option<String>,
    #[command(flatten)]
    pub overrides: Overrides,
}

/// A scene as the commands load it.
pub struct Loaded {
    /// The scene, with the command-line overrides applied.
    pub scene: whitted::scene::Scene,
    /// How long loading took.
    pub load_time: std::time::Duration,
    /// The scene file's stem (`default` for the built-in scene), for output names.
    pub name: String,
    /// Where the scene's origin is in the file's coordinates (the loader's recentring).
    pub origin: glam::DVec3,
}

/// Loads a scene file (or the built-in scene), prints load warnings to stderr, applies the
/// overrides and validates the result against the limits.
pub fn load_scene(path: Option<&std::path::Path>, overrides: &Overrides) -> anyhow::Result<Loaded> {
    use anyhow::Context;
    let t0 = std::time::Instant::now();
    let limits = overrides.limits();
    let (mut scene, name, origin) = match path {
        None => (
            whitted::scene::default_scene(),
            "default".to_string(),
            glam::DVec3::ZERO,
        ),
        Some(p) => {
            let loaded = if is_model(p) {
                let options = whitted::scene::ModelOptions {
                    camera: overrides.camera,
                };
                whitted::scene::load_model(p, &options, &limits)?
            } else {
                if overrides.camera.is_some() {
                    anyhow::bail!(
                        "--camera picks a camera of a model file (.gltf, .glb); '{}' is a scene file, which has one camera",
                        p.display()
                    );
                }
                whitted::scene::load_with_limits(p, &limits)?
            };
            for w in &loaded.warnings {
                eprintln!("warning: {}", whitted::scene::escape_controls(w));
            }
            for n in &loaded.notes {
                eprintln!("note: {}", whitted::scene::escape_controls(n));
            }
            let name = p
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "scene".into());
            (loaded.scene, name, loaded.origin)
        }
    };
    overrides.apply(&mut scene);
    scene
        .validate_with(&limits)
        .context("the scene with the command-line settings is not valid")?;
    Ok(Loaded {
        scene,
        load_time: t0.elapsed(),
        name,
        origin,
    })
}

/// Whether `path` names a model file (rendered without a scene file) by its extension.
fn is_model(path: &std::path::Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| ["gltf", "glb", "obj"].contains(&e.to_ascii_lowercase().as_str()))
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Render(args) => crate::render::run(args),
        Command::Merge(args) => crate::merge::run(args),
        Command::Info { scene, overrides } => crate::info::run(scene.as_deref(), &overrides),
        Command::Tradeoff(args) => crate::tradeoff::run(args),
        Command::Compare(args) => crate::compare::run(args),
        Command::Bench(args) => crate::bench::run(args),
        Command::ExportDirect(args) => crate::export::run(args),
        Command::PeerWorker(args) => crate::export::worker(args),
    }
}
