//! The accuracy-versus-time machinery: the reference, the metrics, the sweep.

use std::path::PathBuf;
use whitted::accel;
use whitted::render::{render, RenderOptions};
use whitted::scene::Scene;
use whitted::tradeoff::metrics::compare;
use whitted::tradeoff::reference::{load_or_render, ReferencePlan};
use whitted::tradeoff::sweep::{self, SweepOptions};

fn small_default(size: u32) -> Scene {
    let mut s = whitted::scene::default_scene();
    s.camera.width = size;
    s.camera.height = size;
    s
}

fn cache(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("whitted-tradeoff-{}-{name}", std::process::id()))
}

fn render_film(s: &Scene) -> whitted::film::Film {
    let a = accel::build(s.render.backend, &s.render.backend_options, &s.geometries()).unwrap();
    render(s, a.as_ref(), &RenderOptions::default())
        .unwrap()
        .film
}

#[test]
fn the_reference_against_itself_has_zero_error_and_is_cached() {
    let s = small_default(40);
    // Embree robust rather than brute force, depth 6: the properties hold for any plan, and
    // this keeps the test quick.
    let plan = ReferencePlan {
        spp: 16,
        max_depth: 6,
        brute_up_to: 0,
        ..Default::default()
    };
    let dir = cache("self");
    let first = load_or_render(&s, &plan, &dir, None).unwrap();
    assert!(!first.cached);
    let e = compare(&first.film, &first.film, 0.0, true);
    assert_eq!((e.rmse, e.mean_relative, e.flip), (0.0, 0.0, 0.0));
    // The second call reads the cache: same pixels (EXR stores f32 exactly), no render.
    let second = load_or_render(&s, &plan, &dir, None).unwrap();
    assert!(second.cached);
    assert_eq!(second.film, first.film);
    // Rendering it again from scratch gives the same bits: zero error, not just small.
    let again = load_or_render(&s, &plan, &cache("self-again"), None).unwrap();
    assert!(!again.cached);
    assert_eq!(compare(&again.film, &first.film, 0.0, true).rmse, 0.0);
    // A different scene or plan is a different cache entry.
    let other = load_or_render(&s, &ReferencePlan { spp: 4, ..plan }, &dir, None).unwrap();
    assert!(!other.cached);
    let _ = std::fs::remove_dir_all(dir);
}

/// With a fixed seed, the error against the reference falls as samples per pixel rise
/// (4× the samples per step; "within noise": each step at most 5% above the previous, and
/// the whole sweep must fall by 3× or more).
#[test]
fn error_falls_as_samples_rise() {
    let s = small_default(48);
    // 256 spp: its own noise is half that of the best tested setting (64 spp).
    let plan = ReferencePlan {
        spp: 256,
        max_depth: 6,
        brute_up_to: 0,
        ..Default::default()
    };
    let reference = load_or_render(&s, &plan, &cache("spp"), None).unwrap();
    let mut errs = Vec::new();
    for spp in [1u32, 4, 16, 64] {
        let mut t = s.clone();
        t.render.spp = spp;
        let e = compare(&render_film(&t), &reference.film, 0.0, true);
        eprintln!(
            "spp {spp:>3}: RMSE {:.5}, mean rel. {:.5}, FLIP {:.5}",
            e.rmse, e.mean_relative, e.flip
        );
        errs.push(e);
    }
    for w in errs.windows(2) {
        assert!(
            w[1].rmse <= w[0].rmse * 1.05 && w[1].flip <= w[0].flip * 1.05,
            "{w:?}"
        );
    }
    assert!(errs[3].rmse * 3.0 < errs[0].rmse, "{errs:?}");
    let _ = std::fs::remove_dir_all(cache("spp"));
}

#[test]
fn a_quick_sweep_measures_every_point_and_writes_its_report() {
    let s = small_default(32);
    let opts = SweepOptions {
        width: 32,
        height: 32,
        runs: 2,
        quick: true,
        reference: ReferencePlan {
            spp: 16,
            area_samples: 8,
            max_depth: 6,
            brute_up_to: 0,
        },
        cache_dir: cache("sweep"),
        threads: Some(2),
    };
    let r = sweep::run(&s, &opts, &|_| {}).unwrap();
    assert_eq!(r.points[0].label(), "base=scene");
    assert!(r
        .points
        .iter()
        .all(|p| p.times.len() == 2 && p.rays > 0 && p.error.flip.is_finite()));
    // The Pareto front is sorted by time and strictly improving.
    let front = r.pareto_front(|e| e.flip);
    assert!(!front.is_empty());
    for w in front.windows(2) {
        assert!(w[0].time() <= w[1].time() && w[1].error.flip < w[0].error.flip);
    }
    // No point outside the front beats a front point on both axes.
    for p in &r.points {
        for q in &front {
            assert!(
                !(p.time() < q.time() && p.error.flip < q.error.flip),
                "{} dominates {}",
                p.label(),
                q.label()
            );
        }
    }
    let out = cache("report");
    let md = whitted::tradeoff::report::write(&r, "default", 0.0, &out, "default").unwrap();
    assert!(md.contains("| `spp=16` |") && md.contains("Pareto"));
    for f in [
        "sweep.csv",
        "pareto-flip.svg",
        "pareto-rmse.svg",
        "spp_1.png",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), r.points.len() + 1);
    let _ = std::fs::remove_dir_all(out);
    let _ = std::fs::remove_dir_all(cache("sweep"));
}
