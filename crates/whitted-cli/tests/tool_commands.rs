//! The tools' subcommands end to end: `whitted bench` (tiny sizes; it measures nothing) and
//! `whitted export-direct` (the peer benchmark's scene export).

mod support;

use std::path::{Path, PathBuf};
use std::process::Command;
use support::{quick_series_bench, repo, scratch, succeeded};

#[test]
fn bench_subcommand_writes_report_csv_charts_and_doc_section() {
    let dir = scratch("bench-cli");
    let doc = dir.join("doc.md");
    let before = "# Title\n\n<!-- BEGIN RESULTS -->\nold\n<!-- END RESULTS -->\n\nkept\n\
                  <!-- BEGIN TESSELLATION -->\nold tessellation\n<!-- END TESSELLATION -->\n";
    std::fs::write(&doc, before).unwrap();
    let out = quick_series_bench(&dir, "embree-low,raw-embree-low,obvhs-bvh2-fastest")
        .arg("--doc")
        .arg(&doc)
        .output()
        .unwrap();
    succeeded(&out);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("### Scaling, scattered"), "{stdout}");
    for f in [
        "results.md",
        "throughput.csv",
        "builds.csv",
        "renders.csv",
        "scaling.csv",
        "slopes.csv",
        "scattered_build_time.svg",
        "scattered_ray_cost_shadow.svg",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let d = std::fs::read_to_string(&doc).unwrap();
    assert!(d.starts_with("# Title\n"));
    assert!(d.contains("kept") && !d.contains("\nold\n"));
    assert!(d.contains("](scattered_build_time.svg)"), "{d}");
    // The tessellation section was not measured, so it is left as it was.
    assert!(d.contains("\nold tessellation\n"), "{d}");

    // Now the tessellation series alone: its section is replaced, the main one kept.
    let out = Command::new(env!("CARGO_BIN_EXE_whitted"))
        .args(["bench", "--quick", "--series-only", "--series", "none"])
        .args([
            "--tessellation",
            "--sphere-sizes",
            "200,800",
            "--bunny-levels",
            "none",
        ])
        .args(["--tessellation-configs", "embree-low,obvhs-bvh2-fastest"])
        .arg("--out")
        .arg(&dir)
        .arg("--doc")
        .arg(&doc)
        .output()
        .unwrap();
    succeeded(&out);
    let e = std::fs::read_to_string(&doc).unwrap();
    assert!(!e.contains("old tessellation"), "{e}");
    assert!(e.contains("### Scaling, one bumpy sphere"), "{e}");
    assert!(e.contains("](sphere_ray_cost_camera.svg)"), "{e}");
    let main =
        |t: &str| t[t.find("BEGIN RESULTS").unwrap()..t.find("END RESULTS").unwrap()].to_string();
    assert_eq!(main(&d), main(&e));
    assert!(dir.join("sphere_build_time.svg").is_file());
    // The page beside the document: the whole document, its charts inline, nothing from
    // the network.
    let page = std::fs::read_to_string(dir.join("doc.html")).unwrap();
    assert!(page.contains("<h1 id=\"title\">Title</h1>"), "{page}");
    assert!(page.contains("<p>kept</p>"));
    for chart in ["scattered_build_time", "sphere_ray_cost_camera"] {
        assert!(
            page.contains(&format!("<figcaption>{chart}</figcaption>")),
            "{chart} not inline"
        );
    }
    assert!(page.contains("<table class=\"sortable\">"));
    assert!(!page.contains("src=\"http"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The SVG files in `dir`, sorted.
fn charts_in(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "svg"))
        .collect();
    v.sort();
    v
}

#[test]
fn bench_replot_redraws_the_charts_of_a_recorded_run_and_names_a_bad_line() {
    let dir = scratch("bench-replot");
    let whitted = || Command::new(env!("CARGO_BIN_EXE_whitted"));
    succeeded(
        &quick_series_bench(&dir, "embree-low,obvhs-bvh2-fastest")
            .output()
            .unwrap(),
    );
    assert!(dir.join("machine.toml").is_file());
    let charts = charts_in(&dir);
    assert_eq!(charts.len(), 4, "{charts:?}");
    for c in &charts {
        std::fs::remove_file(c).unwrap();
    }
    let replot = || {
        whitted()
            .arg("bench")
            .arg("--replot")
            .arg(&dir)
            .output()
            .unwrap()
    };
    let stderr = succeeded(&replot());
    assert_eq!(charts_in(&dir), charts);
    for c in &charts {
        assert!(
            stderr.contains(&format!("wrote {}", c.display())),
            "{stderr}"
        );
        let text = std::fs::read_to_string(c).unwrap();
        assert!(text.starts_with("<svg"), "{}", c.display());
    }

    // Measuring options mean nothing with --replot: a usage error.
    let out = whitted()
        .args(["bench", "--quick", "--replot"])
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot be used with"));

    // A garbled line: the error names file and line, and no chart is written.
    let path = dir.join("throughput.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    let cut = &lines[2][..lines[2].len() / 2];
    lines[2] = cut;
    std::fs::write(&path, lines.join("\n")).unwrap();
    for c in &charts {
        std::fs::remove_file(c).unwrap();
    }
    let out = replot();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("throughput.csv:3: "), "{stderr}");
    assert!(charts_in(&dir).is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn export_direct_writes_a_scene_whitted_loads() {
    let dir = scratch("export-direct");
    let scene = repo().join("scenes/builtin/cornell.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_whitted"))
        .arg("export-direct")
        .arg(&scene)
        .arg("--out")
        .arg(&dir)
        .args(["--spp", "2"])
        .output()
        .unwrap();
    succeeded(&out);
    let loaded = whitted::scene::load(&dir.join("whitted.toml")).unwrap();
    let original = whitted::scene::load(&scene).unwrap();
    let s = loaded.scene;
    assert_eq!(s.lights.len(), 1);
    assert_eq!(s.render.max_depth, 0);
    assert_eq!(s.render.spp, 2);
    assert_eq!(s.triangle_count(), original.scene.triangle_count());
    assert_eq!(s.camera, original.scene.camera);
    for m in &s.materials {
        assert_eq!((m.ka, m.ks, m.kr, m.kt), (0.0, 0.0, 0.0, 0.0), "{}", m.name);
        assert!(m.diffuse_color.max_element() * m.kd <= 1.0 / std::f32::consts::PI + 1e-6);
    }
    let json = std::fs::read_to_string(dir.join("mitsuba.json")).unwrap();
    assert!(
        json.contains("\"spp\": 2") && json.contains("\"reflectance\""),
        "{json}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn export_direct_turns_an_emitter_into_the_point_light() {
    let dir = scratch("export-emitter");
    // A 2×2 glowing panel at y = 2 facing down over a floor, no point light.
    std::fs::write(
        dir.join("panel.obj"),
        "v -1 2 -1\nv 1 2 -1\nv 1 2 1\nv -1 2 1\nf 1 2 3\nf 1 3 4\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("floor.obj"),
        "v -3 0 -3\nv 3 0 -3\nv 3 0 3\nv -3 0 3\nf 1 3 2\nf 1 4 3\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("scene.toml"),
        "ambient = 0\n[camera]\nposition = [0, 1, 5]\nlook_at = [0, 1, 0]\n\
         [materials.glow]\nkd = 0\nemission = 5\n\
         [[meshes]]\nfile = \"panel.obj\"\nmaterial = \"glow\"\n\
         [[meshes]]\nfile = \"floor.obj\"\n\
         [render]\narea_lights = \"point\"\n",
    )
    .unwrap();
    let out_dir = dir.join("out");
    let out = Command::new(env!("CARGO_BIN_EXE_whitted"))
        .arg("export-direct")
        .arg(dir.join("scene.toml"))
        .arg("--out")
        .arg(&out_dir)
        .output()
        .unwrap();
    succeeded(&out);
    let s = whitted::scene::load(&out_dir.join("whitted.toml"))
        .unwrap()
        .scene;
    assert_eq!(s.lights.len(), 1);
    let l = &s.lights[0];
    // L_e · A = 5 · 4 at the panel's centroid, moved a hair down (towards the middle of the
    // scene: a point light in the panel's own plane is degenerate) ...
    let diagonal = glam::Vec3::new(6.0, 2.0, 6.0).length();
    let nudged = glam::Vec3::new(0.0, 2.0 - 1e-5 * diagonal, 0.0);
    assert!((l.position - nudged).length() < 1e-6, "{l:?}");
    assert!(l.position.y < 2.0, "{l:?}");
    assert!(
        (l.intensity - glam::Vec3::splat(20.0)).length() < 1e-4,
        "{l:?}"
    );
    assert!(s.materials.iter().all(|m| m.emission == glam::Vec3::ZERO));
    // ... and the panel, lit from a hair away, reflects nothing; the floor keeps its albedo.
    let albedo = |mesh: usize| {
        let m = &s.materials[s.meshes[mesh].material as usize];
        m.kd * m.diffuse_color
    };
    assert_eq!(albedo(0), glam::Vec3::ZERO);
    assert!(albedo(1).min_element() > 0.0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn compare_says_whether_two_renders_are_the_same_pixels() {
    let dir = scratch("compare");
    let whitted = || Command::new(env!("CARGO_BIN_EXE_whitted"));
    let render = |name: &str, extra: &[&str]| {
        let out = whitted()
            .args(["render", "--width", "48", "--height", "32"])
            .args(extra)
            .arg("-o")
            .arg(dir.join(name))
            .output()
            .unwrap();
        succeeded(&out);
    };
    // One thread or two: the same pixels, though the files' headers (timings) differ.
    render("a.exr", &["--spp", "1", "--threads", "1"]);
    render("b.exr", &["--spp", "1", "--threads", "2"]);
    render("c.exr", &["--spp", "4"]);
    render("d.png", &["--spp", "1"]);
    let compare = |a: &str, b: &str, extra: &[&str]| {
        whitted()
            .arg("compare")
            .arg(dir.join(a))
            .arg(dir.join(b))
            .args(extra)
            .output()
            .unwrap()
    };
    let same = compare("a.exr", "b.exr", &[]);
    assert_eq!(same.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&same.stdout).starts_with("0 of 1536 pixels differ"));
    // More samples: other pixels, exit code 1, unless the bound allows it.
    let other = compare("a.exr", "c.exr", &[]);
    assert_eq!(other.status.code(), Some(1));
    let text = String::from_utf8_lossy(&other.stdout).to_string();
    let differing: usize = text.split(' ').next().unwrap().parse().unwrap();
    assert!(differing > 0 && differing <= 1536, "{text}");
    assert_eq!(
        compare("a.exr", "c.exr", &["--max-relative", "1"])
            .status
            .code(),
        Some(0)
    );
    // Images that cannot be compared: exit code 2 and the reason.
    let wrong = compare("a.exr", "missing.exr", &[]);
    assert_eq!(wrong.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&wrong.stderr).contains("missing.exr"));
    let mixed = compare("a.exr", "d.png", &[]);
    assert_eq!(mixed.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&mixed.stderr).contains("not the same kind"));
    let png = compare("d.png", "d.png", &[]);
    assert_eq!(png.status.code(), Some(0));
    let _ = std::fs::remove_dir_all(&dir);
}
