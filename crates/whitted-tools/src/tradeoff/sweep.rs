//! The sweep: one knob at a time and a few combinations, each setting rendered several
//! times (interleaved, so machine drift hits every setting alike) and compared with the
//! reference.

use super::metrics::{compare, ImageError};
use super::reference::{load_or_render, Reference, ReferencePlan};
use super::TradeoffError;
use std::path::PathBuf;
use whitted::accel::{self, Backend, BackendKind, EmbreeQuality, Intersector};
use whitted::film::Film;
use whitted::render::{render, RenderOptions};
use whitted::scene::{AreaLightMode, Precision, RenderSettings, Scene, ShadingModel};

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
    /// The knob this point varies ("spp", "depth", "area", "model", "precision", "robust",
    /// "quality", "backend", "spp×area", "spp×depth", or "base").
    pub knob: &'static str,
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

    /// Median render time, seconds.
    pub fn time(&self) -> f64 {
        let mut t = self.times.clone();
        t.sort_by(f64::total_cmp);
        t.get(t.len() / 2).copied().unwrap_or(0.0)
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
    /// Images of the points worth showing (by label).
    pub films: Vec<(String, Film)>,
    /// Whether the scene's emitters light it (so the area-light knob applies).
    pub has_area_lights: bool,
    /// Whether a material reflects or refracts (so recursion depth can matter).
    pub has_mirrors: bool,
}

impl SweepResult {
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

/// A built acceleration structure with its configuration and build time (seconds).
type Build = (Backend, Box<dyn Intersector>, f64);

/// The settings to measure: the base, one knob at a time, and combinations.
pub fn plan(
    base: &RenderSettings,
    has_area_lights: bool,
    quick: bool,
) -> Vec<(&'static str, String, RenderSettings)> {
    let mut out = vec![("base", "scene".to_string(), base.clone())];
    let mut push = |knob: &'static str, value: String, f: &dyn Fn(&mut RenderSettings)| {
        let mut s = base.clone();
        f(&mut s);
        out.push((knob, value, s));
    };
    let spps: &[u32] = if quick {
        &[1, 4, 16]
    } else {
        &[1, 2, 4, 8, 16, 32, 64, 128, 256]
    };
    for &n in spps {
        push("spp", n.to_string(), &|s| s.spp = n);
    }
    let depths: &[u32] = if quick {
        &[0, 2]
    } else {
        &[0, 1, 2, 3, 4, 6, 8]
    };
    for &d in depths {
        push("depth", d.to_string(), &|s| s.max_depth = d);
    }
    if has_area_lights {
        push("area", "point".into(), &|s| {
            s.area_lights = AreaLightMode::Point
        });
        let areas: &[u32] = if quick {
            &[1, 4, 16]
        } else {
            &[1, 2, 4, 8, 16, 32, 64, 128, 256]
        };
        for &n in areas {
            push("area", n.to_string(), &|s| {
                s.area_lights = AreaLightMode::Sampled;
                s.area_light_samples = n;
            });
        }
    }
    for (m, name) in [
        (ShadingModel::Phong, "phong"),
        (ShadingModel::Blinn, "blinn"),
    ] {
        push("model", name.into(), &|s| s.model = m);
    }
    for (p, name) in [(Precision::F32, "f32"), (Precision::F64, "f64")] {
        push("precision", name.into(), &|s| s.precision = p);
    }
    if quick {
        return out;
    }
    for robust in [false, true] {
        push("robust", robust.to_string(), &|s| {
            s.backend.kind = BackendKind::Embree;
            s.backend.embree.robust = robust;
        });
    }
    for q in EmbreeQuality::ALL {
        push("quality", q.name().into(), &|s| {
            s.backend.kind = BackendKind::Embree;
            s.backend.embree.quality = q;
        });
    }
    for b in [
        BackendKind::Embree,
        BackendKind::ObvhsBvh2,
        BackendKind::ObvhsCwbvh,
    ] {
        push("backend", b.name().into(), &|s| s.backend.kind = b);
    }
    if has_area_lights {
        for &n in &[1u32, 4, 16, 64] {
            for &a in &[1u32, 4, 16, 64] {
                push("spp×area", format!("{n}×{a}"), &|s| {
                    s.spp = n;
                    s.area_lights = AreaLightMode::Sampled;
                    s.area_light_samples = a;
                });
            }
        }
    }
    for &n in &[1u32, 4, 16] {
        for &d in &[1u32, 3, 6] {
            push("spp×depth", format!("{n}×{d}"), &|s| {
                s.spp = n;
                s.max_depth = d;
            });
        }
    }
    out
}

/// The labels whose images the report shows next to the reference.
pub const SHOWN: &[&str] = &[
    "base=scene",
    "spp=1",
    "spp=16",
    "depth=0",
    "area=point",
    "area=4",
    "model=blinn",
];

/// Renders the reference (or loads it), then every planned setting `runs` times, interleaved.
pub fn run(
    scene: &Scene,
    opts: &SweepOptions,
    progress: &dyn Fn(&str),
) -> Result<SweepResult, TradeoffError> {
    let mut scene = scene.clone();
    scene.camera.width = opts.width;
    scene.camera.height = opts.height;
    scene.validate()?;
    let has_area_lights = scene.emitters_light();

    let has_mirrors = scene.materials.iter().any(|m| m.kr > 0.0 || m.kt > 0.0);

    progress("reference");
    let reference = load_or_render(&scene, &opts.reference, &opts.cache_dir, opts.threads)?;
    progress(&format!(
        "reference {} ({} spp, {:.1}s{}); noise floor FLIP {:.4}, as noisy as the reference {:.4}",
        reference.path.display(),
        reference.settings.spp,
        reference.render_time.as_secs_f64(),
        if reference.cached { ", cached" } else { "" },
        reference.noise.exact.flip,
        reference.noise.as_noisy.flip,
    ));

    let planned = plan(&scene.render, has_area_lights, opts.quick);
    // One acceleration structure per distinct backend configuration, built before timing.
    let mut builds: Vec<Build> = Vec::new();
    let geometry = scene.geometries();
    for (_, _, s) in &planned {
        let key = s.backend;
        if !builds.iter().any(|(k, _, _)| *k == key) {
            let a = accel::build(key, &geometry)?;
            let t = a.stats().build_time.as_secs_f64();
            builds.push((key, a, t));
        }
    }

    let mut points: Vec<Point> = planned
        .iter()
        .map(|(knob, value, s)| Point {
            knob,
            value: value.clone(),
            settings: s.clone(),
            times: Vec::new(),
            build_time: 0.0,
            rays: 0,
            error: ImageError::default(),
        })
        .collect();
    let mut films = Vec::new();
    let render_opts = RenderOptions {
        threads: opts.threads,
        ..Default::default()
    };
    // Each setting swaps its render settings into the one scene (no copy of the meshes).
    let base = scene.render.clone();
    for run in 0..opts.runs.max(1) {
        for p in points.iter_mut() {
            scene.render = p.settings.clone();
            let (_, accel, build_time) = builds
                .iter()
                .find(|(k, _, _)| *k == p.settings.backend)
                .expect("built above");
            let out = render(&scene, accel.as_ref(), &render_opts)?;
            p.times.push(out.render_time.as_secs_f64());
            if run == 0 {
                p.build_time = *build_time;
                p.rays = out.counts.total();
                p.error = compare(&out.film, &reference.film, base.exposure, true);
                if SHOWN.contains(&p.label().as_str()) {
                    films.push((p.label(), out.film));
                }
                progress(&format!(
                    "{} {:.3}s flip {:.4}",
                    p.label(),
                    p.time(),
                    p.error.flip
                ));
            }
        }
    }
    Ok(SweepResult {
        reference,
        base,
        points,
        films,
        has_area_lights,
        has_mirrors,
    })
}
