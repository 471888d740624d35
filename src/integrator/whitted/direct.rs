//! Direct lighting at a surface point: every point light the effects plan keeps, and every
//! area light (its point approximation or its Monte Carlo samples), each either added at
//! once or queued behind a shadow ray.
//!
//! Shadows: one occlusion ray per light per shading point, from the robustly offset hit
//! point towards the light, ending just short of it. Every surface is an opaque occluder for
//! shadow rays, including transmissive ones (`k_t > 0`): a glass object casts a full shadow,
//! as in Whitted's original model without shadow attenuation. Light through glass is not
//! simulated (it would need caustics).
//!
//! The loop is written once as a macro and instantiated in single and double precision
//! ([`crate::scene::Precision`]).

use super::sampling::{hash, unit_floats};
use super::shade::{saturate, Surface};
use super::wave::{Path, PendingShadow, ShadeOut, AREA};
use super::TileIntegrator;
use crate::integrator::Effects;
use crate::ray::Ray;
use crate::scene::{AreaLightMode, Attenuation, Material, Scene};
use crate::shading::offset_ray_origin;
use glam::Vec3;

/// How a light's contribution falls off with distance.
#[derive(Clone, Copy)]
enum Falloff<'a> {
    /// Factor 1: no arithmetic at all (attenuation (1, 0, 0), or switched off).
    None,
    /// The lecture's `1 / (c1 + c2 d + c3 d²)`, clamped or not.
    Lecture(&'a Attenuation),
    /// `1 / d²`: physical point lights and area-light samples.
    InverseSquare,
}

/// A point light as the direct-lighting loop uses it, with the effects plan's decisions for
/// it made once per render instead of once per shading point.
#[derive(Clone, Copy)]
pub(super) struct ActiveLight<'a> {
    position: Vec3,
    intensity: Vec3,
    falloff: Falloff<'a>,
    shadows: bool,
    /// Index in `Scene::lights`, for the per-light ray counts.
    index: u32,
}

/// The point lights of `scene` that `effects` keeps (`Effects::light_active`), in scene
/// order, with their attenuation and shadow decisions.
pub(super) fn active_lights<'a>(scene: &'a Scene, effects: &Effects) -> Vec<ActiveLight<'a>> {
    scene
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
        .collect()
}

/// Direct lighting at one surface point in one precision: every active point light, and
/// every area light (its point approximation or its Monte Carlo samples), each either added
/// at once or queued behind a shadow ray. Instantiated for f32 and f64 below.
// The generated function runs to about 190 lines, past the usual 80: the point lights, the
// point approximation of emitters and their samples all go through the one `light_at`
// closure over the shading point, and the text is shared by both precisions, so it stays in
// one piece until the loop is written generically over the precision.
macro_rules! direct_lighting {
    ($name:ident, $V:ty, $F:ty, $terms:path, $up:expr) => {
        #[inline]
        pub(super) fn $name(
            &self,
            s: &Surface,
            m: &Material,
            path: Path,
            depth: u32,
            o: &mut ShadeOut<'_>,
        ) {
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
