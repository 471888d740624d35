//! The sweep: every planned setting ([`mod@super::plan`]) rendered several times
//! (interleaved, so machine drift hits every setting alike) and compared with the
//! reference; what it measured, and the questions the report asks of it.

use super::knob::Knob;
use super::metrics::{compare, ImageError};
use super::plan::shown;
use super::plan::{plan, Planned};
use super::reference::{load_or_render, Reference, ReferencePlan};
use super::TradeoffError;
use std::path::PathBuf;
use whitted::accel::{self, Backend, Intersector};
use whitted::film::Film;
use whitted::render::{render, RenderOptions};
use whitted::scene::{AreaLightMode, RenderSettings, Scene};

/// How to sweep.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// Image size of the sweep (the scene's camera is resized to it).
    pub width: u32,
    /// See `width`.
    pub height: u32,
    /// Timed renders per setting; the median is reported.
    pub runs: usize,
    /// Fewer values per knob (for tests and quick looks).
    pub quick: bool,
    /// How the reference is made.
    pub reference: ReferencePlan,
    /// Where references are cached.
    pub cache_dir: PathBuf,
    /// Render threads (`None`: all cores).
    pub threads: Option<usize>,
}

impl Default for SweepOptions {
    fn default() -> Self {
        Self {
            width: 256,
            height: 256,
            runs: 3,
            quick: false,
            reference: ReferencePlan::default(),
            cache_dir: PathBuf::from("target/whitted-cache"),
            threads: None,
        }
    }
}

/// One measured setting.
#[derive(Clone, Debug)]
pub struct Point {
    /// The knob this point varies.
    pub knob: Knob,
    /// The knob's value, e.g. "16" or "point".
    pub value: String,
    /// The settings rendered.
    pub settings: RenderSettings,
    /// Render times of every run, seconds.
    pub times: Vec<f64>,
    /// Build time of its acceleration structure, seconds.
    pub build_time: f64,
    /// Rays traced per render.
    pub rays: u64,
    /// Error against the reference.
    pub error: ImageError,
}

impl Point {
    /// `knob=value`.
    pub fn label(&self) -> String {
        format!("{}={}", self.knob, self.value)
    }

    /// Median render time, seconds: the upper middle one for an even count, so that it is a
    /// render that happened (0 before the point is rendered).
    pub fn time(&self) -> f64 {
        crate::stats::upper_median(&self.times).unwrap_or(0.0)
    }
}

/// Everything a sweep measured.
#[derive(Debug)]
pub struct SweepResult {
    /// The reference.
    pub reference: Reference,
    /// The scene's own settings at the sweep's size (the "base" point).
    pub base: RenderSettings,
    /// Every measured setting, base first.
    pub points: Vec<Point>,
    /// The first run's image of every point, in the order of `points`.
    pub images: Vec<Film>,
    /// Whether the scene's emitters light it (so the area-light knob applies).
    pub has_area_lights: bool,
    /// Whether a material reflects or refracts (so recursion depth can matter).
    pub has_mirrors: bool,
}

impl SweepResult {
    /// The points worth showing in a document (see [`shown`]), each with its image.
    pub fn shown(&self) -> impl Iterator<Item = (&Point, &Film)> {
        self.points
            .iter()
            .zip(&self.images)
            .filter(|(p, _)| shown(p.knob, &p.value))
    }

    /// Whether `p` is at the reference's noise floor (see [`Reference::at_floor`]).
    pub fn at_floor(&self, p: &Point) -> bool {
        self.reference.at_floor(&p.error)
    }

    /// The most samples per pixel of any measured point.
    pub fn max_spp(&self) -> u32 {
        self.points
            .iter()
            .map(|p| p.settings.spp)
            .max()
            .unwrap_or(0)
    }

    /// The most shadow samples per pixel toward the emitters (spp × area samples) of any
    /// measured point that samples them, or `None` when none does.
    pub fn max_light_samples(&self) -> Option<u64> {
        self.points
            .iter()
            .filter(|p| self.has_area_lights && p.settings.area_lights == AreaLightMode::Sampled)
            .map(|p| light_samples(&p.settings))
            .max()
    }

    /// The reference's samples per pixel over the most of any measured point.
    pub fn spp_ratio(&self) -> f64 {
        self.reference.settings.spp as f64 / self.max_spp().max(1) as f64
    }

    /// The reference's shadow samples per pixel and emitter over the most of any measured
    /// point, or `None` when none samples the emitters.
    pub fn light_ratio(&self) -> Option<f64> {
        let ours = light_samples(&self.reference.settings);
        self.max_light_samples()
            .map(|n| ours as f64 / n.max(1) as f64)
    }

    /// The points that vary `knob`, in the order they were planned.
    pub fn points_of(&self, knob: Knob) -> Vec<&Point> {
        self.points.iter().filter(|p| p.knob == knob).collect()
    }

    /// The point that sets `knob` to `value`, if measured.
    pub fn point(&self, knob: Knob, value: &str) -> Option<&Point> {
        self.points
            .iter()
            .find(|p| p.knob == knob && p.value == value)
    }

    /// The scene class the recommendations speak for.
    pub fn class(&self) -> &'static str {
        match (self.has_area_lights, self.has_mirrors) {
            (true, true) => "area-lit, mirrors or glass",
            (true, false) => "area-lit, matte",
            (false, true) => "point-lit, mirrors or glass",
            (false, false) => "point-lit, matte or glossy",
        }
    }

    /// The points no other point beats on both time and `metric` (lower is better), fastest
    /// first.
    pub fn pareto_front(&self, metric: impl Fn(&ImageError) -> f64) -> Vec<&Point> {
        let mut sorted: Vec<&Point> = self.points.iter().collect();
        sorted.sort_by(|a, b| {
            a.time()
                .total_cmp(&b.time())
                .then(metric(&a.error).total_cmp(&metric(&b.error)))
        });
        let mut front: Vec<&Point> = Vec::new();
        for p in sorted {
            if front
                .last()
                .is_none_or(|q| metric(&p.error) < metric(&q.error))
            {
                front.push(p);
            }
        }
        front
    }
}

/// Shadow samples per pixel toward each emitter: samples per pixel × area samples.
pub fn light_samples(s: &RenderSettings) -> u64 {
    s.spp as u64 * s.area_light_samples.max(1) as u64
}

/// Renders the reference (or loads it), then every planned setting `runs` times, interleaved.
pub fn run(
    scene: &Scene,
    opts: &SweepOptions,
    progress: &dyn Fn(&str),
) -> Result<SweepResult, TradeoffError> {
    // Refused before the reference render, as the renderer would refuse it at the first.
    if let Some(n) = opts.threads {
        whitted::render::check_threads(n)?;
    }
    let mut scene = scene.clone();
    scene.camera.width = opts.width;
    scene.camera.height = opts.height;
    scene.validate()?;
    let has_area_lights = scene.emitters_light();
    let has_mirrors = scene.materials.iter().any(|m| m.kr > 0.0 || m.kt > 0.0);
    let reference = reference(&scene, opts, progress)?;
    let planned = plan(&scene.render, has_area_lights, opts.quick);
    let builds = build_all(&planned, &scene)?;
    let mut points: Vec<Point> = planned
        .into_iter()
        .map(|p| Point {
            knob: p.knob,
            value: p.value,
            settings: p.settings,
            times: Vec::new(),
            build_time: 0.0,
            rays: 0,
            error: ImageError::default(),
        })
        .collect();
    let base = scene.render.clone();
    let images = measure(&mut scene, &mut points, &builds, &reference, opts, progress)?;
    Ok(SweepResult {
        reference,
        base,
        points,
        images,
        has_area_lights,
        has_mirrors,
    })
}

/// Loads or renders the reference of the resized scene, and says what it is.
fn reference(
    scene: &Scene,
    opts: &SweepOptions,
    progress: &dyn Fn(&str),
) -> Result<Reference, TradeoffError> {
    progress("reference");
    let reference = load_or_render(scene, &opts.reference, &opts.cache_dir, opts.threads)?;
    progress(&format!(
        "reference {} ({} spp, {:.1}s{}); noise floor FLIP {:.4}, as noisy as the reference {:.4}",
        reference.path.display(),
        reference.settings.spp,
        reference.render_time.as_secs_f64(),
        if reference.cached { ", cached" } else { "" },
        reference.noise.exact.flip,
        reference.noise.as_noisy.flip,
    ));
    Ok(reference)
}

/// A built acceleration structure with its configuration and build time.
struct Build {
    backend: Backend,
    accel: Box<dyn Intersector>,
    seconds: f64,
}

/// One acceleration structure per distinct backend configuration of the plan, built before
/// any timing.
fn build_all(planned: &[Planned], scene: &Scene) -> Result<Vec<Build>, TradeoffError> {
    let mut builds: Vec<Build> = Vec::new();
    let geometry = scene.geometries();
    for p in planned {
        let backend = p.settings.backend;
        if !builds.iter().any(|b| b.backend == backend) {
            let accel = accel::build(backend, &geometry)?;
            let seconds = accel.stats().build_time.as_secs_f64();
            builds.push(Build {
                backend,
                accel,
                seconds,
            });
        }
    }
    Ok(builds)
}

/// Renders every point `opts.runs` times, interleaved, recording its times; the first run
/// also measures its rays and error and keeps its image; returns the images, in the order of
/// `points`.
fn measure(
    scene: &mut Scene,
    points: &mut [Point],
    builds: &[Build],
    reference: &Reference,
    opts: &SweepOptions,
    progress: &dyn Fn(&str),
) -> Result<Vec<Film>, TradeoffError> {
    let mut images = Vec::with_capacity(points.len());
    let render_opts = RenderOptions {
        threads: opts.threads,
        ..Default::default()
    };
    let exposure = scene.render.exposure;
    // Each setting swaps its render settings into the one scene (no copy of the meshes).
    for run in 0..opts.runs.max(1) {
        for p in points.iter_mut() {
            scene.render = p.settings.clone();
            let build = builds
                .iter()
                .find(|b| b.backend == p.settings.backend)
                .expect("built above");
            let out = render(scene, build.accel.as_ref(), &render_opts)?;
            p.times.push(out.render_time.as_secs_f64());
            if run == 0 {
                p.build_time = build.seconds;
                p.rays = out.counts.total();
                p.error = compare(&out.film, &reference.film, exposure, true);
                images.push(out.film);
                progress(&format!(
                    "{} {:.3}s flip {:.4}",
                    p.label(),
                    p.time(),
                    p.error.flip
                ));
            }
        }
    }
    Ok(images)
}
