//! Malformed real-world OBJ files: each gets a clear error (naming the file and line where
//! one is known) or loads what is valid, and never panics or exhausts memory.

use std::io::Write;
use std::path::{Path, PathBuf};
use whitted::scene::{load, load_with_limits, Limits, SceneError};

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("whitted-malformed-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A scene file next to `obj` that loads it.
fn scene_for(d: &Path, obj_name: &str) -> PathBuf {
    let p = d.join("scene.toml");
    std::fs::write(
        &p,
        format!("[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n\n[[lights]]\nposition = [0, 3, 3]\nintensity = 1\n\n[[meshes]]\nfile = \"{obj_name}\"\n"),
    )
    .unwrap();
    p
}

fn load_obj_text(name: &str, text: &[u8]) -> Result<whitted::scene::LoadedScene, SceneError> {
    let d = dir(name);
    std::fs::write(d.join("m.obj"), text).unwrap();
    load(&scene_for(&d, "m.obj"))
}

/// A small but realistic OBJ: a grid with normals, two objects, comments.
fn realistic_obj() -> String {
    let mut s = String::from("# exported by hand\nmtllib none.mtl\no grid\n");
    for j in 0..20 {
        for i in 0..20 {
            s.push_str(&format!("v {} {} 0.0\n", i as f32 * 0.1, j as f32 * 0.1));
        }
    }
    s.push_str("vn 0 0 1\ns 1\n");
    for j in 0..19 {
        for i in 0..19 {
            let a = j * 20 + i + 1;
            s.push_str(&format!(
                "f {a}//1 {}//1 {}//1 {}//1\n",
                a + 1,
                a + 21,
                a + 20
            ));
        }
    }
    s
}

#[test]
fn truncated_files_load_what_is_complete_or_fail_clearly() {
    let full = realistic_obj();
    let bunny = std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/scenes/meshes/stanford-bunny.obj"),
    )
    .ok();
    let mut texts = vec![full.into_bytes()];
    texts.extend(bunny);
    for (k, text) in texts.iter().enumerate() {
        // Cut at many places, including mid-number and mid-line.
        for cut in (1..text.len()).step_by((text.len() / 37).max(1)) {
            match load_obj_text(&format!("trunc{k}-{cut}"), &text[..cut]) {
                Ok(l) => assert!(l.scene.validate().is_ok()),
                Err(e) => {
                    let m = e.to_string();
                    assert!(m.contains("m.obj"), "the error must name the file: {m}");
                }
            }
        }
    }
}

#[test]
fn zero_and_out_of_range_indices_name_the_line() {
    for (face, what) in [
        ("f 0 1 2", "0"),
        ("f 1 2 9", "9"),
        ("f -7 1 2", "-7"),
        ("f 1 2 99999999999999999999", ""),
    ] {
        let text = format!("v 0 0 0\nv 1 0 0\nv 0 1 0\n{face}\n");
        let e = load_obj_text("idx", text.as_bytes())
            .expect_err(face)
            .to_string();
        assert!(e.contains("m.obj:4"), "{face}: {e}");
        assert!(e.contains(what), "{face}: {e}");
    }
}

#[test]
fn nan_and_inf_coordinates_name_the_line() {
    for v in ["v nan 0 0", "v 0 inf 0", "v 0 0 -inf", "v 1e39 0 0"] {
        let text = format!("v 0 0 0\nv 1 0 0\n{v}\nf 1 2 3\n");
        let e = load_obj_text("nan", text.as_bytes())
            .expect_err(v)
            .to_string();
        assert!(e.contains("m.obj:3"), "{v}: {e}");
        assert!(e.to_lowercase().contains("finite"), "{v}: {e}");
    }
}

#[test]
fn binary_garbage_never_panics() {
    let mut rng = whitted::mesh::procedural::SplitMix64(99);
    for n in [1usize, 7, 100, 4096, 65536] {
        for _ in 0..5 {
            let bytes: Vec<u8> = (0..n).map(|_| rng.next_u64() as u8).collect();
            // Any outcome but a panic is fine; a successful load must validate.
            if let Ok(l) = load_obj_text("garbage", &bytes) {
                assert!(l.scene.validate().is_ok());
            }
        }
    }
    // PNG bytes named .obj: an error or an empty mesh list, not a crash.
    let png = b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR\0\0\0\x01\0\0\0\x01\x08\x06\0\0\0\x1f\x15\xc4\x89";
    let _ = load_obj_text("png", png);
}

/// A 1 GiB file that is one line (a sparse file: no disk space used): refused before it is
/// read, with a message saying how to raise the limit. A long line under the caps is parsed.
#[test]
fn a_one_gib_line_is_refused_by_the_file_size_cap() {
    let d = dir("huge");
    let f = std::fs::File::create(d.join("huge.obj")).unwrap();
    f.set_len(1 << 30).unwrap();
    let t = std::time::Instant::now();
    let e = load(&scene_for(&d, "huge.obj"))
        .expect_err("1 GiB is over the default cap")
        .to_string();
    assert!(
        e.contains("huge.obj") && e.contains("--max-file-size") && e.contains("1073741824"),
        "{e}"
    );
    // Refused from the file's size alone: no gigabyte was read.
    assert!(t.elapsed().as_secs_f64() < 5.0);

    // A lower cap refuses smaller files too, and the scene file itself is capped.
    let small = Limits {
        max_file_bytes: 100,
        ..Limits::default()
    };
    let e = load_with_limits(&scene_for(&d, "huge.obj"), &small)
        .expect_err("scene file over 100 bytes")
        .to_string();
    assert!(e.contains("--max-file-size"), "{e}");

    // A long line under the line-length limit is parsed: a 1 MiB face line with hundreds of
    // thousands of indices, one out of range at its end.
    let mut text = String::from("v 0 0 0\nv 1 0 0\nv 0 1 0\nf");
    while text.len() < (1 << 20) - 8 {
        text.push_str(" 1 2 3");
    }
    text.push_str(" 4\n");
    std::fs::write(d.join("long.obj"), &text).unwrap();
    let e = load(&scene_for(&d, "long.obj"))
        .expect_err("vertex 4 does not exist")
        .to_string();
    assert!(
        e.contains("long.obj:4") && e.contains("refers to vertex 4, which does not exist"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// A 1 GiB file (sparse: no disk space used) whose third line is all the rest, with the file
/// size cap raised above it: refused for its line length, with the file, the line and the
/// limit, and quickly, because the line check stops one byte past the limit.
#[test]
fn a_one_gib_line_under_a_raised_size_cap_is_refused_by_its_length() {
    let d = dir("huge-line");
    let path = d.join("huge.obj");
    let mut f = std::fs::File::create(&path).unwrap();
    f.write_all(b"v 0 0 0\nv 1 0 0\n").unwrap();
    f.set_len(1 << 30).unwrap();
    drop(f);
    let raised = Limits {
        max_file_bytes: 2 << 30,
        ..Limits::default()
    };
    let t = std::time::Instant::now();
    let e = load_with_limits(&scene_for(&d, "huge.obj"), &raised)
        .expect_err("a 1 GiB line is over the line-length limit")
        .to_string();
    let took = t.elapsed();
    assert!(
        e.contains("huge.obj") && e.contains("line 3 is longer than 1048576 bytes"),
        "{e}"
    );
    assert!(took.as_secs_f64() < 10.0, "{took:?}");
    let _ = std::fs::remove_dir_all(&d);
}

/// The line-length limit is inclusive, and holds for MTL files too.
#[test]
fn line_length_limit_is_exact_and_covers_mtl_files() {
    const LIMIT: usize = 1 << 20;
    let d = dir("line-limit");
    let comment = |len: usize| format!("#{}\n", "x".repeat(len - 1));
    let obj = format!(
        "mtllib m.mtl\n{}v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n",
        comment(LIMIT)
    );
    std::fs::write(d.join("m.obj"), &obj).unwrap();
    std::fs::write(d.join("m.mtl"), "newmtl red\nKd 1 0 0\n").unwrap();
    let loaded = load(&scene_for(&d, "m.obj")).expect("a line of exactly 1 MiB is accepted");
    assert_eq!(loaded.scene.triangle_count(), 1);

    std::fs::write(d.join("m.obj"), obj.replacen('#', "##", 1)).unwrap();
    let e = load(&scene_for(&d, "m.obj"))
        .expect_err("one byte over")
        .to_string();
    assert!(
        e.contains("m.obj") && e.contains("line 2 is longer than 1048576 bytes"),
        "{e}"
    );

    std::fs::write(
        d.join("m.obj"),
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n",
    )
    .unwrap();
    std::fs::write(
        d.join("m.mtl"),
        format!("newmtl red\nKd 1 0 0\n{}", comment(LIMIT + 1)),
    )
    .unwrap();
    // As with any broken MTL file, its materials give way to the default one, with a warning.
    let loaded = load(&scene_for(&d, "m.obj")).expect("an MTL problem is a warning");
    let w = loaded.warnings.join("\n");
    assert!(
        w.contains("m.mtl") && w.contains("line 3 is longer than 1048576 bytes"),
        "{w}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn triangle_and_sample_caps_are_clear_errors() {
    let d = dir("caps");
    std::fs::write(d.join("m.obj"), realistic_obj()).unwrap();
    let few = Limits {
        max_triangles: 100,
        ..Limits::default()
    };
    let e = load_with_limits(&scene_for(&d, "m.obj"), &few)
        .expect_err("722 triangles")
        .to_string();
    assert!(e.contains("722") && e.contains("--max-triangles"), "{e}");
    let samples = Limits {
        max_samples: 1000,
        ..Limits::default()
    };
    let e = load_with_limits(&scene_for(&d, "m.obj"), &samples)
        .expect_err("640×480")
        .to_string();
    assert!(e.contains("--max-samples") && e.contains("640"), "{e}");
}

/// Whether a message is safe for a terminal: no control character at all.
fn assert_printable(m: &str) {
    assert!(
        !m.chars().any(char::is_control),
        "a control character got through: {m:?}"
    );
}

#[test]
fn terminal_control_sequences_in_obj_and_mtl_lines_are_escaped_and_cut() {
    // A face element that retitles and clears a terminal, then a megabyte of garbage.
    let evil = "\x1b]0;owned\x07\x1b[2J";
    let text = format!(
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 {evil}{}\n",
        "x".repeat(1 << 19)
    );
    let e = load_obj_text("escape-face", text.as_bytes())
        .unwrap_err()
        .to_string();
    assert_printable(&e);
    assert!(
        e.contains("m.obj:4") && e.contains("\\u{1b}]0;owned\\u{7}\\u{1b}[2J"),
        "{e}"
    );
    assert!(
        e.contains("more bytes)") && e.len() < 1000,
        "{} bytes",
        e.len()
    );

    // The same in an MTL line (a warning: the MTL costs its materials), in a usemtl name,
    // and in an object name (which becomes the mesh's name).
    let d = dir("escape-mtl");
    std::fs::write(
        d.join("m.obj"),
        format!("mtllib m.mtl\no {evil}\nusemtl {evil}\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"),
    )
    .unwrap();
    std::fs::write(d.join("m.mtl"), format!("newmtl a\nNs {evil}\n")).unwrap();
    let l = load(&scene_for(&d, "m.obj")).unwrap();
    l.warnings.iter().for_each(|w| assert_printable(w));
    let w = l.warnings.join("\n");
    assert!(
        w.contains("m.mtl:2") && w.contains("`Ns \\u{1b}]0;owned"),
        "{w}"
    );
    assert!(w.contains("usemtl '\\u{1b}]0;owned"), "{w}");
    assert_printable(&l.scene.meshes[0].name);
    assert!(
        l.scene.meshes[0]
            .name
            .ends_with("/\\u{1b}]0;owned\\u{7}\\u{1b}[2J"),
        "{}",
        l.scene.meshes[0].name
    );

    // In the path of a file that does not exist.
    let d = dir("escape-path");
    let e = load(&scene_for(&d, "\\u001b[2J.obj"))
        .unwrap_err()
        .to_string();
    assert_printable(&e);
    assert!(e.contains("\\u{1b}[2J.obj"), "{e}");
}

#[test]
fn a_bare_f_line_is_ignored_with_a_warning_naming_its_line() {
    for (face, line) in [("f", 5), ("f 1 2", 5), ("f   ", 5)] {
        let text = format!("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n{face}\nf 3 2 1\n");
        let l =
            load_obj_text("bare-f", text.as_bytes()).unwrap_or_else(|e| panic!("{face:?}: {e}"));
        assert_eq!(l.scene.triangle_count(), 2, "{face:?}");
        let w = l.warnings.join("\n");
        assert!(
            w.contains(&format!(
                "m.obj:{line}: 1 face(s) with fewer than three vertices ignored"
            )),
            "{face:?}: {w}"
        );
        assert!(!w.contains("invalid polygon"), "{w}");
    }
}
