//! The rays a hit spawns for the next wave: the mirror ray (weight `k_r`) and the refracted
//! ray (weight `k_t`, reflected instead beyond the critical angle), each from the robustly
//! offset hit point, each dropped and counted when its path's weight falls below the cutoff.

use super::sampling::hash;
use super::shade::Sink;
use super::wave::{Path, SurfaceLanes};
use super::TileIntegrator;
use crate::integrator::RayCounts;
use crate::lanes::{F32s, Mask, Vec3s};
use crate::ray::Ray;
use crate::scene::Material;
use crate::shading::{offset_ray_origin_lanes, reflect_lanes, refract_lanes};

/// The reflection and refraction rays of 16 surface points, computed in lanes; each lane
/// then spawns what its material and weight call for.
pub(super) struct SecondaryLanes {
    /// The mirror direction (about the shading normal, or the geometric one where the
    /// shading normal would send it into the surface), unit length.
    reflected: Vec3s,
    /// The hit point offset to the side the ray came from.
    outside: Vec3s,
    /// The refracted direction where there is one (about the shading normal, else the
    /// geometric one), unit length.
    refracted: Vec3s,
    /// Lanes with a refracted ray (the others reflect it totally).
    refracts: Mask,
    /// The hit point offset through the surface.
    inside: Vec3s,
}

impl TileIntegrator<'_> {
    /// The reflection and refraction rays at the points of `s`.
    #[inline(always)]
    pub(super) fn secondary_lanes(&self, s: &SurfaceLanes) -> SecondaryLanes {
        let dir = -s.v;
        let materials = &self.scene.materials;
        let r = reflect_lanes(dir, s.ns);
        let r = Vec3s::select(r.dot(s.ng).test(|d| d <= 0.0), reflect_lanes(dir, s.ng), r);
        // Inside or outside is decided by the geometric normal: entering when the ray meets
        // the front (winding) side.
        let mut ior = F32s::splat(0.0);
        for (i, x) in ior.0.iter_mut().enumerate() {
            *x = materials[s.material[if s.one_material { 0 } else { i }] as usize].ior;
        }
        let eta = F32s::select(s.front, 1.0 / ior, ior);
        let (t, ok) = refract_lanes(dir, s.ns, eta);
        let ok = ok & t.dot(s.ng).test(|d| d < 0.0);
        let (tg, okg) = refract_lanes(dir, s.ng, eta);
        let okg = okg & tg.dot(s.ng).test(|d| d < 0.0);
        SecondaryLanes {
            reflected: r.normalize(),
            outside: offset_ray_origin_lanes(s.p, s.ng, s.offset),
            refracted: Vec3s::select(ok, t, tg),
            refracts: ok | okg,
            inside: offset_ray_origin_lanes(s.p, -s.ng, s.offset),
        }
    }

    /// Queues the reflection and refraction rays of lane `i` of `rays` (material `m`)
    /// reached by `path`.
    #[inline(always)]
    pub(super) fn spawn_secondary(
        &self,
        rays: &SecondaryLanes,
        i: usize,
        m: &Material,
        path: Path,
        o: &mut Sink<'_>,
    ) {
        let fx = self.effects;
        if let Some(wr) = self.spawned_weight(fx.reflection, m.kr, path.weight, o.counts) {
            self.push_reflection(rays, i, Path { weight: wr, ..path }, o);
        }
        if let Some(wt) = self.spawned_weight(fx.refraction, m.kt, path.weight, o.counts) {
            self.push_refraction(rays, i, Path { weight: wt, ..path }, o);
        }
    }

    /// The weight `w · k` of a spawned ray, or `None` when none is spawned: the effect is
    /// off, `k` is zero, or the weight is below the cutoff (counted). The ungated plan spawns
    /// every ray of a switched-on effect.
    #[inline(always)]
    fn spawned_weight(&self, on: bool, k: f32, w: f32, counts: &mut RayCounts) -> Option<f32> {
        if !(on && (k > 0.0 || self.is_ungated())) {
            return None;
        }
        let wk = w * k;
        if wk >= self.min_weight || self.is_ungated() {
            Some(wk)
        } else {
            counts.cut_off += 1;
            None
        }
    }

    /// Queues lane `i`'s mirror ray for the next wave, carrying `path`'s weight.
    #[inline(always)]
    fn push_reflection(&self, rays: &SecondaryLanes, i: usize, path: Path, o: &mut Sink<'_>) {
        let ray = Ray::new(rays.outside.get(i), rays.reflected.get(i));
        push_next(o, &ray, path, 0x7265_666c);
        o.counts.reflection += 1;
    }

    /// Queues lane `i`'s refracted ray for the next wave, carrying `path`'s weight; beyond
    /// the critical angle, its mirror ray instead.
    #[inline(always)]
    fn push_refraction(&self, rays: &SecondaryLanes, i: usize, path: Path, o: &mut Sink<'_>) {
        if rays.refracts.0[i] {
            let ray = Ray::new(rays.inside.get(i), rays.refracted.get(i));
            push_next(o, &ray, path, 0x7472_616e);
            o.counts.refraction += 1;
        } else {
            // Total internal reflection: the transmitted energy is reflected.
            o.counts.total_internal_reflections += 1;
            self.push_reflection(rays, i, path, o);
        }
    }
}

/// Queues `ray` for the next wave on `path`, its key rehashed with `salt` (one per kind of
/// spawned ray, so that a reflection and a refraction of the same path sample apart).
#[inline(always)]
fn push_next(o: &mut Sink<'_>, ray: &Ray, path: Path, salt: u64) {
    let key = hash(path.key ^ salt);
    o.next.push(ray, Path { key, ..path });
}
