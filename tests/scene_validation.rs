//! One test per validation rule of the scene loader and of `Scene::validate`, each asserting
//! that the message names the file, the line, the key and what would be accepted.
//!
//! Longer than most files on purpose: it is a catalogue with one short test per rule, read
//! side by side with `docs/scene-format.md`, and splitting it would only scatter the rules.

mod scene_support;

use glam::Vec3;
use scene_support::{assert_has, err, fixture, load, HEAD, TRIANGLE_OBJ};
use whitted::scene::{self, Attenuation, Material, Mesh, Scene, SceneError};

const MESH: &str = "\n[[meshes]]\nfile = \"tri.obj\"\n";

fn with_head(rest: &str) -> String {
    format!("{HEAD}{rest}")
}

#[test]
fn a_valid_scene_loads() {
    let loaded = load(&with_head(MESH)).unwrap();
    assert_eq!(loaded.scene.triangle_count(), 1);
    assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
}

// --- TOML structure -----------------------------------------------------------------------

#[test]
fn unknown_top_level_key() {
    let e = err(&format!("colour = 3\n{HEAD}"));
    assert_has(
        &e,
        &[
            "t.toml:1:1",
            "unknown field `colour`",
            "expected one of",
            "`camera`",
            "`meshes`",
        ],
    );
}

#[test]
fn unknown_nested_key_names_its_table() {
    let e = err("[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\nfovy = 30\n");
    assert_has(
        &e,
        &["t.toml:4:1", "in `camera", "unknown field `fovy`", "`fov`"],
    );
}

#[test]
fn unknown_key_in_an_array_of_tables() {
    let e = err(&with_head("colour = [1, 1, 1]\n"));
    // `colour` follows `[[lights]]`, so it belongs to the first light.
    assert_has(
        &e,
        &[
            "t.toml:8:1",
            "lights[0]",
            "unknown field `colour`",
            "`intensity`",
        ],
    );
}

#[test]
fn wrong_type() {
    let e = err("[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\nfov = \"wide\"\n");
    assert_has(
        &e,
        &[
            "t.toml:4:7",
            "in `camera.fov`",
            "invalid type",
            "expected f32",
        ],
    );
}

#[test]
fn vector_of_the_wrong_length() {
    let e = err("[camera]\nposition = [0, 5]\nlook_at = [0, 0, 0]\n");
    assert_has(
        &e,
        &[
            "t.toml:2:12",
            "camera.position",
            "invalid length 2",
            "array of 3 numbers",
        ],
    );
}

#[test]
fn colour_of_the_wrong_type() {
    let e = err(&with_head("\n[materials.m]\ndiffuse_color = \"red\"\n"));
    assert_has(
        &e,
        &[
            "t.toml:10:17",
            "materials.m.diffuse_color",
            "a number or an array of 3 numbers",
        ],
    );
}

#[test]
fn missing_required_key() {
    let e = err("[camera]\nposition = [0, 0, 5]\n");
    assert_has(&e, &["t.toml:1:1", "camera", "missing field `look_at`"]);
}

#[test]
fn missing_camera() {
    let e = err("ambient = 0.1\n");
    assert_has(&e, &["t.toml:1:1", "missing field `camera`"]);
}

#[test]
fn malformed_toml() {
    let e = err("[camera\nposition = [0, 0, 5]\n");
    assert_has(&e, &["t.toml:1:8", "expected `]`"]);
}

#[test]
fn negative_image_size_is_a_type_error() {
    let e = err("[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\nwidth = -3\n");
    assert_has(
        &e,
        &[
            "t.toml:4:9",
            "camera.width",
            "expected a whole number of pixels from 1 to 4294967295",
        ],
    );
}

#[test]
fn unknown_backend_lists_the_known_ones() {
    let e = err(&with_head("\n[render]\nbackend = \"optix\"\n"));
    assert_has(
        &e,
        &[
            "t.toml:10:11",
            "render.backend",
            "unknown variant `optix`",
            "`embree`",
            "`obvhs-bvh2`",
            "`obvhs-cwbvh`",
            "`brute`",
        ],
    );
}

#[test]
fn unknown_shading_model_and_presets() {
    let e = err(&with_head("\n[render]\nshading = \"gouraud\"\n"));
    assert_has(&e, &["t.toml:10", "render.shading", "`phong`", "`blinn`"]);
    let e = err(&with_head("\n[render]\nembree_quality = \"ultra\"\n"));
    assert_has(&e, &["t.toml:10", "`low`", "`medium`", "`high`"]);
    let e = err(&with_head("\n[render]\nobvhs_preset = \"quick\"\n"));
    assert_has(
        &e,
        &["t.toml:10", "`fastest`", "`very-fast`", "`very-slow`"],
    );
}

#[test]
fn unknown_effect_switch_and_non_bool() {
    let e = err(&with_head("\n[render.effects]\ncaustics = true\n"));
    assert_has(
        &e,
        &["t.toml:10:1", "unknown field `caustics`", "`refraction`"],
    );
    let e = err(&with_head("\n[render.effects]\nshadows = \"yes\"\n"));
    assert_has(
        &e,
        &["t.toml:10", "render.effects.shadows", "expected a boolean"],
    );
}

// --- Camera ---------------------------------------------------------------------------------

fn camera(extra: &str) -> String {
    format!("[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n{extra}\n")
}

#[test]
fn zero_image_size() {
    let e = err(&camera("height = 0"));
    assert_has(
        &e,
        &["t.toml:4:10", "`camera.height` = 0", "at least 1 pixel"],
    );
}

#[test]
fn huge_image() {
    let e = err(&camera("width = 100000\nheight = 100000"));
    assert_has(
        &e,
        &["t.toml:4", "camera.width", "at most 134217728 pixels"],
    );
}

#[test]
fn fov_outside_0_180() {
    for (v, shown) in [
        ("0", "0"),
        ("180", "180"),
        ("-10", "-10"),
        ("nan", "NaN"),
        ("inf", "inf"),
    ] {
        let e = err(&camera(&format!("fov = {v}")));
        assert_has(
            &e,
            &["t.toml:4:7", &format!("`camera.fov` = {shown}"), "(0, 180)"],
        );
    }
}

#[test]
fn look_at_equal_to_position() {
    let e = err("[camera]\nposition = [1, 2, 3]\nlook_at = [1, 2, 3]\n");
    assert_has(
        &e,
        &[
            "t.toml:3:11",
            "camera.look_at",
            "different from camera.position",
        ],
    );
}

#[test]
fn up_parallel_to_the_view_direction() {
    let e = err(&camera("up = [0, 0, 2]"));
    assert_has(
        &e,
        &["t.toml:4:6", "`camera.up` = [0, 0, 2]", "not parallel"],
    );
}

#[test]
fn default_up_parallel_to_the_view_points_at_the_camera_table() {
    // Looking straight down with the default up [0, 1, 0].
    let e = err("[camera]\nposition = [0, 5, 0]\nlook_at = [0, 0, 0]\n");
    assert_has(
        &e,
        &["t.toml:1:1", "`camera.up` = [0, 1, 0]", "not parallel"],
    );
}

#[test]
fn non_finite_camera_position() {
    let e = err("[camera]\nposition = [0, nan, 5]\nlook_at = [0, 0, 0]\n");
    assert_has(
        &e,
        &["t.toml:2:12", "camera.position", "NaN", "finite numbers"],
    );
}

// --- Lights and ambient ---------------------------------------------------------------------

#[test]
fn negative_intensity() {
    let e = err(&with_head(
        "\n[[lights]]\nposition = [1, 1, 1]\nintensity = [1, -2, 1]\n",
    ));
    assert_has(
        &e,
        &["t.toml:11:13", "`lights[1].intensity` = [1, -2, 1]", ">= 0"],
    );
}

#[test]
fn nan_light_position() {
    let e = err(&with_head(
        "\n[[lights]]\nposition = [nan, 1, 1]\nintensity = 1\n",
    ));
    assert_has(&e, &["t.toml:10:12", "lights[1].position", "NaN"]);
}

#[test]
fn negative_ambient() {
    let e = err(&format!("ambient = -0.1\n{HEAD}"));
    assert_has(
        &e,
        &["t.toml:1:11", "`ambient` = [-0.1, -0.1, -0.1]", ">= 0"],
    );
}

#[test]
fn attenuation_that_divides_by_zero() {
    let e = err(&with_head("attenuation = { constant = 0 }\n"));
    assert_has(
        &e,
        &[
            "t.toml:8:15",
            "lights[0].attenuation",
            "at least one coefficient > 0",
            "divide by zero",
        ],
    );
}

#[test]
fn negative_attenuation_coefficient() {
    let e = err(&with_head(
        "attenuation = { constant = 1, linear = -0.5 }\n",
    ));
    assert_has(
        &e,
        &[
            "t.toml:8:40",
            "`lights[0].attenuation.linear` = -0.5",
            ">= 0",
        ],
    );
}

// --- Materials ------------------------------------------------------------------------------

fn material(body: &str) -> String {
    with_head(&format!("\n[materials.glass]\n{body}\n"))
}

#[test]
fn nan_coefficient() {
    let e = err(&material("kd = nan"));
    assert_has(
        &e,
        &[
            "t.toml:10:6",
            "`materials.glass.kd` = NaN",
            "finite number >= 0",
        ],
    );
}

#[test]
fn negative_coefficients_and_colours() {
    for (key, value, shown) in [
        ("ka", "-1", "-1"),
        ("ks", "-0.5", "-0.5"),
        ("shininess", "-3", "-3"),
    ] {
        let e = err(&material(&format!("{key} = {value}")));
        assert_has(
            &e,
            &[
                "t.toml:10",
                &format!("`materials.glass.{key}` = {shown}"),
                ">= 0",
            ],
        );
    }
    let e = err(&material("specular_color = [1, 1, -1]"));
    assert_has(
        &e,
        &["t.toml:10:18", "materials.glass.specular_color", ">= 0"],
    );
    let e = err(&material("emission = inf"));
    assert_has(&e, &["t.toml:10", "materials.glass.emission", "inf"]);
}

#[test]
fn reflectance_and_transmittance_in_0_1() {
    let e = err(&material("kr = 1.5"));
    assert_has(&e, &["t.toml:10:6", "`materials.glass.kr` = 1.5", "[0, 1]"]);
    let e = err(&material("kt = -0.1"));
    assert_has(
        &e,
        &["t.toml:10:6", "`materials.glass.kt` = -0.1", "[0, 1]"],
    );
}

#[test]
fn index_of_refraction_must_be_positive() {
    let e = err(&material("kt = 0.9\nior = 0"));
    assert_has(&e, &["t.toml:11:7", "`materials.glass.ior` = 0", "> 0"]);
}

#[test]
fn quoted_material_names_are_shown_quoted() {
    let e = err(&with_head("\n[materials.\"blue glass\"]\nkd = -1\n"));
    assert_has(&e, &["t.toml:10", "materials.\"blue glass\".kd"]);
}

#[test]
fn unknown_material_lists_the_known_ones() {
    let e = err(&with_head(
        "\n[materials.glass]\n[materials.gold]\n\n[[meshes]]\nfile = \"tri.obj\"\nmaterial = \"silver\"\n",
    ));
    assert_has(
        &e,
        &[
            "t.toml:14:12",
            "`meshes[0].material` = \"silver\"",
            "\"glass\"",
            "\"gold\"",
            "\"default\"",
        ],
    );
}

// --- Render settings ------------------------------------------------------------------------

fn render(body: &str) -> String {
    with_head(&format!("\n[render]\n{body}\n"))
}

#[test]
fn zero_samples_per_pixel() {
    let e = err(&render("spp = 0"));
    assert_has(&e, &["t.toml:10:7", "`render.spp` = 0", "from 1 to 65536"]);
}

#[test]
fn recursion_depth_bounded() {
    let e = err(&render("max_depth = 1000"));
    assert_has(
        &e,
        &["t.toml:10:13", "`render.max_depth` = 1000", "0", "64"],
    );
}

#[test]
fn exposure_and_min_weight() {
    let e = err(&render("exposure = nan"));
    assert_has(
        &e,
        &["t.toml:10:12", "render.exposure", "finite number of stops"],
    );
    let e = err(&render("min_weight = 2"));
    assert_has(&e, &["t.toml:10:14", "render.min_weight", "[0, 1]"]);
}

#[test]
fn every_render_key_is_read() {
    let loaded = load(&render(
        "spp = 9\nmax_depth = 2\nshading = \"blinn\"\nbackend = \"obvhs-cwbvh\"\n\
         embree_quality = \"high\"\nembree_robust = true\nobvhs_preset = \"very-slow\"\n\
         seed = 7\nexposure = -1\nmin_weight = 0.01\n\
         [render.effects]\nshadows = false\nrefraction = false\n\
         [[meshes]]\nfile = \"tri.obj\"\n",
    ))
    .unwrap();
    let r = &loaded.scene.render;
    assert_eq!((r.spp, r.max_depth, r.seed), (9, 2, 7));
    assert_eq!(r.model, whitted::scene::ShadingModel::Blinn);
    // Every backend option is kept, also those the chosen backend does not read.
    assert_eq!(
        r.backend,
        whitted::accel::Backend {
            kind: whitted::accel::BackendKind::ObvhsCwbvh,
            embree: whitted::accel::EmbreeOptions {
                quality: whitted::accel::EmbreeQuality::High,
                robust: true,
            },
            obvhs_preset: whitted::accel::ObvhsPreset::VerySlow,
        }
    );
    assert_eq!((r.exposure, r.min_weight), (-1.0, 0.01));
    assert!(!r.effects.shadows && !r.effects.refraction && r.effects.reflection);
}

// --- Meshes and OBJ files -------------------------------------------------------------------

#[test]
fn missing_obj_file() {
    let e = err(&with_head("\n[[meshes]]\nfile = \"nowhere/bunny.obj\"\n"));
    assert_has(
        &e,
        &[
            "t.toml:10:8",
            "`meshes[0].file` = \"nowhere/bunny.obj\"",
            "cannot read",
            "nowhere/bunny.obj",
            "relative to the folder of the scene file",
        ],
    );
}

#[test]
fn empty_obj_path() {
    let e = err(&with_head("\n[[meshes]]\nfile = \"\"\n"));
    assert_has(
        &e,
        &["t.toml:10:8", "meshes[0].file", "path of an OBJ file"],
    );
}

#[test]
fn zero_scale() {
    let e = err(&with_head(
        "\n[[meshes]]\nfile = \"tri.obj\"\ntransform = { scale = [1, 0, 1] }\n",
    ));
    assert_has(
        &e,
        &[
            "t.toml:11:23",
            "`meshes[0].transform.scale` = [1, 0, 1]",
            "non-zero",
        ],
    );
}

#[test]
fn non_finite_rotation() {
    let e = err(&with_head(
        "\n[[meshes]]\nfile = \"tri.obj\"\n[meshes.transform]\nrotate = [0, nan, 0]\n",
    ));
    assert_has(
        &e,
        &["t.toml:12:10", "meshes[0].transform.rotate", "degrees"],
    );
}

/// A scene with the 12-triangle cube `cube.obj` under `transform`.
fn cube_with(transform: &str) -> Result<scene::LoadedScene, SceneError> {
    let cube =
        "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n\
                f 1 2 3 4\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";
    let dir = fixture("cube", &[("cube.obj", cube)]);
    let toml = with_head(&format!(
        "\n[[meshes]]\nfile = \"cube.obj\"\ntransform = {{ {transform} }}\n"
    ));
    scene::load_str(&toml, &dir, "t.toml")
}

#[test]
fn a_scale_whose_triangles_overflow_f32_is_an_error_at_the_scale() {
    // Every vertex stays finite (±1e38), but every edge's cross product is infinite: it used
    // to be reported as 12 dropped degenerate triangles.
    for scale in ["1e38", "[3e38, 1, 1e30]"] {
        let e = cube_with(&format!("scale = {scale}"))
            .unwrap_err()
            .to_string();
        assert_has(
            &e,
            &[
                "t.toml:11:23",
                "`meshes[0].transform.scale`",
                "cube.obj",
                "overflows",
                "a scale under which",
            ],
        );
        assert!(!e.contains("degenerate"), "{e}");
    }
}

#[test]
fn a_translation_that_flattens_the_mesh_is_an_error_at_the_translation() {
    let e = cube_with("translate = [1e38, 0, 0]")
        .unwrap_err()
        .to_string();
    assert_has(
        &e,
        &[
            "t.toml:11:27",
            "`meshes[0].transform.translate`",
            "cube.obj",
            "2 across in x, to x = 1e38",
            "collapses flat",
        ],
    );
    // Overflow by translation names the translation, not the scale that precedes it.
    let e = cube_with("scale = 1e37, translate = [3.4e38, 0, 0]")
        .unwrap_err()
        .to_string();
    assert_has(
        &e,
        &[
            "`meshes[0].transform.translate`",
            "overflows f32",
            "to [inf",
        ],
    );
    // A translation the mesh survives is accepted.
    assert_eq!(
        cube_with("translate = [1e3, 0, 0]")
            .unwrap()
            .scene
            .triangle_count(),
        12
    );
}

#[test]
fn triangles_only_rounding_made_degenerate_are_counted_with_the_transform() {
    // A unit triangle and a sliver 1e-4 across: 1e4 away, f32 values are 1/1024 apart, so
    // the sliver's corners meet while the mesh keeps its shape.
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0.5 0.5 0\nv 0.5001 0.5 0\nv 0.5 0.5001 0\nf 1 2 3\nf 4 5 6\n";
    let dir = fixture("sliver", &[("s.obj", obj)]);
    let toml =
        with_head("\n[[meshes]]\nfile = \"s.obj\"\ntransform = { translate = [1e4, 1e4, 0] }\n");
    let l = scene::load_str(&toml, &dir, "t.toml").unwrap();
    assert_eq!(l.scene.triangle_count(), 1);
    assert_has(
        &l.warnings.join("\n"),
        &[
            "dropped 1 degenerate triangle(s)",
            "1 of them made degenerate by `meshes[0].transform`",
        ],
    );
}

#[test]
fn transform_that_overflows_the_vertices() {
    let e = err(&with_head(
        "\n[[meshes]]\nfile = \"tri.obj\"\ntransform = { scale = 1e38, translate = [3e38, 0, 0] }\n",
    ));
    assert_has(
        &e,
        &["t.toml:11", "meshes[0].transform.translate", "finite"],
    );
}

fn obj_err(obj: &str) -> String {
    let dir = fixture("obj-err", &[("m.obj", obj)]);
    match scene_support::load_obj_in(&dir, "m.obj", "") {
        Ok(_) => panic!("expected an error for OBJ:\n{obj}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn obj_index_out_of_range() {
    let e = obj_err("v 0 0 0\nv 1 0 0\nv 0 1 0\n# a comment\nf 1 2 4\n");
    assert_has(
        &e,
        &["m.obj:5", "`4`", "vertex 4", "from 1 to 3", "from -3 to -1"],
    );
}

#[test]
fn obj_negative_index_out_of_range() {
    let e = obj_err("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n");
    assert_has(&e, &["m.obj:4", "vertex -4", "from -3 to -1"]);
}

#[test]
fn obj_index_zero() {
    let e = obj_err("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n");
    assert_has(&e, &["m.obj:4", "vertex 0", "from 1 to 3"]);
}

#[test]
fn obj_normal_and_texture_indices_out_of_range() {
    let e = obj_err("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//2\n");
    assert_has(&e, &["m.obj:5", "`3//2`", "normal 2", "from 1 to 1"]);
    let e = obj_err("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/-99999999999999/1 2 3\n");
    assert_has(
        &e,
        &[
            "m.obj:4",
            "texture coordinate",
            "no texture coordinate is defined",
        ],
    );
}

#[test]
fn obj_face_reference_that_is_no_number() {
    let e = obj_err("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n");
    assert_has(&e, &["m.obj:4", "`x`", "v/vt/vn"]);
}

#[test]
fn obj_non_finite_vertex() {
    let e = obj_err("v 0 0 0\nv 1 0 0\nv 0 nan 0\nf 1 2 3\n");
    assert_has(
        &e,
        &["m.obj:3", "`v 0 nan 0`", "not finite", "finite coordinates"],
    );
    let e = obj_err("v 0 0 0\nv 1 0 0\nv 0 1e39 0\nf 1 2 3\n");
    assert_has(&e, &["m.obj:3", "not finite"]);
}

#[test]
fn obj_malformed_statements() {
    let e = obj_err("v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n");
    assert_has(
        &e,
        &[
            "m.obj:2",
            "`v 1 0`",
            "fewer than three coordinates",
            "`v x y z`",
        ],
    );
    let e = obj_err("v 0 0 0\nv 1 0 0 0\nv 0 1 0\nf 1 2 3\n");
    assert_has(&e, &["m.obj:2", "the weight w is 0"]);
    let e = obj_err("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0\nf 1 2 3\n");
    assert_has(&e, &["m.obj:4", "`vn x y z`"]);
    let e = obj_err("v 0 0 0 1 0 0\nv 1 0 0\nv 0 1 0 1 0 0\nf 1 2 3\n");
    assert_has(&e, &["m.obj:2", "no vertex colour", "on every `v` line"]);
}

// --- Scenes built in code -------------------------------------------------------------------

fn code_scene() -> Scene {
    let mut s = scene::default_scene();
    s.meshes.truncate(1);
    s
}

#[test]
fn the_builtin_scene_is_valid() {
    scene::default_scene().validate().unwrap();
}

#[test]
fn code_attenuation_all_zero_is_an_error_not_a_division() {
    let mut s = code_scene();
    s.lights[0].attenuation = Attenuation {
        constant: 0.0,
        linear: 0.0,
        quadratic: 0.0,
        clamp: true,
    };
    let e = s.validate().unwrap_err().to_string();
    assert_has(&e, &["scene:", "`lights[0].attenuation`", "divide by zero"]);
}

#[test]
fn code_fov_and_size() {
    let mut s = code_scene();
    s.camera.fov_y_degrees = 180.0;
    assert_has(
        &s.validate().unwrap_err().to_string(),
        &["`camera.fov_y_degrees` = 180", "(0, 180)"],
    );
    let mut s = code_scene();
    s.camera.width = 0;
    assert_has(
        &s.validate().unwrap_err().to_string(),
        &["`camera.width` = 0"],
    );
}

#[test]
fn code_material_values() {
    let mut s = code_scene();
    s.materials.push(Material {
        name: "bad".into(),
        ior: f32::NAN,
        ..Material::default()
    });
    let i = s.materials.len() - 1;
    assert_has(
        &s.validate().unwrap_err().to_string(),
        &[&format!("`materials[{i}].ior` = NaN"), "> 0"],
    );
}

#[test]
fn code_material_index_out_of_range() {
    let mut s = code_scene();
    s.meshes[0].material = 99;
    let n = s.materials.len();
    assert_has(
        &s.validate().unwrap_err().to_string(),
        &["`meshes[0].material` = 99", &format!("below {n}")],
    );
}

#[test]
fn code_mesh_geometry() {
    let mut s = code_scene();
    s.meshes.push(Mesh {
        uvs: None,
        name: "broken".into(),
        positions: vec![Vec3::ZERO, Vec3::X, Vec3::new(0.0, f32::NAN, 0.0)],
        normals: None,
        triangles: vec![[0, 1, 2]],
        material: 0,
    });
    let e = s.validate().unwrap_err();
    assert!(matches!(e, SceneError::Mesh { .. }), "{e:?}");
    assert_has(&e.to_string(), &["mesh 'broken'", "vertex 2", "finite"]);

    let mut s = code_scene();
    s.meshes[0].triangles.push([0, 1, 1000]);
    assert_has(
        &s.validate().unwrap_err().to_string(),
        &["vertex index 1000", "valid: 0..="],
    );
}

#[test]
fn code_normals_must_be_unit_and_one_per_vertex() {
    let mut s = code_scene();
    let n = s.meshes[0].positions.len();
    s.meshes[0].normals = Some(vec![Vec3::new(0.0, 2.0, 0.0); n]);
    assert_has(
        &s.validate().unwrap_err().to_string(),
        &["`meshes[0].normals[0]` = [0, 2, 0]", "unit vector"],
    );
    s.meshes[0].normals = Some(vec![Vec3::Y; n + 1]);
    assert_has(
        &s.validate().unwrap_err().to_string(),
        &["meshes[0].normals", "one normal per vertex"],
    );
}

#[test]
fn the_scene_file_must_exist() {
    let e = scene::load(std::path::Path::new("/nonexistent/whitted/scene.toml")).unwrap_err();
    assert_has(
        &e.to_string(),
        &[
            "cannot read scene file '/nonexistent/whitted/scene.toml'",
            "TOML",
        ],
    );
}

#[test]
fn fixture_helper_writes_files() {
    let dir = fixture("helper", &[("tri.obj", TRIANGLE_OBJ)]);
    assert!(dir.join("tri.obj").is_file());
}

#[test]
fn more_reflected_plus_refracted_than_arrives_is_a_warning() {
    let loaded = load(&with_head(
        "\n[materials.odd]\nkr = 0.7\nkt = 0.6\n\n[materials.fine]\nkr = 0.5\nkt = 0.5\n\n[[meshes]]\nfile = \"tri.obj\"\nmaterial = \"odd\"\n\n[[meshes]]\nfile = \"tri.obj\"\nmaterial = \"fine\"\n",
    ))
    .unwrap();
    let odd: Vec<_> = loaded
        .warnings
        .iter()
        .filter(|w| w.contains("k_r + k_t"))
        .collect();
    assert_eq!(odd.len(), 1, "{:?}", loaded.warnings);
    assert_has(odd[0], &["material 'odd'", "1.3", "> 1", "energy"]);
}

// --- What the parser says ------------------------------------------------------------------

#[test]
fn a_duplicate_key_or_table_is_named_with_its_first_line() {
    let e = err(&with_head("\n[render]\nspp = 4\nspp = 5\n"));
    assert_has(
        &e,
        &[
            "t.toml:11:1",
            "duplicate key `spp` in `[render]`",
            "first written at line 10",
        ],
    );
    let e = err(&with_head("\n[render]\nspp = 4\n[render]\nmax_depth = 2\n"));
    assert_has(
        &e,
        &[
            "t.toml:11:2",
            "the table `[render]` is written twice",
            "first at line 9",
        ],
    );
}

#[test]
fn an_integer_that_does_not_fit_says_what_the_key_accepts() {
    for (key, value, accepted) in [
        (
            "spp",
            "99999999999",
            "a whole number of samples per pixel from 1 to 65536",
        ),
        (
            "spp",
            "99999999999999999999",
            "a whole number of samples per pixel from 1 to 65536",
        ),
        ("max_depth", "-1", "a whole recursion depth from 0 to 64"),
        (
            "seed",
            "-1",
            "a whole number from 0 to 18446744073709551615",
        ),
        ("area_light_samples", "1.5", "from 1 to 4096"),
    ] {
        let e = err(&render(&format!("{key} = {value}")));
        assert_has(&e, &[&format!("`render.{key}`"), value, accepted]);
        assert!(!e.contains("i128") && !e.contains("expected u"), "{e}");
    }
}

#[test]
fn a_scene_file_that_is_not_utf8_names_line_column_and_byte_offset() {
    let dir = fixture("latin1", &[]);
    let path = dir.join("latin1.toml");
    let mut bytes = HEAD.as_bytes().to_vec();
    bytes.extend_from_slice(b"# caf\xe9\n");
    std::fs::write(&path, &bytes).unwrap();
    let e = scene::load(&path).unwrap_err().to_string();
    let offset = HEAD.len() + "# caf".len();
    assert_has(
        &e,
        &[
            &format!("latin1.toml:{}:6", HEAD.lines().count() + 1),
            &format!("the byte 0xE9 at byte offset {offset} is not valid UTF-8"),
            "must be UTF-8",
        ],
    );
}

#[test]
fn control_characters_in_keys_and_names_are_escaped() {
    let e = err(&with_head("\n\"\\u001b]0;owned\\u0007\" = 1\n"));
    assert!(!e.contains('\u{1b}') && !e.contains('\u{7}'), "{e:?}");
    assert_has(&e, &["\\u{1b}]0;owned\\u{7}"]);
    let e = err(&with_head(
        "\n[[meshes]]\nfile = \"tri.obj\"\nmaterial = \"\\u001b[2J\"\n",
    ));
    assert!(!e.contains('\u{1b}'), "{e:?}");
    assert_has(&e, &["`meshes[0].material` = \"\\u{1b}[2J\""]);
    let long = "k".repeat(5000);
    let e = err(&with_head(&format!("\n[render]\n{long} = 1\n")));
    assert!(e.len() < 2000, "{} bytes", e.len());
    assert_has(&e, &["more bytes)"]);
}

// --- Nothing to render ----------------------------------------------------------------------

#[test]
fn a_scene_with_no_meshes_is_refused_naming_the_file() {
    let e = err(HEAD);
    assert_has(
        &e,
        &[
            "t.toml: the scene has nothing to render: it has no [[meshes]] entries",
            "[[meshes]] entry",
        ],
    );
}

#[test]
fn a_scene_whose_triangles_were_all_dropped_says_what_was_dropped_where() {
    let dir = fixture(
        "dropped",
        &[
            ("flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\nf 1 1 2\n"),
            ("none.obj", "v 0 0 0\n"),
        ],
    );
    let toml = with_head("\n[[meshes]]\nfile = \"flat.obj\"\n\n[[meshes]]\nfile = \"none.obj\"\n");
    let e = scene::load_str(&toml, &dir, "t.toml").unwrap_err();
    assert!(matches!(e, SceneError::NothingToRender { .. }), "{e:?}");
    assert_has(
        &e.to_string(),
        &[
            "t.toml: the scene has nothing to render",
            "meshes[0] `flat.obj` (t.toml:10:8) gave no triangle: all its 2 triangle(s) are degenerate",
            "meshes[1] `none.obj` (t.toml:13:8) gave no triangle: it has no face",
        ],
    );
}

/// A scene far out (mesh and camera near 3e38) is moved next to the origin; a light far on
/// the other side would leave f32 after that move, and is refused at its own key and line,
/// quoting what the file wrote.
#[test]
fn a_light_that_recentring_takes_out_of_f32_is_an_error_at_the_light() {
    let cube = "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nf 1 2 3\nf 1 3 4\n";
    let dir = fixture("far-light", &[("quad.obj", cube)]);
    let toml = "[camera]\nposition = [3e38, 0, 5]\nlook_at = [3e38, 0, 0]\n\n\
                [[lights]]\nposition = [-3e38, 0, 2]\nintensity = 1\n\n\
                [[meshes]]\nfile = \"quad.obj\"\ntransform = { translate = [3e38, 0, 0] }\n";
    let e = scene::load_str(toml, &dir, "far.toml")
        .unwrap_err()
        .to_string();
    assert_has(
        &e,
        &[
            "far.toml:6",
            "`lights[0].position`",
            "f32's range",
            "moved by",
        ],
    );
}

/// A folder with a unit quad at z = -1, `quad.obj`.
fn far_camera_dir(name: &str) -> std::path::PathBuf {
    let quad = "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nf 1 2 3\nf 1 3 4\n";
    fixture(name, &[("quad.obj", quad)])
}

/// A scene whose camera sits at (1e6, 0, 1e6) and looks at a point 0.014 away (the look-at
/// point on line 3), with one light and the quad placed by `transform`.
fn far_camera_scene(light: &str, transform: &str) -> String {
    far_camera_looking_at("[1000000.01, 0, 999999.99]", light, transform)
}

/// [`far_camera_scene`] with the look-at point `look_at`.
fn far_camera_looking_at(look_at: &str, light: &str, transform: &str) -> String {
    format!(
        "[camera]\nposition = [1000000, 0, 1000000]\nlook_at = {look_at}\n\n\
         [[lights]]\nposition = {light}\nintensity = 1\n\n\
         [[meshes]]\nfile = \"quad.obj\"\n{transform}\n"
    )
}

/// A camera 1e6 from the origin whose look-at point is 0.01 from it (f32 values there are
/// 0.06 apart, so in f32 the two are the same point): the direction is taken from the
/// file's exact values, and the recentred scene keeps it.
#[test]
fn a_far_camera_looking_at_a_point_nearer_than_f32_spacing_loads_recentred() {
    let toml = far_camera_scene(
        "[1000000, 0, 999998]",
        "transform = { translate = [1000000, 0, 999995] }",
    );
    let loaded = scene::load_str(&toml, &far_camera_dir("far-camera"), "far.toml")
        .expect("a far camera loads");
    assert_ne!(loaded.origin, glam::DVec3::ZERO, "the scene is recentred");
    let c = &loaded.scene.camera;
    let forward = (c.look_at - c.position).normalize();
    // Recentred, both ends lie within a few units of the origin, where f32's steps are
    // 4.8e-7: the direction is off by at most about 2 · 4.8e-7 / 0.014 ≈ 7e-5 rad.
    let want = glam::Vec3::new(1.0, 0.0, -1.0).normalize();
    assert!(forward.angle_between(want) < 1e-4, "{forward}");
}

/// The same camera with the scene's meshes at the origin: nothing recentres it (the scene
/// spans 1e6), so in f32 its look-at point is its position, and that is refused at
/// `camera.look_at` after loading.
#[test]
fn a_far_camera_that_recentring_cannot_help_is_refused_at_its_look_at() {
    let toml = far_camera_scene("[0, 0, 3]", "");
    let e = scene::load_str(&toml, &far_camera_dir("far-camera-near-mesh"), "far.toml")
        .unwrap_err()
        .to_string();
    assert_has(
        &e,
        &[
            "far.toml:3",
            "1000000.01",
            "camera.look_at",
            "after rounding to f32",
            "farther away",
        ],
    );
}

/// A far camera that recentring cannot help, whose rounded view direction becomes parallel
/// to `up` (look-at 0.01 off in x and z, 0.07 in y: in f32 only the y step survives): refused
/// at `camera.up`, with the file's location and the reason.
#[test]
fn a_far_camera_whose_rounded_direction_is_parallel_to_up_is_refused_with_its_line() {
    let toml = far_camera_looking_at("[1000000.01, 0.07, 999999.99]", "[0, 0, 3]", "");
    let e = scene::load_str(&toml, &far_camera_dir("far-camera-up"), "far.toml")
        .unwrap_err()
        .to_string();
    assert_has(
        &e,
        &[
            "far.toml",
            "camera.up",
            "after rounding to f32",
            "farther away",
        ],
    );
}

/// A far camera whose direction rounding turns by 37° (look-at 0.04 and 0.03 away, where
/// f32's steps are 0.0625): loaded, with a warning that says by how much and what to do.
#[test]
fn a_far_camera_whose_direction_rounding_turns_is_warned_about() {
    let toml = far_camera_looking_at("[1000000.04, 0, 999999.97]", "[0, 0, 3]", "");
    let loaded = scene::load_str(&toml, &far_camera_dir("far-camera-turn"), "far.toml")
        .expect("loads, with a warning");
    let w = loaded.warnings.join("\n");
    assert_has(
        &w,
        &["far.toml", "camera.look_at", "turns by", "farther away"],
    );
}
