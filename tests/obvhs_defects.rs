//! Regression tests for the known defects of obvhs 0.4.0 (see `src/accel/obvhs.rs`).
//!
//! Each test first shows the defect with the naive use of obvhs (so the test keeps proving
//! something: if obvhs fixes the defect the "naive" half fails and tells us), then shows that
//! whitted's obvhs backends return the right answer on the same input.

mod common;

use common::geometry;
use glam::{Vec3, Vec3A};
use obvhs::ray::{Ray as ORay, RayHit};
use obvhs::triangle::Triangle;
use obvhs::BvhBuildParams;
use std::time::Duration;
use whitted::accel::{self, Backend, BackendKind, Intersector};
use whitted::mesh::procedural::{scattered_spheres, TriMesh};
use whitted::Ray;

fn tri(a: Vec3, b: Vec3, c: Vec3) -> Triangle {
    Triangle {
        v0: a.into(),
        v1: b.into(),
        v2: c.into(),
    }
}

/// The mesh as obvhs's own triangles, for the naive uses.
fn obvhs_triangles(m: &TriMesh) -> Vec<Triangle> {
    m.triangles
        .iter()
        .map(|t| {
            tri(
                m.positions[t[0] as usize],
                m.positions[t[1] as usize],
                m.positions[t[2] as usize],
            )
        })
        .collect()
}

fn both(m: &TriMesh) -> [Box<dyn Intersector>; 2] {
    let g = [geometry("m", m)];
    [
        accel::build(Backend::new(BackendKind::ObvhsBvh2), &g).unwrap(),
        accel::build(Backend::new(BackendKind::ObvhsCwbvh), &g).unwrap(),
    ]
}

fn mesh(tris: &[[Vec3; 3]]) -> TriMesh {
    TriMesh {
        positions: tris.iter().flatten().copied().collect(),
        triangles: (0..tris.len() as u32)
            .map(|i| [3 * i, 3 * i + 1, 3 * i + 2])
            .collect(),
    }
}

/// Defect 1: `Triangle::compute_barycentric` divides by the *normalised* normal, so u and v
/// come out multiplied by the triangle's doubled area.
#[test]
fn barycentrics_are_right() {
    // Doubled area 8: naive u, v are 8 times too large.
    let (a, b, c) = (
        Vec3::new(-2.0, -2.0, 0.0),
        Vec3::new(2.0, -2.0, 0.0),
        Vec3::new(0.0, 2.0, 0.0),
    );
    let r = ORay::new_inf(Vec3A::new(0.0, 0.0, -1.0), Vec3A::Z);
    let naive = tri(a, b, c).compute_barycentric(&r);
    // The point (0,0) has exact barycentrics u = 1/4, v = 1/2.
    assert!(
        (naive.x - 0.25).abs() > 0.5 && (naive.y - 0.5).abs() > 0.5,
        "obvhs fixed compute_barycentric? {naive}"
    );

    for b_ in both(&mesh(&[[a, b, c]])) {
        let h = b_
            .intersect(&Ray::new(Vec3::new(0.0, 0.0, -1.0), Vec3::Z))
            .unwrap();
        assert_eq!((h.u, h.v, h.t), (0.25, 0.5, 1.0), "{}", b_.name());
    }
}

/// Defect 2: the CWBVH node test clamps the entry distance to 1e-4, so hits closer than that
/// are lost. (A spawned shadow or reflection ray starts a hair above a surface, so its
/// nearest legitimate hit can be that close.)
#[test]
fn cwbvh_keeps_hits_closer_than_1e_4() {
    let m = scattered_spheres(30, 1, 9);
    let tris = obvhs_triangles(&m);
    let naive = obvhs::cwbvh::builder::build_cwbvh_from_tris(
        &tris,
        BvhBuildParams::medium_build(),
        &mut Duration::default(),
    );
    // Rays that start 5e-5 in front of a triangle's centroid, pointing at it.
    let [_, cw] = both(&m);
    let brute = accel::build(Backend::BRUTE, &[geometry("m", &m)]).unwrap();
    let (mut naive_lost, mut ours_lost) = (0, 0);
    for t in &tris {
        let centre = (t.v0 + t.v1 + t.v2) / 3.0;
        let n = t.compute_normal();
        let o = centre + n * 5e-5;
        let oray = ORay::new_inf(o, -n);
        let mut hit = RayHit::none();
        let found = naive.ray_traverse(oray, &mut hit, |r, id| {
            tris[naive.primitive_indices[id] as usize].intersect(r)
        });
        naive_lost += usize::from(!found);
        let r = Ray::new(Vec3::from(o), -Vec3::from(n));
        let (got, want) = (cw.intersect(&r), brute.intersect(&r));
        assert!(
            want.is_some_and(|h| h.t < 5.1e-5),
            "the reference finds the near hit"
        );
        ours_lost += usize::from(got != want);
    }
    // Measured: the naive use loses 630 of 2400 (a leaf box is skipped when the ray leaves it
    // before 1e-4).
    assert!(
        naive_lost > tris.len() / 10,
        "obvhs CWBVH no longer loses near hits? lost {naive_lost}"
    );
    assert_eq!(ours_lost, 0);
}

/// Defect 3: BVH2's `safe_inverse` maps a zero direction component to 1/EPSILON ≈ 8.4e6, so
/// an axis-parallel ray that runs just inside (or on) a box face leaves the slab early.
#[test]
fn axis_parallel_rays_near_box_faces_hit() {
    // Triangle {y <= x <= 1} in z = 0: rays along +z at x just below 1 (and exactly 1).
    let (a, b, c) = (Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0));
    let tris = [tri(a, b, c)];
    let naive = obvhs::bvh2::builder::build_bvh2_from_tris(
        &tris,
        BvhBuildParams::medium_build(),
        &mut Duration::default(),
    );
    let xs = [1.0 - 1e-7, 1.0 - 6e-8, 1.0];
    let mut naive_missed = 0;
    for x in xs {
        let o = Vec3::new(x, 0.5, -10.0);
        let mut hit = RayHit::none();
        naive_missed += usize::from(!naive.ray_traverse(
            ORay::new_inf(o.into(), Vec3A::Z),
            &mut hit,
            |r, id| tris[naive.primitive_indices[id] as usize].intersect(r),
        ));
        for b_ in both(&mesh(&[[a, b, c]])) {
            let h = b_.intersect(&Ray::new(o, Vec3::Z));
            assert_eq!(
                h.map(|h| h.t),
                Some(10.0),
                "{} missed the axis-parallel ray at x = {x}",
                b_.name()
            );
            assert!(b_.occluded(&Ray::new(o, Vec3::Z)));
        }
    }
    assert!(
        naive_missed >= 2,
        "obvhs BVH2 no longer misses axis-parallel rays? missed {naive_missed}"
    );
}

/// Defect 4 (a trap, not a bug): the id given to the traversal closure is a BVH slot. Using it
/// as a triangle number tests the wrong triangles.
#[test]
fn slot_ids_are_mapped_to_triangles() {
    let m = scattered_spheres(40, 2, 4);
    let tris = obvhs_triangles(&m);
    let naive = obvhs::bvh2::builder::build_bvh2_from_tris(
        &tris,
        BvhBuildParams::medium_build(),
        &mut Duration::default(),
    );
    let g = [geometry("m", &m)];
    let brute = accel::build(Backend::BRUTE, &g).unwrap();
    let rays = common::random_rays(Vec3::splat(-1.2), Vec3::splat(1.2), 2000, 5);
    let mut naive_wrong = 0;
    let ours = both(&m);
    for r in &rays {
        let want = brute.intersect(r).map(|h| h.prim_id);
        let mut hit = RayHit::none();
        let oray = ORay::new(r.origin.into(), r.dir.into(), r.tmin, r.tmax);
        let found = naive.ray_traverse(oray, &mut hit, |r, id| tris[id].intersect(r));
        let got = found.then_some(hit.primitive_id);
        naive_wrong += usize::from(got != want);
        for b_ in &ours {
            assert_eq!(b_.intersect(r).map(|h| h.prim_id), want, "{}", b_.name());
        }
    }
    assert!(
        naive_wrong > 100,
        "slot ids happen to equal triangle ids? wrong {naive_wrong}"
    );
}
