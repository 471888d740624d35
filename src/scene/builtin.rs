//! The built-in scene: a Cornell box with a mirror block and a glass sphere, authored for
//! this project (`scenes/builtin/`, meshes written by `generate.py` there) and compiled into
//! the binary, so that `whitted render` without a scene file renders something meaningful
//! and needs no file at run time.

use super::file::{load_with, Embedded};
use super::{LoadedScene, Scene, SceneError};
use std::path::Path;
use std::sync::OnceLock;

/// The folder name the embedded files pretend to live in (it shows in messages).
const DIR: &str = "builtin";

static FILES: [(&str, &str); 4] = [
    (
        "builtin/box.obj",
        include_str!("../../scenes/builtin/box.obj"),
    ),
    (
        "builtin/box.mtl",
        include_str!("../../scenes/builtin/box.mtl"),
    ),
    (
        "builtin/block.obj",
        include_str!("../../scenes/builtin/block.obj"),
    ),
    (
        "builtin/sphere.obj",
        include_str!("../../scenes/builtin/sphere.obj"),
    ),
];

const TOML: &str = include_str!("../../scenes/builtin/cornell.toml");

/// Parses the embedded scene (exposed to tests, which check that it loads cleanly).
pub(crate) fn load_builtin() -> Result<LoadedScene, SceneError> {
    load_with(
        &Embedded(&FILES),
        TOML,
        Path::new(DIR),
        "builtin/cornell.toml",
        &super::Limits::default(),
    )
}

/// The built-in Cornell box (512 × 512, 4 spp, Phong): red and green side walls, a mirror
/// block, a glass sphere with smooth normals, a point light under a glowing ceiling panel.
/// About 1,300 triangles.
///
/// # Panics
/// Never in practice: the embedded files are fixed at compile time and a test loads them.
pub fn default_scene() -> Scene {
    static SCENE: OnceLock<Scene> = OnceLock::new();
    SCENE
        .get_or_init(|| match load_builtin() {
            Ok(loaded) => loaded.scene,
            // The embedded text is part of the binary; a failure is a bug caught by the
            // `builtin_scene_loads_without_warnings` test.
            Err(e) => panic!("the built-in scene does not load: {e}"),
        })
        .clone()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_scene_loads_without_warnings() {
        let loaded = load_builtin().unwrap();
        assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
        let s = &loaded.scene;
        s.validate().unwrap();
        assert_eq!(s.lights.len(), 1);
        assert!(s.materials.iter().any(|m| m.kr > 0.5), "a mirror");
        assert!(s.materials.iter().any(|m| m.kt > 0.5), "a glass");
        let sphere = s
            .meshes
            .iter()
            .find(|m| m.name == "sphere.obj/sphere")
            .unwrap();
        assert!(
            sphere.normals.is_some(),
            "smooth normals on the glass sphere"
        );
        assert!(s.triangle_count() > 1000 && s.triangle_count() < 2000);
        assert_eq!(default_scene(), *s);
    }
}
