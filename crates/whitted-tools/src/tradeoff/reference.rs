//! The reference render of a scene: the same model computed as exactly as the project can,
//! as two independent halves whose difference measures the reference's own noise, cached on
//! disk by scene content and settings so that a sweep never recomputes it.

use super::metrics::{compare, ImageError};
use super::TradeoffError;
use glam::Vec3;
use std::hash::{Hash, Hasher};
use std::path::{Path, PathBuf};
use std::time::Duration;
use whitted::accel::{self, BackendKind};
use whitted::film::Film;
use whitted::render::{render, RenderOptions};
use whitted::scene::{AreaLightMode, Precision, RenderSettings, Scene};

/// How the reference is made.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferencePlan {
    /// Samples per pixel, at least; split over the two halves (see
    /// [`ReferencePlan::half_spp`]).
    pub spp: u32,
    /// Area-light samples per emitter (used when the scene's emitters light it).
    pub area_samples: u32,
    /// Recursion depth.
    pub max_depth: u32,
    /// Scenes with at most this many triangles use the brute-force watertight backend;
    /// larger ones Embree's robust mode.
    pub brute_up_to: usize,
}

impl Default for ReferencePlan {
    /// 1024 spp (two halves of 529, so 1058), 16 area samples, depth 12, brute force up to 100
    /// triangles (the Cornell box). The full sweep goes to 256 spp and to 4096 shadow samples
    /// per pixel (256 spp × 16, or 64 × 64): this is 4.1× both, at the shadow-ray cost of
    /// the earlier 256 × 64 reference.
    fn default() -> Self {
        Self {
            spp: 1024,
            area_samples: 16,
            max_depth: 12,
            brute_up_to: 100,
        }
    }
}

/// The reference's shading precision, whatever the scene's.
pub const PRECISION: Precision = Precision::F64;

/// The seeds of the two halves (xor-ed into the scene's). They differ from each other and
/// from every seed a sweep uses in their high bits, while sample indices stay far below
/// 2^40, so no sample of one render shares its jitter hash with a sample of another.
const HALF_SEEDS: [u64; 2] = [0x5EED_5EED_5EED_5EED, 0xC0FF_EE00_5EED_5EED];

impl ReferencePlan {
    /// Samples per pixel of each half: half of the plan's (or of the scene's, if more),
    /// rounded up to a perfect square, since only a square count is stratified in both axes.
    pub fn half_spp(&self, scene: &Scene) -> u32 {
        let half = scene.render.spp.max(self.spp).max(2).div_ceil(2);
        let root = (half as f64).sqrt().ceil() as u32;
        root * root
    }

    /// The settings of half `k` (0 or 1): many stratified samples, deep recursion with a
    /// tiny cutoff, f64 shading, an exact backend, and the physical area lights (Monte Carlo
    /// over every emitter) where the scene's emitters light it at all. Each half has its
    /// own seed, unlike the scene's, so the halves' noise is independent of each other and of
    /// the settings the reference judges.
    pub fn half_settings(&self, scene: &Scene, k: usize) -> RenderSettings {
        let mut r = scene.render.clone();
        r.spp = self.half_spp(scene);
        r.max_depth = r.max_depth.max(self.max_depth);
        r.min_weight = 1e-4;
        r.precision = PRECISION;
        if r.area_lights != AreaLightMode::Off {
            r.area_lights = AreaLightMode::Sampled;
            r.area_light_samples = r.area_light_samples.max(self.area_samples);
        }
        if scene.triangle_count() <= self.brute_up_to {
            r.backend.kind = BackendKind::Brute;
        } else {
            r.backend.kind = BackendKind::Embree;
            r.backend.embree.robust = true;
        }
        r.seed = scene.render.seed ^ HALF_SEEDS[k];
        r.effects.antialiasing = true;
        r
    }

    /// The reference as a whole: the settings of the first half with both halves' samples
    /// per pixel (the seed is the first half's; the second has its own).
    pub fn settings(&self, scene: &Scene) -> RenderSettings {
        let mut r = self.half_settings(scene, 0);
        r.spp *= 2;
        r
    }
}

/// A hash of everything that determines an image: geometry, materials, lights, camera and
/// settings (and this crate's version, so a new renderer never reuses an old reference).
pub fn scene_key(scene: &Scene, settings: &RenderSettings) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    env!("CARGO_PKG_VERSION").hash(&mut h);
    format!(
        "{:?}|{:?}|{:?}|{:?}|{settings:?}",
        scene.camera, scene.ambient, scene.lights, scene.materials
    )
    .hash(&mut h);
    for m in &scene.meshes {
        m.material.hash(&mut h);
        for p in &m.positions {
            p.to_array().map(f32::to_bits).hash(&mut h);
        }
        if let Some(n) = &m.normals {
            for v in n {
                v.to_array().map(f32::to_bits).hash(&mut h);
            }
        }
        m.triangles.hash(&mut h);
    }
    h.finish()
}

/// The cache key of a reference: both halves' settings and the layout of the cache entry,
/// so that a single-image reference of an earlier version is never taken for one.
fn reference_key(scene: &Scene, plan: &ReferencePlan) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    "reference as two independent halves, -a.exr and -b.exr".hash(&mut h);
    for k in 0..2 {
        scene_key(scene, &plan.half_settings(scene, k)).hash(&mut h);
    }
    h.finish()
}

/// The reference's own noise, from its two halves A and B (whole R = (A + B)/2).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NoiseFloor {
    /// The error an exact image would show against R: that of A against R, whose
    /// difference (A − B)/2 has the spread of R's own error (RMSE: exactly half the RMSE
    /// between the halves). No setting can measure reliably below it.
    pub exact: ImageError,
    /// The error that an image exactly as noisy as R shows against it: R + (A − B)/√2
    /// against R (RMSE √2 × `exact`, errors of independent images adding in quadrature).
    /// A setting whose FLIP is no higher is *at the noise floor*: its own error is no
    /// larger than the reference's, so this reference cannot rank it.
    pub as_noisy: ImageError,
}

/// A reference film and how it was obtained.
#[derive(Clone, Debug)]
pub struct Reference {
    /// The image: the mean of the halves.
    pub film: Film,
    /// The two independent halves.
    pub halves: [Film; 2],
    /// The settings of the whole (see [`ReferencePlan::settings`]).
    pub settings: RenderSettings,
    /// Render time of both halves (of the original renders when loaded from the cache).
    pub render_time: Duration,
    /// Rays traced by both halves.
    pub rays: u64,
    /// Its noise floor, at the scene's exposure.
    pub noise: NoiseFloor,
    /// Whether it came from the cache.
    pub cached: bool,
    /// The cache entry's description (a text file naming the settings; the halves are
    /// beside it, `-a.exr` and `-b.exr`).
    pub path: PathBuf,
}

impl Reference {
    /// The whole plus `k` times its own noise estimate: R + k (A − B)/2. Its difference from
    /// R has k times the spread of R's own error (for k = 1 it is half A).
    pub fn with_noise(&self, k: f32) -> Film {
        let [a, b] = &self.halves;
        let mut out = self.film.clone();
        for ((o, a), b) in out.rgb.iter_mut().zip(&a.rgb).zip(&b.rgb) {
            *o += (*a - *b) * (0.5 * k);
        }
        out
    }

    /// Whether `e` is at the noise floor: FLIP no higher than an image as noisy as the
    /// reference shows (FLIP, as the readings use it; RMSE is ruled by outliers).
    pub fn at_floor(&self, e: &ImageError) -> bool {
        e.flip <= self.noise.as_noisy.flip
    }
}

fn mean(a: &Film, b: &Film) -> Film {
    let mut out = a.clone();
    for (o, b) in out.rgb.iter_mut().zip(&b.rgb) {
        *o = (*o + *b) * 0.5;
    }
    out.aovs = None;
    out
}

/// The two halves of a reference and what rendering them cost.
struct Halves {
    films: [Film; 2],
    /// Render time of both.
    time: Duration,
    /// Rays traced by both.
    rays: u64,
}

/// The reference made of `halves`, with its noise floor at `exposure`.
fn assemble(
    halves: Halves,
    settings: RenderSettings,
    exposure: f32,
    cached: bool,
    path: PathBuf,
) -> Reference {
    let film = mean(&halves.films[0], &halves.films[1]);
    let mut r = Reference {
        film,
        halves: halves.films,
        settings,
        render_time: halves.time,
        rays: halves.rays,
        noise: NoiseFloor::default(),
        cached,
        path,
    };
    r.noise = NoiseFloor {
        exact: compare(&r.halves[0], &r.film, exposure, true),
        as_noisy: compare(
            &r.with_noise(std::f32::consts::SQRT_2),
            &r.film,
            exposure,
            true,
        ),
    };
    r
}

/// Loads the reference of `scene` from `cache_dir`, or renders and stores it.
pub fn load_or_render(
    scene: &Scene,
    plan: &ReferencePlan,
    cache_dir: &Path,
    threads: Option<usize>,
) -> Result<Reference, TradeoffError> {
    let settings = plan.settings(scene);
    let exposure = scene.render.exposure;
    let entry = CacheEntry::new(cache_dir, reference_key(scene, plan));
    if let Some(halves) = entry.load(scene) {
        return Ok(assemble(halves, settings, exposure, true, entry.meta));
    }
    let halves = render_halves(scene, plan, threads)?;
    entry.store(&halves, scene, plan)?;
    Ok(assemble(halves, settings, exposure, false, entry.meta))
}

/// Renders both halves of the reference.
fn render_halves(
    scene: &Scene,
    plan: &ReferencePlan,
    threads: Option<usize>,
) -> Result<Halves, TradeoffError> {
    let mut films = Vec::with_capacity(2);
    let (mut time, mut rays) = (Duration::ZERO, 0u64);
    // The halves differ only in their seeds: one acceleration structure serves both.
    let first = plan.half_settings(scene, 0);
    let accel = accel::build(first.backend, &scene.geometries())?;
    // One copy of the scene, its settings swapped per half.
    let mut s = scene.clone();
    for k in 0..2 {
        s.render = plan.half_settings(scene, k);
        let out = render(
            &s,
            accel.as_ref(),
            &RenderOptions {
                threads,
                ..Default::default()
            },
        )?;
        time += out.render_time;
        rays += out.counts.total();
        films.push(out.film);
    }
    let films: [Film; 2] = films.try_into().expect("two halves");
    Ok(Halves { films, time, rays })
}

/// Where one reference lives in the cache: a text file naming its settings and cost, and
/// the two halves beside it.
struct CacheEntry {
    dir: PathBuf,
    key: u64,
    /// The text file.
    meta: PathBuf,
}

impl CacheEntry {
    fn new(dir: &Path, key: u64) -> Self {
        Self {
            dir: dir.to_path_buf(),
            key,
            meta: dir.join(format!("reference-{key:016x}.txt")),
        }
    }

    /// Half `k`'s image.
    fn half_path(&self, k: usize) -> PathBuf {
        self.dir
            .join(format!("reference-{:016x}-{}.exr", self.key, ["a", "b"][k]))
    }

    /// The cached halves, if both and the text file are there at the scene's image size.
    fn load(&self, scene: &Scene) -> Option<Halves> {
        let a = read_exr(&self.half_path(0)).ok()?;
        let b = read_exr(&self.half_path(1)).ok()?;
        let text = std::fs::read_to_string(&self.meta).ok()?;
        let size = (scene.camera.width, scene.camera.height);
        if (a.width, a.height) != size || (b.width, b.height) != size {
            return None;
        }
        // A value the file lacks reads as 0: the images are what matters.
        let value = |name: &str| {
            text.lines()
                .find_map(|l| {
                    l.strip_prefix(name)?
                        .strip_prefix(" = ")?
                        .parse::<f64>()
                        .ok()
                })
                .unwrap_or(0.0)
        };
        Some(Halves {
            films: [a, b],
            time: Duration::from_secs_f64(value("render_seconds")),
            rays: value("rays") as u64,
        })
    }

    /// Writes the halves and the text file.
    fn store(
        &self,
        halves: &Halves,
        scene: &Scene,
        plan: &ReferencePlan,
    ) -> Result<(), TradeoffError> {
        std::fs::create_dir_all(&self.dir).map_err(|e| TradeoffError::Io {
            path: self.dir.clone(),
            reason: e.to_string(),
        })?;
        for (k, film) in halves.films.iter().enumerate() {
            film.write(&self.half_path(k), 0.0)?;
        }
        let text = format!(
            "# whitted reference render: two independent halves, reference-{:016x}-a.exr and \
             -b.exr; the reference is their mean\n\
             render_seconds = {}\nrays = {}\nsettings = {:?}\nhalf_a = {:?}\nhalf_b = {:?}\n",
            self.key,
            halves.time.as_secs_f64(),
            halves.rays,
            plan.settings(scene),
            plan.half_settings(scene, 0),
            plan.half_settings(scene, 1),
        );
        std::fs::write(&self.meta, text).map_err(|e| TradeoffError::Io {
            path: self.meta.clone(),
            reason: e.to_string(),
        })
    }
}

/// Reads the RGB channels of an EXR that [`Film::write`] produced.
pub fn read_exr(path: &Path) -> Result<Film, String> {
    use exr::prelude::*;
    let image = read_first_rgba_layer_from_file(
        path,
        |res, _| (res.width(), vec![Vec3::ZERO; res.width() * res.height()]),
        |(w, px), pos, (r, g, b, _a): (f32, f32, f32, f32)| {
            px[pos.y() * *w + pos.x()] = Vec3::new(r, g, b)
        },
    )
    .map_err(|e| e.to_string())?;
    let size = image.layer_data.size;
    let (_, rgb) = image.layer_data.channel_data.pixels;
    Ok(Film {
        width: size.width() as u32,
        height: size.height() as u32,
        rgb,
        aovs: None,
    })
}
