//! The `whitted` binary against hostile paths and arguments: `-o` through symbolic links and
//! at things that are not regular files (FIFOs, folders, devices), scenes that have nothing
//! to render (`info` and `render` refuse them alike), input that holds terminal control
//! sequences, and thread counts and negative numbers on every subcommand.

use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn whitted() -> Command {
    Command::new(env!("CARGO_BIN_EXE_whitted"))
}

/// A fresh folder for one test.
fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("whitted-hostile-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A one-triangle scene of 8×8 pixels in `dir`.
fn tiny_scene(dir: &Path) -> PathBuf {
    std::fs::write(dir.join("tri.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let scene = dir.join("tiny.toml");
    std::fs::write(
        &scene,
        "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\nwidth = 8\nheight = 8\n\
         [[lights]]\nposition = [0, 5, 5]\nintensity = 10\n[render]\nspp = 1\n\
         [[meshes]]\nfile = \"tri.obj\"\n",
    )
    .unwrap();
    scene
}

/// `whitted render SCENE -q -o OUT`.
fn render_to(scene: &Path, out: &Path) -> Output {
    whitted()
        .arg("render")
        .arg(scene)
        .args(["-q", "-o"])
        .arg(out)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The names in a folder, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut n: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    n.sort();
    n
}

/// The output path is still a symbolic link: the image went to its target.
fn assert_still_a_link(link: &Path) {
    assert!(
        std::fs::symlink_metadata(link)
            .unwrap()
            .file_type()
            .is_symlink(),
        "{} was replaced",
        link.display()
    );
}

#[test]
fn a_symbolic_link_is_written_through_to_its_target_and_stays_a_link() {
    let d = tmp("link");
    let scene = tiny_scene(&d);
    let images = d.join("images");
    std::fs::create_dir(&images).unwrap();
    let target = images.join("real.png");
    std::fs::write(&target, b"old").unwrap();
    let link = d.join("link.png");
    std::os::unix::fs::symlink("images/real.png", &link).unwrap();
    let o = render_to(&scene, &link);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_still_a_link(&link);
    assert_eq!(
        std::fs::read_link(&link).unwrap(),
        Path::new("images/real.png")
    );
    let img = image::open(&target).expect("the target holds the image");
    assert_eq!((img.width(), img.height()), (8, 8));
    // The temporary file went beside the target and is gone.
    assert_eq!(names(&images), ["real.png"]);
    // A chain of links ends at the same file.
    let second = d.join("second.png");
    std::os::unix::fs::symlink("link.png", &second).unwrap();
    std::fs::write(&target, b"old").unwrap();
    let o = render_to(&scene, &second);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(image::open(&target).is_ok());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_dangling_link_is_written_through_when_the_target_folder_exists() {
    let d = tmp("dangling");
    let scene = tiny_scene(&d);
    let link = d.join("link.png");
    std::os::unix::fs::symlink("new.png", &link).unwrap();
    let o = render_to(&scene, &link);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_still_a_link(&link);
    assert!(image::open(d.join("new.png")).is_ok());
    // Into a folder that does not exist: refused before rendering, naming both.
    let nowhere = d.join("nowhere.png");
    std::os::unix::fs::symlink("missing/new.png", &nowhere).unwrap();
    let o = render_to(&scene, &nowhere);
    let e = stderr(&o);
    assert!(!o.status.success());
    assert!(
        e.contains("nowhere.png") && e.contains("does not exist"),
        "{e}"
    );
    assert!(!d.join("missing").exists());
    let _ = std::fs::remove_dir_all(&d);
}

/// Renders to `out`, which must be refused with `what` named, leaving the folder as it was.
fn refused(scene: &Path, out: &Path, what: &str) {
    let dir = out.parent().unwrap();
    let before = names(dir);
    let o = render_to(scene, out);
    let e = stderr(&o);
    assert!(!o.status.success(), "{} was replaced", out.display());
    assert!(
        e.contains(&out.display().to_string())
            && e.contains(what)
            && e.contains("only a regular file is replaced"),
        "{e}"
    );
    assert_eq!(names(dir), before, "something was written");
}

#[test]
fn a_fifo_a_folder_or_a_device_at_the_output_path_is_refused() {
    let d = tmp("special");
    let scene = tiny_scene(&d);
    let fifo = d.join("pipe.png");
    let status = Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .expect("mkfifo (coreutils) runs");
    assert!(status.success());
    refused(&scene, &fifo, "a named pipe (FIFO)");
    assert!(std::fs::symlink_metadata(&fifo)
        .unwrap()
        .file_type()
        .is_fifo());

    let folder = d.join("folder.png");
    std::fs::create_dir(&folder).unwrap();
    refused(&scene, &folder, "a folder");
    assert!(folder.is_dir());

    // A link to /dev/null: its target is a device. /dev/null itself must never be renamed
    // over (as root a regression would replace it for the whole machine), so the library's
    // check runs first and the binary only when the check refuses.
    let null = Path::new("/dev/null");
    if std::fs::metadata(null).is_ok_and(|m| m.file_type().is_char_device()) {
        let link = d.join("null.png");
        std::os::unix::fs::symlink(null, &link).unwrap();
        let checked = whitted::film::check_output_path(&link);
        assert!(
            checked.is_err(),
            "a link to /dev/null would be written through"
        );
        refused(&scene, &link, "a character device");
        // The device path itself (its name has no image extension, so the format is what
        // refuses it first; either way nothing is written).
        assert!(whitted::film::check_output_path(null).is_err());
        let o = render_to(&scene, null);
        assert!(!o.status.success(), "-o /dev/null was accepted");
        assert!(std::fs::metadata(null)
            .unwrap()
            .file_type()
            .is_char_device());
    }

    // A device node of our own (as root, with mknod): safe to get wrong, in our folder.
    let node = d.join("device.png");
    let made = Command::new("mknod")
        .arg(&node)
        .args(["c", "1", "3"])
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if made {
        refused(&scene, &node, "a character device");
        assert!(std::fs::symlink_metadata(&node)
            .unwrap()
            .file_type()
            .is_char_device());
    } else {
        eprintln!("skipped the device node: mknod needs root");
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn info_and_render_refuse_a_scene_with_nothing_to_render_alike() {
    let d = tmp("empty");
    std::fs::write(d.join("flat.obj"), "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n").unwrap();
    let head = "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n";
    let empty = d.join("empty.toml");
    std::fs::write(&empty, head).unwrap();
    let dropped = d.join("dropped.toml");
    std::fs::write(&dropped, format!("{head}[[meshes]]\nfile = \"flat.obj\"\n")).unwrap();
    for (scene, needles) in [
        (
            &empty,
            vec!["empty.toml: the scene has nothing to render: it has no [[meshes]] entries"],
        ),
        (
            &dropped,
            vec![
                "dropped.toml: the scene has nothing to render",
                "meshes[0] `flat.obj`",
                "dropped.toml:5:8",
                "all its 1 triangle(s) are degenerate",
            ],
        ),
    ] {
        let info = whitted().arg("info").arg(scene).output().unwrap();
        let out = d.join("never.png");
        let render = render_to(scene, &out);
        let (ei, er) = (stderr(&info), stderr(&render));
        assert!(
            !info.status.success() && !render.status.success(),
            "{ei}\n{er}"
        );
        let error = |e: &str| {
            e.lines()
                .find(|l| l.starts_with("error:"))
                .unwrap_or("")
                .to_string()
        };
        assert_eq!(error(&ei), error(&er), "info and render disagree");
        for n in &needles {
            assert!(ei.contains(n), "expected {n:?} in\n{ei}");
        }
        assert!(!er.contains("acceleration structure"), "{er}");
        assert!(!er.contains("has no meshes"), "{er}");
        assert!(!out.exists());
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn terminal_control_sequences_in_input_never_reach_the_terminal() {
    let d = tmp("escapes");
    std::fs::write(
        d.join("evil.obj"),
        format!(
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 \x1b]0;owned\x07\x1b[2J{}\n",
            "x".repeat(4000)
        ),
    )
    .unwrap();
    let scene = d.join("evil.toml");
    std::fs::write(
        &scene,
        "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n[[meshes]]\nfile = \"evil.obj\"\n",
    )
    .unwrap();
    for cmd in ["info", "render"] {
        let mut c = whitted();
        c.arg(cmd).arg(&scene);
        if cmd == "render" {
            c.args(["-q", "-o"]).arg(d.join("never.png"));
        }
        let o = c.output().unwrap();
        let e = stderr(&o);
        assert!(!o.status.success());
        assert!(!e.bytes().any(|b| b == 0x1b || b == 0x07), "{cmd}: {e:?}");
        assert!(
            e.contains("evil.obj:4") && e.contains("\\u{1b}]0;owned\\u{7}\\u{1b}[2J"),
            "{e}"
        );
        assert!(
            e.contains("more bytes)") && e.len() < 1000,
            "{cmd}: {} bytes: {e}",
            e.len()
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn every_subcommand_refuses_thread_counts_far_above_the_machine() {
    let d = tmp("threads");
    let scene = tiny_scene(&d);
    let runs: [Vec<String>; 2] = [
        vec![
            "bench".into(),
            "--quick".into(),
            "--series-only".into(),
            "--threads".into(),
            "1,100000".into(),
        ],
        vec![
            "tradeoff".into(),
            scene.display().to_string(),
            "--threads".into(),
            "100000".into(),
        ],
    ];
    for args in runs {
        let o = whitted().args(&args).current_dir(&d).output().unwrap();
        let e = stderr(&o);
        assert!(!o.status.success(), "{args:?} was accepted");
        assert!(
            e.contains("100000 render threads is far above this machine's")
                && e.contains("per hardware thread) are accepted"),
            "{args:?}: {e}"
        );
    }
    // Nothing was measured or written.
    assert_eq!(names(&d), ["tiny.toml", "tri.obj"]);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn negative_counts_on_the_tool_commands_say_the_value_must_be_at_least_zero() {
    let d = tmp("negative");
    let scene = tiny_scene(&d);
    let s = scene.display().to_string();
    for args in [
        vec!["bench", "--threads", "-1"],
        vec!["bench", "--reps", "-2"],
        vec!["bench", "--rays", "-3"],
        vec!["tradeoff", &s, "--threads", "-1"],
        vec!["tradeoff", &s, "--runs", "-1"],
        vec!["tradeoff", &s, "--size", "-8"],
        vec!["export-direct", &s, "-o", "out", "--spp", "-1"],
    ] {
        let o = whitted().args(&args).current_dir(&d).output().unwrap();
        let e = stderr(&o);
        assert!(!o.status.success(), "{args:?} was accepted");
        assert!(
            e.contains("must be a whole number >= 0, not -"),
            "{args:?}: {e}"
        );
        assert!(!e.contains("'-- "), "{args:?}: {e}");
    }
    assert_eq!(names(&d), ["tiny.toml", "tri.obj"]);
    let _ = std::fs::remove_dir_all(&d);
}
