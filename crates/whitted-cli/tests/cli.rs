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

/// `'text'` for `sh`, whatever the text holds.
fn shell_quote(text: &str) -> String {
    format!("'{}'", text.replace('\'', r"'\''"))
}

/// The largest `N` of the progress bar's `N/TOTAL tiles` in a terminal transcript.
fn tiles_shown(transcript: &str, total: usize) -> usize {
    let marker = format!("/{total} tiles");
    transcript
        .match_indices(&marker)
        .filter_map(|(i, _)| {
            let digits = transcript[..i]
                .bytes()
                .rev()
                .take_while(u8::is_ascii_digit)
                .count();
            transcript[i - digits..i].parse::<usize>().ok()
        })
        .max()
        .unwrap_or(0)
}

/// SIGINT in the middle of a long render, sent once the progress bar shows finished tiles:
/// exit status 130, nothing at the requested path, and the finished tiles (and only those) in
/// `long.partial.png`, a valid PNG of the full size.
///
/// The progress bar is drawn only on a terminal, so the render runs under `script`
/// (util-linux), which gives it a pseudo-terminal and copies the terminal's output, stderr
/// included, to its own stdout; `script -e` exits with the render's status.
#[test]
fn ctrl_c_mid_render_writes_the_finished_tiles_to_a_partial_image() {
    const TILES: usize = 2048 * 2048 / (16 * 16);
    let d = tmp("sigint");
    let out = d.join("long.png");
    // 2048² pixels at 256 spp: about 70 s on two idle cores (4,693 of the 16,384 tiles took
    // 10 s at 128 spp), so SIGINT lands mid-render even on a much faster machine; the wait
    // for the first tile keeps a loaded one from sending it too early. The test itself takes
    // well under a second here.
    let command = format!(
        "echo PID=$$; exec {} render --width 2048 --height 2048 --spp 256 -o {}",
        shell_quote(env!("CARGO_BIN_EXE_whitted")),
        shell_quote(&out.display().to_string())
    );
    let mut child = Command::new("script")
        .args(["-q", "-e", "-c", &command, "/dev/null"])
        .env("SHELL", "/bin/sh")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("`script` (util-linux) runs the render on a pseudo-terminal");
    let transcript = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let reader = {
        let transcript = transcript.clone();
        let mut stdout = child.stdout.take().unwrap();
        std::thread::spawn(move || {
            let mut buf = [0u8; 4096];
            loop {
                match std::io::Read::read(&mut stdout, &mut buf) {
                    Ok(0) | Err(_) => break,
                    Ok(n) => transcript.lock().unwrap().extend_from_slice(&buf[..n]),
                }
            }
        })
    };
    let text = || String::from_utf8_lossy(&transcript.lock().unwrap()).into_owned();

    // Wait until the bar shows a finished tile, so that the partial image must exist.
    let start = Instant::now();
    let pid = loop {
        let now = text();
        let pid = now.split("PID=").nth(1).map(|rest| {
            rest.chars()
                .take_while(char::is_ascii_digit)
                .collect::<String>()
        });
        if let Some(pid) = pid.filter(|_| tiles_shown(&now, TILES) > 0) {
            break pid;
        }
        if start.elapsed() > Duration::from_secs(60) || child.try_wait().unwrap().is_some() {
            let _ = child.kill();
            panic!("no tile finished within 60 s, or the render ended early:\n{now}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let kill = Command::new("kill").args(["-INT", &pid]).status().unwrap();
    assert!(kill.success());
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("the render did not stop after SIGINT:\n{}", text());
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    reader.join().unwrap();
    let transcript = text();
    assert!(
        start.elapsed() < Duration::from_secs(30),
        "SIGINT must stop the render at once, not at its end ({:?})",
        start.elapsed()
    );
    assert_eq!(status.code(), Some(130), "{transcript}");
    assert!(
        !out.exists(),
        "an interrupted render must not write the requested file"
    );

    let partial = d.join("long.partial.png");
    let said = format!("of {TILES} finished tiles to {}", partial.display());
    let line = transcript
        .split(['\r', '\n'])
        .find(|l| l.contains(&said))
        .unwrap_or_else(|| panic!("stderr must name the partial image:\n{transcript}"));
    let written: usize = line
        .split("interrupted: wrote the ")
        .nth(1)
        .and_then(|rest| rest.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{line:?}"));
    assert!(written > 0 && written < TILES, "{line:?}");

    let img = image::open(&partial)
        .expect("the partial image is a valid PNG")
        .into_rgb8();
    assert_eq!((img.width(), img.height()), (2048, 2048));
    // The finished tiles are there and the others are black: no more tiles hold a lit pixel
    // than were reported finished.
    let lit_tiles = (0..2048 / 16)
        .flat_map(|ty| (0..2048 / 16).map(move |tx| (tx * 16, ty * 16)))
        .filter(|&(x0, y0)| {
            (y0..y0 + 16).any(|y| (x0..x0 + 16).any(|x| img.get_pixel(x, y).0 != [0, 0, 0]))
        })
        .count();
    assert!(
        lit_tiles > 0 && lit_tiles <= written,
        "{lit_tiles} lit tiles, {written} reported finished"
    );
    // No temporary files are left behind.
    let leftovers: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    let _ = std::fs::remove_dir_all(&d);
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

/// Renders the built-in scene at 8×8, one sample, with `args`, to `out`, and requires success.
fn renders_tiny(args: &[&str], out: &Path) {
    let o = whitted()
        .arg("render")
        .args(args)
        .args(["--width", "8", "--height", "8", "--spp", "1", "-q", "-o"])
        .arg(out)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn negative_counts_and_non_finite_exposure_are_refused_with_what_is_accepted() {
    let d = tmp("bad-numbers");
    let out = d.join("never.png");
    for (flag, value, accepted) in [
        ("--threads", "-1", "must be a whole number >= 0, not -1"),
        ("--depth", "-1", "must be a whole number >= 0, not -1"),
        ("--seed", "-1", "must be a whole number >= 0, not -1"),
        ("--spp", "-4", "must be a whole number >= 0, not -4"),
        (
            "--exposure",
            "nan",
            "must be a finite number of stops, not NaN",
        ),
        (
            "--exposure",
            "inf",
            "must be a finite number of stops, not inf",
        ),
    ] {
        let o = whitted()
            .args(["render", flag, value, "-o"])
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{flag} {value} was accepted");
        assert!(
            err.contains(flag) && err.contains(accepted),
            "{flag} {value}: {err}"
        );
        // clap's generic advice for values that look like flags does not apply here.
        assert!(!err.contains("'-- "), "{flag} {value}: {err}");
        assert!(!out.exists(), "{flag} {value} wrote an output");
    }
    // A negative exposure is a real setting.
    renders_tiny(&["--exposure", "-2"], &out);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn thread_counts_far_above_the_machine_are_refused_at_once() {
    let d = tmp("threads");
    let out = d.join("never.png");
    let o = whitted()
        .args([
            "render",
            "--threads",
            "100000",
            "--width",
            "64",
            "--height",
            "48",
            "-o",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "accepted: {err}");
    assert!(
        err.contains("100000 render threads is far above this machine's")
            && err.contains("per hardware thread) are accepted"),
        "{err}"
    );
    assert!(!out.exists());
    // A count at the machine's size still renders.
    renders_tiny(&["--threads", "3"], &out);
    let _ = std::fs::remove_dir_all(&d);
}

/// A glTF triangle (in z = 0, facing +z) with two perspective cameras on nodes and one
/// point light, its buffer a data URI.
const TRIANGLE_GLTF: &str = r#"{
  "asset": { "version": "2.0" },
  "extensionsUsed": ["KHR_lights_punctual"],
  "extensions": { "KHR_lights_punctual": { "lights": [{ "type": "point", "intensity": 20 }] } },
  "buffers": [{ "byteLength": 36, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA" }],
  "bufferViews": [{ "buffer": 0, "byteLength": 36 }],
  "accessors": [{ "bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0] }],
  "meshes": [{ "primitives": [{ "attributes": { "POSITION": 0 } }] }],
  "cameras": [
    { "type": "perspective", "perspective": { "yfov": 0.8, "aspectRatio": 1.5, "znear": 0.1 } },
    { "type": "perspective", "perspective": { "yfov": 0.6, "znear": 0.1 } }
  ],
  "nodes": [
    { "mesh": 0 },
    { "camera": 0, "translation": [0.3, 0.3, 3] },
    { "camera": 1, "translation": [0.3, 0.3, 5] },
    { "extensions": { "KHR_lights_punctual": { "light": 0 } }, "translation": [0, 0, 2] }
  ],
  "scenes": [{ "nodes": [0, 1, 2, 3] }]
}"#;

#[test]
fn a_gltf_model_renders_without_a_scene_file_and_camera_picks_its_camera() {
    let d = tmp("gltf");
    let model = d.join("tri.gltf");
    std::fs::write(&model, TRIANGLE_GLTF).unwrap();
    let out = d.join("tri.png");
    let o = whitted()
        .args(["render", "--spp", "1", "-o"])
        .arg(&out)
        .arg(&model)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("note: camera: cameras[0] on nodes[1]"),
        "{err}"
    );
    assert!(
        err.contains("the model has 2 cameras; --camera N picks another"),
        "{err}"
    );
    assert!(
        err.contains("note: lights: the model's 1 point light(s)"),
        "{err}"
    );
    // aspectRatio 1.5 at 480 rows.
    let img = image::open(&out).unwrap();
    assert_eq!((img.width(), img.height()), (720, 480));

    let o = whitted()
        .args(["info", "--camera", "1"])
        .arg(&model)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("cameras[1] on nodes[2]"), "{err}");
    assert!(String::from_utf8_lossy(&o.stdout).contains("640"));

    let o = whitted()
        .args(["info", "--camera", "2"])
        .arg(&model)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--camera 2 asks for a camera the model does not have (it has 2)"),
        "{err}"
    );
    assert_eq!(
        err.lines().filter(|l| !l.trim().is_empty()).count(),
        1,
        "{err}"
    );
}
