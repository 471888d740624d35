//! Light kinds in files: `[[lights]]` with `kind = "point" | "spot" | "directional"` and
//! its keys and errors in TOML scene files, and `KHR_lights_punctual` spot and directional
//! lights (and ranges) read from glTF files, placed by their nodes.

mod gltf_support;
mod scene_support;

use glam::Vec3;
use scene_support::{assert_has, err, load, temp_dir};
use serde_json::{json, Value};
use std::path::PathBuf;
use whitted::scene::{self, Attenuation, LightKind, Limits, ModelOptions};

/// A scene with a camera, the light table `light` and one triangle.
fn with_light(light: &str) -> String {
    format!(
        "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n\n[[lights]]\n{light}\n[[meshes]]\nfile = \"tri.obj\"\n"
    )
}

#[test]
fn toml_lights_of_every_kind_load_with_their_keys() {
    let l = load(&with_light(
        "intensity = 1\nposition = [0, 0, 3]\n\n[[lights]]\nkind = \"spot\"\nposition = [1, 2, 3]\ndirection = [0, 0, -2]\ninner_angle = 10\nouter_angle = 25\nintensity = 4\nattenuation = { quadratic = 1, clamp = false }\nrange = 8\n\n[[lights]]\nname = \"sun\"\nkind = \"directional\"\ndirection = [1, 0, -1]\nintensity = 2\nshadows = false\n",
    ))
    .unwrap_or_else(|e| panic!("{e}"));
    let lights = &l.scene.lights;
    assert_eq!(lights.len(), 3);
    assert_eq!(lights[0].kind, LightKind::Point);
    assert_eq!(lights[0].range, None);
    assert_eq!(
        lights[1].kind,
        LightKind::Spot {
            direction: -Vec3::Z,
            inner_degrees: 10.0,
            outer_degrees: 25.0
        }
    );
    assert_eq!(lights[1].range, Some(8.0));
    assert_eq!(lights[1].attenuation, Attenuation::INVERSE_SQUARE);
    let s = std::f32::consts::FRAC_1_SQRT_2;
    match lights[2].kind {
        LightKind::Directional { direction } => {
            assert!(
                (direction - Vec3::new(s, 0.0, -s)).length() < 1e-6,
                "{direction}"
            )
        }
        k => panic!("{k:?}"),
    }
    assert_eq!(lights[2].attenuation, Attenuation::default());
    assert!(!lights[2].shadows);
    // A spot light's angles default to the glTF defaults, 0 and 45 degrees.
    let l = load(&with_light(
        "kind = \"spot\"\nposition = [0, 0, 1]\ndirection = [0, 0, -1]\nintensity = 1\n",
    ))
    .unwrap();
    assert_eq!(
        l.scene.lights[0].kind,
        LightKind::Spot {
            direction: -Vec3::Z,
            inner_degrees: 0.0,
            outer_degrees: 45.0
        }
    );
}

#[test]
fn toml_light_keys_are_refused_where_the_kind_does_not_take_them() {
    let cases: &[(&str, &[&str])] = &[
        (
            "kind = \"cone\"\nposition = [0, 0, 1]\nintensity = 1\n",
            &["t.toml:6:8", "lights[0].kind", "`cone`", "`point`", "`spot`", "`directional`"],
        ),
        (
            "kind = \"directional\"\ndirection = [0, 0, -1]\nintensity = 1\nattenuation = { constant = 1, quadratic = 1 }\n",
            &["t.toml:9:15", "`lights[0].attenuation`", "no `attenuation` on a directional light", "does not fall off with distance", "`direction`"],
        ),
        (
            "kind = \"directional\"\nposition = [0, 0, 1]\ndirection = [0, 0, -1]\nintensity = 1\n",
            &["t.toml:7:12", "`lights[0].position`", "no `position` on a directional light"],
        ),
        (
            "kind = \"directional\"\ndirection = [0, 0, -1]\nintensity = 1\nrange = 3\n",
            &["t.toml:9:9", "`lights[0].range`", "no `range` on a directional light"],
        ),
        (
            "kind = \"directional\"\nintensity = 1\n",
            &["t.toml:5:1", "`lights[0].direction`", "missing", "the direction a directional light's light travels"],
        ),
        (
            "kind = \"spot\"\nposition = [0, 0, 1]\ndirection = [0, 0, 0]\nintensity = 1\n",
            &["t.toml:8:13", "`lights[0].direction` = [0, 0, 0]", "non-zero", "the cone's axis"],
        ),
        (
            "position = [0, 0, 1]\ndirection = [0, 0, -1]\nintensity = 1\n",
            &["t.toml:7:13", "no `direction` on a point light", "kind = \"spot\""],
        ),
        (
            "position = [0, 0, 1]\nintensity = 1\nouter_angle = 30\n",
            &["t.toml:8:15", "no `outer_angle` on a point light", "only spot lights have a cone"],
        ),
        (
            "kind = \"spot\"\ndirection = [0, 0, -1]\nintensity = 1\n",
            &["`lights[0].position`", "a position [x, y, z] for a spot light"],
        ),
        (
            "kind = \"spot\"\nposition = [0, 0, 1]\ndirection = [0, 0, -1]\ninner_angle = 30\nouter_angle = 30\nintensity = 1\n",
            &["t.toml:9:15", "`lights[0].inner_angle` = 30", "below the outer angle 30"],
        ),
        (
            "kind = \"spot\"\nposition = [0, 0, 1]\ndirection = [0, 0, -1]\nouter_angle = 95\nintensity = 1\n",
            &["t.toml:9:15", "`lights[0].outer_angle` = 95", "in (0, 90]"],
        ),
        (
            "position = [0, 0, 1]\nintensity = 1\nrange = 0\n",
            &["t.toml:8:9", "`lights[0].range` = 0", "a finite distance > 0"],
        ),
    ];
    for (light, want) in cases {
        let e = err(&with_light(light));
        assert_has(&e, want);
    }
}

/// The lit floor of `gltf_support::lit_floor` (a default material) in a fresh folder.
fn lit_floor(lights: Value, light_nodes: Value) -> PathBuf {
    let path = temp_dir("lights").join("model.gltf");
    std::fs::write(
        &path,
        gltf_support::lit_floor(json!({}), lights, light_nodes),
    )
    .unwrap();
    path
}

/// A rotation of −90° about +x as a glTF quaternion `[x, y, z, w]`: it turns the node's −z
/// (its light's direction) to world −y.
const TILT: [f32; 4] = [
    -std::f32::consts::FRAC_1_SQRT_2,
    0.0,
    0.0,
    std::f32::consts::FRAC_1_SQRT_2,
];

#[test]
fn gltf_spot_and_directional_lights_are_placed_by_their_nodes() {
    let path = lit_floor(
        json!([
            { "type": "spot", "name": "cone", "color": [1, 0.5, 0.25], "intensity": 8, "range": 12,
              "spot": { "innerConeAngle": 0.2, "outerConeAngle": 0.6 } },
            { "type": "directional", "name": "sun", "intensity": 2, "range": 5 },
            { "type": "point", "name": "bulb", "intensity": 3, "range": 10 },
            { "type": "spot", "name": "default cone", "intensity": 1, "spot": {} }
        ]),
        json!([
            { "extensions": { "KHR_lights_punctual": { "light": 0 } }, "translation": [1, 2, 3], "scale": [5, 5, 5] },
            { "extensions": { "KHR_lights_punctual": { "light": 1 } }, "rotation": TILT, "translation": [7, 7, 7] },
            { "extensions": { "KHR_lights_punctual": { "light": 2 } }, "translation": [0, 0, 1] },
            { "extensions": { "KHR_lights_punctual": { "light": 3 } }, "translation": [0, 0, 2] }
        ]),
    );
    let l = scene::load_model(&path, &ModelOptions::default(), &Limits::default())
        .unwrap_or_else(|e| panic!("{e}"));
    let lights = &l.scene.lights;
    assert_eq!(lights.len(), 4);
    let (cone, sun, bulb) = (&lights[0], &lights[1], &lights[2]);
    // Candela as W/sr, times the colour; the node's scale does not shape the cone.
    assert_eq!(cone.intensity, Vec3::new(8.0, 4.0, 2.0));
    assert_eq!(cone.position, Vec3::new(1.0, 2.0, 3.0));
    assert_eq!(cone.range, Some(12.0));
    assert_eq!(cone.attenuation, Attenuation::INVERSE_SQUARE);
    match cone.kind {
        LightKind::Spot {
            direction,
            inner_degrees,
            outer_degrees,
        } => {
            assert_eq!(direction, -Vec3::Z);
            assert!((inner_degrees - 0.2f32.to_degrees()).abs() < 1e-5);
            assert!((outer_degrees - 0.6f32.to_degrees()).abs() < 1e-5);
        }
        k => panic!("{k:?}"),
    }
    // Lux as W/m²; no falloff, and the range of a directional light is ignored (warned).
    assert_eq!(sun.intensity, Vec3::splat(2.0));
    assert_eq!(sun.attenuation, Attenuation::default());
    assert_eq!(sun.range, None);
    match sun.kind {
        LightKind::Directional { direction } => {
            assert!(
                (direction - Vec3::new(0.0, -1.0, 0.0)).length() < 1e-6,
                "{direction}"
            )
        }
        k => panic!("{k:?}"),
    }
    assert_eq!(bulb.kind, LightKind::Point);
    assert_eq!(bulb.range, Some(10.0));
    // The specification's default cone: 0 to π/4.
    assert_eq!(
        lights[3].kind,
        LightKind::Spot {
            direction: -Vec3::Z,
            inner_degrees: 0.0,
            outer_degrees: 45.0
        }
    );
    let w = l.warnings.join("\n");
    assert!(!w.contains("skipped"), "{w}");
    assert_has(&w, &["lights[1] 'sun': its range 5 is ignored"]);
    assert_has(
        &l.notes.join("\n"),
        &["the model's 4 light(s) (1 point, 2 spot, 1 directional)"],
    );
}

#[test]
fn gltf_lights_with_bad_cones_or_ranges_are_errors_at_their_json_path() {
    let cases = [
        (
            json!({ "type": "spot", "intensity": 1, "spot": { "innerConeAngle": 0.5, "outerConeAngle": 0.5 } }),
            "extensions.KHR_lights_punctual.lights[0].spot.innerConeAngle",
        ),
        (
            json!({ "type": "spot", "intensity": 1, "spot": { "outerConeAngle": 2.0 } }),
            "extensions.KHR_lights_punctual.lights[0].spot.outerConeAngle",
        ),
        (
            json!({ "type": "point", "intensity": 1, "range": -1 }),
            "extensions.KHR_lights_punctual.lights[0].range",
        ),
    ];
    for (light, at) in cases {
        let path = lit_floor(
            json!([light]),
            json!([{ "extensions": { "KHR_lights_punctual": { "light": 0 } } }]),
        );
        match scene::load_model(&path, &ModelOptions::default(), &Limits::default()) {
            Ok(_) => panic!("{light} loaded"),
            Err(e) => assert_has(&e.to_string(), &[at]),
        }
    }
}

#[test]
fn a_gltf_directional_light_renders_its_irradiance_times_the_brdf() {
    // The floor's material is glTF's default (white, metallic 1, roughness 1): no diffuse
    // term and a constant lobe k_s·O_s = F0/π = 1/π (without N·L), so L = E/π with E = 2 lux
    // read as W/m², lit straight down (the node's −z).
    let path = lit_floor(
        json!([{ "type": "directional", "intensity": 2 }]),
        json!([{ "extensions": { "KHR_lights_punctual": { "light": 0 } }, "rotation": [0.0, 0.0, 0.0, 1.0] }]),
    );
    let mut l = scene::load_model(&path, &ModelOptions::default(), &Limits::default()).unwrap();
    l.scene.camera.width = 24;
    l.scene.camera.height = 16;
    l.scene.render.spp = 1;
    let s = &l.scene;
    let accel = whitted::accel::build(s.render.backend, &s.geometries()).unwrap();
    let out = whitted::render::render(s, accel.as_ref(), &Default::default()).unwrap();
    let pi = std::f32::consts::PI;
    let want = 2.0 / pi;
    for y in 0..16 {
        for x in 0..24 {
            let got = out.film.get(x, y);
            // f32 shading of O(1) values.
            assert!(
                (got - Vec3::splat(want)).abs().max_element() <= 2e-6,
                "({x},{y}): {got} vs {want}"
            );
        }
    }
    assert_eq!(out.counts.shadow[0], 24 * 16);
}
