//! Micro benchmarks of the intersectors, single-threaded, with criterion: build time, and one
//! 4096-ray batch (from the middle of the image) of camera, bounce and shadow rays through
//! each backend, single-ray, batched and (the wrapped Embree) in packets, with raw Embree
//! (`whitted::embree::raw`) as the ceiling. The scene is the Stanford bunny from
//! `../shared/scenes/meshes/` when present, else 100k triangles of procedural spheres. The
//! whole comparison (all scenes, threads, renders, plots) is `whitted bench`; this is for
//! quick, statistically careful looks at one figure.
//!
//! `cargo bench --bench backends` (filter with e.g. `-- incoherent`).

use criterion::measurement::WallTime;
use criterion::{
    criterion_group, criterion_main, BenchmarkGroup, BenchmarkId, Criterion, Throughput,
};
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;
use whitted::accel::{Backend, EmbreeOptions, EmbreeQuality};
use whitted::embree::raw::RawRays;
use whitted::ray::Ray;
use whitted::scene::Scene;
use whitted_tools::bench::{
    make_rays, series_scene, trace_raw, trace_wrapped, Built, ChunkOutput, Mode, PacketRays,
    RaySet, Subject, Workload,
};

/// Rays per measured batch.
const BATCH: usize = 4096;

/// The bunny, or procedural spheres when its meshes are absent.
fn scene() -> (String, Scene) {
    // The scenes are at the repository's root, two levels above this crate.
    let toml = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/bunny.toml");
    match whitted::scene::load(&toml) {
        Ok(l) => ("bunny".into(), l.scene),
        Err(e) => {
            eprintln!("backends: bunny unavailable ({e}); using 100k procedural triangles");
            ("spheres-100k".into(), series_scene(100_000, 7))
        }
    }
}

/// Embree medium without and with robust, obvhs BVH2 and CWBVH medium, then raw Embree
/// medium. Embree comes first: its build makes the rays.
fn subjects() -> Vec<Subject> {
    vec![
        Subject::EMBREE_MEDIUM,
        Backend::embree(EmbreeOptions {
            quality: EmbreeQuality::Medium,
            robust: true,
        })
        .into(),
        Subject::BVH2_MEDIUM,
        Subject::CWBVH_MEDIUM,
        Subject::RAW_EMBREE_MEDIUM,
    ]
}

/// Build time of every subject.
fn builds(c: &mut Criterion, name: &str, scene: &Scene) {
    let geoms = scene.geometries();
    let mut g = c.benchmark_group(format!("build/{name}"));
    g.sample_size(10)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_millis(500));
    for s in subjects() {
        g.bench_function(s.label(), |b| {
            b.iter(|| black_box(Built::build(s, &geoms, name).unwrap()))
        });
    }
    g.finish();
}

/// `BATCH` rays from the middle of workload `w`'s set (the image's middle rows for camera
/// rays), so that the batch is not all sky.
fn middle_batch(set: &RaySet, w: Workload) -> Vec<Ray> {
    let all = set.rays(w);
    let start = (all.len() / 2).saturating_sub(BATCH / 2);
    all.into_iter().skip(start).take(BATCH).collect()
}

/// One batch of workload `w` through every built subject, in each of its modes.
fn trace_group(
    g: &mut BenchmarkGroup<'_, WallTime>,
    built: &[(Subject, Built)],
    w: Workload,
    rays: &[Ray],
) {
    let raw_rays = RawRays::new(rays);
    let packets = PacketRays::new(rays);
    let mut out = ChunkOutput::new(rays.len());
    for (s, b) in built {
        for mode in Mode::ALL {
            if !mode.measured_for(*s) {
                continue;
            }
            let id = BenchmarkId::new(s.label(), mode.name());
            match b {
                Built::Wrapped(a) => g.bench_function(id, |bench| {
                    bench.iter(|| {
                        black_box(trace_wrapped(a.as_ref(), w, mode, rays, &packets, &mut out))
                    })
                }),
                Built::Raw(raw) => g.bench_function(id, |bench| {
                    bench.iter(|| black_box(trace_raw(raw, w, mode, &raw_rays)))
                }),
            };
        }
    }
}

fn backends(c: &mut Criterion) {
    let (name, scene) = scene();
    builds(c, &name, &scene);
    let geoms = scene.geometries();
    let built: Vec<(Subject, Built)> = subjects()
        .into_iter()
        .map(|s| (s, Built::build(s, &geoms, &name).unwrap()))
        .collect();
    let reference = built[0].1.intersector().expect("a wrapped build first");
    let set = make_rays(&scene, 256 * 256, reference, 7, false).expect("a camera");
    for w in Workload::ALL {
        let rays = middle_batch(&set, w);
        let mut g = c.benchmark_group(format!("{}/{name}", w.name()));
        g.throughput(Throughput::Elements(rays.len() as u64))
            .sample_size(20)
            .measurement_time(Duration::from_secs(2))
            .warm_up_time(Duration::from_millis(500));
        trace_group(&mut g, &built, w, &rays);
        g.finish();
    }
}

criterion_group!(benches, backends);
criterion_main!(benches);
