//! A quick pass through the benchmark harness with tiny sizes: the measuring engine, the
//! raw-Embree path agreeing with the wrapper, the report and the charts. It measures nothing:
//! the real runs are `whitted bench` and `scripts/peer-bench` (docs/benchmarks.md).

use std::path::PathBuf;
use std::time::Duration;
use whitted::accel::{Backend, ObvhsPreset};
use whitted_tools::bench::{self, report, BenchOptions, BenchReport, Mode, Subject, Workload};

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
    let medium = Subject::EMBREE_MEDIUM;
    let raw = Subject::RAW_EMBREE_MEDIUM;
    let cw: Subject = Backend::obvhs(true, ObvhsPreset::Fast).into();
    let subjects = [medium, raw, cw];
    let opts = BenchOptions {
        render_subjects: subjects.to_vec(),
        render_single_thread: subjects.to_vec(),
        ..tiny()
    };
    let r = bench::run_scene("builtin", &scene, &subjects, &opts, 24 * 24, &|_| {}).unwrap();
    assert_eq!(r.builds.len(), 3);
    // Wrapped Embree: 3 workloads × 3 modes; raw Embree: 3 × 2 (its batch stands for
    // packets); obvhs: 3 × 1; on each of 2 thread counts.
    assert_eq!(r.throughput.len(), 2 * (9 + 6 + 3));
    for t in &r.throughput {
        assert!(t.seconds > 0.0 && t.rays > 0, "{t:?}");
    }
    for w in Workload::ALL {
        for m in Mode::ALL {
            let a = r.find(medium, w, m, 2).unwrap().hits;
            let b = r.find(raw, w, m.raw_counterpart(), 2).unwrap().hits;
            assert_eq!(a, b, "{w:?} {m:?}: wrapper {a} hits, raw {b}");
            // Paired with raw Embree in every mode the wrapper has.
            assert!(r.paired(medium, w, m, 2).is_some(), "{w:?} {m:?}");
        }
        assert!(r.find(raw, w, Mode::Packets, 2).is_none());
        assert!(r.find(cw, w, Mode::Packets, 2).is_none());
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
    // Renders: every wrapped subject on all threads and on one.
    assert!(r
        .render(medium, whitted_tools::machine::default_threads())
        .is_some());
    assert!(r
        .render(cw, whitted_tools::machine::default_threads())
        .is_some());
    assert!(r
        .render(raw, whitted_tools::machine::default_threads())
        .is_none());
    assert!(r.render(medium, 1).is_some() && r.render(cw, 1).is_some());
    // Thread scaling: every case and render has one ratio per repetition, from the samples;
    // the machine check ran once per repetition.
    for c in [medium, raw, cw] {
        for w in Workload::ALL {
            let k = r.thread_scaling(c, w, Mode::Batch).unwrap();
            assert_eq!((k.threads, k.pairs), ((1, 2), 1));
            let one = r.find(c, w, Mode::Batch, 1).unwrap().seconds;
            let two = r.find(c, w, Mode::Batch, 2).unwrap().seconds;
            assert!((k.median - one / two).abs() < 1e-9 * k.median.max(1.0));
        }
    }
    assert_eq!(r.cpu_scaling.len(), 1);
    assert!(r.render_scaling(medium).is_some() && r.render_scaling(raw).is_none());
    assert!(r.load.is_some());
    for x in &r.renders {
        assert!(x.rays > 0 && (0.0..=1.0).contains(&x.trace_share), "{x:?}");
    }

    let tess = BenchOptions {
        tessellation_subjects: vec![medium, cw],
        ..opts.clone()
    };
    let rep = BenchReport {
        env: bench::Environment::detect(),
        scenes: vec![r],
        series: vec![
            bench::run_series(&[500], &opts, &|_| {}).unwrap(),
            bench::run_sphere_series(&[300, 1200], &tess, &|_| {}).unwrap(),
        ],
        ..Default::default()
    };
    let sphere = &rep.series[1];
    assert_eq!(sphere.kind, bench::SeriesKind::Sphere);
    assert_eq!(
        sphere.sizes.iter().map(|s| s.triangles).collect::<Vec<_>>(),
        [320, 1280]
    );
    assert_eq!(sphere.sizes[1].name, "sphere-1280");
    // Batched calls only; both sizes see the same camera rays.
    for s in &sphere.sizes {
        assert_eq!(s.throughput.len(), 2 * 2 * 3);
        assert!(s.builds.iter().all(|b| b.memory_bytes > 0));
    }
    let md = report::markdown(&rep);
    assert!(md.contains("### builtin"), "{md}");
    assert!(md.contains("Wrapper over raw Embree"));
    assert!(md.contains("| camera batched | camera packets | camera single |"));
    assert!(md.contains("| embree-medium | packets (16-wide) |"), "{md}");
    assert!(md.contains("### Thread scaling (2 threads over 1)"));
    assert!(md.contains("### Scaling, scattered icospheres"));
    assert!(md.contains("### Scaling, one bumpy sphere"));
    assert!(md.contains("Fitted slope of per-ray cost against log2(triangles)"));
    // The main section has the scenes and the scattered series; the tessellation section the
    // sphere.
    let main = report::main_section(&rep);
    assert!(main.contains("scattered") && !main.contains("bumpy sphere"));
    let t = report::tessellation_section(&rep);
    assert!(t.contains("bumpy sphere") && !t.contains("### builtin"));
    let csv = report::throughput_csv(&rep);
    assert_eq!(
        csv.lines().count(),
        1 + rep.all_scenes().map(|s| s.throughput.len()).sum::<usize>()
    );
    assert!(report::slopes_csv(&rep).contains("\nsphere,embree-medium,camera,1,all,2,"));
    assert!(report::scaling_csv(&rep).contains(",machine-check,arithmetic,"));
    let dir = scratch("bench-plots");
    let files = bench::plot::write_all(&rep, &dir).unwrap();
    assert_eq!(files.len(), 3 + 4 + 4);
    assert_eq!(files.iter().filter(|c| c.tessellation).count(), 4);
    // The files are the figures a page can inline, each parsing as XML, every bar and point
    // carrying its data and a hover text.
    let figures = bench::plot::figures(&rep);
    assert_eq!(figures.len(), files.len());
    for ((name, figure, tessellation), f) in figures.iter().zip(&files) {
        assert_eq!((&f.path, f.tessellation), (&dir.join(name), *tessellation));
        let text = std::fs::read_to_string(&f.path).unwrap();
        assert_eq!(text, figure.svg(), "{name}");
        let doc = roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
        let marks: Vec<_> = doc
            .descendants()
            .filter(|n| n.attribute("class") == Some("mark"))
            .collect();
        assert!(!marks.is_empty(), "{name}");
        for m in marks {
            for a in ["data-series", "data-x", "data-y", "data-key"] {
                assert!(m.attribute(a).is_some(), "{name}: a mark without {a}");
            }
            assert!(m.children().any(|c| c.has_tag_name("title")), "{name}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
