//! Entry points for the fuzz targets in `fuzz/` and for the regression corpus that
//! `cargo test` replays (`tests/fuzz_regression.rs`).
//!
//! Each takes arbitrary bytes and checks the loader's contract: any input gives `Ok` or a
//! clear error and never a panic; and what the loader accepts is a scene that validates,
//! builds an acceleration structure and renders to finite pixels. A violated invariant
//! panics, which is what the fuzzer reports.

use std::path::PathBuf;
use whitted::scene::{load_in_memory, LoadedScene};

/// The scene file that [`obj_mtl`] wraps around its OBJ.
const OBJ_SCENE: &str = r#"
[camera]
position = [0, 0, 5]
look_at = [0, 0, 0]
width = 3
height = 2

[[lights]]
position = [1, 2, 3]
intensity = 1

[[meshes]]
file = "m.obj"
"#;

/// Scene-file text: any bytes that are UTF-8 go to the TOML loader (OBJ files it names do
/// not exist, so those must fail cleanly too).
pub fn scene_toml(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(loaded) = load_in_memory(text, &[], "fuzz.toml") {
        check_accepted(&loaded);
    }
}

/// OBJ and MTL text: the bytes up to the first NUL are `m.obj`, the rest `m.mtl` (which the
/// OBJ can reach with `mtllib m.mtl`), inside a fixed scene file.
pub fn obj_mtl(data: &[u8]) {
    let (obj, mtl) = match data.iter().position(|&b| b == 0) {
        Some(i) => (&data[..i], &data[i + 1..]),
        None => (data, &[][..]),
    };
    let files = [
        (
            PathBuf::from("m.obj"),
            String::from_utf8_lossy(obj).into_owned(),
        ),
        (
            PathBuf::from("m.mtl"),
            String::from_utf8_lossy(mtl).into_owned(),
        ),
    ];
    if let Ok(loaded) = load_in_memory(OBJ_SCENE, &files, "fuzz.toml") {
        check_accepted(&loaded);
    }
}

/// What the loader accepts must validate, build and render (tiny, brute force) to finite,
/// non-negative pixels.
fn check_accepted(loaded: &LoadedScene) {
    let mut scene = loaded.scene.clone();
    scene
        .validate()
        .expect("the loader returned a scene that does not validate");
    if scene.meshes.is_empty() || scene.triangle_count() > 20_000 {
        return;
    }
    // Keep the render tiny: the fuzzer should spend its time in the parser.
    scene.camera.width = scene.camera.width.min(4);
    scene.camera.height = scene.camera.height.min(4);
    scene.render.spp = scene.render.spp.min(2);
    scene.render.max_depth = scene.render.max_depth.min(2);
    let accel = whitted::accel::build(whitted::accel::Backend::BRUTE, &scene.geometries())
        .expect("a validated scene builds");
    let opts = whitted::render::RenderOptions {
        threads: Some(1),
        ..Default::default()
    };
    let out =
        whitted::render::render(&scene, accel.as_ref(), &opts).expect("a validated scene renders");
    assert!(
        out.film
            .rgb
            .iter()
            .all(|c| c.is_finite() && c.min_element() >= 0.0),
        "non-finite or negative pixel"
    );
}
