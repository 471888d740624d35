//! Case 9: interpolated (shading) normals that disagree with the geometric normal.
//!
//! What goes wrong in a naive tracer: interpolated vertex normals of a coarse mesh, or
//! normals bent by an artist, can point below the geometric surface as seen from the viewer
//! or from the light. Shading with them alone lets a light *behind* the surface shine on it
//! (N_s·L > 0 although N_g·L < 0), turns lit pixels black where N_s·L ≤ 0 or N_s·V ≤ 0
//! (speckles along silhouettes), and sends mirror rays into the surface (black or
//! self-reflecting speckles).
//!
//! What whitted does: a light counts only if it is above the *geometric* surface; the shading
//! normal is turned to the geometric normal's side and replaced by the geometric normal when
//! it still faces away from the viewer; a reflection that the shading normal would send into
//! the surface is taken about the geometric normal; spawned rays leave along the geometric
//! normal.
//!
//! What the tests assert, on every backend at 1e0..1e6 (scaled) and translated by 1e0..1e5
//! at unit size: a plane with normals bent towards a light below it stays exactly black; a
//! coarse sphere with smooth and with strongly perturbed normals (some more than 90° off),
//! lit from the camera, has no black pixel where its facet faces the light (beyond the
//! angle by which rounding separates L from V); and the same sphere as a mirror in an
//! emitter shows exactly `k_r` times the emitter in every pixel. The naive (shading-normal
//! only) counts are reported for comparison.

use crate::common::{camera, material, point_light, scene};
use crate::support::*;
use glam::{Quat, Vec3};
use whitted::mesh::procedural::{grid, icosphere, SplitMix64};
use whitted::scene::{Attenuation, Mesh};
use whitted::shading::reflect;

/// The interpolated shading normal at a hit, as the mesh stores it (before any correction).
fn interpolated(m: &Mesh, h: &whitted::Hit) -> Vec3 {
    let nrm = m.normals.as_ref().unwrap();
    let [i0, i1, i2] = m.triangles[h.prim_id as usize];
    (nrm[i0 as usize] * (1.0 - h.u - h.v) + nrm[i1 as usize] * h.u + nrm[i2 as usize] * h.v)
        .normalize_or_zero()
}

/// A plane z = 0 (scaled by `s`) whose vertex normals lean towards -y, some of them below
/// the surface, and a light below the plane where those normals would see it.
#[test]
fn a_light_behind_the_geometric_surface_never_shines_through_bent_normals() {
    for place in places() {
        let (s, at) = (place.scale, place.shift);
        let g = grid(8).transformed(s, at);
        let mut rng = SplitMix64(6);
        let normals: Vec<Vec3> = g
            .positions
            .iter()
            .map(|_| Vec3::new(0.2 * rng.next_f32(), -1.0, 1.2 - 1.5 * rng.next_f32()).normalize())
            .collect();
        let below = normals.iter().filter(|n| n.z < 0.0).count();
        assert!(below > 0, "some normals point below the surface");
        let mut m = material("matte");
        m.kd = 1.0;
        m.ks = 0.5;
        m.shininess = 4.0;
        let light = Vec3::new(0.0, -2.0, -0.3) * s + at;
        let sc = scene(
            camera(Vec3::new(0.2, 0.3, 2.5) * s + at, at, Vec3::Y, 40.0, 32, 32),
            vec![point_light(light, s * s, Attenuation::INVERSE_SQUARE)],
            vec![m],
            vec![Mesh {
                uvs: None,
                name: "bent".into(),
                positions: g.positions.clone(),
                normals: Some(normals),
                triangles: g.triangles.clone(),
                material: 0,
            }],
        );
        sc.validate().unwrap();
        let rays = pixel_rays(&sc);
        for b in backends() {
            let accel = b.build(&sc.geometries());
            let out = crate::common::render_on_every_isa(&sc, accel.as_ref(), &Default::default())
                .unwrap();
            assert_film_sane(&out, b.label);
            let lit = out.film.rgb.iter().filter(|c| **c != Vec3::ZERO).count();
            // A shading-normal-only tracer lights every pixel whose N_s faces the light.
            let mut naive = 0;
            for r in &rays {
                if let Some(h) = accel.intersect(r) {
                    let p = hit_point(&sc.meshes[0].positions, &sc.meshes[0].triangles, &h);
                    if interpolated(&sc.meshes[0], &h).dot(light - p) > 0.0 {
                        naive += 1;
                    }
                }
            }
            report(
                "9 light from behind",
                &format!("bent normals, light below{}", place.how),
                b.label,
                place.magnitude,
                lit,
                rays.len(),
                &format!("pixels lit through the surface; naive N_s-only: {naive}"),
            );
            assert!(
                naive > rays.len() / 4,
                "the test must be able to fail: {naive}"
            );
            assert_eq!(lit, 0, "{} at {:e}{}", b.label, place.magnitude, place.how);
        }
    }
}

/// The coarse sphere's centre at `place`.
fn sphere_centre(place: &Place) -> Vec3 {
    Vec3::new(0.3, -0.2, 0.1) * place.scale + place.shift
}

/// A coarse sphere (icosphere(1), 80 facets) at `place` with smooth normals, or with
/// normals perturbed by up to 100° (so some point below the surface).
fn coarse_sphere(place: &Place, perturbed: bool) -> Mesh {
    let (m, s) = (icosphere(1), place.scale);
    let centre = sphere_centre(place);
    let mut rng = SplitMix64(8);
    let normals = m
        .positions
        .iter()
        .map(|p| {
            if !perturbed {
                return *p;
            }
            let axis = p.cross(rng.direction()).normalize();
            Quat::from_axis_angle(axis, 100f32.to_radians() * rng.next_f32()) * *p
        })
        .map(|n| n.normalize())
        .collect();
    Mesh {
        uvs: None,
        name: "coarse sphere".into(),
        positions: m.positions.iter().map(|p| *p * s + centre).collect(),
        normals: Some(normals),
        triangles: m.triangles,
        material: 0,
    }
}

/// The shading normal the integrator uses (`integrator::whitted`): the interpolated one,
/// turned to the geometric normal's side, or the geometric one if it faces away from the
/// viewer.
fn corrected(m: &Mesh, r: &whitted::Ray, h: &whitted::Hit) -> Vec3 {
    let ng = facing_normal(r, h);
    let n = interpolated(m, h);
    let n = if n.dot(ng) < 0.0 { -n } else { n };
    if n.dot(-r.dir.normalize()) > 0.0 {
        n
    } else {
        ng
    }
}

/// Lit from the camera: every pixel whose facet faces the light (N_g·L > 0.05; the sphere is
/// convex, so nothing blocks it) gets light, with smooth and with perturbed normals. Lit from
/// 40° off the camera, a pixel on such a facet is black exactly where the corrected shading
/// normal faces away from the light (the smooth-shading terminator of the model, moved by the
/// bent normals), never elsewhere; those pixels are counted and reported.
#[test]
fn shading_normals_below_the_surface_leave_no_black_speckles() {
    for place in places() {
        let s = place.scale;
        for (perturbed, off_axis) in [(false, false), (true, false), (false, true), (true, true)] {
            let sphere = coarse_sphere(&place, perturbed);
            let centre = sphere_centre(&place);
            let eye = centre + Vec3::new(0.4, -2.5, 1.2) * s;
            let light = if off_axis {
                centre + Quat::from_rotation_z(40f32.to_radians()) * (eye - centre)
            } else {
                eye
            };
            let mut m = material("matte");
            m.kd = 1.0;
            let sc = scene(
                camera(eye, centre, Vec3::Z, 50.0, 48, 48),
                vec![point_light(light, s * s, Attenuation::INVERSE_SQUARE)],
                vec![m],
                vec![sphere],
            );
            sc.validate().unwrap();
            let rays = pixel_rays(&sc);
            let mesh = &sc.meshes[0];
            for b in backends() {
                let accel = b.build(&sc.geometries());
                let out =
                    crate::common::render_on_every_isa(&sc, accel.as_ref(), &Default::default())
                        .unwrap();
                assert_film_sane(&out, b.label);
                let mut hits = vec![None; rays.len()];
                accel.intersect_batch(&rays, &mut hits, whitted::Coherence::Coherent);
                let (mut facing, mut speckles, mut naive, mut terminator) = (0, 0, 0, 0);
                // Lit from the eye, black pixels whose N_s faces the viewer by more than L
                // and V differ (they agree to rounding: L from the rebuilt hit point, V from
                // the ray, 0.004 apart over 2.7 at 1e5).
                let mut past_eye = 0;
                for (i, (r, h)) in rays.iter().zip(&hits).enumerate() {
                    let Some(h) = h else { continue };
                    let p = hit_point(&mesh.positions, &mesh.triangles, h);
                    let l = (light - p).normalize();
                    if facing_normal(r, h).dot(l) <= 0.05 {
                        continue;
                    }
                    facing += 1;
                    // Black by the model: the corrected shading normal faces away from the
                    // light (1e-4 margin for the f32 rounding of N_s·L in either computation).
                    let ns = corrected(mesh, r, h);
                    let ns_l = ns.dot(l);
                    if ns_l <= 0.0 {
                        terminator += 1;
                        let v = -r.dir.normalize();
                        if ns.dot(v) > (l - v).length() {
                            past_eye += 1;
                        }
                    }
                    let black = out.film.rgb[i] == Vec3::ZERO;
                    if black && ns_l > 1e-4 || !black && ns_l < -1e-4 {
                        speckles += 1;
                    }
                    // Shading-normal only, turned to the viewer as a naive tracer would.
                    let n = interpolated(mesh, h);
                    let n = if n.dot(-r.dir) < 0.0 { -n } else { n };
                    if n.dot(l) <= 0.0 || n.dot(facing_normal(r, h)) <= 0.0 {
                        naive += 1;
                    }
                }
                let what = format!(
                    "coarse sphere, {}, light {}{}",
                    if perturbed {
                        "normals ±100°"
                    } else {
                        "smooth"
                    },
                    if off_axis { "40° off" } else { "at eye" },
                    place.how
                );
                report(
                    "9 black speckles",
                    &what,
                    b.label,
                    place.magnitude,
                    speckles,
                    facing,
                    &format!("unexplained black pixels on facets facing the light; black by N_s·L ≤ 0: {terminator}; naive N_s-only: {naive}"),
                );
                assert!(facing > 300, "{facing}");
                assert_eq!(speckles, 0, "{} at {:e} ({what})", b.label, place.magnitude);
                if !off_axis {
                    // Lit from the eye, N_s·V > 0 means N_s·L > 0 up to the angle between L
                    // and V: no pixel beyond it may be black.
                    assert_eq!(past_eye, 0, "{} at {:e} ({what})", b.label, place.magnitude);
                }
                if perturbed {
                    assert!(
                        naive > 0,
                        "the perturbed normals must trouble a naive tracer"
                    );
                }
            }
        }
    }
}

/// The perturbed sphere as a mirror (k_r = 0.8) inside an emitter of radiance 1: every pixel
/// that sees the sphere is exactly 0.8 (a reflection can only leave a convex mesh), however
/// far its shading normal is bent.
#[test]
fn mirror_with_bent_normals_reflects_away_from_the_surface() {
    for place in places() {
        let (s, at) = (place.scale, place.shift);
        let mut mirror = material("mirror");
        mirror.kr = 0.8;
        let mut glow = material("emitter");
        glow.emission = Vec3::ONE;
        let mut sphere = coarse_sphere(&place, true);
        sphere.material = 0;
        let centre = sphere_centre(&place);
        let room_box =
            whitted::mesh::procedural::cuboid(Vec3::splat(-10.0 * s), Vec3::splat(10.0 * s));
        let mut room = scene_mesh("emitter", &room_box.transformed(1.0, at), 1);
        room.normals = None;
        let sc = scene(
            camera(
                centre + Vec3::new(0.4, -2.5, 1.2) * s,
                centre,
                Vec3::Z,
                50.0,
                48,
                48,
            ),
            vec![],
            vec![mirror, glow],
            vec![sphere, room],
        );
        let rays = pixel_rays(&sc);
        let mesh = &sc.meshes[0];
        for b in backends() {
            let accel = b.build(&sc.geometries());
            let out = crate::common::render_on_every_isa(&sc, accel.as_ref(), &Default::default())
                .unwrap();
            assert_film_sane(&out, b.label);
            let mut hits = vec![None; rays.len()];
            accel.intersect_batch(&rays, &mut hits, whitted::Coherence::Coherent);
            let (mut seen, mut wrong, mut naive) = (0, 0, 0);
            for (i, (r, h)) in rays.iter().zip(&hits).enumerate() {
                let Some(h) = h.filter(|h| h.geom_id == 0) else {
                    continue;
                };
                seen += 1;
                if out.film.rgb[i] != Vec3::splat(0.8) {
                    wrong += 1;
                }
                let n = interpolated(mesh, &h);
                let n = if n.dot(facing_normal(r, &h)) < 0.0 {
                    -n
                } else {
                    n
                };
                if reflect(r.dir.normalize(), n).dot(facing_normal(r, &h)) <= 0.0 {
                    naive += 1;
                }
            }
            report(
                "9 mirror speckles",
                &format!("mirror sphere, normals ±100°{}", place.how),
                b.label,
                place.magnitude,
                wrong,
                seen,
                &format!("pixels not exactly k_r·E; naive reflections into the surface: {naive}"),
            );
            assert!(seen > 500 && naive > 0, "{seen} {naive}");
            assert_eq!(
                wrong, 0,
                "{} at {:e}{}",
                b.label, place.magnitude, place.how
            );
        }
    }
}
