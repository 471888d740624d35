//! Every fast backend agrees with the brute-force watertight reference.
//!
//! Meshes: the shared bunny, dragon and kitchen (skipped when `../shared` is absent, failing
//! under `WHITTED_REQUIRE_SHARED=1`) and procedural ones. Ray sets: camera rays, random rays
//! from inside the bounding box, and rays aimed exactly at vertices and edge midpoints.

mod common;

use common::*;
use glam::Vec3;
use rayon::prelude::*;
use whitted::accel::{self, Backend, Geometry, Intersector};
use whitted::mesh::procedural::{fan, grid, icosphere, scattered_spheres, TriMesh};
use whitted::{Hit, Ray};

#[derive(Default, Debug)]
struct Counts {
    rays: usize,
    /// Both hit.
    hits: usize,
    /// Same triangle.
    same: usize,
    /// A different triangle, verified to be hit at the same distance (shared edge/vertex).
    tie: usize,
    /// A farther hit than the reference's, on a triangle verified to be hit at the reported t:
    /// the ray slipped through the nearest surface (a leak).
    farther: usize,
    /// The reference hits, the backend reports nothing (a leak).
    missed: usize,
    /// Of the leaks, those on rays aimed at a vertex (the rest aim at edge midpoints); only
    /// counted for the vertex/edge set, whose even-numbered rays aim at vertices.
    vertex_leaks: usize,
    /// Never acceptable: a hit where the reference has none, a hit closer than the closest,
    /// or a reported triangle that is not hit at the reported t.
    wrong: usize,
}

impl Counts {
    /// Rays that slipped through the surface the reference hit.
    fn leaks(&self) -> usize {
        self.farther + self.missed
    }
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
    vertex_edge: bool,
) -> Counts {
    let mut got = vec![None; rays.len()];
    backend.intersect_batch(rays, &mut got, whitted::Coherence::Incoherent);
    let mut c = Counts {
        rays: rays.len(),
        ..Default::default()
    };
    // The reported triangle really is hit at the reported t: the point there lies on it, up
    // to rounding of the coordinates.
    let on_triangle = |r: &Ray, g: &Hit| {
        let m = &meshes[g.geom_id as usize];
        let tri = m.triangles[g.prim_id as usize].map(|i| m.positions[i as usize]);
        point_triangle_distance(r.at(g.t), tri) <= t_tolerance(r, g.t, scale) * r.dir.length()
    };
    for (i, ((r, want), got)) in rays.iter().zip(refs).zip(&got).enumerate() {
        let leaks_before = c.leaks();
        match (want, got) {
            (None, None) => {}
            (Some(_), None) => c.missed += 1,
            (None, Some(_)) => c.wrong += 1,
            (Some(w), Some(g)) => {
                c.hits += 1;
                let tol = t_tolerance(r, w.t, scale);
                if (g.t - w.t).abs() <= tol && (g.geom_id, g.prim_id) == (w.geom_id, w.prim_id) {
                    c.same += 1;
                } else if !on_triangle(r, g) || g.t < w.t - tol {
                    c.wrong += 1;
                } else if g.t > w.t + tol {
                    c.farther += 1;
                } else {
                    c.tie += 1;
                }
            }
        }
        if vertex_edge && i % 2 == 0 && c.leaks() > leaks_before {
            c.vertex_leaks += 1;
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
    let brute = accel::build(Backend::BRUTE, &g).unwrap();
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
            let c = compare(&g, scale, b.as_ref(), &refs, rays, *set == "vertex/edge");
            // Run with --nocapture to see the table (the source of EMBREE_LEAKS_MEASURED).
            eprintln!(
                "{label:>18} {:<13} {set:<12} leaks {:>4} {c:?}",
                b.name(),
                c.leaks()
            );
            out.push((b.name().to_string(), *set, c));
        }
    }
    out
}

/// Embree's leaks (missed + farther) on the vertex/edge rays of each mesh, measured on this
/// project's machine (Debian's Embree 4.3.3, AVX-512 code path; 4096 rays per procedural mesh,
/// 2048 per shared one; run with `--nocapture` to see them): `(mesh, default, ROBUST)`.
///
/// Why Embree cannot reach zero: its default triangle test is not watertight. Two triangles
/// sharing an edge evaluate it in float from different corners, so a ray exactly through the
/// edge or a vertex can round to "outside" in all of them and either reach the surface behind
/// (farther) or escape (missed); flat meshes are worst (the grid: a quarter of the rays), where
/// nothing lies behind. `RTC_SCENE_FLAG_ROBUST` closes the edges but is still not exactly
/// watertight at shared vertices: every ROBUST leak measured here is on a ray aimed at a vertex
/// (`vertex_leaks`). docs/stability.md (case 2) has the fan-ordering experiment. The counts
/// depend on Embree's version and on the ISA path it dispatches to, so they are bounds with a
/// margin, not equalities.
const EMBREE_LEAKS_MEASURED: &[(&str, usize, usize)] = &[
    ("icosphere(4)", 193, 8),
    ("50 spheres", 160, 13),
    ("grid(40)", 1077, 24),
    ("fan(64)", 466, 0),
    ("stanford-bunny.obj", 138, 5),
    ("dragon.obj", 107, 6),
    ("kitchen.obj", 0, 0),
];

/// The leak bound for one Embree backend on one mesh: the measured count × 1.5 + 5. Close
/// enough that a regression (or a broken wrapper) by a few percent of the rays fails, loose
/// enough for other CPUs' code paths and Embree builds (run to run, the counts above repeat
/// exactly here).
fn embree_leak_bound(mesh: &str, backend: &str) -> usize {
    let &(_, default, robust) = EMBREE_LEAKS_MEASURED
        .iter()
        .find(|(m, _, _)| *m == mesh)
        .unwrap_or_else(|| panic!("no measured Embree leak count for mesh {mesh}"));
    let measured = if backend == "embree-robust" {
        robust
    } else {
        default
    };
    measured + measured / 2 + 5
}

/// The assertions shared by all meshes.
///
/// - No backend ever reports a triangle that is not hit at the reported t, a hit closer than
///   the reference's, or a hit where the reference has none (`wrong == 0`).
/// - Camera and random rays: every backend agrees exactly (no leaks either).
/// - Vertex/edge rays: the obvhs backends run our watertight test in their leaves and leak
///   nowhere. Embree's leaks are bounded per mesh and per flag set ([`embree_leak_bound`]).
fn assert_agreement(mesh: &str, rows: &[(String, &'static str, Counts)]) {
    for (backend, set, c) in rows {
        assert_eq!(
            c.wrong, 0,
            "{backend} on {mesh}, {set} rays: hits that are not on the reported triangle, or \
             closer than the closest: {c:?}"
        );
        assert_eq!(c.same + c.tie + c.farther + c.wrong, c.hits);
        if *set != "vertex/edge" || backend.starts_with("obvhs") {
            assert_eq!(
                c.leaks(),
                0,
                "{backend} on {mesh}, {set} rays disagrees with brute force: {c:?}"
            );
        } else {
            let bound = embree_leak_bound(mesh, backend);
            assert!(
                c.leaks() <= bound,
                "{backend} on {mesh} leaks at {} of {} vertex/edge rays (bound {bound}: the \
                 measured count × 1.5 + 5): {c:?}",
                c.leaks(),
                c.rays
            );
        }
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
        assert_agreement(label, &check_mesh(label, m, 4096));
    }
}

#[test]
fn shared_meshes_agree_with_brute_force() {
    for name in ["stanford-bunny.obj", "dragon.obj", "kitchen.obj"] {
        if let Some(m) = shared_obj(name) {
            assert_agreement(name, &check_mesh(name, &m, 2048));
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
    all.push(accel::build(Backend::BRUTE, &g).unwrap());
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
