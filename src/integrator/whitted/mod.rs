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
mod texture;
mod wave;

pub use wave::Scratch;
pub use wave::{MAX_SHADOW_PACKETS, MAX_WAVE};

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
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use wave::{ShadowQueue, Wave, AREA, SPARE_WAVES};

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
    /// The most rays a wave part held (at most [`Settings::max_wave`], or a pixel's camera
    /// samples when they are more).
    pub peak_wave: usize,
    /// The most rays of wave parts waiting their turn at once.
    pub peak_pending: usize,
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
    /// The most rays a wave part holds ([`MAX_WAVE`] by default; at least 1).
    pub max_wave: usize,
    /// The most packets the shadow queue holds before it is traced ([`MAX_SHADOW_PACKETS`]
    /// by default).
    pub max_shadow_packets: usize,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            isa: None,
            aovs: false,
            cull: true,
            max_wave: MAX_WAVE,
            max_shadow_packets: MAX_SHADOW_PACKETS,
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
    /// [`Settings::max_wave`].
    max_wave: usize,
    /// [`Settings::max_shadow_packets`].
    max_shadow_packets: usize,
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
            area_samples,
            area_strata: strata(area_samples),
            aovs: settings.aovs,
            isa,
            max_wave: settings.max_wave.max(1),
            max_shadow_packets: settings.max_shadow_packets,
        })
    }

    /// The instruction set the tiles are shaded with.
    pub fn isa(&self) -> Isa {
        self.isa
    }

    /// Traces one tile into `out` (resized and cleared here), using `scratch`'s buffers.
    /// Returns `false`, with `out` unfinished, when `cancel` is set before the tile is done:
    /// it is checked between wave parts, so that however deep a tile's ray tree goes, a
    /// cancelled render stops within one part.
    ///
    /// Memory: a wave part holds at most [`MAX_WAVE`] rays, the shadow queue at most
    /// [`MAX_SHADOW_PACKETS`] packets, and the parts waiting their turn at most
    /// `2 · MAX_WAVE` rays per depth level, whatever the scene's depth and branching.
    pub fn trace_tile(
        &self,
        tile: Tile,
        scratch: &mut Scratch,
        out: &mut TileOutput,
        cancel: Option<&AtomicBool>,
    ) -> bool {
        match self.isa {
            Isa::Avx512 => trace_avx512(self, tile, scratch, out, cancel),
            Isa::Avx2 => trace_avx2(self, tile, scratch, out, cancel),
            Isa::Baseline => self.trace_tile_body(tile, scratch, out, cancel),
        }
    }

    /// The wave loop, inlined into each instruction set's copy: the camera samples in parts
    /// of whole pixels, each traced depth first through its waves, each wave that outgrows
    /// [`MAX_WAVE`] split at pixel boundaries into parts traced one after another. A pixel's
    /// rays stay in one part as long as they fit, so its sums come out in the order of one
    /// wave per depth.
    #[inline(always)]
    fn trace_tile_body(
        &self,
        tile: Tile,
        s: &mut Scratch,
        out: &mut TileOutput,
        cancel: Option<&AtomicBool>,
    ) -> bool {
        self.reset(tile, out);
        self.list_camera_pixels(tile, s, &mut out.counts);
        let per_pixel = self.samples_per_pixel() as usize;
        let samples = s.camera_pixels.len() * per_pixel;
        // Whole pixels per part while a pixel's samples fit in one.
        let part = if per_pixel <= self.max_wave {
            (self.max_wave / per_pixel) * per_pixel
        } else {
            self.max_wave
        };
        let mut first = 0;
        while first < samples {
            let count = part.min(samples - first);
            self.push_camera_wave(first, count, s, &mut out.counts);
            first += count;
            let camera = std::mem::take(&mut s.wave);
            self.queue_parts(0, camera, s, out);
            while let Some((depth, wave)) = s.pending.pop() {
                if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
                    s.pending.clear();
                    return false;
                }
                out.peak_wave = out.peak_wave.max(wave.len());
                let spent = std::mem::replace(&mut s.wave, wave);
                if s.spare.len() < SPARE_WAVES {
                    s.spare.push(spent);
                }
                self.intersect_wave(depth, s, out);
                s.next.clear();
                s.shadows.clear();
                self.shade_wave(depth, s, out);
                let o = &mut *out;
                resolve_shadows(
                    self.accel,
                    &mut s.shadows,
                    &mut o.radiance,
                    &mut o.counts,
                    &mut o.trace_time,
                );
                if s.next.len() > 0 {
                    let next = std::mem::replace(&mut s.next, s.spare.pop().unwrap_or_default());
                    self.queue_parts(depth + 1, next, s, out);
                }
            }
        }
        true
    }

    /// Queues `wave` (of depth `depth`) in parts of at most [`MAX_WAVE`] rays, the first to
    /// be traced first.
    #[inline(always)]
    fn queue_parts(&self, depth: u32, wave: Wave, s: &mut Scratch, out: &mut TileOutput) {
        if wave.len() > self.max_wave {
            self.split_parts(depth, wave, s);
        } else {
            s.pending.push((depth, wave));
        }
        let pending = s.pending.iter().map(|(_, w)| w.len()).sum();
        out.peak_pending = out.peak_pending.max(pending);
    }

    /// Queues `wave`, longer than a part, in parts, the first on top.
    #[inline(never)]
    fn split_parts(&self, depth: u32, mut wave: Wave, s: &mut Scratch) {
        let mut ends = Vec::new();
        let mut start = 0;
        while start < wave.len() {
            let end = wave.part_end(start, self.max_wave);
            ends.push(end);
            start = end;
        }
        // Peel the parts off the back, so that the first ends up on top of the stack.
        let mut parts = Vec::with_capacity(ends.len());
        for w in ends.windows(2).rev() {
            let mut tail = Wave::default();
            wave.split_off_into(w[0], &mut tail);
            parts.push(tail);
        }
        wave.shrink_to(ends[0]);
        for part in parts {
            s.pending.push((depth, part));
        }
        s.pending.push((depth, wave));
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
        out.peak_wave = 0;
        out.peak_pending = 0;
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

    /// Whether the plan is [`Effects::ungated`]: rays are spawned even where they cannot
    /// contribute.
    #[inline]
    fn is_ungated(&self) -> bool {
        !self.effects.gated
    }
}

/// Traces the queued shadow rays in one call, adds the radiance of those that reach their
/// light to `radiance` in the order they were committed, counts them, and empties the queue.
/// Scalar work around one intersector call: compiled once, not per instruction set.
#[inline(never)]
fn resolve_shadows(
    accel: &dyn Intersector,
    q: &mut ShadowQueue,
    radiance: &mut [Vec3],
    counts: &mut RayCounts,
    trace_time: &mut Duration,
) {
    if q.len() == 0 {
        q.clear();
        return;
    }
    q.size_masks();
    let packets = q.rays.len();
    let t0 = Instant::now();
    accel.occluded_packets(
        &q.rays,
        &q.active,
        &mut q.occluded[..packets],
        Coherence::Incoherent,
    );
    *trace_time += t0.elapsed();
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
    // Only the lanes whose ray got through add light: their bits are visited in lane order,
    // which is the order of the loops over every lane they replace.
    let through = |k: usize| q.active[k] & !q.occluded[k];
    let mut add = |k: usize, i: u32| {
        radiance[q.pixel[k][i as usize] as usize] += q.radiance[k].get(i as usize);
    };
    for g in &q.groups {
        let packets = g.start as usize..(g.start + g.len) as usize;
        if g.lane_major {
            let lanes = packets.clone().fold(0, |m, k| m | through(k));
            for i in set_bits(lanes) {
                for k in packets.clone() {
                    if through(k) & (1 << i) != 0 {
                        add(k, i);
                    }
                }
            }
        } else {
            for k in packets {
                for i in set_bits(through(k)) {
                    add(k, i);
                }
            }
        }
    }
    q.clear();
}

/// The indices of the bits set in `m`, lowest first.
#[inline(always)]
fn set_bits(mut m: crate::ray::LaneMask) -> impl Iterator<Item = u32> {
    std::iter::from_fn(move || {
        (m != 0).then(|| {
            let i = m.trailing_zeros();
            m &= m - 1;
            i
        })
    })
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
// and falls back to the baseline copy on a CPU without it (never the case: `Isa::detected`
// asks the CPU for the same features, `Isa::AVX512_FEATURES` and `Isa::AVX2_FEATURES`: the
// `multiversion` crate adds Ice Lake's AVX-512 extensions to the AVX-512 target below).
// A function the compiler keeps out of line is compiled for the baseline instead, whatever
// calls it: in lane code that is how closures end up, given to a library helper
// (`bool::then`, `Option::map_or`, `Iterator::fold` over a range) or called from two places,
// so lane code uses `if`, `match` and `for` loops there. The test `lane_code` of the command
// line's crate lists the calls out of both copies and allows only the expected ones: the
// intersector, `resolve_shadows`, the texture lookups, AOVs and double-precision lights,
// splitting a wave, the rare saturation path, timing, and the standard library's cold paths.
#[multiversion(targets(
    "x86_64+avx512f+avx512vl+avx512bw+avx512dq+avx2+fma+bmi1+bmi2+lzcnt+popcnt"
))]
fn trace_avx512(
    it: &TileIntegrator<'_>,
    tile: Tile,
    s: &mut Scratch,
    out: &mut TileOutput,
    cancel: Option<&AtomicBool>,
) -> bool {
    it.trace_tile_body(tile, s, out, cancel)
}

#[multiversion(targets("x86_64+avx2+fma+bmi1+bmi2+lzcnt+popcnt"))]
fn trace_avx2(
    it: &TileIntegrator<'_>,
    tile: Tile,
    s: &mut Scratch,
    out: &mut TileOutput,
    cancel: Option<&AtomicBool>,
) -> bool {
    it.trace_tile_body(tile, s, out, cancel)
}
