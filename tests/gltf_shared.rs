//! The shared OBJ meshes converted to glTF by `scripts/gltf-assets` (obj2gltf, checked by
//! Khronos' validator): each loads with the same triangles and bounds as the OBJ it came
//! from. Skips, with a message, when the converted files or the shared meshes are absent.

mod scene_support;

use std::path::PathBuf;
use whitted::scene::{self, Limits, LoadedScene, ModelOptions};

fn load(p: &std::path::Path) -> LoadedScene {
    scene::load_model(p, &ModelOptions::default(), &Limits::default())
        .unwrap_or_else(|e| panic!("{e}"))
}

/// Bounds in the file's coordinates (the loader may have recentred the scene).
fn world_bounds(l: &LoadedScene) -> (glam::DVec3, glam::DVec3) {
    let (lo, hi) = l.scene.bounds().unwrap();
    (lo.as_dvec3() + l.origin, hi.as_dvec3() + l.origin)
}

#[test]
fn converted_shared_meshes_match_their_obj_files() {
    let Some(meshes) =
        scene_support::shared_meshes("converted_shared_meshes_match_their_obj_files")
    else {
        return;
    };
    let assets = std::env::var_os("WHITTED_GLTF_ASSETS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/gltf-assets"));
    let mut checked = 0;
    for name in [
        "stanford-bunny",
        "dragon",
        "buddha",
        "cornell_box",
        "kitchen",
    ] {
        let glb = assets.join(format!("{name}.glb"));
        let obj = meshes.join(format!("{name}.obj"));
        if !glb.exists() || !obj.exists() {
            eprintln!(
                "skipping {name}: {} or {} is absent (run scripts/gltf-assets)",
                glb.display(),
                obj.display()
            );
            continue;
        }
        let (g, o) = (load(&glb), load(&obj));
        assert_eq!(g.scene.triangle_count(), o.scene.triangle_count(), "{name}");
        // obj2gltf writes the OBJ's f32 positions unchanged, and both loaders place them with
        // the identity: the same bounds, exactly.
        assert_eq!(world_bounds(&g), world_bounds(&o), "{name}");
        checked += 1;
    }
    if checked == 0 {
        eprintln!(
            "skipping: no converted meshes in {} (run scripts/gltf-assets)",
            assets.display()
        );
    }
}
