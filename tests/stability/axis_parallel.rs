//! Case 7: axis-parallel rays and rays with zero direction components.
//!
//! What goes wrong in a naive tracer: the slab test of a BVH node divides by the direction,
//! so a zero component gives ±∞ and `0 · ∞` = NaN when the origin lies on the slab's plane;
//! implementations that replace 1/0 by a large finite number (obvhs BVH2's `safe_inverse`:
//! 1/ε ≈ 8.4e6) let a ray running just inside a box face leave the slab after a finite
//! distance and miss what lies beyond; rays exactly in a face plane, along a box
//! edge, or with -0.0 components pick the wrong slab side. The symptom: missing geometry
//! along lines, often only for axis-aligned cameras or scenes.
//!
//! What whitted does: the obvhs backends pass their own inverse (±2^100, with the sign the
//! CWBVH octant test expects for -0.0) and pad every primitive box by 2^-20 of the scene's
//! magnitude; Embree handles zero components itself; leaves use the watertight test.
//!
//! What the tests assert: on a lattice of axis-aligned boxes at 1e0..1e6, and at unit size
//! translated by 1e0..1e5 (so that many boxes
//! share face planes with each other and with the rays), rays from lattice points and from
//! points one ulp off them, along the 26 lattice directions (zero components as +0.0 and
//! -0.0) and along directions with one tiny component (1e-30), agree with brute force on
//! hit/miss, distance and occlusion: zero disagreements for the obvhs backends, and the naive
//! use of obvhs's BVH2 is counted for comparison. Embree's disagreements (edge and vertex
//! hits of its non-watertight test, since these rays run along box edges) are bounded.

use crate::common::geometry;
use crate::support::*;
use glam::{Vec3, Vec3A};
use std::time::Duration;
use whitted::mesh::procedural::{cuboid, SplitMix64, TriMesh};
use whitted::{Hit, Ray};

/// 40 boxes on the lattice of step `s/8` in `[-s, s]³`, sizes 1 to 3 steps per axis, and
/// their closed bounds.
fn lattice_boxes(s: f32) -> (TriMesh, Vec<(Vec3, Vec3)>) {
    let u = s / 8.0; // exact: s is a power of ten times 1, 1/8 is a power of two
    let mut rng = SplitMix64(17);
    let mut m = TriMesh::default();
    let mut boxes = Vec::new();
    let mut int = |lo: i32, hi: i32| lo + (rng.next_u64() % (hi - lo + 1) as u64) as i32;
    for _ in 0..40 {
        let lo = [int(-8, 5), int(-8, 5), int(-8, 5)];
        let size = [int(1, 3), int(1, 3), int(1, 3)];
        let lo_v = Vec3::new(lo[0] as f32, lo[1] as f32, lo[2] as f32) * u;
        let hi_v = Vec3::new(
            (lo[0] + size[0]) as f32,
            (lo[1] + size[1]) as f32,
            (lo[2] + size[2]) as f32,
        ) * u;
        m.append(&cuboid(lo_v, hi_v));
        boxes.push((lo_v, hi_v));
    }
    (m, boxes)
}

/// The neighbouring f32 above (`up`) or below `x` (`f32::next_up`/`next_down` need Rust
/// 1.86; the crate supports 1.85).
fn ulp_step(x: f32, up: bool) -> f32 {
    if x == 0.0 {
        let tiny = f32::from_bits(1);
        return if up { tiny } else { -tiny };
    }
    // One more or one less in the magnitude's bits moves away from or towards zero.
    let away = (x > 0.0) == up;
    let b = x.to_bits();
    f32::from_bits(if away { b + 1 } else { b - 1 })
}

/// Rays from lattice points moved by `shift` (and from points one ulp off them in one
/// coordinate) outside
/// every box, along lattice directions with +0.0 or -0.0 for zero components, or with one
/// tiny (1e-30) component.
fn lattice_rays(s: f32, shift: Vec3, boxes: &[(Vec3, Vec3)], n: usize) -> Vec<Ray> {
    let u = s / 8.0;
    let mut rng = SplitMix64(18);
    let mut rays = Vec::with_capacity(n);
    while rays.len() < n {
        let mut o = Vec3::new(
            ((rng.next_u64() % 21) as i32 - 10) as f32 * u,
            ((rng.next_u64() % 21) as i32 - 10) as f32 * u,
            ((rng.next_u64() % 21) as i32 - 10) as f32 * u,
        ) + shift;
        if rng.next_u64() % 2 == 0 {
            // One ulp up or down in one coordinate: just inside or just outside a face plane.
            let k = (rng.next_u64() % 3) as usize;
            let up = rng.next_u64() % 2 == 0;
            o[k] = ulp_step(o[k], up);
        }
        if boxes
            .iter()
            .any(|(lo, hi)| o.cmpge(*lo).all() && o.cmple(*hi).all())
        {
            continue; // on or inside a box: that is case 1
        }
        let mut d = [0.0f32; 3];
        for c in &mut d {
            *c = match rng.next_u64() % 3 {
                0 => -1.0,
                1 => 1.0,
                _ if rng.next_u64() % 2 == 0 => 0.0,
                _ => -0.0,
            };
        }
        if d.iter().all(|c| *c == 0.0) {
            continue;
        }
        if rng.next_u64() % 8 == 0 {
            // A tiny non-zero component instead of a zero one (1/d overflows f32).
            if let Some(c) = d.iter_mut().find(|c| **c == 0.0) {
                *c = if rng.next_u64() % 2 == 0 {
                    1e-30
                } else {
                    -1e-30
                };
            }
        }
        rays.push(Ray::new(o, Vec3::from_array(d)));
    }
    rays
}

#[derive(Default, Debug)]
struct Disagreements {
    hit_miss: usize,
    distance: usize,
    occlusion: usize,
    /// Rays with a disagreement where the reference's hit or the backend's lies on an edge
    /// or a vertex of its triangle (a barycentric coordinate within a millionth of 0).
    at_edges: usize,
}

impl Disagreements {
    fn total(&self) -> usize {
        self.hit_miss + self.distance + self.occlusion
    }
}

fn on_edge(h: &Hit) -> bool {
    // Lattice rays run along lattice lines, or within 1e-30·t of them for the directions with
    // a tiny component: a hit on an edge has a barycentric coordinate within a millionth of 0.
    let w = 1.0 - h.u - h.v;
    h.u.abs() <= 1e-6 || h.v.abs() <= 1e-6 || w.abs() <= 1e-6
}

fn compare(got: &[Option<Hit>], occ: &[bool], want: &[Option<Hit>], rays: &[Ray]) -> Disagreements {
    let mut d = Disagreements::default();
    for (((g, o), w), r) in got.iter().zip(occ).zip(want).zip(rays) {
        let before = d.hit_miss + d.distance + d.occlusion;
        match (g, w) {
            (Some(g), Some(w)) => {
                // Lattice geometry and axis directions: t is a difference of lattice
                // coordinates over ±1, exact up to an ulp of the coordinates' magnitude.
                let tol = 4.0 * f32::EPSILON * (w.t.abs() + r.origin.abs().max_element());
                if (g.t - w.t).abs() > tol {
                    d.distance += 1;
                }
            }
            (None, None) => {}
            _ => d.hit_miss += 1,
        }
        if *o != w.is_some() {
            d.occlusion += 1;
        }
        let edge = w.is_some_and(|h| on_edge(&h)) || g.is_some_and(|h| on_edge(&h));
        if d.hit_miss + d.distance + d.occlusion > before && edge {
            d.at_edges += 1;
        }
    }
    d
}

/// The naive use of obvhs BVH2: its own builder, ray (with `safe_inverse`) and triangle test.
fn naive_bvh2_misses(m: &TriMesh, rays: &[Ray], want: &[Option<Hit>]) -> usize {
    let tris: Vec<obvhs::triangle::Triangle> = m
        .triangles
        .iter()
        .map(|t| obvhs::triangle::Triangle {
            v0: m.positions[t[0] as usize].into(),
            v1: m.positions[t[1] as usize].into(),
            v2: m.positions[t[2] as usize].into(),
        })
        .collect();
    let bvh = obvhs::bvh2::builder::build_bvh2_from_tris(
        &tris,
        obvhs::BvhBuildParams::medium_build(),
        &mut Duration::default(),
    );
    rays.iter()
        .zip(want)
        .filter(|(r, w)| {
            let mut hit = obvhs::ray::RayHit::none();
            let ray = obvhs::ray::Ray::new_inf(Vec3A::from(r.origin), Vec3A::from(r.dir));
            let found = bvh.ray_traverse(ray, &mut hit, |r, id| {
                tris[bvh.primitive_indices[id] as usize].intersect(r)
            });
            found != w.is_some()
        })
        .count()
}

/// Axis-parallel lattice rays agree with brute force on every obvhs backend at every scale.
#[test]
fn axis_parallel_rays_agree_with_brute_force() {
    const RAYS: usize = 4000;
    for place in places() {
        let s = place.scale;
        // The translations are multiples of 1/8 (1/8 of a unit is 16 ulps at 1e5): the
        // lattice stays exact.
        let (m, boxes) = lattice_boxes(s);
        let m = m.transformed(1.0, place.shift);
        let boxes: Vec<(Vec3, Vec3)> = boxes
            .iter()
            .map(|(lo, hi)| (*lo + place.shift, *hi + place.shift))
            .collect();
        let g = [geometry("boxes", &m)];
        let rays = lattice_rays(s, place.shift, &boxes, RAYS);
        let brute = backends()[4].build(&g);
        let want: Vec<Option<Hit>> = rays.iter().map(|r| brute.intersect(r)).collect();
        let hits = want.iter().filter(|w| w.is_some()).count();
        assert!(
            hits > RAYS / 10 && hits < RAYS,
            "the ray set must both hit and miss: {hits}"
        );
        let naive = naive_bvh2_misses(&m, &rays, &want);
        for b in backends() {
            let accel = b.build(&g);
            let mut got = vec![None; rays.len()];
            accel.intersect_batch(&rays, &mut got, whitted::Coherence::Incoherent);
            let mut occ = vec![false; rays.len()];
            accel.occluded_batch(&rays, &mut occ, whitted::Coherence::Incoherent);
            let d = compare(&got, &occ, &want, &rays);
            report(
                "7 axis-parallel",
                &format!("40 lattice boxes{}", place.how),
                b.label,
                place.magnitude,
                d.total(),
                rays.len(),
                &format!(
                    "hit/miss {}, distance {}, occlusion {} (rays with a disagreement at an edge: {}); naive obvhs BVH2 hit/miss {naive}",
                    d.hit_miss, d.distance, d.occlusion, d.at_edges
                ),
            );
            if b.watertight() {
                assert_eq!(
                    d.total(),
                    0,
                    "{} at {:e}{}: {d:?}",
                    b.label,
                    place.magnitude,
                    place.how
                );
            } else {
                // Embree handles the zero components: every disagreement is a ray through an
                // edge or a vertex (lattice rays run along box edges and face diagonals),
                // where its test is not watertight (case 2). Bounded above the measured worst.
                let rays_off = got
                    .iter()
                    .zip(&occ)
                    .zip(&want)
                    .zip(&rays)
                    .filter(|(((g, o), w), r)| compare(&[**g], &[**o], &[**w], &[**r]).total() > 0)
                    .count();
                assert_eq!(
                    d.at_edges, rays_off,
                    "{} at {:e}{}: disagreements off edges: {d:?}",
                    b.label, place.magnitude, place.how
                );
                assert!(
                    rays_off <= rays.len() / 10,
                    "{} at {:e}{}: {d:?}",
                    b.label,
                    place.magnitude,
                    place.how
                );
            }
        }
    }
}
