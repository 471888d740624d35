//! A quick pass through the benchmark harness with tiny sizes (issue 7): the measuring engine,
//! the raw-Embree path agreeing with the wrapper, the report, the charts, `whitted bench` and
//! `whitted export-direct`. It measures nothing: the real runs are `whitted bench` and
//! `scripts/peer-bench` (docs/benchmarks.md).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;
use whitted::accel::{EmbreeQuality, ObvhsPreset};
use whitted::bench::{self, report, BenchOptions, BenchReport, Config, Mode, Workload};

fn tiny() -> BenchOptions {
    BenchOptions {
        threads: vec![1, 2],
        reps: 1,
        build_reps: 1,
        render_reps: 1,
        max_camera_rays: 24 * 24,
        render_max_pixels: 24 * 24,
        series_camera_rays: 16 * 16,
        min_sample: Duration::ZERO,
        ..Default::default()
    }
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("whitted-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn harness_measures_every_case_and_raw_agrees_with_the_wrapper() {
    let scene = whitted::scene::default_scene();
    let medium = Config::Embree {
        quality: EmbreeQuality::Medium,
        robust: false,
    };
    let raw = Config::RawEmbree {
        quality: EmbreeQuality::Medium,
        robust: false,
    };
    let cw = Config::Obvhs {
        wide: true,
        preset: ObvhsPreset::Fast,
    };
    let configs = [medium, raw, cw];
    let opts = BenchOptions {
        render_configs: configs.to_vec(),
        ..tiny()
    };
    let r = bench::run_scene("builtin", &scene, &configs, &opts, 24 * 24, &|_| {}).unwrap();
    assert_eq!(r.builds.len(), 3);
    // Embree configurations: 3 workloads × 2 modes; obvhs: 3 × 1; on each of 2 thread counts.
    assert_eq!(r.throughput.len(), 2 * (6 + 6 + 3));
    for t in &r.throughput {
        assert!(t.seconds > 0.0 && t.rays > 0, "{t:?}");
    }
    for w in Workload::ALL {
        for m in [Mode::Single, Mode::Batch] {
            let a = r.find(medium, w, m, 2).unwrap().hits;
            let b = r.find(raw, w, m, 2).unwrap().hits;
            assert_eq!(a, b, "{w:?} {m:?}: wrapper {a} hits, raw {b}");
        }
        let a = r.find(medium, w, Mode::Batch, 1).unwrap().hits as f64;
        let c = r.find(cw, w, Mode::Batch, 1).unwrap().hits as f64;
        // Camera rays agree closely. Bounce and shadow rays start on surfaces and graze the
        // box's walls and the ceiling panel flush with it, where Embree without `robust` and
        // the watertight obvhs backend legitimately differ (tests/backend_agreement.rs tests
        // the backends against each other); here they only have to find something.
        if w == Workload::Camera {
            assert!(
                (a - c).abs() <= 2.0 + 0.03 * a,
                "{w:?}: embree {a}, obvhs {c}"
            );
        } else {
            assert!(a > 0.0 && c > 0.0, "{w:?}: embree {a}, obvhs {c}");
        }
    }
    // Renders: every wrapped configuration on all threads, embree-medium also on one.
    assert!(r.render(medium, bench::default_threads()).is_some());
    assert!(r.render(cw, bench::default_threads()).is_some());
    assert!(r.render(raw, bench::default_threads()).is_none());
    for x in &r.renders {
        assert!(x.rays > 0 && (0.0..=1.0).contains(&x.trace_share), "{x:?}");
    }

    let rep = BenchReport {
        scenes: vec![r],
        series: bench::run_series(&[500], &opts, &|_| {}).unwrap(),
        ..Default::default()
    };
    let md = report::markdown(&rep);
    assert!(md.contains("### builtin"), "{md}");
    assert!(md.contains("Wrapper over raw Embree"));
    assert!(md.contains("### Scaling"));
    let csv = report::throughput_csv(&rep);
    assert_eq!(
        csv.lines().count(),
        1 + rep.scenes[0].throughput.len() + rep.series[0].throughput.len()
    );
    let dir = scratch("bench-plots");
    let files = bench::plot::write_all(&rep, &dir).unwrap();
    assert_eq!(files.len(), 3 + 4);
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        assert!(text.starts_with("<svg"), "{}", f.display());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bench_subcommand_writes_report_csv_charts_and_doc_section() {
    let dir = scratch("bench-cli");
    let doc = dir.join("doc.md");
    std::fs::write(
        &doc,
        "# Title\n\n<!-- BEGIN RESULTS -->\nold\n<!-- END RESULTS -->\n\nkept\n",
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_whitted"))
        .args(["bench", "--quick", "--series-only", "--series", "300,2000"])
        .args([
            "--series-configs",
            "embree-low,raw-embree-low,obvhs-bvh2-fastest",
        ])
        .arg("--out")
        .arg(&dir)
        .arg("--doc")
        .arg(&doc)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("### Scaling"), "{stdout}");
    for f in [
        "results.md",
        "throughput.csv",
        "builds.csv",
        "renders.csv",
        "series_build_time.svg",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let d = std::fs::read_to_string(&doc).unwrap();
    assert!(d.starts_with("# Title\n"));
    assert!(d.contains("kept") && !d.contains("\nold\n"));
    assert!(d.contains("](series_build_time.svg)"), "{d}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn export_direct_writes_a_scene_whitted_loads() {
    let dir = scratch("export-direct");
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/builtin/cornell.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_whitted"))
        .arg("export-direct")
        .arg(&scene)
        .arg("--out")
        .arg(&dir)
        .args(["--spp", "2"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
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
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = whitted::scene::load(&out_dir.join("whitted.toml"))
        .unwrap()
        .scene;
    assert_eq!(s.lights.len(), 1);
    let l = &s.lights[0];
    // L_e · A = 5 · 4 at the panel's centroid.
    assert!(
        (l.position - glam::Vec3::new(0.0, 2.0, 0.0)).length() < 1e-5,
        "{l:?}"
    );
    assert!(
        (l.intensity - glam::Vec3::splat(20.0)).length() < 1e-4,
        "{l:?}"
    );
    assert!(s.materials.iter().all(|m| m.emission == glam::Vec3::ZERO));
    let _ = std::fs::remove_dir_all(&dir);
}
