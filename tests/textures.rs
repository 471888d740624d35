//! Textures on real files: glTF base colour and emissive textures (a PNG in a data URI, a
//! JPEG in a GLB buffer view), the sampler's wrap modes, OBJ/MTL `map_Kd` with `-s`/`-o`,
//! and missing or unreadable textures. Rendered pixels are compared with a reference lookup
//! written in the test (`texture_support`): bilinear filtering of sRGB-decoded texels.

mod gltf_support;
mod scene_support;
mod texture_support;

use base64::Engine;
use glam::{Vec2, Vec3};
use gltf_support::{Doc, F32, U8};
use scene_support::{assert_has, temp_dir};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use texture_support::{max_diff, Img, CLAMP, MIRRORED, REPEAT};
use whitted::accel;
use whitted::render::{RenderOptions, RenderOutput};
use whitted::scene::{self, Camera, Limits, LoadedScene, ModelOptions};

/// Pixels per side of the test images.
const N: u32 = 24;

/// Agreement with the reference lookup. The hit's texture coordinates come from f32
/// barycentrics of an f32 ray (relative error about 1e-6 of the coordinate span, at most 3
/// here), and a texture 4 texels wide turns that into colour through gradients of at most
/// about 4 per unit: errors near 1e-5. 1e-3 leaves room and is still far below what a wrong
/// texel, a missing sRGB decoding (0.2 and more at mid-grey) or unfiltered lookup would give.
const TOLERANCE: f32 = 1e-3;

fn load(path: &Path) -> LoadedScene {
    scene::load_model(path, &ModelOptions::default(), &Limits::default())
        .unwrap_or_else(|e| panic!("{e}"))
}

/// The unit square in z = 0 with texture coordinates `uv0 + span · (x, 1 − y)` (glTF's `v`
/// runs down the image), as the only mesh, with material 0.
fn textured_square(d: &mut Doc, uv0: Vec2, span: f32) -> Value {
    let pos = d.vec3(&[[0., 0., 0.], [1., 0., 0.], [1., 1., 0.], [0., 1., 0.]]);
    let uvs: Vec<u8> = [[0., 0.], [1., 0.], [1., 1.], [0., 1.]]
        .iter()
        .flat_map(|&[x, y]: &[f32; 2]| {
            let uv = uv0 + span * Vec2::new(x, 1.0 - y);
            [uv.x, uv.y]
        })
        .flat_map(f32::to_le_bytes)
        .collect();
    let tex = d.accessor(&uvs, F32, 4, "VEC2");
    let idx = d.indices(&[0, 1, 2, 0, 2, 3], U8);
    json!({ "primitives": [{
        "attributes": { "POSITION": pos, "TEXCOORD_0": tex },
        "indices": idx,
        "material": 0
    }] })
}

/// Renders the loaded square seen head-on, filling an `N × N` image exactly (pixel
/// `(i, j)` sees the point `((i + ½)/N, 1 − (j + ½)/N)` of the square), one sample per
/// pixel at its centre, with the albedo layer.
fn render_square(l: &mut LoadedScene) -> RenderOutput {
    let s = &mut l.scene;
    let (lo, hi) = s.bounds().unwrap();
    let c = (lo + hi) / 2.0;
    let half = (hi.x - lo.x) / 2.0;
    s.camera = Camera {
        position: c + Vec3::new(0.0, 0.0, half),
        look_at: c,
        up: Vec3::Y,
        fov_y_degrees: 90.0,
        width: N,
        height: N,
    };
    s.render.spp = 1;
    let a = accel::build(s.render.backend, &s.geometries()).unwrap();
    let opts = RenderOptions {
        aovs: true,
        ..Default::default()
    };
    whitted::render::render(s, a.as_ref(), &opts).unwrap()
}

/// The texture coordinates pixel `(i, j)` sees on a square mapped by `uv0`, `span`.
fn pixel_uv(i: u32, j: u32, uv0: Vec2, span: f32) -> Vec2 {
    uv0 + span * Vec2::new((i as f32 + 0.5) / N as f32, (j as f32 + 0.5) / N as f32)
}

/// Asserts that `got(i, j)` is `want(uv)` at every pixel.
fn assert_pixels(
    what: &str,
    got: impl Fn(usize) -> Vec3,
    want: impl Fn(Vec2) -> Vec3,
    map: (Vec2, f32),
) {
    let mut worst = 0.0f32;
    for j in 0..N {
        for i in 0..N {
            let uv = pixel_uv(i, j, map.0, map.1);
            let (g, w) = (got((j * N + i) as usize), want(uv));
            let d = max_diff(g, w);
            assert!(
                d <= TOLERANCE,
                "{what}: pixel ({i}, {j}) at uv {uv}: rendered {g}, reference {w}"
            );
            worst = worst.max(d);
        }
    }
    eprintln!("{what}: largest difference {worst:e}");
}

fn data_uri(mime: &str, bytes: &[u8]) -> String {
    format!(
        "data:{mime};base64,{}",
        base64::engine::general_purpose::STANDARD.encode(bytes)
    )
}

/// An emissive texture (PNG in a data URI) on a black, non-reflecting square: each pixel's
/// radiance is the bilinear, sRGB-decoded lookup, for every wrap mode.
#[test]
fn emissive_png_texture_pixels_match_the_texture_in_every_wrap_mode() {
    let img = Img::distinct(4, 4, |_, _| 255);
    for (uv0, span, wrap) in [
        (Vec2::ZERO, 1.0, (REPEAT, REPEAT)),
        (Vec2::new(-1.0, -1.0), 3.0, (MIRRORED, CLAMP)),
        (Vec2::new(-0.5, 0.25), 2.0, (REPEAT, MIRRORED)),
        (Vec2::new(-1.0, -0.5), 3.0, (CLAMP, REPEAT)),
    ] {
        let mut d = Doc::default();
        let m = textured_square(&mut d, uv0, span);
        let text = d.gltf(json!({
            "images": [{ "uri": data_uri("image/png", &img.png()) }],
            "samplers": [{ "wrapS": wrap.0, "wrapT": wrap.1 }],
            "textures": [{ "source": 0, "sampler": 0 }],
            "materials": [{
                "name": "glow",
                "pbrMetallicRoughness": { "baseColorFactor": [0, 0, 0, 1], "metallicFactor": 1 },
                "emissiveFactor": [1, 1, 1],
                "emissiveTexture": { "index": 0 }
            }],
            "meshes": [m],
            "nodes": [{ "mesh": 0 }],
            "scenes": [{ "nodes": [0] }]
        }));
        let path = temp_dir("tex-emissive").join("m.gltf");
        std::fs::write(&path, text).unwrap();
        let mut l = load(&path);
        assert!(
            !l.warnings.iter().any(|w| w.contains("texture")),
            "{:?}",
            l.warnings
        );
        let t = l.scene.materials[0].textures.emission.as_ref().unwrap();
        assert_eq!((t.image.width, t.image.height, t.image.srgb), (4, 4, true));
        let out = render_square(&mut l);
        assert!(out.effects.textures);
        // What `whitted info` prints.
        let report = out.effects.report();
        let line = report.lines().find(|l| l.contains("textures")).unwrap();
        assert!(line.contains(" on ") && line.contains("needed"), "{line}");
        assert_pixels(
            &format!("wrap {wrap:?}"),
            |k| out.film.rgb[k],
            |uv| img.sample(uv, wrap).truncate(),
            (uv0, span),
        );
    }
}

/// A base colour texture (a JPEG embedded in a GLB buffer view): the albedo layer is the
/// textured `k_d·O_d`, the base colour over π.
#[test]
fn jpeg_base_colour_in_a_glb_is_the_albedo_layer() {
    let (jpeg, decoded) = Img::distinct(8, 4, |_, _| 255).jpeg();
    let mut d = Doc::default();
    let m = textured_square(&mut d, Vec2::ZERO, 1.0);
    let view = d.view(&jpeg);
    let glb = d.glb(json!({
        "images": [{ "bufferView": view, "mimeType": "image/jpeg" }],
        "textures": [{ "source": 0 }],
        "materials": [{
            "name": "painted",
            "pbrMetallicRoughness": {
                "baseColorFactor": [1, 1, 1, 1], "metallicFactor": 0,
                "baseColorTexture": { "index": 0 }
            }
        }],
        "meshes": [m],
        "nodes": [{ "mesh": 0 }],
        "scenes": [{ "nodes": [0] }]
    }));
    let path = temp_dir("tex-jpeg").join("m.glb");
    std::fs::write(&path, glb).unwrap();
    let mut l = load(&path);
    let out = render_square(&mut l);
    let albedo = &out.film.aovs.as_ref().unwrap().albedo;
    let pi = std::f32::consts::PI;
    assert_pixels(
        "jpeg albedo",
        |k| albedo[k],
        |uv| decoded.sample(uv, (REPEAT, REPEAT)).truncate() / pi,
        (Vec2::ZERO, 1.0),
    );
}

/// An OBJ quad with `vt` and an MTL with `map_Kd -s 2 2 1 -o 0.25 0 -bm 1 tex.png`: the
/// texture coordinates are scaled and offset, and `-bm` is warned about by name.
#[test]
fn obj_map_kd_with_scale_and_offset() {
    let img = Img::distinct(4, 4, |_, _| 255);
    let dir = temp_dir("tex-obj");
    std::fs::write(dir.join("tex.png"), img.png()).unwrap();
    std::fs::write(
        dir.join("quad.obj"),
        "mtllib quad.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl painted\nf 1/1 2/2 3/3 4/4\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("quad.mtl"),
        "newmtl painted\nKa 0 0 0\nKd 1 1 1\nKs 0 0 0\nillum 1\nmap_Kd -s 2 2 1 -o 0.25 0 -bm 1 tex.png\nmap_bump n.png\n",
    )
    .unwrap();
    let mut l = load(&dir.join("quad.obj"));
    let w = l.warnings.join("\n");
    assert_has(&w, &["quad.mtl:6", "material 'painted'", "-bm"]);
    assert_has(&w, &["map_bump is not read"]);
    let t = l.scene.materials[0].textures.diffuse.as_ref().unwrap();
    assert_eq!(
        (t.scale, t.offset),
        (Vec2::new(2.0, 2.0), Vec2::new(0.25, 0.0))
    );
    let out = render_square(&mut l);
    let albedo = &out.film.aovs.as_ref().unwrap().albedo;
    assert_pixels(
        "obj map_Kd",
        |k| albedo[k],
        // The square's (x, 1 − y) is OBJ's (u, v) flipped to glTF's convention.
        |uv| {
            img.sample(uv * 2.0 + Vec2::new(0.25, 0.0), (REPEAT, REPEAT))
                .truncate()
        },
        (Vec2::ZERO, 1.0),
    );
}

/// Writes the OBJ quad with an MTL whose `map_Kd` line is `map` (or none).
fn obj_with_map(name: &str, map: Option<&str>) -> PathBuf {
    let dir = temp_dir(name);
    std::fs::write(
        dir.join("quad.obj"),
        "mtllib quad.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl red\nf 1/1 2/2 3/3 4/4\n",
    )
    .unwrap();
    std::fs::write(dir.join("broken.png"), b"\x89PNG\r\n\x1a\n not really").unwrap();
    let mut mtl = "newmtl red\nKd 0.8 0.1 0.1\n".to_string();
    if let Some(m) = map {
        mtl.push_str(m);
        mtl.push('\n');
    }
    std::fs::write(dir.join("quad.mtl"), mtl).unwrap();
    dir.join("quad.obj")
}

/// A missing or unreadable texture is a warning naming the file and the material, and the
/// material renders with its factor: the image is the untextured one, bit for bit.
#[test]
fn missing_or_broken_texture_warns_and_falls_back_to_the_factor() {
    let mut plain = load(&obj_with_map("tex-plain", None));
    let reference = render_square(&mut plain);
    assert!(!reference.effects.textures);
    assert!(reference
        .effects
        .report()
        .contains("no material has a colour texture"));
    for (name, map, file) in [
        ("tex-missing", "map_Kd nothere.png", "nothere.png"),
        ("tex-broken", "map_Kd broken.png", "broken.png"),
    ] {
        let mut l = load(&obj_with_map(name, Some(map)));
        let w = l.warnings.join("\n");
        assert_has(
            &w,
            &[file, "material 'red'", "cannot be used", "uses its factor"],
        );
        assert!(l.scene.materials[0].textures.diffuse.is_none());
        let out = render_square(&mut l);
        let bits = |o: &RenderOutput| -> Vec<u32> {
            o.film
                .rgb
                .iter()
                .flat_map(|c| c.to_array())
                .map(f32::to_bits)
                .collect()
        };
        assert!(bits(&out) == bits(&reference), "{name}: the image changed");
        assert_eq!(out.counts, reference.counts);
    }
}

/// A texture file over `--max-file-size` is refused like any other file: a warning, and the
/// factor.
#[test]
fn texture_files_obey_the_file_size_cap() {
    let img = Img::distinct(64, 64, |x, y| ((x * y) % 256) as u8);
    let path = obj_with_map("tex-cap", Some("map_Kd big.png"));
    let png = img.png();
    std::fs::write(path.parent().unwrap().join("big.png"), &png).unwrap();
    let limits = Limits {
        max_file_bytes: png.len() as u64 - 1,
        ..Limits::default()
    };
    let l = scene::load_model(&path, &ModelOptions::default(), &limits).unwrap();
    assert_has(
        &l.warnings.join("\n"),
        &["big.png", "over the limit", "--max-file-size"],
    );
    assert!(l.scene.materials[0].textures.diffuse.is_none());
}
