//! The Whitted integrator, traced as a wavefront per tile: its configuration and the wave
//! loop that drives the parts.
//!
//! Instead of one recursive ray at a time, a tile is traced in waves: all camera rays of
//! the tile go through one intersector call in 16-lane packets (Embree's widest), every hit
//! is shaded 16 at a time in vector lanes, the shadow rays of the whole wave go through one
//! occlusion call, and the reflection and refraction rays form the next wave, up to the
//! maximum depth. Rays, hits and shadow rays are kept as arrays per field, in the packet
//! layout the intersector takes. All buffers live in a [`Scratch`] that is reused from tile
//! to tile, so per-ray work allocates nothing.
//!
//! The whole tile loop is compiled for baseline x86-64, AVX2 and AVX-512 and runs on the
//! best the CPU has ([`Isa`]); every path renders the same image, bit for bit.
//!
//! The parts: `camera` makes the first wave, `shade` gathers hits into lanes and commits
//! their light and next-wave rays (`direct` for the lights in lanes, `direct_f64` for double
//! precision, `secondary` for reflection and refraction), `wave` holds the buffers,
//! `sampling` the sample hash and strata.

mod camera;
mod direct;
mod direct_f64;
mod sampling;
mod secondary;
mod shade;
mod wave;

pub use wave::Scratch;

use super::coverage::Coverage;
use super::isa::Isa;
use super::lights::AreaLight;
use super::{Effects, RayCounts};
use crate::accel::Intersector;
use crate::ray::{packets_for, Coherence, HitPacket};
use crate::scene::{AreaLightMode, CameraFrame, Precision, Scene, ShadingModel};
use crate::shading::Terms;
use direct::ActiveLight;
use glam::Vec3;
use multiversion::multiversion;
use sampling::{strata, strata_cells};
use std::time::{Duration, Instant};
use wave::AREA;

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
/// default fills no AOVs, culls camera rays and runs on the best instruction set the CPU has.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Settings {
    /// The instruction set to shade with; `None` for `WHITTED_ISA` or else the best the CPU
    /// has ([`Isa::resolve`]).
    pub isa: Option<Isa>,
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
            isa: None,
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
    /// Per camera sample index `k`: its stratum's cell `(k mod sx, k div sx)` as floats.
    strata_cells: Vec<[f32; 2]>,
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
    /// Every light a shading point sees, in commit order.
    light_jobs: Vec<direct::LightJob>,
    /// Which 4×4 pixel blocks can see geometry; camera rays elsewhere are not traced.
    /// `None` when geometry lies behind the eye (or culling is off): every block is traced.
    coverage: Option<Coverage>,
    /// Whether to fill the depth / normal / albedo sums.
    aovs: bool,
    /// The instruction set the tiles are shaded with.
    isa: Isa,
}

impl<'a> TileIntegrator<'a> {
    /// Prepares to trace `scene` with `accel` and the plan `effects`, as `settings` says.
    ///
    /// # Errors
    /// [`IntegratorError::DegenerateCamera`] if the camera has no frame (a validated scene
    /// never has), [`IntegratorError::Isa`] if `WHITTED_ISA` names no instruction set.
    pub fn new(
        scene: &'a Scene,
        accel: &'a dyn Intersector,
        effects: &'a Effects,
        settings: Settings,
    ) -> Result<Self, IntegratorError> {
        let frame = scene
            .camera
            .frame()
            .ok_or(IntegratorError::DegenerateCamera)?;
        let isa = Isa::resolve(settings.isa)?;
        let area_samples = match scene.render.area_lights {
            AreaLightMode::Sampled => scene.render.area_light_samples.max(1),
            _ => 1,
        };
        let point_lights = direct::active_lights(scene, effects);
        let area_lights = if effects.area_lights {
            AreaLight::collect(scene)
        } else {
            Vec::new()
        };
        let light_jobs = direct::light_jobs(
            point_lights.len(),
            area_lights.len(),
            scene.render.area_lights,
            area_samples,
        );
        Ok(Self {
            scene,
            accel,
            light_jobs,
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
            strata_cells: strata_cells(effects.spp),
            precision: scene.render.precision,
            point_lights,
            area_lights,
            area_mode: scene.render.area_lights,
            area_samples,
            area_strata: strata(area_samples),
            aovs: settings.aovs,
            isa,
        })
    }

    /// The instruction set the tiles are shaded with.
    pub fn isa(&self) -> Isa {
        self.isa
    }

    /// Traces one tile into `out` (resized and cleared here), using `scratch`'s buffers.
    pub fn trace_tile(&self, tile: Tile, scratch: &mut Scratch, out: &mut TileOutput) {
        match self.isa {
            Isa::Avx512 => trace_avx512(self, tile, scratch, out),
            Isa::Avx2 => trace_avx2(self, tile, scratch, out),
            Isa::Baseline => self.trace_tile_body(tile, scratch, out),
        }
    }

    /// The wave loop, inlined into each instruction set's copy.
    #[inline(always)]
    fn trace_tile_body(&self, tile: Tile, s: &mut Scratch, out: &mut TileOutput) {
        self.reset(tile, out);
        self.push_camera_wave(tile, s, &mut out.counts);
        let mut depth = 0;
        while s.wave.len() > 0 {
            self.intersect_wave(depth, s, out);
            s.next.clear();
            s.shadows.clear();
            self.shade_wave(depth, s, out);
            self.resolve_shadows(s, out);
            std::mem::swap(&mut s.wave, &mut s.next);
            depth += 1;
        }
    }

    /// Sizes `out` for `tile` with every sum and counter at zero.
    #[inline(always)]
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

    /// Intersects the wave's rays into `s.hits` in one call (camera rays as coherent
    /// packets).
    #[inline(always)]
    fn intersect_wave(&self, depth: u32, s: &mut Scratch, out: &mut TileOutput) {
        // Every used lane is overwritten by the call: grow the buffer, never clear it.
        let n = s.wave.len();
        if s.hits.len() < packets_for(n) {
            s.hits.resize(packets_for(n), HitPacket::default());
        }
        let coherence = if depth == 0 {
            Coherence::Coherent
        } else {
            Coherence::Incoherent
        };
        let t0 = Instant::now();
        self.accel
            .intersect_packets(&s.wave.rays, n, &mut s.hits, coherence);
        out.trace_time += t0.elapsed();
    }

    /// Traces the wave's shadow rays in one call and adds the radiance of those that reach
    /// their light, in the order they were committed.
    #[inline(always)]
    fn resolve_shadows(&self, s: &mut Scratch, out: &mut TileOutput) {
        let q = &mut s.shadows;
        if q.len() == 0 {
            return;
        }
        q.size_masks();
        let packets = q.rays.len();
        let t0 = Instant::now();
        self.accel.occluded_packets(
            &q.rays,
            &q.active,
            &mut q.occluded[..packets],
            Coherence::Incoherent,
        );
        out.trace_time += t0.elapsed();
        let counts = &mut out.counts;
        let mut count = |light: u32, rays: u32| match light {
            AREA => counts.area_shadow += rays as u64,
            light => counts.shadow[light as usize] += rays as u64,
        };
        for g in &q.groups {
            let packets = g.start as usize..(g.start + g.len) as usize;
            if g.lane_major {
                // One light per packet.
                for k in packets.clone() {
                    count(q.light[k][0], q.active[k].count_ones());
                }
            } else {
                for k in packets.clone() {
                    for i in 0..q.active[k].count_ones() as usize {
                        count(q.light[k][i], 1);
                    }
                }
            }
        }
        let mut add = |k: usize, i: usize| {
            if q.active[k] & !q.occluded[k] & (1 << i) != 0 {
                out.radiance[q.pixel[k][i] as usize] += q.radiance[k].get(i);
            }
        };
        for g in &q.groups {
            let packets = g.start as usize..(g.start + g.len) as usize;
            if g.lane_major {
                for i in 0..crate::ray::LANES {
                    for k in packets.clone() {
                        add(k, i);
                    }
                }
            } else {
                for k in packets {
                    for i in 0..crate::ray::LANES {
                        add(k, i);
                    }
                }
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

/// Why a [`TileIntegrator`] cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IntegratorError {
    /// The camera has no valid frame.
    #[error("the camera is degenerate: look_at equals the position, up is parallel to the view direction, fov is outside (0, 180) or the image is empty")]
    DegenerateCamera,
    /// `WHITTED_ISA` names no instruction set.
    #[error(transparent)]
    Isa(#[from] crate::UnknownName),
}

// The tile loop once per instruction set: everything it calls is `#[inline(always)]`, so the
// lane code is compiled for the target's vector width. Each copy checks its target once more
// and falls back to the baseline copy on a CPU without it (never the case: `Isa::resolve`
// caps the request at the CPU).
#[multiversion(targets(
    "x86_64+avx512f+avx512vl+avx512bw+avx512dq+avx2+fma+bmi1+bmi2+lzcnt+popcnt"
))]
fn trace_avx512(it: &TileIntegrator<'_>, tile: Tile, s: &mut Scratch, out: &mut TileOutput) {
    it.trace_tile_body(tile, s, out)
}

#[multiversion(targets("x86_64+avx2+fma+bmi1+bmi2+lzcnt+popcnt"))]
fn trace_avx2(it: &TileIntegrator<'_>, tile: Tile, s: &mut Scratch, out: &mut TileOutput) {
    it.trace_tile_body(tile, s, out)
}
