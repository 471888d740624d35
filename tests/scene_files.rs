//! The shipped scenes load; the kitchen's MTL maps to Phong as documented; the shared Cornell
//! box's `Ka 20` light becomes emission. Scenes that need `../shared` are skipped (with a note)
//! when it is absent, or fail under `WHITTED_REQUIRE_SHARED=1`.

mod scene_support;

use glam::Vec3;
use scene_support::assert_has;
use std::path::{Path, PathBuf};
use whitted::scene::{self, Material, Scene};

/// `scene_support::shared_meshes`, except that under `WHITTED_REQUIRE_SHARED=1` a missing
/// folder fails the test instead of skipping it (same rule as `tests/common`).
fn shared_meshes(test: &str) -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/scenes/meshes");
    if !dir.is_dir() && std::env::var_os("WHITTED_REQUIRE_SHARED").is_some_and(|v| v == "1") {
        panic!(
            "{test}: WHITTED_REQUIRE_SHARED=1 but {} is not a folder: put the shared meshes \
             there, or unset WHITTED_REQUIRE_SHARED to skip this test",
            dir.display()
        );
    }
    scene_support::shared_meshes(test)
}

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes")
}

/// Whether a scene file names a mesh under `../shared` (in a key, not in a comment).
fn needs_shared(path: &Path) -> bool {
    std::fs::read_to_string(path)
        .map(|t| {
            t.lines()
                .any(|l| !l.trim_start().starts_with('#') && l.contains("shared/scenes/meshes"))
        })
        .unwrap_or(false)
}

#[test]
fn every_shipped_scene_loads() {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(scenes_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.push(scenes_dir().join("builtin/cornell.toml"));
    paths.sort();
    let shared = shared_meshes("shipped scenes that use ../shared").is_some();
    let mut loaded = 0;
    for path in &paths {
        if needs_shared(path) && !shared {
            eprintln!("skipped: {}", path.display());
            continue;
        }
        let l = scene::load(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(l.scene.triangle_count() > 0, "{}", path.display());
        // Lit by point lights or, since area lights, by an emissive material (the Cornell box).
        let emits = l
            .scene
            .materials
            .iter()
            .any(|m| m.emission.max_element() > 0.0);
        assert!(!l.scene.lights.is_empty() || emits, "{}", path.display());
        l.scene.validate().unwrap();
        eprintln!(
            "{}: {} meshes, {} triangles, {} warnings, {:?}",
            path.display(),
            l.stats.meshes,
            l.stats.triangles,
            l.warnings.len(),
            l.stats.total_time
        );
        loaded += 1;
    }
    // The example and the built-in need nothing outside the repository.
    assert!(loaded >= 2);
    if shared {
        for name in ["bunny", "dragon", "buddha", "kitchen", "cornell_box"] {
            assert!(
                paths.iter().any(|p| p.ends_with(format!("{name}.toml"))),
                "a scene for {name}"
            );
        }
    }
}

#[test]
fn the_example_scene_sets_every_key() {
    let l = scene::load(&scenes_dir().join("example.toml")).unwrap();
    assert!(l.warnings.is_empty(), "{:?}", l.warnings);
    let s = &l.scene;
    assert_eq!(s.lights.len(), 2);
    assert!(!s.lights[1].shadows);
    assert!(!s.lights[1].attenuation.clamp);
    let gold = s.materials.iter().find(|m| m.name == "gold").unwrap();
    assert_eq!(gold.kr, 0.35);
    assert_eq!(s.render.spp, 4);
}

#[test]
fn the_builtin_scene_is_the_cornell_box_with_a_mirror_and_a_glass() {
    let s: Scene = scene::default_scene();
    s.validate().unwrap();
    let mirror = s.materials.iter().find(|m| m.name == "mirror").unwrap();
    let glass = s.materials.iter().find(|m| m.name == "glass").unwrap();
    assert!(mirror.kr > 0.5 && glass.kt > 0.5 && glass.ior > 1.0);
    let (lo, hi) = s.bounds().unwrap();
    for l in &s.lights {
        let p = l.position;
        assert!(
            p.cmpgt(lo).all() && p.cmplt(hi).all(),
            "light inside the box"
        );
        assert!(p.y > hi.y - 0.5, "light near the ceiling");
    }
    let c = &s.camera;
    assert!(c.frame().is_some());
    assert!(
        c.position.z > hi.z,
        "the camera looks in through the open side"
    );
}

fn by_name<'a>(s: &'a Scene, name: &str) -> &'a Material {
    s.materials
        .iter()
        .find(|m| m.name == name)
        .unwrap_or_else(|| panic!("no material {name}"))
}

fn close(a: f32, b: f32) -> bool {
    (a - b).abs() < 1e-5
}

#[test]
fn kitchen_mtl_maps_to_phong_as_documented() {
    let Some(dir) = shared_meshes("kitchen MTL mapping") else {
        return;
    };
    let l = scene::load(&scenes_dir().join("kitchen.toml")).unwrap();
    let s = &l.scene;
    assert!(dir.join("kitchen.mtl").is_file());

    // illum 2, opaque: k_d·O_d = Kd, highlight k_s = max(Ks), n = Ns, no mirror, no glass.
    let wood = by_name(s, "Wood_1");
    assert!(
        (wood.kd * wood.diffuse_color - Vec3::new(0.090832, 0.052695, 0.019811)).length() < 1e-6
    );
    assert!(close(wood.diffuse_color.max_element(), 1.0));
    assert!(close(wood.ks, 0.5) && close(wood.shininess, 250.0));
    assert_eq!((wood.kr, wood.kt), (0.0, 0.0));
    // Ka 1 1 1 fitted onto the hue O_d.
    let od = wood.diffuse_color;
    assert!(close(wood.ka, Vec3::ONE.dot(od) / od.length_squared()));

    // illum 3: mirror reflection k_r = max(Ks); the grey Ka fits k_a exactly.
    let metal = by_name(s, "Black_Metal");
    assert!(close(metal.kr, 0.5) && metal.kt == 0.0);
    assert!(close(metal.ka, 0.222798) && close(metal.kd, 0.007193));
    assert!((metal.shininess - 657.5276).abs() < 1e-3);
    assert!(close(by_name(s, "Silver_Metal").kr, 0.5));

    // illum 9 with d = 0.457143: k_t = 1 − d, the local terms scaled by d, η = Ni, no mirror.
    let cup = by_name(s, "Cup.002");
    assert!(close(cup.kt, 1.0 - 0.457143));
    assert!(close(cup.kd, 0.8 * 0.457143));
    assert!(close(cup.ior, 1.5) && cup.kr == 0.0);

    // Ns 0 (Blender's roughness 1): no highlight.
    assert_eq!(by_name(s, "Rug_1").ks, 0.0);

    // Every other material is opaque, non-mirroring and keeps Kd exactly.
    for m in &s.materials {
        if ["Black_Metal", "Silver_Metal", "Cup.002"].contains(&m.name.as_str()) {
            continue;
        }
        assert_eq!((m.kr, m.kt), (0.0, 0.0), "{}", m.name);
        assert!(m.emission == Vec3::ZERO, "{}", m.name);
    }
    let newmtl = std::fs::read_to_string(dir.join("kitchen.mtl"))
        .unwrap()
        .lines()
        .filter(|l| l.starts_with("newmtl "))
        .count();
    assert_eq!(s.materials.len(), newmtl, "every newmtl of kitchen.mtl");
    assert!(
        s.meshes
            .iter()
            .all(|m| s.materials[m.material as usize].name != "default"),
        "every kitchen face has an MTL material"
    );
    assert!(s.meshes.iter().filter(|m| m.normals.is_some()).count() > 100);
}

#[test]
fn shared_cornell_box_light_becomes_emission() {
    if shared_meshes("shared Cornell box").is_none() {
        return;
    }
    let l = scene::load(&scenes_dir().join("cornell_box.toml")).unwrap();
    assert_has(
        &l.warnings.join("\n"),
        &[
            "cornell_box.mtl:22",
            "material 'light'",
            "Ka [20, 20, 20] exceeds 1",
            "emission",
        ],
    );
    let s = &l.scene;
    let light = by_name(s, "light");
    assert_eq!(light.emission, Vec3::splat(20.0));
    assert_eq!(light.ka, 0.0);
    // The front wall's face is commented out: eight objects with faces, 18 quads.
    assert_eq!(s.meshes.len(), 8);
    assert_eq!(s.triangle_count(), 36);
    assert!(s
        .meshes
        .iter()
        .any(|m| m.name == "cornell_box.obj/tall_block"));
    assert!(s.meshes.iter().all(|m| m.normals.is_none()));
}

#[test]
fn shared_meshes_load_with_their_published_sizes() {
    let Some(dir) = shared_meshes("shared mesh sizes") else {
        return;
    };
    for (file, triangles) in [
        ("stanford-bunny.obj", 69_451),
        ("dragon.obj", 100_000),
        ("buddha.obj", 100_000),
    ] {
        let toml = format!(
            "{}\n[[meshes]]\nfile = \"{}\"\n",
            scene_support::HEAD,
            dir.join(file).display()
        );
        let l = scene::load_str(&toml, Path::new("."), "t.toml").unwrap();
        assert_eq!(
            l.stats.triangles + l.stats.degenerate_dropped,
            triangles,
            "{file}"
        );
    }
}
