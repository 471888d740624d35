//! Micro benchmarks of the intersectors (issue 7), single-threaded, with criterion: build time,
//! and one 4096-ray batch (from the middle of the image) of camera, bounce and shadow rays through each backend, single-ray
//! and batched, with raw Embree (`whitted::embree::raw`) as the ceiling. The scene is the
//! Stanford bunny from `../shared/scenes/meshes/` when present, else 100k triangles of
//! procedural spheres. The whole comparison (all scenes, threads, renders, plots) is
//! `whitted bench`; this is for quick, statistically careful looks at one figure.
//!
//! `cargo bench --bench backends` (filter with e.g. `-- incoherent`).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;
use whitted::accel::{self, EmbreeQuality, Intersector, ObvhsPreset};
use whitted::embree::raw::{RawRays, RawScene};
use whitted::scene::Scene;
use whitted::{Coherence, Hit};
use whitted_tools::bench::{make_rays, series_scene, Config, Workload};

fn scene() -> (String, Scene) {
    let toml = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/bunny.toml");
    match whitted::scene::load(&toml) {
        Ok(l) => ("bunny".into(), l.scene),
        Err(e) => {
            eprintln!("backends: bunny unavailable ({e}); using 100k procedural triangles");
            ("spheres-100k".into(), series_scene(100_000, 7))
        }
    }
}

fn configs() -> Vec<Config> {
    vec![
        Config::Embree {
            quality: EmbreeQuality::Medium,
            robust: false,
        },
        Config::Embree {
            quality: EmbreeQuality::Medium,
            robust: true,
        },
        Config::Obvhs {
            wide: false,
            preset: ObvhsPreset::Medium,
        },
        Config::Obvhs {
            wide: true,
            preset: ObvhsPreset::Medium,
        },
    ]
}

fn backends(c: &mut Criterion) {
    let (name, scene) = scene();
    let geoms = scene.geometries();

    let mut g = c.benchmark_group(format!("build/{name}"));
    g.sample_size(10)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_millis(500));
    for cfg in configs() {
        let backend = cfg.backend().expect("wrapped");
        g.bench_function(cfg.label(), |b| {
            b.iter(|| black_box(accel::build(backend, &geoms).unwrap()))
        });
    }
    g.bench_function("raw-embree-medium", |b| {
        b.iter(|| black_box(RawScene::build(&geoms, EmbreeQuality::Medium, false).unwrap()))
    });
    g.finish();

    let built: Vec<(Config, Box<dyn Intersector>)> = configs()
        .into_iter()
        .map(|c| {
            let backend = c.backend().expect("wrapped");
            (c, accel::build(backend, &geoms).unwrap())
        })
        .collect();
    let raw = RawScene::build(&geoms, EmbreeQuality::Medium, false).unwrap();
    let set = make_rays(&scene, 256 * 256, built[0].1.as_ref(), 7, false).expect("a camera");

    for w in Workload::ALL {
        // 4096 rays from the middle of the set (the image's middle rows for camera rays), so
        // that the batch is not all sky.
        let all = set.rays(w);
        let start = (all.len() / 2).saturating_sub(2048);
        let rays: Vec<_> = all.into_iter().skip(start).take(4096).collect();
        let raw_rays = RawRays::new(&rays);
        let coherence = if w == Workload::Camera {
            Coherence::Coherent
        } else {
            Coherence::Incoherent
        };
        let mut g = c.benchmark_group(format!("{}/{name}", w.name()));
        g.throughput(Throughput::Elements(rays.len() as u64))
            .sample_size(20)
            .measurement_time(Duration::from_secs(2))
            .warm_up_time(Duration::from_millis(500));
        let mut hits: Vec<Option<Hit>> = vec![None; rays.len()];
        let mut occ = vec![false; rays.len()];
        for (cfg, a) in &built {
            let a = a.as_ref();
            g.bench_function(BenchmarkId::new(cfg.label(), "batch"), |b| {
                b.iter(|| {
                    if w == Workload::Shadow {
                        a.occluded_batch(&rays, &mut occ, coherence);
                    } else {
                        a.intersect_batch(&rays, &mut hits, coherence);
                    }
                })
            });
            if cfg.has_single_mode() {
                g.bench_function(BenchmarkId::new(cfg.label(), "single"), |b| {
                    b.iter(|| {
                        if w == Workload::Shadow {
                            for (r, o) in rays.iter().zip(occ.iter_mut()) {
                                *o = a.occluded(r);
                            }
                        } else {
                            for (r, o) in rays.iter().zip(hits.iter_mut()) {
                                *o = a.intersect(r);
                            }
                        }
                    })
                });
            }
        }
        g.bench_function(BenchmarkId::new("raw-embree-medium", "batch"), |b| {
            b.iter(|| {
                black_box(if w == Workload::Shadow {
                    raw.occluded16(&raw_rays, coherence)
                } else {
                    raw.intersect16(&raw_rays, coherence)
                })
            })
        });
        g.bench_function(BenchmarkId::new("raw-embree-medium", "single"), |b| {
            b.iter(|| {
                black_box(if w == Workload::Shadow {
                    raw.occluded1(&raw_rays)
                } else {
                    raw.intersect1(&raw_rays)
                })
            })
        });
        g.finish();
    }
}

criterion_group!(benches, backends);
criterion_main!(benches);
