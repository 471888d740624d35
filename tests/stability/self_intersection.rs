//! Case 1: self-intersection of spawned rays, and shadow acne.
//!
//! What goes wrong in a naive tracer: a spawned ray starts at the hit point, which is only
//! known to a few ulps, so it can start on the wrong side of the surface it leaves and hit
//! it again at `t ≈ 0`: shadow rays report false occlusion (acne: dark speckles on lit
//! surfaces), reflection rays see the inside of the object, refraction rays re-enter the
//! surface they just crossed. The usual cure, `p + 1e-4·n`, is a fixed distance: at 1e4 one
//! ulp is 1e-3 and the "offset" point rounds back onto the surface, so the failures return
//! at large coordinates.
//!
//! What whitted does: reconstructs the hit point from barycentrics (error: a few ulps of the
//! vertices, not of `t`) and moves it along the geometric normal by the bound on that error
//! plus the intersection tests' own rounding (`shading::offset_distance`,
//! `shading::offset_ray_origin`).
//!
//! What the tests assert: over thousands of hit points on a curved (icosphere) and a flat
//! (tilted grid) mesh at 1e0..1e6, for every backend, spawned shadow, reflection and
//! refraction rays never hit the surface they leave (zero), while the fixed 1e-4 epsilon
//! does at 1e4 and 1e6; and rendered images of unoccluded lit surfaces have zero pixels at
//! the ambient-only value.

use crate::support::*;
use glam::Vec3;
use whitted::mesh::procedural::{grid, icosphere, SplitMix64, TriMesh};
use whitted::scene::{Attenuation, Scene};
use whitted::shading::{offset_ray_origin, reflect, refract};
use whitted::Ray;

use crate::common::{camera, geometry, material, point_light, scene};

/// How spawned rays get their origin.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Offset {
    /// `whitted::shading::offset_ray_origin`.
    Whitted,
    /// `p + 1e-4·n`: the fixed epsilon of a naive tracer.
    Fixed,
    /// Wächter and Binder's offset as published: per coordinate, scaled by that coordinate
    /// alone (what whitted used before its offset got a floor for the intersection tests).
    PerCoordinate,
}

impl Offset {
    fn apply(self, p: Vec3, n: Vec3, distance: f32) -> Vec3 {
        match self {
            Offset::Whitted => offset_ray_origin(p, n, distance),
            Offset::Fixed => p + 1e-4 * n,
            Offset::PerCoordinate => {
                let axis = |p: f32, n: f32| -> f32 {
                    if p.abs() < 1.0 / 32.0 {
                        return p + n / 65536.0;
                    }
                    let of = (256.0 * n) as i32;
                    let bits = p.to_bits() as i32;
                    let moved = if p < 0.0 { bits - of } else { bits + of };
                    f32::from_bits(moved as u32)
                };
                Vec3::new(axis(p.x, n.x), axis(p.y, n.y), axis(p.z, n.z))
            }
        }
    }
}

/// Which hits of a spawned ray count as hitting the surface it leaves.
#[derive(Clone, Copy, Debug)]
enum Counted {
    /// Any hit of shadow and reflection rays (the meshes are convex); for refraction rays
    /// into a `closed` mesh a hit on the same triangle or none, into an open one any hit.
    AnyHit { closed: bool },
    /// Only hits on the triangle the ray leaves.
    OwnTriangle,
}

#[derive(Clone, Copy, Debug, Default)]
struct SelfHits {
    points: usize,
    shadow: usize,
    reflection: usize,
    refraction: usize,
}

impl SelfHits {
    fn total(&self) -> usize {
        self.shadow + self.reflection + self.refraction
    }
}

/// The three test meshes at scale `s`: a sphere of radius `s` centred at magnitude `s`, a
/// tilted flat grid of half-size `s` whose centre is at magnitude `s`, and a grid lying
/// exactly in the coordinate plane x = 0 with y and z in [0.1 s, s] (like the Cornell box's
/// wall at x = 0: a coordinate that is exactly zero while the others are large, where an
/// offset scaled per coordinate is far below the next intersection test's rounding). All
/// are convex (the grids trivially), which makes "self-hit" checkable without a reference:
/// from a point on a face, a ray into the open half-space of that face cannot meet the mesh
/// again, and a ray into the sphere must leave through another triangle.
fn meshes(s: f32) -> [(&'static str, TriMesh, bool); 3] {
    let sphere = placed(
        &icosphere(3),
        glam::Quat::IDENTITY,
        s,
        Vec3::new(0.6, -0.4, 0.3) * s,
    );
    let plane = placed(&grid(16), tilt(), s, Vec3::new(0.3, 0.5, -0.2) * s);
    let mut wall = grid(16);
    for p in &mut wall.positions {
        // grid(16) spans [-1, 1]² in z = 0; x stays exactly 0.
        *p = Vec3::new(0.0, (0.55 + 0.45 * p.x) * s, (0.55 + 0.45 * p.y) * s);
    }
    [
        ("icosphere(3)", sphere, true),
        ("tilted grid(16)", plane, false),
        ("grid in plane x = 0", wall, false),
    ]
}

/// Shoots `n` rays from outside at random points of `m`, and from each hit spawns a shadow
/// ray to a light in the hemisphere above, a mirror reflection ray and a refraction ray
/// (η = 1.5 entering), with origins made by `offset`. Counts the spawned rays that hit the
/// surface they leave: any hit for shadow and reflection rays; for refraction rays into the
/// closed sphere a hit on the same triangle (or no hit at all, which means the ray started
/// outside and escaped), and for the open grid any hit.
fn count_self_hits(
    accel: &dyn whitted::accel::Intersector,
    m: &TriMesh,
    counted: Counted,
    s: f32,
    offset: Offset,
    n: usize,
    seed: u64,
) -> SelfHits {
    let (own_only, closed) = match counted {
        Counted::AnyHit { closed } => (false, closed),
        Counted::OwnTriangle => (true, false),
    };
    let mut rng = SplitMix64(seed);
    let (lo, hi) = crate::common::bounds(m);
    let centre = (lo + hi) * 0.5;
    let radius = (hi - lo).length();
    let mut c = SelfHits::default();
    for _ in 0..n {
        // A random point of a random triangle, seen from a random point 1.5 diagonals away.
        let t = m.triangles[(rng.next_u64() % m.triangles.len() as u64) as usize];
        let (a, b) = (rng.next_f32(), rng.next_f32());
        let (a, b) = if a + b > 1.0 {
            (1.0 - a, 1.0 - b)
        } else {
            (a, b)
        };
        let [p0, p1, p2] = t.map(|i| m.positions[i as usize]);
        let target = p0 + (p1 - p0) * a + (p2 - p0) * b;
        let eye = centre + rng.direction() * 1.5 * radius;
        let ray = Ray::new(eye, target - eye);
        let Some(hit) = accel.intersect(&ray) else {
            continue;
        };
        c.points += 1;
        let p = hit_point(&m.positions, &m.triangles, &hit);
        let ng = facing_normal(&ray, &hit);
        let distance = offset_distance_of(&m.positions, &m.triangles, &hit, ng);
        let dir = ray.dir.normalize();

        // Shadow ray towards a light above the surface (N·L in [0.01, 1]; grazing lights are
        // case 3) at a distance between 0.1 s and 2 s, exactly as the integrator builds it.
        let l = loop {
            let d = rng.direction();
            let d = if d.dot(ng) < 0.0 { -d } else { d };
            if d.dot(ng) >= 0.01 {
                break d;
            }
        };
        let light = p + l * s * (0.1 + 1.9 * rng.next_f32());
        let o = offset.apply(p, ng, distance);
        let own = |h: Option<whitted::Hit>| h.is_some_and(|h| h.prim_id == hit.prim_id);
        let shadow = Ray::shadow_to(o, light);
        if (own_only && own(accel.intersect(&shadow))) || (!own_only && accel.occluded(&shadow)) {
            c.shadow += 1;
        }

        // Mirror reflection about the geometric normal: leaves into the half-space above.
        let r = reflect(dir, ng).normalize();
        let h = accel.intersect(&Ray::new(offset.apply(p, ng, distance), r));
        if (own_only && own(h)) || (!own_only && h.is_some()) {
            c.reflection += 1;
        }

        // Refraction into the surface (from air into η = 1.5 never reflects totally).
        let tdir = refract(dir, ng, 1.0 / 1.5).expect("no TIR entering glass");
        let h = accel.intersect(&Ray::new(offset.apply(p, -ng, distance), tdir));
        let self_hit = if own_only {
            own(h)
        } else if closed {
            h.is_none_or(|h| h.prim_id == hit.prim_id)
        } else {
            h.is_some()
        };
        if self_hit {
            c.refraction += 1;
        }
    }
    c
}

/// Spawned rays never hit the surface they leave, on every backend at every scale; the
/// fixed 1e-4 epsilon does, at 1e4 and 1e6 (where it is below one ulp of the coordinates).
#[test]
fn spawned_rays_never_hit_the_surface_they_leave() {
    const POINTS: usize = 2000;
    let mut fixed_fails_large = Vec::new();
    let mut wall_per_coordinate = Vec::new();
    for s in SCALES {
        for (name, m, closed) in meshes(s) {
            let g = [geometry(name, &m)];
            for b in backends() {
                let accel = b.build(&g);
                let count = |offset| {
                    let counted = Counted::AnyHit { closed };
                    count_self_hits(accel.as_ref(), &m, counted, s, offset, POINTS, 7)
                };
                let ours = count(Offset::Whitted);
                let naive = count(Offset::Fixed);
                let published = count(Offset::PerCoordinate);
                report(
                    "1 self-intersection",
                    name,
                    b.label,
                    s,
                    ours.total(),
                    3 * ours.points,
                    &format!(
                        "whitted shadow/refl/refr {}/{}/{}; fixed 1e-4: {}/{}/{} = {}; per-coordinate (published Wächter–Binder): {}",
                        ours.shadow,
                        ours.reflection,
                        ours.refraction,
                        naive.shadow,
                        naive.reflection,
                        naive.refraction,
                        naive.total(),
                        published.total()
                    ),
                );
                // Nearly every aimed ray hits (a few graze the silhouette and miss).
                assert!(
                    ours.points > POINTS * 9 / 10,
                    "{name} {}: {ours:?}",
                    b.label
                );
                assert_eq!(
                    ours.total(),
                    0,
                    "{name} at {s:e} on {}: spawned rays hit the surface they leave: {ours:?}",
                    b.label
                );
                // (On the x = 0 grid, x + 1e-4 is exact: the fixed epsilon fails there only
                // at 1e6, where y and z's rounding exceeds it.)
                if s >= 1e4 && !name.contains("x = 0") {
                    fixed_fails_large.push((name, b.label, s, naive.total()));
                }
                if name.contains("x = 0") {
                    wall_per_coordinate.push((b.label, s, published.total()));
                }
            }
        }
    }
    // The naive fixed epsilon fails at large magnitudes: on every mesh and backend at 1e6,
    // and on every one at 1e4 as well (1e-4 is a tenth of an ulp there).
    for (name, label, s, fails) in fixed_fails_large {
        assert!(
            fails > 0,
            "expected p + 1e-4·n to self-intersect on {name} at {s:e} ({label})"
        );
    }
    // The published per-coordinate offset fails on the coordinate plane in the watertight
    // backends (brute force and obvhs's leaf test) once y and z are large: x = 0 gets 1/65536
    // while the test's rounding is an ulp of y and z (from about 300 on; the Cornell box's
    // wall at x = 0 reaches 559). Embree's own test happens not to report these hits.
    for (label, s, fails) in wall_per_coordinate {
        if label == "brute" && s >= 1e4 {
            assert!(
                fails > 0,
                "expected the per-coordinate offset to self-intersect on the x = 0 grid at {s:e} ({label})"
            );
        }
    }
}

/// A scene with one lit, convex object: every pixel that sees a face turned towards the
/// light (N·L > 0.01) is unoccluded and must get direct light.
fn acne_scene(s: f32, sphere: bool) -> (Scene, whitted::mesh::procedural::TriMesh) {
    let (m, centre) = if sphere {
        let c = Vec3::new(0.6, -0.4, 0.3) * s;
        (placed(&icosphere(3), glam::Quat::IDENTITY, s, c), c)
    } else {
        let c = Vec3::new(0.3, 0.5, -0.2) * s;
        (placed(&grid(16), tilt(), s, c), c)
    };
    let up = if sphere { Vec3::Z } else { tilt() * Vec3::Z };
    let light = centre + (up * 2.0 + Vec3::new(0.8, -0.5, 0.0)).normalize() * 3.0 * s;
    let eye = centre + (up * 1.5 + Vec3::new(-0.6, 0.9, 0.2)).normalize() * 3.5 * s;
    let mut mat = material("matte");
    mat.kd = 1.0;
    let mut sc = scene(
        camera(eye, centre, Vec3::new(0.1, 0.2, 1.0), 40.0, 64, 64),
        // Inverse square with I = s²: radiance of order 0.1 at every scale.
        vec![point_light(light, s * s, Attenuation::INVERSE_SQUARE)],
        vec![mat],
        vec![scene_mesh("object", &m, 0)],
    );
    sc.render.max_depth = 0;
    (sc, m)
}

/// Shadow acne measured on images: pixels seeing an unoccluded lit face that come out at the
/// ambient-only value (0 here). Zero for every backend at every scale; the fixed epsilon's
/// shadow rays, traced from the same camera hits, are counted for comparison.
#[test]
fn no_shadow_acne_on_unoccluded_lit_surfaces() {
    for (s, precision) in SCALES.into_iter().flat_map(|s| PRECISIONS.map(|p| (s, p))) {
        for sphere in [true, false] {
            let (mut sc, m) = acne_scene(s, sphere);
            sc.render.precision = precision;
            let light = sc.lights[0].position;
            let rays = pixel_rays(&sc);
            for b in backends() {
                let accel = b.build(&sc.geometries());
                let out = crate::common::render_on_every_isa(
                    &sc,
                    accel.as_ref(),
                    &whitted::render::RenderOptions::default(),
                )
                .unwrap();
                assert_film_sane(&out, b.label);
                let mut hits = vec![None; rays.len()];
                accel.intersect_batch(&rays, &mut hits, whitted::Coherence::Coherent);
                let (mut lit, mut acne, mut naive_acne) = (0, 0, 0);
                for (i, (ray, hit)) in rays.iter().zip(&hits).enumerate() {
                    let Some(hit) = hit else { continue };
                    let p = hit_point(&m.positions, &m.triangles, hit);
                    let ng = facing_normal(ray, hit);
                    // Lit by construction: the face is turned towards the light by more than
                    // 0.01 (away from the terminator, where the answer is a rounding choice)
                    // and the object is convex, so nothing else can block the light.
                    if ng.dot((light - p).normalize()) <= 0.01 {
                        continue;
                    }
                    lit += 1;
                    if out.film.rgb[i] == Vec3::ZERO {
                        acne += 1;
                    }
                    let o = p + 1e-4 * ng;
                    if accel.occluded(&Ray::shadow_to(o, light)) {
                        naive_acne += 1;
                    }
                }
                let name = format!(
                    "{} image, {precision:?}",
                    if sphere {
                        "icosphere(3)"
                    } else {
                        "tilted grid"
                    }
                );
                report(
                    "1 shadow acne",
                    &name,
                    b.label,
                    s,
                    acne,
                    lit,
                    &format!("falsely shadowed pixels; fixed 1e-4 epsilon: {naive_acne}"),
                );
                assert!(lit > 1000, "{name}: only {lit} lit pixels");
                assert_eq!(
                    acne, 0,
                    "{name} at {s:e} on {}: {acne} acne pixels",
                    b.label
                );
            }
        }
    }
}

/// The same meshes at unit size, translated by 1e0 … 1e6 along (1, 0.5, −0.75) instead of
/// scaled: spawned rays still never hit the triangle they leave, on every backend. (The
/// offset then grows with the hit point's ulps, about 9 of them, not with a multiple of the
/// coordinates that would jump over nearby surfaces; `translation` checks those.)
#[test]
fn spawned_rays_never_hit_the_surface_they_leave_when_translated() {
    const POINTS: usize = 2000;
    let mut failures = Vec::new();
    for t in [1.0f32, 1e2, 1e4, 1e5, 1e6] {
        let offset = Vec3::new(1.0, 0.5, -0.75) * t;
        for (name, m, _) in meshes(1.0) {
            let m = m.transformed(1.0, offset);
            let g = [geometry(name, &m)];
            for b in backends() {
                let accel = b.build(&g);
                // Own triangle only: at 1e5 and 1e6 f32 rounds the unit meshes' vertices by a
                // good part of their triangles (a lattice 1/128 and 1/16 apart), so the grid
                // is bumpy and the sphere not convex, and a neighbour may stand in the way.
                let ours = count_self_hits(
                    accel.as_ref(),
                    &m,
                    Counted::OwnTriangle,
                    1.0,
                    Offset::Whitted,
                    POINTS,
                    7,
                );
                report(
                    "1 self-intersection",
                    &format!("{name} translated"),
                    b.label,
                    t,
                    ours.total(),
                    3 * ours.points,
                    &format!(
                        "shadow/refl/refr {}/{}/{}",
                        ours.shadow, ours.reflection, ours.refraction
                    ),
                );
                // At 1e6 the wall's vertices 0.056 apart sit on a lattice 0.0625 apart: many
                // of its triangles collapse and fewer aimed rays find one.
                if ours.total() > 0 || ours.points <= POINTS / 2 {
                    failures.push(format!(
                        "{name} translated by {t:e} on {}: {ours:?}",
                        b.label
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
