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
//! What the tests assert, for every backend at 1e0..1e6 on an axis-aligned and a tilted
//! plane: camera rays with N·D from 1e-1 down to 1e-7 hit the plane where brute force does
//! (within the distance the geometry's own rounding allows) and shade to the analytic
//! Lambert value at the hit; a light swept down to the surface plane (elevation 1e-1 to 0,
//! and below) gives finite, non-negative radiance that follows the analytic
//! `k_d I sin φ / R²` within the position uncertainty of f32 coordinates (so it is
//! continuous and monotone, and exactly 0 once the light is clearly below); a light exactly
//! in an exactly representable plane contributes exactly 0; and a whole image over a plane
//! up to its horizon is finite.
//!
//! The Phong lobe `(R·V)^n` of the lecture's model has no N·L factor, so the specular term
//! jumps from `k_s (R·V)^n` to 0 when the light crosses the plane: a property of the model,
//! not a numerical one. The sweep checks the specular term converges to that analytic
//! one-sided limit, with no spike or NaN on the way.

use crate::common::{camera, material, point_light, scene};
use crate::support::*;
use glam::{DVec3, Quat, Vec3};
use whitted::mesh::procedural::grid;
use whitted::scene::{Attenuation, Scene, ShadingModel};

/// 32 ulps of magnitude `s`: the position uncertainty of a point computed from f32
/// coordinates of that magnitude through a handful of operations (vertex rounding, the
/// rotation that places the plane, barycentric reconstruction, the light's own rounding).
fn uncertainty(s: f32) -> f64 {
    32.0 * f32::EPSILON as f64 * s as f64
}

/// A plane (grid(8) of half-size 2 s) through `s·(0.3, 0.5, -0.2)`, axis-aligned or tilted,
/// with its unit normal and a unit tangent, and the target point 0.2 s from its centre.
struct Plane {
    rot: Quat,
    centre: Vec3,
    normal: Vec3,
    tangent: Vec3,
    target: Vec3,
}

impl Plane {
    fn new(s: f32, tilted: bool) -> Self {
        let rot = if tilted { tilt() } else { Quat::IDENTITY };
        let centre = Vec3::new(0.3, 0.5, -0.2) * s;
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
/// they hit. Default Embree misses some rays at N·D = 1e-7 that cross the (watertight)
/// plane inside a triangle; that is counted and bounded.
#[test]
fn grazing_camera_rays_hit_and_shade_correctly() {
    const TARGETS: usize = 16;
    for s in SCALES {
        for tilted in [false, true] {
            let plane = Plane::new(s, tilted);
            // The light above the plane's centre at height s: Lambert radiance near k_d.
            let light = plane.centre + plane.normal * s;
            let mut rng = whitted::mesh::procedural::SplitMix64(5);
            let mut shots = Vec::new();
            for k in 1..=7 {
                let nd = 10f32.powi(-k);
                for _ in 0..TARGETS {
                    let (a, r) = (std::f32::consts::TAU * rng.next_f32(), s * rng.next_f32());
                    let target = plane.centre + plane.rot * Vec3::new(a.cos(), a.sin(), 0.0) * r;
                    let a = std::f32::consts::TAU * rng.next_f32();
                    let tangent = plane.rot * Vec3::new(a.cos(), a.sin(), 0.0);
                    let back = tangent * (1.0 - nd * nd).sqrt() + plane.normal * nd;
                    shots.push((k, target, target + back * s));
                }
            }
            let mut sc = plane.scene(s, shots[0].2, light, 1.0, 0.0);
            let brute = backends()[4].build(&sc.geometries());
            let mut worst = 0.0f64;
            for b in backends() {
                let accel = b.build(&sc.geometries());
                let mut failures = [0usize; 8];
                let mut from_below = 0;
                for &(k, target, eye) in &shots {
                    sc.camera.position = eye;
                    sc.camera.look_at = target;
                    let out = crate::common::render_on_every_isa(
                        &sc,
                        accel.as_ref(),
                        &whitted::render::RenderOptions::default(),
                    )
                    .unwrap();
                    assert_film_sane(&out, b.label);
                    let ray = pixel_rays(&sc)[0];
                    // The hit as the renderer got it: through the batched (packet) query, which
                    // for Embree is a different code path from single rays.
                    let mut got = [None];
                    accel.intersect_batch(&[ray], &mut got, whitted::Coherence::Coherent);
                    let (got, want) = (got[0], brute.intersect(&ray));
                    let mesh = &sc.meshes[0];
                    // The actual grazing angle of the f32 ray, and how far along the ray a
                    // height error of `uncertainty(s)` moves its hit.
                    let dir = ray.dir.as_dvec3().normalize();
                    let actual_nd = dir.dot(plane.normal.as_dvec3()).abs().max(1e-12);
                    let along = uncertainty(s) / actual_nd;
                    match (got, want) {
                        (Some(g), Some(w)) => {
                            let dt = ((g.t - w.t) as f64 * ray.dir.as_dvec3().length()).abs();
                            worst = worst.max(dt / along);
                            if dt > along && b.watertight() {
                                failures[k as usize] += 1;
                                eprintln!(
                                    "  {} s={s:e} tilted={tilted} N·D=1e-{k}: t {} vs brute {} (|Δ| {dt:e} > {along:e})",
                                    b.label, g.t, w.t
                                );
                            } else if dt > along {
                                failures[k as usize] += 1;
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
                                from_below += 1;
                            }
                            let want_l = (s as f64 * s as f64 * cos / l.length_squared()).max(0.0);
                            let got_l = out.film.rgb[0].x as f64;
                            // f32 shading of O(1) quantities at the same point: 1e-4 relative.
                            assert!(
                                (got_l - want_l).abs() <= 1e-4 * want_l,
                                "{} s={s:e} tilted={tilted} N·D=1e-{k}: {got_l} vs {want_l}",
                                b.label
                            );
                        }
                        (None, None) => {}
                        // The target is at least s inside the plane's edge and the eye at most
                        // 2 s from the centre, so brute force always hits; a miss is a leak
                        // through the plane (and a hit where brute force misses, a phantom).
                        (g, w) => {
                            if b.watertight() {
                                eprintln!(
                                    "  {} s={s:e} tilted={tilted} N·D=1e-{k}: hit {g:?} vs brute {w:?}",
                                    b.label
                                );
                            }
                            failures[k as usize] += 1;
                        }
                    }
                }
                let total: usize = failures.iter().sum();
                report(
                    "3 grazing view",
                    if tilted { "tilted plane, N·D→1e-7" } else { "z=const plane, N·D→1e-7" },
                    b.label,
                    s,
                    total,
                    shots.len(),
                    &format!(
                        "off brute force; by N·D = 1e-1..1e-7: {:?}; hits seen from below {from_below}",
                        &failures[1..]
                    ),
                );
                if b.watertight() {
                    assert_eq!(total, 0, "{} s={s:e} tilted={tilted}", b.label);
                } else {
                    // Embree: only the steepest grazing angle may fail, and at most half of its
                    // rays (measured worst: 4 of 16, docs/stability.md).
                    assert!(
                        failures[..7].iter().sum::<usize>() == 0 && failures[7] <= TARGETS / 2,
                        "{} s={s:e} tilted={tilted}: {failures:?}",
                        b.label
                    );
                }
            }
            assert!(worst <= 1.0, "{worst}");
        }
    }
}

/// The analytic radiance of the plane point `p` seen from `eye`, lit from `light`, with the
/// lecture's Phong model (k_d = 1, k_s = 0.5, n = 8, I = s², inverse square), in f64.
fn phong_f64(p: DVec3, n: DVec3, eye: DVec3, light: DVec3, s: f64) -> (f64, f64) {
    let l = light - p;
    let d2 = l.length_squared();
    let l = l.normalize();
    let v = (eye - p).normalize();
    let ndl = n.dot(l);
    if ndl <= 0.0 {
        return (0.0, 0.0);
    }
    let r = 2.0 * ndl * n - l;
    let lobe = r.dot(v).clamp(0.0, 1.0).powf(8.0);
    (s * s * ndl / d2, s * s * 0.5 * lobe / d2)
}

/// A light lowered to the surface plane: radiance stays finite, non-negative, follows the
/// analytic value within the f32 position uncertainty (so no jump and no spike), is
/// monotone, and is exactly 0 once the light is clearly below the plane.
#[test]
fn light_sweeping_down_to_the_surface_plane_gives_continuous_radiance() {
    // Elevations φ from 0.1 rad down to 1e-7, exactly 0, and below the plane.
    let mut phis: Vec<f64> = (2..=14).map(|k| 10f64.powf(-(k as f64) / 2.0)).collect();
    phis.extend([0.0, -1e-7, -1e-3, -0.1]);
    for s in SCALES {
        for tilted in [false, true] {
            let plane = Plane::new(s, tilted);
            let (n, t) = (plane.normal.as_dvec3(), plane.tangent.as_dvec3());
            // Viewed from 45° on the far side, so that the Phong lobe sees the light's mirror.
            let eye = plane.target - (plane.tangent - plane.normal) * s;
            let l0 = 1.0; // k_d I / R² at normal incidence, R = s
                          // Position uncertainty over the light distance, times the largest derivative of
                          // the model with respect to direction (k_d + k_s n = 5).
            let tol_abs = 5.0 * l0 * uncertainty(s) / s as f64 * 4.0;
            for b in backends() {
                let mut failures = 0;
                let mut prev = f64::INFINITY;
                for &phi in &phis {
                    let dir = t * phi.cos() + n * phi.sin();
                    let light = (plane.target.as_dvec3() + dir * s as f64).as_vec3();
                    let sc = plane.scene(s, eye, light, 1.0, 0.5);
                    let out = render_on(&sc, &b);
                    assert_film_sane(&out, b.label);
                    assert_eq!(out.counts.nonfinite, 0);
                    let got = out.film.rgb[0].x as f64;
                    let (diffuse, specular) = phong_f64(
                        plane.target.as_dvec3(),
                        n,
                        eye.as_dvec3(),
                        light.as_dvec3(),
                        s as f64,
                    );
                    let want = diffuse + specular;
                    // Relative 1e-4 for f32 shading, plus the absolute position uncertainty;
                    // near φ = 0 the specular term may be on either side of its jump.
                    let near_terminator = phi.abs() * (s as f64) <= 4.0 * uncertainty(s);
                    let ok = if near_terminator {
                        got <= want.max(specular_limit(&plane, eye, s)) + tol_abs
                    } else {
                        (got - want).abs() <= 1e-4 * want + tol_abs
                    };
                    // Monotone: lowering the light never brightens the point (beyond the
                    // tolerance), since both terms shrink as φ decreases here.
                    let monotone = got <= prev + tol_abs + 1e-4 * prev;
                    if !(ok && monotone) {
                        eprintln!(
                            "  {} s={s:e} tilted={tilted} φ={phi:e}: got {got:e}, analytic {want:e} (diffuse {diffuse:e}), tol {tol_abs:e}, prev {prev:e}",
                            b.label
                        );
                        failures += 1;
                    }
                    if phi < -4.0 * uncertainty(s) / s as f64 {
                        assert_eq!(got, 0.0, "{} φ={phi:e}: light below the plane", b.label);
                    }
                    prev = got;
                }
                report(
                    "3 grazing light",
                    if tilted {
                        "tilted plane, φ→0, below"
                    } else {
                        "z=const plane, φ→0, below"
                    },
                    b.label,
                    s,
                    failures,
                    phis.len(),
                    "radiance off the analytic value / not monotone",
                );
                assert_eq!(failures, 0, "{} s={s:e} tilted={tilted}", b.label);
            }
        }
    }
}

/// The specular term's one-sided limit as the light reaches the plane from above (the
/// lobe value for a light in the plane), plus the diffuse term's limit 0.
fn specular_limit(plane: &Plane, eye: Vec3, s: f32) -> f64 {
    let (n, t) = (plane.normal.as_dvec3(), plane.tangent.as_dvec3());
    let p = plane.target.as_dvec3();
    let light = p + t * s as f64;
    let l = t;
    let v = (eye.as_dvec3() - p).normalize();
    let r = 2.0 * n.dot(l) * n - l;
    let lobe = r.dot(v).clamp(0.0, 1.0).powf(8.0);
    s as f64 * s as f64 * 0.5 * lobe / (light - p).length_squared()
}

/// A light exactly in an exactly representable plane (z = 0, every coordinate exact):
/// N·L is exactly 0 and the light contributes exactly nothing, with Phong and Blinn.
#[test]
fn light_exactly_in_the_surface_plane_contributes_exactly_nothing() {
    for s in SCALES {
        for model in [ShadingModel::Phong, ShadingModel::Blinn] {
            let mut m = material("plane");
            m.kd = 1.0;
            m.ks = 1.0;
            m.shininess = 0.5;
            let mut sc = scene(
                camera(Vec3::new(0.0, -s, s), Vec3::ZERO, Vec3::Z, 60.0, 16, 16),
                vec![point_light(
                    Vec3::new(0.25, 0.5, 0.0) * s,
                    s * s,
                    Attenuation::INVERSE_SQUARE,
                )],
                vec![m],
                vec![scene_mesh(
                    "plane",
                    &grid(4).transformed(4.0 * s, Vec3::ZERO),
                    0,
                )],
            );
            sc.render.model = model;
            for b in backends() {
                let out = render_on(&sc, &b);
                let lit = out.film.rgb.iter().filter(|c| **c != Vec3::ZERO).count();
                report(
                    "3 light in plane",
                    &format!("z=0 plane, {model:?}"),
                    b.label,
                    s,
                    lit,
                    out.film.rgb.len(),
                    "pixels lit by a light exactly in the plane",
                );
                assert_film_sane(&out, b.label);
                assert_eq!(lit, 0, "{} s={s:e} {model:?}", b.label);
            }
        }
    }
}

/// A plane seen up to its horizon (the top rows graze it at N·D → 0): every pixel is
/// finite and non-negative and nothing is saturated.
#[test]
fn image_of_a_plane_up_to_the_horizon_is_finite() {
    for s in SCALES {
        let mut m = material("plane");
        m.kd = 1.0;
        m.ks = 0.5;
        m.shininess = 20.0;
        m.kr = 0.3;
        let mesh = placed(&grid(16), tilt(), 100.0 * s, Vec3::ZERO);
        let up = tilt() * Vec3::Z;
        let fwd = tilt() * Vec3::X;
        let eye = up * 0.01 * s;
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
            assert_eq!(out.counts.nonfinite, 0, "{}", b.label);
            // The horizon is in the picture: some rows hit the plane, some miss it.
            let black = out.film.rgb.iter().filter(|c| **c == Vec3::ZERO).count();
            assert!(
                black > 0 && black < out.film.rgb.len(),
                "{} {black}",
                b.label
            );
        }
    }
}
