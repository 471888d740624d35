//! The watertight ray/triangle test of Woop, Benthin and Wald (JCGT 2013).
//!
//! The ray is sheared so that it points along +z from the origin; each triangle is then a 2D
//! problem whose edge functions are evaluated identically for the two triangles that share an
//! edge, so no ray can slip between them. When an edge function comes out exactly zero the
//! three are recomputed in f64, which settles the sign for rays through edges and vertices.

use crate::ray::Ray;
use glam::{Vec3, Vec3A, Vec3Swizzles};

/// A coordinate axis. As an index it is known to be below 3, so indexing a three-element
/// array with it is a plain load with no bounds check (glam's `Index<usize>` for `Vec3` is a
/// chain of compares and branches instead).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
enum Axis {
    X = 0,
    Y = 1,
    Z = 2,
}

impl Axis {
    /// The next axis in the cyclic order x → y → z → x.
    #[inline]
    fn next(self) -> Self {
        match self {
            Self::X => Self::Y,
            Self::Y => Self::Z,
            Self::Z => Self::X,
        }
    }
}

/// Coordinate `k` of `p`, read in place.
#[inline(always)]
fn coord(p: &Vec3, k: Axis) -> f32 {
    AsRef::<[f32; 3]>::as_ref(p)[k as usize]
}

/// A triangle laid out for [`ShearedRay`]: per axis, that coordinate of the three corners
/// side by side (lane `i` is corner `i`). The test then reads the ray's three axes as three
/// aligned loads and works on all three corners at once, with the same IEEE operations per
/// lane as a scalar implementation, so the results are the same bits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PackedTriangle {
    by_axis: [Vec3A; 3],
}

impl PackedTriangle {
    /// Packs the triangle `(p0, p1, p2)`.
    #[inline]
    pub fn new([p0, p1, p2]: [Vec3; 3]) -> Self {
        Self {
            by_axis: [
                Vec3A::new(p0.x, p1.x, p2.x),
                Vec3A::new(p0.y, p1.y, p2.y),
                Vec3A::new(p0.z, p1.z, p2.z),
            ],
        }
    }

    /// The corners `[p0, p1, p2]`, exactly as packed.
    #[inline]
    pub fn corners(&self) -> [Vec3; 3] {
        let [x, y, z] = self.by_axis;
        [
            Vec3::new(x.x, y.x, z.x),
            Vec3::new(x.y, y.y, z.y),
            Vec3::new(x.z, y.z, z.z),
        ]
    }

    /// Coordinate `k` of the three corners.
    #[inline(always)]
    fn axis(&self, k: Axis) -> Vec3A {
        self.by_axis[k as usize]
    }
}

/// Per-ray constants of the test, computed once per ray: the axis permutation, the shear and
/// the origin's coordinates in permuted order (each broadcast to every lane).
#[derive(Clone, Copy, Debug)]
pub struct ShearedRay {
    // The origin's coordinates along kx, ky, kz and the shear (dx/dz, dy/dz) in every lane,
    // ready to apply to all three corners at once.
    ox: Vec3A,
    oy: Vec3A,
    oz: Vec3A,
    sx: Vec3A,
    sy: Vec3A,
    sz: f32,
    kx: Axis,
    ky: Axis,
    kz: Axis,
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
        let d = &ray.dir;
        let a = d.abs();
        // kz: the dominant axis; kx, ky the others, swapped to keep the winding.
        let kz = if a.x > a.y {
            if a.x > a.z {
                Axis::X
            } else {
                Axis::Z
            }
        } else if a.y > a.z {
            Axis::Y
        } else {
            Axis::Z
        };
        let mut kx = kz.next();
        let mut ky = kx.next();
        let dz = coord(d, kz);
        if dz < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let o = &ray.origin;
        // (dx / dz, dy / dz, 1 / dz) in one division; each lane rounds as a scalar would.
        let shear = Vec3A::new(coord(d, kx), coord(d, ky), 1.0) / Vec3A::splat(dz);
        Self {
            ox: Vec3A::splat(coord(o, kx)),
            oy: Vec3A::splat(coord(o, ky)),
            oz: Vec3A::splat(coord(o, kz)),
            sx: Vec3A::splat(shear.x),
            sy: Vec3A::splat(shear.y),
            sz: shear.z,
            kx,
            ky,
            kz,
            tmin: ray.tmin,
            tmax: ray.tmax,
        }
    }

    /// Intersects the triangle `(p0, p1, p2)`. Both sides count. Returns a hit with
    /// `t` in `[tmin, tmax]`, or `None`.
    #[inline]
    pub fn intersect(&self, p0: Vec3, p1: Vec3, p2: Vec3) -> Option<TriangleHit> {
        self.intersect_packed(&PackedTriangle::new([p0, p1, p2]), self.tmax)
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
        self.intersect_packed(&PackedTriangle::new([p0, p1, p2]), tmax_now)
    }

    /// As [`intersect_until`](Self::intersect_until) for a triangle packed beforehand, the
    /// form for traversal loops (same results, bit for bit).
    #[inline(always)]
    pub fn intersect_packed(&self, tri: &PackedTriangle, tmax_now: f32) -> Option<TriangleHit> {
        // The corners relative to the origin in the ray's axis order; lane i is corner i.
        let pz = tri.axis(self.kz) - self.oz;
        // Sheared: lanes (ax, bx, cx) and (ay, by, cy) of the paper.
        let x = (tri.axis(self.kx) - self.ox) - self.sx * pz;
        let y = (tri.axis(self.ky) - self.oy) - self.sy * pz;
        // Edge functions (e0, e1, e2) = (bx·cy − by·cx, cx·ay − cy·ax, ax·by − ay·bx).
        let mut e = x.yzx() * y.zxy() - y.yzx() * x.zxy();
        if e.cmpeq(Vec3A::ZERO).any() {
            // On an edge (or vertex) in f32: decide in f64, where the products are exact.
            e = edges_f64(x, y);
        }
        if e.cmplt(Vec3A::ZERO).any() && e.cmpgt(Vec3A::ZERO).any() {
            return None;
        }
        let det = e.x + e.y + e.z;
        if det == 0.0 {
            return None;
        }
        let tz = e * (pz * self.sz);
        let t_scaled = tz.x + tz.y + tz.z;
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
            u: e.y * inv,
            v: e.z * inv,
        })
    }
}

/// The three edge functions from the sheared corners `x` = (ax, bx, cx), `y` = (ay, by, cy),
/// in f64 (exact products of f32 values), rounded back to f32. Rare (rays through edges and
/// vertices), so kept out of line to keep the leaf test small.
#[cold]
#[inline(never)]
fn edges_f64(x: Vec3A, y: Vec3A) -> Vec3A {
    let (ax, bx, cx) = (x.x as f64, x.y as f64, x.z as f64);
    let (ay, by, cy) = (y.x as f64, y.y as f64, y.z as f64);
    Vec3A::new(
        (bx * cy - by * cx) as f32,
        (cx * ay - cy * ax) as f32,
        (ax * by - ay * bx) as f32,
    )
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
