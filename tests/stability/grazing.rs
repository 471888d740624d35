//! Case 3: grazing angles.
//!
//! What goes wrong in a naive tracer: a ray almost parallel to a surface meets it where the
//! triangle test's determinant (∝ N·D) is tiny, so `1/det` amplifies rounding into wild `t`
//! and barycentrics (hits far outside the triangle, NaN from 0/0, or missed hits between
//! coplanar neighbours); shading with N·L → 0⁺ divides or takes powers of near-zero or
//! slightly negative numbers; a light exactly in the surface plane gives N·L = ±0 and
//! `normalize(0)` = NaN. The symptom is NaN/black pixels or fireflies along horizons and
//! terminators.
//!
//! What whitted does: the watertight test compares before dividing and never divides by a
//! zero determinant; shading rejects N·L ≤ 0 against both the geometric and the shading
//! normal, clamps lobe bases to [0, 1], and skips a light at zero distance.
//!
//! What the tests assert, for every backend on an axis-aligned and a tilted plane, scaled
//! by 1e0..1e6 and translated by 1e0..1e5 (unit size): camera rays with N·D from 1e-1 down
//! to 1e-7 hit the plane where brute force does (within the distance the geometry's own
//! rounding allows) and shade to the analytic Lambert value at the hit; a light swept down
//! to the surface plane (elevation 1e-1 to 0, and below) gives finite, non-negative
//! radiance that follows the analytic Phong value at the hit point the integrator
//! reconstructs (so it is continuous and monotone, and exactly 0 once the light is below);
//! a light exactly in an exactly representable plane contributes exactly 0; and a whole
//! image over a plane up to its horizon is finite. Translated, Embree's default path misses
//! interior grazing hits on the axis-aligned plane at the shallowest angles f32 rays there
//! still have (up to N·D = 1e-2 at 1e5): counted, and held to the origin's bound once the
//! scene is recentred.
//!
//! The Phong lobe `(R·V)^n` of the lecture's model has no N·L factor, so the specular term
//! jumps from `k_s (R·V)^n` to 0 when the light crosses the plane: a property of the model,
//! not a numerical one. The sweep checks the specular term converges to that analytic
//! one-sided limit (within a few 1e-7 of N·L = 0, where f32 and f64 may disagree on its
//! sign), with no spike or NaN on the way.

use crate::common::{camera, material, point_light, scene};
use crate::support::*;
use glam::{DVec3, Quat, Vec3};
use whitted::accel::Intersector;
use whitted::mesh::procedural::grid;
use whitted::scene::{Attenuation, Scene, ShadingModel};

/// 32 ulps of magnitude `m`: the position uncertainty of a point computed from f32
/// coordinates of that magnitude through a handful of operations (vertex rounding, the
/// rotation that places the plane, barycentric reconstruction, the light's own rounding).
fn uncertainty(m: f32) -> f64 {
    32.0 * f32::EPSILON as f64 * m as f64
}

/// The largest coordinate magnitude of a place's plane scene: its size, plus how far it was
/// moved (for a translated place the coordinates, and so their rounding, are that large).
fn magnitude(place: &Place) -> f32 {
    place.scale + place.shift.abs().max_element()
}

/// A plane (grid(8) of half-size 2 s) through `s·(0.3, 0.5, -0.2) + shift`, axis-aligned or
/// tilted, with its unit normal and a unit tangent, and the target point 0.2 s from its
/// centre.
struct Plane {
    rot: Quat,
    centre: Vec3,
    normal: Vec3,
    tangent: Vec3,
    target: Vec3,
}

impl Plane {
    fn new(place: &Place, tilted: bool) -> Self {
        let s = place.scale;
        let rot = if tilted { tilt() } else { Quat::IDENTITY };
        let centre = Vec3::new(0.3, 0.5, -0.2) * s + place.shift;
        let tangent = rot * Vec3::new(0.8, 0.6, 0.0);
        Self {
            rot,
            centre,
            normal: rot * Vec3::Z,
            tangent,
            target: centre + rot * Vec3::new(0.12, -0.16, 0.0) * s,
        }
    }

    fn scene(&self, s: f32, eye: Vec3, light: Vec3, kd: f32, ks: f32) -> Scene {
        let mut m = material("plane");
        m.kd = kd;
        m.ks = ks;
        m.shininess = 8.0;
        let mesh = placed(&grid(8), self.rot, 2.0 * s, self.centre);
        let mut sc = scene(
            // A 1×1 image with a tiny field of view: its one ray goes at `target`.
            camera(
                eye,
                self.target,
                self.normal + self.tangent * 0.1,
                1e-3,
                1,
                1,
            ),
            // I = s²: radiance of order 1 at distance s.
            vec![point_light(light, s * s, Attenuation::INVERSE_SQUARE)],
            vec![m],
            vec![scene_mesh("plane", &mesh, 0)],
        );
        sc.render.max_depth = 0;
        sc
    }
}

/// Camera rays at N·D = -1e-1 ... -1e-7, at 16 random points and azimuths per angle, hit
/// the plane where brute force does and shade to the analytic Lambert value of the point
/// they hit. Default Embree misses some rays at N·D ≤ 1e-5 that cross the (watertight)
/// plane inside a triangle; that is counted and bounded.
///
/// The rays are sorted by the N·D of the f32 ray, not by the one asked for: far out,
/// rounding the eye to f32 moves it by up to 0.004 (at 1e5), and the shallower angles asked
/// for come out steeper or, on the axis-aligned plane, exactly in the plane (N·D = 0; such
/// rays are counted apart, and every other ray must hit it).
///
/// Translated, Embree's default path also misses grazing rays deep inside the axis-aligned
/// plane's triangles, at the shallowest angles the f32 rays there still have (N·D = 1e-3 …
/// 1e-5 at 1e2, 1e-1 … 1e-2 at 1e5), where at the origin it misses only at 1e-5 … 1e-7. The
/// tilted plane does not show it, and the robust path does not either. That fits its
/// traversal's slab test computing `lower·(1/d) − origin·(1/d)` (the robust path subtracts
/// the origin first), whose cancellation far from the origin can lose a box of zero
/// thickness; an inference from the pattern, not from Embree's code. Once the scene is
/// recentred (as loading a scene file does) the default path is back within the origin's
/// bound, and that is asserted.
#[test]
fn grazing_camera_rays_hit_and_shade_correctly() {
    for place in places() {
        for tilted in [false, true] {
            let plane = Plane::new(&place, tilted);
            let mut rng = whitted::mesh::procedural::SplitMix64(5);
            let mut shots = Vec::new();
            let s = place.scale;
            for k in 1..=7 {
                let nd = 10f32.powi(-k);
                for _ in 0..TARGETS {
                    let (a, r) = (std::f32::consts::TAU * rng.next_f32(), s * rng.next_f32());
                    let target = plane.centre + plane.rot * Vec3::new(a.cos(), a.sin(), 0.0) * r;
                    let a = std::f32::consts::TAU * rng.next_f32();
                    let tangent = plane.rot * Vec3::new(a.cos(), a.sin(), 0.0);
                    let back = tangent * (1.0 - nd * nd).sqrt() + plane.normal * nd;
                    shots.push(Shot {
                        target,
                        eye: target + back * s,
                    });
                }
            }
            // The light above the plane's centre at height s: Lambert radiance near k_d.
            let light = plane.centre + plane.normal * s;
            let sc = plane.scene(s, shots[0].eye, light, 1.0, 0.0);
            let subject = if tilted {
                "tilted plane, N·D→1e-7"
            } else {
                "z=const plane, N·D→1e-7"
            };
            for view in as_built_and_recentred(&place, sc) {
                let (mut sc, shift) = (view.scene, view.shift);
                let shots: Vec<Shot> = shots
                    .iter()
                    .map(|&Shot { target, eye }| Shot {
                        target: target - shift,
                        eye: eye - shift,
                    })
                    .collect();
                let subject = format!("{subject}{}", view.how);
                let what = format!("{subject} at {:e}", place.magnitude);
                let brute = backends()[4].build(&sc.geometries());
                let mut worst = 0.0f64;
                for b in backends() {
                    let accel = b.build(&sc.geometries());
                    let aim = Aim {
                        sc: &mut sc,
                        accel: accel.as_ref(),
                        brute: brute.as_ref(),
                        normal: plane.normal.as_dvec3(),
                        exact: !tilted,
                        s,
                        magnitude: magnitude(&place),
                        what: &what,
                    };
                    let m = aim.measure(&b, &shots);
                    worst = worst.max(m.worst);
                    let total: usize = m.failures.iter().sum();
                    report(
                        "3 grazing view",
                        &subject,
                        b.label,
                        place.magnitude,
                        total,
                        shots.len() - m.in_plane,
                        &format!(
                            "off brute force; by the f32 ray's N·D = 1e-1..1e-7: {:?} of {:?}; {} of them edge misses; in the plane {}; past the edge {}; hits seen from below {}; worst t off {:.2} of the bound",
                            &m.failures[1..],
                            &m.rays[1..],
                            m.on_edges.iter().sum::<usize>(),
                            m.in_plane,
                            m.off_plane,
                            m.from_below,
                            m.worst
                        ),
                    );
                    if b.watertight() {
                        assert_eq!(total, 0, "{} {what}", b.label);
                    } else if b.backend.embree.robust || view.bounded {
                        // Embree: only the three shallowest grazing angles may fail, and at
                        // most half of their rays (measured worst: 4 of 16 at 1e-7, 1 at 1e-5,
                        // docs/stability.md); steeper rays only on edges, where its default
                        // path is not watertight.
                        assert!(
                            (1..5).all(|k| m.failures[k] == m.on_edges[k])
                                && (5..8).all(|k| 2 * m.failures[k] <= m.rays[k].max(TARGETS)),
                            "{} {what}: {:?} of {:?}",
                            b.label,
                            m.failures,
                            m.rays
                        );
                    }
                }
                assert!(worst <= 1.0, "{what}: {worst}");
            }
        }
    }
}

/// Rays per grazing angle.
const TARGETS: usize = 16;

/// A barycentric coordinate this small puts a hit on an edge, where Embree's default path
/// is known not to be watertight (1e-4 of a unit triangle is a hundredth of the f32 spacing
/// at a translation of 1e5, where the targets land on edges).
const ON_EDGE: f32 = 1e-4;

/// What [`Aim::measure`] found.
struct Measured {
    /// Rays per angle exponent k of the f32 ray (1e-k ≤ N·D < 1e-(k-1), k = 1 ..= 7; k = 7
    /// takes everything shallower but not 0).
    rays: [usize; 8],
    /// Rays off brute force, per k.
    failures: [usize; 8],
    /// How many of them, per k, are misses of a hit on an edge or a vertex.
    on_edges: [usize; 8],
    /// Rays exactly in the plane (N·D = 0 in f32): no backend hits them; not counted above.
    in_plane: usize,
    /// Rays that rounding sent past the tilted plane's edge (brute force misses them too).
    off_plane: usize,
    /// Hits seen from below the plane.
    from_below: usize,
    /// The worst `t` difference, as a fraction of what the arithmetic's rounding allows.
    worst: f64,
}

/// One grazing camera ray: where it aims and whence.
#[derive(Clone, Copy)]
struct Shot {
    target: Vec3,
    eye: Vec3,
}

/// A plane scene with one backend's structure and the brute-force reference, for grazing
/// camera rays.
struct Aim<'a> {
    sc: &'a mut Scene,
    accel: &'a dyn Intersector,
    brute: &'a dyn Intersector,
    /// The plane's unit normal.
    normal: DVec3,
    /// Whether the plane and the targets are exactly where they were asked to be (the
    /// axis-aligned plane: z = const is exact in f32, so every ray not in it crosses it at
    /// its target).
    exact: bool,
    /// The plane's size (its light is s above it, of intensity s²).
    s: f32,
    /// The magnitude of the coordinates.
    magnitude: f32,
    what: &'a str,
}

impl Aim<'_> {
    /// Renders every shot's pixel and compares its hit with brute force.
    fn measure(self, b: &Backend, shots: &[Shot]) -> Measured {
        let Aim {
            sc,
            accel,
            brute,
            normal,
            exact,
            s,
            magnitude,
            what,
        } = self;
        let light = sc.lights[0].position;
        let mut m = Measured {
            rays: [0; 8],
            failures: [0; 8],
            on_edges: [0; 8],
            in_plane: 0,
            off_plane: 0,
            from_below: 0,
            worst: 0.0,
        };
        for &Shot { target, eye } in shots {
            sc.camera.position = eye;
            sc.camera.look_at = target;
            let out = crate::common::render_on_every_isa(
                sc,
                accel,
                &whitted::render::RenderOptions::default(),
            )
            .unwrap();
            assert_film_sane(&out, b.label);
            let ray = pixel_rays(sc)[0];
            // The hit as the renderer got it: through the batched (packet) query, which
            // for Embree is a different code path from single rays.
            let mut got = [None];
            accel.intersect_batch(&[ray], &mut got, whitted::Coherence::Coherent);
            let (got, want) = (got[0], brute.intersect(&ray));
            let mesh = &sc.meshes[0];
            // The grazing angle of the f32 ray.
            let dir = ray.dir.as_dvec3().normalize();
            let nd = dir.dot(normal).abs();
            if nd == 0.0 {
                m.in_plane += 1;
                continue;
            }
            let k = ((-nd.log10()).ceil() as usize).clamp(1, 7);
            m.rays[k] += 1;
            // Every backend translates the triangle to the ray's origin first, exactly here
            // (the two are within a factor of 2 of each other), so what is left is the
            // arithmetic's own error, relative to the distance s: a height error of 32 ulps
            // of s moves the hit along the ray by that over N·D.
            let along = uncertainty(s) / nd;
            match (got, want) {
                (Some(g), Some(w)) => {
                    let dt = ((g.t - w.t) as f64 * ray.dir.as_dvec3().length()).abs();
                    m.worst = m.worst.max(dt / along);
                    if dt > along {
                        m.failures[k] += 1;
                        if b.watertight() {
                            eprintln!(
                                "  {} {what} N·D={nd:e}: t {} vs brute {} (|Δ| {dt:e} > {along:e})",
                                b.label, g.t, w.t
                            );
                        }
                    }
                    // Shading at the hit the backend reported is the analytic Lambert,
                    // seen from the side the backend's normal says the ray came from:
                    // below |N·D| ≈ 1e-7 the f32 direction's normal component is at the
                    // rounding level, and a hit "from below" (radiance 0) is as right.
                    let p = hit_point(&mesh.positions, &mesh.triangles, &g).as_dvec3();
                    let ng = facing_normal(&ray, &g).as_dvec3();
                    let l = light.as_dvec3() - p;
                    let cos = l.normalize().dot(ng);
                    if cos <= 0.0 {
                        m.from_below += 1;
                    }
                    let want_l = (s as f64 * s as f64 * cos / l.length_squared()).max(0.0);
                    let got_l = out.film.rgb[0].x as f64;
                    // f32 shading of O(1) quantities at the same point: 1e-4 relative.
                    assert!(
                        (got_l - want_l).abs() <= 1e-4 * want_l,
                        "{} {what} N·D={nd:e}: {got_l} vs {want_l}",
                        b.label
                    );
                }
                // The target is at least s inside the plane's edge and the eye at most 2 s
                // from the centre, so a ray crosses the plane inside it unless rounding put
                // the target off the (tilted) plane by more than s · N·D: up to a few ulps of
                // the coordinates, 8 here.
                (_, None) => {
                    let reach = 8.0 * f32::EPSILON as f64 * magnitude as f64 / nd;
                    assert!(
                        !exact && reach >= s as f64,
                        "{what}: brute force misses a ray at N·D = {nd:e}"
                    );
                    m.off_plane += 1;
                    if got.is_some() {
                        m.failures[k] += 1;
                    }
                }
                // A miss is a leak through the plane.
                (None, Some(w)) => {
                    if b.watertight() {
                        eprintln!("  {} {what} N·D={nd:e}: a miss, brute {w:?}", b.label);
                    }
                    m.failures[k] += 1;
                    // Far out, the f32 targets snap to a lattice the plane's edges lie on.
                    if w.u.min(w.v).min(1.0 - w.u - w.v) <= ON_EDGE {
                        m.on_edges[k] += 1;
                    }
                }
            }
        }
        m
    }
}

/// The lecture's Phong model (k_d = 1, k_s = 0.5, n = 8, I = s², inverse square) at the
/// point `p` with unit normal `n`, seen along the unit `v`, lit from `light`, in f64: the
/// diffuse and specular terms as they are for N·L > 0, and N·L itself (the caller decides
/// what a light at or below the plane gives).
fn phong_f64(p: DVec3, n: DVec3, v: DVec3, light: DVec3, s: f64) -> (f64, f64, f64) {
    let l = light - p;
    let d2 = l.length_squared();
    let l = l.normalize();
    let ndl = n.dot(l);
    let r = 2.0 * ndl * n - l;
    let lobe = r.dot(v).clamp(0.0, 1.0).powf(8.0);
    (s * s * ndl.max(0.0) / d2, s * s * 0.5 * lobe / d2, ndl)
}

/// A light lowered to the surface plane: radiance stays finite, non-negative, follows the
/// analytic value at the point the pixel's ray hits (so no jump and no spike), is monotone,
/// and is exactly 0 once the light is below the plane.
///
/// The analytic value is taken at the hit point and with the normal the integrator
/// reconstructs from each backend's hit (f64 arithmetic on the same f32 inputs), so the
/// check is about the shading arithmetic alone, at every magnitude. Two bands are judged
/// apart. Within a few 1e-7 of N·L = 0 the f32 sign of N·L may differ from the f64 one: the
/// specular term (which has no N·L factor) may then be on either side of its jump. Within
/// the plane's own rounding of the light (the plane's f32 vertices sit up to an ulp of the
/// coordinate magnitude off the ideal plane, 0.008 at a translation of 1e5), the plane's
/// neighbouring triangles may shadow the light, so 0 is also right there.
#[test]
fn light_sweeping_down_to_the_surface_plane_gives_continuous_radiance() {
    // Elevations φ from 0.1 rad down to 1e-7, exactly 0, and below the plane.
    let mut phis: Vec<f64> = (2..=14).map(|k| 10f64.powf(-(k as f64) / 2.0)).collect();
    phis.extend([0.0, -1e-7, -1e-3, -0.1]);
    // f32 normalisation and dot products of unit vectors err by a few 1e-7; 1e-5 is 30 times
    // that. The same absolute allowance covers the terms' f32 arithmetic (radiance of order
    // 1 at distance s), next to 1e-4 relative.
    const SIGN_BAND: f64 = 1e-5;
    const TOL_ABS: f64 = 1e-5;
    for place in places() {
        let (s, mag) = (place.scale, magnitude(&place));
        // Two ulps of the coordinates, relative to the light's distance s.
        let shadow_band = 2.0 * f32::EPSILON as f64 * mag as f64 / s as f64;
        for tilted in [false, true] {
            let plane = Plane::new(&place, tilted);
            let (n, t) = (plane.normal.as_dvec3(), plane.tangent.as_dvec3());
            // Viewed from 45° on the far side, so that the Phong lobe sees the light's mirror.
            let eye = plane.target - (plane.tangent - plane.normal) * s;
            let lights: Vec<Vec3> = phis
                .iter()
                .map(|phi| {
                    (plane.target.as_dvec3() + (t * phi.cos() + n * phi.sin()) * s as f64).as_vec3()
                })
                .collect();
            for b in backends() {
                let (mut in_sign_band, mut shadowed) = (0, 0);
                // The plane does not move with the light: one structure for the sweep.
                let first = plane.scene(s, eye, lights[0], 1.0, 0.5);
                let accel = b.build(&first.geometries());
                let ray = pixel_rays(&first)[0];
                let hit = accel
                    .intersect(&ray)
                    .expect("the pixel's ray hits the plane");
                let mesh = &first.meshes[0];
                let p = hit_point(&mesh.positions, &mesh.triangles, &hit).as_dvec3();
                let ng = facing_normal(&ray, &hit).normalize().as_dvec3();
                let v = -ray.dir.normalize().as_dvec3();
                let mut failures = 0;
                let mut prev = f64::INFINITY;
                for (&phi, &light) in phis.iter().zip(&lights) {
                    let sc = plane.scene(s, eye, light, 1.0, 0.5);
                    let out = crate::common::render_on_every_isa(
                        &sc,
                        accel.as_ref(),
                        &whitted::render::RenderOptions::default(),
                    )
                    .unwrap();
                    assert_film_sane(&out, b.label);
                    assert_eq!(out.counts.nonfinite, 0);
                    let got = out.film.rgb[0].x as f64;
                    let (diffuse, specular, ndl) = phong_f64(p, ng, v, light.as_dvec3(), s as f64);
                    let want = if ndl > 0.0 { diffuse + specular } else { 0.0 };
                    let close = |w: f64| (got - w).abs() <= 1e-4 * w + TOL_ABS;
                    let near_sign = ndl.abs() <= SIGN_BAND;
                    let near_plane = phi.abs() <= shadow_band;
                    in_sign_band += (near_sign && !close(want)) as usize;
                    shadowed += (near_plane && got == 0.0 && want > 0.0) as usize;
                    let ok = close(want)
                        || (near_sign && (got == 0.0 || close(diffuse + specular)))
                        || (near_plane && got == 0.0);
                    // Monotone: lowering the light never brightens the point (beyond the
                    // tolerance), since both terms shrink as φ decreases here; not within the
                    // plane's rounding, where a neighbour's shadow comes and goes.
                    let monotone = near_plane || got <= prev + TOL_ABS + 1e-4 * prev;
                    if !(ok && monotone) {
                        eprintln!(
                            "  {} at={mag:e}{} tilted={tilted} φ={phi:e}: got {got:e}, analytic {want:e} (diffuse {diffuse:e}, N·L {ndl:e}), prev {prev:e}",
                            b.label, place.how
                        );
                        failures += 1;
                    }
                    if ndl < -SIGN_BAND {
                        assert_eq!(got, 0.0, "{} φ={phi:e}: light below the plane", b.label);
                    }
                    prev = got;
                }
                let subject = if tilted {
                    "tilted plane, φ→0, below"
                } else {
                    "z=const plane, φ→0, below"
                };
                report(
                    "3 grazing light",
                    &format!("{subject}{}", place.how),
                    b.label,
                    place.magnitude,
                    failures,
                    phis.len(),
                    &format!(
                        "radiance off the analytic value / not monotone; {in_sign_band} on the f32 side of N·L = 0, {shadowed} shadowed by the plane's rounding"
                    ),
                );
                assert_eq!(
                    failures, 0,
                    "{} at={mag:e}{} tilted={tilted}",
                    b.label, place.how
                );
                // The band lets a 0 pass for most elevations far out (0.024 rad at 1e5); it
                // must not hide a light that goes dark for another reason. Measured: at most
                // 2 of 17 (translated by 1e0), none from 1e2 on.
                assert!(
                    shadowed <= 2,
                    "{} at={mag:e}{}: {shadowed} dark",
                    b.label,
                    place.how
                );
            }
        }
    }
}

/// A light exactly in an exactly representable plane (z = 0, every coordinate exact): N·L is
/// exactly 0 and the light contributes exactly nothing, with Phong and Blinn.
///
/// Translated places move the scene within its plane (x and y up to 1e5, where f32 values
/// are 0.008 apart): off z = 0 the hit point's height is the barycentric sum z·b₀ + z·b₁ +
/// z·b₂, which is not z when b₀ + b₁ + b₂ rounds off 1, so no f32 renderer gets N·L exactly
/// 0 there; the light sweep above covers lights within rounding of a translated plane.
#[test]
fn light_exactly_in_the_surface_plane_contributes_exactly_nothing() {
    for place in places() {
        let (s, at) = (place.scale, place.shift * Vec3::new(1.0, 1.0, 0.0));
        for model in [ShadingModel::Phong, ShadingModel::Blinn] {
            let mut m = material("plane");
            m.kd = 1.0;
            m.ks = 1.0;
            m.shininess = 0.5;
            let mut sc = scene(
                camera(Vec3::new(0.0, -s, s) + at, at, Vec3::Z, 60.0, 16, 16),
                vec![point_light(
                    Vec3::new(0.25, 0.5, 0.0) * s + at,
                    s * s,
                    Attenuation::INVERSE_SQUARE,
                )],
                vec![m],
                vec![scene_mesh("plane", &grid(4).transformed(4.0 * s, at), 0)],
            );
            sc.render.model = model;
            for b in backends() {
                let out = render_on(&sc, &b);
                let lit = out.film.rgb.iter().filter(|c| **c != Vec3::ZERO).count();
                report(
                    "3 light in plane",
                    &format!("z=0 plane, {model:?}{}", place.how),
                    b.label,
                    place.magnitude,
                    lit,
                    out.film.rgb.len(),
                    "pixels lit by a light exactly in the plane",
                );
                assert_film_sane(&out, b.label);
                assert_eq!(lit, 0, "{} {place:?} {model:?}", b.label);
            }
        }
    }
}

/// A plane seen up to its horizon (the top rows graze it at N·D → 0): every pixel is
/// finite and non-negative and nothing is saturated.
#[test]
fn image_of_a_plane_up_to_the_horizon_is_finite() {
    for place in places() {
        let (s, at) = (place.scale, place.shift);
        let mut m = material("plane");
        m.kd = 1.0;
        m.ks = 0.5;
        m.shininess = 20.0;
        m.kr = 0.3;
        let mesh = placed(&grid(16), tilt(), 100.0 * s, at);
        let up = tilt() * Vec3::Z;
        let fwd = tilt() * Vec3::X;
        let eye = up * 0.01 * s + at;
        let mut sc = scene(
            camera(eye, eye + fwd - up * 0.02, up, 20.0, 48, 48),
            vec![point_light(
                eye + (up + fwd) * s,
                s * s,
                Attenuation::INVERSE_SQUARE,
            )],
            vec![m],
            vec![scene_mesh("plane", &mesh, 0)],
        );
        sc.render.max_depth = 2;
        for b in backends() {
            let out = render_on(&sc, &b);
            assert_film_sane(&out, b.label);
            assert_eq!(out.counts.nonfinite, 0, "{} {place:?}", b.label);
            // The horizon is in the picture: some rows hit the plane, some miss it.
            let black = out.film.rgb.iter().filter(|c| **c == Vec3::ZERO).count();
            assert!(
                black > 0 && black < out.film.rgb.len(),
                "{} {place:?} {black}",
                b.label
            );
        }
    }
}
