//! Malformed glTF: every broken file is one clear error naming the file and the JSON path
//! of the element at fault, never a panic; a sweep of truncated and corrupted GLB files
//! checks the "never a panic" part beyond the cases written out.

mod gltf_support;
mod scene_support;

use gltf_support::{mesh, Doc, F32, U8};
use scene_support::{assert_has, temp_dir};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use whitted::scene::{self, Limits, ModelOptions};

fn write(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// The error of loading `path`, which must fail.
fn err(path: &Path) -> String {
    match scene::load_model(path, &ModelOptions::default(), &Limits::default()) {
        Ok(_) => panic!("{} loaded", path.display()),
        Err(e) => e.to_string(),
    }
}

/// The error of a `.gltf` with `doc`'s buffer as a data URI and `rest`; the message must
/// name the file.
fn gltf_err(name: &str, doc: &Doc, rest: Value) -> String {
    let p = write(&temp_dir(name), "broken.gltf", doc.gltf(rest));
    let e = err(&p);
    assert!(e.contains("broken.gltf"), "{e}");
    e
}

const SQUARE: [[f32; 3]; 4] = [[0., 0., 0.], [1., 0., 0.], [1., 1., 0.], [0., 1., 0.]];
/// One triangle, for meshes without indices.
const TRI: [[f32; 3]; 3] = [[0., 0., 0.], [1., 0., 0.], [0., 1., 0.]];

/// Nodes and a scene placing mesh 0.
fn placed(meshes: Value) -> Value {
    json!({ "meshes": meshes, "nodes": [{ "mesh": 0 }], "scenes": [{ "nodes": [0] }] })
}

#[test]
fn an_index_out_of_range_names_the_primitive_s_indices() {
    let mut d = Doc::default();
    let pos = d.vec3(&SQUARE);
    let idx = d.indices(&[0, 1, 2, 0, 2, 9], U8);
    let e = gltf_err("index", &d, placed(json!([mesh(pos, Some(idx), None)])));
    assert_has(
        &e,
        &[
            "`meshes[0].primitives[0].indices`",
            "index 5 of accessors[1] is 9, but the primitive has 4 vertices",
            "expected indices below 4",
        ],
    );
}

#[test]
fn an_accessor_that_overruns_its_buffer_view_is_refused() {
    let mut d = Doc::default();
    let pos = d.vec3(&SQUARE);
    let idx = d.indices(&[0, 1, 2], U8);
    // Claim 5 vertices in a view of 4.
    d.accessors[pos]["count"] = json!(5);
    let e = gltf_err("overrun", &d, placed(json!([mesh(pos, Some(idx), None)])));
    assert_has(&e, &[
        "`meshes[0].primitives[0].attributes[\"POSITION\"]`",
        "accessors[0] (5 elements of 12 bytes, stride 12, from byte 0) ends at byte 60, past the 48 bytes of bufferViews[0]",
    ]);
    // An offset that pushes a right-sized accessor past the end.
    let mut d = Doc::default();
    let pos = d.vec3(&SQUARE);
    d.accessors[pos]["byteOffset"] = json!(4);
    let e = gltf_err("offset", &d, placed(json!([mesh(pos, None, None)])));
    assert_has(
        &e,
        &["attributes[\"POSITION\"]", "from byte 4) ends at byte 52"],
    );
}

#[test]
fn views_and_buffers_that_claim_more_than_their_data_are_refused() {
    let mut d = Doc::default();
    let pos = d.vec3(&SQUARE);
    d.views[0]["byteLength"] = json!(4096);
    d.accessors[pos]["count"] = json!(4);
    let e = gltf_err("view", &d, placed(json!([mesh(pos, None, None)])));
    // The view runs past the buffer's declared length: gltf-json or this reader refuses it.
    assert!(e.contains("bufferViews[0]"), "{e}");

    let d2 = {
        let mut d = Doc::default();
        d.vec3(&SQUARE);
        d
    };
    let mut doc = d2.json(placed(json!([mesh(0, None, None)])), None);
    doc["buffers"][0]["byteLength"] = json!(480);
    doc["buffers"][0]["uri"] = json!(format!(
        "data:application/octet-stream;base64,{}",
        base64::Engine::encode(&base64::engine::general_purpose::STANDARD, &d2.buffer)
    ));
    let p = write(
        &temp_dir("buflen"),
        "broken.gltf",
        serde_json::to_string(&doc).unwrap(),
    );
    assert_has(
        &err(&p),
        &[
            "`buffers[0].byteLength`",
            "declares 480 bytes, but its data has 48",
        ],
    );
}

#[test]
fn a_missing_buffer_file_names_the_buffer_and_the_path_tried() {
    let mut d = Doc::default();
    let pos = d.vec3(&TRI);
    let dir = temp_dir("missingbin");
    let text =
        serde_json::to_string(&d.json(placed(json!([mesh(pos, None, None)])), Some("gone.bin")))
            .unwrap();
    let e = err(&write(&dir, "broken.gltf", text));
    assert_has(
        &e,
        &[
            "`buffers[0]`",
            "cannot read",
            "gone.bin",
            "relative to the glTF file's folder",
        ],
    );
    // A .glb whose buffer has no uri but the file has no BIN chunk.
    let json_only = {
        let mut x = Doc::default();
        x.vec3(&TRI);
        let mut j =
            serde_json::to_vec(&x.json(placed(json!([mesh(0, None, None)])), None)).unwrap();
        while j.len() % 4 != 0 {
            j.push(b' ');
        }
        let mut out = b"glTF".to_vec();
        out.extend_from_slice(&2u32.to_le_bytes());
        out.extend_from_slice(&((20 + j.len()) as u32).to_le_bytes());
        out.extend_from_slice(&(j.len() as u32).to_le_bytes());
        out.extend_from_slice(b"JSON");
        out.extend_from_slice(&j);
        out
    };
    let e = err(&write(&dir, "nobin.glb", json_only));
    assert_has(&e, &["`buffers[0]`", "BIN chunk"]);
    // A data URI that is not base64.
    let text = serde_json::to_string(&d.json(
        placed(json!([mesh(pos, None, None)])),
        Some("data:text/plain,hello"),
    ))
    .unwrap();
    assert_has(
        &err(&write(&dir, "plain.gltf", text)),
        &["`buffers[0]`", "not base64"],
    );
}

#[test]
fn recursive_nodes_are_refused_with_the_cycle() {
    let mut d = Doc::default();
    let pos = d.vec3(&TRI);
    let e = gltf_err(
        "cycle",
        &d,
        json!({
            "meshes": [mesh(pos, None, None)],
            "nodes": [{ "children": [1], "mesh": 0 }, { "children": [2] }, { "children": [0] }],
            "scenes": [{ "nodes": [0] }]
        }),
    );
    assert_has(
        &e,
        &[
            "`nodes[2].children[0]`",
            "node 0 is its own descendant (nodes 0 → 1 → 2 → 0)",
        ],
    );
    // A node that is its own child.
    let e = gltf_err(
        "selfchild",
        &d,
        json!({
            "meshes": [mesh(pos, None, None)], "nodes": [{ "children": [0] }], "scenes": [{ "nodes": [0] }]
        }),
    );
    assert_has(&e, &["`nodes[0].children[0]`", "(nodes 0 → 0)"]);
}

#[test]
fn nan_and_infinite_values_are_refused_where_they_are() {
    // NaN in the binary position data.
    let mut d = Doc::default();
    let pos = d.vec3(&[[0., 0., 0.], [1., 0., 0.], [f32::NAN, 1., 0.]]);
    let e = gltf_err("nan", &d, placed(json!([mesh(pos, None, None)])));
    assert_has(
        &e,
        &[
            "`meshes[0].primitives[0].attributes[\"POSITION\"]`",
            "element 2 of accessors[0] is [NaN, 1, 0]",
            "finite",
        ],
    );
    let mut d = Doc::default();
    let pos = d.vec3(&[[0., 0., 0.], [1., f32::INFINITY, 0.], [0., 1., 0.]]);
    let e = gltf_err("inf", &d, placed(json!([mesh(pos, None, None)])));
    assert_has(&e, &["element 1 of accessors[0] is [1, inf, 0]"]);

    // JSON numbers beyond f32 arrive as infinities: a matrix, a translation.
    let mut d = Doc::default();
    let pos = d.vec3(&TRI);
    let text = d.gltf(json!({
        "meshes": [mesh(pos, None, None)],
        "nodes": [{ "mesh": 0, "matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 7e39,0,0,1] }],
        "scenes": [{ "nodes": [0] }]
    }));
    let e = err(&write(&temp_dir("infmatrix"), "broken.gltf", text));
    assert_has(&e, &["`nodes[0].matrix`", "not finite in f32"]);
    let text = d.gltf(json!({
        "meshes": [mesh(pos, None, None)],
        "nodes": [{ "mesh": 0, "translation": [0, -1e40, 0] }],
        "scenes": [{ "nodes": [0] }]
    }));
    assert_has(
        &err(&write(&temp_dir("inftrans"), "broken.gltf", text)),
        &["`nodes[0].translation`"],
    );
    // Finite per node, overflowing f32 once placed.
    let text = d.gltf(json!({
        "meshes": [mesh(pos, None, None)],
        "nodes": [{ "mesh": 0, "scale": [3e38, 3e38, 1] , "translation": [3e38, 0, 0]}],
        "scenes": [{ "nodes": [0] }]
    }));
    assert_has(
        &err(&write(&temp_dir("overflow"), "broken.gltf", text)),
        &["`nodes[0]`", "beyond f32's range"],
    );
}

#[test]
fn json_and_validation_errors_name_the_line_or_the_path() {
    let dir = temp_dir("json");
    let e = err(&write(
        &dir,
        "broken.gltf",
        "{\n  \"asset\": { \"version\": \"2.0\" },\n  \"nodes\": [ { \"mesh\": } ]\n}\n",
    ));
    assert_has(&e, &["broken.gltf:3:", "JSON cannot be read"]);

    let mut d = Doc::default();
    let pos = d.vec3(&TRI);
    let e = gltf_err(
        "refs",
        &d,
        json!({
            "meshes": [mesh(pos, None, None)], "nodes": [{ "mesh": 5 }], "scenes": [{ "nodes": [0] }]
        }),
    );
    assert_has(
        &e,
        &[
            "`nodes[0].mesh`",
            "refers to an element that does not exist",
        ],
    );

    let e = gltf_err(
        "required",
        &d,
        json!({
            "extensionsUsed": ["KHR_draco_mesh_compression"],
            "extensionsRequired": ["KHR_draco_mesh_compression"],
            "meshes": [mesh(pos, None, None)], "nodes": [{ "mesh": 0 }], "scenes": [{ "nodes": [0] }]
        }),
    );
    assert_has(
        &e,
        &[
            "`extensionsRequired[0] = \"KHR_draco_mesh_compression\"`",
            "names a required extension that is not supported",
        ],
    );
}

#[test]
fn attributes_of_the_wrong_type_and_uneven_triangle_lists_are_refused() {
    let mut d = Doc::default();
    let bytes: Vec<u8> = [0f32, 0., 1., 0., 0., 1.]
        .iter()
        .flat_map(|f| f.to_le_bytes())
        .collect();
    let pos = d.accessor(&bytes, F32, 3, "VEC2");
    d.accessors[pos]["min"] = json!([0, 0, 0]);
    d.accessors[pos]["max"] = json!([1, 1, 0]);
    let e = gltf_err("vec2", &d, placed(json!([mesh(pos, None, None)])));
    assert_has(
        &e,
        &[
            "attributes[\"POSITION\"]",
            "accessors[0] holds Vec2",
            "expected FLOAT VEC3",
        ],
    );

    let mut d = Doc::default();
    let pos = d.vec3(&SQUARE);
    let idx = d.indices(&[0, 1, 2, 3], U8);
    let e = gltf_err("uneven", &d, placed(json!([mesh(pos, Some(idx), None)])));
    assert_has(
        &e,
        &[
            "`meshes[0].primitives[0]`",
            "has 4 indices",
            "multiple of 3",
        ],
    );
}

#[test]
fn out_of_range_material_and_camera_values_name_their_key() {
    let mut d = Doc::default();
    let pos = d.vec3(&TRI);
    let e = gltf_err(
        "colour",
        &d,
        json!({
            "materials": [{ "name": "hot", "pbrMetallicRoughness": { "baseColorFactor": [2, 0, 0, 1] } }],
            "meshes": [mesh(pos, None, Some(0))], "nodes": [{ "mesh": 0 }], "scenes": [{ "nodes": [0] }]
        }),
    );
    assert_has(
        &e,
        &[
            "`materials[0].pbrMetallicRoughness.baseColorFactor`",
            "'hot' has 2",
            "[0, 1]",
        ],
    );
    let e = gltf_err(
        "ior",
        &d,
        json!({
            "extensionsUsed": ["KHR_materials_ior"],
            "materials": [{ "extensions": { "KHR_materials_ior": { "ior": 0.5 } } }],
            "meshes": [mesh(pos, None, Some(0))], "nodes": [{ "mesh": 0 }], "scenes": [{ "nodes": [0] }]
        }),
    );
    assert_has(&e, &["`materials[0].extensions.KHR_materials_ior.ior`"]);
    let e = gltf_err(
        "yfov",
        &d,
        json!({
            "cameras": [{ "type": "perspective", "perspective": { "yfov": 4.0, "znear": 0.1 } }],
            "meshes": [mesh(pos, None, None)], "nodes": [{ "mesh": 0 }, { "camera": 0, "translation": [0, 0, 5] }],
            "scenes": [{ "nodes": [0, 1] }]
        }),
    );
    assert_has(&e, &["`cameras[0].perspective.yfov`", "(0, π) radians"]);
    let e = gltf_err(
        "light",
        &d,
        json!({
            "extensionsUsed": ["KHR_lights_punctual"],
            "extensions": { "KHR_lights_punctual": { "lights": [{ "type": "point", "intensity": -3 }] } },
            "meshes": [mesh(pos, None, None)],
            "nodes": [{ "mesh": 0 }, { "extensions": { "KHR_lights_punctual": { "light": 0 } } }],
            "scenes": [{ "nodes": [0, 1] }]
        }),
    );
    assert_has(
        &e,
        &["`extensions.KHR_lights_punctual.lights[0].intensity`", "-3"],
    );
}

#[test]
fn other_extensions_are_refused_with_the_formats_accepted() {
    let p = write(&temp_dir("fbx"), "model.fbx", "x");
    assert_has(&err(&p), &["model.fbx", ".gltf, .glb or .obj"]);
    let p = temp_dir("absent").join("absent.glb");
    assert_has(&err(&p), &["absent.glb", "cannot read it"]);
}

#[test]
fn truncated_and_corrupted_glb_files_fail_cleanly() {
    let mut d = Doc::default();
    let pos = d.vec3(&SQUARE);
    let idx = d.indices(&[0, 1, 2, 0, 2, 3], U8);
    let glb = d.glb(placed(json!([mesh(pos, Some(idx), None)])));
    let dir = temp_dir("sweep");
    let path = dir.join("m.glb");
    let load = |bytes: &[u8]| {
        std::fs::write(&path, bytes).unwrap();
        scene::load_model(&path, &ModelOptions::default(), &Limits::default())
    };
    assert!(load(&glb).is_ok());
    // Every truncation: an error (or, for cuts inside trailing padding, a load), no panic.
    for len in 0..glb.len() {
        if let Err(e) = load(&glb[..len]) {
            assert!(e.to_string().contains("m.glb"), "{e}");
        }
    }
    // Corrupt each byte in turn (xor with a few patterns): never a panic.
    for i in 0..glb.len() {
        for x in [0x01u8, 0x80, 0xff] {
            let mut b = glb.clone();
            b[i] ^= x;
            let _ = load(&b);
        }
    }
}
