//! Helpers shared by the scene tests: temporary folders with small OBJ/MTL fixtures written
//! from strings, the shared meshes beside the repository, and where a camera's pixel sees
//! the floor.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use whitted::scene::{self, LoadedScene, SceneError};

/// A fresh, empty folder under the system's temporary directory, unique per call.
pub fn temp_dir(name: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!(
        "whitted-scene-{}-{}-{name}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes `files` (name, contents) into a fresh folder and returns it.
pub fn fixture(name: &str, files: &[(&str, &str)]) -> PathBuf {
    let dir = temp_dir(name);
    for (file, text) in files {
        std::fs::write(dir.join(file), text).unwrap();
    }
    dir
}

/// A minimal valid scene head: camera and one light, no meshes.
pub const HEAD: &str = "[camera]
position = [0, 0, 5]
look_at = [0, 0, 0]

[[lights]]
position = [0, 5, 5]
intensity = 10
";

/// One triangle, facing +z.
pub const TRIANGLE_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

/// Loads `toml` (with `tri.obj` available beside it) as `t.toml`.
pub fn load(toml: &str) -> Result<LoadedScene, SceneError> {
    let dir = fixture("load", &[("tri.obj", TRIANGLE_OBJ)]);
    scene::load_str(toml, &dir, "t.toml")
}

/// The message of the error that loading `toml` must produce.
pub fn err(toml: &str) -> String {
    match load(toml) {
        Ok(_) => panic!("expected an error for:\n{toml}"),
        Err(e) => e.to_string(),
    }
}

/// Loads a scene made of [`HEAD`] and one mesh `file` from `dir`.
pub fn load_obj_in(dir: &Path, file: &str, extra: &str) -> Result<LoadedScene, SceneError> {
    let toml = format!("{HEAD}\n{extra}\n[[meshes]]\nfile = \"{file}\"\n");
    scene::load_str(&toml, dir, "t.toml")
}

/// Asserts that `haystack` contains every needle, showing the message otherwise.
pub fn assert_has(haystack: &str, needles: &[&str]) {
    for n in needles {
        assert!(
            haystack.contains(n),
            "expected {n:?} in message:\n{haystack}"
        );
    }
}

/// The shared meshes folder beside the repository, or `None` (and a note) when absent.
pub fn shared_meshes(test: &str) -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/scenes/meshes");
    if dir.is_dir() {
        Some(dir)
    } else {
        eprintln!("skipped: {test}: {} is absent", dir.display());
        None
    }
}

/// Where the ray through pixel `(x, y)`'s centre meets the plane `z = 0` (the floor of the
/// lit test scenes), if ahead of the camera.
pub fn floor_point(s: &whitted::scene::Scene, x: u32, y: u32) -> Option<glam::Vec3> {
    let r = s
        .camera
        .frame()
        .unwrap()
        .ray(x as f32 + 0.5, y as f32 + 0.5);
    let t = -r.origin.z / r.dir.z;
    (t > 0.0).then(|| r.at(t))
}
