//! The geometry of spawned rays: mirror reflection, Snell refraction with total internal
//! reflection, and the robust origin offset that keeps a spawned ray off the surface it
//! leaves (no fixed epsilon).

use crate::lanes::{F32s, Vec3s};
use glam::Vec3;

/// Moves a point off a surface: `p + distance · n`, or `p` where that is not finite.
///
/// `n` is the unit geometric normal on the side the new ray leaves towards, and `distance`
/// the bound [`offset_distance`] gives for the hit point `p`. `p` should be the hit point
/// reconstructed from barycentrics (`origin + t·dir` has an error proportional to `t`).
#[inline]
pub fn offset_ray_origin(p: Vec3, n: Vec3, distance: f32) -> Vec3 {
    let q = p + n * distance;
    if q.is_finite() {
        q
    } else {
        p
    }
}

/// [`offset_ray_origin`] in 16 lanes, bit for bit.
#[inline(always)]
pub(crate) fn offset_ray_origin_lanes(p: Vec3s, n: Vec3s, distance: F32s) -> Vec3s {
    let q = p + n * distance;
    Vec3s::select(q.is_finite(), q, p)
}

/// How far along its unit normal `n` a spawned ray's origin must start from the hit point
/// `p = b₀·v₀ + b₁·v₁ + b₂·v₂` of the triangle `v` so that the next intersection test cannot
/// find the surface it leaves. The sum of two error bounds, neither a fixed multiple of the
/// coordinates' magnitude:
///
/// - **The hit point's own error** (pbrt-v4, "Robust spawned ray origins"): reconstructing
///   `p` from barycentrics in f32, with `b₀ = 1 − b₁ − b₂` rounded, is off the triangle's
///   plane by at most `γ₇ · Σ |bᵢ|·|vᵢ|` per coordinate, where `γₙ = n·u / (1 − n·u)` and
///   `u = 2⁻²⁴`. Two more units of `u` cover the rounding of `p + distance · n` itself, so
///   the bound is `γ₉ · (|n| · Σ |bᵢ|·|vᵢ|)`. This part grows with the distance from the
///   origin: 9 units of roundoff of the hit point's coordinates along the normal (4.5 to 9
///   of their ulps).
/// - **The intersector's own error.** Every backend's test starts by translating the
///   triangle to the ray origin (`vᵢ − o`; exact between coordinates within a factor 2 of
///   each other) and computes `t` from the translated vertices, whose magnitude is the
///   triangle's extent (its bounding box's largest side), not its position. Its rounding is
///   some ulps of that extent, more for thin triangles and grazing rays (their edge
///   functions and normals cancel); the origin must be farther off the plane than that:
///   `2⁻¹⁴ · extent`. Measured on the shipped scenes' shadow rays towards lights above the
///   surface (2.0 million rays, every pixel centre of kitchen, dragon, buddha and bunny, on
///   Embree and the watertight test): at 2⁻¹⁸ · extent 2 rays of the kitchen hit their own
///   triangle in the watertight test (12 at 2⁻²⁰), at 2⁻¹⁶ none; 2⁻¹⁴ is 4 times that.
///
/// Both parts move with the scene's scale, and only the first with its position: a unit
/// triangle 1e4 from the origin gets 5e-3 to 9e-3 (`γ₉ · 1e4`, times up to √3 for a normal
/// oblique to the position) plus 6e-5, where the earlier rule, 256 ulps of the largest
/// coordinate, moved the origin 0.25, through the contact shadows and thin walls of the
/// scene. A scene loaded from a file is moved next to the origin first (see
/// `scene::recentring_shift`), so that the first part stays small too.
#[inline]
pub fn offset_distance(v: [Vec3; 3], b: [f32; 3], n: Vec3) -> f32 {
    let magnitude = v[0].abs() * b[0].abs() + v[1].abs() * b[1].abs() + v[2].abs() * b[2].abs();
    let lo = v[0].min(v[1]).min(v[2]);
    let hi = v[0].max(v[1]).max(v[2]);
    let extent = (hi - lo).max_element();
    POINT_ERROR * n.abs().dot(magnitude) + TEST_ERROR * extent
}

/// [`offset_distance`] in 16 lanes, bit for bit (a NaN may come out with another sign).
#[inline(always)]
pub(crate) fn offset_distance_lanes(v: [Vec3s; 3], b: [F32s; 3], n: Vec3s) -> F32s {
    let magnitude = v[0].abs() * b[0].abs() + v[1].abs() * b[1].abs() + v[2].abs() * b[2].abs();
    let lo = v[0].min(v[1]).min(v[2]);
    let hi = v[0].max(v[1]).max(v[2]);
    let extent = (hi - lo).max_element();
    POINT_ERROR * n.abs().dot(magnitude) + TEST_ERROR * extent
}

/// The unit roundoff of f32.
const U: f32 = f32::EPSILON / 2.0;
/// `γ₉`: the hit point's error bound, per unit of `Σ |bᵢ|·|vᵢ|`.
const POINT_ERROR: f32 = 9.0 * U / (1.0 - 9.0 * U);
/// The intersection tests' error, per unit of the triangle's extent: 2⁻¹⁴.
const TEST_ERROR: f32 = 1.0 / 16384.0;

/// The mirror direction of `d` about the unit normal `n` (either side).
#[inline]
pub fn reflect(d: Vec3, n: Vec3) -> Vec3 {
    d - 2.0 * d.dot(n) * n
}

/// The refracted direction of the unit direction `d` through a surface with unit normal `n`
/// facing against `d` (`d·n < 0`), for the ratio `eta = η_incident / η_transmitted`.
/// `None` on total internal reflection. The result is unit length.
#[inline]
pub fn refract(d: Vec3, n: Vec3, eta: f32) -> Option<Vec3> {
    let cos_i = (-d.dot(n)).clamp(0.0, 1.0);
    // cos²θt = 1 − η²(1 − cos²θi), evaluated as (1 − η)(1 + η) + η² cos²θi: the textbook
    // order computes sin²θt ≈ 1 first and then 1 − sin²θt, which cancels for grazing rays
    // (at cos θi = 1e-3 it bends rays by 0.7% even for η = 1); this order is exact for
    // η = 1 and cancels only near the critical angle, where the answer is ill-conditioned.
    let cos2_t = (1.0 - eta) * (1.0 + eta) + eta * eta * (cos_i * cos_i);
    if cos2_t <= 0.0 {
        return None;
    }
    let cos_t = cos2_t.sqrt();
    Some((eta * d + (eta * cos_i - cos_t) * n).normalize())
}

/// [`reflect`] in 16 lanes, bit for bit.
#[inline(always)]
pub(crate) fn reflect_lanes(d: Vec3s, n: Vec3s) -> Vec3s {
    d - n * (d.dot(n) * 2.0)
}

/// [`refract`] in 16 lanes, bit for bit: the direction, and the lanes where there is one
/// (no total internal reflection; other lanes hold unspecified values).
#[inline(always)]
pub(crate) fn refract_lanes(d: Vec3s, n: Vec3s, eta: F32s) -> (Vec3s, crate::lanes::Mask) {
    let cos_i = (-d.dot(n)).map(|c| c.clamp(0.0, 1.0));
    let cos2_t = (1.0 - eta) * (1.0 + eta) + eta * eta * (cos_i * cos_i);
    // As `refract`'s `cos2_t <= 0.0` test: a NaN passes.
    let some = cos2_t.test(|c| (c > 0.0) | c.is_nan());
    let cos_t = cos2_t.sqrt();
    let t = (d * eta + n * (eta * cos_i - cos_t)).normalize();
    (t, some)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Random triangles of extent 1e-3 … 1e3 placed 1 … 1e7 from the origin, hit points from
    /// random barycentrics reconstructed as the integrator does: the offset origin lies on the
    /// normal's side of the triangle's exact plane (f64 from the f32 vertices) every time, and
    /// no farther off it than the bound says, so its size is known at every distance.
    #[test]
    fn offset_origins_leave_the_exact_plane_on_the_normal_side_at_every_distance() {
        let mut rng = crate::rng::SplitMix64(11);
        let mut r = move || rng.next_f32() * 2.0 - 1.0;
        for far in [1.0f32, 1e2, 1e4, 1e5, 1e6, 1e7] {
            for size in [1e-3f32, 1.0, 1e3] {
                for _ in 0..2000 {
                    let at = Vec3::new(r(), r(), r()) * far;
                    let v = [0; 3].map(|_| at + Vec3::new(r(), r(), r()) * size);
                    let n = (v[1] - v[0]).cross(v[2] - v[0]).normalize_or_zero();
                    if n == Vec3::ZERO {
                        continue;
                    }
                    let (u, w) = (r().abs(), r().abs());
                    let (u, w) = if u + w > 1.0 {
                        (1.0 - u, 1.0 - w)
                    } else {
                        (u, w)
                    };
                    let b = [1.0 - u - w, u, w];
                    let p = v[0] * b[0] + v[1] * b[1] + v[2] * b[2];
                    let d = offset_distance(v, b, n);
                    let d64 = |q: Vec3| {
                        let (a, e1, e2) = (v[0].as_dvec3(), v[1].as_dvec3(), v[2].as_dvec3());
                        let m = (e1 - a).cross(e2 - a).normalize();
                        (q.as_dvec3() - a).dot(m)
                    };
                    for side in [n, -n] {
                        let q = offset_ray_origin(p, side, d);
                        let off = d64(q) * side.as_dvec3().dot(n.as_dvec3()).signum();
                        assert!(off > 0.0, "far {far} size {size}: {p} -> {q}, {off}");
                        assert!(off <= 2.0 * d as f64, "far {far} size {size}: {off} > {d}");
                    }
                    // About 9 ulps of the position along the normal, plus 2^-14 of the extent
                    // (at most twice the size).
                    let bound = far * 3f32.sqrt() * 2.0 * 9.0 * f32::EPSILON + size * 1.3e-4;
                    assert!(d <= bound, "far {far} size {size}: {d} > {bound}");
                }
            }
        }
    }

    #[test]
    fn offsets_in_lanes_are_the_scalar_ones_bit_for_bit() {
        let values = [
            0.0f32,
            -0.0,
            1e-30,
            0.7,
            -0.3,
            559.0,
            -1e4,
            1e5,
            3.4e38,
            f32::INFINITY,
            f32::NAN,
        ];
        let mut rng = crate::rng::SplitMix64(5);
        for _ in 0..64 {
            let mut pick = || values[(rng.next_u64() % values.len() as u64) as usize];
            let mut lanes = [Vec3s::splat(Vec3::ZERO); 5];
            let mut b = [F32s::splat(0.0); 3];
            for i in 0..16 {
                for l in lanes.iter_mut() {
                    l.set(i, Vec3::new(pick(), pick(), pick()));
                }
                for bk in b.iter_mut() {
                    bk.0[i] = pick();
                }
            }
            let [v0, v1, v2, p, n] = lanes;
            let d = offset_distance_lanes([v0, v1, v2], b, n);
            let q = offset_ray_origin_lanes(p, n, d);
            // Bit for bit, except that a NaN is any NaN: which operand's NaN an addition
            // passes on depends on the order the compiler puts commutative operands in.
            let bits = |x: f32| {
                if x.is_nan() {
                    f32::NAN.to_bits()
                } else {
                    x.to_bits()
                }
            };
            for i in 0..16 {
                let vbits = |v: Vec3| v.to_array().map(bits);
                let di = offset_distance(
                    [v0.get(i), v1.get(i), v2.get(i)],
                    [b[0].0[i], b[1].0[i], b[2].0[i]],
                    n.get(i),
                );
                assert_eq!(bits(d.0[i]), bits(di));
                let qi = offset_ray_origin(p.get(i), n.get(i), di);
                assert_eq!(vbits(q.get(i)), vbits(qi));
            }
        }
    }

    #[test]
    fn reflection_and_refraction_in_lanes_are_the_scalar_ones_bit_for_bit() {
        let mut rng = crate::rng::SplitMix64(7);
        let unit = |rng: &mut crate::rng::SplitMix64| {
            Vec3::new(
                rng.next_f32() - 0.5,
                rng.next_f32() - 0.5,
                rng.next_f32() - 0.5,
            )
            .normalize()
        };
        for _ in 0..64 {
            let (mut d, mut n, mut eta) = (
                Vec3s::splat(Vec3::ZERO),
                Vec3s::splat(Vec3::ZERO),
                F32s::splat(0.0),
            );
            for i in 0..16 {
                let (a, b) = (unit(&mut rng), unit(&mut rng));
                // Towards the surface, as the integrator calls it; grazing and head-on too.
                let b = if a.dot(b) > 0.0 { -b } else { b };
                let b = match i {
                    0 => -a,
                    1 => (b - a * a.dot(b)).normalize(),
                    _ => b,
                };
                d.set(i, a);
                n.set(i, b);
                eta.0[i] = [1.0, 1.0 / 1.5, 1.5, 1.33, 2.4][i % 5];
            }
            let r = reflect_lanes(d, n);
            let (t, some) = refract_lanes(d, n, eta);
            for i in 0..16 {
                let bits = |v: Vec3| v.to_array().map(f32::to_bits);
                assert_eq!(bits(r.get(i)), bits(reflect(d.get(i), n.get(i))));
                match refract(d.get(i), n.get(i), eta.0[i]) {
                    Some(s) => {
                        assert!(some.0[i]);
                        assert_eq!(bits(t.get(i)), bits(s));
                    }
                    None => assert!(!some.0[i]),
                }
            }
        }
    }

    #[test]
    fn reflect_and_refract() {
        let d = Vec3::new(1.0, -1.0, 0.0).normalize();
        assert!((reflect(d, Vec3::Y) - Vec3::new(1.0, 1.0, 0.0).normalize()).length() < 1e-6);
        // ior 1: no bending, also at grazing incidence (cos θ = 1e-3).
        assert!((refract(d, Vec3::Y, 1.0).unwrap() - d).length() < 1e-6);
        let graze = Vec3::new(1.0, -1e-3, 0.0).normalize();
        assert!((refract(graze, Vec3::Y, 1.0).unwrap() - graze).length() < 1e-7);
        // Snell: sin θt = sin θi / 1.5.
        let t = refract(d, Vec3::Y, 1.0 / 1.5).unwrap();
        assert!((t.x - (45f32.to_radians().sin() / 1.5)).abs() < 1e-6);
        // From glass to air beyond the critical angle (41.8° for 1.5): TIR.
        let steep = Vec3::new(45f32.to_radians().sin(), -45f32.to_radians().cos(), 0.0);
        assert!(refract(steep, Vec3::Y, 1.5).is_none());
    }
}
