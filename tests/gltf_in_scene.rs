//! A TOML scene that names glTF files in `[[meshes]]`: with the file's own materials or the
//! entry's `material` override, node transforms applied before the entry's transform, and
//! clear errors for a missing or broken file.

mod gltf_support;
mod scene_support;

use glam::Vec3;
use gltf_support::{mesh, Doc, U8};
use scene_support::{assert_has, temp_dir};
use serde_json::json;
use std::path::Path;
use whitted::scene::{self, LightKind};

/// Writes a `.glb` with a unit square (z = 0) placed by a node translated by (0, 0, 2) and
/// scaled by 2, with a red glTF material, into `dir`.
fn write_glb(dir: &Path) {
    let mut d = Doc::default();
    let pos = d.vec3(&[[0., 0., 0.], [1., 0., 0.], [1., 1., 0.], [0., 1., 0.]]);
    let idx = d.indices(&[0, 1, 2, 0, 2, 3], U8);
    let glb = d.glb(json!({
        "materials": [{ "name": "red", "pbrMetallicRoughness": { "baseColorFactor": [0.8, 0.1, 0.1, 1], "metallicFactor": 0, "roughnessFactor": 1 } }],
        "meshes": [{ "name": "square", "primitives": mesh(pos, Some(idx), Some(0))["primitives"] }],
        "nodes": [{ "mesh": 0, "translation": [0, 0, 2], "scale": [2, 2, 2] }],
        "scenes": [{ "nodes": [0] }]
    }));
    std::fs::write(dir.join("square.glb"), glb).unwrap();
}

const HEAD: &str = "[camera]\nposition = [0.5, 0.5, 10]\nlook_at = [0.5, 0.5, 0]\n\n[[lights]]\nposition = [0, 0, 5]\nintensity = 10\n\n[materials.blue]\ndiffuse_color = [0.1, 0.1, 0.9]\n";

#[test]
fn a_gltf_mesh_comes_with_its_materials_or_the_entrys_override() {
    let dir = temp_dir("gltf-in-toml");
    write_glb(&dir);
    let own = scene::load_str(
        &format!(
            "{HEAD}\n[[meshes]]\nfile = \"square.glb\"\ntransform = {{ translate = [10, 0, 0] }}\n"
        ),
        &dir,
        "t.toml",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let s = &own.scene;
    assert_eq!(s.meshes.len(), 1);
    assert_eq!(s.meshes[0].name, "square.glb/square");
    // The node (scale 2, then up by 2), then the entry's translation.
    let lo = s.meshes[0]
        .positions
        .iter()
        .fold(Vec3::MAX, |a, &p| a.min(p));
    let hi = s.meshes[0]
        .positions
        .iter()
        .fold(Vec3::MIN, |a, &p| a.max(p));
    assert_eq!(
        (lo, hi),
        (Vec3::new(10.0, 0.0, 2.0), Vec3::new(12.0, 2.0, 2.0))
    );
    // The glTF material, mapped by the glTF table (k_d·O_d = ρ/π), beside the TOML's own.
    let m = &s.materials[s.meshes[0].material as usize];
    assert_eq!(m.name, "red");
    let rho = m.kd * m.diffuse_color;
    let want = Vec3::new(0.8, 0.1, 0.1) / std::f32::consts::PI;
    assert!((rho - want).abs().max_element() < 1e-6, "{rho} vs {want}");

    let over = scene::load_str(
        &format!("{HEAD}\n[[meshes]]\nfile = \"square.glb\"\nmaterial = \"blue\"\n"),
        &dir,
        "t.toml",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let s = &over.scene;
    assert_eq!(s.materials[s.meshes[0].material as usize].name, "blue");
    assert!(!s.materials.iter().any(|m| m.name == "red"));
    // It renders, lit by the TOML's light.
    let accel = whitted::accel::build(s.render.backend, &s.geometries()).unwrap();
    let mut small = s.clone();
    small.camera.width = 16;
    small.camera.height = 12;
    let out = whitted::render::render(&small, accel.as_ref(), &Default::default()).unwrap();
    assert!(out.counts.shadow[0] > 0);
}

#[test]
fn a_missing_or_broken_gltf_mesh_is_an_error_naming_it() {
    let dir = temp_dir("gltf-in-toml-bad");
    let e = scene::load_str(
        &format!("{HEAD}\n[[meshes]]\nfile = \"absent.glb\"\n"),
        &dir,
        "t.toml",
    )
    .expect_err("missing file");
    assert_has(
        &e.to_string(),
        &["t.toml:13:8", "meshes[0].file", "absent.glb"],
    );
    std::fs::write(dir.join("broken.gltf"), "{ \"asset\": { \"version\": \"2.0\" }, \"meshes\": [ { \"primitives\": [ { \"attributes\": { \"POSITION\": 7 } } ] } ] }").unwrap();
    let e = scene::load_str(
        &format!("{HEAD}\n[[meshes]]\nfile = \"broken.gltf\"\n"),
        &dir,
        "t.toml",
    )
    .expect_err("broken file");
    assert_has(
        &e.to_string(),
        &[
            "broken.gltf",
            "meshes[0].primitives[0].attributes[\"POSITION\"]",
        ],
    );
}

/// Writes `lit.glb` into `dir`: a floor quad, a camera node at (0.3, 0.2, 4) looking down,
/// a spot light and a directional light.
fn write_lit_glb(dir: &Path) {
    let mut d = Doc::default();
    let pos = d.vec3(&[[-5., -5., 0.], [5., -5., 0.], [5., 5., 0.], [-5., 5., 0.]]);
    let idx = d.indices(&[0, 1, 2, 0, 2, 3], U8);
    let glb = d.glb(json!({
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": { "KHR_lights_punctual": { "lights": [
            { "type": "spot", "name": "cone", "intensity": 30, "spot": { "outerConeAngle": 0.5 } },
            { "type": "directional", "name": "sun", "intensity": 0.5 }
        ] } },
        "meshes": [mesh(pos, Some(idx), None)],
        "cameras": [{ "type": "perspective", "perspective": { "yfov": 0.8, "znear": 0.01 } }],
        "nodes": [
            { "mesh": 0 },
            { "camera": 0, "translation": [0.3, 0.2, 4.0] },
            { "extensions": { "KHR_lights_punctual": { "light": 0 } }, "translation": [0, 0, 3] },
            { "extensions": { "KHR_lights_punctual": { "light": 1 } } }
        ],
        "scenes": [{ "nodes": [0, 1, 2, 3] }]
    }));
    std::fs::write(dir.join("lit.glb"), glb).unwrap();
}

#[test]
fn a_scene_takes_the_camera_and_lights_of_a_gltf_file_by_explicit_keys() {
    let dir = temp_dir("gltf-camera-lights");
    write_lit_glb(&dir);
    let toml = "[camera]\nfrom_model = \"lit.glb\"\nwidth = 32\nheight = 24\n\n[[lights]]\nfrom_model = \"lit.glb\"\nshadows = false\n\n[[lights]]\nposition = [1, 1, 1]\nintensity = 2\n\n[[meshes]]\nfile = \"lit.glb\"\n";
    let l = scene::load_str(toml, &dir, "t.toml").unwrap_or_else(|e| panic!("{e}"));
    let s = &l.scene;
    assert_eq!(s.camera.position, Vec3::new(0.3, 0.2, 4.0));
    let view = (s.camera.look_at - s.camera.position).normalize();
    assert!((view - -Vec3::Z).length() < 1e-6, "{view}");
    assert!((s.camera.fov_y_degrees - 0.8f32.to_degrees()).abs() < 1e-4);
    assert_eq!((s.camera.width, s.camera.height), (32, 24));
    assert_eq!(s.lights.len(), 3);
    assert_eq!(s.lights[0].name, "cone");
    assert_eq!(s.lights[0].position, Vec3::new(0.0, 0.0, 3.0));
    assert!(matches!(s.lights[0].kind, LightKind::Spot { .. }));
    assert!(matches!(s.lights[1].kind, LightKind::Directional { .. }));
    assert!(!s.lights[0].shadows && !s.lights[1].shadows && s.lights[2].shadows);
    assert_eq!(s.lights[2].position, Vec3::ONE);
    // It renders, lit by all three, without shadow rays from the model's lights.
    let accel = whitted::accel::build(s.render.backend, &s.geometries()).unwrap();
    let out = whitted::render::render(s, accel.as_ref(), &Default::default()).unwrap();
    assert_eq!(out.counts.shadow[0] + out.counts.shadow[1], 0);
    assert!(out.counts.shadow[2] > 0);
    // Without width and height, the model's camera gives the image size (640 × 480
    // without an aspect ratio).
    let l = scene::load_str(
        "[camera]\nfrom_model = \"lit.glb\"\nindex = 0\n\n[[meshes]]\nfile = \"lit.glb\"\n",
        &dir,
        "t.toml",
    )
    .unwrap();
    assert_eq!((l.scene.camera.width, l.scene.camera.height), (640, 480));
}

#[test]
fn taking_a_camera_or_lights_from_a_model_refuses_what_would_contradict_it() {
    let dir = temp_dir("gltf-camera-lights-bad");
    write_lit_glb(&dir);
    write_glb(&dir);
    let mesh = "\n[[meshes]]\nfile = \"lit.glb\"\n";
    let light = "\n[[lights]]\nposition = [1, 1, 1]\nintensity = 2\n";
    let cases: &[(String, &[&str])] = &[
        (
            format!("[camera]\nfrom_model = \"lit.glb\"\nposition = [0, 0, 1]\n{light}{mesh}"),
            &["t.toml:3:12", "`camera.position`", "no `position`: the model's camera gives it"],
        ),
        (
            format!("[camera]\nfrom_model = \"lit.glb\"\nindex = 3\n{light}{mesh}"),
            &["lit.glb", "camera.index 3 asks for a camera the model does not have (it has 1)"],
        ),
        (
            format!("[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\nindex = 0\n{light}{mesh}"),
            &["t.toml:4:9", "`camera.index`", "no `index` without `from_model`"],
        ),
        (
            format!("[camera]\nfrom_model = \"square.glb\"\n{light}{mesh}"),
            &["square.glb", "no perspective camera"],
        ),
        (
            format!("[camera]\nfrom_model = \"lit.obj\"\n{light}{mesh}"),
            &["t.toml:2:14", "`camera.from_model`", "a glTF file (.gltf or .glb)"],
        ),
        (
            format!("[camera]\nfrom_model = \"absent.glb\"\n{light}{mesh}"),
            &["t.toml:2:14", "camera.from_model", "absent.glb"],
        ),
        (
            format!("[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n\n[[lights]]\nfrom_model = \"lit.glb\"\nintensity = 3\n{mesh}"),
            &["t.toml:7:13", "`lights[0].intensity`", "no `intensity`: the model's lights give it"],
        ),
        (
            format!("[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n\n[[lights]]\nfrom_model = \"square.glb\"\n{mesh}"),
            &["t.toml:6:14", "`lights[0].from_model`", "('", "square.glb' has none)"],
        ),
        (
            format!("[camera]\nposition = [0, 0, 5]\n{light}{mesh}"),
            &["t.toml:1:1", "missing field `look_at`", "from_model"],
        ),
    ];
    for (toml, want) in cases {
        match scene::load_str(toml, &dir, "t.toml") {
            Ok(_) => panic!("loaded:\n{toml}"),
            Err(e) => assert_has(&e.to_string(), want),
        }
    }
}
