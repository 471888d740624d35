//! glTF 2.0 import: index types, primitive modes, the node hierarchy's transforms, cameras,
//! `KHR_lights_punctual` lights, the material table, recentring, resource limits and the
//! model rendered without a scene file, each on a small model written here.

mod gltf_support;
mod scene_support;

use glam::{DVec3, Vec3};
use gltf_support::{mesh, Doc, U16, U32, U8};
use scene_support::{assert_has, floor_point, temp_dir};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use whitted::scene::{self, Limits, LoadedScene, ModelOptions, ShadingModel};

/// Writes `bytes` as `dir/name` and returns the path.
fn write(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn load(path: &Path) -> LoadedScene {
    scene::load_model(path, &ModelOptions::default(), &Limits::default())
        .unwrap_or_else(|e| panic!("{e}"))
}

fn load_err(path: &Path, options: &ModelOptions) -> String {
    match scene::load_model(path, options, &Limits::default()) {
        Ok(_) => panic!("{} loaded", path.display()),
        Err(e) => e.to_string(),
    }
}

/// A `.gltf` in a fresh folder.
fn gltf(name: &str, doc: &Doc, rest: Value) -> PathBuf {
    write(&temp_dir(name), "model.gltf", doc.gltf(rest))
}

/// A unit square in z = 0, counter-clockwise seen from +z.
const SQUARE: [[f32; 3]; 4] = [[0., 0., 0.], [1., 0., 0.], [1., 1., 0.], [0., 1., 0.]];
const SQUARE_IDX: [u32; 6] = [0, 1, 2, 0, 2, 3];

/// A document with the square as mesh 0 (indices of `component`, or none).
fn square(component: Option<u32>) -> (Doc, Value) {
    let mut d = Doc::default();
    let pos = d.vec3(&SQUARE);
    let (pos, idx) = match component {
        Some(c) => (pos, Some(d.indices(&SQUARE_IDX, c))),
        None => {
            // Without indices every three vertices are a triangle.
            let flat: Vec<[f32; 3]> = SQUARE_IDX.iter().map(|&i| SQUARE[i as usize]).collect();
            (d.vec3(&flat), None)
        }
    };
    (d, mesh(pos, idx, None))
}

/// The positions of every triangle corner of the scene, in order.
fn corners(l: &LoadedScene) -> Vec<Vec3> {
    l.scene
        .meshes
        .iter()
        .flat_map(|m| {
            m.triangles
                .iter()
                .flatten()
                .map(|&i| m.positions[i as usize])
        })
        .collect()
}

#[test]
fn every_index_type_and_none_give_the_same_triangles() {
    let mut all = Vec::new();
    for c in [Some(U8), Some(U16), Some(U32), None] {
        let (d, m) = square(c);
        let l = load(&gltf(
            "index",
            &d,
            json!({
                "meshes": [m], "nodes": [{ "mesh": 0 }], "scenes": [{ "nodes": [0] }], "scene": 0
            }),
        ));
        assert_eq!(l.scene.meshes.len(), 1);
        assert_eq!(l.scene.meshes[0].triangles.len(), 2);
        all.push(corners(&l));
    }
    let want: Vec<Vec3> = SQUARE_IDX
        .iter()
        .map(|&i| Vec3::from(SQUARE[i as usize]))
        .collect();
    for c in &all {
        assert_eq!(c, &want);
    }
}

#[test]
fn glb_and_external_buffers_load_like_data_uris() {
    let (d, m) = square(Some(U16));
    let rest = json!({ "meshes": [m], "nodes": [{ "mesh": 0 }], "scenes": [{ "nodes": [0] }] });
    let from_uri = corners(&load(&gltf("uri", &d, rest.clone())));
    let dir = temp_dir("glb");
    let from_glb = corners(&load(&write(&dir, "model.glb", d.glb(rest.clone()))));
    // An external buffer, its name percent-encoded in the URI.
    write(&dir, "my data.bin", &d.buffer);
    let text = serde_json::to_string(&d.json(rest, Some("my%20data.bin"))).unwrap();
    let from_file = corners(&load(&write(&dir, "external.gltf", text)));
    assert_eq!(from_uri, from_glb);
    assert_eq!(from_uri, from_file);
}

#[test]
fn node_transforms_compose_trs_and_matrices_down_the_tree() {
    let (d, m) = square(Some(U8));
    // Parent: scale 2, then 90° about +y (x → −z), then translate (10, 0, 0). Child: a
    // column-major matrix translating by (0, 3, 0), applied first.
    let s = std::f32::consts::FRAC_1_SQRT_2;
    let l = load(&gltf(
        "trs",
        &d,
        json!({
            "meshes": [m],
            "nodes": [
                { "children": [1], "translation": [10, 0, 0], "rotation": [0, s, 0, s], "scale": [2, 2, 2] },
                { "mesh": 0, "matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,3,0,1] }
            ],
            "scenes": [{ "nodes": [0] }]
        }),
    ));
    let place = |p: Vec3| {
        let p = p + Vec3::new(0.0, 3.0, 0.0);
        let p = p * 2.0;
        Vec3::new(p.z, p.y, -p.x) + Vec3::new(10.0, 0.0, 0.0)
    };
    // The placed square (x = 10, y in [6, 8]) is far from the origin for its size: the scene
    // is recentred, so compare in the file's coordinates.
    let got: Vec<Vec3> = corners(&l)
        .iter()
        .map(|p| (p.as_dvec3() + l.origin).as_vec3())
        .collect();
    let want: Vec<Vec3> = SQUARE_IDX
        .iter()
        .map(|&i| place(Vec3::from(SQUARE[i as usize])))
        .collect();
    // The quaternion's components are rounded to f32 (√½ to 24 bits), so the rotation is
    // off by ~1e-7 relative; vertices are ~10 from the origin.
    for (g, w) in got.iter().zip(&want) {
        assert!((*g - *w).abs().max_element() < 1e-5, "{g} vs {w}");
    }
}

#[test]
fn a_mirroring_node_flips_the_winding_and_a_shared_mesh_is_placed_twice() {
    let (d, m) = square(Some(U8));
    let l = load(&gltf(
        "mirror",
        &d,
        json!({
            "meshes": [m],
            "nodes": [{ "mesh": 0 }, { "mesh": 0, "scale": [-1, 1, 1] }],
            "scenes": [{ "nodes": [0, 1] }]
        }),
    ));
    assert_eq!(l.scene.meshes.len(), 2);
    let (a, b) = (&l.scene.meshes[0], &l.scene.meshes[1]);
    assert_ne!(a.name, b.name, "every mesh named uniquely");
    let normal = |m: &whitted::scene::Mesh, t: usize| {
        let [i, j, k] = m.triangles[t].map(|i| m.positions[i as usize]);
        (j - i).cross(k - i).normalize()
    };
    // Both face +z: the mirror swapped the winding back.
    assert_eq!(normal(a, 0), Vec3::Z);
    assert_eq!(normal(b, 0), Vec3::Z);
    assert_eq!(b.positions[1], Vec3::new(-1.0, 0.0, 0.0));
}

#[test]
fn strips_and_fans_are_triangulated_and_other_modes_skipped_with_the_mesh_named() {
    let mut d = Doc::default();
    let pos = d.vec3(&SQUARE);
    // Strip 1 0 2 3 and fan 0 1 2 3 both cover the square, counter-clockwise.
    let strip = d.indices(&[1, 2, 0, 3], U8);
    let fan = d.indices(&[0, 1, 2, 3], U8);
    let lines = d.indices(&[0, 1, 1, 2], U8);
    let l = load(&gltf(
        "modes",
        &d,
        json!({
            "meshes": [
                { "primitives": [{ "attributes": { "POSITION": pos }, "indices": strip, "mode": 5 }] },
                { "primitives": [{ "attributes": { "POSITION": pos }, "indices": fan, "mode": 6 }] },
                { "name": "wires", "primitives": [{ "attributes": { "POSITION": pos }, "indices": lines, "mode": 1 }] }
            ],
            "nodes": [{ "mesh": 0 }, { "mesh": 1 }, { "mesh": 2 }],
            "scenes": [{ "nodes": [0, 1, 2] }]
        }),
    ));
    assert_eq!(l.scene.meshes.len(), 2);
    for m in &l.scene.meshes {
        assert_eq!(m.triangles.len(), 2);
        for t in &m.triangles {
            let [a, b, c] = t.map(|i| m.positions[i as usize]);
            assert_eq!((b - a).cross(c - a).normalize(), Vec3::Z, "{}", m.name);
        }
    }
    let w = l.warnings.join("\n");
    assert_has(
        &w,
        &[
            "mesh 'wires' (meshes[2])",
            "Lines",
            "only triangle primitives",
        ],
    );
}

#[test]
fn normals_are_read_and_turned_by_the_inverse_transpose() {
    let mut d = Doc::default();
    let pos = d.vec3(&SQUARE);
    let n = [1.0, 1.0, 0.0];
    let nrm = d.vec3(&[n; 4]);
    let idx = d.indices(&SQUARE_IDX, U8);
    let l = load(&gltf(
        "normals",
        &d,
        json!({
            "meshes": [{ "primitives": [{ "attributes": { "POSITION": pos, "NORMAL": nrm }, "indices": idx }] }],
            "nodes": [{ "mesh": 0, "scale": [2, 1, 1] }],
            "scenes": [{ "nodes": [0] }]
        }),
    ));
    let normals = l.scene.meshes[0].normals.as_ref().expect("normals kept");
    // A plane x + y = c squashed by 2 in x has normal ∝ (1/2, 1, 0).
    let want = Vec3::new(0.5, 1.0, 0.0).normalize();
    for got in normals {
        assert!((*got - want).length() < 1e-6, "{got}");
    }
}

/// The lit floor of `gltf_support::lit_floor` in a fresh folder.
fn lit_floor(material: Value, lights: Value, light_nodes: Value) -> PathBuf {
    write(
        &temp_dir("floor"),
        "model.gltf",
        gltf_support::lit_floor(material, lights, light_nodes),
    )
}

#[test]
fn a_point_light_in_candela_lights_a_rough_dielectric_as_the_table_says() {
    let base = Vec3::new(0.6, 0.3, 0.15);
    let path = lit_floor(
        json!({ "pbrMetallicRoughness": { "baseColorFactor": [0.6, 0.3, 0.15, 1], "metallicFactor": 0, "roughnessFactor": 1 } }),
        json!([{ "type": "point", "color": [1, 0.5, 0.25], "intensity": 8 }]),
        json!([{ "extensions": { "KHR_lights_punctual": { "light": 0 } }, "translation": [0.5, 0.25, 2.0] }]),
    );
    let mut l = load(&path);
    assert_eq!(l.scene.render.model, ShadingModel::Blinn);
    assert_eq!(l.scene.ambient, Vec3::ZERO, "glTF has no ambient light");
    assert_eq!(l.scene.lights.len(), 1);
    let light = &l.scene.lights[0];
    assert_eq!(light.intensity, Vec3::new(8.0, 4.0, 2.0));
    assert_eq!(light.position, Vec3::new(0.5, 0.25, 2.0));
    assert_eq!(
        light.attenuation,
        whitted::scene::Attenuation::INVERSE_SQUARE
    );
    l.scene.camera.width = 40;
    l.scene.camera.height = 32;
    l.scene.render.spp = 1;
    let s = &l.scene;
    let accel = whitted::accel::build(s.render.backend, &s.geometries()).unwrap();
    let out = whitted::render::render(s, accel.as_ref(), &Default::default()).unwrap();
    let i = Vec3::new(8.0, 4.0, 2.0);
    let mut checked = 0;
    for y in 0..s.camera.height {
        for x in 0..s.camera.width {
            let p = floor_point(s, x, y).unwrap();
            let d2 = (light.position - p).length_squared();
            let cos = light.position.z / d2.sqrt();
            // Diffuse ρ/π·E, plus the roughness-1 lobe: exponent 0, k_s·O_s = F0·8/(8π)
            // with F0 = 0.04, a constant (the model's highlight has no N·L factor).
            let want = i / d2
                * (base / std::f32::consts::PI * cos + Vec3::splat(0.04 / std::f32::consts::PI));
            let got = out.film.get(x, y);
            // f32 shading of O(1) values: a few ulps per operation.
            assert!(
                (got - want).abs().max_element() <= 2e-5 * want.max_element(),
                "pixel ({x},{y}): {got} vs {want}"
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 40 * 32);
}

#[test]
fn a_model_without_lights_gets_the_stated_default_light() {
    let path = lit_floor(json!({}), json!([]), json!([]));
    let l = load(&path);
    assert_eq!(l.scene.lights.len(), 1);
    let light = &l.scene.lights[0];
    // Up and to the right of the camera (at (0.3, 0.2, 4), looking down −z, up +y) by the
    // bounding sphere's radius (half the floor's diagonal, 20√2), intensity π·d² from the
    // model's centre.
    let r = 20.0 * 2f64.sqrt();
    let want = DVec3::new(0.3 + r, 0.2 + r, 4.0);
    assert!(
        (light.position.as_dvec3() - want).length() < 1e-5,
        "{}",
        light.position
    );
    let d2 = want.length_squared();
    let i = (std::f64::consts::PI * d2) as f32;
    assert_eq!(light.intensity, Vec3::splat(i));
    assert_eq!(l.scene.ambient, Vec3::splat(0.1));
    assert_has(
        &l.notes.join("\n"),
        &["the model has no lights", "camera: cameras[0]"],
    );
}

#[test]
fn materials_map_onto_phong_by_the_documented_table() {
    let mut d = Doc::default();
    let pos = d.vec3(&SQUARE);
    let idx = d.indices(&SQUARE_IDX, U8);
    let l = load(&gltf(
        "materials",
        &d,
        json!({
            "extensionsUsed": ["KHR_materials_emissive_strength", "KHR_materials_transmission", "KHR_materials_ior", "KHR_materials_clearcoat"],
            "materials": [
                { "name": "gold", "pbrMetallicRoughness": { "baseColorFactor": [1.0, 0.8, 0.4, 1], "metallicFactor": 1, "roughnessFactor": 0.2 } },
                { "name": "glass", "pbrMetallicRoughness": { "metallicFactor": 0, "roughnessFactor": 0 },
                  "extensions": { "KHR_materials_transmission": { "transmissionFactor": 0.9 }, "KHR_materials_ior": { "ior": 1.33 } } },
                { "name": "lamp", "emissiveFactor": [1, 0.5, 0], "extensions": { "KHR_materials_emissive_strength": { "emissiveStrength": 20 } } }
            ],
            "meshes": [mesh(pos, Some(idx), Some(0)), mesh(pos, Some(idx), Some(1)), mesh(pos, Some(idx), Some(2)), mesh(pos, Some(idx), None)],
            "nodes": [{ "mesh": 0 }, { "mesh": 1 }, { "mesh": 2 }, { "mesh": 3 }],
            "scenes": [{ "nodes": [0, 1, 2, 3] }]
        }),
    ));
    let by_name = |n: &str| {
        l.scene
            .materials
            .iter()
            .find(|m| m.name == n)
            .unwrap_or_else(|| panic!("{n}"))
    };
    let pi = std::f32::consts::PI;

    let gold = by_name("gold");
    // Metal: no diffuse; F0 = base; α = 0.04, n = 2/α² − 2 = 1248; k_s = max(F0)(n+8)/(8π);
    // k_r = max(base)·(1 − 2r) = 0.6.
    let alpha = 0.2f32 * 0.2;
    let n = 2.0 / (alpha * alpha) - 2.0;
    assert_eq!(gold.kd, 0.0);
    assert_eq!(gold.ka, 1.0);
    assert_eq!(gold.diffuse_color, Vec3::new(1.0, 0.8, 0.4));
    assert_eq!(gold.shininess, n);
    assert_eq!(gold.ks, (n + 8.0) / (8.0 * pi));
    assert_eq!(gold.specular_color, Vec3::new(1.0, 0.8, 0.4));
    assert!((gold.kr - 0.6).abs() < 1e-6, "{}", gold.kr);
    assert_eq!(gold.kt, 0.0);

    let glass = by_name("glass");
    // Dielectric, roughness 0: the capped exponent; 90% transmission, η = 1.33.
    assert_eq!(glass.kt, 0.9);
    assert_eq!(glass.ior, 1.33);
    assert!((glass.kd - 0.1 / pi).abs() < 1e-7);
    assert_eq!(glass.shininess, 1e4);
    assert_eq!(glass.ks, 0.04 * (1e4 + 8.0) / (8.0 * pi));
    assert_eq!(glass.kr, 0.0, "no mirror term for a dielectric");

    let lamp = by_name("lamp");
    assert_eq!(lamp.emission, Vec3::new(20.0, 10.0, 0.0));

    // The primitive without a material gets the glTF default: a white rough metal.
    let default = by_name("gltf-default");
    assert_eq!(default.kd, 0.0);
    // 8/(8π) in f32: within an ulp of 1/π.
    assert!((default.ks - 1.0 / pi).abs() < 1e-7);
    assert_eq!(default.shininess, 0.0);

    let w = l.warnings.join("\n");
    assert_has(&w, &["extension KHR_materials_clearcoat is not read"]);
    assert!(!w.contains("KHR_materials_ior"), "{w}");
}

#[test]
fn missing_textures_and_blend_are_warnings_and_the_factors_stand_in() {
    let mut d = Doc::default();
    let pos = d.vec3(&SQUARE);
    let idx = d.indices(&SQUARE_IDX, U8);
    let l = load(&gltf(
        "textured",
        &d,
        json!({
            "images": [{ "uri": "missing.png" }],
            "textures": [{ "source": 0 }],
            "materials": [
                { "name": "a", "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 }, "baseColorFactor": [0.5, 0.5, 0.5, 1], "metallicFactor": 0 } },
                { "name": "b", "emissiveTexture": { "index": 0 }, "alphaMode": "MASK" },
                { "name": "c", "alphaMode": "BLEND" }
            ],
            "meshes": [mesh(pos, Some(idx), Some(0)), mesh(pos, Some(idx), Some(1)), mesh(pos, Some(idx), Some(2))],
            "nodes": [{ "mesh": 0 }, { "mesh": 1 }, { "mesh": 2 }],
            "scenes": [{ "nodes": [0, 1, 2] }]
        }),
    ));
    // One warning per material and texture, naming both; the image is read once.
    let missing: Vec<&String> = l
        .warnings
        .iter()
        .filter(|w| w.contains("missing.png") && w.contains("cannot be used"))
        .collect();
    assert_eq!(missing.len(), 2, "{:?}", l.warnings);
    assert_has(
        missing[0],
        &[
            "materials[0].pbrMetallicRoughness.baseColorTexture",
            "material 'a'",
            "uses its factor instead",
        ],
    );
    assert_has(
        missing[1],
        &["materials[1].emissiveTexture", "material 'b'"],
    );
    let alpha: Vec<&String> = l
        .warnings
        .iter()
        .filter(|w| w.contains("alphaMode"))
        .collect();
    assert_eq!(alpha.len(), 1);
    assert_has(alpha[0], &["BLEND", "'c'", "rendered opaque"]);
    assert!(!alpha[0].contains("'b'"), "MASK is read: {}", alpha[0]);
    // MASK without a readable texture cuts by the factor's alpha alone (1: nothing cut).
    let b = &l.scene.materials[1];
    let cut = b.textures.alpha.as_ref().expect("MASK is a cut-out");
    assert_eq!((cut.factor, cut.cutoff), (1.0, 0.5));
    assert!(cut.texture.is_none() && b.textures.emission.is_none());
    // The factor stands in for the texture: k_d·O_d = ρ/π with ρ = 0.5.
    let a = &l.scene.materials[0];
    assert!((a.kd * a.diffuse_color.x - 0.5 / std::f32::consts::PI).abs() < 1e-7);
}

#[test]
fn cameras_come_from_their_nodes_and_camera_n_picks_one() {
    let (d, m) = square(Some(U8));
    let s = std::f32::consts::FRAC_1_SQRT_2;
    let path = gltf(
        "cameras",
        &d,
        json!({
            "meshes": [m],
            "cameras": [
                { "type": "orthographic", "orthographic": { "xmag": 1, "ymag": 1, "znear": 0.1, "zfar": 10 } },
                { "name": "main", "type": "perspective", "perspective": { "yfov": 0.5, "aspectRatio": 2.0, "znear": 0.1 } },
                { "name": "side", "type": "perspective", "perspective": { "yfov": 1.0, "znear": 0.1 } },
                { "name": "unused", "type": "perspective", "perspective": { "yfov": 1.0, "znear": 0.1 } }
            ],
            "nodes": [
                { "mesh": 0 },
                { "camera": 1, "translation": [0.5, 0.5, 5] },
                // Turned 90° about +y: looks down −x from x = 5.
                { "camera": 2, "translation": [5, 0.5, 0], "rotation": [0, s, 0, s] },
                { "camera": 0, "translation": [0, 0, 9] }
            ],
            "scenes": [{ "nodes": [0, 1, 2, 3] }]
        }),
    );
    let l = load(&path);
    let c = &l.scene.camera;
    assert_eq!(c.position, Vec3::new(0.5, 0.5, 5.0));
    assert_eq!((c.look_at - c.position).normalize(), Vec3::NEG_Z);
    assert!((c.fov_y_degrees - 0.5f32.to_degrees()).abs() < 1e-4);
    assert_eq!(
        (c.width, c.height),
        (960, 480),
        "aspect ratio 2 at 480 rows"
    );
    assert_has(
        &l.notes.join("\n"),
        &["cameras[1] 'main' on nodes[1]", "--camera N picks another"],
    );

    let side =
        scene::load_model(&path, &ModelOptions { camera: Some(2) }, &Limits::default()).unwrap();
    let c = &side.scene.camera;
    assert_eq!(c.position, Vec3::new(5.0, 0.5, 0.0));
    assert!(((c.look_at - c.position).normalize() - Vec3::NEG_X).length() < 1e-6);
    assert_eq!((c.width, c.height), (640, 480));

    assert_has(
        &l.warnings.join("\n"),
        &["orthographic cameras are not supported; not used: cameras[0]"],
    );
    let e = load_err(&path, &ModelOptions { camera: Some(0) });
    assert_has(
        &e,
        &[
            "`cameras[0]`",
            "orthographic",
            "only perspective cameras",
            "(1, 2)",
        ],
    );
    let e = load_err(&path, &ModelOptions { camera: Some(3) });
    assert_has(&e, &["`cameras[3]`", "'unused' is not placed by any node"]);
    let e = load_err(&path, &ModelOptions { camera: Some(7) });
    assert_has(&e, &["--camera 7", "it has 4"]);
}

#[test]
fn a_model_without_a_camera_is_framed_whole() {
    let (d, m) = square(Some(U8));
    let l = load(&gltf(
        "framed",
        &d,
        json!({
            "meshes": [m], "nodes": [{ "mesh": 0, "scale": [4, 2, 1] }], "scenes": [{ "nodes": [0] }]
        }),
    ));
    let s = &l.scene;
    let frame = s.camera.frame().unwrap();
    // The camera looks at the bounds' centre...
    let centre = Vec3::new(2.0, 1.0, 0.0);
    assert!(((s.camera.look_at - centre).length()) < 1e-5);
    // ...and every vertex projects inside the image.
    let fwd = (s.camera.look_at - s.camera.position).normalize();
    let right = fwd.cross(Vec3::Y).normalize();
    let up = right.cross(fwd);
    let half = (s.camera.fov_y_degrees.to_radians() * 0.5).tan();
    let aspect = s.camera.width as f32 / s.camera.height as f32;
    for p in &s.meshes[0].positions {
        let v = *p - s.camera.position;
        let (x, y) = (v.dot(right) / v.dot(fwd), v.dot(up) / v.dot(fwd));
        assert!(
            y.abs() < half && x.abs() < half * aspect,
            "{p} at ({x}, {y})"
        );
    }
    let _ = frame;
    assert_has(
        &l.notes.join("\n"),
        &["the model has no usable camera: framing its bounds"],
    );
}

#[test]
fn a_model_whose_only_camera_is_orthographic_is_framed_with_a_warning() {
    let (d, m) = square(Some(U8));
    let l = load(&gltf(
        "ortho",
        &d,
        json!({
            "meshes": [m],
            "cameras": [{ "type": "orthographic", "orthographic": { "xmag": 1, "ymag": 1, "znear": 0.1, "zfar": 10 } }],
            "nodes": [{ "mesh": 0 }, { "camera": 0, "translation": [0, 0, 5] }],
            "scenes": [{ "nodes": [0, 1] }]
        }),
    ));
    assert_has(
        &l.warnings.join("\n"),
        &["orthographic cameras are not supported; not used: cameras[0]"],
    );
    assert_has(&l.notes.join("\n"), &["no usable camera: framing"]);
}

#[test]
fn accessor_counts_are_bounded_before_anything_is_allocated() {
    let (mut d, m) = square(Some(U8));
    // The gltf crate refuses an accessor without a buffer view (the specification's "all
    // zeros"), whose count nothing else would bound.
    d.accessors.push(json!({ "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [0, 0, 0] }));
    let rest = json!({
        "meshes": [m, mesh(2, None, None)],
        "nodes": [{ "mesh": 0 }, { "mesh": 1 }],
        "scenes": [{ "nodes": [0, 1] }]
    });
    let e = load_err(&gltf("zeros", &d, rest.clone()), &ModelOptions::default());
    assert_has(&e, &["`accessors[2].bufferView`", "required but missing"]);
    // A count of 10^12 is refused as a resource limit, before its view is even looked at.
    d.accessors.pop();
    d.accessors[0]["count"] = json!(1_000_000_000_000u64);
    let rest = json!({ "meshes": [mesh(0, None, None)], "nodes": [{ "mesh": 0 }], "scenes": [{ "nodes": [0] }] });
    let e = load_err(&gltf("huge-count", &d, rest), &ModelOptions::default());
    assert_has(&e, &["element count of accessors[0]", "--max-triangles"]);
}

#[test]
fn a_far_away_model_is_recentred_in_f64() {
    let (d, m) = square(Some(U8));
    // 1e6 away: f32's spacing there is 0.0625, so rounding before the shift would move the
    // square's corners; placed in f64 and shifted first, they stay exact.
    let l = load(&gltf(
        "far",
        &d,
        json!({
            "meshes": [m],
            "nodes": [{ "children": [1], "translation": [1e6, 0, -2e6] }, { "mesh": 0, "translation": [0.3, 0.1, 0] }],
            "scenes": [{ "nodes": [0] }]
        }),
    ));
    assert_ne!(l.origin, DVec3::ZERO);
    let m = &l.scene.meshes[0];
    for (p, q) in m.positions.iter().zip(SQUARE) {
        let world = p.as_dvec3() + l.origin;
        let want = DVec3::from(q.map(f64::from))
            + DVec3::new(1e6 + f64::from(0.3f32), f64::from(0.1f32), -2e6);
        assert!((world - want).length() < 1e-6, "{world} vs {want}");
    }
    assert!(
        l.scene.camera.position.length() < 100.0,
        "the framing camera moved with it"
    );
}

#[test]
fn an_obj_renders_without_a_scene_file_too() {
    let dir = temp_dir("objmodel");
    let p = write(&dir, "tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    let l = load(&p);
    assert_eq!(l.scene.triangle_count(), 1);
    assert_eq!(l.scene.render.model, ShadingModel::Phong);
    assert_eq!(l.scene.lights.len(), 1);
    // OBJ's k_d·O_d is Kd itself: the default light's intensity is d², not π·d².
    let c = Vec3::new(0.5, 0.5, 0.0);
    let d2 = (l.scene.lights[0].position - c).length_squared();
    assert!((l.scene.lights[0].intensity.x / d2 - 1.0).abs() < 1e-5);
}

#[test]
fn limits_bound_placed_triangles_and_node_placements() {
    let (d, m) = square(Some(U8));
    let path = gltf(
        "limits",
        &d,
        json!({
            "meshes": [m.clone()], "nodes": [{ "mesh": 0 }, { "mesh": 0 }], "scenes": [{ "nodes": [0, 1] }]
        }),
    );
    let limits = Limits {
        max_triangles: 3,
        ..Limits::default()
    };
    let e = scene::load_model(&path, &ModelOptions::default(), &limits)
        .unwrap_err()
        .to_string();
    assert_has(
        &e,
        &[
            "triangle count over all placed meshes is 4",
            "--max-triangles",
        ],
    );

    // A chain of 40 nodes, each with two children that are the same node: 2^40 placements.
    let mut nodes: Vec<Value> = (0..40)
        .map(|i| json!({ "children": [i + 1, i + 1] }))
        .collect();
    nodes.push(json!({ "mesh": 0 }));
    let path = gltf(
        "dag",
        &d,
        json!({ "meshes": [m], "nodes": nodes, "scenes": [{ "nodes": [0] }] }),
    );
    let e = load_err(&path, &ModelOptions::default());
    // Counted before the walk: 2^41 − 1 placements, refused at once.
    assert_has(
        &e,
        &["node placements", "is 2199023255551", "--max-triangles"],
    );
}
