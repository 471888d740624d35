//! Writes a small alpha-tested scene for measuring the cost of cut-outs: a wall behind a
//! grid of leaf-like quads whose base colour texture has holes (`alphaMode: MASK`, or
//! `OPAQUE` for the same scene without cut-outs), as a `.gltf` with its buffer and texture
//! in data URIs.
//!
//! `cargo run --release --example foliage -- OUT.gltf [MASK|OPAQUE] [N]` (N × N quads,
//! default 16), then `whitted render OUT.gltf --backend ...`.

use base64::Engine;
use serde_json::json;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let out = args.get(1).map(String::as_str).unwrap_or("foliage.gltf");
    let mode = args.get(2).map(String::as_str).unwrap_or("MASK");
    let n: usize = args.get(3).map(|s| s.parse()).transpose()?.unwrap_or(16);
    let (mut pos, mut uv, mut idx) = (Vec::<f32>::new(), Vec::<f32>::new(), Vec::<u32>::new());
    let mut quad = |c: [f32; 4], corners: [[f32; 3]; 4]| {
        let base = (pos.len() / 3) as u32;
        for (k, p) in corners.iter().enumerate() {
            // Stood up (y and z swapped): a wall with the leaves in front of it, which the
            // default camera (looking along −z) sees whole.
            pos.extend_from_slice(&[p[0], p[2], p[1]]);
            let (s, t) = ([0.0, 1.0, 1.0, 0.0][k], [1.0, 1.0, 0.0, 0.0][k]);
            uv.extend_from_slice(&[c[0] + s * c[2], c[1] + t * c[3]]);
        }
        idx.extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
    };
    // The wall first (its texture coordinates land on an opaque texel), then the leaves:
    // tilted quads at staggered heights, each showing the whole hole pattern.
    let h = n as f32;
    quad(
        [0.1, 0.1, 0.0, 0.0],
        [[-h, 0.0, -h], [h, 0.0, -h], [h, 0.0, h], [-h, 0.0, h]],
    );
    // The wall's two triangles, six indices.
    let floor_tris = 6;
    for j in 0..n {
        for i in 0..n {
            let (x, z) = (2.0 * i as f32 - h + 1.0, 2.0 * j as f32 - h + 1.0);
            let y = 2.0 + ((i * 7 + j * 3) % 5) as f32 * 0.4;
            quad(
                [0.0, 0.0, 1.0, 1.0],
                [
                    [x - 0.9, y - 0.3, z - 0.9],
                    [x + 0.9, y + 0.3, z - 0.9],
                    [x + 0.9, y + 0.3, z + 0.9],
                    [x - 0.9, y - 0.3, z + 0.9],
                ],
            );
        }
    }
    // 8 × 8 texels: a ring of holes in each leaf.
    let mut img = image::RgbaImage::new(8, 8);
    for (x, y, p) in img.enumerate_pixels_mut() {
        let hole = (x + y) % 3 == 0 || x == 0 || y == 7;
        *p = image::Rgba([60, 140 + (x * 10) as u8, 40, if hole { 0 } else { 255 }]);
    }
    let mut png = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)?;
    let b64 = |b: &[u8]| base64::engine::general_purpose::STANDARD.encode(b);
    let bytes = |v: &[f32]| -> Vec<u8> { v.iter().flat_map(|f| f.to_le_bytes()).collect() };
    let mut buffer = bytes(&pos);
    let uv_at = buffer.len();
    buffer.extend(bytes(&uv));
    let idx_at = buffer.len();
    buffer.extend(idx.iter().flat_map(|i| i.to_le_bytes()));
    let (lo, hi) = pos
        .chunks(3)
        .fold(([f32::MAX; 3], [f32::MIN; 3]), |(mut l, mut u), p| {
            for k in 0..3 {
                l[k] = l[k].min(p[k]);
                u[k] = u[k].max(p[k]);
            }
            (l, u)
        });
    let verts = pos.len() / 3;
    let leaf_tris = idx.len() - floor_tris;
    let doc = json!({
        "asset": { "version": "2.0" },
        "buffers": [{ "byteLength": buffer.len(), "uri": format!("data:application/octet-stream;base64,{}", b64(&buffer)) }],
        "bufferViews": [
            { "buffer": 0, "byteOffset": 0, "byteLength": uv_at },
            { "buffer": 0, "byteOffset": uv_at, "byteLength": idx_at - uv_at },
            { "buffer": 0, "byteOffset": idx_at, "byteLength": idx.len() * 4 }
        ],
        "accessors": [
            { "bufferView": 0, "componentType": 5126, "count": verts, "type": "VEC3", "min": lo, "max": hi },
            { "bufferView": 1, "componentType": 5126, "count": verts, "type": "VEC2" },
            { "bufferView": 2, "componentType": 5125, "count": floor_tris, "type": "SCALAR" },
            { "bufferView": 2, "byteOffset": floor_tris * 4, "componentType": 5125, "count": leaf_tris, "type": "SCALAR" }
        ],
        "images": [{ "uri": format!("data:image/png;base64,{}", b64(&png)) }],
        "textures": [{ "source": 0 }],
        "materials": [
            { "name": "ground", "pbrMetallicRoughness": { "baseColorFactor": [0.8, 0.8, 0.8, 1], "metallicFactor": 0 } },
            { "name": "leaf", "alphaMode": mode, "doubleSided": true,
              "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 }, "metallicFactor": 0, "roughnessFactor": 0.8 } }
        ],
        "meshes": [{ "primitives": [
            { "attributes": { "POSITION": 0, "TEXCOORD_0": 1 }, "indices": 2, "material": 0 },
            { "attributes": { "POSITION": 0, "TEXCOORD_0": 1 }, "indices": 3, "material": 1 }
        ] }],
        "nodes": [{ "mesh": 0 }],
        "scenes": [{ "nodes": [0] }]
    });
    std::fs::write(out, serde_json::to_string(&doc)?)?;
    println!(
        "{out}: {} leaves ({} triangles, alphaMode {mode}) before a wall",
        n * n,
        leaf_tris / 3
    );
    Ok(())
}
