//! Direct lighting at one surface point in double precision (`Precision::F64`), one point
//! at a time: the hit point and normals rebuilt from the mesh in f64, every active point,
//! spot and directional light and every area light evaluated in f64, and the contributions rounded to f32 only
//! when they are added or queued. The same model as the single-precision lanes of `direct`.

use super::direct::{area_sample_hash, window64, Falloff, LightJob, Shape};
use super::shade::{saturate, Sink, Surface};
use super::wave::{Path, AREA};
use super::TileIntegrator;
use crate::ray::Ray;
use crate::scene::Material;
use crate::shading::{double as phong, offset_ray_origin};
use glam::{DVec3, Vec3};

/// A light as [`TileIntegrator::light_f64`] takes it.
struct LightF64<'a> {
    position: DVec3,
    intensity: DVec3,
    falloff: Falloff<'a>,
    shape: Shape,
    range: Option<f32>,
    shadows: bool,
    light: u32,
}

/// The surface point in f64.
#[derive(Clone, Copy)]
struct PointF64 {
    p: DVec3,
    ng: DVec3,
    ns: DVec3,
    v: DVec3,
}

impl TileIntegrator<'_> {
    /// Direct lighting at `s` (material `m`) in double precision, reached by `path`: every
    /// light of `light_jobs`, in their order.
    pub(super) fn direct_double(
        &self,
        s: &Surface,
        m: &Material,
        path: Path,
        depth: u32,
        o: &mut Sink<'_>,
    ) {
        let at = self.point_f64(s);
        let mut origin = None;
        for &job in &self.light_jobs {
            if let Some(light) = self.light_f64_for(job, s, &at, path, depth) {
                self.light_f64(s, &at, m, path, &light, &mut origin, o);
            }
        }
    }

    /// What `job` is at the point `at` of `s`, in f64; `None` when it cannot light it.
    fn light_f64_for(
        &self,
        job: LightJob,
        s: &Surface,
        at: &PointF64,
        path: Path,
        depth: u32,
    ) -> Option<LightF64<'_>> {
        let e = match job {
            LightJob::Point(i) => {
                let l = &self.point_lights[i];
                return Some(LightF64 {
                    position: l.position.as_dvec3(),
                    intensity: l.intensity.as_dvec3(),
                    falloff: l.falloff,
                    shape: l.shape,
                    range: l.range,
                    shadows: l.shadows,
                    light: l.index,
                });
            }
            LightJob::AreaPoint(e) | LightJob::AreaSample(e, _) => e,
        };
        let al = &self.area_lights[e];
        if al.mesh == s.mesh as usize {
            // An emitter does not light itself (its own points lie in its plane).
            return None;
        }
        let le = al.emission.as_dvec3();
        let (position, intensity) = match job {
            LightJob::AreaSample(_, k) => {
                // As in single precision (see `direct`).
                let (u, v) = self.area_sample_uv(path.key, area_sample_hash(depth, e, k), k);
                let (q, nl) = al.sample(u, v);
                let q = q.as_dvec3();
                let to = at.p - q;
                let len = to.length();
                if len.is_nan() || len <= 0.0 {
                    return None;
                }
                let cos_l = (nl.as_dvec3().dot(to) / len).abs();
                let n = self.area_samples as f64;
                (q, le * (cos_l * al.area as f64 / n))
            }
            _ => {
                // The far field, as in single precision (see `direct`).
                let c = al.centroid.as_dvec3();
                let to = at.p - c;
                let len = to.length();
                if len.is_nan() || len <= 0.0 {
                    return None;
                }
                let mut shown: f64 = 0.0;
                for (nk, ak) in &al.lobes {
                    shown += (nk.as_dvec3().dot(to) / len).abs() * *ak as f64;
                }
                (c, le * shown)
            }
        };
        Some(LightF64 {
            position,
            intensity,
            falloff: Falloff::InverseSquare,
            shape: Shape::Point,
            range: None,
            shadows: self.effects.area_shadows,
            light: AREA,
        })
    }

    /// The hit point and normals of `s`, rebuilt from the mesh in f64.
    fn point_f64(&self, s: &Surface) -> PointF64 {
        let mesh = &self.scene.meshes[s.mesh as usize];
        let [a, b, c] = s.tri.map(|i| mesh.positions[i as usize].as_dvec3());
        let (b0, b1, b2) = (s.b.0 as f64, s.b.1 as f64, s.b.2 as f64);
        let p = a * b0 + b * b1 + c * b2;
        let mut ng = (b - a).cross(c - a).normalize_or_zero();
        if ng.dot(s.ng.as_dvec3()) < 0.0 {
            ng = -ng;
        }
        let ns = match &mesh.normals {
            Some(nrm) if s.ns != s.ng => {
                let [na, nb, nc] = s.tri.map(|i| nrm[i as usize].as_dvec3());
                let n = (na * b0 + nb * b1 + nc * b2).normalize_or_zero();
                if n.dot(ng) < 0.0 {
                    -n
                } else {
                    n
                }
            }
            _ => ng,
        };
        PointF64 {
            p,
            ng,
            ns,
            v: s.v.as_dvec3().normalize(),
        }
    }

    /// One light at one point in f64: added at once, or queued behind a shadow ray from
    /// `origin` (computed on first use). A directional light has no distance: no falloff, and
    /// its shadow ray goes to infinity.
    #[allow(clippy::too_many_arguments)]
    fn light_f64(
        &self,
        s: &Surface,
        at: &PointF64,
        m: &Material,
        path: Path,
        l: &LightF64<'_>,
        origin: &mut Option<Vec3>,
        o: &mut Sink<'_>,
    ) {
        let PointF64 { p, ng, ns, v } = *at;
        let (dir, d) = if let Shape::Directional(_, towards) = l.shape {
            if ng.dot(towards) <= 0.0 {
                return;
            }
            (towards, None)
        } else {
            let to_light = l.position - p;
            if ng.dot(to_light) <= 0.0 || ns.dot(to_light) <= 0.0 {
                return;
            }
            // Scaled by its largest component before squaring, as in single precision.
            let big = to_light.abs().max_element();
            if !(big > 0.0 && big.is_finite()) {
                return;
            }
            let u = to_light * (1.0 / big);
            let len = u.length();
            (u * (1.0 / len), Some(big * len))
        };
        let n_dot_l = ns.dot(dir);
        if n_dot_l <= 0.0 {
            return;
        }
        let term = phong::local_brdf_term(m, self.model, self.terms, ns, dir, v, n_dot_l);
        if term == DVec3::ZERO && !self.is_ungated() {
            return;
        }
        let w = path.weight as f64;
        let c = match d {
            None => term * l.intensity * w,
            Some(d) => {
                let c = match l.falloff {
                    Falloff::None => term * l.intensity * w,
                    Falloff::Lecture(a) => term * l.intensity * (w * a.factor(d as f32) as f64),
                    Falloff::InverseSquare => term * l.intensity * (w / (d * d)),
                };
                // The cone and the window, as in single precision (see `direct`).
                let mut k = match l.shape {
                    Shape::Spot(cone) => Some(cone.factor64(-cone.axis64.dot(dir))),
                    _ => None,
                };
                if let Some(r) = l.range {
                    k = Some(k.unwrap_or(1.0) * window64(d, r as f64));
                }
                match k {
                    Some(k) if k <= 0.0 && !self.is_ungated() => return,
                    Some(k) => c * k,
                    None => c,
                }
            }
        };
        let c = saturate(c.as_vec3(), o.counts);
        if l.shadows {
            let origin = *origin
                .get_or_insert_with(|| offset_ray_origin(p.as_vec3(), ng.as_vec3(), s.offset));
            let ray = match d {
                None => Ray::new(origin, dir.as_vec3()),
                Some(_) => Ray::shadow_to(origin, l.position.as_vec3()),
            };
            o.shadows.push(&ray, path.pixel, l.light, c);
        } else {
            o.radiance[path.pixel as usize] += c;
        }
    }
}
