//! Case 2: light leaks through shared edges and vertices (watertightness).
//!
//! What goes wrong in a naive tracer: each triangle is tested on its own (Möller–Trumbore
//! with its own rounding), so a ray through the edge two triangles share can be rejected by
//! both: it slips through the mesh. Lights leak into closed rooms, camera rays see through
//! walls, and since such rays aim at edges and vertices the leaks form lines and dots.
//!
//! What whitted does: the obvhs backends and brute force run the watertight test of Woop,
//! Benthin and Wald in their leaves (`accel::watertight`), whose edge functions are
//! computed identically for both triangles of an edge and settled in f64 when exactly zero:
//! no ray can pass between two triangles that share an edge or a vertex. Embree's triangle
//! test is not watertight at exact edges and vertices, not even with
//! `RTC_SCENE_FLAG_ROBUST` (a known Embree limitation, reported for shared edges and exact
//! vertex hits): its leaks are measured, reported and bounded here so that a regression
//! still fails. The fan shows why for the default test: it evaluates a shared edge
//! differently in the two triangles unless both list the same first corner. A fan whose
//! triangles all start at the centre never leaks on its spokes; the same fan with the
//! centre as second corner leaks on 17% of them. ROBUST fixes edges but still loses some
//! rays at vertices shared by six triangles.
//!
//! What the tests assert: rays aimed at the shared edges and vertices of a triangle fan and of
//! a closed tessellated box always hit (zero misses for the watertight backends, bounded for
//! Embree); shadow rays from inside the closed box to a light outside are always blocked;
//! and a rendered closed box with the light outside, and an emitter outside, stays exactly
//! black inside. Each at every scale and, at unit size, translated by 1e0 … 1e5.

use crate::common::{camera, geometry, interior_edges_and_vertices, material, point_light, scene};
use crate::support::*;
use glam::Vec3;
use whitted::accel::Intersector;
use whitted::mesh::procedural::{cuboid, fan, grid, SplitMix64, TriMesh};
use whitted::scene::Attenuation;
use whitted::Ray;

/// Points the watertight test must never let a ray through: every interior vertex, and on
/// every shared edge its midpoint and the points at 1/8, ..., 7/8 (all rounded to f32, so
/// "on the edge" up to an ulp, which is exactly where per-triangle rounding decides).
/// The vertices come first: the first `vertex_count(m)` targets.
fn edge_and_vertex_targets(m: &TriMesh) -> Vec<Vec3> {
    let (edges, vertices) = interior_edges_and_vertices(m);
    let mut out: Vec<Vec3> = vertices.iter().map(|&v| m.positions[v as usize]).collect();
    for (a, b) in edges {
        let (pa, pb) = (m.positions[a as usize], m.positions[b as usize]);
        for k in 1..8 {
            out.push(pa + (pb - pa) * (k as f32 / 8.0));
        }
    }
    out
}

fn vertex_count(m: &TriMesh) -> usize {
    interior_edges_and_vertices(m).1.len()
}

/// Leaks of rays from `origins` aimed at `targets`: closest-hit misses, and (for segments
/// that end at a light behind the target) unblocked shadow rays.
#[derive(Clone, Copy, Debug, Default)]
struct Leaks {
    rays: usize,
    misses: usize,
    unblocked: usize,
    /// Of `misses + unblocked`, those aimed at vertices.
    at_vertices: usize,
}

fn aim(
    accel: &dyn Intersector,
    targets: &[Vec3],
    vertices: usize,
    origin: impl Fn(usize) -> Vec3,
) -> Leaks {
    let mut l = Leaks::default();
    for (i, &t) in targets.iter().enumerate() {
        let o = origin(i);
        l.rays += 1;
        let before = l.misses + l.unblocked;
        if accel.intersect(&Ray::new(o, t - o)).is_none() {
            l.misses += 1;
        }
        // A light twice as far as the target, beyond the mesh: the segment must be blocked.
        if !accel.occluded(&Ray::segment(o, (t - o) * 2.0, 0.0, Ray::SHADOW_END)) {
            l.unblocked += 1;
        }
        if i < vertices {
            l.at_vertices += l.misses + l.unblocked - before;
        }
    }
    l
}

/// Regression bounds for Embree, which is not watertight at exact edges and vertices:
/// fractions of the aimed rays above the worst case measured over all meshes and scales
/// (docs/stability.md), so that only a real regression fails. Default Embree: worst 20%
/// (the fan with the centre as second corner), bound 25%. Robust: worst 0.1% (vertices of
/// the tilted grid), bound 1%.
fn embree_bound(b: &Backend, rays: usize) -> usize {
    if b.backend.is_robust_embree() {
        rays / 100
    } else {
        rays / 4
    }
}

fn check_leaks(case: &str, subject: &str, b: &Backend, s: f32, l: Leaks) {
    let leaks = l.misses + l.unblocked;
    report(
        case,
        subject,
        b.label,
        s,
        leaks,
        2 * l.rays,
        &format!(
            "misses {} + unblocked shadow rays {}; {} of them at vertices",
            l.misses, l.unblocked, l.at_vertices
        ),
    );
    if b.watertight() {
        assert_eq!(leaks, 0, "{subject} at {s:e}: {} leaks: {l:?}", b.label);
    } else {
        let bound = embree_bound(b, 2 * l.rays);
        assert!(
            leaks <= bound,
            "{subject} at {s:e}: {} leaks {leaks} > bound {bound}: {l:?}",
            b.label
        );
    }
}

/// Rays from both sides of open flat meshes aimed at their shared edges and interior
/// vertices always hit: a fan of 64 triangles (axis-aligned, tilted, and tilted with the
/// centre as each triangle's second corner instead of its first) and a 16×16 grid
/// (axis-aligned and tilted).
#[test]
fn rays_at_shared_edges_and_vertices_of_fans_and_grids_always_hit() {
    let centre_second = |mut m: TriMesh| {
        // The same triangles, same winding, with the centre as their second corner: Embree's
        // default test depends on the corner order (docs/stability.md).
        for t in &mut m.triangles {
            *t = [t[2], t[0], t[1]];
        }
        m
    };
    let subjects = [
        ("fan(64) in z = const", fan(64), glam::Quat::IDENTITY),
        ("fan(64) tilted", fan(64), tilt()),
        ("fan(64) tilted, centre 2nd", centre_second(fan(64)), tilt()),
        ("grid(16) in z = const", grid(16), glam::Quat::IDENTITY),
        ("grid(16) tilted", grid(16), tilt()),
    ];
    for place in places() {
        let s = place.scale;
        for (subject, unit, rot) in &subjects {
            let m = placed(unit, *rot, s, Vec3::new(0.4, -0.3, 0.2) * s + place.shift);
            let subject = &format!("{subject}{}", place.how);
            let normal = *rot * Vec3::Z;
            let targets = edge_and_vertex_targets(&m);
            let (lo, hi) = crate::common::bounds(&m);
            let centre = (lo + hi) * 0.5;
            let g = [geometry(subject, &m)];
            for b in backends() {
                let accel = b.build(&g);
                let mut rng = SplitMix64(3);
                // Far from the origin the aimed points are rounded off the surface by up to
                // half an ulp of the translation (0.004 at 1e5), and so is the origin 2 s
                // off it: a ray nearly in the mesh's plane could start in that plane, or
                // cross the surface beside the border instead of at its aimed point. There,
                // directions more than 60° from the normal are redrawn: the crossing then
                // moves by at most 0.007, less than any aimed point's distance from the
                // border.
                let dirs: Vec<Vec3> = (0..targets.len())
                    .map(|_| loop {
                        let d = rng.direction();
                        if !place.translated() || d.dot(normal).abs() >= 0.5 {
                            break d;
                        }
                    })
                    .collect();
                // From a point 2 s from the centre, on either side of the mesh.
                let l = aim(accel.as_ref(), &targets, vertex_count(&m), |i| {
                    centre + dirs[i] * 2.0 * s
                });
                check_leaks("2 leaks: open mesh", subject, &b, place.magnitude, l);
            }
        }
    }
}

/// Rays from inside a closed box (each face a 6×6 grid), axis-aligned and tilted, aimed at
/// its edges and vertices, and shadow rays from inside to a light outside through them,
/// always hit.
#[test]
fn rays_from_inside_a_closed_box_through_its_edges_and_vertices_always_hit() {
    for place in places() {
        let s = place.scale;
        for (subject, rot) in [
            ("box 6x6/face axis-aligned", glam::Quat::IDENTITY),
            ("box 6x6/face tilted", tilt()),
        ] {
            let subject = &format!("{subject}{}", place.how);
            let unit = tessellated_box(Vec3::splat(-1.0), Vec3::splat(1.0), 6);
            let m = placed(&unit, rot, s, place.shift);
            let targets = edge_and_vertex_targets(&m);
            // Closed: every vertex is interior, every edge shared.
            assert_eq!(interior_edges_and_vertices(&m).1.len(), m.positions.len());
            let g = [geometry("box", &m)];
            for b in backends() {
                let accel = b.build(&g);
                let mut rng = SplitMix64(4);
                // Inside the box: the inscribed ball's cube, rotated with it.
                let origins: Vec<Vec3> = (0..targets.len())
                    .map(|_| {
                        rot * rng.in_box(Vec3::splat(-0.9 * s), Vec3::splat(0.9 * s)) + place.shift
                    })
                    .collect();
                let l = aim(accel.as_ref(), &targets, vertex_count(&m), |i| origins[i]);
                check_leaks("2 leaks: closed box", subject, &b, place.magnitude, l);
            }
        }
    }
}

/// A closed box (faces 32×32 grids) seen from its centre, the light outside, and an emitter
/// around it: every pixel must be exactly black. The field of view (90°) and image size
/// (16×16) put every pixel centre on a grid vertex of the face it looks at (pixel i at
/// vertex 2i + 1), so each camera ray aims at a vertex shared by six triangles: a leak shows
/// the emitter (camera ray) or lights the inside (shadow ray).
#[test]
fn closed_box_with_the_light_outside_stays_dark_inside() {
    let views = [
        (Vec3::X, Vec3::Z),
        (-Vec3::X, Vec3::Z),
        (Vec3::Y, Vec3::Z),
        (-Vec3::Y, Vec3::Z),
        (Vec3::Z, Vec3::X),
        (-Vec3::Z, Vec3::X),
    ];
    for place in places() {
        let (s, at) = (place.scale, place.shift);
        let inner = tessellated_box(Vec3::splat(-s), Vec3::splat(s), 32).transformed(1.0, at);
        let outer = cuboid(Vec3::splat(-4.0 * s), Vec3::splat(4.0 * s)).transformed(1.0, at);
        let mut wall = material("wall");
        wall.kd = 1.0;
        let mut glow = material("emitter");
        glow.emission = Vec3::ONE;
        let mut sc = scene(
            camera(at, Vec3::X + at, Vec3::Z, 90.0, 16, 16),
            vec![point_light(
                Vec3::new(2.0, 1.5, 1.7) * s + at,
                s * s,
                Attenuation::INVERSE_SQUARE,
            )],
            vec![wall, glow],
            vec![
                scene_mesh("box", &inner, 0),
                scene_mesh("outside", &outer, 1),
            ],
        );
        sc.render.max_depth = 0;
        sc.validate().unwrap();
        for b in backends() {
            let accel = b.build(&sc.geometries());
            let (mut lit, mut pixels) = (0, 0);
            for (dir, up) in views {
                sc.camera.look_at = dir * s + at;
                sc.camera.up = up;
                let out = crate::common::render_on_every_isa(
                    &sc,
                    accel.as_ref(),
                    &whitted::render::RenderOptions::default(),
                )
                .unwrap();
                assert_film_sane(&out, b.label);
                pixels += out.film.rgb.len();
                lit += out.film.rgb.iter().filter(|c| **c != Vec3::ZERO).count();
            }
            report(
                "2 leaks: dark box image",
                &format!("box 32x32/face, rays at verts{}", place.how),
                b.label,
                place.magnitude,
                lit,
                pixels,
                "non-black pixels inside the closed box",
            );
            if b.watertight() {
                assert_eq!(
                    lit, 0,
                    "closed box at {:e}{} leaks on {}",
                    place.magnitude, place.how, b.label
                );
            } else {
                let bound = embree_bound(&b, pixels);
                assert!(lit <= bound, "{}: {lit} leaking pixels > {bound}", b.label);
            }
        }
    }
}
