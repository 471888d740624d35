//! The Whitted integrator, traced as a wavefront per tile.
//!
//! Instead of one recursive ray at a time, a tile is traced in waves: all camera rays of
//! the tile go through one batched intersector call (so Embree's 16-wide packets do the
//! work), every hit is shaded, the shadow rays of the whole wave go through one batched
//! occlusion call, and the reflection and refraction rays form the next wave, up to the
//! maximum depth. All buffers live in a [`Scratch`] that is reused from tile to tile, so
//! per-ray work allocates nothing.
//!
//! Shadows: one occlusion ray per light per shading point, from the robustly offset hit
//! point towards the light, ending just short of it. Every surface is an opaque occluder for
//! shadow rays, including transmissive ones (`k_t > 0`): a glass object casts a full shadow,
//! as in Whitted's original model without shadow attenuation. Light through glass is not
//! simulated (it would need caustics).

use super::{Effects, RayCounts};
use crate::accel::Intersector;
use crate::ray::{Coherence, Hit, Ray};
use crate::scene::{CameraFrame, Scene, ShadingModel};
use crate::shading::{local_brdf_term, offset_ray_origin, reflect, refract, Terms};
use glam::Vec3;
use std::time::{Duration, Instant};

/// Radiance contributions are saturated here, so that huge intensities cannot overflow a
/// pixel's sum to infinity (1e30 · 10^4 samples is still finite).
const MAX_CONTRIBUTION: f32 = 1e30;

/// Shadow rays end this fraction short of the light, so a light sitting on a surface is not
/// shadowed by it (about 8 ulps of 1).
const SHADOW_END: f32 = 1.0 - 1.0 / (1 << 20) as f32;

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

#[derive(Clone, Copy, Debug)]
struct Path {
    /// Pixel index within the tile.
    pixel: u32,
    /// Product of k_r / k_t along the path.
    weight: f32,
}

#[derive(Clone, Copy, Debug)]
struct PendingShadow {
    pixel: u32,
    light: u32,
    radiance: Vec3,
}

/// Reusable per-thread buffers for tracing tiles.
#[derive(Default)]
pub struct Scratch {
    rays: Vec<Ray>,
    paths: Vec<Path>,
    hits: Vec<Option<Hit>>,
    next_rays: Vec<Ray>,
    next_paths: Vec<Path>,
    shadow_rays: Vec<Ray>,
    shadow_pending: Vec<PendingShadow>,
    occluded: Vec<bool>,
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
    /// Whether to fill the depth / normal / albedo sums.
    pub aovs: bool,
}

/// One 64-bit hash of a sample's identity (SplitMix64 finaliser): the same sample gets the
/// same jitter in every run and on every thread.
#[inline]
fn hash(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[inline]
fn unit_floats(h: u64) -> (f32, f32) {
    let a = (h >> 40) as f32 * (1.0 / (1u64 << 24) as f32);
    let b = ((h >> 16) & 0xFF_FFFF) as f32 * (1.0 / (1u64 << 24) as f32);
    (a, b)
}

#[inline]
fn saturate(c: Vec3, counts: &mut RayCounts) -> Vec3 {
    if c.is_finite() && c.max_element() <= MAX_CONTRIBUTION {
        return c;
    }
    counts.nonfinite += 1;
    Vec3::select(
        c.is_nan_mask(),
        Vec3::ZERO,
        c.clamp(
            Vec3::splat(-MAX_CONTRIBUTION),
            Vec3::splat(MAX_CONTRIBUTION),
        ),
    )
}

impl<'a> TileIntegrator<'a> {
    /// Prepares to trace `scene` with `accel` and the plan `effects`. `None` if the camera is
    /// degenerate (a validated scene never is).
    pub fn new(scene: &'a Scene, accel: &'a dyn Intersector, effects: &'a Effects) -> Option<Self> {
        Some(Self {
            scene,
            accel,
            effects,
            frame: scene.camera.frame()?,
            model: scene.render.model,
            terms: Terms {
                diffuse: effects.diffuse,
                specular: effects.specular,
            },
            max_depth: scene.render.max_depth,
            min_weight: scene.render.min_weight,
            seed: scene.render.seed,
            strata: {
                let n = effects.spp.max(1);
                let r = (n as f64).sqrt() as u32;
                if r * r == n {
                    (r, r)
                } else {
                    (n, 1)
                }
            },
            aovs: false,
        })
    }

    /// Pushes the camera rays of pixel `(px, py)` (tile pixel index `pixel`): `spp` jittered,
    /// stratified samples, or the pixel centre without antialiasing. Directions are not
    /// normalised here (the backends do not need it); shading normalises at hits only.
    #[inline]
    fn push_camera_rays(&self, px: u32, py: u32, pixel: u32, s: &mut Scratch) {
        let path = Path { pixel, weight: 1.0 };
        if !self.effects.antialiasing {
            s.rays.push(
                self.frame
                    .ray_unnormalized(px as f32 + 0.5, py as f32 + 0.5),
            );
            s.paths.push(path);
            return;
        }
        let n = self.effects.spp;
        let (sx, sy) = self.strata;
        let (inv_x, inv_y) = (1.0 / sx as f32, 1.0 / sy as f32);
        // One hash per sample of (seed, pixel, sample): the same jitter on every thread.
        let base = (py as u64 * self.scene.camera.width as u64 + px as u64) * n as u64;
        let mut k = 0u64;
        for cy in 0..sy {
            for cx in 0..sx {
                let (jx, jy) = unit_floats(hash(self.seed ^ (base + k)));
                let x = px as f32 + (cx as f32 + jx) * inv_x;
                let y = py as f32 + (cy as f32 + jy) * inv_y;
                s.rays.push(self.frame.ray_unnormalized(x, y));
                s.paths.push(path);
                k += 1;
            }
        }
    }

    /// Traces one tile into `out` (resized and cleared here), using `scratch`'s buffers.
    pub fn trace_tile(&self, tile: Tile, scratch: &mut Scratch, out: &mut TileOutput) {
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

        // Camera rays in 4×4 pixel blocks, so that each 16-wide packet is coherent.
        let s = scratch;
        s.rays.clear();
        s.paths.clear();
        for by in (0..tile.h).step_by(4) {
            for bx in (0..tile.w).step_by(4) {
                for y in by..(by + 4).min(tile.h) {
                    for x in bx..(bx + 4).min(tile.w) {
                        self.push_camera_rays(tile.x0 + x, tile.y0 + y, y * tile.w + x, s);
                    }
                }
            }
        }
        out.counts.camera = s.rays.len() as u64;

        let mut depth = 0;
        while !s.rays.is_empty() {
            s.hits.clear();
            s.hits.resize(s.rays.len(), None);
            let t0 = Instant::now();
            let coherence = if depth == 0 {
                Coherence::Coherent
            } else {
                Coherence::Incoherent
            };
            self.accel.intersect_batch(&s.rays, &mut s.hits, coherence);
            out.trace_time += t0.elapsed();

            s.next_rays.clear();
            s.next_paths.clear();
            s.shadow_rays.clear();
            s.shadow_pending.clear();
            for i in 0..s.rays.len() {
                let Some(hit) = s.hits[i] else { continue };
                self.shade(
                    depth,
                    &s.rays[i],
                    s.paths[i],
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
                    self.record_aovs(&s.rays[i], &hit, s.paths[i].pixel as usize, out);
                }
            }

            if !s.shadow_rays.is_empty() {
                s.occluded.clear();
                s.occluded.resize(s.shadow_rays.len(), false);
                let t0 = Instant::now();
                self.accel
                    .occluded_batch(&s.shadow_rays, &mut s.occluded, Coherence::Incoherent);
                out.trace_time += t0.elapsed();
                for (p, &blocked) in s.shadow_pending.iter().zip(&s.occluded) {
                    out.counts.shadow[p.light as usize] += 1;
                    if !blocked {
                        out.radiance[p.pixel as usize] += p.radiance;
                    }
                }
            }

            std::mem::swap(&mut s.rays, &mut s.next_rays);
            std::mem::swap(&mut s.paths, &mut s.next_paths);
            depth += 1;
        }
    }

    fn record_aovs(&self, ray: &Ray, hit: &Hit, pixel: usize, out: &mut TileOutput) {
        let mesh = &self.scene.meshes[hit.geom_id as usize];
        let m = &self.scene.materials[mesh.material as usize];
        let n = if hit.normal.dot(ray.dir) > 0.0 {
            -hit.normal
        } else {
            hit.normal
        };
        out.depth[pixel] += hit.t * ray.dir.length();
        out.normal[pixel] += n;
        out.albedo[pixel] += m.kd * m.diffuse_color;
    }

    /// Shades one hit: adds its local light (or queues it behind a shadow ray) and queues
    /// the reflection and refraction rays of the next wave.
    #[inline]
    fn shade(&self, depth: u32, ray: &Ray, path: Path, hit: &Hit, o: &mut ShadeOut<'_>) {
        let scene = self.scene;
        let fx = self.effects;
        let mesh = &scene.meshes[hit.geom_id as usize];
        let m = &scene.materials[mesh.material as usize];
        let [i0, i1, i2] = mesh.triangles[hit.prim_id as usize];
        let (b0, b1, b2) = (1.0 - hit.u - hit.v, hit.u, hit.v);
        // Barycentric reconstruction: error of a few ulps of the vertices, not of t.
        let p = mesh.positions[i0 as usize] * b0
            + mesh.positions[i1 as usize] * b1
            + mesh.positions[i2 as usize] * b2;
        let dir = ray.dir.normalize();
        let front = hit.normal.dot(dir) < 0.0;
        // Geometric normal on the side the ray came from.
        let ng = if front { hit.normal } else { -hit.normal };
        let v = -dir;
        // Shading normal: interpolated if the mesh has normals, turned to the viewer's side;
        // if it still faces away from the viewer (interpolation bent it below the
        // surface), the geometric normal is used instead (no black speckles, no light from
        // behind).
        let ns = match &mesh.normals {
            Some(nrm) => {
                let n = (nrm[i0 as usize] * b0 + nrm[i1 as usize] * b1 + nrm[i2 as usize] * b2)
                    .normalize_or_zero();
                let n = if n.dot(ng) < 0.0 { -n } else { n };
                if n.dot(v) > 0.0 {
                    n
                } else {
                    ng
                }
            }
            None => ng,
        };
        let w = path.weight;
        let pixel = path.pixel as usize;

        if fx.ambient && m.ka > 0.0 {
            let c = saturate(w * m.ka * scene.ambient * m.diffuse_color, o.counts);
            o.radiance[pixel] += c;
        }
        if fx.emission {
            let c = saturate(w * m.emission, o.counts);
            o.radiance[pixel] += c;
        }

        if fx.diffuse || fx.specular {
            let mut shadow_origin = None;
            for (li, light) in scene.lights.iter().enumerate() {
                if !fx.light_active[li] {
                    continue;
                }
                let to_light = light.position - p;
                // Scaled by its largest component before squaring, so that |L|² neither
                // underflows (a light 1e-22 above the point: d² subnormal, L off unit length
                // by 2%, N·L > 1) nor overflows (a light 1e20 away would be skipped):
                // tests/stability/extreme.rs.
                let big = to_light.abs().max_element();
                if !(big > 0.0 && big.is_finite()) {
                    // The light sits at the shading point: no direction, no contribution.
                    continue;
                }
                let u = to_light / big;
                let len = u.length();
                let d = big * len;
                let l = u / len;
                // A light behind the geometric surface contributes nothing.
                if ng.dot(l) <= 0.0 {
                    continue;
                }
                let n_dot_l = ns.dot(l);
                if n_dot_l <= 0.0 {
                    continue;
                }
                let term = local_brdf_term(m, self.model, self.terms, ns, l, v, n_dot_l);
                if term == Vec3::ZERO && !self.is_ungated() {
                    continue;
                }
                let f_att = if fx.attenuation[li] {
                    light.attenuation.factor(d)
                } else {
                    1.0
                };
                let c = saturate(w * f_att * light.intensity * term, o.counts);
                if fx.shadows[li] {
                    let origin = *shadow_origin.get_or_insert_with(|| offset_ray_origin(p, ng));
                    o.shadow_rays.push(Ray::segment(
                        origin,
                        light.position - origin,
                        0.0,
                        SHADOW_END,
                    ));
                    o.shadow_pending.push(PendingShadow {
                        pixel: path.pixel,
                        light: li as u32,
                        radiance: c,
                    });
                } else {
                    o.radiance[pixel] += c;
                }
            }
        }

        if depth >= self.max_depth {
            return;
        }
        if fx.reflection && (m.kr > 0.0 || self.is_ungated()) {
            let wr = w * m.kr;
            if wr >= self.min_weight || self.is_ungated() {
                self.push_reflection(p, dir, ns, ng, wr, path.pixel, o);
            } else {
                o.counts.cut_off += 1;
            }
        }
        if fx.refraction && (m.kt > 0.0 || self.is_ungated()) {
            let wt = w * m.kt;
            if wt >= self.min_weight || self.is_ungated() {
                // Inside or outside is decided by the geometric normal: entering when the ray
                // meets the front (winding) side.
                let eta = if front { 1.0 / m.ior } else { m.ior };
                let t = refract(dir, ns, eta)
                    .filter(|t| t.dot(ng) < 0.0)
                    .or_else(|| refract(dir, ng, eta).filter(|t| t.dot(ng) < 0.0));
                match t {
                    Some(t) => {
                        o.next_rays.push(Ray::new(offset_ray_origin(p, -ng), t));
                        o.next_paths.push(Path {
                            pixel: path.pixel,
                            weight: wt,
                        });
                        o.counts.refraction += 1;
                    }
                    None => {
                        // Total internal reflection: the transmitted energy is reflected.
                        o.counts.total_internal_reflections += 1;
                        self.push_reflection(p, dir, ns, ng, wt, path.pixel, o);
                    }
                }
            } else {
                o.counts.cut_off += 1;
            }
        }
    }

    #[inline]
    #[allow(clippy::too_many_arguments)]
    fn push_reflection(
        &self,
        p: Vec3,
        dir: Vec3,
        ns: Vec3,
        ng: Vec3,
        weight: f32,
        pixel: u32,
        o: &mut ShadeOut<'_>,
    ) {
        let mut r = reflect(dir, ns);
        if r.dot(ng) <= 0.0 {
            // The shading normal would send the ray into the surface.
            r = reflect(dir, ng);
        }
        o.next_rays
            .push(Ray::new(offset_ray_origin(p, ng), r.normalize()));
        o.next_paths.push(Path { pixel, weight });
        o.counts.reflection += 1;
    }

    #[inline]
    fn is_ungated(&self) -> bool {
        !self.effects.gated
    }
}

struct ShadeOut<'b> {
    radiance: &'b mut [Vec3],
    counts: &'b mut RayCounts,
    next_rays: &'b mut Vec<Ray>,
    next_paths: &'b mut Vec<Path>,
    shadow_rays: &'b mut Vec<Ray>,
    shadow_pending: &'b mut Vec<PendingShadow>,
}
