//! Effects gating, exact ray counts, determinism across threads, backends agreeing on images.

mod common;

use common::*;
use glam::Vec3;
use whitted::accel::{self, BackendKind};
use whitted::render::{render, RenderOptions};
use whitted::scene::{Attenuation, Mesh, Scene};

fn sphere(name: &str, level: u32, r: f32, c: Vec3, material: u32, smooth: bool) -> Mesh {
    let m = whitted::mesh::procedural::icosphere(level);
    Mesh {
        uvs: None,
        name: name.into(),
        normals: smooth.then(|| m.positions.clone()),
        positions: m.positions.iter().map(|p| *p * r + c).collect(),
        triangles: m.triangles,
        material,
    }
}

/// A floor, a diffuse sphere and a small sphere, two lights, ambient: diffuse only.
fn diffuse_scene() -> Scene {
    let mut floor = material("floor");
    floor.kd = 0.8;
    floor.ka = 0.2;
    floor.diffuse_color = Vec3::new(0.7, 0.7, 0.6);
    let mut ball = material("ball");
    ball.kd = 0.9;
    ball.ka = 0.1;
    ball.diffuse_color = Vec3::new(0.8, 0.2, 0.1);
    let mut s = scene(
        camera(
            Vec3::new(0.0, -5.0, 2.5),
            Vec3::new(0.0, 0.0, 0.7),
            Vec3::Z,
            45.0,
            64,
            48,
        ),
        vec![
            point_light(
                Vec3::new(2.0, -2.0, 4.0),
                20.0,
                Attenuation {
                    constant: 1.0,
                    linear: 0.1,
                    quadratic: 0.05,
                    clamp: true,
                },
            ),
            point_light(Vec3::new(-3.0, -1.0, 3.0), 8.0, Attenuation::default()),
        ],
        vec![floor, ball],
        vec![
            quad("floor", Vec3::ZERO, Vec3::X * 6.0, Vec3::Y * 6.0, 0),
            sphere("ball", 3, 1.0, Vec3::new(0.0, 0.0, 1.0), 1, true),
            sphere("pebble", 1, 0.3, Vec3::new(1.4, -0.8, 0.3), 1, false),
        ],
    );
    s.ambient = Vec3::splat(0.3);
    s.render.spp = 4;
    s
}

fn run(s: &Scene, opts: &RenderOptions<'_>) -> whitted::render::RenderOutput {
    let a = accel::build(s.render.backend, &s.geometries()).unwrap();
    render(s, a.as_ref(), opts).unwrap()
}

#[test]
fn diffuse_scene_traces_no_bounce_rays_and_gating_changes_no_pixel() {
    let s = diffuse_scene();
    let gated = run(&s, &RenderOptions::default());
    let ungated = run(
        &s,
        &RenderOptions {
            gated: false,
            ..Default::default()
        },
    );
    assert_eq!(gated.counts.reflection, 0);
    assert_eq!(gated.counts.refraction, 0);
    assert!(!gated.effects.specular && !gated.effects.reflection && !gated.effects.refraction);
    // Ungated traces reflection and refraction rays (with weight 0) and evaluates specular
    // and attenuation (1, 0, 0) everywhere ...
    assert!(ungated.counts.reflection > 0 && ungated.counts.refraction > 0);
    assert!(ungated.effects.specular && ungated.effects.attenuation[1]);
    // ... and yet produces the same bits.
    assert!(gated
        .film
        .rgb
        .iter()
        .zip(&ungated.film.rgb)
        .all(|(a, b)| a.to_array().map(f32::to_bits) == b.to_array().map(f32::to_bits)));
    assert!(ungated.counts.shadow_total() >= gated.counts.shadow_total());
}

#[test]
fn ray_counts_are_what_the_scene_implies() {
    let mut s = diffuse_scene();
    let out = run(&s, &RenderOptions::default());
    assert_eq!(out.counts.camera + out.counts.camera_culled, 64 * 48 * 4);
    // With antialiasing off every sample would be the same ray: one per pixel is traced.
    s.render.effects.antialiasing = false;
    let one = run(&s, &RenderOptions::default());
    assert_eq!(one.counts.camera + one.counts.camera_culled, 64 * 48);

    // Switching one light's shadows off removes exactly that light's shadow rays.
    let mut s = diffuse_scene();
    s.lights[1].shadows = false;
    let off = run(&s, &RenderOptions::default());
    assert_eq!(off.counts.shadow[0], out.counts.shadow[0]);
    assert_eq!(off.counts.shadow[1], 0);
    assert!(out.counts.shadow[1] > 0);
    assert_eq!(off.counts.camera, out.counts.camera);
    // The global switch removes them all.
    s.render.effects.shadows = false;
    assert_eq!(run(&s, &RenderOptions::default()).counts.shadow_total(), 0);
}

/// A plane filling the whole frame, seen from above, one light above it and one below: every
/// count follows from the scene alone. Each camera ray hits the plane (no culling), each hit
/// sends one shadow ray to the light above and none to the light below (it is behind the
/// surface), one reflection ray when k_r > 0 and one refraction ray when k_t > 0, and every
/// secondary ray leaves into empty space.
#[test]
fn exact_counts_for_a_frame_filling_plane() {
    let (w, h, spp) = (32u32, 24u32, 4u32);
    let n = (w * h * spp) as u64;
    let mut m = material("plane");
    m.kd = 0.8;
    let mut s = scene(
        camera(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 45.0, w, h),
        vec![
            point_light(Vec3::new(0.3, -0.2, 3.0), 10.0, Attenuation::default()),
            point_light(Vec3::new(0.0, 0.0, -3.0), 10.0, Attenuation::default()),
        ],
        vec![m],
        // Half-size 100 at distance 5 with a 45° fov: the frame sees about ±2.7.
        vec![quad(
            "plane",
            Vec3::ZERO,
            Vec3::X * 100.0,
            Vec3::Y * 100.0,
            0,
        )],
    );
    s.render.spp = spp;
    s.render.max_depth = 3;
    let diffuse = run(&s, &RenderOptions::default());
    let c = &diffuse.counts;
    assert_eq!((c.camera, c.camera_culled), (n, 0));
    assert_eq!(c.shadow, vec![n, 0]);
    assert_eq!((c.reflection, c.refraction, c.cut_off), (0, 0, 0));

    // A half mirror, half glass: one reflection and one refraction ray per camera hit; the
    // secondary rays hit nothing, so no further shadow rays.
    s.materials[0].kr = 0.4;
    s.materials[0].kt = 0.5;
    s.materials[0].ior = 1.5;
    let glass = run(&s, &RenderOptions::default());
    let c = &glass.counts;
    assert_eq!((c.camera, c.camera_culled), (n, 0));
    assert_eq!(c.shadow, vec![n, 0]);
    assert_eq!((c.reflection, c.refraction), (n, n));
    assert_eq!((c.total_internal_reflections, c.cut_off), (0, 0));

    // Weights below the cutoff (1e-3) are not traced, and each one is counted.
    s.materials[0].kr = 1e-4;
    let cut = run(&s, &RenderOptions::default());
    assert_eq!((cut.counts.reflection, cut.counts.refraction), (0, n));
    assert_eq!(cut.counts.cut_off, n);

    // Depth 0: no secondary rays at all, whatever the material.
    s.render.max_depth = 0;
    let flat = run(&s, &RenderOptions::default());
    assert_eq!((flat.counts.reflection, flat.counts.refraction), (0, 0));
    assert_eq!(flat.counts.shadow, vec![n, 0]);
}

/// A light whose own `shadows = false` is reported as such, not as an effect switch.
#[test]
fn per_light_shadow_switch_is_reported_with_its_reason() {
    let mut s = diffuse_scene();
    s.lights[1].shadows = false;
    let fx = whitted::integrator::Effects::analyse(&s);
    let report = fx.report();
    let line = report
        .lines()
        .find(|l| l.contains("shadows[light 1]"))
        .expect("a line for light 1's shadows");
    assert!(
        line.contains(" off ") && line.contains("has shadows = false"),
        "{line}"
    );
    assert!(!line.contains("[render.effects]"), "{line}");
    assert!(fx.shadows[0] && !fx.shadows[1]);
}

/// A mirror and a glass sphere: reflection and refraction rays are traced, and each kind's
/// count is bounded by what the depth allows.
#[test]
fn whitted_scene_counts_and_depth() {
    let mut s = diffuse_scene();
    let mut mirror = material("mirror");
    mirror.kr = 0.8;
    mirror.ks = 0.5;
    mirror.shininess = 50.0;
    let mut glass = material("glass");
    glass.kt = 0.9;
    glass.kr = 0.1;
    glass.ior = 1.5;
    s.materials.push(mirror);
    s.materials.push(glass);
    s.meshes[1].material = 2;
    s.meshes[2].material = 3;
    for depth in [0, 1, 3] {
        s.render.max_depth = depth;
        let out = run(&s, &RenderOptions::default());
        if depth == 0 {
            assert_eq!(out.counts.reflection + out.counts.refraction, 0);
        } else {
            assert!(out.counts.reflection > 0 && out.counts.refraction > 0);
        }
        // Each ray spawns at most two more (reflection + refraction) per level.
        let bound: u64 = (1..=depth).map(|d| out.counts.camera << d).sum();
        assert!(out.counts.reflection + out.counts.refraction <= bound);
        assert!(out
            .film
            .rgb
            .iter()
            .all(|c| c.is_finite() && c.min_element() >= 0.0));
        assert_eq!(out.counts.nonfinite, 0);
    }
}

#[test]
fn same_image_for_any_thread_count_and_tile_size() {
    let s = diffuse_scene();
    let reference = run(
        &s,
        &RenderOptions {
            threads: Some(1),
            ..Default::default()
        },
    );
    for (threads, tile) in [(2, 16), (3, 7), (5, 64)] {
        let out = run(
            &s,
            &RenderOptions {
                threads: Some(threads),
                tile_size: tile,
                ..Default::default()
            },
        );
        assert_eq!(out.film, reference.film, "{threads} threads, tile {tile}");
        assert_eq!(out.counts, reference.counts);
    }
}

/// Embree and obvhs render the same image; only pixels on image edges may differ (a ray
/// through a triangle edge may take either triangle, or hit or miss, depending on rounding in
/// each backend, and that shows only where the radiance jumps: a silhouette, a shadow
/// boundary, or such an edge seen in the mirror or through the glass).
#[test]
fn embree_and_obvhs_images_agree() {
    // The diffuse scene, and the built-in Cornell box with its mirror and glass (reflection
    // and refraction waves, depth 5), at 1 and 4 samples per pixel.
    let mut cornell = whitted::scene::default_scene();
    cornell.camera.width = 128;
    cornell.camera.height = 128;
    cornell.render.spp = 1;
    cornell.render.effects.antialiasing = false;
    assert!(
        cornell.materials.iter().any(|m| m.kr > 0.0)
            && cornell.materials.iter().any(|m| m.kt > 0.0)
    );
    let mut cornell4 = cornell.clone();
    cornell4.render.spp = 4;
    cornell4.render.effects.antialiasing = true;
    for (name, s) in [
        ("diffuse", diffuse_scene()),
        ("cornell", cornell),
        ("cornell 4 spp", cornell4),
    ] {
        let reference = render_with(&s, BackendKind::Embree);
        assert!(reference.counts.reflection + reference.counts.refraction > 0 || name == "diffuse");
        let (w, h) = (s.camera.width as usize, s.camera.height as usize);
        let px = |x: usize, y: usize| reference.film.rgb[y * w + x];
        for kind in [BackendKind::ObvhsBvh2, BackendKind::ObvhsCwbvh] {
            let out = render_with(&s, kind);
            let mut differing = 0;
            for y in 0..h {
                for x in 0..w {
                    let (a, b) = (px(x, y), out.film.rgb[y * w + x]);
                    // Same hits give the same shading up to rounding of t (1e-5 relative).
                    if (a - b).abs().max_element() <= 1e-4 * a.max_element().max(1e-3) {
                        continue;
                    }
                    differing += 1;
                    // An edge pixel: some neighbour's radiance differs from its own by more
                    // than 10% (of the brighter), or it is on the image border.
                    let on_edge = (y.saturating_sub(1)..(y + 2).min(h)).any(|ny| {
                        (x.saturating_sub(1)..(x + 2).min(w)).any(|nx| {
                            let n = px(nx, ny);
                            (n - a).abs().max_element() > 0.1 * n.max_element().max(a.max_element())
                        })
                    }) || x == 0
                        || y == 0
                        || x + 1 == w
                        || y + 1 == h;
                    assert!(on_edge, "{name}, {kind}: pixel ({x}, {y}) differs ({a} vs {b}) inside a smooth region");
                }
            }
            // Edge pixels that differ are rare: a sample ray must graze an edge.
            assert!(
                differing <= w * h / 200,
                "{name}, {kind}: {differing} pixels differ"
            );
            eprintln!(
                "{name}, {kind}: {differing} of {} pixels differ from Embree",
                w * h
            );
        }
    }
}

#[test]
fn no_nan_or_inf_reaches_the_film_with_extreme_values() {
    let mut s = diffuse_scene();
    s.lights[0].intensity = Vec3::splat(1e30);
    s.lights[1].intensity = Vec3::splat(1e-30);
    s.lights[0].attenuation = Attenuation {
        constant: 0.0,
        linear: 0.0,
        quadratic: 1.0,
        clamp: false,
    };
    // A light exactly on the floor and one at a vertex of the pebble.
    s.lights.push(point_light(
        Vec3::new(0.5, 0.5, 0.0),
        1e10,
        Attenuation::INVERSE_SQUARE,
    ));
    s.lights.push(point_light(
        s.meshes[2].positions[0],
        1e10,
        Attenuation::INVERSE_SQUARE,
    ));
    s.materials[1].ks = 1.0;
    s.materials[1].shininess = 1e6;
    s.materials[0].ks = 0.5;
    s.materials[0].shininess = 1e-3;
    let out = run(&s, &RenderOptions::default());
    assert!(out
        .film
        .rgb
        .iter()
        .all(|c| c.is_finite() && c.min_element() >= 0.0));
}

/// Tiles outside the image of the scene's bounding box trace no camera rays, and the image is
/// the same bits as when every camera ray is traced.
#[test]
fn tiles_that_cannot_see_the_scene_are_culled_without_changing_a_pixel() {
    let mut s = diffuse_scene();
    // Only the small pebble, far away: most tiles see nothing.
    s.meshes.retain(|m| m.name == "pebble");
    s.camera.width = 160;
    s.camera.height = 120;
    let gated = run(&s, &RenderOptions::default());
    let all = run(
        &s,
        &RenderOptions {
            gated: false,
            ..Default::default()
        },
    );
    assert_eq!(
        gated.counts.camera + gated.counts.camera_culled,
        160 * 120 * 4
    );
    assert!(
        gated.counts.camera_culled > gated.counts.camera,
        "{:?}",
        gated.counts
    );
    assert_eq!(all.counts.camera_culled, 0);
    // Culling alone off (the rest of the gating on), as `scripts/peer-bench` measures it.
    let unculled = run(
        &s,
        &RenderOptions {
            cull: false,
            ..Default::default()
        },
    );
    assert_eq!(unculled.counts.camera_culled, 0);
    assert_eq!(unculled.counts.camera, 160 * 120 * 4);
    assert_eq!(unculled.counts.shadow, gated.counts.shadow);
    assert!(
        gated.film.rgb.iter().any(|c| c.max_element() > 0.0),
        "the pebble is visible"
    );
    for other in [&all, &unculled] {
        assert!(gated
            .film
            .rgb
            .iter()
            .zip(&other.film.rgb)
            .all(|(a, b)| a.to_array().map(f32::to_bits) == b.to_array().map(f32::to_bits)));
    }
}
