//! The accuracy-versus-time machinery: the reference, the metrics, the sweep.

use std::path::PathBuf;
use whitted::accel;
use whitted::render::{render, RenderOptions};
use whitted::scene::Scene;
use whitted_tools::tradeoff::metrics::compare;
use whitted_tools::tradeoff::reference::{load_or_render, ReferencePlan};
use whitted_tools::tradeoff::sweep::{self, SweepOptions};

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
    let a = accel::build(s.render.backend, &s.geometries()).unwrap();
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
    assert_eq!(second.halves, first.halves);
    assert_eq!(second.noise, first.noise);
    // The original render's cost comes back with it.
    assert_eq!(second.rays, first.rays);
    assert!(first.rays > 0);
    let dt = second.render_time.as_secs_f64() - first.render_time.as_secs_f64();
    assert!(
        dt.abs() < 1e-6,
        "{:?} vs {:?}",
        second.render_time,
        first.render_time
    );
    // Rendering it again from scratch gives the same bits: zero error, not just small.
    let again = load_or_render(&s, &plan, &cache("self-again"), None).unwrap();
    assert!(!again.cached);
    assert_eq!(compare(&again.film, &first.film, 0.0, true).rmse, 0.0);
    // A different scene or plan is a different cache entry.
    let other = load_or_render(&s, &ReferencePlan { spp: 4, ..plan }, &dir, None).unwrap();
    assert!(!other.cached);
    // The reference is the mean of two halves of its samples, each stratified √n × √n.
    assert_eq!(plan.half_spp(&s), 9, "16 spp: two halves of 3 × 3");
    assert_eq!(first.settings.spp, 18);
    assert_ne!(
        first.halves[0], first.halves[1],
        "the halves have their own seeds"
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// With a fixed seed, the error against the reference falls as samples per pixel rise
/// (4× the samples per step; "within noise": each step at most 5% above the previous, and
/// the whole sweep must fall by 3× or more).
#[test]
fn error_falls_as_samples_rise() {
    let s = small_default(48);
    // 256 spp or more (two halves of 12 × 12): its own noise is half that of the best tested
    // setting (64 spp).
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
    let md = whitted_tools::tradeoff::report::write(&r, "default", 0.0, &out, "default").unwrap();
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
    // A header, every point, and the reference's two noise rows.
    assert_eq!(csv.lines().count(), r.points.len() + 3);
    assert!(csv.contains("\nreference,noise-floor,"));
    // Each point's row starts with its knob's name and value, as its label does.
    for p in &r.points {
        assert_eq!(p.label(), format!("{}={}", p.knob.name(), p.value));
        assert!(
            csv.contains(&format!("\n{},{},", p.knob, p.value)),
            "{}",
            p.label()
        );
    }
    // One recommendation per budget, each within its budget (or the base itself).
    let recs = whitted_tools::tradeoff::report::budget_recommendations(&r);
    assert_eq!(recs.len(), whitted_tools::tradeoff::report::BUDGETS.len());
    for (f, p) in &recs {
        assert!(
            p.time() <= r.points[0].time() * f,
            "{} over {f}× budget",
            p.label()
        );
    }
    for w in recs.windows(2) {
        assert!(
            w[1].1.error.flip <= w[0].1.error.flip,
            "more time, no worse"
        );
    }
    assert!(md.contains("noise floor") && md.contains("For the scene class"));
    let _ = std::fs::remove_dir_all(out);
    let _ = std::fs::remove_dir_all(cache("sweep"));
}

/// The noise floor from the reference's two halves is the reference's own error. A render
/// at one half's settings with a third, independent seed has noise σ_h; the reference (the
/// mean of two halves) has σ_h/√2; so their mean square error is σ_h² + σ_h²/2, 3 × the
/// floor's (σ_h²/2), and their FLIP and mean relative error are those of the reference plus
/// √3 × its estimated noise. Checked for six scene seeds (six references, each with its own
/// floor) at 96×96 with 36-sample halves: FLIP and mean relative error within 15% for each
/// (measured 0.94–1.04 and 0.99–1.08), the RMSE pooled over the six within 25% (measured
/// 0.88: squares of rare bright edge pixels rule it, and one render's rare values fall
/// short of their expectation more often than the halves' do).
#[test]
fn the_noise_floor_predicts_the_error_of_an_independent_render() {
    let plan = ReferencePlan {
        spp: 64,
        max_depth: 6,
        brute_up_to: 0,
        ..Default::default()
    };
    let dir = cache("floor");
    let (mut rmse, mut rel, mut flip) = (Vec::new(), Vec::new(), Vec::new());
    for seed in 0..6u64 {
        let mut s = small_default(96);
        s.render.seed = seed;
        let reference = load_or_render(&s, &plan, &dir, None).unwrap();
        let floor = reference.noise.exact;
        let [a, b] = &reference.halves;
        // Scaled to the whole: exactly half the RMSE between the halves.
        let between = compare(a, b, 0.0, false).rmse;
        assert!(
            (floor.rmse - between / 2.0).abs() <= 1e-4 * floor.rmse,
            "{floor:?}, {between}"
        );
        // Antialiasing noise at the edges: a floor above zero, below the error of 4 spp.
        assert!(floor.rmse > 0.0 && floor.flip > 0.0, "{floor:?}");
        assert!(reference.noise.as_noisy.flip > floor.flip);
        let few = compare(&render_film(&s), &reference.film, 0.0, true);
        assert!(few.flip > reference.noise.as_noisy.flip, "{few:?}");

        let mut t = s.clone();
        t.render = plan.half_settings(&s, 0);
        t.render.seed = seed ^ 0x1234_5678_0000_0000;
        let e = compare(&render_film(&t), &reference.film, 0.0, true);
        let want = compare(
            &reference.with_noise(3f32.sqrt()),
            &reference.film,
            0.0,
            true,
        );
        // RMSE as squares, so that the seeds pool into one mean square error.
        rmse.push((e.rmse.powi(2), 3.0 * floor.rmse.powi(2)));
        rel.push(e.mean_relative / want.mean_relative);
        flip.push(e.flip / want.flip);
        eprintln!(
            "seed {seed}: independent half RMSE {:.5} (predicted {:.5}), FLIP {:.5} (predicted {:.5}); floor RMSE {:.5}, FLIP {:.5}",
            e.rmse,
            3f64.sqrt() * floor.rmse,
            e.flip,
            want.flip,
            floor.rmse,
            floor.flip
        );
    }
    let pooled =
        (rmse.iter().map(|r| r.0).sum::<f64>() / rmse.iter().map(|r| r.1).sum::<f64>()).sqrt();
    eprintln!(
        "measured / predicted: FLIP {flip:.3?}, mean rel. {rel:.3?}, pooled RMSE {pooled:.3}"
    );
    assert!(flip.iter().all(|r| (r - 1.0).abs() < 0.15), "{flip:?}");
    assert!(rel.iter().all(|r| (r - 1.0).abs() < 0.15), "{rel:?}");
    assert!((pooled - 1.0).abs() < 0.25, "{pooled}");

    // A view of nothing has nothing to sample: a floor of exactly zero.
    let mut empty = small_default(16);
    empty.camera.look_at = empty.camera.position * 2.0 - empty.camera.look_at;
    let blank = load_or_render(&empty, &plan, &dir, None).unwrap();
    assert_eq!(blank.halves[0], blank.halves[1]);
    assert_eq!(blank.noise.exact.rmse, 0.0);
    let _ = std::fs::remove_dir_all(dir);
}
