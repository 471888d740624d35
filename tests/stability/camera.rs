//! Case 8: camera corners.
//!
//! What goes wrong in a naive tracer: with a field of view near 0 the pixel steps are below
//! an ulp of the view direction, so neighbouring pixels get the same ray (fine) or the frame
//! degenerates to NaN (not fine); near 180° `tan(fov/2)` is huge, rounds past π/2 to a
//! negative value, and the image-plane arithmetic `corner + x·dx` cancels catastrophically,
//! so even the centre pixel no longer looks where the camera looks; 1×1 and 1×N images hit
//! divisions by `w − 1` or `h − 1`, empty tiles and aspect ratios of 1/N.
//!
//! What the tests assert: for fields of view from 1e-6° to 179.99998° (the largest f32 below
//! 180) and images 1×1, 1×9, 9×1 and 33×33, a scene that validates has a camera frame (a
//! render never fails with "degenerate camera" after validation passed), the ray through the
//! image centre points at `look_at` to 1e-6 rad and the rays through the middles of the
//! image edges make the angle fov/2 with it (to 1e-5 relative), and renders are finite; a
//! 1×N image equals the centre column of an N×N image, and N×1 the centre row of N×N with
//! the matching field of view.

use crate::common::{camera, material, point_light, quad, scene};
use crate::support::*;
use glam::{DVec3, Vec3};
use whitted::scene::{Attenuation, Camera, Scene};

/// A field of view that validates always has a camera frame: also the smallest positive
/// f32 and the largest below 180, where an f32 `tan(fov/2)` is 0 or negative.
#[test]
fn a_camera_that_validates_has_a_frame() {
    for fov in [
        f32::from_bits(1),
        1e-43,
        1e-38,
        1e-30,
        179.99998,
        f32::from_bits(180f32.to_bits() - 1),
    ] {
        let sc = lit_plane(cam(fov, 4, 4));
        match sc.validate() {
            Ok(()) => {
                assert!(
                    sc.camera.frame().is_some(),
                    "fov {fov} validates but has no frame"
                );
                assert_film_sane(&render_on(&sc, &backends()[2]), "obvhs-bvh2");
            }
            Err(e) => {
                let e = e.to_string();
                assert!(
                    e.contains("camera.fov_y_degrees") && e.contains("1e-43"),
                    "{e}"
                );
                assert!(fov < 1e-42, "fov {fov} rejected: {e}");
            }
        }
    }
}

/// Fields of view from almost 0 to the largest f32 below 180.
const FOVS: [f32; 12] = [
    1e-6, 1e-3, 0.5, 45.0, 90.0, 170.0, 179.0, 179.9, 179.99, 179.999, 179.9999, 179.99998,
];

fn lit_plane(cam: Camera) -> Scene {
    let mut m = material("floor");
    m.kd = 1.0;
    m.ks = 0.3;
    m.shininess = 12.0;
    scene(
        cam,
        vec![point_light(
            Vec3::new(0.5, -0.3, 2.0),
            4.0,
            Attenuation::INVERSE_SQUARE,
        )],
        vec![m],
        // Half-size 20, not larger: a hit point reconstructed from barycentrics is good to
        // ulps of the vertices, and 1e4-sized triangles would move it by 1e-3.
        vec![quad("floor", Vec3::ZERO, Vec3::X * 20.0, Vec3::Y * 20.0, 0)],
    )
}

fn cam(fov: f32, w: u32, h: u32) -> Camera {
    camera(
        Vec3::new(0.3, -2.0, 1.5),
        Vec3::new(0.1, 0.2, 0.0),
        Vec3::Z,
        fov,
        w,
        h,
    )
}

fn angle(a: Vec3, b: DVec3) -> f64 {
    a.as_dvec3().normalize().angle_between(b.normalize())
}

/// Every field of view that validates has a frame; the centre ray looks at `look_at` and the
/// edge-middle rays are fov/2 off it.
#[test]
fn extreme_fields_of_view_give_accurate_frames() {
    let mut failures = Vec::new();
    for fov in FOVS {
        for (w, h) in [(1, 1), (1, 9), (9, 1), (33, 33)] {
            let c = cam(fov, w, h);
            let sc = lit_plane(c);
            if sc.validate().is_err() {
                failures.push(format!("fov {fov} {w}x{h}: rejected by validate"));
                continue;
            }
            let Some(f) = c.frame() else {
                failures.push(format!("fov {fov} {w}x{h}: validates but has no frame"));
                continue;
            };
            let forward = (c.look_at - c.position).as_dvec3();
            let (cx, cy) = (w as f32 / 2.0, h as f32 / 2.0);
            let centre = f.ray_unnormalized(cx, cy).dir;
            // The direction is a sum of f32 vectors: a few ulps of 1 at the centre.
            let off = angle(centre, forward);
            if off > 1e-6 {
                failures.push(format!(
                    "fov {fov} {w}x{h}: centre ray {off:e} rad off look_at"
                ));
            }
            // Middle of the top edge: fov/2 above the centre (vertical field of view), to
            // 1e-5 relative, or to 2e-7 rad absolute: an f32 direction with components of
            // order 1 cannot resolve smaller angles (fov 1e-6° puts the edge 8.7e-9 rad off
            // the centre, and every pixel gets the centre ray).
            let top = angle(f.ray_unnormalized(cx, 0.0).dir, forward);
            let want = (fov as f64 / 2.0).to_radians();
            if (top - want).abs() > 1e-5 * want + 2e-7 {
                failures.push(format!(
                    "fov {fov} {w}x{h}: top edge at {top} rad, want {want}"
                ));
            }
        }
    }
    report(
        "8 camera frames",
        "fov 1e-6..179.99998°",
        "(camera)",
        1.0,
        failures.len(),
        FOVS.len() * 4,
        &failures.join("; "),
    );
    assert!(failures.is_empty(), "{failures:#?}");
}

/// Renders at the extreme fields of view and image shapes are finite on every backend, with
/// the scene at the origin and translated (camera, plane and light) by 1e2 … 1e5.
#[test]
fn extreme_cameras_render_finite_images() {
    for b in backends() {
        for t in TRANSLATIONS {
            let shift = if t == 1.0 {
                Vec3::ZERO
            } else {
                TRANSLATION * t
            };
            for fov in FOVS {
                for (w, h) in [(1, 1), (1, 9), (9, 1), (17, 17)] {
                    let mut sc = lit_plane(cam(fov, w, h));
                    sc.camera.position += shift;
                    sc.camera.look_at += shift;
                    sc.lights[0].position += shift;
                    sc.meshes[0].positions.iter_mut().for_each(|p| *p += shift);
                    let out = render_on(&sc, &b);
                    assert_film_sane(&out, b.label);
                    assert_eq!(
                        out.counts.camera + out.counts.camera_culled,
                        u64::from(w * h)
                    );
                }
            }
            report(
                "8 camera renders",
                &format!(
                    "fov 1e-6..179.99998°, 1x1..17x17{}",
                    if t == 1.0 { "" } else { " translated" }
                ),
                b.label,
                t,
                0,
                FOVS.len() * 4,
                "renders with a non-finite or negative pixel",
            );
        }
    }
}

/// A 1×N image is the centre column of the N×N image with the same vertical field of view,
/// and an N×1 image is the centre row of the N×N image whose vertical field of view gives
/// the same horizontal extent.
#[test]
fn one_pixel_wide_and_high_images_match_the_square_image() {
    const N: u32 = 41;
    for b in backends() {
        for fov in [1e-3, 45.0, 120.0] {
            let square = render_on(&lit_plane(cam(fov, N, N)), &b);
            let column = render_on(&lit_plane(cam(fov, 1, N)), &b);
            // N×1: its vertical extent is one pixel, so tan(fov'/2) = tan(fov/2) / N.
            let fov_row = (2.0 * ((fov as f64 / 2.0).to_radians().tan() / N as f64).atan())
                .to_degrees() as f32;
            let row = render_on(&lit_plane(cam(fov_row, N, 1)), &b);
            let mut worst = 0.0f32;
            for k in 0..N {
                let (s_col, s_row) = (square.film.get(N / 2, k), square.film.get(k, N / 2));
                for (x, y) in [(s_col, column.film.get(0, k)), (s_row, row.film.get(k, 0))] {
                    worst = worst.max((x - y).abs().max_element() / x.max_element().max(1e-20));
                }
            }
            report(
                "8 1xN images",
                &format!("fov {fov}, N = {N}"),
                b.label,
                1.0,
                usize::from(worst > 1e-4),
                2 * N as usize,
                &format!("largest relative difference {worst:e}"),
            );
            // The same rays up to the f32 rounding of the frame (and of fov' for the row): the
            // hit points move by ulps, radiance by 1e-4 relative at most on this smooth plane.
            assert!(worst <= 1e-4, "{} fov {fov}: {worst}", b.label);
        }
    }
}
