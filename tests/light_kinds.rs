//! Spot lights, directional lights and the range window: rendered radiance against the
//! `KHR_lights_punctual` formulas computed here independently in f64, on every backend and
//! in f64 shading; shadows (a far occluder still shadows a directional light); exact shadow
//! ray counts; and the effects analysis turning off a spot light whose cone misses
//! everything.

mod common;
mod scene_support;

use common::*;
use glam::{DVec3, Vec3};
use whitted::accel::BackendKind;
use whitted::integrator::{Effect, Effects};
use whitted::scene::{Attenuation, Light, LightKind, Precision, Scene};

const BACKENDS: [BackendKind; 4] = [
    BackendKind::Embree,
    BackendKind::ObvhsBvh2,
    BackendKind::ObvhsCwbvh,
    BackendKind::Brute,
];

/// Where the ray through pixel `(x, y)`'s centre meets the plane `z = 0`, in f64.
fn floor_point(s: &Scene, x: u32, y: u32) -> Option<DVec3> {
    scene_support::floor_point(s, x, y).map(|p| p.as_dvec3())
}

/// A Lambertian floor z = 0 (k_d O_d = ρ/π with ρ = 0.6, no ambient) seen from above by a
/// camera that sees only floor, lit by `light`.
fn floor_scene(light: Light) -> Scene {
    let mut floor = material("floor");
    floor.kd = 1.0;
    floor.diffuse_color = Vec3::splat(0.6 / std::f32::consts::PI);
    scene(
        camera(
            Vec3::new(0.2, 0.1, 6.0),
            Vec3::new(0.2, 0.1, 0.0),
            Vec3::Y,
            70.0,
            48,
            40,
        ),
        vec![light],
        vec![floor],
        vec![quad("floor", Vec3::ZERO, Vec3::X * 50.0, Vec3::Y * 50.0, 0)],
    )
}

/// k_d O_d of the floor, in f64.
fn albedo(s: &Scene) -> f64 {
    s.materials[0].diffuse_color.x as f64
}

fn spot(position: Vec3, direction: Vec3, inner: f32, outer: f32) -> Light {
    Light {
        name: "spot".into(),
        kind: LightKind::Spot {
            direction: direction.normalize(),
            inner_degrees: inner,
            outer_degrees: outer,
        },
        position,
        intensity: Vec3::splat(20.0),
        attenuation: Attenuation::INVERSE_SQUARE,
        range: None,
        shadows: true,
    }
}

/// The specification's reference implementation of the cone, in f64:
/// `saturate(cd · scale + offset)²` with `scale = 1 / max(0.001, cos θ_i − cos θ_o)` and
/// `offset = −cos θ_o · scale`.
fn spec_cone(cd: f64, inner_degrees: f32, outer_degrees: f32) -> f64 {
    let (ci, co) = (
        (inner_degrees as f64).to_radians().cos(),
        (outer_degrees as f64).to_radians().cos(),
    );
    let scale = 1.0 / (ci - co).max(0.001);
    let offset = -co * scale;
    let a = (cd * scale + offset).clamp(0.0, 1.0);
    a * a
}

/// The specification's range window `max(min(1 − (d/range)⁴, 1), 0)`, in f64.
fn spec_window(d: f64, range: f64) -> f64 {
    (1.0 - (d / range).powi(4)).clamp(0.0, 1.0)
}

/// Which part of a spot light's cone a point is in.
#[derive(Default, Debug)]
struct Regions {
    inside: usize,
    between: usize,
    outside: usize,
}

/// Checks every pixel of `s` (a floor under a spot light, maybe with a range) against the
/// formulas, and that exactly the pixels that receive light traced a shadow ray.
fn check_spot(s: &Scene, out: &whitted::render::RenderOutput, label: &str) -> Regions {
    let l = &s.lights[0];
    let LightKind::Spot {
        direction,
        inner_degrees,
        outer_degrees,
    } = l.kind
    else {
        unreachable!()
    };
    let (lp, axis) = (l.position.as_dvec3(), direction.as_dvec3());
    let (ci, co) = (
        (inner_degrees as f64).to_radians().cos(),
        (outer_degrees as f64).to_radians().cos(),
    );
    let mut regions = Regions::default();
    let mut lit_pixels = 0;
    for y in 0..s.camera.height {
        for x in 0..s.camera.width {
            let p = floor_point(s, x, y).expect("the camera sees only floor");
            let to_light = lp - p;
            let d = to_light.length();
            let cos_surface = to_light.z / d;
            let cd = -to_light.dot(axis) / d;
            let unshaped = albedo(s) * l.intensity.x as f64 * cos_surface / (d * d);
            let window = l.range.map_or(1.0, |r| spec_window(d, r as f64));
            let want = unshaped * spec_cone(cd, inner_degrees, outer_degrees) * window;
            let got = out.film.get(x, y);
            assert!(got.x == got.y && got.y == got.z, "white light, grey floor");
            let got = got.x as f64;
            if got > 0.0 {
                lit_pixels += 1;
            }
            // Cosines near a region boundary are left out of the count, not of the check.
            if cd > ci + 1e-4 {
                regions.inside += 1;
            } else if cd < co - 1e-4 {
                regions.outside += 1;
                assert_eq!(got, 0.0, "{label} pixel ({x},{y}) outside the cone");
                continue;
            } else if cd > co + 1e-4 && cd < ci - 1e-4 {
                regions.between += 1;
            }
            // f32 shading of O(1) values: a few ulps per operation, 1e-5 of the unshaped
            // radiance; the cone factor's slope (2·scale ≈ 12 here) turns the ~1e-7 rounding
            // of the cosine into at most ~2e-6 of it.
            assert!(
                (got - want).abs() <= 2e-5 * unshaped,
                "{label} pixel ({x},{y}): {got} vs {want} (cd {cd})"
            );
        }
    }
    // No occluder: a shadow ray is traced exactly where light arrives.
    assert_eq!(out.counts.shadow[0], lit_pixels, "{label}");
    assert_eq!(out.counts.nonfinite, 0);
    regions
}

#[test]
fn a_spot_light_matches_the_specification_inside_between_and_outside_its_cone() {
    // Tilted, so that the floor sees the whole cone and some of what lies beyond it.
    let s = floor_scene(spot(
        Vec3::new(0.5, -0.3, 2.5),
        Vec3::new(0.2, 0.1, -1.0),
        35.0,
        55.0,
    ));
    for kind in BACKENDS {
        let out = render_with(&s, kind);
        let r = check_spot(&s, &out, &format!("{kind}"));
        assert!(
            r.inside > 100 && r.between > 100 && r.outside > 100,
            "{r:?}"
        );
    }
    let mut f64_scene = s.clone();
    f64_scene.render.precision = Precision::F64;
    let out = render_with(&f64_scene, BackendKind::Embree);
    check_spot(&f64_scene, &out, "f64");
}

#[test]
fn the_range_window_matches_the_specification_and_ends_the_light() {
    // A spot light and a point light, each with a range that ends inside the image.
    let mut l = spot(Vec3::new(0.0, 0.0, 2.0), -Vec3::Z, 30.0, 60.0);
    l.range = Some(3.5);
    let s = floor_scene(l);
    let out = render_with(&s, BackendKind::Embree);
    check_spot(&s, &out, "spot with range");

    let mut p = point_light(Vec3::new(0.3, 0.0, 2.0), 20.0, Attenuation::INVERSE_SQUARE);
    p.range = Some(3.0);
    let s = floor_scene(p);
    for precision in [Precision::F32, Precision::F64] {
        let mut s = s.clone();
        s.render.precision = precision;
        let out = render_with(&s, BackendKind::Embree);
        let l = &s.lights[0];
        let (mut beyond, mut within, mut lit) = (0, 0, 0);
        for y in 0..s.camera.height {
            for x in 0..s.camera.width {
                let p = floor_point(&s, x, y).unwrap();
                let to_light = l.position.as_dvec3() - p;
                let d = to_light.length();
                let unshaped = albedo(&s) * 20.0 * (to_light.z / d) / (d * d);
                let want = unshaped * spec_window(d, 3.0);
                let got = out.film.get(x, y).x as f64;
                lit += (got > 0.0) as u64;
                if d > 3.0 * (1.0 + 1e-5) {
                    beyond += 1;
                    assert_eq!(got, 0.0, "{precision:?} ({x},{y}) beyond the range");
                } else {
                    within += 1;
                    // As for the spot light; the window's slope is at most 4·(d/r)³/r.
                    assert!(
                        (got - want).abs() <= 2e-5 * unshaped,
                        "{precision:?} ({x},{y}): {got} vs {want}"
                    );
                }
            }
        }
        assert!(beyond > 100 && within > 100, "{beyond} {within}");
        assert_eq!(out.counts.shadow[0], lit, "{precision:?}");
    }
}

fn directional(direction: Vec3, irradiance: f32) -> Light {
    Light {
        name: "sun".into(),
        kind: LightKind::Directional {
            direction: direction.normalize(),
        },
        intensity: Vec3::splat(irradiance),
        ..Default::default()
    }
}

#[test]
fn a_directional_light_shades_without_falloff_and_a_far_occluder_shadows_it() {
    let travel = Vec3::new(0.3, -0.2, -1.0).normalize();
    let mut s = floor_scene(directional(travel, 3.0));
    // An occluder square 10^4 above the floor, where the light comes from: its shadow falls
    // around the image's centre. A shadow ray that stopped at t = 1 (a unit direction) or at
    // any finite distance short of it would miss it.
    let towards = -travel.as_dvec3();
    let height = 1e4;
    let centre = DVec3::new(0.2, 0.1, 0.0) + towards * (height / towards.z);
    let half = 1.5;
    let mut black = material("occluder");
    black.kd = 0.0;
    s.materials.push(black);
    s.meshes.push(quad(
        "occluder",
        centre.as_vec3(),
        Vec3::X * half as f32,
        Vec3::Y * half as f32,
        1,
    ));
    let cos = towards.z;
    let want = albedo(&s) * 3.0 * cos;
    for precision in [Precision::F32, Precision::F64] {
        s.render.precision = precision;
        for kind in BACKENDS {
            let out = render_with(&s, kind);
            let (mut shadowed, mut lit) = (0, 0);
            for y in 0..s.camera.height {
                for x in 0..s.camera.width {
                    let p = floor_point(&s, x, y).unwrap();
                    // Where the ray from p towards the light crosses the occluder's plane.
                    let q = p + towards * (centre.z / towards.z);
                    let (dx, dy) = ((q.x - centre.x).abs(), (q.y - centre.y).abs());
                    let got = out.film.get(x, y).x as f64;
                    if dx < half - 0.05 && dy < half - 0.05 {
                        assert_eq!(got, 0.0, "{kind} {precision:?} ({x},{y}) in the shadow");
                        shadowed += 1;
                    } else if dx > half + 0.05 || dy > half + 0.05 {
                        // Constant: no falloff. f32 shading, a few ulps.
                        assert!(
                            (got - want).abs() <= 1e-5 * want,
                            "{kind} {precision:?} ({x},{y}): {got} vs {want}"
                        );
                        lit += 1;
                    }
                }
            }
            assert!(shadowed > 100 && lit > 100, "{shadowed} {lit}");
            // Every floor point faces the light: one shadow ray per pixel.
            let pixels = u64::from(s.camera.width * s.camera.height);
            assert_eq!(out.counts.shadow[0], pixels, "{kind} {precision:?}");
        }
    }
}

#[test]
fn a_spot_light_whose_cone_misses_every_mesh_is_off_and_casts_no_shadow_rays() {
    // Pointing up, away from the floor: its 60° cone meets nothing.
    let up = spot(Vec3::new(0.0, 0.0, 1.0), Vec3::Z, 10.0, 60.0);
    let mut s = floor_scene(up);
    s.ambient = Vec3::splat(0.2);
    s.materials[0].ka = 1.0;
    let fx = Effects::analyse(&s);
    assert!(!fx.is_on(Effect::Shadows(0)));
    assert!(fx
        .report()
        .contains("the cone of light 'spot' misses every mesh"));
    let out = render_with(&s, BackendKind::Embree);
    assert_eq!(out.counts.shadow[0], 0);
    // Turning it off changed nothing: the ungated plan traces its rays and renders the same.
    let accel = whitted::accel::build(s.render.backend, &s.geometries()).unwrap();
    let opts = whitted::render::RenderOptions {
        gated: false,
        ..Default::default()
    };
    let all = render_on_every_isa(&s, accel.as_ref(), &opts).unwrap();
    assert!(all.counts.shadow[0] > 0);
    assert_eq!(all.film.rgb, out.film.rgb);

    // Farther than its range from the floor: off as well.
    let mut far = point_light(Vec3::new(0.0, 0.0, 5.0), 10.0, Attenuation::INVERSE_SQUARE);
    far.range = Some(4.0);
    let s = floor_scene(far);
    let fx = Effects::analyse(&s);
    assert!(!fx.is_on(Effect::Shadows(0)));
    assert!(fx
        .report()
        .contains("lies farther than its range 4 from every mesh"));
    // A spot light just reaching the floor is on.
    let mut near = spot(Vec3::new(0.0, 0.0, 2.0), -Vec3::Z, 10.0, 20.0);
    near.range = Some(2.1);
    assert!(Effects::analyse(&floor_scene(near)).is_on(Effect::Shadows(0)));
}
