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

use super::coverage::Coverage;
use super::lights::AreaLight;
use super::{Effects, RayCounts};
use crate::accel::Intersector;
use crate::ray::{Coherence, Hit, Ray};
use crate::scene::{AreaLightMode, CameraFrame, Material, Precision, Scene, ShadingModel};
use crate::shading::{offset_ray_origin, reflect, refract, triangle_scale, Terms};
use glam::Vec3;
use std::time::{Duration, Instant};

/// Radiance contributions are saturated here, so that huge intensities cannot overflow a
/// pixel's sum to infinity (1e30 · 10^4 samples is still finite).
const MAX_CONTRIBUTION: f32 = 1e30;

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
    /// Identity of the path for random numbers (area-light samples): derived from the seed,
    /// the pixel and the sample, then from the parent path, so that it does not depend on
    /// threads or tiles.
    key: u64,
}

/// Where a ray hit, as the direct-lighting and reflection code need it (single precision; the double
/// precision path recomputes what it needs from the mesh).
struct Surface {
    p: Vec3,
    ng: Vec3,
    ns: Vec3,
    v: Vec3,
    b: (f32, f32, f32),
    tri: [u32; 3],
    mesh: u32,
    /// Largest coordinate magnitude of the hit triangle, for offsetting spawned rays.
    scale: f32,
}

#[derive(Clone, Copy, Debug)]
struct PendingShadow {
    pixel: u32,
    /// Index of the point light, or `AREA` for an area-light sample.
    light: u32,
    radiance: Vec3,
}

/// `PendingShadow::light` of area-light samples.
const AREA: u32 = u32::MAX;

/// How a light's contribution falls off with distance.
#[derive(Clone, Copy)]
enum Falloff<'a> {
    /// Factor 1: no arithmetic at all (attenuation (1, 0, 0), or switched off).
    None,
    /// The lecture's `1 / (c1 + c2 d + c3 d²)`, clamped or not.
    Lecture(&'a crate::scene::Attenuation),
    /// `1 / d²`: physical point lights and area-light samples.
    InverseSquare,
}

/// A point light as the direct-lighting loop uses it, with the effects plan's decisions for
/// it made once per render instead of once per shading point.
#[derive(Clone, Copy)]
struct ActiveLight<'a> {
    position: Vec3,
    intensity: Vec3,
    falloff: Falloff<'a>,
    shadows: bool,
    /// Index in `Scene::lights`, for the per-light ray counts.
    index: u32,
}

/// Reusable per-thread buffers for tracing tiles.
#[derive(Default)]
pub struct Scratch {
    rays: Vec<Ray>,
    /// Paths of the rays of a wave after the first (camera rays imply theirs).
    paths: Vec<Path>,
    /// Per camera pixel, in generation order: its tile pixel index and its first sample's
    /// global index.
    camera_pixels: Vec<(u32, u64)>,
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
    /// `None` when geometry lies behind the eye (or gating is off): every block is traced.
    coverage: Option<Coverage>,
    /// Whether to fill the depth / normal / albedo sums.
    pub aovs: bool,
}

// One 64-bit hash of a sample's identity: the same sample gets the same jitter in every run
// and on every thread.
use crate::rng::mix64 as hash;

/// Strata for `n` samples: `√n × √n` when `n` is a perfect square, otherwise `n × 1`.
fn strata(n: u32) -> (u32, u32) {
    let n = n.max(1);
    let r = (n as f64).sqrt().round() as u32;
    if r * r == n {
        (r, r)
    } else {
        (n, 1)
    }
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
            coverage: if effects.gated {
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
            point_lights: scene
                .lights
                .iter()
                .enumerate()
                .filter(|&(i, _)| effects.light_active[i])
                .map(|(i, l)| ActiveLight {
                    position: l.position,
                    intensity: l.intensity,
                    falloff: if effects.attenuation[i] {
                        Falloff::Lecture(&l.attenuation)
                    } else {
                        Falloff::None
                    },
                    shadows: effects.shadows[i],
                    index: i as u32,
                })
                .collect(),
            area_lights: if effects.area_lights {
                AreaLight::collect(scene)
            } else {
                Vec::new()
            },
            area_mode: scene.render.area_lights,
            area_samples,
            area_strata: strata(area_samples),
            aovs: false,
        })
    }

    /// Traces every camera ray, also in pixel blocks that no triangle covers (for measuring
    /// what the culling saves; the image is the same).
    pub fn trace_every_camera_ray(&mut self) {
        self.coverage = None;
    }

    /// Pushes the camera rays of pixel `(px, py)` (tile pixel index `pixel`): `spp` jittered,
    /// stratified samples, or the pixel centre without antialiasing. Directions are not
    /// normalised here (the backends do not need it); shading normalises at hits only.
    #[inline]
    fn push_camera_rays(&self, px: u32, py: u32, pixel: u32, s: &mut Scratch) {
        let n = self.effects.spp;
        // One hash per sample of (seed, pixel, sample): the same jitter on every thread.
        let base = (py as u64 * self.scene.camera.width as u64 + px as u64) * n as u64;
        // The path of a camera ray is implied by its index: pixel = index / spp (see
        // `camera_path`), so only the ray is stored.
        s.camera_pixels.push((pixel, base));
        if !self.effects.antialiasing {
            s.rays.push(
                self.frame
                    .ray_unnormalized(px as f32 + 0.5, py as f32 + 0.5),
            );
            return;
        }
        let (sx, sy) = self.strata;
        let (inv_x, inv_y) = (1.0 / sx as f32, 1.0 / sy as f32);
        let mut k = 0u64;
        for cy in 0..sy {
            for cx in 0..sx {
                let (jx, jy) = unit_floats(hash(self.seed ^ (base + k)));
                let x = px as f32 + (cx as f32 + jx) * inv_x;
                let y = py as f32 + (cy as f32 + jy) * inv_y;
                s.rays.push(self.frame.ray_unnormalized(x, y));
                k += 1;
            }
        }
    }

    /// The path of camera ray `i` of the tile: its pixel from the order the rays were
    /// generated in, weight 1, and the same key the jitter was drawn from.
    #[inline]
    fn camera_path(&self, i: usize, s: &Scratch) -> Path {
        let n = self.effects.spp as usize;
        let (pixel, base) = s.camera_pixels[i / n];
        Path {
            pixel,
            weight: 1.0,
            key: hash(self.seed ^ (base + (i % n) as u64)),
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
        s.camera_pixels.clear();
        // Blocks that cannot see geometry trace nothing (their pixels stay black).
        let spp = self.effects.spp as u64;
        for by in (0..tile.h).step_by(4) {
            for bx in (0..tile.w).step_by(4) {
                let (bw, bh) = (4.min(tile.w - bx), 4.min(tile.h - by));
                let (x, y) = (tile.x0 + bx, tile.y0 + by);
                if self
                    .coverage
                    .as_ref()
                    .is_some_and(|c| !c.covered(x, y, x + bw, y + bh))
                {
                    let pixels = (bw * bh) as u64;
                    out.counts.camera_culled += pixels * spp;
                    continue;
                }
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

            s.next_rays.clear();
            s.next_paths.clear();
            s.shadow_rays.clear();
            s.shadow_pending.clear();
            for i in 0..n {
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

            if !s.shadow_rays.is_empty() {
                // Every entry is overwritten by the batch call: grow the buffer, never clear it.
                let m = s.shadow_rays.len();
                if s.occluded.len() < m {
                    s.occluded.resize(m, false);
                }
                let t0 = Instant::now();
                self.accel.occluded_batch(
                    &s.shadow_rays,
                    &mut s.occluded[..m],
                    Coherence::Incoherent,
                );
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
        let (a, b, c) = (
            mesh.positions[i0 as usize],
            mesh.positions[i1 as usize],
            mesh.positions[i2 as usize],
        );
        let p = a * b0 + b * b1 + c * b2;
        let scale = triangle_scale(a, b, c);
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

        let surface = Surface {
            p,
            ng,
            ns,
            v,
            b: (b0, b1, b2),
            tri: [i0, i1, i2],
            mesh: hit.geom_id,
            scale,
        };
        if fx.diffuse || fx.specular {
            match self.precision {
                Precision::F32 => self.direct_single(&surface, m, path, depth, o),
                Precision::F64 => self.direct_double(&surface, m, path, depth, o),
            }
        }

        if depth >= self.max_depth {
            return;
        }
        if fx.reflection && (m.kr > 0.0 || self.is_ungated()) {
            let wr = w * m.kr;
            if wr >= self.min_weight || self.is_ungated() {
                self.push_reflection(&surface, dir, Path { weight: wr, ..path }, o);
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
                        o.next_rays
                            .push(Ray::new(offset_ray_origin(p, -ng, scale), t));
                        o.next_paths.push(Path {
                            pixel: path.pixel,
                            weight: wt,
                            key: hash(path.key ^ 0x7472_616e),
                        });
                        o.counts.refraction += 1;
                    }
                    None => {
                        // Total internal reflection: the transmitted energy is reflected.
                        o.counts.total_internal_reflections += 1;
                        self.push_reflection(&surface, dir, Path { weight: wt, ..path }, o);
                    }
                }
            } else {
                o.counts.cut_off += 1;
            }
        }
    }

    /// Queues the mirror ray of `dir` at the surface point for the next wave, carrying `path`'s
    /// weight.
    #[inline]
    fn push_reflection(&self, s: &Surface, dir: Vec3, path: Path, o: &mut ShadeOut<'_>) {
        let mut r = reflect(dir, s.ns);
        if r.dot(s.ng) <= 0.0 {
            // The shading normal would send the ray into the surface.
            r = reflect(dir, s.ng);
        }
        o.next_rays.push(Ray::new(
            offset_ray_origin(s.p, s.ng, s.scale),
            r.normalize(),
        ));
        o.next_paths.push(Path {
            key: hash(path.key ^ 0x7265_666c),
            ..path
        });
        o.counts.reflection += 1;
    }

    #[inline]
    fn is_ungated(&self) -> bool {
        !self.effects.gated
    }
}

/// Direct lighting at one surface point in one precision: every active point light, and
/// every area light (its point approximation or its Monte Carlo samples), each either added
/// at once or queued behind a shadow ray. Instantiated for f32 and f64 below.
macro_rules! direct_lighting {
    ($name:ident, $V:ty, $F:ty, $terms:path, $up:expr) => {
        #[inline]
        fn $name(&self, s: &Surface, m: &Material, path: Path, depth: u32, o: &mut ShadeOut<'_>) {
            use $terms as phong;
            let up = $up;
            let fx = self.effects;
            // In double precision the hit point and normals are rebuilt from the mesh; in
            // single precision `up` is the identity and this is what the caller computed.
            let (p, ng, ns, v) = if std::mem::size_of::<$F>() == 4 {
                (up(s.p), up(s.ng), up(s.ns), up(s.v))
            } else {
                let mesh = &self.scene.meshes[s.mesh as usize];
                let [a, b, c] = s.tri.map(|i| up(mesh.positions[i as usize]));
                let (b0, b1, b2) = (s.b.0 as $F, s.b.1 as $F, s.b.2 as $F);
                let p = a * b0 + b * b1 + c * b2;
                let mut ng = (b - a).cross(c - a).normalize_or_zero();
                if (ng.dot(up(s.ng)) < 0.0) {
                    ng = -ng;
                }
                let ns = match &mesh.normals {
                    Some(nrm) if s.ns != s.ng => {
                        let [na, nb, nc] = s.tri.map(|i| up(nrm[i as usize]));
                        let n = (na * b0 + nb * b1 + nc * b2).normalize_or_zero();
                        if n.dot(ng) < 0.0 {
                            -n
                        } else {
                            n
                        }
                    }
                    _ => ng,
                };
                (p, ng, ns, up(s.v).normalize())
            };
            let w = path.weight as $F;
            let mut shadow_origin = None;
            let mut light_at = |pos: $V,
                                intensity: $V,
                                falloff: Falloff<'_>,
                                shadows: bool,
                                light: u32,
                                o: &mut ShadeOut<'_>| {
                let to_light = pos - p;
                // A light behind the geometric surface, or below the shading normal,
                // contributes nothing: sign tests need no normalisation, so most unlit
                // points leave here cheaply.
                if ng.dot(to_light) <= 0.0 || ns.dot(to_light) <= 0.0 {
                    return;
                }
                // Scaled by its largest component before squaring, so that |L|² neither
                // underflows (a light 1e-22 above the point: d² subnormal, L off unit length
                // by 2%, N·L > 1) nor overflows (a light 1e20 away would be skipped):
                // tests/stability/extreme.rs.
                let big = to_light.abs().max_element();
                if !(big > 0.0 && big.is_finite()) {
                    // The light sits at the shading point: no direction, no contribution.
                    return;
                }
                let u = to_light * (1.0 / big);
                let len = u.length();
                let d = big * len;
                let l = u * (1.0 / len);
                let n_dot_l = ns.dot(l);
                if n_dot_l <= 0.0 {
                    return;
                }
                let term = phong::local_brdf_term(m, self.model, self.terms, ns, l, v, n_dot_l);
                if term == <$V>::ZERO && !self.is_ungated() {
                    return;
                }
                let c = match falloff {
                    Falloff::None => term * intensity * w,
                    Falloff::Lecture(a) => term * intensity * (w * a.factor(d as f32) as $F),
                    Falloff::InverseSquare => term * intensity * (w / (d * d)),
                };
                let c = saturate(Vec3::new(c.x as f32, c.y as f32, c.z as f32), o.counts);
                if shadows {
                    let origin = *shadow_origin.get_or_insert_with(|| {
                        offset_ray_origin(
                            Vec3::new(p.x as f32, p.y as f32, p.z as f32),
                            Vec3::new(ng.x as f32, ng.y as f32, ng.z as f32),
                            s.scale,
                        )
                    });
                    let target = Vec3::new(pos.x as f32, pos.y as f32, pos.z as f32);
                    o.shadow_rays.push(Ray::shadow_to(origin, target));
                    o.shadow_pending.push(PendingShadow {
                        pixel: path.pixel,
                        light,
                        radiance: c,
                    });
                } else {
                    o.radiance[path.pixel as usize] += c;
                }
            };

            for l in &self.point_lights {
                light_at(
                    up(l.position),
                    up(l.intensity),
                    l.falloff,
                    l.shadows,
                    l.index,
                    o,
                );
            }

            let n = self.area_samples;
            for (e, al) in self.area_lights.iter().enumerate() {
                if al.mesh == s.mesh as usize {
                    // An emitter does not light itself (its own points lie in its plane).
                    continue;
                }
                let le = up(al.emission);
                match self.area_mode {
                    AreaLightMode::Point => {
                        // The emitter's far field: a point light at the centroid whose
                        // intensity is L_e times the area it shows towards p, L_e·Σ A_k |n_k·ω|
                        // (L_e·A·|cos θ_l| when flat; |cos| as emitters are two-sided). An
                        // isotropic L_e·A would over-light what sees the emitter edge-on.
                        let c = up(al.centroid);
                        let to = p - c;
                        let len = to.length();
                        if len.is_nan() || len <= 0.0 {
                            continue;
                        }
                        let mut shown: $F = 0.0;
                        for (nk, ak) in &al.lobes {
                            shown += (up(*nk).dot(to) / len).abs() * *ak as $F;
                        }
                        light_at(
                            c,
                            le * shown,
                            Falloff::InverseSquare,
                            fx.area_shadows,
                            AREA,
                            o,
                        );
                    }
                    _ => {
                        // N stratified samples of the emitter's area: each is a point light of
                        // intensity L_e |cos θ_l| A / N (the Monte Carlo estimator of the
                        // reflection equation over the emitter).
                        let (sx, sy) = self.area_strata;
                        for k in 0..n {
                            let h = hash(
                                path.key
                                    ^ hash(((depth as u64) << 48) | ((e as u64) << 32) | k as u64),
                            );
                            let (j0, j1) = unit_floats(h);
                            // Jittered strata: √N × √N cells of (u, v) when N is a square.
                            let (cx, cy) = (k % sx, k / sx);
                            let (q, nl) = al
                                .sample((cx as f32 + j0) / sx as f32, (cy as f32 + j1) / sy as f32);
                            let q = up(q);
                            let to = p - q;
                            let len = to.length();
                            if len.is_nan() || len <= 0.0 {
                                continue;
                            }
                            let cos_l = (up(nl).dot(to) / len).abs();
                            let intensity = le * (cos_l * al.area as $F / n as $F);
                            light_at(
                                q,
                                intensity,
                                Falloff::InverseSquare,
                                fx.area_shadows,
                                AREA,
                                o,
                            );
                        }
                    }
                }
            }
        }
    };
}

impl TileIntegrator<'_> {
    direct_lighting!(
        direct_single,
        glam::Vec3,
        f32,
        crate::shading::single,
        |v: Vec3| v
    );
    direct_lighting!(
        direct_double,
        glam::DVec3,
        f64,
        crate::shading::double,
        |v: Vec3| v.as_dvec3()
    );
}

struct ShadeOut<'b> {
    radiance: &'b mut [Vec3],
    counts: &'b mut RayCounts,
    next_rays: &'b mut Vec<Ray>,
    next_paths: &'b mut Vec<Path>,
    shadow_rays: &'b mut Vec<Ray>,
    shadow_pending: &'b mut Vec<PendingShadow>,
}
