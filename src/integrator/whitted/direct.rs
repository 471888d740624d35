//! Direct lighting of 16 surface points at once, in single precision: every point, spot and
//! directional light the effects plan keeps, and every area light (its point approximation
//! or its Monte Carlo samples), each evaluated in lanes into a [`Contribution`] that `shade`
//! commits per lane, added at once or queued behind a shadow ray. A light's kind is known
//! per light, so the code branches per light, never per lane: a point light runs the same
//! arithmetic as before lights had kinds.
//!
//! Shadows: one occlusion ray per light per shading point, from the robustly offset hit
//! point towards the light, ending just short of it (to infinity for a directional light). Every surface is an opaque occluder for
//! shadow rays, including transmissive ones (`k_t > 0`): a glass object casts a full shadow,
//! as in Whitted's original model without shadow attenuation. Light through glass is not
//! simulated (it would need caustics).
//!
//! Double precision (`crate::scene::Precision::F64`) goes through `direct_f64`, one point at
//! a time.

use super::sampling::{hash, unit_floats};
use super::shade::needs_saturation_lanes;
use super::wave::{Contribution, SurfaceLanes, AREA};
use super::TileIntegrator;
use crate::integrator::Effects;
use crate::lanes::{F32s, Mask, Vec3s};
use crate::ray::LANES;
use crate::scene::{AreaLightMode, Attenuation, LightKind, Scene};
use crate::shading::{local_brdf_term_lanes, MaterialLanes};
use glam::{DVec3, Vec3};

/// How a light's contribution falls off with distance.
#[derive(Clone, Copy)]
pub(super) enum Falloff<'a> {
    /// Factor 1: no arithmetic at all (attenuation (1, 0, 0), or switched off).
    None,
    /// The lecture's `1 / (c1 + c2 d + c3 d²)`, clamped or not.
    Lecture(&'a Attenuation),
    /// `1 / d²`: physical point lights and area-light samples.
    InverseSquare,
}

/// What a light's kind adds to its position and falloff, ready for shading.
#[derive(Clone, Copy)]
pub(super) enum Shape {
    /// The same in every direction.
    Point,
    /// A spot light's cone.
    Spot(Cone),
    /// A directional light: the unit vector towards it (against the way its light travels),
    /// in f32 and f64.
    Directional(Vec3, DVec3),
}

/// A spot light's cone as `KHR_lights_punctual`'s reference implementation evaluates it:
/// `clamp(cd · scale + offset, 0, 1)²` with `cd` the cosine between the axis and the
/// direction from the light to the point, `scale = 1 / max(0.001, cos θ_i − cos θ_o)` and
/// `offset = −cos θ_o · scale`, computed once in f64 (and rounded for the f32 lanes).
#[derive(Clone, Copy)]
pub(super) struct Cone {
    /// Unit axis, pointing away from the light.
    pub(super) axis: Vec3,
    pub(super) scale: f32,
    pub(super) offset: f32,
    pub(super) axis64: DVec3,
    pub(super) scale64: f64,
    pub(super) offset64: f64,
}

impl Cone {
    /// The cone about `axis` (unit) between the half-angles `inner` and `outer` (degrees).
    pub(super) fn new(axis: Vec3, inner: f32, outer: f32) -> Self {
        let cos = |deg: f32| f64::from(deg).to_radians().cos();
        let scale64 = 1.0 / (cos(inner) - cos(outer)).max(0.001);
        let offset64 = -cos(outer) * scale64;
        Self {
            axis,
            scale: scale64 as f32,
            offset: offset64 as f32,
            axis64: axis.as_dvec3(),
            scale64,
            offset64,
        }
    }

    /// The angular factor for `cd`, in f64.
    #[inline]
    pub(super) fn factor64(&self, cd: f64) -> f64 {
        let a = (cd * self.scale64 + self.offset64).clamp(0.0, 1.0);
        a * a
    }
}

/// `KHR_lights_punctual`'s range window `max(min(1 − (d/range)⁴, 1), 0)` at distance `d`.
#[inline(always)]
pub(super) fn window(d: f32, range: f32) -> f32 {
    let q = d / range;
    let q2 = q * q;
    (1.0 - q2 * q2).clamp(0.0, 1.0)
}

/// [`window`] in f64.
#[inline]
pub(super) fn window64(d: f64, range: f64) -> f64 {
    let q = d / range;
    let q2 = q * q;
    (1.0 - q2 * q2).clamp(0.0, 1.0)
}

/// A light as the direct-lighting code uses it, with the effects plan's decisions for it
/// made once per render instead of once per shading point.
#[derive(Clone, Copy)]
pub(super) struct ActiveLight<'a> {
    pub(super) position: Vec3,
    pub(super) intensity: Vec3,
    pub(super) falloff: Falloff<'a>,
    /// Point, spot or directional.
    pub(super) shape: Shape,
    /// The range window's range, when it applies (part of the attenuation effect).
    pub(super) range: Option<f32>,
    pub(super) shadows: bool,
    /// Index in `Scene::lights`, for the per-light ray counts.
    pub(super) index: u32,
}

/// The lights of `scene` that `effects` keeps (`Effects::light_active`), in scene order,
/// with their attenuation and shadow decisions.
pub(super) fn active_lights<'a>(scene: &'a Scene, effects: &Effects) -> Vec<ActiveLight<'a>> {
    scene
        .lights
        .iter()
        .enumerate()
        .filter(|&(i, _)| effects.light_active[i])
        .map(|(i, l)| {
            let attenuates = effects.attenuation[i];
            ActiveLight {
                position: l.position,
                intensity: l.intensity,
                falloff: if attenuates {
                    Falloff::Lecture(&l.attenuation)
                } else {
                    Falloff::None
                },
                shape: match l.kind {
                    LightKind::Point => Shape::Point,
                    LightKind::Spot {
                        direction,
                        inner_degrees,
                        outer_degrees,
                    } => Shape::Spot(Cone::new(direction, inner_degrees, outer_degrees)),
                    LightKind::Directional { direction } => {
                        Shape::Directional(-direction, -direction.as_dvec3())
                    }
                },
                range: l.range.filter(|_| attenuates),
                shadows: effects.shadows[i],
                index: i as u32,
            }
        })
        .collect()
}

/// A light as seen from every lane: where it is, its intensity towards the lane, and what
/// decides its contribution.
struct LightLanes<'a> {
    position: Vec3s,
    intensity: Vec3s,
    falloff: Falloff<'a>,
    shape: Shape,
    range: Option<f32>,
    shadows: bool,
    light: u32,
    /// Lanes it can light at all.
    live: Mask,
}

/// One light a shading point sees, in the order contributions are committed: the point
/// lights in scene order, then each area light (its point approximation, or each of its
/// samples).
#[derive(Clone, Copy, Debug)]
pub(super) enum LightJob {
    /// `TileIntegrator::point_lights[i]`.
    Point(usize),
    /// The point approximation of area light `e`.
    AreaPoint(usize),
    /// Sample `k` of area light `e`.
    AreaSample(usize, u32),
}

/// The jobs for `point_lights` point lights and `area_lights` area lights lit as `mode`
/// with `samples` samples each.
pub(super) fn light_jobs(
    point_lights: usize,
    area_lights: usize,
    mode: AreaLightMode,
    samples: u32,
) -> Vec<LightJob> {
    let mut jobs: Vec<LightJob> = (0..point_lights).map(LightJob::Point).collect();
    for e in 0..area_lights {
        match mode {
            AreaLightMode::Point => jobs.push(LightJob::AreaPoint(e)),
            _ => jobs.extend((0..samples).map(|k| LightJob::AreaSample(e, k))),
        }
    }
    jobs
}

impl TileIntegrator<'_> {
    /// The contributions of every light at the points of `s` (materials `m`), in the order
    /// they are committed.
    #[inline(always)]
    pub(super) fn direct_lanes(
        &self,
        depth: u32,
        s: &SurfaceLanes,
        m: &MaterialLanes,
        out: &mut Vec<Contribution>,
    ) {
        // One call site for the light evaluation, so that it is compiled once per
        // instruction set.
        for &job in &self.light_jobs {
            if let Some(light) = self.light_for(job, depth, s) {
                out.push(self.light_lanes(s, m, &light));
            }
        }
    }

    /// What `job` is at every lane of `s`; `None` when it lights no lane.
    #[inline(always)]
    fn light_for(&self, job: LightJob, depth: u32, s: &SurfaceLanes) -> Option<LightLanes<'_>> {
        let e = match job {
            LightJob::Point(i) => {
                let l = &self.point_lights[i];
                return Some(LightLanes {
                    position: Vec3s::splat(l.position),
                    intensity: Vec3s::splat(l.intensity),
                    falloff: l.falloff,
                    shape: l.shape,
                    range: l.range,
                    shadows: l.shadows,
                    light: l.index,
                    live: s.live,
                });
            }
            LightJob::AreaPoint(e) | LightJob::AreaSample(e, _) => e,
        };
        let al = &self.area_lights[e];
        // An emitter does not light itself (its own points lie in its plane).
        let mut not_self = Mask::splat(true);
        for (i, m) in not_self.0.iter_mut().enumerate() {
            *m = s.mesh[i] as usize != al.mesh;
        }
        let live = s.live & not_self;
        if !live.any() {
            return None;
        }
        let le = Vec3s::splat(al.emission);
        let (position, intensity, len) = match job {
            LightJob::AreaSample(_, k) => {
                // N stratified samples of the emitter's area: each is a point light of
                // intensity L_e |cos θ_l| A / N (the Monte Carlo estimator of the reflection
                // equation over the emitter).
                let n = self.area_samples;
                let sample = area_sample_hash(depth, e, k);
                let (mut su, mut sv) = (F32s::splat(0.0), F32s::splat(0.0));
                for i in 0..LANES {
                    (su.0[i], sv.0[i]) = self.area_sample_uv(s.key[i], sample, k);
                }
                let (q, nl) = al.sample_lanes(su, sv);
                let to = s.p - q;
                let len = to.length();
                let cos_l = (nl.dot(to) / len).abs();
                (q, le * (cos_l * al.area / n as f32), len)
            }
            _ => {
                // The emitter's far field: a point light at the centroid whose intensity is
                // L_e times the area it shows towards p, L_e·Σ A_k |n_k·ω| (L_e·A·|cos θ_l|
                // when flat; |cos| as emitters are two-sided). An isotropic L_e·A would
                // over-light what sees the emitter edge-on.
                let to = s.p - al.centroid;
                let len = to.length();
                let mut shown = F32s::splat(0.0);
                for (nk, ak) in &al.lobes {
                    shown = shown + (Vec3s::splat(*nk).dot(to) / len).abs() * *ak;
                }
                (Vec3s::splat(al.centroid), le * shown, len)
            }
        };
        Some(LightLanes {
            position,
            intensity,
            falloff: Falloff::InverseSquare,
            shape: Shape::Point,
            range: None,
            shadows: self.effects.area_shadows,
            light: AREA,
            live: live & len.test(|l| l > 0.0),
        })
    }

    /// One light at every lane of `s`: `f_att · I_p · [k_d O_d (N·L) + k_s O_s (lobe)^n]`
    /// times the path weight (and a spot light's cone and the range window), where the light
    /// is above both the geometric and the shading surface.
    #[inline(always)]
    fn light_lanes(&self, s: &SurfaceLanes, m: &MaterialLanes, l: &LightLanes<'_>) -> Contribution {
        if let Shape::Directional(towards, _) = l.shape {
            return self.directional_lanes(s, m, l, towards);
        }
        let to_light = l.position - s.p;
        // A light behind the geometric surface, or below the shading normal, contributes
        // nothing: sign tests need no normalisation. (Written as "not at or below zero": a
        // NaN passes, as it always has, and is caught by the saturation.)
        let below = |d: F32s| d.test(|d| d <= 0.0);
        let above = !below(s.ng.dot(to_light)) & !below(s.ns.dot(to_light));
        // Scaled by its largest component before squaring, so that |L|² neither underflows
        // (a light 1e-22 above the point: d² subnormal, L off unit length by 2%, N·L > 1) nor
        // overflows (a light 1e20 away would be skipped): tests/stability/extreme.rs. A light
        // at the shading point has no direction and contributes nothing.
        let big = to_light.abs_max_element();
        let apart = big.positive_finite();
        let u = to_light * (1.0 / big);
        let len = u.length();
        let d = big * len;
        let dir = u * (1.0 / len);
        let n_dot_l = s.ns.dot(dir);
        let mut lit = l.live & above & apart & !below(n_dot_l);
        let term = local_brdf_term_lanes(m, self.model, self.terms, lit, (s.ns, dir, s.v), n_dot_l);
        if !self.is_ungated() {
            lit = lit & !term.is_zero();
        }
        let w = s.weight;
        let mut c = match l.falloff {
            Falloff::None => term * l.intensity * w,
            Falloff::Lecture(a) => term * l.intensity * (w * lecture_factor(a, d)),
            Falloff::InverseSquare => term * l.intensity * (w / (d * d)),
        };
        // The cone and the window, per light: a point light without a range skips both.
        let shaped = match (l.shape, l.range) {
            (Shape::Spot(cone), range) => {
                let cd = -Vec3s::splat(cone.axis).dot(dir);
                let a = (cd * cone.scale + cone.offset).map(|a| a.clamp(0.0, 1.0));
                let k = a * a;
                Some(match range {
                    Some(r) => k * d.map(|d| window(d, r)),
                    None => k,
                })
            }
            (_, Some(r)) => Some(d.map(|d| window(d, r))),
            _ => None,
        };
        if let Some(k) = shaped {
            c = c * k;
            if !self.is_ungated() {
                lit = lit & k.test(|k| k > 0.0);
            }
        }
        Contribution {
            radiance: c,
            lit,
            saturated: needs_saturation_lanes(c),
            target: l.position,
            to_infinity: false,
            shadows: l.shadows,
            light: l.light,
        }
    }

    /// A directional light at every lane of `s`, `towards` it (unit): `I · [k_d O_d (N·L) +
    /// k_s O_s (lobe)^n]` times the path weight, with no falloff, where it is above both
    /// the geometric and the shading surface; its shadow rays go to infinity.
    #[inline(always)]
    fn directional_lanes(
        &self,
        s: &SurfaceLanes,
        m: &MaterialLanes,
        l: &LightLanes<'_>,
        towards: Vec3,
    ) -> Contribution {
        let dir = Vec3s::splat(towards);
        let below = |d: F32s| d.test(|d| d <= 0.0);
        let n_dot_l = s.ns.dot(dir);
        let mut lit = l.live & !below(s.ng.dot(dir)) & !below(n_dot_l);
        let term = local_brdf_term_lanes(m, self.model, self.terms, lit, (s.ns, dir, s.v), n_dot_l);
        if !self.is_ungated() {
            lit = lit & !term.is_zero();
        }
        let c = term * l.intensity * s.weight;
        Contribution {
            radiance: c,
            lit,
            saturated: needs_saturation_lanes(c),
            target: dir,
            to_infinity: true,
            shadows: l.shadows,
            light: l.light,
        }
    }
}

/// The hash shared by sample `k` of area light `e` at `depth`, mixed with each path's key.
#[inline(always)]
pub(super) fn area_sample_hash(depth: u32, e: usize, k: u32) -> u64 {
    hash(((depth as u64) << 48) | ((e as u64) << 32) | k as u64)
}

impl TileIntegrator<'_> {
    /// Where sample `k` (of hash `sample`, [`area_sample_hash`]) of an area light falls for
    /// the path `key`, in the emitter's `(u, v)`: jittered strata, `√N × √N` cells when `N` is
    /// a square.
    #[inline(always)]
    pub(super) fn area_sample_uv(&self, key: u64, sample: u64, k: u32) -> (f32, f32) {
        let (sx, sy) = self.area_strata;
        let (j0, j1) = unit_floats(hash(key ^ sample));
        let (cx, cy) = ((k % sx) as f32, (k / sx) as f32);
        ((cx + j0) / sx as f32, (cy + j1) / sy as f32)
    }
}

/// [`Attenuation::factor`] per lane.
#[inline(always)]
fn lecture_factor(a: &Attenuation, d: F32s) -> F32s {
    d.map(|x| a.factor(x))
}
