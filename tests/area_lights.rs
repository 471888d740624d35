//! The reflection equation by Monte Carlo: area lights converge to the analytic irradiance.

mod common;

use common::*;
use glam::{DVec3, Vec3};
use whitted::accel::BackendKind;
use whitted::scene::{AreaLightMode, Mesh, Scene};

/// Irradiance at `p` (normal `n`) from a uniform Lambertian polygon of radiance `le`: Lambert's
/// formula, E = L/2 · |Σ_i θ_i (n · ĝ_i)|, with θ_i the angle edge i subtends at `p` and ĝ_i
/// the unit normal of the plane through `p` and that edge. Exact, in f64.
fn polygon_irradiance(p: DVec3, n: DVec3, poly: &[DVec3], le: f64) -> f64 {
    let mut sum = 0.0;
    for i in 0..poly.len() {
        let a = (poly[i] - p).normalize();
        let b = (poly[(i + 1) % poly.len()] - p).normalize();
        let theta = a.dot(b).clamp(-1.0, 1.0).acos();
        sum += theta * n.dot(a.cross(b).normalize());
    }
    0.5 * le * sum.abs()
}

/// A square emitter of side 1 at height 1 above a Lambertian floor, facing down; a camera
/// looking at the floor below it from the side.
fn square_light_scene(samples: u32) -> (Scene, [Vec3; 4]) {
    let mut floor = material("floor");
    floor.kd = 1.0;
    floor.diffuse_color = Vec3::splat(0.5 / std::f32::consts::PI); // albedo 0.5
    let mut lamp = material("lamp");
    lamp.emission = Vec3::splat(3.0);
    let corners = [
        Vec3::new(-0.5, -0.5, 1.0),
        Vec3::new(0.5, -0.5, 1.0),
        Vec3::new(0.5, 0.5, 1.0),
        Vec3::new(-0.5, 0.5, 1.0),
    ];
    let light = Mesh {
        uvs: None,
        name: "lamp".into(),
        positions: corners.to_vec(),
        normals: None,
        // Facing down (-z).
        triangles: vec![[0, 2, 1], [0, 3, 2]],
        material: 1,
    };
    let mut s = scene(
        camera(
            Vec3::new(2.5, -2.0, 0.6),
            Vec3::new(0.2, 0.1, 0.0),
            Vec3::Z,
            8.0,
            16,
            16,
        ),
        vec![],
        vec![floor, lamp],
        vec![
            quad("floor", Vec3::ZERO, Vec3::X * 4.0, Vec3::Y * 4.0, 0),
            light,
        ],
    );
    s.render.area_lights = AreaLightMode::Sampled;
    s.render.area_light_samples = samples;
    s.render.max_depth = 0;
    (s, corners)
}

/// Mean relative error over the 256 pixels and the mean ratio to the analytic radiance.
fn errors(samples: u32, seed: u64) -> (f64, f64) {
    let (mut s, corners) = square_light_scene(samples);
    s.render.seed = seed;
    let out = render_with(&s, BackendKind::Embree);
    assert_eq!(
        out.counts.area_shadow,
        256 * samples as u64,
        "one shadow ray per area sample"
    );
    let poly: Vec<DVec3> = corners.iter().map(|c| c.as_dvec3()).collect();
    let frame = s.camera.frame().unwrap();
    let (mut rel, mut ratio) = (0.0, 0.0);
    for y in 0..16 {
        for x in 0..16 {
            let r = frame.ray(x as f32 + 0.5, y as f32 + 0.5);
            let p = r.at(-r.origin.z / r.dir.z).as_dvec3();
            let want = 0.5 / std::f64::consts::PI * polygon_irradiance(p, DVec3::Z, &poly, 3.0);
            let got = out.film.get(x, y).x as f64;
            rel += ((got - want) / want).abs();
            ratio += got / want;
        }
    }
    (rel / 256.0, ratio / 256.0)
}

#[test]
fn monte_carlo_area_light_converges_to_the_analytic_irradiance() {
    let counts = [1u32, 4, 16, 64, 256, 1024];
    let errs: Vec<(f64, f64)> = counts.iter().map(|&n| errors(n, 1)).collect();
    for ((n, (rel, ratio)), k) in counts.iter().zip(&errs).zip(0..) {
        eprintln!("{n:>5} samples: mean relative error {rel:.5}, mean ratio {ratio:.5}");
        if k > 0 {
            // The error falls with the sample count; with √N × √N jittered strata it falls
            // faster than 1/√N (measured: 0.35, 0.11, 0.034, 0.0091, 0.0023, 0.0006).
            assert!(
                *rel < errs[k - 1].0,
                "{n} samples: {rel} not below {}",
                errs[k - 1].0
            );
        }
    }
    // At 1024 stratified samples per point the estimate is within 0.2% (measured 0.06%).
    assert!(errs[5].0 < 2e-3, "{:?}", errs[5]);
    // Unbiased: at 16 samples per point the per-point error is ~3%, and the mean over 256
    // points averages it down by ~16: within 1% (measured 0.17%).
    assert!((errs[2].1 - 1.0).abs() < 1e-2, "{:?}", errs[2]);
}

/// Far from a small emitter, its Monte Carlo estimate and its point approximation agree,
/// and the approximation is the emitter's far field: intensity L_e·A·|cos θ_l| about the
/// emitter's normal (emitters are two-sided), not an isotropic L_e·A. Checked under a 1×1
/// light 10 units up (straight below it, and 8 to the side, where cos θ_l = 0.78), and under
/// the same light turned on edge (cos θ_l = 0.62 at the side point).
#[test]
fn point_approximation_is_the_far_field_of_the_emitter() {
    for (on_edge, side) in [(false, 0.0f32), (false, 8.0), (true, 8.0)] {
        let (mut s, _) = square_light_scene(64);
        // A floor out to x = ±12, past the side point.
        s.meshes[0] = quad("floor", Vec3::ZERO, Vec3::X * 12.0, Vec3::Y * 12.0, 0);
        for q in &mut s.meshes[1].positions {
            *q = if on_edge {
                Vec3::new(0.0, q.y, 10.0 + q.x)
            } else {
                Vec3::new(q.x, q.y, 10.0)
            };
        }
        let target = Vec3::new(side, 0.0, 0.0);
        s.camera = camera(
            target + Vec3::new(0.0, -1.0, 0.5),
            target,
            Vec3::Z,
            1.0,
            4,
            4,
        );
        let sampled = render_with(&s, BackendKind::Embree);
        s.render.area_lights = AreaLightMode::Point;
        let point = render_with(&s, BackendKind::Embree);
        assert_eq!(
            point.counts.area_shadow, 16,
            "one shadow ray per pixel to the centroid"
        );
        let frame = s.camera.frame().unwrap();
        let normal = if on_edge { DVec3::X } else { DVec3::Z };
        let centroid = DVec3::new(0.0, 0.0, 10.0);
        for y in 0..4 {
            for x in 0..4 {
                let r = frame.ray(x as f32 + 0.5, y as f32 + 0.5);
                let p = r.at(-r.origin.z / r.dir.z).as_dvec3();
                let to = centroid - p;
                let (d2, l) = (to.length_squared(), to.normalize());
                // ρ/π · I(θ_l) · cos θ_r / d², with ρ = 0.5, L_e = 3 and A = 1.
                let isotropic = 0.5 / std::f64::consts::PI * 3.0 * l.z / d2;
                let lobe = isotropic * normal.dot(l).abs();
                let (got, mc) = (
                    point.film.get(x, y).x as f64,
                    sampled.film.get(x, y).x as f64,
                );
                assert!((got - lobe).abs() < 1e-4 * lobe, "{got} vs the lobe {lobe}");
                assert!((mc - got).abs() < 0.01 * got, "sampled {mc} vs point {got}");
                if side > 0.0 {
                    // Where the test can tell: an isotropic light would be 28% or 60% off.
                    assert!((isotropic - mc).abs() > 0.2 * mc, "{isotropic} vs {mc}");
                }
            }
        }
        // Two-sided: the emitter's winding does not change the point light at all, nor the
        // sampled estimate beyond its noise (the samples land elsewhere on the emitter;
        // measured 0.15% apart at 64 samples).
        for t in &mut s.meshes[1].triangles {
            t.swap(1, 2);
        }
        assert_eq!(render_with(&s, BackendKind::Embree).film, point.film);
        s.render.area_lights = AreaLightMode::Sampled;
        let flipped = render_with(&s, BackendKind::Embree);
        for (a, b) in flipped.film.rgb.iter().zip(&sampled.film.rgb) {
            assert!((a.x - b.x).abs() < 5e-3 * b.x, "{a} vs {b}");
        }
    }
}

#[test]
fn emitters_light_nothing_when_area_lights_are_off_and_f64_matches_f32() {
    let (mut s, _) = square_light_scene(16);
    s.render.area_lights = AreaLightMode::Off;
    let off = render_with(&s, BackendKind::Embree);
    assert_eq!(off.counts.area_shadow, 0);
    assert!(off.film.rgb.iter().all(|c| *c == Vec3::ZERO));
    s.render.area_lights = AreaLightMode::Sampled;
    let single = render_with(&s, BackendKind::Embree);
    s.render.precision = whitted::scene::Precision::F64;
    let double = render_with(&s, BackendKind::Embree);
    // Same samples, same rays; only the shading arithmetic differs: 1e-5 relative.
    for (a, b) in single.film.rgb.iter().zip(&double.film.rgb) {
        assert!(
            (*a - *b).abs().max_element() <= 1e-5 * b.max_element(),
            "{a} vs {b}"
        );
    }
    assert_ne!(single.film, double.film, "f64 shading must actually run");
}
