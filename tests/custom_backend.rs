//! A library user's own intersector (the one in `examples/custom_backend.rs`) plugs into the
//! renderer and renders what Embree renders.

mod common;

#[allow(dead_code)]
#[path = "../examples/custom_backend.rs"]
mod example;

use common::*;
use example::MedianBvh;
use glam::Vec3;
use whitted::accel::{BackendKind, Intersector};
use whitted::render::{render, RenderOptions};

#[test]
fn a_user_backend_renders_the_same_image_as_embree() {
    let scene = whitted::scene::default_scene();
    let bvh = MedianBvh::build(&scene.geometries());
    assert_eq!(bvh.stats().triangles, scene.triangle_count());
    let ours = render(&scene, &bvh, &RenderOptions::default()).unwrap();
    let embree = render_with(&scene, BackendKind::Embree);
    assert_eq!(ours.counts.camera, embree.counts.camera);
    let differing = ours
        .film
        .rgb
        .iter()
        .zip(&embree.film.rgb)
        .filter(|(a, b)| (**a - **b).abs().max_element() > 1e-3 * a.max_element().max(1e-2))
        .count();
    // Only rays grazing edges may differ (a different but equally valid triangle, or a hit
    // versus a miss on a silhouette), which touches well under 1% of pixels.
    assert!(
        differing * 100 <= ours.film.rgb.len(),
        "{differing} of {} pixels differ",
        ours.film.rgb.len()
    );
}

#[test]
fn a_user_backend_agrees_with_brute_force() {
    let m = whitted::mesh::procedural::scattered_spheres(30, 2, 8);
    let g = [geometry("spheres", &m)];
    let bvh = MedianBvh::build(&g);
    let brute = whitted::accel::build(whitted::accel::Backend::BRUTE, &g).unwrap();
    for r in random_rays(Vec3::splat(-1.2), Vec3::splat(1.2), 3000, 3) {
        assert_eq!(bvh.intersect(&r), brute.intersect(&r), "{r:?}");
        assert_eq!(bvh.occluded(&r), brute.occluded(&r));
    }
}
