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
        ..tiny()
    };
    let r = bench::run_scene("builtin", &scene, &subjects, &opts, 24 * 24, &|_| {}).unwrap();
    assert_eq!(r.builds.len(), 3);
    // Embree subjects: 3 workloads × 2 modes; obvhs: 3 × 1; on each of 2 thread counts.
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
    // Renders: every wrapped subject on all threads, embree-medium also on one.
    assert!(r
        .render(medium, whitted_tools::machine::default_threads())
        .is_some());
    assert!(r
        .render(cw, whitted_tools::machine::default_threads())
        .is_some());
    assert!(r
        .render(raw, whitted_tools::machine::default_threads())
        .is_none());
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
