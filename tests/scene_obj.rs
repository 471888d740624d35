//! OBJ and MTL loading: negative indices, objects and groups, `usemtl` switches, polygons,
//! normals present or absent, missing or broken MTL files, degenerate triangles, transforms.

mod scene_support;

use glam::Vec3;
use scene_support::{assert_has, fixture, load_obj_in, HEAD};
use whitted::scene::{self, LoadedScene};

fn load(obj: &str, extra_files: &[(&str, &str)], extra_toml: &str) -> LoadedScene {
    let mut files = vec![("m.obj", obj)];
    files.extend_from_slice(extra_files);
    let dir = fixture("obj", &files);
    load_obj_in(&dir, "m.obj", extra_toml).unwrap_or_else(|e| panic!("{e}"))
}

fn names(l: &LoadedScene) -> Vec<&str> {
    l.scene.meshes.iter().map(|m| m.name.as_str()).collect()
}

const QUAD: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";

#[test]
fn negative_indices_count_back_from_the_current_vertex() {
    let l = load(
        "v 9 9 9\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 5 5 5\nv 6 5 5\nv 5 6 5\nf -3 -2 -1\n",
        &[],
        "",
    );
    let m = &l.scene.meshes[0];
    assert_eq!(m.triangles.len(), 2);
    let corners: Vec<Vec3> = m.triangles[0]
        .iter()
        .map(|&i| m.positions[i as usize])
        .collect();
    assert_eq!(corners, vec![Vec3::ZERO, Vec3::X, Vec3::Y]);
    let corners: Vec<Vec3> = m.triangles[1]
        .iter()
        .map(|&i| m.positions[i as usize])
        .collect();
    assert_eq!(corners[0], Vec3::splat(5.0));
}

#[test]
fn quads_and_polygons_are_triangulated() {
    let l = load(
        &format!(
            "{QUAD}f 1 2 3 4\nv 2 0 0\nv 3 0 0\nv 3.5 1 0\nv 2.5 2 0\nv 1.5 1 0\nf 5 6 7 8 9\n"
        ),
        &[],
        "",
    );
    assert_eq!(l.scene.triangle_count(), 2 + 3);
    assert_eq!(l.stats.triangles, 5);
}

#[test]
fn objects_and_groups_become_meshes_named_after_the_file() {
    let l = load(
        &format!("{QUAD}o first\nf 1 2 3\ng second\nf 1 3 4\n"),
        &[],
        "",
    );
    assert_eq!(names(&l), vec!["m.obj/first", "m.obj/second"]);
}

#[test]
fn a_file_without_objects_is_named_after_its_stem() {
    let l = load(&format!("{QUAD}f 1 2 3\n"), &[], "");
    assert_eq!(names(&l), vec!["m.obj/m"]);
}

const MTL: &str = "newmtl red\nKd 0.8 0 0\nKa 0.2 0 0\n\nnewmtl blue\nKd 0 0 0.5\n";

#[test]
fn usemtl_inside_one_object_splits_it_by_material() {
    let l = load(
        &format!("mtllib m.mtl\n{QUAD}o thing\nusemtl red\nf 1 2 3\nusemtl blue\nf 1 3 4\n"),
        &[("m.mtl", MTL)],
        "",
    );
    assert!(l.warnings.is_empty(), "{:?}", l.warnings);
    assert_eq!(names(&l), vec!["m.obj/thing/red", "m.obj/thing/blue"]);
    let mats: Vec<&str> = l
        .scene
        .meshes
        .iter()
        .map(|m| l.scene.materials[m.material as usize].name.as_str())
        .collect();
    assert_eq!(mats, vec!["red", "blue"]);
    let red = &l.scene.materials[l.scene.meshes[0].material as usize];
    assert!((red.kd * red.diffuse_color - Vec3::new(0.8, 0.0, 0.0)).length() < 1e-6);
    assert!((red.ka * red.diffuse_color - Vec3::new(0.2, 0.0, 0.0)).length() < 1e-6);
}

#[test]
fn missing_normals_give_none() {
    let l = load(&format!("{QUAD}f 1 2 3 4\n"), &[], "");
    assert!(l.scene.meshes[0].normals.is_none());
}

#[test]
fn present_normals_are_indexed_like_positions_and_normalized() {
    // Two normals, deliberately not unit length; vertex 1 is used with both, so it must be
    // split into two vertices.
    let l = load(
        &format!("{QUAD}vn 0 0 2\nvn 0 3 0\nf 1//1 2//1 3//1\nf 1//2 3//2 4//2\n"),
        &[],
        "",
    );
    let m = &l.scene.meshes[0];
    let n = m.normals.as_ref().expect("normals");
    assert_eq!(n.len(), m.positions.len());
    assert_eq!(m.positions.len(), 6, "vertices with two normals are split");
    for (t, expected) in m.triangles.iter().zip([Vec3::Z, Vec3::Y]) {
        for &i in t {
            assert!((n[i as usize] - expected).length() < 1e-6);
        }
    }
}

#[test]
fn normals_on_some_faces_only_are_ignored_with_a_warning() {
    let l = load(
        &format!("{QUAD}vn 0 0 1\nf 1//1 2//1 3//1\nf 1 3 4\n"),
        &[],
        "",
    );
    assert!(l.scene.meshes[0].normals.is_none());
    assert_has(
        &l.warnings.join("\n"),
        &["m.obj", "vertex normals ignored", "some faces have none"],
    );
}

#[test]
fn zero_normals_are_ignored_with_a_warning() {
    let l = load(&format!("{QUAD}vn 0 0 0\nf 1//1 2//1 3//1\n"), &[], "");
    assert!(l.scene.meshes[0].normals.is_none());
    assert_has(&l.warnings.join("\n"), &["zero or non-finite normal"]);
}

#[test]
fn missing_mtllib_warns_and_uses_the_default_material() {
    let l = load(
        &format!("mtllib gone.mtl\n{QUAD}usemtl red\nf 1 2 3\n"),
        &[],
        "",
    );
    let w = l.warnings.join("\n");
    assert_has(
        &w,
        &[
            "m.obj:1",
            "mtllib 'gone.mtl'",
            "cannot read",
            "default material",
        ],
    );
    assert_has(
        &w,
        &["m.obj:6", "usemtl 'red'", "no MTL material is loaded"],
    );
    let m = &l.scene.materials[l.scene.meshes[0].material as usize];
    assert_eq!(m.name, "default");
}

#[test]
fn broken_mtllib_warns_with_its_line_and_uses_the_default_material() {
    let l = load(
        &format!("mtllib m.mtl\n{QUAD}usemtl red\nf 1 2 3\n"),
        &[("m.mtl", "newmtl red\nKd 0.5 0.5\n")],
        "",
    );
    assert_has(
        &l.warnings.join("\n"),
        &[
            "m.mtl:2",
            "`Kd 0.5 0.5` is not a colour",
            "Kd r g b",
            "default material",
        ],
    );
    assert_eq!(
        l.scene.materials[l.scene.meshes[0].material as usize].name,
        "default"
    );
}

#[test]
fn a_broken_mtl_value_replaces_only_that_material() {
    let l = load(
        &format!("mtllib m.mtl\n{QUAD}usemtl bad\nf 1 2 3\nusemtl good\nf 1 3 4\n"),
        &[(
            "m.mtl",
            "newmtl bad\nKd 0.5 nan 0.5\nnewmtl good\nKd 0.5 0.5 0.5\n",
        )],
        "",
    );
    assert_has(
        &l.warnings.join("\n"),
        &["m.mtl:2", "material 'bad'", "`Kd`", "NaN"],
    );
    let mats: Vec<&str> = l
        .scene
        .meshes
        .iter()
        .map(|m| l.scene.materials[m.material as usize].name.as_str())
        .collect();
    assert_eq!(mats, vec!["default", "good"]);
}

#[test]
fn unknown_usemtl_warns_with_the_known_names() {
    let l = load(
        &format!("mtllib m.mtl\n{QUAD}usemtl green\nf 1 2 3\n"),
        &[("m.mtl", MTL)],
        "",
    );
    assert_has(
        &l.warnings.join("\n"),
        &["m.obj:6", "usemtl 'green'", "known: red, blue"],
    );
}

#[test]
fn a_scene_default_material_replaces_the_builtin_default() {
    let l = load(
        &format!("{QUAD}f 1 2 3\n"),
        &[],
        "[materials.default]\nkd = 0.25\n",
    );
    let m = &l.scene.materials[l.scene.meshes[0].material as usize];
    assert_eq!((m.name.as_str(), m.kd), ("default", 0.25));
    assert_eq!(l.scene.materials.len(), 1);
}

#[test]
fn a_material_override_skips_the_mtl() {
    let l = load(
        &format!("mtllib gone.mtl\n{QUAD}usemtl red\nf 1 2 3\n"),
        &[],
        "[materials.gold]\nkr = 0.5\n[[meshes]]\nfile = \"m.obj\"\nmaterial = \"gold\"\n",
    );
    // Two entries: ours first (override, silent), then the helper's (no override, warns).
    let gold = l
        .scene
        .materials
        .iter()
        .position(|m| m.name == "gold")
        .unwrap();
    assert_eq!(l.scene.meshes[0].material as usize, gold);
    assert_ne!(l.scene.meshes[1].material as usize, gold);
    assert_eq!(
        l.warnings.iter().filter(|w| w.contains("gone.mtl")).count(),
        1,
        "{:?}",
        l.warnings
    );
}

#[test]
fn degenerate_triangles_are_dropped_with_a_count() {
    let l = load(
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nv 0 0 0\n\
         f 1 2 3\nf 1 1 2\nf 1 2 4\nf 1 5 2\nf 3 3 3\n",
        &[],
        "",
    );
    assert_eq!(l.scene.triangle_count(), 1);
    assert_eq!(l.stats.degenerate_dropped, 4);
    assert_has(
        &l.warnings.join("\n"),
        &["m.obj", "dropped 4 degenerate triangle(s)"],
    );
}

#[test]
fn an_object_of_only_degenerate_triangles_is_skipped() {
    let l = load(
        &format!("{QUAD}o good\nf 1 2 3\no flat\nf 1 2 2\n"),
        &[],
        "",
    );
    assert_eq!(names(&l), vec!["m.obj/good"]);
    assert_has(&l.warnings.join("\n"), &["without triangles skipped: flat"]);
}

#[test]
fn a_file_without_faces_is_refused_naming_it() {
    let dir = fixture("no-faces", &[("m.obj", QUAD)]);
    let e = load_obj_in(&dir, "m.obj", "").unwrap_err().to_string();
    assert_has(
        &e,
        &[
            "t.toml: the scene has nothing to render",
            "meshes[0] `m.obj` (t.toml:11:8) gave no triangle: it has no face",
        ],
    );
}

#[test]
fn polylines_and_short_faces_are_ignored() {
    let l = load(&format!("{QUAD}l 1 2 3 4\nf 1 2\nf 1 2 3\n"), &[], "");
    assert_eq!(l.scene.triangle_count(), 1);
    let w = l.warnings.join("\n");
    assert_has(&w, &["m.obj:5", "polyline"]);
    assert_has(&w, &["fewer than three vertices"]);
}

#[test]
fn transform_moves_vertices_and_turns_normals() {
    let l = load(
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 1 1 0\nf 1//1 2//1 3//1\n",
        &[],
        "",
    );
    assert_eq!(l.scene.meshes[0].positions[1], Vec3::X);
    let dir = fixture(
        "transform",
        &[(
            "m.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 1 1 0\nf 1//1 2//1 3//1\n",
        )],
    );
    let toml = format!(
        "{HEAD}\n[[meshes]]\nfile = \"m.obj\"\ntransform = {{ scale = [2, 1, 1], rotate = [0, 0, 90], translate = [10, 0, 0] }}\n"
    );
    let l = scene::load_str(&toml, &dir, "t.toml").unwrap();
    let m = &l.scene.meshes[0];
    // (1,0,0) → scale (2,0,0) → rotate about z (0,2,0) → translate (10,2,0).
    assert!((m.positions[1] - Vec3::new(10.0, 2.0, 0.0)).length() < 1e-5);
    // The normal (1,1,0) through the inverse transpose of R·S: (1/2, 1, 0) rotated → (-1, 1/2, 0).
    let n = m.normals.as_ref().unwrap()[0];
    assert!(
        (n - Vec3::new(-1.0, 0.5, 0.0).normalize()).length() < 1e-5,
        "{n}"
    );
}

#[test]
fn mirroring_keeps_faces_pointing_the_same_way_relative_to_their_normals() {
    let dir = fixture(
        "mirror",
        &[("m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")],
    );
    let toml =
        format!("{HEAD}\n[[meshes]]\nfile = \"m.obj\"\ntransform = {{ scale = [1, 1, -1] }}\n");
    let l = scene::load_str(&toml, &dir, "t.toml").unwrap();
    let m = &l.scene.meshes[0];
    let [a, b, c] = m.triangles[0].map(|i| m.positions[i as usize]);
    // The triangle faced +z; mirrored in z it faces -z, and the winding must say so.
    assert!((b - a).cross(c - a).z < 0.0);
}

#[test]
fn the_same_obj_twice_gets_unique_mesh_names() {
    let dir = fixture(
        "twice",
        &[("m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")],
    );
    let toml = format!("{HEAD}\n[[meshes]]\nfile = \"m.obj\"\n[[meshes]]\nfile = \"m.obj\"\n");
    let l = scene::load_str(&toml, &dir, "t.toml").unwrap();
    assert_eq!(names(&l), vec!["m.obj/m", "m.obj/m#2"]);
}

#[test]
fn latin1_comments_do_not_stop_the_load() {
    let dir = scene_support::temp_dir("latin1");
    let mut bytes = b"# caf\xe9 au lait\n".to_vec();
    bytes.extend_from_slice(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    std::fs::write(dir.join("m.obj"), bytes).unwrap();
    let l = load_obj_in(&dir, "m.obj", "").unwrap();
    assert_eq!(l.scene.triangle_count(), 1);
}

#[test]
fn stats_count_files_meshes_vertices_and_time() {
    let l = load(&format!("{QUAD}o a\nf 1 2 3\no b\nf 1 3 4\n"), &[], "");
    assert_eq!(l.stats.obj_files, 1);
    assert_eq!(l.stats.meshes, 2);
    assert_eq!(l.stats.triangles, 2);
    assert_eq!(l.stats.vertices, 6);
    assert!(l.stats.total_time >= l.stats.obj_parse_time);
}
