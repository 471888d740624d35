//! The reference render of a scene: the same model computed as exactly as the project can,
//! cached on disk by scene content and settings so that a sweep never recomputes it.

use super::TradeoffError;
use crate::accel::{self, BackendKind, BackendOptions};
use crate::film::Film;
use crate::render::{render, RenderOptions};
use crate::scene::{AreaLightMode, Precision, RenderSettings, Scene};
use glam::Vec3;
use std::hash::{Hash, Hasher};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// How the reference is made.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferencePlan {
    /// Samples per pixel.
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
    /// 256 spp, 64 area samples, depth 12, brute force up to 100 triangles (the Cornell box).
    fn default() -> Self {
        Self {
            spp: 256,
            area_samples: 64,
            max_depth: 12,
            brute_up_to: 100,
        }
    }
}

impl ReferencePlan {
    /// The reference settings for `scene`: many stratified samples, deep recursion with a
    /// tiny cutoff, f64 shading, an exact backend, and the physical area lights (Monte
    /// Carlo over every emitter) where the scene's emitters light it at all. The seed differs
    /// from the scene's, so the reference's noise is independent of the settings it judges.
    pub fn settings(&self, scene: &Scene) -> RenderSettings {
        let mut r = scene.render.clone();
        r.spp = r.spp.max(self.spp);
        r.max_depth = r.max_depth.max(self.max_depth);
        r.min_weight = 1e-4;
        r.precision = Precision::F64;
        if r.area_lights != AreaLightMode::Off {
            r.area_lights = AreaLightMode::Sampled;
            r.area_light_samples = r.area_light_samples.max(self.area_samples);
        }
        if scene.triangle_count() <= self.brute_up_to {
            r.backend = BackendKind::Brute;
        } else {
            r.backend = BackendKind::Embree;
            r.backend_options = BackendOptions {
                embree_robust: true,
                ..r.backend_options
            };
        }
        r.seed = scene.render.seed ^ 0x5EED_5EED_5EED_5EED;
        r.effects.antialiasing = true;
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

/// A reference film and how it was obtained.
#[derive(Clone, Debug)]
pub struct Reference {
    /// The image.
    pub film: Film,
    /// The settings it was rendered with.
    pub settings: RenderSettings,
    /// Render time (of the original render when loaded from the cache).
    pub render_time: Duration,
    /// Whether it came from the cache.
    pub cached: bool,
    /// The cache file.
    pub path: PathBuf,
}

/// Loads the reference of `scene` from `cache_dir`, or renders and stores it.
pub fn load_or_render(
    scene: &Scene,
    plan: &ReferencePlan,
    cache_dir: &Path,
    threads: Option<usize>,
) -> Result<Reference, TradeoffError> {
    let settings = plan.settings(scene);
    let key = scene_key(scene, &settings);
    let path = cache_dir.join(format!("reference-{key:016x}.exr"));
    let meta = path.with_extension("txt");
    if let (Ok(film), Ok(text)) = (read_exr(&path), std::fs::read_to_string(&meta)) {
        if (film.width, film.height) == (scene.camera.width, scene.camera.height) {
            let secs = text
                .lines()
                .find_map(|l| l.strip_prefix("render_seconds = ")?.parse::<f64>().ok())
                .unwrap_or(0.0);
            return Ok(Reference {
                film,
                settings,
                render_time: Duration::from_secs_f64(secs),
                cached: true,
                path,
            });
        }
    }
    let mut s = scene.clone();
    s.render = settings.clone();
    let accel = accel::build(s.render.backend, &s.render.backend_options, &s.geometries())?;
    let out = render(
        &s,
        accel.as_ref(),
        &RenderOptions {
            threads,
            ..Default::default()
        },
    )?;
    std::fs::create_dir_all(cache_dir).map_err(|e| TradeoffError::Io {
        path: cache_dir.to_path_buf(),
        reason: e.to_string(),
    })?;
    out.film.write(&path, 0.0)?;
    let text = format!(
        "# whitted reference render\nrender_seconds = {}\nsettings = {:?}\n",
        out.render_time.as_secs_f64(),
        settings
    );
    std::fs::write(&meta, text).map_err(|e| TradeoffError::Io {
        path: meta.clone(),
        reason: e.to_string(),
    })?;
    Ok(Reference {
        film: out.film,
        settings,
        render_time: out.render_time,
        cached: false,
        path,
    })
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
