//! Backend comparison benchmarks (issue 7): the measuring engine behind `whitted bench`.
//!
//! For each scene, every configuration ([`Config`]: Embree at each build quality with and
//! without `robust`, obvhs BVH2 / CWBVH at several presets, and raw Embree as the ceiling) is
//! built, then the same three ray sets ([`RaySet`]: coherent camera rays, incoherent
//! diffuse-bounce rays, shadow rays) are pushed through it with single-ray and batched calls,
//! on one thread and on all threads. Finally each configuration renders the scene's own
//! Whitted frame. Everything is *interleaved*: each repetition visits every configuration once
//! (in a rotated order), so that machine drift and a noisy neighbour hit them all alike, and
//! the figure reported is the median over repetitions.
//!
//! The ray sets are generated once per scene and shared by every configuration, chunked into
//! [`CHUNK`]-ray pieces that the threads take in turn; the raw-Embree path gets the same
//! chunks converted to Embree's own layout beforehand ([`whitted::embree::raw`]).
//!
//! [`report`] turns the results into markdown and CSV, [`plot`] into SVG charts.

pub mod plot;
pub mod report;

use crate::machine::{cpu_model, default_threads};
use crate::stats::median;
use glam::Vec3;
use rayon::prelude::*;
use std::time::{Duration, Instant};
use whitted::accel::{
    self, AccelError, Backend, EmbreeOptions, EmbreeQuality, Intersector, ObvhsPreset,
};
use whitted::embree::raw::{RawRays, RawScene, RawTally};
use whitted::mesh::procedural::{scattered_spheres, SplitMix64};
use whitted::ray::{Coherence, Hit, Ray};
use whitted::render::{render, RenderError, RenderOptions};
use whitted::scene::{Attenuation, Camera, Material, Mesh, PointLight, RenderSettings, Scene};
use whitted::shading::offset_ray_origin;

/// Rays per piece of work handed to a thread (a multiple of 16, so Embree's packets stay whole
/// and keep the 4×4 pixel blocks of camera rays together).
pub const CHUNK: usize = 4096;

/// One intersector configuration under test.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Config {
    /// Embree through the safe wrapper (`accel::embree`).
    Embree {
        /// Build quality.
        quality: EmbreeQuality,
        /// `RTC_SCENE_FLAG_ROBUST`.
        robust: bool,
    },
    /// Embree through raw `sys` calls: the ceiling for the wrapper.
    RawEmbree {
        /// Build quality.
        quality: EmbreeQuality,
        /// `RTC_SCENE_FLAG_ROBUST`.
        robust: bool,
    },
    /// An obvhs tree (`accel::obvhs`).
    Obvhs {
        /// CWBVH (true) or BVH2 (false).
        wide: bool,
        /// Build preset.
        preset: ObvhsPreset,
    },
}

impl Config {
    /// The label used in tables, CSV and on the command line, e.g. `embree-medium-robust`,
    /// `raw-embree-medium`, `obvhs-cwbvh-fast`.
    pub fn label(&self) -> String {
        match *self {
            Self::Embree { quality, robust } => format!(
                "embree-{}{}",
                quality.name(),
                if robust { "-robust" } else { "" }
            ),
            Self::RawEmbree { quality, robust } => format!(
                "raw-embree-{}{}",
                quality.name(),
                if robust { "-robust" } else { "" }
            ),
            Self::Obvhs { wide, preset } => format!(
                "obvhs-{}-{}",
                if wide { "cwbvh" } else { "bvh2" },
                preset.name()
            ),
        }
    }

    /// Parses a [`label`](Self::label).
    pub fn parse(s: &str) -> Result<Self, String> {
        let all = Self::every();
        all.iter().copied().find(|c| c.label() == s).ok_or_else(|| {
            format!(
                "unknown benchmark configuration '{s}'; expected one of: {}",
                all.iter().map(Config::label).collect::<Vec<_>>().join(", ")
            )
        })
    }

    /// Every configuration the harness knows.
    pub fn every() -> Vec<Config> {
        let mut v = Vec::new();
        for raw in [false, true] {
            for robust in [false, true] {
                for quality in EmbreeQuality::ALL {
                    v.push(if raw {
                        Self::RawEmbree { quality, robust }
                    } else {
                        Self::Embree { quality, robust }
                    });
                }
            }
        }
        for wide in [false, true] {
            for preset in ObvhsPreset::ALL {
                v.push(Self::Obvhs { wide, preset });
            }
        }
        v
    }

    /// What `whitted bench` measures on the named scenes by default: Embree at every quality
    /// with and without robust, raw Embree (medium, the default build) as the ceiling, and
    /// obvhs BVH2 and CWBVH at the fast, medium and slow presets.
    pub fn default_set() -> Vec<Config> {
        let mut v = Vec::new();
        for robust in [false, true] {
            for quality in EmbreeQuality::ALL {
                v.push(Self::Embree { quality, robust });
            }
        }
        v.push(Self::RawEmbree {
            quality: EmbreeQuality::Medium,
            robust: false,
        });
        for wide in [false, true] {
            for preset in [ObvhsPreset::Fast, ObvhsPreset::Medium, ObvhsPreset::Slow] {
                v.push(Self::Obvhs { wide, preset });
            }
        }
        v
    }

    /// The default set for the procedural scaling series (fewer, to keep 4M-triangle builds
    /// affordable): Embree low / medium / high, raw Embree medium, obvhs BVH2 and CWBVH
    /// medium, CWBVH fast.
    pub fn series_set() -> Vec<Config> {
        vec![
            Self::Embree {
                quality: EmbreeQuality::Low,
                robust: false,
            },
            Self::Embree {
                quality: EmbreeQuality::Medium,
                robust: false,
            },
            Self::Embree {
                quality: EmbreeQuality::High,
                robust: false,
            },
            Self::RawEmbree {
                quality: EmbreeQuality::Medium,
                robust: false,
            },
            Self::Obvhs {
                wide: false,
                preset: ObvhsPreset::Medium,
            },
            Self::Obvhs {
                wide: true,
                preset: ObvhsPreset::Fast,
            },
            Self::Obvhs {
                wide: true,
                preset: ObvhsPreset::Medium,
            },
        ]
    }

    /// The backend to build through `accel::build` (`None` for raw Embree).
    pub fn backend(&self) -> Option<Backend> {
        match *self {
            Self::Embree { quality, robust } => {
                Some(Backend::embree(EmbreeOptions { quality, robust }))
            }
            Self::RawEmbree { .. } => None,
            Self::Obvhs { wide, preset } => Some(Backend::obvhs(wide, preset)),
        }
    }

    /// Whether single-ray calls are measured besides batches (Embree only: obvhs's batch is
    /// a loop over single rays, so the two are the same code).
    pub fn has_single_mode(&self) -> bool {
        !matches!(self, Self::Obvhs { .. })
    }

    /// Whether this is one of the Embree configurations (wrapper or raw).
    pub fn is_embree(&self) -> bool {
        !matches!(self, Self::Obvhs { .. })
    }
}

impl std::fmt::Display for Config {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.label())
    }
}

/// The three ray sets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Workload {
    /// Camera rays at pixel centres in 4×4 pixel blocks, closest hit, coherent hint.
    Camera,
    /// Cosine-distributed bounce rays from the camera hits, closest hit, incoherent hint.
    Incoherent,
    /// Rays from the camera hits to the scene's first light, occlusion, incoherent hint.
    Shadow,
}

impl Workload {
    /// All three, in report order.
    pub const ALL: [Workload; 3] = [Self::Camera, Self::Incoherent, Self::Shadow];

    /// Short name for tables and CSV.
    pub fn name(self) -> &'static str {
        match self {
            Self::Camera => "camera",
            Self::Incoherent => "incoherent",
            Self::Shadow => "shadow",
        }
    }

    fn coherence(self) -> Coherence {
        match self {
            Self::Camera => Coherence::Coherent,
            _ => Coherence::Incoherent,
        }
    }
}

/// Single-ray calls or batched calls.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Mode {
    /// One `intersect` / `occluded` call per ray (raw: `rtcIntersect1` / `rtcOccluded1`).
    Single,
    /// `intersect_batch` / `occluded_batch` per chunk (Embree: 16-wide packets; raw:
    /// `rtcIntersect16` / `rtcOccluded16`).
    Batch,
}

impl Mode {
    /// Short name for tables and CSV.
    pub fn name(self) -> &'static str {
        match self {
            Self::Single => "single",
            Self::Batch => "batch",
        }
    }
}

/// The rays of one scene, chunked for the threads.
pub struct RaySet {
    /// Camera-ray image size.
    pub width: u32,
    /// Camera-ray image size.
    pub height: u32,
    chunks: [Vec<Vec<Ray>>; 3],
    raw: Option<[Vec<RawRays>; 3]>,
}

impl RaySet {
    /// The chunks of one workload.
    fn of(&self, w: Workload) -> &[Vec<Ray>] {
        &self.chunks[w as usize]
    }

    /// How many rays a workload has.
    pub fn count(&self, w: Workload) -> usize {
        self.of(w).iter().map(Vec::len).sum()
    }

    /// All rays of a workload, in order.
    pub fn rays(&self, w: Workload) -> Vec<Ray> {
        self.of(w).concat()
    }
}

/// A unit vector around `n` with cosine-weighted density.
fn cosine_direction(n: Vec3, rng: &mut SplitMix64) -> Vec3 {
    let (u1, u2) = (rng.next_f32(), rng.next_f32());
    let r = u1.sqrt();
    let phi = std::f32::consts::TAU * u2;
    let (t, b) = n.any_orthonormal_pair();
    (t * (r * phi.cos()) + b * (r * phi.sin()) + n * (1.0 - u1).max(0.0).sqrt()).normalize()
}

/// The image size scaled down (aspect kept, at least 4×4) to at most `max_pixels`.
fn scaled_size(width: u32, height: u32, max_pixels: usize) -> (u32, u32) {
    let s = (max_pixels as f64 / (width as f64 * height as f64))
        .sqrt()
        .min(1.0);
    (
        ((width as f64 * s).round() as u32).max(4),
        ((height as f64 * s).round() as u32).max(4),
    )
}

/// The render size of `scene`: its image scaled down to at most `max_pixels`, or its own
/// size for 0.
fn render_size(scene: &Scene, max_pixels: usize) -> (u32, u32) {
    let c = &scene.camera;
    if max_pixels == 0 {
        (c.width, c.height)
    } else {
        scaled_size(c.width, c.height, max_pixels)
    }
}

/// `scene` with its image scaled down to at most `max_pixels`; borrowed unchanged for 0 (the
/// scene's own resolution, the default), so that no mesh is copied.
fn scaled(scene: &Scene, max_pixels: usize) -> std::borrow::Cow<'_, Scene> {
    if max_pixels == 0 {
        return std::borrow::Cow::Borrowed(scene);
    }
    let mut s = scene.clone();
    (s.camera.width, s.camera.height) = render_size(scene, max_pixels);
    std::borrow::Cow::Owned(s)
}

/// Generates the three ray sets of `scene`: camera rays through the pixel centres of the
/// scene's camera scaled down to at most `max_camera_rays` pixels (aspect kept), in 4×4 pixel
/// blocks; and from every camera hit (found with `reference`), one cosine-distributed bounce
/// ray and one shadow ray to the first light (or, without lights, to a point above the scene).
/// The same seed gives the same rays.
pub fn make_rays(
    scene: &Scene,
    max_camera_rays: usize,
    reference: &dyn Intersector,
    seed: u64,
    with_raw: bool,
) -> Option<RaySet> {
    let cam = &scene.camera;
    let (width, height) = scaled_size(cam.width, cam.height, max_camera_rays);
    let frame = Camera {
        width,
        height,
        ..*cam
    }
    .frame()?;
    let mut camera = Vec::with_capacity((width * height) as usize);
    for by in (0..height).step_by(4) {
        for bx in (0..width).step_by(4) {
            for y in by..(by + 4).min(height) {
                for x in bx..(bx + 4).min(width) {
                    camera.push(frame.ray(x as f32 + 0.5, y as f32 + 0.5));
                }
            }
        }
    }
    let mut hits = vec![None; camera.len()];
    reference.intersect_batch(&camera, &mut hits, Coherence::Coherent);
    let bounds = scene.bounds();
    let light = scene.lights.first().map(|l| l.position).unwrap_or_else(|| {
        let (lo, hi) = bounds.unwrap_or((Vec3::ZERO, Vec3::ONE));
        (lo + hi) * 0.5 + Vec3::Y * (hi - lo).length()
    });
    let mut rng = SplitMix64(seed);
    let scene_scale = bounds.map_or(0.0, |(lo, hi)| lo.abs().max(hi.abs()).max_element());
    let (mut incoherent, mut shadow) = (Vec::new(), Vec::new());
    for (r, h) in camera.iter().zip(&hits) {
        let Some(h) = h else { continue };
        let n = if h.normal.dot(r.dir) > 0.0 {
            -h.normal
        } else {
            h.normal
        };
        // The hit triangle's vertices are not at hand here: the scene's extent bounds them.
        let o = offset_ray_origin(r.at(h.t), n, scene_scale);
        incoherent.push(Ray::new(o, cosine_direction(n, &mut rng)));
        shadow.push(Ray::shadow_to(o, light));
    }
    let chunk = |v: Vec<Ray>| -> Vec<Vec<Ray>> { v.chunks(CHUNK).map(<[Ray]>::to_vec).collect() };
    let chunks = [chunk(camera), chunk(incoherent), chunk(shadow)];
    let raw = with_raw.then(|| {
        chunks
            .each_ref()
            .map(|c| c.iter().map(|c| RawRays::new(c)).collect())
    });
    Some(RaySet {
        width,
        height,
        chunks,
        raw,
    })
}

/// Errors that stop a benchmark.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BenchError {
    /// A backend failed to build.
    #[error("building {config} for {scene}: {source}")]
    Build {
        /// The configuration.
        config: String,
        /// The scene.
        scene: String,
        /// Why.
        source: AccelError,
    },
    /// Raw Embree failed to build.
    #[error("building raw Embree for {scene}: {source}")]
    RawBuild {
        /// The scene.
        scene: String,
        /// Why.
        source: whitted::embree::Error,
    },
    /// A render failed.
    #[error("rendering {scene} with {config}: {source}")]
    Render {
        /// The configuration.
        config: String,
        /// The scene.
        scene: String,
        /// Why.
        source: RenderError,
    },
    /// A thread pool could not be made.
    #[error("could not start a pool of {threads} threads: {reason}")]
    Threads {
        /// Requested size.
        threads: usize,
        /// Why.
        reason: String,
    },
    /// The scene's camera is degenerate.
    #[error("the camera of {scene} is degenerate")]
    Camera {
        /// The scene.
        scene: String,
    },
    /// An option is out of range.
    #[error("invalid benchmark option: {0}")]
    Option(String),
    /// Writing a plot failed.
    #[error("writing plot {path}: {reason}")]
    Plot {
        /// The file.
        path: String,
        /// Why.
        reason: String,
    },
}

/// What to measure and how often.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// Configurations for the named scenes.
    pub configs: Vec<Config>,
    /// Configurations for the procedural series.
    pub series_configs: Vec<Config>,
    /// Thread counts to measure ray throughput with (e.g. `[1, 2]`).
    pub threads: Vec<usize>,
    /// Interleaved repetitions of every throughput figure (median reported).
    pub reps: usize,
    /// Interleaved repetitions of every build (median reported).
    pub build_reps: usize,
    /// Interleaved repetitions of every render (median reported); 0 renders nothing.
    pub render_reps: usize,
    /// Configurations that render the scene (on all threads); raw Embree cannot render.
    pub render_configs: Vec<Config>,
    /// Of those, the ones that also render on one thread.
    pub render_single_thread: Vec<Config>,
    /// Renders are scaled down (aspect kept) to at most this many pixels, 0 for the scene's
    /// own resolution (the default: the frame a user renders); depth, spp and effects are
    /// always the scene's.
    pub render_max_pixels: usize,
    /// Camera rays per scene at most (the scene's image is scaled down to fit).
    pub max_camera_rays: usize,
    /// Camera rays per size of the procedural series.
    pub series_camera_rays: usize,
    /// A timed sample repeats its pass until at least this long, then divides.
    pub min_sample: Duration,
    /// Seed for the bounce directions and the procedural scenes.
    pub seed: u64,
}

impl Default for BenchOptions {
    fn default() -> Self {
        Self {
            configs: Config::default_set(),
            series_configs: Config::series_set(),
            threads: vec![1, default_threads()],
            reps: 3,
            build_reps: 3,
            render_reps: 3,
            render_configs: vec![
                Config::Embree {
                    quality: EmbreeQuality::Low,
                    robust: false,
                },
                Config::Embree {
                    quality: EmbreeQuality::Medium,
                    robust: false,
                },
                Config::Embree {
                    quality: EmbreeQuality::High,
                    robust: false,
                },
                Config::Embree {
                    quality: EmbreeQuality::Medium,
                    robust: true,
                },
                Config::Obvhs {
                    wide: false,
                    preset: ObvhsPreset::Medium,
                },
                Config::Obvhs {
                    wide: true,
                    preset: ObvhsPreset::Medium,
                },
            ],
            render_single_thread: vec![
                Config::Embree {
                    quality: EmbreeQuality::Medium,
                    robust: false,
                },
                Config::Obvhs {
                    wide: true,
                    preset: ObvhsPreset::Medium,
                },
            ],
            render_max_pixels: 0,
            max_camera_rays: 256 * 512,
            series_camera_rays: 256 * 256,
            min_sample: Duration::from_millis(30),
            seed: 7,
        }
    }
}

/// A build figure.
#[derive(Clone, Debug, PartialEq)]
pub struct BuildResult {
    /// The configuration.
    pub config: Config,
    /// Median wall-clock time of the build (from meshes to a queryable structure).
    pub build_time: Duration,
    /// Bytes of the structure as the backend reports them (0 for raw Embree, which has no
    /// memory monitor; its structure is the wrapper's).
    pub memory_bytes: usize,
    /// How many builds the median is over.
    pub reps: usize,
}

/// A ray-throughput figure.
#[derive(Clone, Debug, PartialEq)]
pub struct ThroughputResult {
    /// The configuration.
    pub config: Config,
    /// Which rays.
    pub workload: Workload,
    /// Single or batched calls.
    pub mode: Mode,
    /// Threads.
    pub threads: usize,
    /// Rays per pass.
    pub rays: usize,
    /// Median seconds per pass.
    pub seconds: f64,
    /// Every sample, seconds per pass.
    pub samples: Vec<f64>,
    /// Hits (or occluded rays) in one pass: a cross-check between backends.
    pub hits: u64,
}

impl ThroughputResult {
    /// Millions of rays per second.
    pub fn mrays(&self) -> f64 {
        self.rays as f64 / self.seconds.max(1e-12) / 1e6
    }

    /// Nanoseconds per ray per thread (the per-ray cost).
    pub fn ns_per_ray(&self) -> f64 {
        self.seconds * 1e9 * self.threads as f64 / self.rays.max(1) as f64
    }
}

/// An end-to-end render figure.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderResult {
    /// The configuration.
    pub config: Config,
    /// Threads.
    pub threads: usize,
    /// Median render time (wall clock).
    pub render_time: Duration,
    /// Rays traced per render.
    pub rays: u64,
    /// Share of tile time (summed over threads) spent inside intersector calls, from the
    /// median render.
    pub trace_share: f64,
    /// How many renders the median is over.
    pub reps: usize,
}

impl RenderResult {
    /// Millions of rays per second of wall clock.
    pub fn mrays(&self) -> f64 {
        self.rays as f64 / self.render_time.as_secs_f64().max(1e-12) / 1e6
    }
}

/// The wrapper's throughput over raw Embree's on the same rays, from back-to-back pairs of
/// passes (in alternating order), so that drift on a shared machine cancels within each pair.
#[derive(Clone, Debug, PartialEq)]
pub struct PairedRatio {
    /// The wrapper configuration.
    pub wrapper: Config,
    /// Its raw counterpart (same quality and flags).
    pub raw: Config,
    /// Which rays.
    pub workload: Workload,
    /// Single or batched calls on both sides.
    pub mode: Mode,
    /// Threads.
    pub threads: usize,
    /// Median over pairs of `t_raw / t_wrapper` (1 is no overhead, 0.97 is 3% slower).
    pub median: f64,
    /// First and third quartiles of the per-pair ratios.
    pub quartiles: (f64, f64),
    /// How many pairs.
    pub pairs: usize,
}

/// Everything measured on one scene.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneResult {
    /// Its name.
    pub name: String,
    /// Triangles over all meshes.
    pub triangles: usize,
    /// Camera-ray image size.
    pub ray_image: (u32, u32),
    /// The scene's own render size and samples per pixel.
    pub render_image: (u32, u32, u32),
    /// Builds, one per configuration.
    pub builds: Vec<BuildResult>,
    /// Throughput, per configuration, workload, mode and thread count.
    pub throughput: Vec<ThroughputResult>,
    /// Renders (empty when rendering was off).
    pub renders: Vec<RenderResult>,
    /// Wrapper-over-raw ratios from paired passes (empty without a raw configuration).
    pub paired: Vec<PairedRatio>,
}

impl SceneResult {
    /// The throughput figure for a combination, if measured.
    pub fn find(
        &self,
        config: Config,
        workload: Workload,
        mode: Mode,
        threads: usize,
    ) -> Option<&ThroughputResult> {
        self.throughput.iter().find(|t| {
            t.config == config && t.workload == workload && t.mode == mode && t.threads == threads
        })
    }

    /// The build figure of a configuration.
    pub fn build(&self, config: Config) -> Option<&BuildResult> {
        self.builds.iter().find(|b| b.config == config)
    }

    /// The paired wrapper/raw ratio for a wrapper configuration, if measured.
    pub fn paired(
        &self,
        wrapper: Config,
        workload: Workload,
        mode: Mode,
        threads: usize,
    ) -> Option<&PairedRatio> {
        self.paired.iter().find(|p| {
            p.wrapper == wrapper && p.workload == workload && p.mode == mode && p.threads == threads
        })
    }

    /// The render figure of a configuration at a thread count.
    pub fn render(&self, config: Config, threads: usize) -> Option<&RenderResult> {
        self.renders
            .iter()
            .find(|r| r.config == config && r.threads == threads)
    }
}

enum Target {
    Wrapped(Box<dyn Intersector>),
    Raw(RawScene),
}

fn build_target(config: Config, scene: &Scene, name: &str) -> Result<Target, BenchError> {
    let geoms = scene.geometries();
    match config {
        Config::RawEmbree { quality, robust } => RawScene::build(&geoms, quality, robust)
            .map(Target::Raw)
            .map_err(|source| BenchError::RawBuild {
                scene: name.into(),
                source,
            }),
        _ => {
            let backend = config.backend().expect("a wrapped backend");
            accel::build(backend, &geoms)
                .map(Target::Wrapped)
                .map_err(|source| BenchError::Build {
                    config: config.label(),
                    scene: name.into(),
                    source,
                })
        }
    }
}

/// Output buffers, one per chunk, reused across passes.
struct Outputs {
    hits: Vec<Vec<Option<Hit>>>,
    occluded: Vec<Vec<bool>>,
}

impl Outputs {
    fn new(set: &RaySet, w: Workload) -> Self {
        let lens: Vec<usize> = set.of(w).iter().map(Vec::len).collect();
        Self {
            hits: lens.iter().map(|&n| vec![None; n]).collect(),
            occluded: lens.iter().map(|&n| vec![false; n]).collect(),
        }
    }
}

/// One pass of a workload through a target on the current rayon pool; returns the hit count.
fn pass(target: &Target, set: &RaySet, w: Workload, mode: Mode, out: &mut Outputs) -> u64 {
    let c = w.coherence();
    match target {
        Target::Wrapped(accel) => {
            let accel = accel.as_ref();
            if w == Workload::Shadow {
                set.of(w)
                    .par_iter()
                    .zip(out.occluded.par_iter_mut())
                    .map(|(rays, out)| {
                        match mode {
                            Mode::Batch => accel.occluded_batch(rays, out, c),
                            Mode::Single => {
                                for (r, o) in rays.iter().zip(out.iter_mut()) {
                                    *o = accel.occluded(r);
                                }
                            }
                        }
                        out.iter().filter(|&&b| b).count() as u64
                    })
                    .sum()
            } else {
                set.of(w)
                    .par_iter()
                    .zip(out.hits.par_iter_mut())
                    .map(|(rays, out)| {
                        match mode {
                            Mode::Batch => accel.intersect_batch(rays, out, c),
                            Mode::Single => {
                                for (r, o) in rays.iter().zip(out.iter_mut()) {
                                    *o = accel.intersect(r);
                                }
                            }
                        }
                        out.iter().flatten().count() as u64
                    })
                    .sum()
            }
        }
        Target::Raw(raw) => {
            let chunks = &set.raw.as_ref().expect("raw rays were made")[w as usize];
            chunks
                .par_iter()
                .map(|rays| match (w, mode) {
                    (Workload::Shadow, Mode::Single) => raw.occluded1(rays),
                    (Workload::Shadow, Mode::Batch) => raw.occluded16(rays, c),
                    (_, Mode::Single) => raw.intersect1(rays),
                    (_, Mode::Batch) => raw.intersect16(rays, c),
                })
                .reduce(RawTally::default, |mut a, b| {
                    a.add(b);
                    a
                })
                .hits
        }
    }
}

/// A sample: passes repeated until `min` has elapsed; seconds per pass, and the hit count.
fn sample(
    target: &Target,
    set: &RaySet,
    w: Workload,
    mode: Mode,
    out: &mut Outputs,
    min: Duration,
) -> (f64, u64) {
    let start = Instant::now();
    let mut passes = 0u32;
    let mut hits;
    loop {
        hits = pass(target, set, w, mode, out);
        passes += 1;
        if start.elapsed() >= min {
            break;
        }
    }
    (start.elapsed().as_secs_f64() / passes as f64, hits)
}

fn pools(threads: &[usize]) -> Result<Vec<(usize, rayon::ThreadPool)>, BenchError> {
    threads
        .iter()
        .map(|&n| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map(|p| (n, p))
                .map_err(|e| BenchError::Threads {
                    threads: n,
                    reason: e.to_string(),
                })
        })
        .collect()
}

/// `items` rotated left by `k`: each repetition starts with a different configuration.
fn rotated<T: Copy>(items: &[T], k: usize) -> Vec<T> {
    let mut v = items.to_vec();
    if !v.is_empty() {
        let n = v.len();
        v.rotate_left(k % n);
    }
    v
}

/// Measures one scene: builds, throughput, and (when `render_reps > 0`) renders. `log` gets
/// one line per stage.
pub fn run_scene(
    name: &str,
    scene: &Scene,
    configs: &[Config],
    opts: &BenchOptions,
    max_camera_rays: usize,
    log: &dyn Fn(&str),
) -> Result<SceneResult, BenchError> {
    if opts.reps == 0 || opts.build_reps == 0 || opts.threads.contains(&0) {
        return Err(BenchError::Option(
            "reps, build reps and thread counts must be at least 1".into(),
        ));
    }
    let pools = pools(&opts.threads)?;

    // Builds, interleaved; the last build of each configuration is the one measured.
    let mut targets: Vec<Option<Target>> = configs.iter().map(|_| None).collect();
    let mut build_samples: Vec<Vec<f64>> = vec![Vec::new(); configs.len()];
    for rep in 0..opts.build_reps {
        for i in rotated(&(0..configs.len()).collect::<Vec<_>>(), rep) {
            targets[i] = None; // drop the previous build first: one structure alive per config
            let t0 = Instant::now();
            let t = build_target(configs[i], scene, name)?;
            build_samples[i].push(t0.elapsed().as_secs_f64());
            targets[i] = Some(t);
        }
    }
    let targets: Vec<Target> = targets.into_iter().map(|t| t.expect("built")).collect();
    let builds: Vec<BuildResult> = configs
        .iter()
        .zip(&targets)
        .zip(&build_samples)
        .map(|((&config, t), s)| BuildResult {
            config,
            build_time: Duration::from_secs_f64(median(s)),
            memory_bytes: match t {
                Target::Wrapped(a) => a.stats().memory_bytes,
                Target::Raw(_) => 0,
            },
            reps: s.len(),
        })
        .collect();
    log(&format!(
        "{name}: {} triangles, built {} configurations x{}",
        scene.triangle_count(),
        configs.len(),
        opts.build_reps
    ));

    // The reference for ray generation: an Embree wrapper build if there is one, else any.
    let reference_owned;
    let reference: &dyn Intersector = match targets.iter().find_map(|t| match t {
        Target::Wrapped(a) => Some(a.as_ref()),
        Target::Raw(_) => None,
    }) {
        Some(a) => a,
        None => {
            reference_owned =
                accel::build(Backend::default(), &scene.geometries()).map_err(|source| {
                    BenchError::Build {
                        config: "embree (ray generation)".into(),
                        scene: name.into(),
                        source,
                    }
                })?;
            reference_owned.as_ref()
        }
    };
    let with_raw = configs
        .iter()
        .any(|c| matches!(c, Config::RawEmbree { .. }));
    let set = make_rays(scene, max_camera_rays, reference, opts.seed, with_raw)
        .ok_or_else(|| BenchError::Camera { scene: name.into() })?;
    log(&format!(
        "{name}: {} camera, {} bounce, {} shadow rays ({}x{})",
        set.count(Workload::Camera),
        set.count(Workload::Incoherent),
        set.count(Workload::Shadow),
        set.width,
        set.height
    ));

    // The cases, and one output buffer set per workload.
    let mut cases = Vec::new();
    for (ci, c) in configs.iter().enumerate() {
        for w in Workload::ALL {
            for mode in [Mode::Single, Mode::Batch] {
                if mode == Mode::Single && !c.has_single_mode() {
                    continue;
                }
                cases.push((ci, w, mode));
            }
        }
    }
    let mut outs: Vec<Outputs> = Workload::ALL
        .iter()
        .map(|&w| Outputs::new(&set, w))
        .collect();
    let mut samples: Vec<Vec<Vec<f64>>> = vec![vec![Vec::new(); cases.len()]; pools.len()];
    let mut hit_counts = vec![vec![0u64; cases.len()]; pools.len()];

    // One untimed warm-up pass of every case on the largest pool (caches, page faults, lazy
    // initialisation inside the backends).
    if let Some((_, pool)) = pools.iter().max_by_key(|(n, _)| *n) {
        pool.install(|| {
            for &(ci, w, mode) in &cases {
                pass(&targets[ci], &set, w, mode, &mut outs[w as usize]);
            }
        });
    }
    let case_ids: Vec<usize> = (0..cases.len()).collect();
    for rep in 0..opts.reps {
        for (pi, (_, pool)) in pools.iter().enumerate() {
            pool.install(|| {
                for k in rotated(&case_ids, rep * 7) {
                    let (ci, w, mode) = cases[k];
                    let (s, h) = sample(
                        &targets[ci],
                        &set,
                        w,
                        mode,
                        &mut outs[w as usize],
                        opts.min_sample,
                    );
                    samples[pi][k].push(s);
                    hit_counts[pi][k] = h;
                }
            });
        }
        log(&format!("{name}: throughput rep {}/{}", rep + 1, opts.reps));
    }
    let mut throughput = Vec::new();
    for (pi, (threads, _)) in pools.iter().enumerate() {
        for (k, &(ci, w, mode)) in cases.iter().enumerate() {
            throughput.push(ThroughputResult {
                config: configs[ci],
                workload: w,
                mode,
                threads: *threads,
                rays: set.count(w),
                seconds: median(&samples[pi][k]),
                samples: samples[pi][k].clone(),
                hits: hit_counts[pi][k],
            });
        }
    }

    // Wrapper against raw Embree, paired: for each case, back-to-back passes of the two in
    // alternating order; the per-pair ratio is insensitive to drift slower than a pass.
    let mut paired = Vec::new();
    let pairs = (opts.reps * 5).max(1);
    for (wi, w_cfg) in configs.iter().enumerate() {
        let Config::Embree { quality, robust } = *w_cfg else {
            continue;
        };
        let raw_cfg = Config::RawEmbree { quality, robust };
        let Some(ri) = configs.iter().position(|c| *c == raw_cfg) else {
            continue;
        };
        for (threads, pool) in &pools {
            for w in Workload::ALL {
                for mode in [Mode::Batch, Mode::Single] {
                    let mut ratios = Vec::with_capacity(pairs);
                    pool.install(|| {
                        let out = &mut outs[w as usize];
                        let min = opts.min_sample / 3;
                        for k in 0..pairs {
                            let (tw, tr) = if k % 2 == 0 {
                                let a = sample(&targets[wi], &set, w, mode, out, min).0;
                                (a, sample(&targets[ri], &set, w, mode, out, min).0)
                            } else {
                                let b = sample(&targets[ri], &set, w, mode, out, min).0;
                                (sample(&targets[wi], &set, w, mode, out, min).0, b)
                            };
                            ratios.push(tr / tw);
                        }
                    });
                    ratios.sort_by(f64::total_cmp);
                    let q = |f: f64| ratios[((ratios.len() - 1) as f64 * f).round() as usize];
                    paired.push(PairedRatio {
                        wrapper: *w_cfg,
                        raw: raw_cfg,
                        workload: w,
                        mode,
                        threads: *threads,
                        median: median(&ratios),
                        quartiles: (q(0.25), q(0.75)),
                        pairs: ratios.len(),
                    });
                }
            }
        }
        log(&format!(
            "{name}: paired {w_cfg} / {raw_cfg}, {pairs} pairs per case"
        ));
    }

    // Renders of the scene's own Whitted frame, interleaved.
    let mut renders = Vec::new();
    if opts.render_reps > 0 {
        let all = default_threads();
        let mut rcases = Vec::new();
        for (ci, c) in configs.iter().enumerate() {
            if matches!(c, Config::RawEmbree { .. }) || !opts.render_configs.contains(c) {
                continue;
            }
            rcases.push((ci, all));
            if all != 1 && opts.render_single_thread.contains(c) {
                rcases.push((ci, 1));
            }
        }
        let mut rs: Vec<Vec<(f64, f64, u64)>> = vec![Vec::new(); rcases.len()];
        let render_scene = scaled(scene, opts.render_max_pixels);
        let ids: Vec<usize> = (0..rcases.len()).collect();
        for rep in 0..opts.render_reps {
            for k in rotated(&ids, rep * 3) {
                let (ci, threads) = rcases[k];
                let Target::Wrapped(accel) = &targets[ci] else {
                    continue;
                };
                let out = render(
                    &render_scene,
                    accel.as_ref(),
                    &RenderOptions {
                        threads: Some(threads),
                        ..Default::default()
                    },
                )
                .map_err(|source| BenchError::Render {
                    config: configs[ci].label(),
                    scene: name.into(),
                    source,
                })?;
                let share = out.trace_time.as_secs_f64() / out.tile_time.as_secs_f64().max(1e-12);
                rs[k].push((out.render_time.as_secs_f64(), share, out.counts.total()));
            }
            log(&format!(
                "{name}: render rep {}/{}",
                rep + 1,
                opts.render_reps
            ));
        }
        for (k, &(ci, threads)) in rcases.iter().enumerate() {
            let mut v = rs[k].clone();
            v.sort_by(|a, b| a.0.total_cmp(&b.0));
            let Some(&(t, share, rays)) = v.get(v.len() / 2) else {
                continue;
            };
            renders.push(RenderResult {
                config: configs[ci],
                threads,
                render_time: Duration::from_secs_f64(t),
                rays,
                trace_share: share,
                reps: v.len(),
            });
        }
    }

    Ok(SceneResult {
        name: name.into(),
        triangles: scene.triangle_count(),
        ray_image: (set.width, set.height),
        render_image: {
            let (w, h) = render_size(scene, opts.render_max_pixels);
            (w, h, scene.render.spp.max(1))
        },
        builds,
        throughput,
        renders,
        paired,
    })
}

/// Subdivision level of the series' spheres (1280 triangles each).
const SERIES_LEVEL: u32 = 3;

/// The procedural scene of about `target_triangles` triangles: icospheres of 1280 triangles
/// scattered in `[-1, 1]³` (`procedural::scattered_spheres`), seen from the front, one point
/// light with shadows, matte material, one sample per pixel, no bounces.
pub fn series_scene(target_triangles: usize, seed: u64) -> Scene {
    let per = 20 * 4usize.pow(SERIES_LEVEL);
    let count = (target_triangles as f64 / per as f64).round().max(1.0) as u32;
    let mesh = scattered_spheres(count, SERIES_LEVEL, seed);
    Scene {
        camera: Camera {
            position: Vec3::new(0.0, 0.4, 3.6),
            look_at: Vec3::ZERO,
            up: Vec3::Y,
            fov_y_degrees: 45.0,
            width: 512,
            height: 512,
        },
        ambient: Vec3::ZERO,
        lights: vec![PointLight {
            name: "key".into(),
            position: Vec3::new(2.0, 3.0, 3.0),
            intensity: Vec3::splat(10.0),
            attenuation: Attenuation::INVERSE_SQUARE,
            shadows: true,
        }],
        materials: vec![Material::default()],
        meshes: vec![Mesh {
            name: format!("spheres-{count}"),
            positions: mesh.positions,
            normals: None,
            triangles: mesh.triangles,
            material: 0,
        }],
        render: RenderSettings {
            spp: 1,
            max_depth: 0,
            ..Default::default()
        },
    }
}

/// Runs the procedural series: one [`SceneResult`] per size, throughput and builds only (no
/// renders), with `opts.series_configs`.
pub fn run_series(
    sizes: &[usize],
    opts: &BenchOptions,
    log: &dyn Fn(&str),
) -> Result<Vec<SceneResult>, BenchError> {
    let series_opts = BenchOptions {
        render_reps: 0,
        ..opts.clone()
    };
    sizes
        .iter()
        .map(|&n| {
            let scene = series_scene(n, opts.seed);
            let name = format!("spheres-{}", scene.triangle_count());
            run_scene(
                &name,
                &scene,
                &opts.series_configs,
                &series_opts,
                opts.series_camera_rays,
                log,
            )
        })
        .collect()
}

/// Facts about the machine and the libraries, for the report.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Environment {
    /// CPU model name.
    pub cpu: String,
    /// Hardware threads.
    pub threads: usize,
    /// Embree library version and ISA.
    pub embree: String,
    /// whitted's version (and commit, when the caller knows it).
    pub whitted: String,
    /// The command line that produced the report.
    pub command: String,
    /// When (UTC, as the caller formats it).
    pub date: String,
}

impl Environment {
    /// What can be read from the system here; `whitted`, `command` and `date` are left for
    /// the caller.
    pub fn detect() -> Self {
        let cpu = cpu_model().unwrap_or_else(|| std::env::consts::ARCH.to_string());
        let embree = whitted::embree::Device::new()
            .map(|d| {
                let i = d.info();
                format!(
                    "Embree {} ({}, packets {:?}, tasking {})",
                    i.version, i.isa, i.native_packets, i.tasking_system
                )
            })
            .unwrap_or_else(|e| format!("unavailable: {e}"));
        Self {
            cpu,
            threads: default_threads(),
            embree,
            ..Default::default()
        }
    }
}

/// A whole run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BenchReport {
    /// The machine.
    pub env: Environment,
    /// The named scenes.
    pub scenes: Vec<SceneResult>,
    /// The procedural series, smallest first.
    pub series: Vec<SceneResult>,
    /// Repetitions used (throughput, builds, renders).
    pub reps: (usize, usize, usize),
    /// Scenes skipped, with the reason.
    pub skipped: Vec<(String, String)>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn config_labels_round_trip_and_are_unique() {
        let all = Config::every();
        for c in &all {
            assert_eq!(Config::parse(&c.label()).unwrap(), *c);
        }
        let mut labels: Vec<_> = all.iter().map(Config::label).collect();
        labels.sort();
        labels.dedup();
        assert_eq!(labels.len(), all.len());
        assert!(Config::parse("embree-ultra").is_err());
    }

    #[test]
    fn median_and_rotation() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert_eq!(rotated(&[1, 2, 3], 4), vec![2, 3, 1]);
    }

    #[test]
    fn series_scene_sizes() {
        let s = series_scene(1000, 1);
        assert_eq!(s.triangle_count(), 1280);
        s.validate().unwrap();
        assert_eq!(series_scene(100_000, 1).triangle_count(), 78 * 1280);
    }

    #[test]
    fn cosine_directions_are_in_the_hemisphere() {
        let mut rng = SplitMix64(1);
        let n = Vec3::new(0.3, -0.5, 0.8).normalize();
        let mut mean_cos = 0.0;
        for _ in 0..4000 {
            let d = cosine_direction(n, &mut rng);
            assert!((d.length() - 1.0).abs() < 1e-4);
            assert!(d.dot(n) >= -1e-6);
            mean_cos += d.dot(n) / 4000.0;
        }
        // E[cos θ] = 2/3 for a cosine-weighted hemisphere.
        assert!((mean_cos - 2.0 / 3.0).abs() < 0.02, "{mean_cos}");
    }
}
