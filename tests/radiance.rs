//! Analytic radiance: the renderer's pixels against closed-form values of the lecture's model.

mod common;

use common::*;
use glam::Vec3;
use whitted::accel::BackendKind;
use whitted::scene::{Attenuation, Scene};

/// Where the ray through pixel `(x, y)`'s centre meets the plane `z = z0`.
fn pixel_on_plane(s: &Scene, x: u32, y: u32, z0: f32) -> Option<Vec3> {
    let r = s
        .camera
        .frame()
        .unwrap()
        .ray(x as f32 + 0.5, y as f32 + 0.5);
    let t = (z0 - r.origin.z) / r.dir.z;
    (t > 0.0).then(|| r.at(t))
}

/// A Lambertian plane z = 0 lit by one point light with inverse-square falloff:
/// L = k_d O_d · I cos θ / d² at every pixel.
fn lambert_scene(ambient: Vec3) -> Scene {
    let mut floor = material("floor");
    floor.kd = 1.0;
    floor.ka = 1.0;
    // Albedo ρ = 0.6 as a BRDF: k_d O_d = ρ/π.
    floor.diffuse_color = Vec3::new(0.6, 0.3, 0.15) / std::f32::consts::PI;
    let mut s = scene(
        camera(Vec3::new(0.3, -4.0, 3.0), Vec3::ZERO, Vec3::Z, 50.0, 48, 40),
        vec![point_light(
            Vec3::new(0.5, 0.25, 2.0),
            10.0,
            Attenuation::INVERSE_SQUARE,
        )],
        vec![floor],
        vec![quad("floor", Vec3::ZERO, Vec3::X * 20.0, Vec3::Y * 20.0, 0)],
    );
    s.ambient = ambient;
    s
}

#[test]
fn lambertian_plane_under_a_point_light() {
    let s = lambert_scene(Vec3::ZERO);
    let light = s.lights[0].position;
    let kd_od = s.materials[0].diffuse_color;
    for kind in [
        BackendKind::Embree,
        BackendKind::ObvhsCwbvh,
        BackendKind::Brute,
    ] {
        let out = render_with(&s, kind);
        let mut checked = 0;
        for y in 0..s.camera.height {
            for x in 0..s.camera.width {
                let got = out.film.get(x, y);
                let Some(p) = pixel_on_plane(&s, x, y, 0.0) else {
                    assert_eq!(got, Vec3::ZERO);
                    continue;
                };
                if p.x.abs() >= 20.0 || p.y.abs() >= 20.0 {
                    continue;
                }
                let d = (light - p).length();
                let cos = light.z / d;
                let want = kd_od * 10.0 * cos / (d * d);
                // f32 arithmetic on O(1) quantities: a few ulps per operation, well below
                // 1e-5 relative.
                assert!(
                    (got - want).abs().max_element() <= 1e-5 * want.max_element(),
                    "{kind} pixel ({x},{y}): {got} vs {want}"
                );
                checked += 1;
            }
        }
        assert!(checked > 1000, "{checked}");
        assert_eq!(out.counts.nonfinite, 0);
    }
}

#[test]
fn shadowed_region_is_exactly_ambient() {
    let ambient = Vec3::new(0.2, 0.1, 0.05);
    let mut s = lambert_scene(ambient);
    // An occluder square at z = 1, half-size 0.5, between the light (z = 2) and the floor.
    let mut black = material("occluder");
    black.kd = 0.0;
    s.materials.push(black);
    s.meshes.push(quad(
        "occluder",
        Vec3::new(0.5, 0.25, 1.0),
        Vec3::X * 0.5,
        Vec3::Y * 0.5,
        1,
    ));
    // Look straight down so that the occluder hides little of the floor.
    s.camera = camera(
        Vec3::new(0.5, 0.25, 6.0),
        Vec3::new(0.5, 0.25, 0.0),
        Vec3::Y,
        60.0,
        64,
        64,
    );
    let light = s.lights[0].position;
    let m = &s.materials[0];
    let ambient_term = 1.0 * m.ka * ambient * m.diffuse_color;
    let out = render_with(&s, BackendKind::Embree);
    let (mut shadowed, mut lit) = (0, 0);
    for y in 0..64 {
        for x in 0..64 {
            let Some(p) = pixel_on_plane(&s, x, y, 0.0) else {
                continue;
            };
            // The camera ray passes the occluder plane at z = 1 too: skip pixels that see it.
            let r = s
                .camera
                .frame()
                .unwrap()
                .ray(x as f32 + 0.5, y as f32 + 0.5);
            let q = r.at((1.0 - r.origin.z) / r.dir.z);
            if (q.x - 0.5).abs() < 0.55 && (q.y - 0.25).abs() < 0.55 {
                continue;
            }
            // Where the segment p → light crosses z = 1: inside the occluder = shadow.
            let c = p + (light - p) * (1.0 / light.z);
            let (dx, dy) = ((c.x - 0.5).abs(), (c.y - 0.25).abs());
            let got = out.film.get(x, y);
            if dx < 0.49 && dy < 0.49 {
                assert_eq!(
                    got, ambient_term,
                    "pixel ({x},{y}) in the umbra must be exactly ambient"
                );
                shadowed += 1;
            } else if dx > 0.51 || dy > 0.51 {
                assert!(
                    got.x > ambient_term.x * 1.01,
                    "pixel ({x},{y}) should be lit"
                );
                lit += 1;
            }
        }
    }
    assert!(shadowed > 50 && lit > 500, "{shadowed} {lit}");
}

#[test]
fn phong_specular_peak_is_at_the_mirror_direction_with_the_analytic_value() {
    for model in [
        whitted::scene::ShadingModel::Phong,
        whitted::scene::ShadingModel::Blinn,
    ] {
        let mut m = material("shiny");
        m.ks = 0.8;
        m.shininess = 200.0;
        m.specular_color = Vec3::new(1.0, 0.9, 0.8);
        // Camera and light mirror each other about the z axis: R·V = 1 at the origin, which
        // the centre pixel of an odd-sized image sees.
        let light = Vec3::new(-2.0, 0.0, 2.0);
        let mut s = scene(
            camera(Vec3::new(2.0, 0.0, 2.0), Vec3::ZERO, Vec3::Z, 30.0, 41, 41),
            vec![point_light(light, 5.0, Attenuation::INVERSE_SQUARE)],
            vec![m],
            vec![quad("floor", Vec3::ZERO, Vec3::X * 10.0, Vec3::Y * 10.0, 0)],
        );
        s.render.model = model;
        let out = render_with(&s, BackendKind::Embree);
        let (mut best, mut at) = (Vec3::ZERO, (0, 0));
        for y in 0..41 {
            for x in 0..41 {
                let c = out.film.get(x, y);
                if c.x > best.x {
                    best = c;
                    at = (x, y);
                }
            }
        }
        if model == whitted::scene::ShadingModel::Phong {
            // Blinn's lobe is wider for the same n, so 1/d² moves its maximum off centre;
            // for Phong with n = 200 the peak is the mirror pixel.
            assert_eq!(at, (20, 20), "the Phong peak must be the centre pixel");
        }
        let best = out.film.get(20, 20);
        // L = f_att · I · k_s O_s · 1 with d² = 8.
        let want = Vec3::new(1.0, 0.9, 0.8) * 0.8 * 5.0 / 8.0;
        // The centre ray hits the origin up to rounding, where the lobe is 1 - O(1e-7)·n.
        assert!(
            (best - want).abs().max_element() <= 1e-4 * want.x,
            "{model:?}: {best} vs {want}"
        );
    }
}

/// A diffuse wall at x = 3 seen in a mirror floor: the mirror pixel is k_r times the wall's
/// radiance at the reflected point.
#[test]
fn mirror_shows_the_plane_times_kr() {
    let mut mirror = material("mirror");
    mirror.kr = 0.7;
    let mut wall = material("wall");
    wall.kd = 1.0;
    wall.diffuse_color = Vec3::new(0.2, 0.4, 0.6);
    let light = Vec3::new(1.0, 0.0, 1.5);
    let s = scene(
        camera(
            Vec3::new(-2.0, 0.0, 1.0),
            Vec3::new(3.0, 0.0, -0.8),
            Vec3::Z,
            40.0,
            40,
            30,
        ),
        vec![point_light(light, 4.0, Attenuation::INVERSE_SQUARE)],
        vec![mirror, wall],
        vec![
            quad("floor", Vec3::ZERO, Vec3::X * 10.0, Vec3::Y * 10.0, 0),
            // Facing -x, towards the scene.
            quad(
                "wall",
                Vec3::new(3.0, 0.0, 5.0),
                Vec3::Z * 5.0,
                Vec3::Y * 10.0,
                1,
            ),
        ],
    );
    let out = render_with(&s, BackendKind::Embree);
    let frame = s.camera.frame().unwrap();
    let wall_radiance = |q: Vec3| {
        let d = (light - q).length();
        let cos = (light.x - q.x).abs() / d;
        Vec3::new(0.2, 0.4, 0.6) * 4.0 * cos / (d * d)
    };
    let mut checked = 0;
    for y in 0..30 {
        for x in 0..40 {
            let r = frame.ray(x as f32 + 0.5, y as f32 + 0.5);
            if r.dir.z >= 0.0 {
                continue;
            }
            let p = r.at(-r.origin.z / r.dir.z);
            if p.x >= 3.0 {
                continue;
            }
            let refl = Vec3::new(r.dir.x, r.dir.y, -r.dir.z);
            if refl.x <= 0.0 {
                continue;
            }
            let q = p + refl * ((3.0 - p.x) / refl.x);
            if q.z <= 0.0 || q.z >= 10.0 {
                continue;
            }
            let want = 0.7 * wall_radiance(q);
            let got = out.film.get(x, y);
            // Two ray segments of f32 geometry: 1e-4 relative; plus the reflected ray's
            // origin offset above it (`shading::offset_distance`: at most 9 ulps of the
            // mirror's coordinates, below 15, plus 2^-14 of its extent, 20), which moves the
            // wall point up by as much.
            let lift = 15.0 * 9.0 * f32::EPSILON + 20.0 / 16384.0;
            let moved = (0.7 * wall_radiance(q + Vec3::Z * lift) - want).abs();
            assert!(
                (got - want).abs().max_element() <= 1e-4 * want.max_element() + moved.max_element(),
                "({x},{y}) {got} vs {want}"
            );
            checked += 1;
        }
    }
    assert!(checked > 200, "{checked}");
}

/// A glass slab (z in [1, 1.5], η = 1.5) over a lit floor: the ray is shifted sideways as
/// Snell's law says, and the pixel shows the floor at the shifted point times k_t².
#[test]
fn glass_slab_shifts_the_ray_as_snell_says() {
    let mut glass = material("glass");
    glass.kt = 0.9;
    glass.ior = 1.5;
    let mut floor = material("floor");
    floor.kd = 1.0;
    floor.diffuse_color = Vec3::splat(0.5);
    // A light close to the floor, below the slab, makes radiance vary quickly with position,
    // so a wrong shift shows. (Shadow rays treat glass as opaque; this light is not behind it.)
    let light = Vec3::new(0.0, 0.0, 0.4);
    let slab = |z: f32, facing_up: bool| {
        let (u, v) = if facing_up {
            (Vec3::X * 10.0, Vec3::Y * 10.0)
        } else {
            (Vec3::Y * 10.0, Vec3::X * 10.0)
        };
        quad("slab", Vec3::new(0.0, 0.0, z), u, v, 0)
    };
    let s = scene(
        camera(
            Vec3::new(-1.5, 0.0, 3.0),
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::Z,
            1.0,
            1,
            1,
        ),
        vec![point_light(light, 1.0, Attenuation::INVERSE_SQUARE)],
        vec![glass, floor],
        vec![
            slab(1.5, true),
            slab(1.0, false),
            quad("floor", Vec3::ZERO, Vec3::X * 10.0, Vec3::Y * 10.0, 1),
        ],
    );
    let r = s.camera.frame().unwrap().ray(0.5, 0.5);
    // Analytic path: straight to z = 1.5, bent in the glass, straight again below z = 1.
    let sin_i = (r.dir.x * r.dir.x + r.dir.y * r.dir.y).sqrt();
    let sin_t = sin_i / 1.5;
    let tan_t = sin_t / (1.0 - sin_t * sin_t).sqrt();
    let tan_i = sin_i / (1.0 - sin_i * sin_i).sqrt();
    let along = Vec3::new(r.dir.x, r.dir.y, 0.0).normalize();
    let x_top = r.origin + r.dir * ((1.5 - r.origin.z) / r.dir.z);
    let x_bottom = x_top + along * (0.5 * tan_t);
    let p = x_bottom + along * (1.0 * tan_i);
    let p = Vec3::new(p.x, p.y, 0.0);
    let unrefracted = r.at(-r.origin.z / r.dir.z);
    assert!(
        (p - unrefracted).length() > 0.05,
        "the test needs a visible shift"
    );
    let floor_radiance = |p: Vec3| {
        let d = (light - p).length();
        0.9 * 0.9 * 0.5 * 1.0 * (light.z / d) / (d * d)
    };
    let want = floor_radiance(p);
    // f32 rounding: 1e-4 relative; plus the two spawned refraction rays' origin offsets, each
    // up to `shading::offset_distance` along the normal (9 ulps of the slab's coordinates,
    // below 15, plus 2^-14 of its extent, 20), which move the floor point along the path by
    // that times tan θ_t and tan θ_i.
    let offset = 15.0 * 9.0 * f32::EPSILON + 20.0 / 16384.0;
    let moved = (floor_radiance(p + along * (offset * (tan_t + tan_i))) - want).abs();
    let out = render_with(&s, BackendKind::Embree);
    let got = out.film.get(0, 0);
    assert!(
        (got.x - want).abs() <= 1e-4 * want + moved,
        "{got} vs {want} (unshifted would give {})",
        {
            let d = (light - unrefracted).length();
            0.81 * 0.5 * (light.z / d) / (d * d)
        }
    );
    assert_eq!(out.counts.refraction, 2);
    assert_eq!(out.counts.total_internal_reflections, 0);
}

/// Inside a glass cube, a ray meeting a face beyond the critical angle (41.8° for η = 1.5)
/// reflects totally; below it, it refracts out.
#[test]
fn total_internal_reflection_beyond_the_critical_angle() {
    let mut glass = material("glass");
    glass.kt = 1.0;
    glass.ior = 1.5;
    let cube = whitted::mesh::procedural::cuboid(Vec3::splat(-1.0), Vec3::splat(1.0));
    for (angle, tir) in [(30.0f32, false), (41.0, false), (42.5, true), (60.0, true)] {
        // From inside towards the top face (z = 1) at `angle` from its normal.
        let dir = Vec3::new(angle.to_radians().sin(), 0.0, angle.to_radians().cos());
        let eye = Vec3::new(-0.95, 0.0, 0.0);
        let mut s = scene(
            camera(eye, eye + dir, Vec3::Y, 0.5, 1, 1),
            vec![],
            vec![glass.clone()],
            vec![whitted::scene::Mesh {
                uvs: None,
                name: "cube".into(),
                positions: cube.positions.clone(),
                normals: None,
                triangles: cube.triangles.clone(),
                material: 0,
            }],
        );
        s.render.max_depth = 1;
        let out = render_with(&s, BackendKind::Brute);
        assert_eq!(out.counts.camera, 1);
        assert_eq!(
            out.counts.total_internal_reflections,
            u64::from(tir),
            "angle {angle}"
        );
        assert_eq!(out.counts.refraction, u64::from(!tir), "angle {angle}");
        assert_eq!(
            out.counts.reflection,
            u64::from(tir),
            "TIR sends the energy to reflection"
        );
    }
}
