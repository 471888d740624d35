//! Shading alone, without the intersector's time or noise: each frame is rendered once on one
//! thread through a recording intersector (Embree underneath), which keeps every wave's hits
//! and every shadow wave's occlusion masks in call order; the timed renders then replay them,
//! so what is measured is ray generation, hit gathering, lighting in lanes, the shadow and
//! next-wave queues and the film, on each instruction set the CPU runs. A slower shading path
//! shows here without Embree's share to hide it.
//!
//! The replayed render is checked to give the recorded render's image bit for bit before it is
//! timed (a replay that went out of step would not).
//!
//! `cargo bench --bench shading`

use criterion::{criterion_group, criterion_main, Criterion};
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Duration;
use whitted::accel::{self, BuildStats, Coherence, Intersector};
use whitted::integrator::Isa;
use whitted::render::{render, RenderOptions};
use whitted::{Hit, HitPacket, LaneMask, Ray, RayPacket};

/// One recorded wave query.
enum Recorded {
    Hits(Vec<HitPacket>),
    Masks(Vec<LaneMask>),
}

/// An intersector that records the wave queries of one render (one thread, so in a fixed
/// order) and replays them in that order.
struct Replay {
    inner: Box<dyn Intersector>,
    replaying: AtomicBool,
    next: AtomicUsize,
    recorded: Mutex<Vec<Recorded>>,
}

impl Replay {
    fn new(inner: Box<dyn Intersector>) -> Self {
        Self {
            inner,
            replaying: AtomicBool::new(false),
            next: AtomicUsize::new(0),
            recorded: Mutex::new(Vec::new()),
        }
    }

    /// Starts replaying from the first recorded query.
    fn rewind(&self) {
        self.replaying.store(true, Ordering::Relaxed);
        self.next.store(0, Ordering::Relaxed);
    }

    /// Hands the next recorded query to `f`; `false` (and nothing recorded used) while
    /// recording.
    fn replay(&self, f: impl FnOnce(&Recorded)) -> bool {
        if !self.replaying.load(Ordering::Relaxed) {
            return false;
        }
        let seq = self.next.fetch_add(1, Ordering::Relaxed);
        f(&self.recorded.lock().unwrap()[seq]);
        true
    }
}

impl Intersector for Replay {
    fn name(&self) -> &str {
        "replay"
    }

    fn stats(&self) -> BuildStats {
        self.inner.stats()
    }

    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        self.inner.intersect(ray)
    }

    fn occluded(&self, ray: &Ray) -> bool {
        self.inner.occluded(ray)
    }

    fn intersect_packets(
        &self,
        rays: &[RayPacket],
        n: usize,
        hits: &mut [HitPacket],
        c: Coherence,
    ) {
        let packets = n.div_ceil(whitted::LANES);
        let replayed = self.replay(|r| match r {
            Recorded::Hits(h) if h.len() == packets => hits[..packets].copy_from_slice(h),
            _ => panic!("replay out of step"),
        });
        if !replayed {
            self.inner.intersect_packets(rays, n, hits, c);
            let hits = Recorded::Hits(hits[..packets].to_vec());
            self.recorded.lock().unwrap().push(hits);
        }
    }

    fn occluded_packets(
        &self,
        rays: &[RayPacket],
        active: &[LaneMask],
        out: &mut [LaneMask],
        c: Coherence,
    ) {
        let packets = active.len();
        let replayed = self.replay(|r| match r {
            Recorded::Masks(m) if m.len() == packets => out[..packets].copy_from_slice(m),
            _ => panic!("replay out of step"),
        });
        if !replayed {
            self.inner.occluded_packets(rays, active, out, c);
            let masks = Recorded::Masks(out[..packets].to_vec());
            self.recorded.lock().unwrap().push(masks);
        }
    }
}

fn shading(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut scenes = vec![
        ("cornell_box", root.join("scenes/cornell_box.toml")),
        ("example", root.join("scenes/example.toml")),
    ];
    let bunny = root.join("scenes/bunny.toml");
    if root.join("../shared/scenes/meshes").is_dir() {
        scenes.push(("bunny", bunny));
    } else {
        eprintln!(
            "skipped: shading/bunny: {}/../shared/scenes/meshes is absent",
            root.display()
        );
    }
    let mut group = c.benchmark_group("shading");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    for (name, path) in scenes {
        let scene = whitted::scene::load(&path).expect("shipped scene").scene;
        let inner = accel::build(scene.render.backend, &scene.geometries()).expect("build");
        let replay = Replay::new(inner);
        let opts = |isa| RenderOptions {
            threads: Some(1),
            isa: Some(isa),
            ..Default::default()
        };
        let recorded = render(&scene, &replay, &opts(Isa::Baseline)).expect("render");
        for isa in Isa::ALL.into_iter().filter(|&i| i <= Isa::detected()) {
            replay.rewind();
            let again = render(&scene, &replay, &opts(isa)).expect("replay");
            assert!(
                again.film.rgb == recorded.film.rgb,
                "{name}: the replay on {isa} renders another image"
            );
            group.bench_function(format!("{name}/{isa}"), |b| {
                b.iter(|| {
                    replay.rewind();
                    render(&scene, &replay, &opts(isa)).expect("replay")
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, shading);
criterion_main!(benches);
