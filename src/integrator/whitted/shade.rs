//! Shading a wave: its hits gathered 16 at a time into lanes, each surface point rebuilt from
//! the barycentrics with its geometric and shading normals in lanes, then the lights
//! (`direct`) evaluated in lanes, and each lane's light committed in the order the hits and
//! lights come (the ambient and emitted light first, then each light's contribution added at
//! once or queued behind its shadow ray), with the reflection and refraction rays of the next
//! wave (`secondary`). Also the saturation every contribution passes through, and the camera
//! hit's AOV samples.

use super::wave::{Path, ShadowQueue, SurfaceLanes, Wave};
use super::{TileIntegrator, TileOutput};
use crate::integrator::RayCounts;
use crate::lanes::{F32s, Mask, Vec3s};
use crate::ray::{lanes_in, HitPacket, LANES};
use crate::scene::{Material, Precision};
use crate::shading::{offset_distance_lanes, offset_ray_origin_lanes, MaterialLanes};
use glam::Vec3;

/// Radiance contributions are saturated here, so that huge intensities cannot overflow a
/// pixel's sum to infinity (1e30 · 10^4 samples is still finite).
pub(super) const MAX_CONTRIBUTION: f32 = 1e30;

/// `c`, or when it is not finite or beyond [`MAX_CONTRIBUTION`], its saturation (NaN
/// channels become 0), counted in `counts.nonfinite`.
#[inline(always)]
pub(super) fn saturate(c: Vec3, counts: &mut RayCounts) -> Vec3 {
    if !needs_saturation(c) {
        return c;
    }
    counts.nonfinite += 1;
    Vec3::new(
        saturate_channel(c.x),
        saturate_channel(c.y),
        saturate_channel(c.z),
    )
}

/// [`saturate`] in the lanes `lanes` of `c` whose radiance needs it (`needs`, from
/// [`needs_saturation_lanes`]), each counted in `counts.nonfinite`.
#[inline(always)]
fn saturate_lanes(c: Vec3s, needs: Mask, lanes: Mask, counts: &mut RayCounts) -> Vec3s {
    let needs = needs & lanes;
    if needs.any() {
        saturate_needed_lanes(c, needs, counts)
    } else {
        c
    }
}

/// The rare part of [`saturate_lanes`]: some lane of `c` is not finite or too large. Out of
/// line and cold, so that the common case stays one test: inlined, this body changes nothing
/// when no lane needs it, so the compiler may drop the test and run it for every
/// contribution (a profile of the bunny scene, where no lane needs it, sampled its scalar
/// lane-by-lane code).
#[cold]
#[inline(never)]
fn saturate_needed_lanes(c: Vec3s, needs: Mask, counts: &mut RayCounts) -> Vec3s {
    counts.nonfinite += needs.bits().count_ones() as u64;
    let fixed = Vec3s {
        x: c.x.map(saturate_channel),
        y: c.y.map(saturate_channel),
        z: c.z.map(saturate_channel),
    };
    Vec3s::select(needs, fixed, c)
}

/// One channel of a saturated contribution: 0 for NaN, otherwise clamped to
/// `±MAX_CONTRIBUTION`.
#[inline(always)]
fn saturate_channel(x: f32) -> f32 {
    if x.is_nan() {
        return 0.0;
    }
    let x = if x > -MAX_CONTRIBUTION {
        x
    } else {
        -MAX_CONTRIBUTION
    };
    if x < MAX_CONTRIBUTION {
        x
    } else {
        MAX_CONTRIBUTION
    }
}

/// Whether [`saturate`] changes `c`.
#[inline(always)]
fn needs_saturation(c: Vec3) -> bool {
    !(c.is_finite() && c.max_element() <= MAX_CONTRIBUTION)
}

/// [`needs_saturation`] per lane.
#[inline(always)]
pub(super) fn needs_saturation_lanes(c: Vec3s) -> Mask {
    let max = c.x.max_gt(c.y).max_gt(c.z);
    !(c.is_finite() & max.test(|m| m <= MAX_CONTRIBUTION))
}

/// One lane of a [`SurfaceLanes`] as the double-precision code takes it.
pub(super) struct Surface {
    /// Geometric normal on the side the ray came from.
    pub(super) ng: Vec3,
    pub(super) ns: Vec3,
    /// Unit direction towards the viewer (the negated ray direction).
    pub(super) v: Vec3,
    pub(super) b: (f32, f32, f32),
    pub(super) tri: [u32; 3],
    pub(super) mesh: u32,
    /// How far spawned rays start off the surface (`shading::offset_distance`).
    pub(super) offset: f32,
}

impl SurfaceLanes {
    /// Lane `i` as a [`Surface`].
    #[inline(always)]
    pub(super) fn surface(&self, i: usize) -> Surface {
        Surface {
            ng: self.ng.get(i),
            ns: self.ns.get(i),
            v: self.v.get(i),
            b: (self.b[0].0[i], self.b[1].0[i], self.b[2].0[i]),
            tri: self.tri[i],
            mesh: self.mesh[i],
            offset: self.offset.0[i],
        }
    }

    /// Lane `i`'s path.
    #[inline(always)]
    pub(super) fn path(&self, i: usize) -> Path {
        Path {
            pixel: self.pixel[i],
            weight: self.weight.0[i],
            key: self.key[i],
        }
    }
}

/// What committing a lane's light may write: its pixel's radiance, the counters, the wave's
/// shadow rays and the next wave.
pub(super) struct Sink<'b> {
    pub(super) radiance: &'b mut [Vec3],
    pub(super) counts: &'b mut RayCounts,
    pub(super) shadows: &'b mut ShadowQueue,
    pub(super) next: &'b mut Wave,
    /// Time inside the intersector, for shadow rays traced in rounds.
    pub(super) trace_time: &'b mut std::time::Duration,
}

impl TileIntegrator<'_> {
    /// Shades every hit of `wave` (hits in `hits`): queues the shadow rays and the next
    /// wave, adds the light that needs no ray, and records the camera hits' AOVs.
    #[inline(always)]
    pub(super) fn shade_wave(&self, depth: u32, s: &mut super::Scratch, out: &mut TileOutput) {
        let super::Scratch {
            wave,
            next,
            hits,
            shadows,
            contributions,
            hit_rays,
            chunks,
            ..
        } = s;
        let n = wave.len();
        hit_rays.clear();
        let mut lanes = SurfaceLanes::default();
        let mut o = Sink {
            radiance: &mut out.radiance,
            counts: &mut out.counts,
            shadows,
            next,
            trace_time: &mut out.trace_time,
        };
        // The hits in wave order, 16 at a time; a packet whose every ray hit is shaded as one
        // chunk (its rays and hits are copied whole), so the chunk before it stops at its
        // start. Chunking does not change the order lanes are committed in.
        chunks.clear();
        let mut start = 0;
        for (k, packet) in hits[..crate::ray::packets_for(n)].iter().enumerate() {
            let used = lanes_in(k, n);
            let full = used == LANES && !packet.geom_id.contains(&HitPacket::MISS);
            if full && start < hit_rays.len() {
                chunks.push(start as u32..hit_rays.len() as u32);
                start = hit_rays.len();
            }
            for i in 0..used {
                if packet.geom_id[i] != HitPacket::MISS {
                    hit_rays.push((k * LANES + i) as u32);
                }
            }
            if hit_rays.len() - start >= LANES {
                chunks.push(start as u32..(start + LANES) as u32);
                start += LANES;
            }
        }
        if start < hit_rays.len() {
            chunks.push(start as u32..hit_rays.len() as u32);
        }
        // One call site, so that the lane code is compiled once per instruction set.
        for chunk in chunks.iter() {
            // A chunk queues at most one packet per light (one more for rays queued one at a
            // time): trace the queue first if it could outgrow its bound.
            if o.shadows.rays.len() + self.light_jobs.len() + 1 > self.max_shadow_packets {
                super::resolve_shadows(self.accel, o.shadows, o.radiance, o.counts, o.trace_time);
            }
            let chunk = &hit_rays[chunk.start as usize..chunk.end as usize];
            lanes.n = chunk.len();
            lanes.ray[..chunk.len()].copy_from_slice(chunk);
            self.shade_lanes(depth, wave, hits, &mut lanes, contributions, &mut o);
        }
        if depth == 0 && self.aovs {
            for &r in hit_rays.iter() {
                let (k, i) = (r as usize / LANES, r as usize % LANES);
                if let Some(hit) = hits[k].get(i) {
                    let ray = wave.rays[k].get(i);
                    self.record_aovs(&ray, &hit, wave.pixel[r as usize] as usize, out);
                }
            }
        }
    }

    /// Shades the hits whose wave indices `lanes.ray[..lanes.n]` holds.
    #[inline(always)]
    fn shade_lanes(
        &self,
        depth: u32,
        wave: &Wave,
        hits: &[HitPacket],
        lanes: &mut SurfaceLanes,
        contributions: &mut Vec<super::wave::Contribution>,
        o: &mut Sink<'_>,
    ) {
        self.gather(wave, hits, lanes);
        let fx = self.effects;
        // Textures: a step of their own after the gather, only in scenes with colour maps.
        let textured = if fx.textures {
            self.texture_lanes(lanes)
        } else {
            None
        };
        let materials = &self.scene.materials;
        let lit = fx.diffuse || fx.specular;
        let single = lit && self.precision == Precision::F32;
        // Reflection and refraction rays only where some effect can spawn them.
        let spawns = depth < self.max_depth && (fx.reflection || fx.refraction);
        contributions.clear();
        if single {
            let mut m = if lanes.one_material {
                MaterialLanes::splat(&materials[lanes.material[0] as usize])
            } else {
                MaterialLanes::gather(lanes.n, |i| &materials[lanes.material[i] as usize])
            };
            if let Some(t) = &textured {
                t.apply(&mut m);
            }
            self.direct_lanes(depth, lanes, &m, contributions);
            self.queue_shadow_lanes(lanes, contributions, o);
        }
        // What is left is per lane: the light that needs no ray (added in the order the
        // lanes come), the double-precision lights and the next wave.
        let immediate = single && contributions.iter().any(|c| !c.shadows);
        let per_lane = fx.ambient || fx.emission || immediate || (lit && !single) || spawns;
        if !per_lane {
            return;
        }
        // `if`, not `bool::then` with a closure: see `trace_avx512` on calls that leave the
        // instruction set's copy.
        let secondary = if spawns {
            Some(self.secondary_lanes(lanes))
        } else {
            None
        };
        for i in 0..lanes.n {
            let m = &materials[lanes.material[i] as usize];
            let lane_material = textured.as_ref().and_then(|t| t.material(i, m));
            let m = lane_material.as_ref().unwrap_or(m);
            let path = lanes.path(i);
            self.add_emitted(m, path, o);
            if immediate {
                add_unshadowed(i, path.pixel, contributions, o);
            } else if lit && !single {
                self.direct_double(&lanes.surface(i), m, path, depth, o);
            }
            if let Some(rays) = &secondary {
                self.spawn_secondary(rays, i, m, path, o);
            }
        }
    }

    /// Queues the shadow rays of the contributions that cast shadows, one packet per light
    /// over the lanes it reaches, from the lanes' offset hit points towards the light.
    #[inline(always)]
    fn queue_shadow_lanes(
        &self,
        lanes: &SurfaceLanes,
        contributions: &[super::wave::Contribution],
        o: &mut Sink<'_>,
    ) {
        if !contributions.iter().any(|c| c.shadows && c.lit.any()) {
            return;
        }
        let origin = offset_ray_origin_lanes(lanes.p, lanes.ng, lanes.offset);
        o.shadows.begin_lanes();
        for c in contributions.iter().filter(|c| c.shadows && c.lit.any()) {
            let radiance = saturate_lanes(c.radiance, c.saturated, c.lit, o.counts);
            let (dir, tmax) = if c.to_infinity {
                (c.target, f32::INFINITY)
            } else {
                (c.target - origin, crate::ray::Ray::SHADOW_END)
            };
            o.shadows.push_lanes(
                origin,
                dir,
                tmax,
                &lanes.pixel,
                c.light,
                radiance,
                c.lit.bits(),
            );
        }
    }

    /// Fills `lanes` (whose `ray` and `n` are set) with each hit's surface and path.
    #[inline(always)]
    fn gather(&self, wave: &Wave, hits: &[HitPacket], lanes: &mut SurfaceLanes) {
        let zero = Vec3s::splat(Vec3::ZERO);
        let (mut a, mut b, mut c) = (zero, zero, zero);
        let (mut na, mut nb, mut nc) = (zero, zero, zero);
        let mut smooth = Mask::splat(false);
        let n = lanes.n;
        let first = lanes.ray[0] as usize;
        // A whole packet whose every ray hit (the common case for camera rays): its hits and
        // rays are copied as arrays, not lane by lane.
        let whole = n == LANES && first % LANES == 0 && lanes.ray[LANES - 1] as usize == first + 15;
        if whole {
            let h = &hits[first / LANES];
            lanes.mesh = h.geom_id;
            lanes.prim = h.prim_id;
        } else {
            for i in 0..n {
                let r = lanes.ray[i] as usize;
                let (h, l) = (&hits[r / LANES], r % LANES);
                lanes.mesh[i] = h.geom_id[l];
                lanes.prim[i] = h.prim_id[l];
            }
        }
        // Neighbouring hits often share one triangle (large triangles, several samples per
        // pixel): its vertices are then fetched once and splat, not fetched per lane.
        let (g0, p0) = (lanes.mesh[0], lanes.prim[0]);
        let one_mesh = all_in_use_equal(&lanes.mesh, n, g0);
        let one_triangle = one_mesh && all_in_use_equal(&lanes.prim, n, p0);
        let mesh = &self.scene.meshes[g0 as usize];
        if one_triangle {
            let tri = mesh.triangles[p0 as usize];
            lanes.tri = [tri; LANES];
            lanes.material = [mesh.material; LANES];
            a = Vec3s::splat(mesh.positions[tri[0] as usize]);
            b = Vec3s::splat(mesh.positions[tri[1] as usize]);
            c = Vec3s::splat(mesh.positions[tri[2] as usize]);
            if let Some(nrm) = &mesh.normals {
                smooth = Mask::first(n);
                na = Vec3s::splat(nrm[tri[0] as usize]);
                nb = Vec3s::splat(nrm[tri[1] as usize]);
                nc = Vec3s::splat(nrm[tri[2] as usize]);
            }
            lanes.one_material = true;
        } else if let (true, Some(last)) = (one_mesh, mesh.triangles.len().checked_sub(1)) {
            // One mesh (16 neighbouring hits mostly hit one): the triangles' vertex indices,
            // then each vertex's position and normal, gathered in lanes. The indices are
            // clamped into their arrays (a hit's always are), so that the loads compile to
            // vector gathers (`Vec3s::gather`).
            let mut corner = [[0u32; LANES]; 3];
            for i in 0..LANES {
                let tri = mesh.triangles[(lanes.prim[i] as usize).min(last)];
                lanes.tri[i] = tri;
                for (k, c) in corner.iter_mut().enumerate() {
                    c[i] = tri[k];
                }
            }
            lanes.material = [mesh.material; LANES];
            a = Vec3s::gather(&mesh.positions, &corner[0]);
            b = Vec3s::gather(&mesh.positions, &corner[1]);
            c = Vec3s::gather(&mesh.positions, &corner[2]);
            if let Some(nrm) = &mesh.normals {
                smooth = Mask::first(n);
                na = Vec3s::gather(nrm, &corner[0]);
                nb = Vec3s::gather(nrm, &corner[1]);
                nc = Vec3s::gather(nrm, &corner[2]);
            }
            lanes.one_material = true;
        } else {
            // The triangles of several meshes, one lane at a time: a mesh lookup and three
            // vertex fetches each.
            for i in 0..n {
                let g = lanes.mesh[i];
                let mesh = &self.scene.meshes[g as usize];
                let tri = mesh.triangles[lanes.prim[i] as usize];
                lanes.tri[i] = tri;
                lanes.material[i] = mesh.material;
                a.set(i, mesh.positions[tri[0] as usize]);
                b.set(i, mesh.positions[tri[1] as usize]);
                c.set(i, mesh.positions[tri[2] as usize]);
                if let Some(nrm) = &mesh.normals {
                    smooth.0[i] = true;
                    na.set(i, nrm[tri[0] as usize]);
                    nb.set(i, nrm[tri[1] as usize]);
                    nc.set(i, nrm[tri[2] as usize]);
                }
            }
            lanes.one_material = lanes.material[..n].iter().all(|&m| m == lanes.material[0]);
        }
        // The hits and their rays: a whole packet at once when every ray of it hit (the
        // common case for camera rays), otherwise lane by lane.
        let (mut hit_n, mut dir) = (zero, zero);
        let (mut u, mut v) = (F32s::splat(0.0), F32s::splat(0.0));
        if whole {
            let (h, ray) = (&hits[first / LANES], &wave.rays[first / LANES]);
            (u, v) = (F32s(h.u), F32s(h.v));
            hit_n = Vec3s {
                x: F32s(h.ng_x),
                y: F32s(h.ng_y),
                z: F32s(h.ng_z),
            };
            dir = Vec3s {
                x: F32s(ray.dir_x),
                y: F32s(ray.dir_y),
                z: F32s(ray.dir_z),
            };
            let span = first..first + LANES;
            lanes.pixel.copy_from_slice(&wave.pixel[span.clone()]);
            lanes.weight.0.copy_from_slice(&wave.weight[span.clone()]);
            lanes.key.copy_from_slice(&wave.key[span]);
        } else {
            for i in 0..lanes.n {
                let r = lanes.ray[i] as usize;
                let (h, l) = (&hits[r / LANES], r % LANES);
                u.0[i] = h.u[l];
                v.0[i] = h.v[l];
                hit_n.set(i, Vec3::new(h.ng_x[l], h.ng_y[l], h.ng_z[l]));
                let ray = &wave.rays[r / LANES];
                dir.set(i, Vec3::new(ray.dir_x[l], ray.dir_y[l], ray.dir_z[l]));
                lanes.pixel[i] = wave.pixel[r];
                lanes.weight.0[i] = wave.weight[r];
                lanes.key[i] = wave.key[r];
            }
        }
        lanes.live = Mask::first(lanes.n);
        // Barycentric reconstruction: error of a few ulps of the vertices, not of t.
        let (b0, b1, b2) = (1.0 - u - v, u, v);
        lanes.b = [b0, b1, b2];
        lanes.p = a * b0 + b * b1 + c * b2;
        let dir = dir.normalize();
        lanes.offset = offset_distance_lanes([a, b, c], lanes.b, hit_n);
        lanes.front = hit_n.dot(dir).test(|d| d < 0.0);
        lanes.ng = Vec3s::select(lanes.front, hit_n, -hit_n);
        lanes.v = -dir;
        if !smooth.any() {
            lanes.ns = lanes.ng;
            return;
        }
        // Shading normal: interpolated if the mesh has normals, turned to the viewer's side;
        // if it still faces away from the viewer (interpolation bent it below the surface),
        // the geometric normal is used instead (no black speckles, no light from behind).
        let n = (na * b0 + nb * b1 + nc * b2).normalize_or_zero();
        let n = Vec3s::select(n.dot(lanes.ng).test(|d| d < 0.0), -n, n);
        let n = Vec3s::select(n.dot(lanes.v).test(|d| d > 0.0), n, lanes.ng);
        lanes.ns = Vec3s::select(smooth, n, lanes.ng);
    }

    /// Adds the light that needs no ray: `I_a k_a O_d` and the emitted radiance.
    #[inline(always)]
    fn add_emitted(&self, m: &Material, path: Path, o: &mut Sink<'_>) {
        let fx = self.effects;
        let w = path.weight;
        let pixel = path.pixel as usize;
        if fx.ambient && m.ka > 0.0 {
            let c = saturate(w * m.ka * self.scene.ambient * m.diffuse_color, o.counts);
            o.radiance[pixel] += c;
        }
        if fx.emission {
            let c = saturate(w * m.emission, o.counts);
            o.radiance[pixel] += c;
        }
    }

    /// Adds a camera hit to the AOV sums of its pixel: distance, the normal facing the
    /// camera, and the diffuse albedo.
    fn record_aovs(
        &self,
        ray: &crate::ray::Ray,
        hit: &crate::ray::Hit,
        pixel: usize,
        out: &mut TileOutput,
    ) {
        let n = if hit.normal.dot(ray.dir) > 0.0 {
            -hit.normal
        } else {
            hit.normal
        };
        out.depth[pixel] += hit.t * ray.dir.length();
        out.normal[pixel] += n;
        out.albedo[pixel] += self.albedo(hit);
    }
}

/// Whether the first `n` of `ids` all equal `id`. Every lane is compared, without an early
/// exit: one vector comparison, not a branch per lane. A function and a loop, not a closure
/// called twice over `Iterator::fold`, which the compiler kept out of line (see
/// `trace_avx512`).
#[inline(always)]
fn all_in_use_equal(ids: &[u32; LANES], n: usize, id: u32) -> bool {
    let mut all = true;
    for (i, &x) in ids.iter().enumerate() {
        all &= i >= n || x == id;
    }
    all
}

/// Adds lane `i`'s light contributions that no shadow ray decides, in light order.
#[inline(always)]
fn add_unshadowed(
    i: usize,
    pixel: u32,
    contributions: &[super::wave::Contribution],
    o: &mut Sink<'_>,
) {
    for c in contributions.iter().filter(|c| !c.shadows) {
        if !c.lit.0[i] {
            continue;
        }
        let mut radiance = c.radiance.get(i);
        if c.saturated.0[i] {
            radiance = saturate(radiance, o.counts);
        }
        o.radiance[pixel as usize] += radiance;
    }
}
