//! Reading a recorded run back (`bench::report::read_dir`): a quick run written by the CSV
//! writers and `machine_toml` reads back equal to what was measured, as rounded by the
//! writers; the repository's recorded run (docs/benchmarks, written before machine.toml
//! existed) reads with its machine facts from its results.md; bad lines name file and line.

use std::path::{Path, PathBuf};
use std::time::Duration;
use whitted::accel::{Backend, ObvhsPreset};
use whitted_tools::bench::report::{self, read_dir};
use whitted_tools::bench::{self, BenchOptions, BenchReport, Mode, SeriesKind, Subject, Workload};
use whitted_tools::machine::Cache;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("whitted-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The repository's recorded run.
fn recorded() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/benchmarks")
}

/// Writes every file `whitted bench` writes that `read_dir` reads, as the CLI writes them.
fn write_run(dir: &Path, r: &BenchReport) {
    let files = [
        ("throughput.csv", report::throughput_csv(r)),
        ("builds.csv", report::builds_csv(r)),
        ("paired.csv", report::paired_csv(r)),
        ("renders.csv", report::renders_csv(r)),
        ("machine.toml", report::machine_toml(r).unwrap()),
    ];
    for (name, text) in files {
        std::fs::write(dir.join(name), text).unwrap();
    }
}

/// `v` as the writers round it (`digits` decimals) and the reader parses it.
fn rounded(v: f64, digits: usize) -> f64 {
    format!("{v:.digits$}").parse().unwrap()
}

/// `r` with every float rounded as its CSV writer rounds it, and what no file holds (the
/// builds' wait shares) left out: what `read_dir` must give back exactly.
fn as_written(mut r: BenchReport) -> BenchReport {
    let all = |v: &[f64], d: usize| v.iter().map(|&x| rounded(x, d)).collect::<Vec<_>>();
    for s in r
        .scenes
        .iter_mut()
        .chain(r.series.iter_mut().flat_map(|s| &mut s.sizes))
    {
        for t in &mut s.throughput {
            t.seconds = rounded(t.seconds, 6);
            t.samples = all(&t.samples, 6);
            t.waited = all(&t.waited, 4);
        }
        for b in &mut s.builds {
            // builds.csv has milliseconds to 3 decimals; the reader scales them as here.
            b.build_time = Duration::from_secs_f64(rounded(b.build_ms(), 3) * 1e-3);
            b.waited = None;
        }
        for p in &mut s.paired {
            p.median = rounded(p.median, 4);
            p.quartiles = (rounded(p.quartiles.0, 4), rounded(p.quartiles.1, 4));
        }
        for x in &mut s.renders {
            x.render_time = Duration::from_secs_f64(rounded(x.render_time.as_secs_f64(), 4));
            x.trace_share = rounded(x.trace_share, 4);
            x.samples = all(&x.samples, 4);
            x.waited = all(&x.waited, 4);
        }
    }
    r
}

/// A small run: one scene with raw Embree (paired ratios) and renders, a scattered series
/// and a sphere series, with every machine and run fact set.
fn quick_run() -> BenchReport {
    let medium = Subject::EMBREE_MEDIUM;
    let raw = Subject::RAW_EMBREE_MEDIUM;
    let cw: Subject = Backend::obvhs(true, ObvhsPreset::Fast).into();
    let opts = BenchOptions {
        threads: vec![1, 2],
        reps: 2,
        build_reps: 1,
        render_reps: 2,
        max_camera_rays: 24 * 24,
        render_max_pixels: 24 * 24,
        series_camera_rays: 16 * 16,
        tessellation_camera_rays: 16 * 16,
        min_sample: Duration::ZERO,
        render_subjects: vec![medium, cw],
        render_single_thread: vec![medium],
        series_subjects: vec![medium, cw],
        tessellation_subjects: vec![medium, cw],
        ..Default::default()
    };
    let scene = whitted::scene::default_scene();
    let s = bench::run_scene(
        "builtin",
        &scene,
        &[medium, raw, cw],
        &opts,
        24 * 24,
        &|_| {},
    )
    .unwrap();
    let mut env = bench::Environment::detect();
    env.whitted = "0.1.0 (test)".into();
    env.command = "whitted bench --quick 'a b'".into();
    env.date = "2026-12-16 21:00 UTC".into();
    env.load.1 = Some([0.5, 1.25, 2.0]);
    env.latency = vec![(16 << 10, 1.4), (2 << 20, 21.8), (16 << 20, 67.6)];
    // The caches the charts draw: set, so that the test does not depend on this machine's
    // /sys.
    env.caches.push(Cache {
        level: 3,
        kind: "Unified".into(),
        bytes: 480 << 20,
        shared_by: 2,
    });
    let mut sphere = bench::run_sphere_series(&[300, 1200], &opts, &|_| {}).unwrap();
    sphere
        .skipped
        .push("obvhs-cwbvh-fast from sphere-1280 on: test".into());
    BenchReport {
        env,
        scenes: vec![s],
        series: vec![
            bench::run_series(&[500, 2000], &opts, &|_| {}).unwrap(),
            sphere,
        ],
        reps: (2, 1, 2),
        skipped: vec![("kitchen".into(), "meshes: not found".into())],
        run_time: bench::RunTime {
            main: Some(12.5),
            tessellation: None,
        },
    }
}

#[test]
fn a_run_written_by_the_writers_reads_back_equal_as_rounded() {
    let r = quick_run();
    let dir = scratch("bench-read");
    write_run(&dir, &r);
    let back = read_dir(&dir).unwrap();
    // Every field, after the writers' rounding: floats compare exactly with the original
    // formatted to the writer's digits and parsed back (what the reader does), and the
    // machine facts (machine.toml writes floats so that they read back exactly) unrounded.
    let want = as_written(r.clone());
    assert_eq!(back, want);
    // The figures the charts draw, spelled out.
    assert_eq!(back.env.caches, r.env.caches);
    assert_eq!(back.env.latency, r.env.latency);
    assert_eq!(back.env.threads, r.env.threads);
    let kinds: Vec<SeriesKind> = back.series.iter().map(|s| s.kind).collect();
    assert_eq!(kinds, [SeriesKind::Scattered, SeriesKind::Sphere]);
    let names: Vec<&str> = back.series[1]
        .sizes
        .iter()
        .map(|s| s.name.as_str())
        .collect();
    assert_eq!(names, ["sphere-320", "sphere-1280"]);
    for (a, b) in r.all_scenes().zip(back.all_scenes()) {
        assert_eq!((&a.name, a.triangles), (&b.name, b.triangles));
        for (x, y) in a.throughput.iter().zip(&b.throughput) {
            assert_eq!(format!("{:.6}", x.seconds), format!("{:.6}", y.seconds));
            assert_eq!(x.samples.len(), y.samples.len());
        }
    }
    let cost =
        |r: &BenchReport| r.series[0].cost_points(Subject::EMBREE_MEDIUM, Workload::Shadow, 1);
    assert_eq!(cost(&back), cost(&want));
    assert!(!cost(&back).is_empty());
    // And the files written again from what was read are the files read.
    for (name, text) in [
        ("builds.csv", report::builds_csv(&back)),
        ("paired.csv", report::paired_csv(&back)),
        ("machine.toml", report::machine_toml(&back).unwrap()),
    ] {
        assert_eq!(
            text,
            std::fs::read_to_string(dir.join(name)).unwrap(),
            "{name}"
        );
    }
    // Charts from what was read.
    let charts = bench::plot::write_all(&back, &dir).unwrap();
    assert_eq!(charts.len(), 3 + 4 + 4);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_recorded_run_reads_with_its_machine_facts_from_results_md() {
    let dir = recorded();
    if !dir.join("throughput.csv").is_file() {
        eprintln!("skipped: {} has no recorded run", dir.display());
        return;
    }
    let r = read_dir(&dir).unwrap();
    let names: Vec<&str> = r.scenes.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names,
        ["cornell_box", "bunny", "dragon", "buddha", "kitchen"]
    );
    let sizes = |k: SeriesKind| -> Vec<usize> {
        r.series_of(k)
            .unwrap()
            .sizes
            .iter()
            .map(|s| s.triangles)
            .collect()
    };
    assert_eq!(
        sizes(SeriesKind::Scattered),
        [1280, 2560, 10240, 29440, 99840, 299520, 999680, 4000000]
    );
    assert_eq!(
        sizes(SeriesKind::Sphere),
        [980, 3920, 15680, 64980, 259920, 1003520, 3996180, 15984720]
    );
    assert_eq!(
        sizes(SeriesKind::Bunny),
        [69453, 277812, 1111248, 4444992, 17779968]
    );
    let cache = |level, kind: &str, bytes, shared_by| Cache {
        level,
        kind: kind.into(),
        bytes,
        shared_by,
    };
    assert_eq!(
        r.env.caches,
        [
            cache(1, "Data", 48 << 10, 1),
            cache(1, "Instruction", 64 << 10, 1),
            cache(2, "Unified", 2 << 20, 1),
            cache(3, "Unified", 480 << 20, 2),
        ]
    );
    assert_eq!(r.env.threads, 2);
    assert_eq!(r.env.cpu, "Intel(R) Xeon(R) Processor");
    assert_eq!(r.env.memory, Some(47 << 29), "23.5 GiB");
    assert_eq!(
        r.env.load,
        (Some([2.43, 2.26, 2.45]), Some([1.68, 1.77, 2.17]))
    );
    assert_eq!(
        r.env.command,
        "whitted bench --tessellation --doc docs/benchmarks.md"
    );
    assert_eq!(r.env.latency.len(), 17);
    assert_eq!(r.env.latency[0], (16 << 10, 1.4));
    assert_eq!(r.env.latency[16], (1 << 30, 398.9));
    assert_eq!(r.reps, (3, 3, 3));
    // The image sizes under each scene's and each series' heading.
    assert_eq!(
        (r.scenes[0].ray_image, r.scenes[0].render_image),
        ((362, 362), (512, 512, 4))
    );
    assert_eq!(r.scenes[4].render_image, (960, 640, 4));
    let bunny = r.series_of(SeriesKind::Bunny).unwrap();
    assert!(bunny.sizes.iter().all(|s| s.ray_image == (296, 222)));
    // The first row of throughput.csv, and the renders.
    let t = &r.scenes[0].throughput[0];
    assert_eq!(
        (t.subject, t.workload, t.mode),
        (
            "embree-low".parse().unwrap(),
            Workload::Camera,
            Mode::Single
        )
    );
    assert_eq!(
        (t.threads, t.rays, t.hits, t.seconds),
        (1, 131044, 122195, 0.006406)
    );
    assert_eq!(t.samples, [0.006304, 0.006453, 0.006406]);
    assert!(
        t.waited.is_empty(),
        "the recorded file has no waited column"
    );
    assert_eq!(r.scenes.iter().map(|s| s.renders.len()).sum::<usize>(), 60);
    // The regions of the slopes, which the caches and the latency steps cut, and the points
    // of every fit are those the run recorded.
    let key = |text: &str| -> Vec<String> {
        text.lines()
            .map(|l| l.split(',').take(6).collect::<Vec<_>>().join(","))
            .collect()
    };
    let slopes = std::fs::read_to_string(dir.join("slopes.csv")).unwrap();
    assert_eq!(key(&report::slopes_csv(&r)), key(&slopes));
}

/// A tiny valid run directory: one scene, one build, one throughput row, its machine facts.
fn tiny_dir(name: &str) -> PathBuf {
    let dir = scratch(name);
    let files = [
        (
            "throughput.csv",
            "scene,triangles,config,workload,calls,threads,rays,median_s,mrays_per_s,ns_per_ray,hits,samples_s,waited\n\
             a,12,embree-medium,camera,batch,1,1000,0.000100,10.000,100.0,900,0.000100;0.000110,0.0010;0.0020\n\
             a,12,embree-medium,shadow,batch,1,900,0.000100,9.000,111.1,500,0.000100,\n",
        ),
        (
            "builds.csv",
            "scene,triangles,config,build_ms,memory_bytes,peak_rss_bytes,resident_rss_bytes,reps\n\
             a,12,embree-medium,0.100,4096,,,1\n",
        ),
    ];
    for (f, text) in files {
        std::fs::write(dir.join(f), text).unwrap();
    }
    std::fs::write(dir.join("machine.toml"), tiny_machine()).unwrap();
    dir
}

/// The machine.toml of [`tiny_dir`].
fn tiny_machine() -> String {
    let env = bench::Environment {
        cpu: "test".into(),
        threads: 2,
        ..Default::default()
    };
    report::machine_toml(&BenchReport {
        env,
        ..Default::default()
    })
    .unwrap()
}

/// The error `read_dir` gives after `file`'s text is replaced by `edit` of it.
fn error_after(name: &str, file: &str, edit: impl Fn(&str) -> String) -> String {
    let dir = tiny_dir(name);
    assert!(read_dir(&dir).is_ok());
    let p = dir.join(file);
    let text = std::fs::read_to_string(&p).unwrap();
    std::fs::write(&p, edit(&text)).unwrap();
    let e = read_dir(&dir).unwrap_err().to_string();
    let _ = std::fs::remove_dir_all(&dir);
    e
}

#[test]
fn bad_lines_are_errors_naming_file_line_and_column() {
    let dir = tiny_dir("bench-read-ok");
    let r = read_dir(&dir).unwrap();
    assert_eq!(r.scenes[0].throughput[0].waited, [0.001, 0.002]);
    assert!(r.scenes[0].throughput[1].waited.is_empty());
    assert_eq!(r.scenes[0].builds[0].peak_bytes, None);
    assert!(r.series.is_empty() && r.scenes[0].renders.is_empty());
    let _ = std::fs::remove_dir_all(&dir);

    // (file, text replaced, by what, what the error must say): a line cut short, a missing
    // column, a number that is not one, a list with a bad entry, an unknown configuration, a
    // scene whose triangles disagree between files.
    let cases = [
        (
            "throughput.csv",
            ",500,0.000100,",
            ",50",
            "throughput.csv:3: 11 fields, the header has 13",
        ),
        (
            "builds.csv",
            ",reps",
            ",",
            "builds.csv:1: the header has no column `reps`",
        ),
        (
            "throughput.csv",
            ",0.000100,10.000",
            ",0.0x01,10.000",
            "throughput.csv:2: column `median_s`: '0.0x01' is not a number",
        ),
        (
            "throughput.csv",
            "0.000100;0.000110",
            "0.000100;;",
            "throughput.csv:2: column `samples_s`: '' is not a number",
        ),
        (
            "builds.csv",
            "a,12,embree-medium",
            "a,12,embree-mediun",
            "builds.csv:2: column `config`: unknown benchmark configuration 'embree-mediun'",
        ),
        (
            "builds.csv",
            "a,12,",
            "a,13,",
            "builds.csv:2: column `triangles`: 13 for a, which has 12 at ",
        ),
    ];
    for (i, (file, from, to, want)) in cases.into_iter().enumerate() {
        let e = error_after(&format!("bench-read-bad{i}"), file, |t| {
            assert!(t.contains(from), "{file} has no '{from}'");
            t.replacen(from, to, 1)
        });
        assert!(e.contains(want), "{e}");
    }
    // machine.toml: a value of the wrong type, by line.
    let e = error_after("bench-read-toml", "machine.toml", |t| {
        t.replacen("threads = 2", "threads = \"two\"", 1)
    });
    let line = 1 + tiny_machine()
        .lines()
        .position(|l| l.starts_with("threads"))
        .unwrap();
    assert!(e.contains(&format!("machine.toml:{line}:")), "{e}");
    // An empty machine.toml: the keys it must have are missing.
    let e = error_after("bench-read-nomachine", "machine.toml", |_| String::new());
    assert!(e.contains("machine.toml:1:") && e.contains("cpu"), "{e}");
}

#[test]
fn results_md_machine_rows_are_checked() {
    let dir = tiny_dir("bench-read-md");
    std::fs::remove_file(dir.join("machine.toml")).unwrap();
    let md = "### Machine and run\n\n| | |\n|---|---|\n| CPU | x |\n| hardware threads | 2 |\n\
              | caches (/sys) | L2 2 MiB (per CPU), L3 32 MiB (shared by 2 CPUs) |\n\
              | run time | 1 min 5 s for this section's measurements (retried samples included) |\n\
              | command | `whitted bench` |\n\n- skipped k: gone\n\n### Findings\n";
    std::fs::write(dir.join("results.md"), md).unwrap();
    let r = read_dir(&dir).unwrap();
    assert_eq!(r.env.caches.len(), 2);
    assert_eq!(r.env.caches[1].bytes, 32 << 20);
    assert_eq!(r.run_time.main, Some(65.0));
    assert_eq!(r.skipped, [("k".to_string(), "gone".to_string())]);
    std::fs::write(dir.join("results.md"), md.replace("| 2 |", "| two |")).unwrap();
    let e = read_dir(&dir).unwrap_err().to_string();
    assert!(
        e.contains("results.md:6: row 'hardware threads': 'two'"),
        "{e}"
    );
    std::fs::write(dir.join("results.md"), md.replace("| CPU |", "| GPU |")).unwrap();
    let e = read_dir(&dir).unwrap_err().to_string();
    assert!(e.contains("results.md:5: unknown row 'GPU'"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
