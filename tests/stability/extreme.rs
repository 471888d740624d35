//! Case 5: extreme parameters.
//!
//! What goes wrong in a naive tracer: `powf(R·V, n)` with R·V a hair below zero and a
//! fractional n is NaN, and with n = 0 it is `0^0`; shininess 1e6 underflows; attenuation
//! `1/(c1 + c2 d + c3 d²)` is a division by zero when all c are 0 and overflows as d → 0; a
//! light at the shading point has no direction (`normalize(0)` = NaN); intensities of 1e30
//! times a few factors overflow to Inf, and Inf · 0 is NaN; one NaN or Inf sample poisons the
//! pixel, the tone mapping and every average taken of the film.
//!
//! What whitted does: lobe bases are clamped to [0, 1] before `powf`; all-zero attenuation is
//! rejected when the scene is loaded or validated, with an error that names the key; a light
//! at zero distance is skipped; every contribution is saturated at 1e30 before it reaches
//! the film (and counted).
//!
//! What the tests assert (the renders at the origin and translated by 1e0..1e5, the
//! light-at-a-vertex case also scaled by 1e0..1e6): the specular lobe is finite and in [0,
//! 1] for n = 0, 1e-3, 2.5, 1e6 and bases around 0 (where the naive `powf` is NaN); renders
//! with those exponents match the analytic value; attenuation (1, 1, 1) follows the
//! analytic value as d → 0 and inverse-square attenuation saturates instead of overflowing;
//! c1 = c2 = c3 = 0 is a clear error at load and in `Scene::validate`, and a scene that
//! skips validation still renders a finite film; a light exactly at the shading point, or
//! at a vertex, gives a finite film; intensities 1e-30 and 1e30 scale the image exactly
//! linearly, and 3e38 saturates without any Inf or NaN in the film.

use crate::common::{camera, material, point_light, quad, scene};
use crate::support::*;
use glam::Vec3;
use whitted::mesh::procedural::icosphere;
use whitted::scene::{Attenuation, Precision, Scene, ShadingModel};
use whitted::shading::specular_lobe;

/// The lobe `(R·V)^n` / `(N·H)^n` for extreme exponents and bases at and around 0 is finite
/// and in [0, 1]; the naive `powf` of the same bases is NaN.
#[test]
fn specular_lobe_is_finite_for_extreme_exponents_and_negative_bases() {
    let n = Vec3::Z;
    let l = Vec3::new(1.0, 0.0, 1.0).normalize();
    // Views whose R·V is slightly negative, zero, slightly positive and 1 (R = (-1, 0, 1)/√2).
    let r = Vec3::new(-1.0, 0.0, 1.0).normalize();
    let perp = Vec3::new(1.0, 0.0, 1.0).normalize(); // R·perp = 0
    let views: Vec<Vec3> = [-1e-3f32, -1e-7, 0.0, 1e-7, 1e-3, 0.5]
        .iter()
        .map(|&c| (perp * (1.0 - c * c).sqrt() + r * c).normalize())
        .chain([r])
        .collect();
    let mut naive_nan = 0;
    for shininess in [0.0f32, 1e-3, 0.5, 2.5, 1.0, 1e6] {
        for &v in &views {
            for model in [ShadingModel::Phong, ShadingModel::Blinn] {
                let x = specular_lobe(model, n, l, v, n.dot(l), shininess);
                assert!(
                    x.is_finite() && (0.0..=1.0).contains(&x),
                    "{model:?} n={shininess} v={v}: {x}"
                );
                if shininess == 0.0 {
                    // (R·V)^0 = 1 everywhere, as powf(0, 0) = 1: a constant lobe.
                    assert_eq!(x, 1.0);
                }
            }
            let rv = (2.0 * n.dot(l) * n - l).dot(v);
            if rv.powf(shininess).is_nan() {
                naive_nan += 1;
            }
        }
    }
    // Fractional exponents of the negative bases: NaN for the naive power.
    assert!(naive_nan >= 6, "{naive_nan}");
    report(
        "5 lobe",
        "(R·V)^n, n in {0..1e6}",
        "(shading)",
        1.0,
        0,
        6 * views.len() * 2,
        &format!("naive powf NaN {naive_nan}"),
    );
}

/// A Phong-only plane (k_s = 1, k_d = 0) under an inverse-square light, rendered with
/// shininess 0, 1e-3, 2.5 and 1e6 on every backend: every pixel equals the analytic
/// `I (R·V)^n / d²` at its hit (clamped base), and is finite.
#[test]
fn extreme_shininess_renders_the_analytic_lobe() {
    for (place, shininess) in unit_places().flat_map(|p| [0.0f32, 1e-3, 2.5, 1e6].map(|n| (p, n))) {
        let at = place.shift;
        let light = Vec3::new(-1.0, 0.3, 2.0) + at;
        let mut m = material("shiny");
        m.ks = 1.0;
        m.shininess = shininess;
        let sc = scene(
            camera(Vec3::new(1.5, -0.2, 2.0) + at, at, Vec3::Z, 70.0, 33, 33),
            vec![point_light(light, 4.0, Attenuation::INVERSE_SQUARE)],
            vec![m],
            vec![quad("floor", at, Vec3::X * 20.0, Vec3::Y * 20.0, 0)],
        );
        let rays = pixel_rays(&sc);
        let mesh = &sc.meshes[0];
        for b in backends() {
            let accel = b.build(&sc.geometries());
            let out = crate::common::render_on_every_isa(&sc, accel.as_ref(), &Default::default())
                .unwrap();
            assert_film_sane(&out, b.label);
            assert_eq!(out.counts.nonfinite, 0);
            let mut hits = vec![None; rays.len()];
            accel.intersect_batch(&rays, &mut hits, whitted::Coherence::Coherent);
            let mut bad = 0;
            for (i, (r, h)) in rays.iter().zip(&hits).enumerate() {
                let Some(h) = h else { continue };
                // In f64 at the hit the backend reported: the mirror of L, the clamped lobe.
                // Translated far out, L = light − p is still exact in f32 (the two are within
                // a factor of 2 of each other); at O(1) magnitudes (the origin, a translation
                // of 1e0) it rounds once, far below the tolerance. So the same tolerance holds.
                let p = hit_point(&mesh.positions, &mesh.triangles, h).as_dvec3();
                let lv = light.as_dvec3() - p;
                let d2 = lv.length_squared();
                let l = lv.normalize();
                let refl = glam::DVec3::new(-l.x, -l.y, l.z);
                let base = refl.dot(-r.dir.as_dvec3().normalize()).clamp(0.0, 1.0);
                let want = 4.0 * base.powf(shininess as f64) / d2;
                let got = out.film.rgb[i].x as f64;
                // The integrator's f32 R·V is off by up to about 4 ulps of 1 (5e-7): the
                // lobe then moves by n·5e-7/base relative; plus 1e-5 for the other f32
                // factors. Within 1e-6 of R·V = 0 the base may round to either side (0^n or
                // a step for tiny n): there only the bound [0, I/d²] is checked.
                let ok = if base < 1e-6 {
                    (0.0..=4.0 / d2 * (1.0 + 1e-5)).contains(&got)
                } else {
                    let rel = 1e-5 + shininess as f64 * 5e-7 / base;
                    (got - want).abs() <= rel * want + 1e-37
                };
                if !ok {
                    bad += 1;
                    eprintln!(
                        "  {} n={shininess}{} px {i}: {got:e} vs {want:e} (R·V {base})",
                        b.label, place.how
                    );
                }
            }
            report(
                "5 shininess",
                &format!("Phong plane, n = {shininess:e}{}", place.how),
                b.label,
                place.magnitude,
                bad,
                rays.len(),
                "pixels off the analytic lobe",
            );
            assert_eq!(bad, 0, "{} n={shininess} {place:?}", b.label);
        }
    }
}

/// A Lambertian plane and a light lowered onto it along the normal from d = 0.1 to d = 1e-30
/// (where it rounds onto the surface point) and to d = 0 exactly.
fn light_on_surface_scene(d: f32, att: Attenuation, precision: Precision, at: Vec3) -> Scene {
    let mut m = material("matte");
    m.kd = 1.0;
    let target = Vec3::new(0.25, 0.5, 0.0) + at;
    let mut sc = scene(
        camera(
            target + Vec3::new(0.0, -1.0, 1.0),
            target,
            Vec3::Z,
            1e-3,
            1,
            1,
        ),
        vec![point_light(target + Vec3::Z * d, 2.0, att)],
        vec![m],
        vec![quad("floor", at, Vec3::X * 4.0, Vec3::Y * 4.0, 0)],
    );
    sc.render.precision = precision;
    sc
}

/// Attenuation (1, 1, 1): as the light approaches the surface along the normal the radiance
/// `k_d I N·L / (1 + d + d²)` rises continuously to `k_d I`, and stays the analytic value
/// (taken at the point the integrator shades) down to d = 1e-30, where the light is far
/// within the shading point's rounding; a light exactly at the point has no direction and
/// contributes nothing, instead of NaN. Inverse-square without clamping grows
/// as 1/d²: whatever it reaches, the film stays finite (contributions above 1e30 are
/// saturated and counted); with the lecture's clamp `min(f_att, 1)` nothing saturates. At the
/// origin and translated up to 1e5 (where the light's f32 height above the plane moves in
/// steps of 0.008, and the analytic value is taken for the light where f32 puts it).
#[test]
fn attenuation_as_the_light_reaches_the_surface() {
    let smooth = Attenuation {
        constant: 1.0,
        linear: 1.0,
        quadratic: 1.0,
        clamp: false,
    };
    let clamped = Attenuation {
        clamp: true,
        ..Attenuation::INVERSE_SQUARE
    };
    let ds: Vec<f32> = (1..=30).map(|k| 10f32.powi(-k)).chain([0.0]).collect();
    for place in unit_places() {
        let at = place.shift;
        for (precision, b) in PRECISIONS.iter().flat_map(|p| backends().map(|b| (*p, b))) {
            // The plane does not move with the light: one structure, and the point the
            // pixel's ray hits, as the integrator reconstructs it.
            let first = light_on_surface_scene(1.0, smooth, precision, at);
            let accel = b.build(&first.geometries());
            let hit = accel
                .intersect(&pixel_rays(&first)[0])
                .expect("the pixel's ray hits the plane");
            let mesh = &first.meshes[0];
            // In f32, or (the f64 path) in f64 from the same f32 barycentrics.
            let p = match precision {
                Precision::F32 => hit_point(&mesh.positions, &mesh.triangles, &hit).as_dvec3(),
                Precision::F64 => {
                    let v = mesh.triangles[hit.prim_id as usize]
                        .map(|i| mesh.positions[i as usize].as_dvec3());
                    let b = [1.0 - hit.u - hit.v, hit.u, hit.v].map(f64::from);
                    v[0] * b[0] + v[1] * b[1] + v[2] * b[2]
                }
            };
            let render = |sc: &Scene| {
                let out = crate::common::render_on_every_isa(
                    sc,
                    accel.as_ref(),
                    &whitted::render::RenderOptions::default(),
                )
                .unwrap();
                assert_film_sane(&out, b.label);
                out
            };
            let mut failures = 0;
            let mut saturated = 0;
            for &d in &ds {
                // (1, 1, 1): the analytic value while the light is distinct from the point.
                let sc = light_on_surface_scene(d, smooth, precision, at);
                let got = render(&sc).film.rgb[0].x as f64;
                let l = sc.lights[0].position.as_dvec3() - p;
                let dd = l.length();
                // Below the point (by its rounding) is unlit.
                let want = 2.0 * (l.z / dd).max(0.0) / (1.0 + dd + dd * dd);
                // At the point the integrator shades, L = light − p is exact in f32 (the two
                // are within a factor of 2 of each other, or p is 0), and what is left is the
                // f32 normalisation (L scaled by its largest component first, so that even a
                // subnormal |L|² normalises) and the attenuation: 1e-5 relative, and exactly 0
                // for a light below the point. A light exactly at the point: anything in
                // [0, k_d I] is right, NaN is not.
                let ok = if dd > 0.0 {
                    (got - want).abs() <= 1e-5 * want
                } else {
                    (0.0..=2.0 * (1.0 + 1e-6)).contains(&got)
                };
                if !ok {
                    failures += 1;
                    eprintln!(
                        "  {} (1,1,1) d={d:e}{}: {got} vs {want}",
                        b.label, place.how
                    );
                }
                // Inverse square unclamped: saturates, never Inf or NaN.
                let out = render(&light_on_surface_scene(
                    d,
                    Attenuation::INVERSE_SQUARE,
                    precision,
                    at,
                ));
                saturated += out.counts.nonfinite;
                // Clamped: at most I k_d (to a few ulps), nothing saturated. This needs L to
                // be unit length for a light 1e-22 above the point, where |L|² is subnormal:
                // the integrator scales L by its largest component first (before, N·L came
                // out 2% above 1 there).
                let out = render(&light_on_surface_scene(d, clamped, precision, at));
                assert_eq!(out.counts.nonfinite, 0);
                assert!(
                    out.film.rgb[0].x <= 2.0 * (1.0 + 1e-6),
                    "d={d:e}{}: {}",
                    place.how,
                    out.film.rgb[0].x
                );
            }
            report(
                "5 attenuation d→0",
                &format!("(1,1,1), 1/d², clamped, {precision:?}{}", place.how),
                b.label,
                place.magnitude,
                failures,
                ds.len(),
                &format!("off analytic; 1/d² contributions saturated at 1e30: {saturated}"),
            );
            assert_eq!(failures, 0, "{} {place:?}", b.label);
        }
    }
}

/// A light so far away that |L|² overflows f32 (1e20, 1e30) still lights the surface:
/// `k_d I N·L` without attenuation (before, the light was skipped as if at the point).
#[test]
fn a_light_far_away_still_lights_the_surface() {
    for (place, far, precision) in unit_places().flat_map(|place| {
        [1e20f32, 1e30]
            .into_iter()
            .flat_map(move |f| PRECISIONS.map(|p| (place, f, p)))
    }) {
        let mut sc = light_on_surface_scene(1.0, Attenuation::default(), precision, place.shift);
        let target = Vec3::new(0.25, 0.5, 0.0) + place.shift;
        sc.lights[0].position = target + Vec3::new(0.6, 0.0, 0.8) * far;
        for b in backends() {
            let out = render_on(&sc, &b);
            assert_film_sane(&out, b.label);
            let got = out.film.rgb[0].x;
            // k_d I N·L = 1 · 2 · 0.8, to f32 rounding of O(1) factors.
            report(
                "5 far light",
                &format!("light {far:e} away, {precision:?}{}", place.how),
                b.label,
                place.magnitude,
                usize::from((got - 1.6).abs() > 1e-5),
                1,
                &format!("radiance {got}"),
            );
            assert!(
                (got - 1.6).abs() <= 1e-5,
                "{} at {far:e}, {place:?}: {got}",
                b.label
            );
        }
    }
}

/// c1 = c2 = c3 = 0 is rejected at load with the key and the reason, and by
/// `Scene::validate`; a scene built in code that skips validation still renders finite.
#[test]
fn all_zero_attenuation_is_a_clear_error_not_a_division_by_zero() {
    let text = r#"
[camera]
position = [0, 0, 3]
look_at = [0, 0, 0]

[[lights]]
position = [0, 1, 2]
intensity = 1
attenuation = { constant = 0, linear = 0, quadratic = 0 }
"#;
    let err = whitted::scene::load_str(text, std::path::Path::new("."), "zero.toml")
        .expect_err("all-zero attenuation must not load")
        .to_string();
    for want in ["zero.toml", "attenuation", "divide by zero"] {
        assert!(err.contains(want), "{err:?} lacks {want:?}");
    }
    let zero = Attenuation {
        constant: 0.0,
        linear: 0.0,
        quadratic: 0.0,
        clamp: false,
    };
    let mut m = material("matte");
    m.kd = 1.0;
    let sc = scene(
        camera(Vec3::new(0.0, -2.0, 2.0), Vec3::ZERO, Vec3::Z, 60.0, 16, 16),
        vec![point_light(Vec3::new(0.0, 0.0, 1.0), 1.0, zero)],
        vec![m],
        vec![quad("floor", Vec3::ZERO, Vec3::X * 4.0, Vec3::Y * 4.0, 0)],
    );
    let err = sc.validate().expect_err("validate rejects it").to_string();
    assert!(err.contains("divide by zero"), "{err}");
    for b in backends() {
        let out = render_on(&sc, &b);
        assert_film_sane(&out, b.label);
    }
}

/// A light exactly at a vertex the camera sees, and exactly on the plane at the point the
/// centre pixel hits: every pixel finite and non-negative, nothing NaN.
#[test]
fn light_at_the_shading_point_gives_a_finite_film() {
    for place in places() {
        let (s, at) = (place.scale, place.shift);
        for ((what, light), precision) in [
            ("at vertex (0,0,0)", Vec3::ZERO),
            ("1e-30 above vertex (0,0,0)", Vec3::new(0.0, 0.0, 1e-30)),
            ("at vertex (s,0,0)", Vec3::new(s, 0.0, 0.0)),
        ]
        .into_iter()
        .flat_map(|l| PRECISIONS.map(|p| (l, p)))
        {
            let mut m = material("matte");
            m.kd = 1.0;
            m.ks = 1.0;
            m.shininess = 2.5;
            // A grid(2) over [-s, s]²: (0, 0) and (s, 0) are vertices; the centre pixel of the
            // odd image looks at (0, 0).
            let mut sc = scene(
                camera(Vec3::new(0.0, -s, s) + at, at, Vec3::Z, 90.0, 33, 33),
                vec![point_light(light + at, s * s, Attenuation::INVERSE_SQUARE)],
                vec![m],
                vec![scene_mesh(
                    "floor",
                    &whitted::mesh::procedural::grid(2).transformed(s, at),
                    0,
                )],
            );
            sc.render.precision = precision;
            for b in backends() {
                let out = render_on(&sc, &b);
                assert_film_sane(&out, b.label);
                report(
                    "5 light at point",
                    &format!("{what}, {precision:?}{}", place.how),
                    b.label,
                    place.magnitude,
                    0,
                    out.film.rgb.len(),
                    &format!(
                        "non-finite pixels; saturated contributions {}",
                        out.counts.nonfinite
                    ),
                );
            }
        }
    }
}

/// A sphere with Phong, a mirror and a glass sphere over a floor, ambient and two lights.
fn lit_scene(intensity: f32, at: Vec3) -> Scene {
    let mut floor = material("floor");
    floor.kd = 0.8;
    floor.ka = 0.2;
    let mut shiny = material("shiny");
    shiny.kd = 0.5;
    shiny.ks = 0.5;
    shiny.shininess = 30.0;
    shiny.kr = 0.3;
    let mut glass = material("glass");
    glass.kt = 0.9;
    glass.kr = 0.1;
    glass.ior = 1.5;
    let sphere = |r: f32, c: Vec3, mat: u32| {
        let m = icosphere(2).transformed(r, c);
        scene_mesh("sphere", &m, mat)
    };
    let mut sc = scene(
        camera(
            Vec3::new(0.0, -4.0, 2.0) + at,
            Vec3::new(0.0, 0.0, 0.6) + at,
            Vec3::Z,
            50.0,
            40,
            30,
        ),
        vec![
            point_light(
                Vec3::new(2.0, -2.0, 4.0) + at,
                intensity,
                Attenuation::INVERSE_SQUARE,
            ),
            point_light(
                Vec3::new(-3.0, -1.0, 3.0) + at,
                intensity,
                Attenuation::default(),
            ),
        ],
        vec![floor, shiny, glass],
        vec![
            quad("floor", at, Vec3::X * 6.0, Vec3::Y * 6.0, 0),
            sphere(0.7, Vec3::new(-0.8, 0.0, 0.7) + at, 1),
            sphere(0.6, Vec3::new(0.8, -0.3, 0.6) + at, 2),
        ],
    );
    sc.ambient = Vec3::splat(intensity * 0.1);
    sc
}

/// Intensities 1e-30 and 1e30 scale the image exactly linearly (no underflow, no overflow,
/// nothing saturated); 3e38 (near f32::MAX) saturates, and the film has no Inf or NaN. At the
/// origin and translated.
#[test]
fn huge_and_tiny_intensities_stay_finite_and_linear() {
    for (place, b) in unit_places().flat_map(|p| backends().map(|b| (p, b))) {
        let at = place.shift;
        let base = render_on(&lit_scene(1.0, at), &b);
        assert_film_sane(&base, b.label);
        let max = base
            .film
            .rgb
            .iter()
            .fold(0.0f32, |m, c| m.max(c.max_element()));
        let mut off = 0;
        for k in [1e-30f32, 1e30] {
            let out = render_on(&lit_scene(k, at), &b);
            assert_film_sane(&out, b.label);
            assert_eq!(out.counts.nonfinite, 0, "{} I={k:e}", b.label);
            for (a, c) in base.film.rgb.iter().zip(&out.film.rgb) {
                // Scaling every input by k scales every product by k: exact up to one rounding
                // per operation (1e-5 relative), for pixels not at the subnormal range after
                // scaling (values above 1e-6 of the image maximum).
                for (x, y) in a.to_array().iter().zip(c.to_array()) {
                    if *x > 1e-6 * max && ((y / k) as f64 - *x as f64).abs() > 1e-5 * *x as f64 {
                        off += 1;
                    }
                }
            }
        }
        let out = render_on(&lit_scene(3e38, at), &b);
        assert_film_sane(&out, b.label);
        assert!(out.counts.nonfinite > 0, "3e38 must saturate");
        // Tone mapping a saturated film works too.
        assert!(out.film.to_srgb8(0.0).contains(&255));
        report(
            "5 intensity",
            &format!("I = 1e-30, 1e30, 3e38{}", place.how),
            b.label,
            place.magnitude,
            off,
            2 * 3 * base.film.rgb.len(),
            &format!(
                "channels off exact scaling; 3e38 saturated {} contributions",
                out.counts.nonfinite
            ),
        );
        assert_eq!(off, 0, "{} {place:?}", b.label);
    }
}
