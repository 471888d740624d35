//! The rays a hit spawns for the next wave: the mirror ray (weight `k_r`) and the refracted
//! ray (weight `k_t`, reflected instead beyond the critical angle), each from the robustly
//! offset hit point, each dropped and counted when its path's weight falls below the cutoff.

use super::sampling::hash;
use super::shade::Sink;
use super::shade::Surface;
use super::wave::Path;
use super::TileIntegrator;
use crate::integrator::RayCounts;
use crate::ray::Ray;
use crate::scene::Material;
use crate::shading::{offset_ray_origin, reflect, refract};
use glam::Vec3;

impl TileIntegrator<'_> {
    /// Queues the reflection and refraction rays of a hit on `s` (material `m`) reached by
    /// `path`.
    #[inline]
    pub(super) fn spawn_secondary(&self, s: &Surface, m: &Material, path: Path, o: &mut Sink<'_>) {
        let fx = self.effects;
        let dir = -s.v;
        if let Some(wr) = self.spawned_weight(fx.reflection, m.kr, path.weight, o.counts) {
            self.push_reflection(s, dir, Path { weight: wr, ..path }, o);
        }
        if let Some(wt) = self.spawned_weight(fx.refraction, m.kt, path.weight, o.counts) {
            self.push_refraction(s, m, dir, Path { weight: wt, ..path }, o);
        }
    }

    /// The weight `w · k` of a spawned ray, or `None` when none is spawned: the effect is
    /// off, `k` is zero, or the weight is below the cutoff (counted). The ungated plan spawns
    /// every ray of a switched-on effect.
    #[inline]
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

    /// Queues the mirror ray of `dir` at the surface point for the next wave, carrying `path`'s
    /// weight.
    #[inline]
    fn push_reflection(&self, s: &Surface, dir: Vec3, path: Path, o: &mut Sink<'_>) {
        let mut r = reflect(dir, s.ns);
        if r.dot(s.ng) <= 0.0 {
            // The shading normal would send the ray into the surface.
            r = reflect(dir, s.ng);
        }
        o.next.push(
            &Ray::new(offset_ray_origin(s.p, s.ng, s.scale), r.normalize()),
            Path {
                key: hash(path.key ^ 0x7265_666c),
                ..path
            },
        );
        o.counts.reflection += 1;
    }

    /// Queues the refracted ray of `dir` through the surface for the next wave, carrying
    /// `path`'s weight; beyond the critical angle, the mirror ray instead.
    #[inline]
    fn push_refraction(&self, s: &Surface, m: &Material, dir: Vec3, path: Path, o: &mut Sink<'_>) {
        // Inside or outside is decided by the geometric normal: entering when the ray meets
        // the front (winding) side.
        let eta = if s.front { 1.0 / m.ior } else { m.ior };
        let t = refract(dir, s.ns, eta)
            .filter(|t| t.dot(s.ng) < 0.0)
            .or_else(|| refract(dir, s.ng, eta).filter(|t| t.dot(s.ng) < 0.0));
        match t {
            Some(t) => {
                o.next.push(
                    &Ray::new(offset_ray_origin(s.p, -s.ng, s.scale), t),
                    Path {
                        key: hash(path.key ^ 0x7472_616e),
                        ..path
                    },
                );
                o.counts.refraction += 1;
            }
            None => {
                // Total internal reflection: the transmitted energy is reflected.
                o.counts.total_internal_reflections += 1;
                self.push_reflection(s, dir, path, o);
            }
        }
    }
}
