//! Files that are not what a scene expects: named pipes and devices where a scene, mesh or
//! material file should be (refused before they are opened, so nothing blocks or reads
//! forever), and text files that start with a UTF-8 byte-order mark (read as if it were not
//! there, with LF or CRLF line ends).

mod scene_support;

use scene_support::{fixture, temp_dir, HEAD};
use std::path::Path;
use std::sync::mpsc;
use std::time::Duration;
use whitted::scene::{self, LoadedScene, SceneError};

/// Loads `path` on another thread and gives up after 20 s, so that a regression (a blocking
/// `open` of a FIFO, an endless read of a device) fails this test instead of hanging the suite.
fn load_within_time(path: &Path) -> Result<LoadedScene, SceneError> {
    let (tx, rx) = mpsc::channel();
    let p = path.to_path_buf();
    std::thread::spawn(move || {
        let _ = tx.send(scene::load(&p));
    });
    rx.recv_timeout(Duration::from_secs(20))
        .unwrap_or_else(|_| panic!("loading {} did not finish in 20 s", path.display()))
}

/// A named pipe with no writer at `path`, made with coreutils' `mkfifo`.
fn mkfifo(path: &Path) {
    let status = std::process::Command::new("mkfifo")
        .arg(path)
        .status()
        .expect("mkfifo (coreutils) runs");
    assert!(status.success(), "mkfifo {}", path.display());
}

fn scene_with_mesh(dir: &Path, mesh: &str) -> std::path::PathBuf {
    let path = dir.join("scene.toml");
    std::fs::write(&path, format!("{HEAD}\n[[meshes]]\nfile = \"{mesh}\"\n")).unwrap();
    path
}

#[test]
fn a_fifo_as_the_scene_file_is_refused_without_blocking() {
    let dir = temp_dir("fifo-scene");
    let fifo = dir.join("scene.toml");
    mkfifo(&fifo);
    let e = load_within_time(&fifo).unwrap_err().to_string();
    assert!(
        e.contains("scene.toml") && e.contains("named pipe (FIFO), not a regular file"),
        "{e}"
    );
}

#[test]
fn a_fifo_as_a_mesh_file_is_refused_without_blocking() {
    let dir = temp_dir("fifo-mesh");
    mkfifo(&dir.join("m.obj"));
    let e = load_within_time(&scene_with_mesh(&dir, "m.obj"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("meshes[0].file") && e.contains("named pipe (FIFO), not a regular file"),
        "{e}"
    );
}

#[test]
fn a_fifo_as_an_mtl_file_costs_its_materials_not_the_load() {
    let dir = fixture(
        "fifo-mtl",
        &[(
            "m.obj",
            "mtllib m.mtl\nusemtl red\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
        )],
    );
    mkfifo(&dir.join("m.mtl"));
    let loaded = load_within_time(&scene_with_mesh(&dir, "m.obj")).unwrap();
    assert!(
        loaded
            .warnings
            .iter()
            .any(|w| w.contains("m.mtl") && w.contains("not a regular file")),
        "{:?}",
        loaded.warnings
    );
}

#[test]
fn character_devices_are_refused_as_scene_and_mesh_files() {
    // Their metadata says 0 bytes, so a size check alone would let an endless read through.
    for device in ["/dev/urandom", "/dev/zero"] {
        if !Path::new(device).exists() {
            eprintln!("skipped {device}: not on this system");
            continue;
        }
        let e = load_within_time(Path::new(device)).unwrap_err().to_string();
        assert!(e.contains("a character device, not a regular file"), "{e}");
        let dir = temp_dir("device-mesh");
        let e = load_within_time(&scene_with_mesh(&dir, device))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("meshes[0].file") && e.contains("a character device"),
            "{e}"
        );
    }
}

#[test]
fn a_folder_as_a_mesh_file_is_refused() {
    let dir = temp_dir("folder-mesh");
    std::fs::create_dir(dir.join("m.obj")).unwrap();
    let e = load_within_time(&scene_with_mesh(&dir, "m.obj"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("a folder, not a regular file"), "{e}");
}

/// Four vertices, the first at the origin, and one face over the first three: with the mark
/// read as part of line 1 the origin would be lost and `f 1 2 3` would use (1,0,0) (0,1,0)
/// (5,5,5).
const QUAD_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 5 5\nf 1 2 3\n";

#[test]
fn a_byte_order_mark_at_the_start_of_an_obj_is_not_part_of_its_first_line() {
    for eol in ["\n", "\r\n"] {
        let obj = format!("\u{feff}{}", QUAD_OBJ.replace('\n', eol));
        let dir = fixture("bom-obj", &[("m.obj", &obj)]);
        let loaded = load_within_time(&scene_with_mesh(&dir, "m.obj")).unwrap();
        let m = &loaded.scene.meshes[0];
        assert_eq!(m.triangles.len(), 1, "{eol:?}");
        let corners = m.triangles[0].map(|i| m.positions[i as usize]);
        assert_eq!(
            corners,
            [glam::Vec3::ZERO, glam::Vec3::X, glam::Vec3::Y],
            "{eol:?}"
        );
        assert_eq!(
            loaded.scene.bounds(),
            Some((glam::Vec3::ZERO, glam::Vec3::new(1.0, 1.0, 0.0))),
            "{eol:?}"
        );
    }
}

#[test]
fn a_byte_order_mark_does_not_hide_the_first_line_of_an_mtl_or_a_scene_file() {
    let mtl = "\u{feff}newmtl red\r\nKd 1 0 0\r\n";
    let obj = "mtllib m.mtl\nusemtl red\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    let dir = fixture("bom-mtl", &[("m.obj", obj), ("m.mtl", mtl)]);
    let path = dir.join("scene.toml");
    std::fs::write(
        &path,
        format!("\u{feff}{HEAD}\n[[meshes]]\nfile = \"m.obj\"\n"),
    )
    .unwrap();
    let loaded = load_within_time(&path).unwrap();
    let s = &loaded.scene;
    let m = &s.materials[s.meshes[0].material as usize];
    assert_eq!(m.name, "red", "{:?}", loaded.warnings);
    assert_eq!(m.diffuse_color, glam::Vec3::X);
    // The same scene text in memory, mark and all.
    let text = format!("\u{feff}{HEAD}\n[[meshes]]\nfile = \"m.obj\"\n");
    assert!(scene::load_str(&text, &dir, "mem.toml").is_ok());
}
