//! Case 4: degenerate geometry.
//!
//! What goes wrong in a naive tracer: a zero-area triangle has a zero determinant and a zero
//! normal, so the triangle test divides 0/0 and `normalize(0)` is NaN, which then spreads
//! through shading into the film; needle triangles (aspect ratio 1e6) have determinants so
//! small that barycentrics come out far outside [0, 1]; duplicated vertices leave seams where
//! per-triangle rounding lets rays through; coincident triangles (z-fighting) give answers
//! that flicker between runs or threads, and each copy shadows the other (acne).
//!
//! What whitted does: the watertight test rejects zero determinants before dividing and
//! compares `t` before dividing; hit normals are `normalize_or_zero`; ties keep the first
//! triangle found in a fixed traversal order; spawned rays leave along the geometric normal,
//! clearing every coplanar copy.
//!
//! What the tests assert, for every backend, scaled by 1e0..1e6 and translated by 1e0..1e5
//! (unit size; from 1e2 on the f32 lattice flattens the 1e-6-wide needles, which then count
//! as zero-area, and the needle-edge test runs where they survive): building succeeds;
//! every hit on a mesh of zero-area, needle, duplicated-vertex and coincident triangles has
//! finite `t` in range, barycentrics in [0, 1] (to rounding), a unit normal and never a
//! zero-area triangle; repeated queries and rebuilds give bit-identical answers; rays at a
//! seam of duplicated vertices always hit (watertight backends); renders are finite and
//! bit-identical twice; and z-fighting quads are lit everywhere (no acne) in one of their
//! two colours.

use crate::common::{camera, geometry, material, point_light, quad, scene};
use crate::support::*;
use glam::Vec3;
use whitted::accel::Intersector;
use whitted::mesh::procedural::{SplitMix64, TriMesh};
use whitted::scene::{Attenuation, Scene};
use whitted::{Hit, Ray};

/// A soup of degenerate triangles placed at `place` (all within `s·[-1, 1]³` around
/// `s·(0.3, -0.2, 0.1)`, moved by the place's shift).
struct Soup {
    mesh: TriMesh,
    /// Which triangles have zero area.
    zero_area: Vec<bool>,
    /// The seam of duplicated vertices: its two ends.
    seam: (Vec3, Vec3),
    /// The unit normal of the quad the seam cuts.
    seam_normal: Vec3,
    /// The long edge two needles share.
    needle_edge: (Vec3, Vec3),
}

fn degenerate_soup(place: &Place) -> Soup {
    let s = place.scale;
    let c = centre(place);
    let p = |x: f32, y: f32, z: f32| c + Vec3::new(x, y, z) * s;
    let mut m = TriMesh::default();
    let push = |m: &mut TriMesh, pts: &[Vec3], tris: &[[u32; 3]]| {
        let base = m.positions.len() as u32;
        m.positions.extend_from_slice(pts);
        m.triangles.extend(tris.iter().map(|t| t.map(|i| i + base)));
    };
    // Triangles 0-2, zero area: collinear corners, a repeated index, one point three times.
    push(
        &mut m,
        &[p(-0.9, -0.9, 0.0), p(-0.1, -0.9, 0.0), p(-0.5, -0.9, 0.0)],
        &[[0, 1, 2], [0, 0, 1], [2, 2, 2]],
    );
    // Triangle 3: a needle of length s and width 1e-6 s (aspect ratio 1e6) along x.
    push(
        &mut m,
        &[p(-0.9, 0.2, 0.0), p(0.1, 0.2, 0.0), p(-0.4, 0.200001, 0.0)],
        &[[0, 1, 2]],
    );
    // Triangles 4-5: a tilted strip 1e-6 s wide cut along its long diagonal: two needles
    // sharing a long edge.
    let strip = [
        p(-0.8, 0.4, -0.3),
        p(0.1, 0.9, 0.3),
        p(0.1, 0.900001, 0.3),
        p(-0.8, 0.400001, -0.3),
    ];
    push(&mut m, &strip, &[[0, 1, 2], [0, 2, 3]]);
    // Triangles 6-7: a quad whose diagonal seam uses duplicated vertices (same positions,
    // new indices).
    let quad = [
        p(0.2, -0.9, 0.2),
        p(0.9, -0.9, 0.2),
        p(0.9, -0.2, 0.5),
        p(0.2, -0.2, 0.5),
    ];
    push(
        &mut m,
        &[quad[0], quad[1], quad[2], quad[0], quad[2], quad[3]],
        &[[0, 1, 2], [3, 4, 5]],
    );
    // Triangles 8-10, coincident: the same triangle twice, and again with reversed winding.
    push(
        &mut m,
        &[p(0.2, 0.2, -0.2), p(0.9, 0.2, -0.2), p(0.5, 0.9, -0.1)],
        &[[0, 1, 2], [0, 1, 2], [0, 2, 1]],
    );
    let zero_area = m
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| m.positions[i as usize]);
            (b - a).cross(c - a) == Vec3::ZERO
        })
        .collect();
    Soup {
        mesh: m,
        zero_area,
        seam: (quad[0], quad[2]),
        seam_normal: (quad[1] - quad[0]).cross(quad[3] - quad[0]).normalize(),
        needle_edge: (strip[0], strip[2]),
    }
}

/// What ray `i` of [`soup_rays`] aims at.
fn target_kind(i: usize, triangles: usize) -> usize {
    if i % 4 == 3 {
        return KINDS.len() - 1;
    }
    match i % triangles {
        0..=2 => 0,
        3..=5 => 1,
        6..=7 => 2,
        _ => 3,
    }
}

/// Names of what the rays aim at, indexed by [`target_kind`].
const KINDS: [&str; 5] = ["zero-area", "needle", "seam quad", "coincident", "random"];

/// The soup's centre at a place.
fn centre(place: &Place) -> Vec3 {
    Vec3::new(0.3, -0.2, 0.1) * place.scale + place.shift
}

/// Rays at every part of the soup: at points of every triangle (including the zero-area
/// ones' segments and points), at the seam, and random rays through the box.
fn soup_rays(m: &TriMesh, place: &Place, n: usize, seed: u64) -> Vec<Ray> {
    let mut rng = SplitMix64(seed);
    let (s, centre) = (place.scale, centre(place));
    (0..n)
        .map(|i| {
            let o = centre + rng.direction() * 3.0 * s;
            let target = if i % 4 == 3 {
                centre + (rng.in_box(Vec3::splat(-1.0), Vec3::splat(1.0))) * s
            } else {
                let t = m.triangles[i % m.triangles.len()];
                let [a, b, c] = t.map(|k| m.positions[k as usize]);
                let (u, v) = (rng.next_f32(), rng.next_f32());
                let (u, v) = if u + v > 1.0 {
                    (1.0 - u, 1.0 - v)
                } else {
                    (u, v)
                };
                a + (b - a) * u + (c - a) * v
            };
            Ray::new(o, target - o)
        })
        .collect()
}

/// Checks one hit's fields and returns a description of what is wrong, if anything.
fn bad_hit(m: &TriMesh, zero_area: &[bool], r: &Ray, h: &Hit) -> Option<String> {
    // Barycentrics are exact ratios of edge functions up to a few ulps.
    let tol = 1e-5;
    let p = hit_point(&m.positions, &m.triangles, h);
    if !(h.t.is_finite() && h.t >= r.tmin && h.t <= r.tmax) {
        Some(format!("t {} out of range", h.t))
    } else if !(h.u >= -tol && h.v >= -tol && h.u + h.v <= 1.0 + tol) {
        Some(format!("barycentrics ({}, {})", h.u, h.v))
    } else if !h.normal.is_finite() || (h.normal.length() - 1.0).abs() > 1e-5 {
        Some(format!("normal {}", h.normal))
    } else if zero_area[h.prim_id as usize] {
        Some(format!("hit zero-area triangle {}", h.prim_id))
    } else if !p.is_finite() {
        Some(format!("hit point {p}"))
    } else {
        None
    }
}

fn query(accel: &dyn Intersector, rays: &[Ray]) -> (Vec<Option<Hit>>, Vec<bool>) {
    let mut hits = vec![None; rays.len()];
    accel.intersect_batch(rays, &mut hits, whitted::Coherence::Incoherent);
    let mut occ = vec![false; rays.len()];
    accel.occluded_batch(rays, &mut occ, whitted::Coherence::Incoherent);
    (hits, occ)
}

fn same_bits(a: &[Option<Hit>], b: &[Option<Hit>]) -> bool {
    a.iter().zip(b).all(|(x, y)| match (x, y) {
        (None, None) => true,
        (Some(x), Some(y)) => {
            (
                x.t.to_bits(),
                x.u.to_bits(),
                x.v.to_bits(),
                x.prim_id,
                x.geom_id,
            ) == (
                y.t.to_bits(),
                y.u.to_bits(),
                y.v.to_bits(),
                y.prim_id,
                y.geom_id,
            ) && x.normal.to_array().map(f32::to_bits) == y.normal.to_array().map(f32::to_bits)
        }
        _ => false,
    })
}

/// Every hit on the degenerate soup is well-formed, never on a zero-area triangle, and the
/// same on every query and every rebuild; hit/miss agrees with brute force for the
/// watertight backends.
#[test]
fn degenerate_triangles_give_well_formed_deterministic_hits() {
    for place in places() {
        let at = format!("{:e}{}", place.magnitude, place.how);
        let soup = degenerate_soup(&place);
        let (m, zero_area) = (&soup.mesh, &soup.zero_area);
        // Three by construction; translated, the f32 lattice may flatten the 1e-6-wide
        // needles too (at 1e2 its spacing is 8e-6), and they then count as zero-area.
        let flat = zero_area.iter().filter(|z| **z).count();
        assert!(
            flat == 3 || (place.translated() && flat <= 6),
            "{flat} at {at}"
        );
        let g = [geometry("soup", m)];
        let rays = soup_rays(m, &place, 4000, 9);
        let reference = query(backends()[4].build(&g).as_ref(), &rays).0;
        for b in backends() {
            let accel = b.build(&g);
            let (hits, occ) = query(accel.as_ref(), &rays);
            let mut bad = 0;
            let mut disagree = 0;
            let mut by_kind = [0usize; KINDS.len()];
            for (i, (r, h)) in rays.iter().zip(&hits).enumerate() {
                if let Some(h) = h {
                    if let Some(why) = bad_hit(m, zero_area, r, h) {
                        eprintln!("  {} ray {i}: {why}", b.label);
                        bad += 1;
                    }
                }
                if h.is_some() != occ[i] {
                    bad += 1;
                }
                if h.is_some() != reference[i].is_some() {
                    disagree += 1;
                    by_kind[target_kind(i, m.triangles.len())] += 1;
                }
            }
            let again = query(accel.as_ref(), &rays);
            let rebuilt = query(b.build(&g).as_ref(), &rays);
            let deterministic = same_bits(&hits, &again.0)
                && again.1 == occ
                && same_bits(&hits, &rebuilt.0)
                && rebuilt.1 == occ;
            let hit_count = hits.iter().filter(|h| h.is_some()).count();
            report(
                "4 degenerate",
                &format!("zero-area/needle/dup/coinc.{}", place.how),
                b.label,
                place.magnitude,
                bad + disagree + usize::from(!deterministic),
                rays.len(),
                &format!(
                    "malformed {bad}, hit/miss vs brute {disagree} {:?}, deterministic {deterministic}; {hit_count} hits; {flat} zero-area",
                    KINDS.iter().zip(by_kind).filter(|(_, n)| *n > 0).collect::<Vec<_>>()
                ),
            );
            assert_eq!(bad, 0, "{} at {at}: malformed hits", b.label);
            assert!(
                deterministic,
                "{} at {at}: answers change between queries or builds",
                b.label
            );
            // About 2200 of 4000 rays hit at the origin; with the needles flattened (translated
            // beyond 1e0) about 1500.
            let floor = if flat > 3 {
                rays.len() / 3
            } else {
                rays.len() / 2
            };
            assert!(hit_count > floor, "{hit_count} at {at}");
            if b.watertight() {
                assert_eq!(disagree, 0, "{} at {at}", b.label);
            } else {
                // Embree's test differs from ours on needles, which are all edge at f32
                // resolution (see the needle-edge test): only there, and below a bound above
                // the measured worst (123 of 4000, docs/stability.md). Translated far out,
                // both its paths also differ on a few rays off the needles (default: 2 of 4000
                // at 1e4, 6 at 1e5; robust: 2 at 1e5).
                let elsewhere = disagree - by_kind[1];
                assert!(
                    (elsewhere == 0 || (place.far() && elsewhere <= rays.len() / 400))
                        && disagree <= rays.len() / 20,
                    "{} at {at}: {disagree} {by_kind:?}",
                    b.label
                );
            }
        }
    }
}

/// Rays aimed at points along the seam of duplicated vertices always hit: the watertight
/// test depends on positions, not on indices. The targets keep 1/32 of the diagonal from
/// its ends and the rays come in at least 30° off the quad's plane, so that rounding the
/// target and the origin to f32 (4e-3 at a translation of 1e5) cannot move the crossing
/// out of the quad.
#[test]
fn seam_of_duplicated_vertices_is_watertight() {
    for place in places() {
        let (s, at) = (place.scale, format!("{:e}{}", place.magnitude, place.how));
        let soup = degenerate_soup(&place);
        let g = [geometry("soup", &soup.mesh)];
        let (a, b_) = soup.seam;
        let n = soup.seam_normal;
        let mut rng = SplitMix64(2);
        let targets: Vec<Vec3> = (16..=496)
            .map(|k| a + (b_ - a) * (k as f32 / 512.0))
            .collect();
        let origins: Vec<Vec3> = targets
            .iter()
            .map(|t| {
                let d = std::iter::repeat_with(|| rng.direction())
                    .find(|d| d.dot(n).abs() >= 0.5)
                    .unwrap();
                *t + d * 2.0 * s
            })
            .collect();
        for b in backends() {
            let accel = b.build(&g);
            let misses = targets
                .iter()
                .zip(&origins)
                .filter(|(t, o)| accel.intersect(&Ray::new(**o, **t - **o)).is_none())
                .count();
            report(
                "4 degenerate edges",
                &format!("duplicated-vertex seam{}", place.how),
                b.label,
                place.magnitude,
                misses,
                targets.len(),
                "misses",
            );
            if b.watertight() {
                assert_eq!(misses, 0, "{} at {at}", b.label);
            } else {
                // Embree is not watertight at shared edges (case 2); bounded above the
                // measured worst (docs/stability.md).
                assert!(misses <= targets.len() / 4, "{} at {at}: {misses}", b.label);
            }
        }
    }
}

/// Whether the ray meets triangle `tri` of `m` in exact arithmetic (f64 is exact enough:
/// the needles are 1e-6 wide, f64 resolves 1e-16), and by how much: the smallest
/// barycentric coordinate (negative outside).
fn exact_inside(m: &TriMesh, tri: usize, r: &Ray) -> f64 {
    let [p0, p1, p2] = m.triangles[tri].map(|i| m.positions[i as usize].as_dvec3());
    let (o, d) = (r.origin.as_dvec3(), r.dir.as_dvec3());
    let (e1, e2) = (p1 - p0, p2 - p0);
    let pv = d.cross(e2);
    let det = e1.dot(pv);
    let tv = o - p0;
    let u = tv.dot(pv) / det;
    let v = d.dot(tv.cross(e1)) / det;
    u.min(v).min(1.0 - u - v)
}

/// Rays through the middle of the long edge two needles (aspect ratio 1e6) share. A needle
/// 1e-6 s wide is 16 ulps of its coordinates wide, and the projection to ray space rounds
/// each corner by about an ulp, so every f32 test, watertight or not, misses some rays that
/// exact arithmetic puts well inside (a resolution limit, not a crack: no ray passes
/// *between* the two needles). Asserted: the obvhs backends agree ray by ray with brute
/// force, and every backend's misses stay below a bound; all counts against exact
/// arithmetic are reported.
#[test]
fn rays_along_a_shared_needle_edge_are_resolved_to_f32_precision() {
    for place in places() {
        let (s, at) = (place.scale, format!("{:e}{}", place.magnitude, place.how));
        // Translated beyond 1e0, the f32 lattice is coarser than the needles are wide (at
        // 1e2 its spacing is 8e-6): they are flattened to zero area or to an ulp, and the
        // soup test covers them as such.
        let ulp = f32::EPSILON * (s + place.shift.abs().max_element());
        if 1e-6 * s < 2.0 * ulp {
            eprintln!("  needle edge at {at}: the needles are under two ulps wide; not run");
            continue;
        }
        let soup = degenerate_soup(&place);
        let m = &soup.mesh;
        let g = [geometry("soup", m)];
        let (a, b_) = soup.needle_edge;
        let mut rng = SplitMix64(2);
        let rays: Vec<Ray> = (128..=384)
            .map(|k| {
                let t = a + (b_ - a) * (k as f32 / 512.0);
                let o = t + rng.direction() * 0.01 * s;
                Ray::new(o, t - o)
            })
            .collect();
        // Exactly inside either needle (by at least a millionth of a barycentric unit).
        let inside: Vec<bool> = rays
            .iter()
            .map(|r| exact_inside(m, 4, r).max(exact_inside(m, 5, r)) > 1e-6)
            .collect();
        let brute = query(backends()[4].build(&g).as_ref(), &rays).0;
        for b in backends() {
            let hits = query(b.build(&g).as_ref(), &rays).0;
            let misses = hits
                .iter()
                .zip(&inside)
                .filter(|(h, i)| h.is_none() && **i)
                .count();
            let phantoms = hits
                .iter()
                .zip(&inside)
                .filter(|(h, i)| h.is_some() && !**i)
                .count();
            let vs_brute = hits
                .iter()
                .zip(&brute)
                .filter(|(h, w)| h.is_some() != w.is_some())
                .count();
            report(
                "4 needle edge",
                &format!("shared needle edge (1e6:1){}", place.how),
                b.label,
                place.magnitude,
                misses,
                inside.iter().filter(|i| **i).count(),
                &format!("misses of exactly-inside rays; hits of exactly-outside {phantoms}; vs brute {vs_brute}"),
            );
            if b.watertight() {
                assert_eq!(vs_brute, 0, "{} at {at}", b.label);
            }
            // Measured worst: 79 of 250 (Embree's default path, where the needles are rotated
            // so that the tip is not the first vertex: that removes the interior misses of
            // case 10 but makes one long edge the one Embree's test derives, 39 before), 14
            // (ours); bound a third of the rays.
            assert!(
                misses <= rays.len() / 3,
                "{} at {at}: {misses} misses",
                b.label
            );
        }
    }
}

/// A mesh of nothing but zero-area triangles builds on every backend and is never hit.
#[test]
fn a_mesh_of_only_zero_area_triangles_is_never_hit() {
    for place in places() {
        let at = format!("{:e}{}", place.magnitude, place.how);
        let soup = degenerate_soup(&place);
        let m = TriMesh {
            positions: soup.mesh.positions.clone(),
            triangles: soup.mesh.triangles[..3].to_vec(),
        };
        let g = [geometry("zero-area", &m)];
        let rays = soup_rays(&m, &place, 300, 4);
        for b in backends() {
            let accel = b.build(&g);
            let (hits, occ) = query(accel.as_ref(), &rays);
            let n =
                hits.iter().filter(|h| h.is_some()).count() + occ.iter().filter(|o| **o).count();
            report(
                "4 degenerate",
                &format!("only zero-area triangles{}", place.how),
                b.label,
                place.magnitude,
                n,
                2 * rays.len(),
                "hits",
            );
            assert_eq!(n, 0, "{} at {at}", b.label);
            assert_eq!(accel.stats().triangles, 3);
        }
    }
}

/// The soup as a lit scene with a mirror and a glass material on the degenerate parts.
fn soup_scene(place: &Place) -> Scene {
    let s = place.scale;
    let m = degenerate_soup(place).mesh;
    let mut matte = material("matte");
    matte.kd = 0.8;
    matte.ka = 0.2;
    matte.ks = 0.3;
    matte.shininess = 10.0;
    let mut mirror = material("mirror");
    mirror.kr = 0.8;
    mirror.kd = 0.1;
    let mut glass = material("glass");
    glass.kt = 0.9;
    glass.ior = 1.5;
    let centre = centre(place);
    let mut sc = scene(
        camera(
            centre + Vec3::new(0.2, -0.3, 2.5) * s,
            centre,
            Vec3::Y,
            55.0,
            48,
            48,
        ),
        vec![point_light(
            centre + Vec3::new(1.0, 1.0, 3.0) * s,
            s * s,
            Attenuation::INVERSE_SQUARE,
        )],
        vec![matte, mirror, glass],
        vec![
            scene_mesh("soup matte", &m, 0),
            scene_mesh(
                "soup mirror",
                &placed(
                    &m,
                    glam::Quat::IDENTITY,
                    1.0,
                    Vec3::new(0.0, 0.0, -0.05) * s,
                ),
                1,
            ),
            scene_mesh(
                "soup glass",
                &placed(&m, glam::Quat::IDENTITY, 1.0, Vec3::new(0.0, 0.0, 0.05) * s),
                2,
            ),
        ],
    );
    sc.ambient = Vec3::splat(0.1);
    sc.render.spp = 4;
    sc
}

/// Rendering the degenerate soup is finite and bit-identical twice (with 2 threads and 1).
#[test]
fn degenerate_scene_renders_finite_and_deterministic() {
    for place in places() {
        let at = format!("{:e}{}", place.magnitude, place.how);
        let sc = soup_scene(&place);
        sc.validate().expect("degenerate triangles are valid input");
        for b in backends() {
            let accel = b.build(&sc.geometries());
            let run = |threads| {
                crate::common::render_on_every_isa(
                    &sc,
                    accel.as_ref(),
                    &whitted::render::RenderOptions {
                        threads: Some(threads),
                        ..Default::default()
                    },
                )
                .unwrap()
            };
            let (a, c) = (run(2), run(1));
            assert_film_sane(&a, b.label);
            assert_eq!(a.counts.nonfinite, 0, "{}", b.label);
            let same = a
                .film
                .rgb
                .iter()
                .zip(&c.film.rgb)
                .all(|(x, y)| x.to_array().map(f32::to_bits) == y.to_array().map(f32::to_bits));
            assert!(same, "{} at {at}: renders differ", b.label);
            assert!(a.film.rgb.iter().any(|c| c.x > 0.0));
        }
    }
}

/// Two coincident quads in red and green, lit from above: every pixel that sees them is
/// lit (neither copy shadows the other) and shows exactly one of the two colours; brute
/// force always shows the first mesh (ties keep the lowest index).
#[test]
fn z_fighting_quads_are_lit_everywhere_and_deterministic() {
    for place in places() {
        let (s, at) = (place.scale, format!("{:e}{}", place.magnitude, place.how));
        let mut red = material("red");
        red.kd = 1.0;
        red.diffuse_color = Vec3::X;
        let mut green = material("green");
        green.kd = 1.0;
        green.diffuse_color = Vec3::Y;
        let c = centre(&place);
        let (u, v) = (tilt() * Vec3::X * s, tilt() * Vec3::Y * s);
        let n = tilt() * Vec3::Z;
        let sc = scene(
            camera(c + (n * 2.0 + u / s * 0.3) * s, c, v, 40.0, 48, 48),
            vec![point_light(
                c + (n * 3.0 - u / s) * s,
                s * s,
                Attenuation::INVERSE_SQUARE,
            )],
            vec![red, green],
            vec![quad("red", c, u, v, 0), quad("green", c, u, v, 1)],
        );
        for b in backends() {
            let out = render_on(&sc, &b);
            let again = render_on(&sc, &b);
            assert_eq!(
                out.film.rgb, again.film.rgb,
                "{}: z-fighting is not deterministic",
                b.label
            );
            let (mut seen, mut acne, mut mixed, mut green_px) = (0, 0, 0, 0);
            for px in &out.film.rgb {
                if *px == Vec3::ZERO {
                    acne += 1;
                    continue;
                }
                seen += 1;
                if px.z != 0.0 || (px.x != 0.0 && px.y != 0.0) {
                    mixed += 1;
                }
                if px.y > 0.0 {
                    green_px += 1;
                }
            }
            report(
                "4 z-fighting",
                &format!("coincident quads{}", place.how),
                b.label,
                place.magnitude,
                acne + mixed,
                out.film.rgb.len(),
                &format!("unlit {acne}, mixed colour {mixed}; second copy shown in {green_px}"),
            );
            // The quad (half-size s, seen from 2 s with a 40° field) fills the whole image.
            assert_eq!(
                seen,
                out.film.rgb.len(),
                "{} at {at}: {acne} unlit pixels",
                b.label
            );
            assert_eq!(mixed, 0);
            if b.label == "brute" {
                assert_eq!(green_px, 0, "brute force keeps the first of tied triangles");
            }
        }
    }
}
