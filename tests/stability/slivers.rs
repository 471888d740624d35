//! Case 10: sliver triangles (needles) in every vertex order.
//!
//! What goes wrong: a triangle test that builds the triangle's normal and its edge functions
//! from two edges at vertex `v0` cancels catastrophically when the angle at `v0` is tiny, as
//! it is at the far tip of a needle: two edges 1e5 long that differ by 2 give a cross
//! product with about 1% error, and rays well inside the needle miss it (or hit with
//! barycentrics far off). Embree's default (non-robust) test is such a test; whether a
//! needle renders depends on which vertex the file lists first.
//!
//! What whitted does: the Embree backend rotates each triangle's vertex order (keeping the
//! winding) so that `v0` is the corner whose angle is closest to a right angle, and maps the
//! barycentrics back.
//!
//! What the tests assert: needles of aspect 1e3 … 1e6 (a short edge of length 2, the tip
//! 1e3 … 1e6 away), seen along their length, in each of the six vertex orders, on every
//! backend: no pixel centre that lies inside the needle (a quarter pixel from every edge,
//! tested in f64) is missed, and every hit's barycentric point lies on the ray to within a
//! stated tolerance.

use crate::support::*;
use glam::{DVec3, Vec3};
use whitted::accel::{Geometry, Intersector};
use whitted::Ray;

use crate::common::camera;

/// The f64 intersection of a ray with a triangle (Möller–Trumbore, in f64 from the f32
/// inputs: exact enough to decide "inside by a quarter pixel"), as `(t, b1, b2)`.
fn hit64(o: DVec3, d: DVec3, v: [DVec3; 3]) -> Option<(f64, f64, f64)> {
    let (e1, e2) = (v[1] - v[0], v[2] - v[0]);
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det == 0.0 {
        return None;
    }
    let s = o - v[0];
    let u = s.dot(p) / det;
    let q = s.cross(e1);
    let w = d.dot(q) / det;
    let t = e2.dot(q) / det;
    (u >= 0.0 && w >= 0.0 && u + w <= 1.0 && t > 0.0).then_some((t, u, w))
}

/// The needle of aspect `aspect`: a short edge from (−1, −0.0125, 0.005) to (1, 0.0125,
/// −0.005), and its tip at distance `aspect` down −z, slightly raised.
fn needle(aspect: f32) -> [Vec3; 3] {
    [
        Vec3::new(0.0, 0.005 * aspect, -aspect),
        Vec3::new(-1.0, -0.0125, 0.005),
        Vec3::new(1.0, 0.0125, -0.005),
    ]
}

/// The six vertex orders of a triangle: three rotations of each winding.
fn orders(t: [Vec3; 3]) -> [(String, [Vec3; 3]); 6] {
    let r = |t: [Vec3; 3], k: usize| [t[k % 3], t[(k + 1) % 3], t[(k + 2) % 3]];
    let flipped = [t[0], t[2], t[1]];
    [
        ("tip first".into(), r(t, 0)),
        ("tip second".into(), r(t, 2)),
        ("tip last".into(), r(t, 1)),
        ("flipped, tip first".into(), r(flipped, 0)),
        ("flipped, tip second".into(), r(flipped, 2)),
        ("flipped, tip last".into(), r(flipped, 1)),
    ]
}

/// Per backend, aspect and order: interior pixel centres missed, and hits whose barycentric
/// point is off the ray.
#[test]
fn needles_are_hit_inside_in_every_vertex_order_on_every_backend() {
    let cam = camera(
        Vec3::new(0.0, 2.0, 4.0),
        Vec3::new(0.0, 0.5, -20.0),
        Vec3::Y,
        40.0,
        160,
        120,
    );
    let frame = cam.frame().expect("camera");
    let quarter = [
        (-0.25f32, -0.25f32),
        (0.25, -0.25),
        (-0.25, 0.25),
        (0.25, 0.25),
    ];
    let mut failures = Vec::new();
    for aspect in [1e3f32, 1e4, 1e5, 1e6] {
        for (order, v) in orders(needle(aspect)) {
            let positions = v.to_vec();
            let triangles = vec![[0u32, 1, 2]];
            let geometry = [Geometry {
                name: "needle",
                positions: &positions,
                triangles: &triangles,
            }];
            let v64 = v.map(|p| p.as_dvec3());
            // Pixel centres inside by a quarter pixel in both directions, in f64.
            let mut inside = Vec::new();
            for y in 0..cam.height {
                for x in 0..cam.width {
                    let (px, py) = (x as f32 + 0.5, y as f32 + 0.5);
                    let all = quarter.iter().all(|&(dx, dy)| {
                        let r = frame.ray_unnormalized(px + dx, py + dy);
                        hit64(r.origin.as_dvec3(), r.dir.as_dvec3(), v64).is_some()
                    });
                    if all {
                        inside.push(frame.ray_unnormalized(px, py));
                    }
                }
            }
            assert!(inside.len() > 500, "{aspect:e} {order}: {}", inside.len());
            for b in backends() {
                let accel = b.build(&geometry);
                let (missed, off, worst) = check(accel.as_ref(), &inside, v64);
                report(
                    "10 slivers",
                    &format!("needle 1:{aspect:.0e} {order}"),
                    b.label,
                    1.0,
                    missed + off,
                    inside.len(),
                    &format!("{missed} missed, {off} off the ray, worst {worst:.1e} of the size"),
                );
                if missed + off > 0 {
                    failures.push(format!(
                        "{} needle 1:{aspect:e} {order}: {missed} of {} interior pixel centres missed, {off} hits off the ray",
                        b.label,
                        inside.len()
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// How far a hit's barycentric point may be from its ray, per unit of the triangle's largest
/// coordinate: f32 barycentrics of a triangle this long are only good to about 2^-24 of
/// its length, so 2^-19 (32 such units) allows for the test's own rounding and nothing
/// more; a point off by that much on a 1e5-long needle is 0.2 from where the ray crosses it.
const TOLERANCE: f64 = 1.0 / 524288.0;

/// Interior rays the backend misses, hits whose barycentric point (as the integrator
/// reconstructs it) is farther from the ray than [`TOLERANCE`] allows, and the worst such
/// distance per unit of the triangle's size.
fn check(accel: &dyn Intersector, rays: &[Ray], v: [DVec3; 3]) -> (usize, usize, f64) {
    let mut hits = vec![None; rays.len()];
    accel.intersect_batch(rays, &mut hits, whitted::accel::Coherence::Coherent);
    let scale = v.iter().map(|p| p.abs().max_element()).fold(0.0, f64::max);
    let (mut missed, mut off, mut worst) = (0, 0, 0f64);
    for (r, h) in rays.iter().zip(&hits) {
        let Some(h) = h else {
            missed += 1;
            continue;
        };
        let (b1, b2) = (h.u as f64, h.v as f64);
        let p = v[0] * (1.0 - b1 - b2) + v[1] * b1 + v[2] * b2;
        let (o, d) = (r.origin.as_dvec3(), r.dir.as_dvec3().normalize());
        let along = (p - o).dot(d);
        let dist = (p - o - d * along).length();
        worst = worst.max(dist / scale);
        if dist > scale * TOLERANCE {
            off += 1;
        }
    }
    (missed, off, worst)
}
