//! `whitted render --part K/N` / `--crop` and `whitted merge` end to end: the merged EXR and
//! PNG are byte for byte those of `whitted render SCENE -o frame.exr|png` with the same
//! settings (N = 1, N not dividing the tile count, N above it with empty parts, crops, AOVs,
//! another backend), the merged summary adds the parts' rays up to the whole render's, and
//! every bad input is one line of error with nothing written.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn whitted() -> Command {
    Command::new(env!("CARGO_BIN_EXE_whitted"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("whitted-cli-parts-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn example() -> PathBuf {
    Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/example.toml"
    ))
    .to_path_buf()
}

/// 100 × 70 at 4 spp: 35 tiles of 16 pixels.
const SIZE: [&str; 6] = ["--width", "100", "--height", "70", "--spp", "4"];

fn ok(o: &Output, what: &str) -> String {
    assert!(
        o.status.success(),
        "{what} failed: {}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// `whitted render example.toml SIZE EXTRA -q -o OUT`; its standard output.
fn render(out: &Path, extra: &[&str]) -> String {
    let o = whitted()
        .arg("render")
        .arg(example())
        .args(SIZE)
        .args(extra)
        .args(["-q", "-o"])
        .arg(out)
        .output()
        .unwrap();
    ok(&o, &format!("render {extra:?}"))
}

/// `whitted merge FILES -o OUT`; its standard output.
fn merge(files: &[PathBuf], out: &Path) -> String {
    let o = whitted()
        .arg("merge")
        .args(files)
        .arg("-o")
        .arg(out)
        .output()
        .unwrap();
    ok(&o, "merge")
}

/// The summary line that starts with `  rays`.
fn rays(stdout: &str) -> String {
    stdout
        .lines()
        .find(|l| l.starts_with("  rays"))
        .unwrap_or_else(|| panic!("no rays line in {stdout}"))
        .to_string()
}

/// Renders the N parts with `extra`, merges them to EXR and PNG, and compares both with the
/// whole-frame render's bytes and its rays; returns the merge's summary.
fn split_and_compare(dir: &Path, n: u32, extra: &[&str], formats: &[&str]) -> String {
    let mut files = Vec::new();
    let mut part_outputs = String::new();
    for k in 0..n {
        let f = dir.join(format!("p{k}-of-{n}.exr"));
        let mut args: Vec<String> = extra.iter().map(|s| s.to_string()).collect();
        args.extend(["--part".to_string(), format!("{k}/{n}")]);
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        part_outputs.push_str(&render(&f, &a));
        files.push(f);
    }
    let mut summary = String::new();
    for ext in formats {
        let whole = dir.join(format!("whole.{ext}"));
        let whole_out = render(&whole, extra);
        let merged = dir.join(format!("merged-{n}.{ext}"));
        summary = merge(&files, &merged);
        assert!(
            std::fs::read(&merged).unwrap() == std::fs::read(&whole).unwrap(),
            "{n} parts {extra:?}: the merged {ext} is not byte for byte the whole render's"
        );
        assert_eq!(
            rays(&summary),
            rays(&whole_out),
            "{n} parts: the rays do not add up"
        );
    }
    summary + &part_outputs
}

#[test]
fn merged_parts_are_byte_for_byte_the_whole_render() {
    let d = tmp("identity");
    for n in [1, 3] {
        split_and_compare(&d, n, &[], &["exr", "png"]);
    }
    // More parts than the 35 tiles: the extra ones are empty, say so, and merge.
    let out = split_and_compare(&d, 38, &[], &["exr"]);
    assert!(out.contains("3 of the parts have no tile"), "{out}");
    assert!(
        out.contains("is empty: the image has only 35 tiles"),
        "{out}"
    );
    // The layers, another backend, another exposure.
    split_and_compare(&d, 4, &["--aovs", "--backend", "obvhs-cwbvh"], &["exr"]);
    split_and_compare(&d, 2, &["--exposure", "1.5", "--seed", "7"], &["png"]);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn crops_merge_into_the_whole_render() {
    let d = tmp("crops");
    let whole = d.join("whole.exr");
    render(&whole, &[]);
    let mut files = Vec::new();
    for (i, c) in ["0,0,61,33", "61,0,100,33", "0,33,100,70"]
        .iter()
        .enumerate()
    {
        let f = d.join(format!("c{i}.exr"));
        let out = render(&f, &["--crop", c]);
        assert!(out.contains(&format!("crop {c}:")), "{out}");
        files.push(f);
    }
    let merged = d.join("merged.exr");
    merge(&files, &merged);
    assert!(std::fs::read(&merged).unwrap() == std::fs::read(&whole).unwrap());
    let _ = std::fs::remove_dir_all(&d);
}

/// Runs `whitted ARGS` in `dir` and requires a failure with exactly one line on standard
/// error, starting `error:` and holding each of `expect`, and nothing new in `dir` (no output,
/// no temporary file).
fn refused(dir: &Path, args: &[&std::ffi::OsStr], expect: &[&str]) {
    let before = names(dir);
    let o = whitted().args(args).current_dir(dir).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{args:?} succeeded: {err}");
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "{args:?}: not one line: {err}");
    assert!(lines[0].starts_with("error: "), "{args:?}: {err}");
    for e in expect {
        assert!(lines[0].contains(e), "{args:?}: '{e}' not in: {err}");
    }
    assert_eq!(names(dir), before, "{args:?} wrote something");
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn bad_parts_and_crops_are_one_line_errors_and_write_nothing() {
    let d = tmp("bad-render");
    let scene = example();
    let s = scene.as_os_str();
    let a = |v: &[&str]| -> Vec<std::ffi::OsString> {
        let mut out = vec!["render".into(), s.to_os_string()];
        out.extend(SIZE.iter().map(Into::into));
        out.extend(v.iter().map(Into::into));
        out
    };
    let cases: Vec<(Vec<std::ffi::OsString>, Vec<&str>)> = vec![
        (
            a(&["--part", "3/3"]),
            vec!["part 3/3 does not exist", "numbered 0 to 2"],
        ),
        (
            a(&["--part", "3/3", "-o", "p.exr"]),
            vec!["part 3/3 does not exist"],
        ),
        (a(&["--part", "0/0"]), vec!["part 0/0", "at least 1"]),
        (a(&["--part", "one/3"]), vec!["--part", "expected K/N"]),
        (
            a(&["--crop", "0,0,101,10"]),
            vec!["crop 0,0,101,10", "outside the 100x70 image"],
        ),
        (
            a(&["--crop", "0,60,10,71"]),
            vec!["outside the 100x70 image"],
        ),
        (
            a(&["--crop", "10,10,10,20"]),
            vec!["crop 10,10,10,20 is empty"],
        ),
        (a(&["--crop", "10,20,30,5"]), vec!["is empty"]),
        (a(&["--crop", "1,2,3"]), vec!["--crop", "x0,y0,x1,y1"]),
        (
            a(&["--part", "1/3", "-o", "p.png"]),
            vec!["EXR part file", "p.png"],
        ),
    ];
    for (args, expect) in &cases {
        let args: Vec<&std::ffi::OsStr> = args.iter().map(|x| x.as_os_str()).collect();
        refused(&d, &args, expect);
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn bad_merges_are_one_line_errors_naming_the_files_and_write_nothing() {
    let d = tmp("bad-merge");
    let part = |name: &str, extra: &[&str]| {
        let f = d.join(name);
        render(&f, extra);
        f
    };
    let p0 = part("p0.exr", &["--part", "0/3"]);
    let p1 = part("p1.exr", &["--part", "1/3"]);
    let p2 = part("p2.exr", &["--part", "2/3"]);
    let other_scene = d.join("other.exr");
    ok(
        &whitted()
            .args(["render"]) // the built-in Cornell box
            .args(SIZE)
            .args(["--part", "1/3", "-q", "-o"])
            .arg(&other_scene)
            .output()
            .unwrap(),
        "render the other scene",
    );
    let other_seed = part("seed3.exr", &["--part", "1/3", "--seed", "3"]);
    let half = part("half.exr", &["--part", "1/2"]);
    let crop = part("crop.exr", &["--crop", "0,0,20,40"]);
    let whole = part("whole.exr", &[]);
    let png = d.join("frame.png");
    render(&png, &[]);
    let bytes = std::fs::read(&p1).unwrap();
    let truncated = d.join("truncated.exr");
    std::fs::write(&truncated, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let header_only = d.join("header-only.exr");
    std::fs::write(&header_only, &bytes[..400]).unwrap();
    let mut flipped_bytes = bytes.clone();
    let at = flipped_bytes.len() - 100;
    flipped_bytes[at] ^= 0x10;
    let flipped = d.join("flipped.exr");
    std::fs::write(&flipped, &flipped_bytes).unwrap();
    let missing = d.join("missing.exr");

    let out = d.join("out");
    std::fs::create_dir(&out).unwrap();
    let frame = out.join("frame.exr");
    let m = |files: &[&PathBuf]| -> Vec<std::ffi::OsString> {
        let mut v: Vec<std::ffi::OsString> = vec!["merge".into()];
        v.extend(files.iter().map(|f| f.as_os_str().to_os_string()));
        v.extend(["-o".into(), frame.as_os_str().to_os_string()]);
        v
    };
    let cases: Vec<(Vec<std::ffi::OsString>, Vec<&str>)> = vec![
        // One part only, and two of three: the missing ones are named.
        (m(&[&p0]), vec!["missing parts 1-2 of 3", "p0.exr"]),
        (m(&[&p0, &p2]), vec!["missing part 1 of 3", "--part 1/3"]),
        (
            m(&[&p0, &other_scene, &p2]),
            vec!["different scenes", "p0.exr", "other.exr"],
        ),
        (
            m(&[&p0, &other_seed, &p2]),
            vec!["different settings", "seed 0 against 3", "seed3.exr"],
        ),
        (
            m(&[&p0, &half, &p2]),
            vec!["different splits", "half.exr", "p0.exr"],
        ),
        (
            m(&[&p0, &p1, &p1, &p2]),
            vec!["part 1/3 is given twice", "p1.exr"],
        ),
        (
            m(&[&p0, &p1, &p2, &crop]),
            vec!["overlap", "crop.exr", "p0.exr", "0,0,16,16"],
        ),
        (
            m(&[&p0, &truncated, &p2]),
            vec!["cannot read", "truncated.exr", "truncated or damaged"],
        ),
        (
            m(&[&p0, &header_only, &p2]),
            vec!["cannot read", "header-only.exr"],
        ),
        (m(&[&p0, &flipped, &p2]), vec!["flipped.exr", "damaged"]),
        (m(&[&p0, &missing, &p2]), vec!["cannot read", "missing.exr"]),
        (m(&[&p0, &png, &p2]), vec!["cannot read", "frame.png"]),
        (
            m(&[&whole]),
            vec!["whole.exr", "not a whitted part file", "whole frame"],
        ),
        (m(&[&crop]), vec!["pixels are in no part", "tiles"]),
    ];
    for (args, expect) in &cases {
        let args: Vec<&std::ffi::OsStr> = args.iter().map(|x| x.as_os_str()).collect();
        refused(&out, &args, expect);
    }
    // And the three parts do merge.
    merge(&[p2, p0, p1], &frame);
    assert!(std::fs::read(&frame).unwrap() == std::fs::read(&whole).unwrap());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn an_interrupted_part_writes_nothing() {
    let d = tmp("interrupted");
    let out = d.join("part.exr");
    // Long enough (seconds) that the interrupt lands while tiles are traced.
    let child = whitted()
        .arg("render")
        .arg(example())
        .args([
            "--width",
            "320",
            "--height",
            "240",
            "--spp",
            "4096",
            "--threads",
            "1",
        ])
        .args(["--part", "1/2", "-q", "-o"])
        .arg(&out)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("nothing written"), "{err}");
    assert_eq!(
        names(&d),
        Vec::<String>::new(),
        "an interrupted part left a file"
    );
    let _ = std::fs::remove_dir_all(&d);
}
