//! Every fast backend agrees with the brute-force watertight reference.
//!
//! Meshes: the shared bunny, dragon and kitchen (skipped when `../shared` is absent) and
//! procedural ones. Ray sets: camera rays, random rays from inside the bounding box, and rays
//! aimed exactly at vertices and edge midpoints.

mod common;

use common::*;
use glam::Vec3;
use rayon::prelude::*;
use whitted::accel::{self, BackendKind, BackendOptions, Geometry, Intersector};
use whitted::procedural::{fan, grid, icosphere, scattered_spheres, TriMesh};
use whitted::{Hit, Ray};

#[derive(Default, Debug)]
struct Counts {
    rays: usize,
    hits: usize,
    /// Same triangle.
    same: usize,
    /// A different triangle, verified to be hit at the same distance (shared edge/vertex).
    tie: usize,
    /// Hit vs miss.
    hit_miss: usize,
    /// Different triangle not hit at the reported t, or t out of tolerance.
    wrong: usize,
}

/// t agrees to 2^-14 relative to the distances involved: both tests are exact up to a few
/// ulps of the sheared coordinates, whose magnitude is that of the origin and the triangle,
/// measured in units of |dir| (rays here start at most a few bounding-box diagonals away).
fn t_tolerance(r: &Ray, t: f32, scale: f32) -> f32 {
    (t + (r.origin.abs().max_element() + scale) / r.dir.length()) * f32::powi(2.0, -14)
}

/// Distance from `p` to the triangle, in f64.
fn point_triangle_distance(p: Vec3, [a, b, c]: [Vec3; 3]) -> f32 {
    let (p, a, b, c) = (p.as_dvec3(), a.as_dvec3(), b.as_dvec3(), c.as_dvec3());
    let seg = |p: glam::DVec3, a: glam::DVec3, b: glam::DVec3| {
        let ab = b - a;
        let t = ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
        (p - (a + ab * t)).length()
    };
    let n = (b - a).cross(c - a);
    let inside = [(a, b), (b, c), (c, a)]
        .iter()
        .all(|&(u, v)| (v - u).cross(p - u).dot(n) >= 0.0);
    let d = if inside {
        ((p - a).dot(n) / n.length()).abs()
    } else {
        seg(p, a, b).min(seg(p, b, c)).min(seg(p, c, a))
    };
    d as f32
}

fn compare(
    meshes: &[Geometry<'_>],
    scale: f32,
    backend: &dyn Intersector,
    refs: &[Option<Hit>],
    rays: &[Ray],
) -> Counts {
    let mut got = vec![None; rays.len()];
    backend.intersect_batch(rays, &mut got, whitted::Coherence::Incoherent);
    let mut c = Counts {
        rays: rays.len(),
        ..Default::default()
    };
    for ((r, want), got) in rays.iter().zip(refs).zip(&got) {
        match (want, got) {
            (None, None) => {}
            (Some(_), None) | (None, Some(_)) => c.hit_miss += 1,
            (Some(w), Some(g)) => {
                c.hits += 1;
                let tol = t_tolerance(r, w.t, scale);
                if (g.t - w.t).abs() > tol {
                    c.wrong += 1;
                } else if (g.geom_id, g.prim_id) == (w.geom_id, w.prim_id) {
                    c.same += 1;
                } else {
                    // Check the reported triangle really is hit there: the point at the
                    // reported t lies on it, up to rounding of the coordinates.
                    let m = &meshes[g.geom_id as usize];
                    let tri = m.triangles[g.prim_id as usize].map(|i| m.positions[i as usize]);
                    if point_triangle_distance(r.at(g.t), tri) <= tol * r.dir.length() {
                        c.tie += 1;
                    } else {
                        c.wrong += 1;
                    }
                }
            }
        }
    }
    c
}

/// Runs every fast backend against brute force on three ray sets and returns the counts,
/// printing a table row per (backend, ray set).
fn check_mesh(label: &str, m: &TriMesh, n: usize) -> Vec<(String, &'static str, Counts)> {
    let g = [geometry(label, m)];
    let (lo, hi) = bounds(m);
    let scale = lo.abs().max(hi.abs()).max_element();
    let brute = accel::build(BackendKind::Brute, &BackendOptions::default(), &g).unwrap();
    let side = (n as f32).sqrt() as u32;
    let sets = [
        (
            "camera",
            camera_rays(lo, hi, side, Vec3::new(0.3, 0.2, 1.0)),
        ),
        // Enlarged so that flat meshes do not put every origin on the surface.
        (
            "random",
            random_rays(
                lo - 0.1 * (hi - lo).length(),
                hi + 0.1 * (hi - lo).length(),
                n,
                11,
            ),
        ),
        ("vertex/edge", vertex_edge_rays(m, n, 12)),
    ];
    let backends = fast_backends(&g);
    let mut out = Vec::new();
    for (set, rays) in &sets {
        let refs: Vec<Option<Hit>> = rays.par_iter().map(|r| brute.intersect(r)).collect();
        for b in &backends {
            let c = compare(&g, scale, b.as_ref(), &refs, rays);
            eprintln!("{label:>18} {:<13} {set:<12} {c:?}", b.name());
            out.push((b.name().to_string(), *set, c));
        }
    }
    out
}

/// The assertions shared by all meshes.
///
/// - Camera and random rays: every backend agrees exactly (hit/miss, triangle or a verified
///   tie, t within tolerance).
/// - Vertex/edge rays: the obvhs backends run our watertight test in their leaves and agree
///   exactly. Embree's triangle test is not watertight at exact vertices and edges (a known
///   Embree limitation, also with ROBUST; see DESIGN.md): some rays slip through and report
///   a farther hit or none. Those are counted as leaks and bounded, so that a regression (or
///   a broken wrapper) still fails; the measured counts are in the issue notes and
///   docs/stability.md.
fn assert_agreement(rows: &[(String, &'static str, Counts)]) {
    for (backend, set, c) in rows {
        let leaks = c.hit_miss + c.wrong;
        if *set != "vertex/edge" || backend.starts_with("obvhs") {
            assert_eq!(
                leaks, 0,
                "{backend} on {set} rays disagrees with brute force: {c:?}"
            );
        } else {
            // Regression guards well above the measured worst cases (flat grids are worst:
            // 28% of exact vertex/edge rays leak through default Embree, 2% with ROBUST).
            let bound = if backend == "embree-robust" {
                c.rays / 20
            } else {
                c.rays / 3
            };
            assert!(
                leaks <= bound,
                "{backend} leaks at {leaks} of {} vertex/edge rays (bound {bound}): {c:?}",
                c.rays
            );
        }
        assert_eq!(c.same + c.tie + c.wrong, c.hits);
    }
}

#[test]
fn procedural_meshes_agree_with_brute_force() {
    let meshes = [
        ("icosphere(4)", icosphere(4)),
        ("50 spheres", scattered_spheres(50, 2, 3)),
        ("grid(40)", grid(40)),
        (
            "fan(64)",
            fan(64).transformed(3.0, Vec3::new(0.5, -0.25, 0.0)),
        ),
    ];
    for (label, m) in &meshes {
        assert_agreement(&check_mesh(label, m, 4096));
    }
}

#[test]
fn shared_meshes_agree_with_brute_force() {
    for name in ["stanford-bunny.obj", "dragon.obj", "kitchen.obj"] {
        if let Some(m) = shared_obj(name) {
            assert_agreement(&check_mesh(name, &m, 2048));
        }
    }
}

/// `occluded(tmax)` is exactly "a closest hit exists with t <= tmax", for every backend,
/// with tmax at infinity, just past and just short of the closest hit.
#[test]
fn occlusion_agrees_with_closest_hit() {
    let m = scattered_spheres(20, 2, 5);
    let g = [geometry("spheres", &m)];
    let (lo, hi) = bounds(&m);
    let mut all = fast_backends(&g);
    all.push(accel::build(BackendKind::Brute, &BackendOptions::default(), &g).unwrap());
    let mut rays = random_rays(lo, hi, 1500, 21);
    rays.extend(vertex_edge_rays(&m, 1500, 22));
    for b in &all {
        let mut checked = 0;
        for r in &rays {
            let h = b.intersect(r);
            let mut tmaxes = vec![f32::INFINITY];
            if let Some(h) = h {
                tmaxes.extend([h.t * (1.0 + 1e-5), h.t * (1.0 - 1e-5)]);
            }
            for tmax in tmaxes {
                let seg = Ray { tmax, ..*r };
                let expect = b.intersect(&seg).is_some();
                assert_eq!(
                    b.occluded(&seg),
                    expect,
                    "{}: occluded disagrees with intersect on {seg:?}",
                    b.name()
                );
                checked += 1;
            }
        }
        let mut occ = vec![false; rays.len()];
        b.occluded_batch(&rays, &mut occ, whitted::Coherence::Incoherent);
        for (r, o) in rays.iter().zip(&occ) {
            assert_eq!(*o, b.occluded(r), "{}: batched occlusion differs", b.name());
        }
        assert!(checked > 3000);
    }
}
