//! How long loading a scene with a real mesh takes: the whole `scene::load_str` (TOML, the
//! line-checking pre-pass, tobj, MTL mapping, degenerate-triangle removal, validation), and
//! plain `tobj::load_obj` on the same file for comparison. The meshes are the shared ones
//! beside the repository (`../shared/scenes/meshes/`); without them the benchmark says so and
//! measures nothing.
//!
//! `cargo bench --bench obj_load`

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Duration;

const HEAD: &str = "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n\n[[lights]]\nposition = [0, 5, 5]\nintensity = 10\n";

fn shared() -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/scenes/meshes");
    dir.is_dir().then_some(dir)
}

fn obj_load(c: &mut Criterion) {
    let Some(dir) = shared() else {
        eprintln!(
            "skipped: obj_load: {}/../shared/scenes/meshes is absent",
            env!("CARGO_MANIFEST_DIR")
        );
        return;
    };
    let mut group = c.benchmark_group("obj_load");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(4))
        .warm_up_time(Duration::from_secs(1));
    for (name, file) in [
        ("dragon 100k tris", "dragon.obj"),
        ("buddha 100k tris", "buddha.obj"),
        ("bunny 69k tris", "stanford-bunny.obj"),
        ("kitchen 57k tris + mtl", "kitchen.obj"),
    ] {
        let toml = format!("{HEAD}\n[[meshes]]\nfile = \"{file}\"\n");
        // Once outside the timing, to report what was loaded.
        let loaded = whitted::scene::load_str(&toml, &dir, "bench.toml").unwrap();
        eprintln!(
            "{name}: {} triangles, {} vertices, {} meshes, {} degenerate dropped",
            loaded.stats.triangles,
            loaded.stats.vertices,
            loaded.stats.meshes,
            loaded.stats.degenerate_dropped
        );
        group.bench_function(format!("scene::load_str/{name}"), |b| {
            b.iter(|| black_box(whitted::scene::load_str(&toml, &dir, "bench.toml").unwrap()))
        });
        let path = dir.join(file);
        let options = tobj::LoadOptions {
            single_index: true,
            triangulate: true,
            ignore_points: true,
            ignore_lines: true,
        };
        group.bench_function(format!("tobj::load_obj/{name}"), |b| {
            b.iter(|| black_box(tobj::load_obj(&path, &options).unwrap()))
        });
    }
    group.finish();
}

criterion_group!(benches, obj_load);
criterion_main!(benches);
