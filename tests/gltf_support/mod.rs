//! Small glTF 2.0 models written by the tests: a builder that packs vertex and index data
//! into one buffer (a base64 data URI, an external `.bin`, or a GLB's BIN chunk), with the
//! buffer views and accessors that describe it, and the rest of the document given as JSON.
#![allow(dead_code)]

use base64::Engine;
use serde_json::{json, Value};

/// glTF component types.
pub const U8: u32 = 5121;
pub const U16: u32 = 5123;
pub const U32: u32 = 5125;
pub const F32: u32 = 5126;

/// A document under construction: one buffer, its views and accessors.
#[derive(Default)]
pub struct Doc {
    pub buffer: Vec<u8>,
    pub views: Vec<Value>,
    pub accessors: Vec<Value>,
}

impl Doc {
    /// Appends `bytes` (4-byte aligned) as a new buffer view; returns its index.
    pub fn view(&mut self, bytes: &[u8]) -> usize {
        while self.buffer.len() % 4 != 0 {
            self.buffer.push(0);
        }
        self.views.push(json!({
            "buffer": 0, "byteOffset": self.buffer.len(), "byteLength": bytes.len()
        }));
        self.buffer.extend_from_slice(bytes);
        self.views.len() - 1
    }

    /// A raw accessor over a new view; returns its index.
    pub fn accessor(&mut self, bytes: &[u8], component: u32, count: usize, kind: &str) -> usize {
        let view = self.view(bytes);
        self.accessors.push(json!({
            "bufferView": view, "componentType": component, "count": count, "type": kind
        }));
        self.accessors.len() - 1
    }

    /// FLOAT VEC3 data (positions, normals), with the min/max that glTF requires of
    /// POSITION.
    pub fn vec3(&mut self, v: &[[f32; 3]]) -> usize {
        let bytes: Vec<u8> = v.iter().flatten().flat_map(|f| f.to_le_bytes()).collect();
        let i = self.accessor(&bytes, F32, v.len(), "VEC3");
        let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
        // Over the finite values, so that a test's NaN reaches the reader, not the validator.
        for p in v {
            for k in (0..3).filter(|&k| p[k].is_finite()) {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        if lo.iter().chain(&hi).all(|x| x.is_finite()) {
            self.accessors[i]["min"] = json!(lo);
            self.accessors[i]["max"] = json!(hi);
        }
        i
    }

    /// Indices of the given component type (`U8`, `U16`, `U32`).
    pub fn indices(&mut self, idx: &[u32], component: u32) -> usize {
        let bytes: Vec<u8> = match component {
            U8 => idx.iter().map(|&i| i as u8).collect(),
            U16 => idx.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect(),
            _ => idx.iter().flat_map(|&i| i.to_le_bytes()).collect(),
        };
        self.accessor(&bytes, component, idx.len(), "SCALAR")
    }

    /// The document's JSON: `rest` (meshes, nodes, scenes, ...) plus the asset, the buffer
    /// (`uri`: `Some` for a data URI or file, `None` for a GLB's BIN chunk), views and
    /// accessors.
    pub fn json(&self, rest: Value, uri: Option<&str>) -> Value {
        let mut doc = json!({
            "asset": { "version": "2.0" },
            "bufferViews": self.views,
            "accessors": self.accessors,
        });
        let mut buffer = json!({ "byteLength": self.buffer.len() });
        if let Some(uri) = uri {
            buffer["uri"] = json!(uri);
        }
        if !self.buffer.is_empty() {
            doc["buffers"] = json!([buffer]);
        }
        if let (Value::Object(d), Value::Object(r)) = (&mut doc, rest) {
            for (k, v) in r {
                d.insert(k, v);
            }
        }
        doc
    }

    /// A `.gltf` text with the buffer as a base64 data URI.
    pub fn gltf(&self, rest: Value) -> String {
        let uri = format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&self.buffer)
        );
        serde_json::to_string_pretty(&self.json(rest, Some(&uri))).unwrap()
    }

    /// A `.glb` file: the JSON chunk and the buffer as its BIN chunk.
    pub fn glb(&self, rest: Value) -> Vec<u8> {
        let mut json = serde_json::to_vec(&self.json(rest, None)).unwrap();
        while json.len() % 4 != 0 {
            json.push(b' ');
        }
        let mut bin = self.buffer.clone();
        while bin.len() % 4 != 0 {
            bin.push(0);
        }
        let total = 12 + 8 + json.len() + if bin.is_empty() { 0 } else { 8 + bin.len() };
        let mut out = Vec::new();
        out.extend_from_slice(b"glTF");
        out.extend_from_slice(&2u32.to_le_bytes());
        out.extend_from_slice(&(total as u32).to_le_bytes());
        out.extend_from_slice(&(json.len() as u32).to_le_bytes());
        out.extend_from_slice(b"JSON");
        out.extend_from_slice(&json);
        if !bin.is_empty() {
            out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
            out.extend_from_slice(b"BIN\0");
            out.extend_from_slice(&bin);
        }
        out
    }
}

/// One mesh of one triangle primitive, optionally with a material.
pub fn mesh(position: usize, indices: Option<usize>, material: Option<usize>) -> Value {
    let mut prim = json!({ "attributes": { "POSITION": position } });
    if let Some(i) = indices {
        prim["indices"] = json!(i);
    }
    if let Some(m) = material {
        prim["material"] = json!(m);
    }
    json!({ "primitives": [prim] })
}

/// The glTF text of a lit floor: a 40 × 40 quad in z = 0 (material 0, `material`), a camera
/// node at (0.3, 0.2, 4) looking down at it, and the `KHR_lights_punctual` lights `lights`
/// placed by the nodes `light_nodes`.
pub fn lit_floor(material: Value, lights: Value, light_nodes: Value) -> String {
    let mut d = Doc::default();
    let pos = d.vec3(&[
        [-20., -20., 0.],
        [20., -20., 0.],
        [20., 20., 0.],
        [-20., 20., 0.],
    ]);
    let idx = d.indices(&[0, 1, 2, 0, 2, 3], U8);
    let mut nodes = vec![
        json!({ "mesh": 0 }),
        json!({ "camera": 0, "translation": [0.3, 0.2, 4.0] }),
    ];
    let mut roots = vec![json!(0), json!(1)];
    for n in light_nodes.as_array().expect("light nodes as a JSON array") {
        roots.push(json!(nodes.len()));
        nodes.push(n.clone());
    }
    d.gltf(json!({
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": { "KHR_lights_punctual": { "lights": lights } },
        "materials": [material],
        "meshes": [mesh(pos, Some(idx), Some(0))],
        "cameras": [{ "type": "perspective", "perspective": { "yfov": 0.9, "znear": 0.01 } }],
        "nodes": nodes,
        "scenes": [{ "nodes": roots }]
    }))
}
