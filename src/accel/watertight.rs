//! The watertight ray/triangle test of Woop, Benthin and Wald (JCGT 2013).
//!
//! The ray is sheared so that it points along +z from the origin; each triangle is then a 2D
//! problem whose edge functions are evaluated identically for the two triangles that share an
//! edge, so no ray can slip between them. When an edge function comes out exactly zero the
//! three are recomputed in f64, which settles the sign for rays through edges and vertices.

use crate::ray::Ray;
use glam::Vec3;

/// Per-ray constants of the test, computed once per ray.
#[derive(Clone, Copy, Debug)]
pub struct ShearedRay {
    origin: Vec3,
    kx: usize,
    ky: usize,
    kz: usize,
    sx: f32,
    sy: f32,
    sz: f32,
    /// The ray's `[tmin, tmax]`.
    pub tmin: f32,
    /// See `tmin`.
    pub tmax: f32,
}

/// Where a ray meets a triangle: `t`, and barycentrics `u` (of the second vertex) and `v`
/// (of the third).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    /// Distance in units of the ray direction.
    pub t: f32,
    /// Weight of the second vertex.
    pub u: f32,
    /// Weight of the third vertex.
    pub v: f32,
}

impl ShearedRay {
    /// Precomputes the shear for `ray`. The direction must be non-zero.
    #[inline]
    pub fn new(ray: &Ray) -> Self {
        let d = ray.dir;
        let a = d.abs();
        // kz: the dominant axis; kx, ky the others, swapped to keep the winding.
        let kz = if a.x > a.y {
            if a.x > a.z {
                0
            } else {
                2
            }
        } else if a.y > a.z {
            1
        } else {
            2
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        Self {
            origin: ray.origin,
            kx,
            ky,
            kz,
            sx: d[kx] / d[kz],
            sy: d[ky] / d[kz],
            sz: 1.0 / d[kz],
            tmin: ray.tmin,
            tmax: ray.tmax,
        }
    }

    /// Intersects the triangle `(p0, p1, p2)`. Both sides count. Returns a hit with
    /// `t` in `[tmin, tmax]`, or `None`.
    #[inline]
    pub fn intersect(&self, p0: Vec3, p1: Vec3, p2: Vec3) -> Option<TriangleHit> {
        self.intersect_until(p0, p1, p2, self.tmax)
    }

    /// As [`intersect`](Self::intersect) but with `t <= tmax` replaced by `t <= tmax_now` (the
    /// closest hit so far, during a traversal).
    #[inline]
    pub fn intersect_until(
        &self,
        p0: Vec3,
        p1: Vec3,
        p2: Vec3,
        tmax_now: f32,
    ) -> Option<TriangleHit> {
        let (kx, ky, kz) = (self.kx, self.ky, self.kz);
        let a = p0 - self.origin;
        let b = p1 - self.origin;
        let c = p2 - self.origin;
        let ax = a[kx] - self.sx * a[kz];
        let ay = a[ky] - self.sy * a[kz];
        let bx = b[kx] - self.sx * b[kz];
        let by = b[ky] - self.sy * b[kz];
        let cx = c[kx] - self.sx * c[kz];
        let cy = c[ky] - self.sy * c[kz];

        let mut e0 = bx * cy - by * cx;
        let mut e1 = cx * ay - cy * ax;
        let mut e2 = ax * by - ay * bx;
        if e0 == 0.0 || e1 == 0.0 || e2 == 0.0 {
            // On an edge (or vertex) in f32: decide in f64, where the products are exact.
            let (ax, ay, bx, by, cx, cy) = (
                ax as f64, ay as f64, bx as f64, by as f64, cx as f64, cy as f64,
            );
            e0 = (bx * cy - by * cx) as f32;
            e1 = (cx * ay - cy * ax) as f32;
            e2 = (ax * by - ay * bx) as f32;
        }
        if (e0 < 0.0 || e1 < 0.0 || e2 < 0.0) && (e0 > 0.0 || e1 > 0.0 || e2 > 0.0) {
            return None;
        }
        let det = e0 + e1 + e2;
        if det == 0.0 {
            return None;
        }
        let az = self.sz * a[kz];
        let bz = self.sz * b[kz];
        let cz = self.sz * c[kz];
        let t_scaled = e0 * az + e1 * bz + e2 * cz;
        // Compare before dividing: t in [tmin, tmax_now] with the sign of det folded in.
        let (ts, ds) = if det < 0.0 {
            (-t_scaled, -det)
        } else {
            (t_scaled, det)
        };
        if ts < self.tmin * ds || ts > tmax_now * ds {
            return None;
        }
        let inv = 1.0 / det;
        let t = t_scaled * inv;
        if !(t >= self.tmin && t <= tmax_now && t.is_finite()) {
            // The division rounded across a bound, or overflowed: a ray parallel to the
            // plane and a subnormal distance off it has a subnormal det, 1/det = inf, and
            // would otherwise report a hit at t = inf with NaN barycentrics when tmax = inf
            // (tests/stability/axis_parallel.rs).
            return None;
        }
        Some(TriangleHit {
            t,
            u: e1 * inv,
            v: e2 * inv,
        })
    }
}

impl TriangleHit {
    /// The [`Hit`](crate::Hit) record for this hit on triangle `tri` with ids
    /// `(geometry id, primitive id)`: the normal follows the triangle's winding.
    #[inline]
    pub fn into_hit(self, tri: [Vec3; 3], (geom_id, prim_id): (u32, u32)) -> crate::Hit {
        crate::Hit {
            t: self.t,
            geom_id,
            prim_id,
            u: self.u,
            v: self.v,
            normal: triangle_normal(tri[0], tri[1], tri[2]),
        }
    }
}

/// The unit normal `normalize((p1 - p0) × (p2 - p0))` of a triangle, or zero if degenerate.
#[inline]
pub fn triangle_normal(p0: Vec3, p1: Vec3, p2: Vec3) -> Vec3 {
    (p1 - p0).cross(p2 - p0).normalize_or_zero()
}

/// Whether a triangle has no area and so can never be legitimately hit: its corners are
/// collinear (exactly, in f64, where differences and products of f32 coordinates are
/// exact up to one rounding) or its f32 normal vanishes, underflows or overflows.
///
/// The watertight test must not see such triangles: the shear to ray space rounds the
/// corners of a collinear triangle off their line, which gives it a tiny area and a hit
/// whose normal is zero (measured in `tests/stability/degenerate.rs`). Backends drop them
/// at build time, so the check costs nothing per ray.
pub fn is_degenerate(p0: Vec3, p1: Vec3, p2: Vec3) -> bool {
    if triangle_normal(p0, p1, p2) == Vec3::ZERO {
        return true;
    }
    let (a, b, c) = (p0.as_dvec3(), p1.as_dvec3(), p2.as_dvec3());
    (b - a).cross(c - a) == glam::DVec3::ZERO
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_hit_and_barycentrics() {
        let r = Ray::new(Vec3::new(0.0, 0.0, -1.0), Vec3::Z);
        let s = ShearedRay::new(&r);
        let h = s
            .intersect(
                Vec3::new(-1.0, -1.0, 0.0),
                Vec3::new(1.0, -1.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
            )
            .unwrap();
        assert_eq!(
            h,
            TriangleHit {
                t: 1.0,
                u: 0.25,
                v: 0.5
            }
        );
        // Reversed winding: same t, barycentrics follow the vertex order.
        let h = s
            .intersect(
                Vec3::new(-1.0, -1.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
                Vec3::new(1.0, -1.0, 0.0),
            )
            .unwrap();
        assert_eq!(
            h,
            TriangleHit {
                t: 1.0,
                u: 0.5,
                v: 0.25
            }
        );
    }

    #[test]
    fn shared_edge_is_hit_by_exactly_one_or_both_never_neither() {
        // Two triangles sharing the diagonal of the unit square; rays exactly on the diagonal.
        let (a, b, c, d) = (Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y);
        for k in 0..=64 {
            let x = k as f32 / 64.0;
            let r = Ray::new(Vec3::new(x, x, 1.0), Vec3::new(0.0, 0.0, -1.0));
            let s = ShearedRay::new(&r);
            let hits = [
                s.intersect(a, b, c).is_some(),
                s.intersect(a, c, d).is_some(),
            ];
            assert!(
                hits.iter().any(|&h| h),
                "ray at ({x}, {x}) leaked through the shared edge"
            );
        }
    }

    #[test]
    fn rays_parallel_to_the_plane_a_subnormal_distance_off_never_hit_at_infinity() {
        // Found by tests/stability/axis_parallel.rs: this ray runs 1e-45 above the plane of
        // the triangle, parallel to it (and away from it); det is subnormal, 1/det = inf, and
        // the test used to report t = inf with NaN barycentrics for tmax = inf.
        let (a, b, c) = (
            Vec3::new(0.125, 0.125, 0.0),
            Vec3::new(0.5, 0.125, 0.0),
            Vec3::new(0.5, 0.375, 0.0),
        );
        let r = Ray::new(Vec3::new(-1.25, -0.875, 1e-45), Vec3::new(-1.0, 1.0, 0.0));
        assert_eq!(ShearedRay::new(&r).intersect(a, b, c), None);
        // The same for other subnormal offsets and directions in the plane: never a hit, and
        // above all never one at infinity.
        for z in [1e-45f32, -1e-45, 3e-45, 1e-40, 0.0] {
            for d in [
                Vec3::new(-1.0, 1.0, 0.0),
                Vec3::new(1.0, 1.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(0.0, -1.0, -0.0),
            ] {
                for (x, y) in [(-1.25, -0.875), (0.0, 0.0), (1.0, 0.25), (0.3, -1.0)] {
                    let r = Ray::new(Vec3::new(x, y, z), d);
                    if let Some(h) = ShearedRay::new(&r).intersect(a, b, c) {
                        assert!(
                            h.t.is_finite() && h.u.is_finite() && h.v.is_finite(),
                            "z = {z}, d = {d}: {h:?}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn zero_area_triangles_are_degenerate_and_needles_are_not() {
        let (a, b) = (Vec3::new(-0.9, -0.9, 0.0), Vec3::new(-0.1, -0.9, 0.0));
        assert!(is_degenerate(a, b, (a + b) * 0.5));
        assert!(is_degenerate(a, a, b));
        assert!(is_degenerate(b, b, b));
        // Coordinates of magnitude 1e-30: the f32 cross product underflows to zero.
        assert!(is_degenerate(Vec3::ZERO, Vec3::X * 1e-30, Vec3::Y * 1e-30));
        // A needle of aspect ratio 1e6 has area.
        assert!(!is_degenerate(a, b, Vec3::new(-0.5, -0.899_999, 0.0)));
    }

    #[test]
    fn range_is_inclusive_and_respected() {
        let r = Ray::segment(Vec3::new(0.2, 0.2, -1.0), Vec3::Z, 0.0, 1.0);
        let tri = (Vec3::ZERO, Vec3::X, Vec3::Y);
        assert!(ShearedRay::new(&r).intersect(tri.0, tri.1, tri.2).is_some());
        let r = Ray::segment(Vec3::new(0.2, 0.2, -1.0), Vec3::Z, 0.0, 0.999_999);
        assert!(ShearedRay::new(&r).intersect(tri.0, tri.1, tri.2).is_none());
        let r = Ray::segment(Vec3::new(0.2, 0.2, -1.0), Vec3::Z, 1.000_001, 5.0);
        assert!(ShearedRay::new(&r).intersect(tri.0, tri.1, tri.2).is_none());
    }
}
