//! The geometry of spawned rays: mirror reflection, Snell refraction with total internal
//! reflection, and the robust origin offset that keeps a spawned ray off the surface it
//! leaves (no fixed epsilon).

use crate::lanes::{F32s, Vec3s};
use glam::Vec3;

/// Moves a point off a surface along `n` by an amount that scales with the magnitudes
/// involved (Wächter and Binder, "A Fast and Robust Method for Avoiding Self-Intersection",
/// Ray Tracing Gems ch. 6): per coordinate, 256·n ulps away from the surface, or `n / 65536`
/// absolute for coordinates within 1/32 of zero, where ulps are too small to help; and in
/// every coordinate at least `n` times 256 ulps of `scale`, the largest coordinate magnitude
/// of the triangle the point lies on (see [`triangle_scale`]).
///
/// Why the floor: Wächter and Binder's per-coordinate offset assumes each coordinate's error
/// is proportional to that coordinate. The error of the next intersection test is not: a
/// watertight test translates the vertices to the ray origin and shears them, and its
/// rounding is a few ulps of the *largest* coordinates involved. A wall in the plane x = 0
/// with y and z up to 559 (the Cornell box's) got an origin 1.5e-5 off the wall, less than an
/// ulp of 559, so its shadow rays hit the wall itself at t = 0 in the watertight backends
/// (tests/stability/self_intersection.rs, "coordinate plane"). The barycentric hit point's own
/// error is likewise a few ulps of the vertices, not of the point.
///
/// `n` is the geometric normal on the side the new ray leaves towards. `p` should be the hit
/// point reconstructed from barycentrics (`origin + t·dir` has error proportional to `t`).
#[inline]
pub fn offset_ray_origin(p: Vec3, n: Vec3, scale: f32) -> Vec3 {
    let floor = offset_floor(p.abs().max_element(), scale);
    Vec3::new(
        offset_axis(p.x, n.x, floor),
        offset_axis(p.y, n.y, floor),
        offset_axis(p.z, n.z, floor),
    )
}

/// [`offset_ray_origin`] in 16 lanes, bit for bit.
#[inline(always)]
pub(crate) fn offset_ray_origin_lanes(p: Vec3s, n: Vec3s, scale: F32s) -> Vec3s {
    let floor = p.abs_max_element().zip(scale, offset_floor);
    let axis = |p: F32s, n: F32s| F32s::zip3(p, n, floor, offset_axis);
    Vec3s {
        x: axis(p.x, n.x),
        y: axis(p.y, n.y),
        z: axis(p.z, n.z),
    }
}

/// The floor of the offset for a point of largest magnitude `m` on a triangle of `scale`:
/// 256 ulps of the larger (within a factor 2: ulp(x) ∈ (x·2^-24, x·2^-23]).
#[inline(always)]
fn offset_floor(m: f32, scale: f32) -> f32 {
    let m = m.max(scale);
    if m.is_finite() {
        m * (INT_SCALE * f32::EPSILON)
    } else {
        0.0
    }
}

/// Offsets per coordinate below this magnitude are absolute, not in ulps.
const ORIGIN: f32 = 1.0 / 32.0;
/// The absolute offset near the origin, per unit of normal.
const FLOAT_SCALE: f32 = 1.0 / 65536.0;
/// The offset in ulps, per unit of normal.
const INT_SCALE: f32 = 256.0;

/// One coordinate `p` moved along normal coordinate `n`: by whichever moves farther, the
/// per-coordinate offset or the `floor` along `n`.
///
/// Every candidate is computed and the result picked by selects, with no branch, so that the
/// lane version ([`offset_ray_origin_lanes`]) compiles to vector instructions.
#[inline(always)]
fn offset_axis(p: f32, n: f32, floor: f32) -> f32 {
    // Moving the bit pattern by `of` moves the value by `of` ulps, away from zero when p and
    // n agree in sign, towards it otherwise.
    let of = (INT_SCALE * n) as i32;
    let bits = p.to_bits() as i32;
    let moved = if p < 0.0 {
        bits.wrapping_sub(of)
    } else {
        bits.wrapping_add(of)
    };
    let q = f32::from_bits(moved as u32);
    let in_ulps = if q.is_finite() { q } else { p };
    let near_zero = p + FLOAT_SCALE * n;
    let per_coordinate = if p.abs() < ORIGIN { near_zero } else { in_ulps };
    let floored = p + n * floor;
    let farther = if n > 0.0 {
        per_coordinate.max(floored)
    } else {
        per_coordinate.min(floored)
    };
    if floored.is_finite() {
        farther
    } else {
        per_coordinate
    }
}

/// The largest coordinate magnitude of a triangle: the `scale` of [`offset_ray_origin`].
#[inline]
pub fn triangle_scale(a: Vec3, b: Vec3, c: Vec3) -> f32 {
    a.abs().max(b.abs()).max(c.abs()).max_element()
}

/// [`triangle_scale`] in 16 lanes, bit for bit.
#[inline(always)]
pub(crate) fn triangle_scale_lanes(a: Vec3s, b: Vec3s, c: Vec3s) -> F32s {
    let axis = |a: F32s, b: F32s, c: F32s| a.abs().max_gt(b.abs()).max_gt(c.abs());
    let m = Vec3s {
        x: axis(a.x, b.x, c.x),
        y: axis(a.y, b.y, c.y),
        z: axis(a.z, b.z, c.z),
    };
    m.x.max_gt(m.y).max_gt(m.z)
}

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
    let some = cos2_t.test(|c| c > 0.0 || c.is_nan());
    let cos_t = cos2_t.sqrt();
    let t = (d * eta + n * (eta * cos_i - cos_t)).normalize();
    (t, some)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offset_moves_to_the_right_side_at_every_scale() {
        for scale in [1e-3f32, 1.0, 1e2, 1e4, 1e6, 1e9] {
            for n in [
                Vec3::X,
                -Vec3::Y,
                Vec3::new(0.6, -0.8, 0.0),
                Vec3::new(0.0, 0.0, -1.0),
            ] {
                let p = Vec3::new(0.7, -0.3, 0.2) * scale;
                let q = offset_ray_origin(p, n, 0.0);
                assert!((q - p).dot(n) > 0.0, "scale {scale} n {n}: {p} -> {q}");
                // ... and by a small amount relative to the magnitude (at most ~256 ulps).
                assert!(
                    (q - p).length() <= p.abs().max_element() * 256.0 * f32::EPSILON * 2.0 + 1e-4
                );
            }
        }
    }

    /// The branching form `offset_axis` was written in first, kept as the reference for the
    /// select form.
    fn offset_axis_branching(p: f32, n: f32, floor: f32) -> f32 {
        let per_coordinate = if p.abs() < ORIGIN {
            p + FLOAT_SCALE * n
        } else {
            let of = (INT_SCALE * n) as i32;
            let bits = p.to_bits() as i32;
            let moved = if p < 0.0 {
                bits.wrapping_sub(of)
            } else {
                bits.wrapping_add(of)
            };
            let q = f32::from_bits(moved as u32);
            if q.is_finite() {
                q
            } else {
                p
            }
        };
        let floored = p + n * floor;
        if !floored.is_finite() {
            return per_coordinate;
        }
        if n > 0.0 {
            per_coordinate.max(floored)
        } else {
            per_coordinate.min(floored)
        }
    }

    #[test]
    fn offset_in_selects_and_in_lanes_is_the_branching_offset_bit_for_bit() {
        let values = [
            0.0f32,
            -0.0,
            1e-30,
            -1e-30,
            0.01,
            -0.03125,
            0.03125,
            0.7,
            -0.3,
            1.0,
            559.0,
            -1e4,
            1e5,
            3.4e38,
            -3.4e38,
            f32::MAX,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            f32::MIN_POSITIVE,
        ];
        let normals = [0.0f32, -0.0, 1.0, -1.0, 0.6, -0.8, 1e-7, f32::NAN, 1e9];
        let floors = [0.0f32, 1e-5, 3e-4, 0.3, f32::INFINITY];
        let mut cases = Vec::new();
        for &p in &values {
            for &n in &normals {
                for &f in &floors {
                    cases.push((p, n, f));
                    assert_eq!(
                        offset_axis(p, n, f).to_bits(),
                        offset_axis_branching(p, n, f).to_bits(),
                        "p {p} n {n} floor {f}"
                    );
                }
            }
        }
        // The lane version against the scalar one, 16 points at a time.
        let mut scalar = Vec::new();
        let mut laned = Vec::new();
        for chunk in cases.chunks(16) {
            let lane = |f: fn(&(f32, f32, f32)) -> f32| {
                F32s(std::array::from_fn(|i| chunk.get(i).map_or(1.0, f)))
            };
            let p = lane(|c| c.0);
            let n = lane(|c| c.1);
            let scale = lane(|c| c.2);
            let ps = Vec3s {
                x: p,
                y: n,
                z: scale,
            };
            let ns = Vec3s { x: n, y: p, z: n };
            let out = offset_ray_origin_lanes(ps, ns, scale);
            for (i, _) in chunk.iter().enumerate() {
                let q = offset_ray_origin(ps.get(i), ns.get(i), scale.0[i]);
                scalar.push([q.x.to_bits(), q.y.to_bits(), q.z.to_bits()]);
                let o = out.get(i);
                laned.push([o.x.to_bits(), o.y.to_bits(), o.z.to_bits()]);
            }
        }
        assert_eq!(scalar, laned);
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
