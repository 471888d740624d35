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
//! backend, at the origin and with needle and camera translated by 1e2 … 1e5: no pixel
//! centre that lies inside the needle (a quarter pixel from every edge, tested in f64) is
//! missed, and every hit's barycentric point lies on the ray to within a stated tolerance.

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

/// Per backend, aspect, order and place (at the origin, and with needle and camera
/// translated by 1e2 … 1e5): interior pixel centres missed, and hits whose barycentric point
/// is off the ray.
#[test]
fn needles_are_hit_inside_in_every_vertex_order_on_every_backend() {
    for t in TRANSLATIONS {
        let shift = if t == 1.0 {
            Vec3::ZERO
        } else {
            TRANSLATION * t
        };
        needles_at(shift, t);
    }
}

fn needles_at(shift: Vec3, magnitude: f32) {
    let how = if shift == Vec3::ZERO {
        ""
    } else {
        " translated"
    };
    let cam = camera(
        Vec3::new(0.0, 2.0, 4.0) + shift,
        Vec3::new(0.0, 0.5, -20.0) + shift,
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
        for (order, v) in orders(needle(aspect).map(|p| p + shift)) {
            let positions = v.to_vec();
            let triangles = vec![[0u32, 1, 2]];
            let geometry = [Geometry {
                filter: None,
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
                    &format!("needle 1:{aspect:.0e} {order}{how}"),
                    b.label,
                    magnitude,
                    missed + off,
                    inside.len(),
                    &format!("{missed} missed, {off} off the ray, worst {worst:.1e} of the size"),
                );
                if missed + off > 0 {
                    failures.push(format!(
                        "{} needle 1:{aspect:e} {order}{how} at {magnitude:e}: {missed} of {} interior pixel centres missed, {off} hits off the ray",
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

/// The Embree backend rotates needles and maps their barycentrics back on every query path:
/// single rays, batches and 16-wide packets (a short last one included) give the same hit
/// as brute force, mesh for mesh and point for point, in a scene where rotated needles sit
/// between meshes that need no rotation.
#[test]
fn rotated_needles_answer_alike_on_every_query_path() {
    use whitted::accel::{BackendKind, Coherence};
    use whitted::ray::{packets_for, HitPacket, RayPacket, LANES};
    let plain = |x: f32| {
        (
            vec![
                Vec3::new(x - 0.5, -0.5, -3.0),
                Vec3::new(x + 0.5, -0.5, -3.0),
                Vec3::new(x, 0.5, -3.0),
            ],
            vec![[0u32, 1, 2]],
        )
    };
    let left = plain(-1.5);
    let right = plain(1.5);
    // Tip first, so that every needle is rotated.
    let (needle_pos, needle_tris): (Vec<Vec3>, Vec<[u32; 3]>) = (0..4)
        .flat_map(|k| {
            let v = needle(1e5 * (k + 1) as f32);
            v.map(|p| p + Vec3::X * (k as f32 * 0.3 - 0.45))
        })
        .fold((Vec::new(), Vec::new()), |(mut p, mut t), v| {
            p.push(v);
            if p.len() % 3 == 0 {
                let b = p.len() as u32 - 3;
                t.push([b, b + 1, b + 2]);
            }
            (p, t)
        });
    let meshes = [
        Geometry {
            filter: None,
            name: "left",
            positions: &left.0,
            triangles: &left.1,
        },
        Geometry {
            filter: None,
            name: "needles",
            positions: &needle_pos,
            triangles: &needle_tris,
        },
        Geometry {
            filter: None,
            name: "right",
            positions: &right.0,
            triangles: &right.1,
        },
    ];
    let cam = camera(
        Vec3::new(0.0, 2.0, 4.0),
        Vec3::new(0.0, 0.5, -20.0),
        Vec3::Y,
        60.0,
        61,
        41,
    );
    let frame = cam.frame().expect("camera");
    let rays: Vec<Ray> = (0..cam.width * cam.height)
        .map(|i| frame.ray((i % cam.width) as f32 + 0.5, (i / cam.width) as f32 + 0.5))
        .collect();
    let brute = whitted::accel::build(whitted::accel::Backend::new(BackendKind::Brute), &meshes)
        .expect("brute");
    let embree = backends()[0].build(&meshes);
    let mut batch = vec![None; rays.len()];
    embree.intersect_batch(&rays, &mut batch, Coherence::Coherent);
    let mut packets = vec![RayPacket::default(); packets_for(rays.len())];
    for (i, r) in rays.iter().enumerate() {
        packets[i / LANES].set(i % LANES, r);
    }
    let mut hits = vec![HitPacket::default(); packets.len()];
    embree.intersect_packets(&packets, rays.len(), &mut hits, Coherence::Coherent);
    let point = |h: &whitted::Hit| {
        let m = &meshes[h.geom_id as usize];
        let v = m.triangles[h.prim_id as usize].map(|i| m.positions[i as usize].as_dvec3());
        v[0] * (1.0 - h.u as f64 - h.v as f64) + v[1] * h.u as f64 + v[2] * h.v as f64
    };
    let (mut compared, mut on_needles) = (0, 0);
    for (i, r) in rays.iter().enumerate() {
        let want = brute.intersect(r);
        let got = [
            embree.intersect(r),
            batch[i],
            hits[i / LANES].get(i % LANES),
        ];
        for (path, g) in ["single", "batch", "packet"].iter().zip(got) {
            match (want, g) {
                (None, None) => {}
                (Some(w), Some(g)) => {
                    assert_eq!(w.geom_id, g.geom_id, "{path} ray {i}");
                    // The same point to well within the needles' f32 precision (TOLERANCE).
                    let d = (point(&w) - point(&g)).length();
                    assert!(d <= 4e5 * TOLERANCE, "{path} ray {i}: {d} apart");
                    compared += 1;
                    on_needles += usize::from(g.geom_id == 1);
                }
                (w, g) => panic!("{path} ray {i}: brute {w:?}, embree {g:?}"),
            }
        }
    }
    assert!(
        on_needles > 100 && compared > on_needles,
        "{compared} {on_needles}"
    );
}
