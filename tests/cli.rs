//! The `whitted` binary: errors, limits, Ctrl-C, output that never breaks, and byte-identical
//! output for any thread count.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn whitted() -> Command {
    Command::new(env!("CARGO_BIN_EXE_whitted"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("whitted-cli-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn renders_the_builtin_scene_and_reports() {
    let d = tmp("default");
    let out = d.join("default.png");
    let o = whitted()
        .args([
            "render", "--width", "64", "--height", "48", "--spp", "2", "-o",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    for needle in [
        "camera",
        "shadow",
        "reflection",
        "refraction",
        "Mrays/s",
        "build",
        "render",
        "effects",
        "antialiasing",
    ] {
        assert!(text.contains(needle), "summary lacks {needle}: {text}");
    }
    let img = image::open(&out).unwrap();
    assert_eq!((img.width(), img.height()), (64, 48));
    let info = whitted().arg("info").output().unwrap();
    assert!(info.status.success());
    assert!(String::from_utf8_lossy(&info.stdout).contains("refraction"));
}

#[test]
fn bad_input_is_one_clear_message_and_a_failure_status() {
    let d = tmp("bad");
    let scene = d.join("bad.toml");
    std::fs::write(
        &scene,
        "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\nfov = 200\n",
    )
    .unwrap();
    let o = whitted()
        .arg("render")
        .arg(&scene)
        .arg("-o")
        .arg(d.join("x.png"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("bad.toml:4") && err.contains("fov") && err.contains("(0, 180)"),
        "{err}"
    );
    assert_eq!(
        err.lines().filter(|l| l.starts_with("error")).count(),
        1,
        "{err}"
    );
    assert!(!d.join("x.png").exists());
    // Missing file, unknown backend, unknown format.
    for args in [
        vec!["render", "/no/such/scene.toml"],
        vec!["render", "--backend", "optix"],
        vec!["render", "-o", "x.jpg"],
    ] {
        let o = whitted().args(&args).current_dir(&d).output().unwrap();
        assert!(!o.status.success(), "{args:?}");
        assert!(!String::from_utf8_lossy(&o.stderr).trim().is_empty());
    }
    // Over a cap: the message names the flag that raises it.
    let o = whitted()
        .args(["render", "--max-samples", "1000", "-o"])
        .arg(d.join("y.png"))
        .output()
        .unwrap();
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("--max-samples"));
}

#[test]
fn an_unwritable_output_is_detected_before_rendering() {
    let t = Instant::now();
    // 4096² at 64 spp would take minutes: the check must come first.
    let o = whitted()
        .args([
            "render",
            "--width",
            "4096",
            "--height",
            "4096",
            "--spp",
            "64",
            "-o",
            "/nonexistent-dir/out.png",
        ])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("/nonexistent-dir") && err.contains("does not exist"),
        "{err}"
    );
    assert!(t.elapsed() < Duration::from_secs(20), "it rendered first");
}

/// SIGINT during a long render: exit non-zero, nothing at the requested path, and the
/// finished tiles in a file marked partial that is a complete, valid image (or nothing).
#[test]
fn ctrl_c_writes_a_partial_image_or_nothing_and_fails() {
    let d = tmp("sigint");
    let out = d.join("long.png");
    let child = whitted()
        .args([
            "render", "--width", "2048", "--height", "2048", "--spp", "64", "-q", "-o",
        ])
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(
        o.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        !out.exists(),
        "an interrupted render must not write the requested file"
    );
    let partial = d.join("long.partial.png");
    if partial.exists() {
        let img = image::open(&partial).expect("the partial image is a valid PNG");
        assert_eq!((img.width(), img.height()), (2048, 2048));
        assert!(String::from_utf8_lossy(&o.stderr).contains("finished tiles"));
    }
    // No temporary files are left behind.
    let leftovers: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

fn render_bytes(dir: &Path, name: &str, threads: &str, extra: &[&str]) -> Vec<u8> {
    let out = dir.join(name);
    let o = whitted()
        .args([
            "render",
            "--width",
            "96",
            "--height",
            "64",
            "--spp",
            "4",
            "--threads",
            threads,
            "-q",
            "-o",
        ])
        .arg(&out)
        .args(extra)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::read(&out).unwrap()
}

#[test]
fn png_and_exr_are_byte_identical_across_runs_and_thread_counts() {
    let d = tmp("determinism");
    for (ext, extra) in [("png", vec![]), ("exr", vec!["--aovs"])] {
        let a = render_bytes(&d, &format!("a1.{ext}"), "1", &extra);
        let b = render_bytes(&d, &format!("a2.{ext}"), "1", &extra);
        let c = render_bytes(&d, &format!("b.{ext}"), "2", &extra);
        let e = render_bytes(&d, &format!("c.{ext}"), "3", &extra);
        assert!(a.len() > 100);
        assert_eq!(a, b, "{ext}: two runs differ");
        assert_eq!(a, c, "{ext}: 1 vs 2 threads differ");
        assert_eq!(a, e, "{ext}: 1 vs 3 threads differ");
    }
    // The EXR carries the extra layers.
    let meta = exr::meta::MetaData::read_from_file(d.join("a1.exr"), false).unwrap();
    let names: Vec<String> = meta.headers[0]
        .channels
        .list
        .iter()
        .map(|c| c.name.to_string())
        .collect();
    for n in ["R", "G", "B", "Z", "normal.X", "albedo.R"] {
        assert!(names.iter().any(|x| x == n), "{names:?}");
    }
}
