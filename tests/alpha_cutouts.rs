//! Alpha-tested geometry: a glTF `alphaMode: MASK` quad with a checkerboard alpha texture
//! between a point light and a floor. Camera rays pass through its holes to the floor, and
//! the floor's shadow shows the holes, with the same hit/miss pattern on every backend
//! (Embree's filter functions, Embree robust, obvhs BVH2 and CWBVH, brute force) and the
//! pattern a reference computes. Also the filter wrapper itself: every Embree packet width,
//! and a filter that panics, caught and reported.

mod common;
mod gltf_support;
mod scene_support;
mod texture_support;

use base64::Engine;
use glam::{Vec2, Vec3};
use gltf_support::{Doc, F32, U8};
use scene_support::temp_dir;
use serde_json::json;
use std::sync::Arc;
use texture_support::{Img, REPEAT};
use whitted::accel::{self, Backend, BackendKind, Geometry, Ray};
use whitted::mesh::HitFilter;
use whitted::scene::{self, Attenuation, Camera, Limits, ModelOptions, PointLight, Scene};

/// Image side: even, so that no pixel centre sees a point on the alpha texture's texel borders
/// (where alpha is exactly the cut-off) on the mask or through it in the shadow.
const W: u32 = 60;

/// What a pixel shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Seen {
    Mask,
    LitFloor,
    ShadowedFloor,
}

/// The 4 × 4 checkerboard of alpha 1 and 0; bilinear filtering puts the cut-off 0.5 on the
/// texel borders.
fn checker() -> Img {
    Img::distinct(4, 4, |x, y| if (x + y) % 2 == 0 { 255 } else { 0 })
}

/// Square `[-h, h]²` at height `z`, facing +z, texture coordinates `((x/h + 1)/2, (1 − y/h)/2)`.
fn square(d: &mut Doc, h: f32, z: f32, material: usize) -> serde_json::Value {
    let corners = [[-h, -h, z], [h, -h, z], [h, h, z], [-h, h, z]];
    let pos = d.vec3(&corners);
    let uvs: Vec<u8> = corners
        .iter()
        .flat_map(|c| [(c[0] / h + 1.0) / 2.0, (1.0 - c[1] / h) / 2.0])
        .flat_map(f32::to_le_bytes)
        .collect();
    let tex = d.accessor(&uvs, F32, 4, "VEC2");
    let idx = d.indices(&[0, 1, 2, 0, 2, 3], U8);
    json!({ "primitives": [{
        "attributes": { "POSITION": pos, "TEXCOORD_0": tex }, "indices": idx, "material": material
    }] })
}

/// The floor (`[-2, 2]²` at z = 0), the masked quad (`[-1, 1]²` at z = 1, emitting blue, not
/// reflecting), a light at z = 3 and a camera at z = 6 looking straight down at the floor.
fn masked_scene(mode: &str) -> Scene {
    let mut d = Doc::default();
    let floor = square(&mut d, 2.0, 0.0, 0);
    let mask = square(&mut d, 1.0, 1.0, 1);
    let uri = format!(
        "data:image/png;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(checker().png())
    );
    let text = d.gltf(json!({
        "images": [{ "uri": uri }],
        "textures": [{ "source": 0 }],
        "materials": [
            { "name": "floor", "pbrMetallicRoughness": { "baseColorFactor": [1, 1, 1, 1], "metallicFactor": 0 } },
            { "name": "leaf", "alphaMode": mode, "alphaCutoff": 0.5,
              "pbrMetallicRoughness": { "baseColorFactor": [0, 0, 0, 1], "metallicFactor": 1,
                                        "baseColorTexture": { "index": 0 } },
              "emissiveFactor": [0, 0, 1] }
        ],
        "meshes": [floor, mask],
        "nodes": [{ "mesh": 0 }, { "mesh": 1 }],
        "scenes": [{ "nodes": [0, 1] }]
    }));
    let path = temp_dir("alpha").join("masked.gltf");
    std::fs::write(&path, text).unwrap();
    let mut s = scene::load_model(&path, &ModelOptions::default(), &Limits::default())
        .unwrap_or_else(|e| panic!("{e}"))
        .scene;
    // The loader recentres: place the light and camera from the loaded floor.
    let z0 = s.meshes[0].positions[0].z;
    s.lights = vec![PointLight {
        name: "above".into(),
        position: Vec3::new(0.0, 0.0, z0 + 3.0),
        intensity: Vec3::splat(10.0),
        attenuation: Attenuation::INVERSE_SQUARE,
        shadows: true,
        ..PointLight::default()
    }];
    s.ambient = Vec3::ZERO;
    s.camera = Camera {
        position: Vec3::new(0.0, 0.0, z0 + 6.0),
        look_at: Vec3::new(0.0, 0.0, z0),
        up: Vec3::Y,
        fov_y_degrees: 2.0 * (1.0f32 / 3.0).atan().to_degrees(),
        width: W,
        height: W,
    };
    s.render.spp = 1;
    s
}

/// What each pixel shows, read from the image: blue emission is the mask, light the floor.
fn classify(rgb: &[Vec3]) -> Vec<Seen> {
    rgb.iter()
        .map(|c| {
            if c.x > 0.0 {
                Seen::LitFloor
            } else if c.z > 0.0 {
                Seen::Mask
            } else {
                Seen::ShadowedFloor
            }
        })
        .collect()
}

/// The reference: the mask's alpha at a point of its plane (`None` outside the mask), and
/// whether it is within `margin` of the cut-off or the edge.
fn alpha_at(p: Vec2) -> Option<(bool, bool)> {
    if p.x.abs() > 1.0 || p.y.abs() > 1.0 {
        return None;
    }
    let uv = Vec2::new((p.x + 1.0) / 2.0, (1.0 - p.y) / 2.0);
    let a = checker().sample(uv, (REPEAT, REPEAT)).w;
    let near = (a - 0.5).abs() < 0.02 || p.x.abs() > 0.99 || p.y.abs() > 0.99;
    Some((a >= 0.5, near))
}

/// Pixel `(i, j)`'s class by geometry alone, or `None` when it lies too near a boundary for
/// a reference in other arithmetic to decide.
fn reference(i: u32, j: u32) -> Option<Seen> {
    let t = 1.0f32 / 3.0;
    let x = (2.0 * (i as f32 + 0.5) / W as f32 - 1.0) * t;
    let y = (1.0 - 2.0 * (j as f32 + 0.5) / W as f32) * t;
    // The camera ray (0, 0, 6) + s·(x, y, −1) meets the mask plane (z = 1) at s = 5 and the
    // floor at s = 6.
    if let Some((opaque, near)) = alpha_at(Vec2::new(5.0 * x, 5.0 * y)) {
        if near {
            return None;
        }
        if opaque {
            return Some(Seen::Mask);
        }
    }
    let floor = Vec2::new(6.0 * x, 6.0 * y);
    // Towards the light at (0, 0, 3): the mask plane is crossed at a third of the way.
    match alpha_at(floor * (2.0 / 3.0)) {
        Some((_, true)) => None,
        Some((true, false)) => Some(Seen::ShadowedFloor),
        _ => Some(Seen::LitFloor),
    }
}

fn backends() -> Vec<Backend> {
    let mut robust = Backend::new(BackendKind::Embree);
    robust.embree.robust = true;
    vec![
        Backend::new(BackendKind::Embree),
        robust,
        Backend::new(BackendKind::ObvhsBvh2),
        Backend::new(BackendKind::ObvhsCwbvh),
        Backend::new(BackendKind::Brute),
    ]
}

#[test]
fn masked_quad_shadow_and_holes_agree_on_every_backend_and_with_the_reference() {
    let s = masked_scene("MASK");
    assert!(s.has_alpha_cutouts());
    let mut first: Option<(String, Vec<Seen>, whitted::integrator::RayCounts)> = None;
    for b in backends() {
        let a = accel::build(b, &s.geometries()).unwrap();
        let out = common::render_on_every_isa(&s, a.as_ref(), &Default::default()).unwrap();
        assert!(a.filter_failures().is_empty());
        assert!(out.effects.alpha_cutouts);
        let seen = classify(&out.film.rgb);
        let count = |k: Seen| seen.iter().filter(|&&c| c == k).count();
        // Camera rays: one per pixel, whatever the holes. Shadow rays: one per floor hit (the
        // mask reflects nothing and casts none of its own): filters add no rays.
        assert_eq!(out.counts.camera, (W * W) as u64);
        let floor = (count(Seen::LitFloor) + count(Seen::ShadowedFloor)) as u64;
        assert_eq!(out.counts.shadow, vec![floor], "{}", a.name());
        let (mut checked, mut holes) = (0, 0);
        for j in 0..W {
            for i in 0..W {
                let k = (j * W + i) as usize;
                if let Some(want) = reference(i, j) {
                    assert_eq!(seen[k], want, "{}: pixel ({i}, {j})", a.name());
                    checked += 1;
                    holes += usize::from(
                        want == Seen::LitFloor
                            && alpha_at(Vec2::new(
                                5.0 * (2.0 * (i as f32 + 0.5) / W as f32 - 1.0) / 3.0,
                                5.0 * (1.0 - 2.0 * (j as f32 + 0.5) / W as f32) / 3.0,
                            ))
                            .is_some(),
                    );
                }
            }
        }
        // The margins leave out about a tenth of the pixels (the cut-off and edge bands).
        assert!(
            checked > (W * W) as usize * 4 / 5,
            "{checked} pixels checked"
        );
        assert!(holes > 100, "camera rays seen through the holes: {holes}");
        assert!(count(Seen::ShadowedFloor) > 100 && count(Seen::Mask) > 100);
        match &first {
            None => first = Some((a.name().to_string(), seen, out.counts)),
            Some((name, s0, c0)) => {
                let diff: Vec<_> = (0..seen.len())
                    .filter(|&k| s0[k] != seen[k])
                    .map(|k| {
                        (
                            k as u32 % W,
                            k as u32 / W,
                            s0[k],
                            seen[k],
                            reference(k as u32 % W, k as u32 / W),
                        )
                    })
                    .collect();
                assert!(
                    diff.is_empty(),
                    "{} and {name} see different pixels: {diff:?}",
                    a.name()
                );
                assert_eq!(*c0, out.counts, "{} and {name} trace other rays", a.name());
            }
        }
    }
    // The same scene opaque: the quad hides the floor under it and shadows it whole.
    let opaque = masked_scene("OPAQUE");
    assert!(!opaque.has_alpha_cutouts());
    let a = accel::build(Backend::default(), &opaque.geometries()).unwrap();
    let out = whitted::render::render(&opaque, a.as_ref(), &Default::default()).unwrap();
    let seen = classify(&out.film.rgb);
    let (_, masked, _) = first.unwrap();
    let mask_pixels = |v: &[Seen]| v.iter().filter(|&&c| c == Seen::Mask).count();
    assert!(mask_pixels(&seen) > mask_pixels(&masked));
}

/// Rejects the hits on triangle 0 of its mesh; panics on triangle 1 when `panics`.
struct RejectFirst {
    panics: bool,
}

impl HitFilter for RejectFirst {
    fn accept(&self, prim_id: u32, _u: f32, _v: f32) -> bool {
        if self.panics && prim_id == 1 {
            panic!("filter test panic on triangle 1");
        }
        prim_id != 0
    }
}

/// A quad in z = 1 (two triangles, filtered) in front of a quad in z = 0.
const FRONT: [Vec3; 4] = [
    Vec3::new(-1.0, -1.0, 1.0),
    Vec3::new(1.0, -1.0, 1.0),
    Vec3::new(1.0, 1.0, 1.0),
    Vec3::new(-1.0, 1.0, 1.0),
];
const BACK: [Vec3; 4] = [
    Vec3::new(-1.0, -1.0, 0.0),
    Vec3::new(1.0, -1.0, 0.0),
    Vec3::new(1.0, 1.0, 0.0),
    Vec3::new(-1.0, 1.0, 0.0),
];
const TRIS: [[u32; 3]; 2] = [[0, 1, 2], [0, 2, 3]];

fn filtered(filter: Arc<dyn HitFilter>) -> Vec<Geometry<'static>> {
    vec![
        Geometry {
            name: "front",
            positions: &FRONT,
            triangles: &TRIS,
            filter: Some(filter),
        },
        Geometry {
            name: "back",
            positions: &BACK,
            triangles: &TRIS,
            filter: None,
        },
    ]
}

/// Rays straight down through a grid over both quads (37 of them: packets end part-full).
fn grid_rays() -> Vec<Ray> {
    let mut rays = Vec::new();
    for j in 0..6 {
        for i in 0..6 {
            let p = Vec3::new(-0.9 + 0.35 * i as f32 + 0.013, -0.9 + 0.35 * j as f32, 3.0);
            rays.push(Ray::new(p, -Vec3::Z));
        }
    }
    rays.push(Ray::new(Vec3::new(0.5, -0.5, 3.0), -Vec3::Z));
    rays
}

/// Where the filter rejects, the ray reaches the back quad, on every backend and through
/// every Embree packet width, for closest hits and occlusion (a shadow ray stopping between
/// the quads sees only the front one, so it passes through a hole).
#[test]
fn filters_act_for_every_packet_width_and_backend() {
    use whitted::accel::Coherence;
    use whitted::embree::PacketWidth;
    let geoms = filtered(Arc::new(RejectFirst { panics: false }));
    let rays = grid_rays();
    let brute = accel::build(Backend::BRUTE, &geoms).unwrap();
    let want: Vec<_> = rays.iter().map(|r| brute.intersect(r)).collect();
    let n_rejected = want.iter().filter(|h| h.unwrap().geom_id == 1).count();
    assert!(
        n_rejected > 5 && n_rejected < rays.len() - 5,
        "{n_rejected}"
    );
    let short: Vec<Ray> = rays.iter().map(|r| Ray { tmax: 2.5, ..*r }).collect();
    let want_occ: Vec<bool> = want.iter().map(|h| h.unwrap().geom_id == 0).collect();
    for b in backends() {
        let a = accel::build(b, &geoms).unwrap();
        let got: Vec<_> = rays.iter().map(|r| a.intersect(r)).collect();
        let ids = |v: &[Option<whitted::accel::Hit>]| -> Vec<(u32, u32)> {
            v.iter()
                .map(|h| h.map_or((9, 9), |h| (h.geom_id, h.prim_id)))
                .collect()
        };
        assert_eq!(ids(&got), ids(&want), "{}", a.name());
        let occ: Vec<bool> = short.iter().map(|r| a.occluded(r)).collect();
        assert_eq!(occ, want_occ, "{}", a.name());
    }
    let embree = accel::embree::EmbreeBackend::build(Default::default(), &geoms).unwrap();
    for width in [
        PacketWidth::One,
        PacketWidth::Four,
        PacketWidth::Eight,
        PacketWidth::Sixteen,
    ] {
        let mut out = vec![None; rays.len()];
        embree
            .scene()
            .intersect_batch_width(&rays, &mut out, width, Coherence::Coherent);
        let ids: Vec<_> = out
            .iter()
            .map(|h| h.map(|h| (h.geom_id, h.prim_id)))
            .collect();
        let want_ids: Vec<_> = want
            .iter()
            .map(|h| h.map(|h| (h.geom_id, h.prim_id)))
            .collect();
        assert_eq!(ids, want_ids, "{width:?}");
        let mut occ = vec![false; rays.len()];
        embree
            .scene()
            .occluded_batch_width(&short, &mut occ, width, Coherence::Incoherent);
        assert_eq!(occ, want_occ, "{width:?}");
    }
}

/// A filter that panics inside Embree's traversal (and inside the Rust backends') is caught:
/// no crash, no unwinding into C, the hit kept, and the panic reported after the queries.
#[test]
fn a_panicking_filter_is_caught_and_reported() {
    let geoms = filtered(Arc::new(RejectFirst { panics: true }));
    let rays = grid_rays();
    for b in backends() {
        let a = accel::build(b, &geoms).unwrap();
        assert!(a.filter_failures().is_empty());
        let hits: Vec<_> = rays.iter().map(|r| a.intersect(r)).collect();
        let blocked = rays.iter().filter(|r| a.occluded(r)).count();
        assert!(blocked > 0, "{}", a.name());
        // Triangle 1's hits are kept (a panic accepts), triangle 0's rejected as asked.
        assert!(hits
            .iter()
            .any(|h| h.is_some_and(|h| (h.geom_id, h.prim_id) == (0, 1))));
        assert!(!hits
            .iter()
            .any(|h| h.is_some_and(|h| (h.geom_id, h.prim_id) == (0, 0))));
        let f = a.filter_failures();
        assert_eq!(f.len(), 1, "{}", a.name());
        assert_eq!(f[0].mesh, "front");
        assert!(f[0].panics > 0);
        assert!(f[0].message.contains("filter test panic"), "{}", f[0]);
        assert!(f[0].to_string().contains("mesh 'front' panicked"));
    }
}
