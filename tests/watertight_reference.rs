//! The leaf test (`accel::watertight`) against a plain scalar transcription of Woop, Benthin
//! and Wald's algorithm, bit for bit: same hit or miss, same t, u and v bits.
//!
//! The library's test reads triangles packed per axis and works on the three corners at once;
//! the reference below reads corners one coordinate at a time through `Vec3`'s `Index`, in the
//! paper's order. Both round the same IEEE operations in the same order, so every difference
//! is a bug. The rays are chosen where a leaf test is most fragile: axis-parallel directions
//! (zero and negative-zero components), ties between the largest direction components (which
//! decide the axis permutation), rays aimed exactly at vertices and edge points (where the f64
//! fallback decides), rays grazing or lying in the triangle's plane, degenerate triangles,
//! coordinates from 1e-6 to 1e6, direction lengths from 2^-60 to 2^60, and `tmax` exactly at
//! and just below the hit.

use glam::Vec3;
use whitted::accel::watertight::{PackedTriangle, ShearedRay, TriangleHit};
use whitted::mesh::procedural::SplitMix64;
use whitted::Ray;

/// The test as first written: per-ray permutation as `usize` axes, per-triangle reads
/// through `Vec3`'s `Index<usize>`.
struct Reference {
    origin: Vec3,
    kx: usize,
    ky: usize,
    kz: usize,
    sx: f32,
    sy: f32,
    sz: f32,
    tmin: f32,
}

/// What the reference found, and whether its f64 fallback ran.
struct Outcome {
    hit: Option<TriangleHit>,
    exact_edges: bool,
}

impl Reference {
    fn new(ray: &Ray) -> Self {
        let d = ray.dir;
        let a = d.abs();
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
        }
    }

    fn intersect_until(&self, p0: Vec3, p1: Vec3, p2: Vec3, tmax_now: f32) -> Outcome {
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
        let exact_edges = e0 == 0.0 || e1 == 0.0 || e2 == 0.0;
        if exact_edges {
            let (ax, ay, bx, by, cx, cy) = (
                ax as f64, ay as f64, bx as f64, by as f64, cx as f64, cy as f64,
            );
            e0 = (bx * cy - by * cx) as f32;
            e1 = (cx * ay - cy * ax) as f32;
            e2 = (ax * by - ay * bx) as f32;
        }
        let miss = Outcome {
            hit: None,
            exact_edges,
        };
        if (e0 < 0.0 || e1 < 0.0 || e2 < 0.0) && (e0 > 0.0 || e1 > 0.0 || e2 > 0.0) {
            return miss;
        }
        let det = e0 + e1 + e2;
        if det == 0.0 {
            return miss;
        }
        let az = self.sz * a[kz];
        let bz = self.sz * b[kz];
        let cz = self.sz * c[kz];
        let t_scaled = e0 * az + e1 * bz + e2 * cz;
        let (ts, ds) = if det < 0.0 {
            (-t_scaled, -det)
        } else {
            (t_scaled, det)
        };
        if ts < self.tmin * ds || ts > tmax_now * ds {
            return miss;
        }
        let inv = 1.0 / det;
        let t = t_scaled * inv;
        if !(t >= self.tmin && t <= tmax_now && t.is_finite()) {
            return miss;
        }
        Outcome {
            hit: Some(TriangleHit {
                t,
                u: e1 * inv,
                v: e2 * inv,
            }),
            exact_edges,
        }
    }
}

fn bits(h: Option<TriangleHit>) -> Option<[u32; 3]> {
    h.map(|h| [h.t.to_bits(), h.u.to_bits(), h.v.to_bits()])
}

/// What one family of cases covered.
#[derive(Default, Debug)]
struct Tally {
    cases: usize,
    hits: usize,
    exact_edges: usize,
    exact_edge_hits: usize,
}

/// Checks one case with every entry point of the library's test.
fn check(ray: &Ray, tri: [Vec3; 3], tmax_now: f32, tally: &mut Tally) {
    let want = Reference::new(ray).intersect_until(tri[0], tri[1], tri[2], tmax_now);
    let s = ShearedRay::new(ray);
    let packed = PackedTriangle::new(tri);
    let got = [
        s.intersect_packed(&packed, tmax_now),
        s.intersect_until(tri[0], tri[1], tri[2], tmax_now),
    ];
    for g in got {
        assert_eq!(
            bits(g),
            bits(want.hit),
            "ray {ray:?}, triangle {tri:?}, tmax_now {tmax_now}: got {g:?}, want {:?}",
            want.hit
        );
    }
    if tmax_now == ray.tmax {
        assert_eq!(bits(s.intersect(tri[0], tri[1], tri[2])), bits(want.hit));
    }
    tally.cases += 1;
    tally.hits += usize::from(want.hit.is_some());
    tally.exact_edges += usize::from(want.exact_edges);
    tally.exact_edge_hits += usize::from(want.exact_edges && want.hit.is_some());
}

/// Checks `ray` against `tri` with its own range, then with `tmax` exactly at the hit and
/// one ulp below it (the inclusive bound), and with a random closest-hit-so-far.
fn check_ranges(rng: &mut SplitMix64, ray: Ray, tri: [Vec3; 3], tally: &mut Tally) {
    check(&ray, tri, ray.tmax, tally);
    if let Some(h) = Reference::new(&ray)
        .intersect_until(tri[0], tri[1], tri[2], ray.tmax)
        .hit
    {
        check(&ray, tri, h.t, tally);
        if h.t > 0.0 {
            check(&ray, tri, f32::from_bits(h.t.to_bits() - 1), tally);
        }
        check(
            &Ray::segment(ray.origin, ray.dir, h.t, ray.tmax),
            tri,
            ray.tmax,
            tally,
        );
    }
    check(&ray, tri, rng.next_f32() * 4.0, tally);
}

/// A coordinate of magnitude up to `scale`: often a small multiple of a power of two (so that
/// corners and origins line up exactly), sometimes zero of either sign.
fn coordinate(rng: &mut SplitMix64, scale: f32) -> f32 {
    match rng.next_u64() % 8 {
        0 => 0.0,
        1 => -0.0,
        2 | 3 => ((rng.next_u64() % 9) as f32 - 4.0) * 0.25 * scale,
        _ => (rng.next_f32() * 2.0 - 1.0) * scale,
    }
}

fn point(rng: &mut SplitMix64, scale: f32) -> Vec3 {
    Vec3::new(
        coordinate(rng, scale),
        coordinate(rng, scale),
        coordinate(rng, scale),
    )
}

fn triangle(rng: &mut SplitMix64, scale: f32) -> [Vec3; 3] {
    let t = [point(rng, scale), point(rng, scale), point(rng, scale)];
    match rng.next_u64() % 6 {
        // Collinear: the middle corner on the segment of the other two.
        0 => [t[0], (t[0] + t[2]) * 0.5, t[2]],
        // Two corners equal.
        1 => [t[0], t[0], t[2]],
        // In a coordinate plane through the first corner.
        2 => {
            let k = (rng.next_u64() % 3) as usize;
            let mut t = t;
            let c = t[0][k];
            for p in &mut t[1..] {
                p[k] = c;
            }
            t
        }
        _ => t,
    }
}

/// A direction with a random length from 2^-60 to 2^60.
fn scaled(rng: &mut SplitMix64, d: Vec3) -> Vec3 {
    d * f32::powi(2.0, (rng.next_u64() % 121) as i32 - 60)
}

/// `v` with each component's sign flipped at random (zero to negative zero too).
fn random_signs(rng: &mut SplitMix64, v: Vec3) -> Vec3 {
    let r = rng.next_u64();
    Vec3::new(
        if r & 1 == 0 { v.x } else { -v.x },
        if r & 2 == 0 { v.y } else { -v.y },
        if r & 4 == 0 { v.z } else { -v.z },
    )
}

const SCALES: [f32; 4] = [1e-6, 1.0, 1e3, 1e6];

/// Draws cases of one family: `make` gives a ray for a triangle at a scale.
fn family(
    name: &str,
    cases: usize,
    seed: u64,
    mut make: impl FnMut(&mut SplitMix64, [Vec3; 3], f32) -> Ray,
) -> Tally {
    let mut rng = SplitMix64(seed);
    let mut tally = Tally::default();
    for i in 0..cases {
        let scale = SCALES[i % SCALES.len()];
        let tri = triangle(&mut rng, scale);
        let ray = make(&mut rng, tri, scale);
        if ray.dir == Vec3::ZERO || !ray.dir.is_finite() {
            continue;
        }
        check_ranges(&mut rng, ray, tri, &mut tally);
    }
    eprintln!("{name}: {tally:?}");
    tally
}

#[test]
fn random_rays_match_the_reference() {
    let t = family("random", 60_000, 1, |rng, tri, scale| {
        let origin = point(rng, 2.0 * scale);
        if rng.next_u64() % 2 == 0 {
            let d = rng.direction();
            return Ray::new(origin, scaled(rng, d));
        }
        // Aimed at a random point of the triangle's plane near it: about half hit.
        let (u, v) = (rng.next_f32() * 1.4 - 0.2, rng.next_f32() * 1.4 - 0.2);
        let target = tri[0] + (tri[1] - tri[0]) * u + (tri[2] - tri[0]) * v;
        Ray::new(origin, scaled(rng, target - origin))
    });
    assert!(t.hits > 10_000, "{t:?}");
}

#[test]
fn axis_parallel_rays_match_the_reference() {
    let t = family("axis-parallel", 60_000, 2, |rng, tri, scale| {
        // One or two components zero (of either sign), aimed near the triangle.
        let target = tri[0] + (tri[1] - tri[0]) * rng.next_f32() * 0.5;
        let mut origin = point(rng, 2.0 * scale);
        let mut d = rng.direction();
        let zeros = 1 + rng.next_u64() % 2;
        let first = (rng.next_u64() % 3) as usize;
        for j in 0..zeros as usize {
            let k = (first + j) % 3;
            d[k] = 0.0;
            // On the target's line along the remaining axes, so that many rays hit.
            origin[k] = target[k];
        }
        let d = random_signs(rng, d);
        Ray::new(origin, scaled(rng, d))
    });
    assert!(t.hits > 10_000 && t.exact_edge_hits > 3_000, "{t:?}");
}

#[test]
fn rays_with_tied_largest_components_match_the_reference() {
    let t = family("ties", 60_000, 3, |rng, tri, scale| {
        // |dx| = |dy|, |dy| = |dz|, |dx| = |dz| or all three: the permutation's tie-breaks.
        let m = 0.25 + rng.next_f32();
        let small = rng.next_f32() * m;
        let d = match rng.next_u64() % 4 {
            0 => Vec3::new(m, m, small),
            1 => Vec3::new(small, m, m),
            2 => Vec3::new(m, small, m),
            _ => Vec3::splat(m),
        };
        let d = random_signs(rng, d);
        let target = (tri[0] + tri[1] + tri[2]) / 3.0;
        Ray::new(target - d * (2.0 * scale), scaled(rng, d))
    });
    assert!(t.hits > 50_000 && t.exact_edge_hits > 5_000, "{t:?}");
}

#[test]
fn rays_at_vertices_and_edges_match_the_reference() {
    let t = family("vertices and edges", 60_000, 4, |rng, tri, scale| {
        let i = (rng.next_u64() % 3) as usize;
        let target = match rng.next_u64() % 3 {
            0 => tri[i],
            1 => (tri[i] + tri[(i + 1) % 3]) * 0.5,
            _ => tri[i] + (tri[(i + 1) % 3] - tri[i]) * rng.next_f32(),
        };
        let origin = point(rng, 2.0 * scale);
        // Sometimes a shadow-ray segment that ends at the target.
        if rng.next_u64() % 2 == 0 {
            Ray::new(origin, target - origin)
        } else {
            Ray::shadow_to(origin, target)
        }
    });
    assert!(t.exact_edge_hits > 20_000, "{t:?}");
}

#[test]
fn grazing_rays_and_rays_in_the_plane_match_the_reference() {
    let t = family("grazing", 60_000, 5, |rng, tri, scale| {
        let (e1, e2) = (tri[1] - tri[0], tri[2] - tri[0]);
        let n = e1.cross(e2).normalize_or_zero();
        let offset = [0.0, 1e-7, -1e-7, 1e-20, 1e-45, 1e-3][(rng.next_u64() % 6) as usize];
        // Origin in (or just off) the plane, outside the triangle; direction along the plane
        // with a tiny normal component, aimed at a point inside.
        let origin = tri[0]
            + e1 * (rng.next_f32() * 4.0 - 2.0)
            + e2 * (rng.next_f32() * 4.0 - 2.0)
            + n * (offset * scale);
        let inside = tri[0] + e1 * 0.25 + e2 * 0.25;
        let d = (inside - origin) + n * (offset * (inside - origin).length());
        Ray::new(origin, scaled(rng, d))
    });
    assert!(t.hits > 10_000 && t.exact_edge_hits > 3_000, "{t:?}");
}

#[test]
fn packed_triangles_give_back_their_corners_bit_for_bit() {
    let mut rng = SplitMix64(6);
    for _ in 0..10_000 {
        let scale = SCALES[(rng.next_u64() % 4) as usize];
        let tri = triangle(&mut rng, scale);
        let back = PackedTriangle::new(tri).corners();
        for (a, b) in tri.iter().zip(&back) {
            assert_eq!(
                a.to_array().map(f32::to_bits),
                b.to_array().map(f32::to_bits)
            );
        }
    }
}
