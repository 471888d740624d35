//! The Whitted integrator, traced as a wavefront per tile: its configuration and the wave
//! loop that drives the parts.
//!
//! Instead of one recursive ray at a time, a tile is traced in waves: all camera rays of
//! the tile go through one batched intersector call (so Embree's 16-wide packets do the
//! work), every hit is shaded, the shadow rays of the whole wave go through one batched
//! occlusion call, and the reflection and refraction rays form the next wave, up to the
//! maximum depth. All buffers live in a [`Scratch`] that is reused from tile to tile, so
//! per-ray work allocates nothing.
//!
//! The parts: `camera` makes the first wave, `shade` turns a hit into light and next-wave
//! rays (`direct` for the lights and their shadow rays, `secondary` for reflection and
//! refraction), `wave` holds the buffers, `sampling` the sample hash and strata.

mod camera;
mod direct;
mod sampling;
mod secondary;
mod shade;
mod wave;

pub use wave::Scratch;

use super::coverage::Coverage;
use super::lights::AreaLight;
use super::{Effects, RayCounts};
use crate::accel::Intersector;
use crate::ray::Coherence;
use crate::scene::{AreaLightMode, CameraFrame, Precision, Scene, ShadingModel};
use crate::shading::Terms;
use direct::ActiveLight;
use glam::Vec3;
use sampling::strata;
use std::time::{Duration, Instant};
use wave::{ShadeOut, AREA};

/// A rectangle of pixels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tile {
    /// Left column.
    pub x0: u32,
    /// Top row.
    pub y0: u32,
    /// Width in pixels.
    pub w: u32,
    /// Height in pixels.
    pub h: u32,
}

/// What one tile produced.
#[derive(Clone, Debug, Default)]
pub struct TileOutput {
    /// Sum of radiance over samples, per tile pixel (row-major within the tile).
    pub radiance: Vec<Vec3>,
    /// Per tile pixel: sum over samples of the camera hit distance (0 for misses).
    pub depth: Vec<f32>,
    /// Per tile pixel: sum over samples of the shading normal facing the camera.
    pub normal: Vec<Vec3>,
    /// Per tile pixel: sum over samples of the diffuse albedo `k_d O_d`.
    pub albedo: Vec<Vec3>,
    /// Exact ray counts.
    pub counts: RayCounts,
    /// Time spent inside intersector calls.
    pub trace_time: Duration,
}

/// How a [`TileIntegrator`] traces, beyond what the scene and the effects plan say. The
/// default fills no AOVs and culls camera rays.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Settings {
    /// Fill the depth / normal / albedo sums of [`TileOutput`].
    pub aovs: bool,
    /// Resolve camera rays whose 4×4 pixel block sees no triangle without tracing them
    /// (only when the plan is gated); `false` traces every camera ray, for measuring what
    /// the culling saves. The image is the same either way.
    pub cull: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            aovs: false,
            cull: true,
        }
    }
}

/// Traces tiles of one scene with one intersector and one effects plan.
pub struct TileIntegrator<'a> {
    scene: &'a Scene,
    accel: &'a dyn Intersector,
    effects: &'a Effects,
    frame: CameraFrame,
    model: ShadingModel,
    terms: Terms,
    max_depth: u32,
    min_weight: f32,
    seed: u64,
    /// Strata per axis: `√n × √n` for a square sample count `n`, otherwise `n × 1`.
    strata: (u32, u32),
    /// Shading precision.
    precision: Precision,
    /// The point lights the plan keeps (`Effects::light_active`), in scene order.
    point_lights: Vec<ActiveLight<'a>>,
    /// Emissive meshes, when they light the scene.
    area_lights: Vec<AreaLight>,
    /// How they light it.
    area_mode: AreaLightMode,
    /// Samples per area light and shading point (1 for the point approximation).
    area_samples: u32,
    /// Their strata: `√N × √N` for a square `N`, otherwise `N × 1`.
    area_strata: (u32, u32),
    /// Which 4×4 pixel blocks can see geometry; camera rays elsewhere are not traced.
    /// `None` when geometry lies behind the eye (or culling is off): every block is traced.
    coverage: Option<Coverage>,
    /// Whether to fill the depth / normal / albedo sums.
    aovs: bool,
}

impl<'a> TileIntegrator<'a> {
    /// Prepares to trace `scene` with `accel` and the plan `effects`, as `settings` says.
    /// `None` if the camera is degenerate (a validated scene never is).
    pub fn new(
        scene: &'a Scene,
        accel: &'a dyn Intersector,
        effects: &'a Effects,
        settings: Settings,
    ) -> Option<Self> {
        let frame = scene.camera.frame()?;
        let area_samples = match scene.render.area_lights {
            AreaLightMode::Sampled => scene.render.area_light_samples.max(1),
            _ => 1,
        };
        Some(Self {
            scene,
            accel,
            effects,
            // Culling is part of the gating: the ungated plan traces every camera ray.
            coverage: if effects.gated && settings.cull {
                Coverage::build(scene, &frame)
            } else {
                None
            },
            frame,
            model: scene.render.model,
            terms: Terms {
                diffuse: effects.diffuse,
                specular: effects.specular,
            },
            max_depth: scene.render.max_depth,
            min_weight: scene.render.min_weight,
            seed: scene.render.seed,
            strata: strata(effects.spp),
            precision: scene.render.precision,
            point_lights: direct::active_lights(scene, effects),
            area_lights: if effects.area_lights {
                AreaLight::collect(scene)
            } else {
                Vec::new()
            },
            area_mode: scene.render.area_lights,
            area_samples,
            area_strata: strata(area_samples),
            aovs: settings.aovs,
        })
    }

    /// Traces one tile into `out` (resized and cleared here), using `scratch`'s buffers.
    pub fn trace_tile(&self, tile: Tile, scratch: &mut Scratch, out: &mut TileOutput) {
        self.reset(tile, out);
        let s = scratch;
        self.push_camera_wave(tile, s, &mut out.counts);
        let mut depth = 0;
        while !s.rays.is_empty() {
            self.intersect_wave(depth, s, out);
            self.shade_wave(depth, s, out);
            self.resolve_shadows(s, out);
            std::mem::swap(&mut s.rays, &mut s.next_rays);
            std::mem::swap(&mut s.paths, &mut s.next_paths);
            depth += 1;
        }
    }

    /// Sizes `out` for `tile` with every sum and counter at zero.
    fn reset(&self, tile: Tile, out: &mut TileOutput) {
        let npix = (tile.w * tile.h) as usize;
        out.radiance.clear();
        out.radiance.resize(npix, Vec3::ZERO);
        if self.aovs {
            out.depth.clear();
            out.depth.resize(npix, 0.0);
            out.normal.clear();
            out.normal.resize(npix, Vec3::ZERO);
            out.albedo.clear();
            out.albedo.resize(npix, Vec3::ZERO);
        }
        out.counts = RayCounts::new(self.scene.lights.len());
        out.trace_time = Duration::ZERO;
    }

    /// Intersects the wave's rays into `s.hits` in one batched call (camera rays as coherent
    /// packets).
    fn intersect_wave(&self, depth: u32, s: &mut Scratch, out: &mut TileOutput) {
        // Every entry is overwritten by the batch call: grow the buffer, never clear it.
        let n = s.rays.len();
        if s.hits.len() < n {
            s.hits.resize(n, None);
        }
        let t0 = Instant::now();
        let coherence = if depth == 0 {
            Coherence::Coherent
        } else {
            Coherence::Incoherent
        };
        self.accel
            .intersect_batch(&s.rays, &mut s.hits[..n], coherence);
        out.trace_time += t0.elapsed();
    }

    /// Shades every hit of the wave, which queues the next wave and the shadow rays.
    fn shade_wave(&self, depth: u32, s: &mut Scratch, out: &mut TileOutput) {
        s.next_rays.clear();
        s.next_paths.clear();
        s.shadow_rays.clear();
        s.shadow_pending.clear();
        for i in 0..s.rays.len() {
            let Some(hit) = s.hits[i] else { continue };
            let path = if depth == 0 {
                self.camera_path(i, s)
            } else {
                s.paths[i]
            };
            self.shade(
                depth,
                &s.rays[i],
                path,
                &hit,
                &mut ShadeOut {
                    radiance: &mut out.radiance,
                    counts: &mut out.counts,
                    next_rays: &mut s.next_rays,
                    next_paths: &mut s.next_paths,
                    shadow_rays: &mut s.shadow_rays,
                    shadow_pending: &mut s.shadow_pending,
                },
            );
            if depth == 0 && self.aovs {
                self.record_aovs(&s.rays[i], &hit, path.pixel as usize, out);
            }
        }
    }

    /// Traces the wave's shadow rays in one batched call and adds the radiance of those that
    /// reach their light.
    fn resolve_shadows(&self, s: &mut Scratch, out: &mut TileOutput) {
        if s.shadow_rays.is_empty() {
            return;
        }
        // Every entry is overwritten by the batch call: grow the buffer, never clear it.
        let m = s.shadow_rays.len();
        if s.occluded.len() < m {
            s.occluded.resize(m, false);
        }
        let t0 = Instant::now();
        self.accel
            .occluded_batch(&s.shadow_rays, &mut s.occluded[..m], Coherence::Incoherent);
        out.trace_time += t0.elapsed();
        for (p, &blocked) in s.shadow_pending.iter().zip(&s.occluded) {
            if p.light == AREA {
                out.counts.area_shadow += 1;
            } else {
                out.counts.shadow[p.light as usize] += 1;
            }
            if !blocked {
                out.radiance[p.pixel as usize] += p.radiance;
            }
        }
    }

    /// Whether the plan is [`Effects::ungated`]: rays are spawned even where they cannot
    /// contribute.
    #[inline]
    fn is_ungated(&self) -> bool {
        !self.effects.gated
    }
}
