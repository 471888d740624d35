//! What a benchmark run found: one figure type per measurement (builds, ray throughput,
//! renders, paired wrapper/raw ratios), gathered per scene ([`SceneResult`]) and per run
//! ([`BenchReport`]) with the machine they were measured on ([`Environment`]).

use super::{Mode, Subject, Workload};
use crate::machine::{caches, cpu_model, default_threads, load_average, mem_total, Cache};
use crate::stats::{median, quartiles};
use std::time::Duration;
use whitted::render::RenderOutput;

/// A build figure.
#[derive(Clone, Debug, PartialEq)]
pub struct BuildResult {
    /// What was built.
    pub subject: Subject,
    /// Median wall-clock time of the build (from meshes to a queryable structure).
    pub build_time: Duration,
    /// Bytes of the structure as the backend reports them (0 for raw Embree, which has no
    /// memory monitor; its structure is the wrapper's).
    pub memory_bytes: usize,
    /// How many builds the median is over.
    pub reps: usize,
    /// How far the process's resident memory rose above its level before the build, at the
    /// build's peak (structure plus the builder's scratch), the largest over the repetitions;
    /// `None` where `/proc` does not tell.
    pub peak_bytes: Option<u64>,
    /// How far it stayed above that level once the build was done (the structure as the
    /// allocator holds it), from the first build; `None` where `/proc` does not tell.
    pub resident_bytes: Option<u64>,
    /// Median over the builds of the share of the machine's thread time the process waited
    /// for a CPU another process held (`machine::wait_share`); `None` where unknown.
    pub waited: Option<f64>,
}

impl BuildResult {
    /// The build time in milliseconds.
    pub fn build_ms(&self) -> f64 {
        self.build_time.as_secs_f64() * 1e3
    }
}

/// A ray-throughput figure.
#[derive(Clone, Debug, PartialEq)]
pub struct ThroughputResult {
    /// What traced the rays.
    pub subject: Subject,
    /// Which rays.
    pub workload: Workload,
    /// Single-ray, batched or packet calls.
    pub mode: Mode,
    /// Threads.
    pub threads: usize,
    /// Rays per pass.
    pub rays: usize,
    /// Median seconds per pass.
    pub seconds: f64,
    /// Every sample, seconds per pass.
    pub samples: Vec<f64>,
    /// Hits (or occluded rays) in one pass: a cross-check between backends.
    pub hits: u64,
    /// Per kept sample, the share of its threads' time they waited for a CPU another process
    /// held (`machine::wait_share`; empty where unknown).
    pub waited: Vec<f64>,
}

impl ThroughputResult {
    /// Millions of rays per second.
    pub fn mrays(&self) -> f64 {
        self.rays as f64 / self.seconds.max(1e-12) / 1e6
    }

    /// Nanoseconds per ray per thread (the per-ray cost).
    pub fn ns_per_ray(&self) -> f64 {
        self.seconds * 1e9 * self.threads as f64 / self.rays.max(1) as f64
    }
}

/// What one render measured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSample {
    /// Wall-clock seconds.
    pub seconds: f64,
    /// Share of tile time (summed over threads) spent inside intersector calls.
    pub trace_share: f64,
    /// Rays traced.
    pub rays: u64,
    /// The CPU time other processes took during the render, as a share of its threads'
    /// time, if known.
    pub waited: Option<f64>,
}

impl RenderSample {
    /// The figures of one render's output (`waited` as measured around it).
    pub fn of(out: &RenderOutput, waited: Option<f64>) -> Self {
        Self {
            seconds: out.render_time.as_secs_f64(),
            trace_share: out.trace_share(),
            rays: out.counts.total(),
            waited,
        }
    }
}

/// An end-to-end render figure.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderResult {
    /// What rendered.
    pub subject: Subject,
    /// Threads.
    pub threads: usize,
    /// Median render time (wall clock).
    pub render_time: Duration,
    /// Rays traced per render.
    pub rays: u64,
    /// Share of tile time (summed over threads) spent inside intersector calls, from the
    /// median render.
    pub trace_share: f64,
    /// How many renders the median is over.
    pub reps: usize,
    /// Every render's wall-clock seconds, in the order of the repetitions.
    pub samples: Vec<f64>,
    /// Per render, the CPU time other processes took during it as a share of the render's
    /// threads' time (`machine::others_share`; empty where unknown).
    pub waited: Vec<f64>,
}

impl RenderResult {
    /// Millions of rays per second of wall clock.
    pub fn mrays(&self) -> f64 {
        self.rays as f64 / self.render_time.as_secs_f64().max(1e-12) / 1e6
    }

    /// [`trace_share`](Self::trace_share) in percent.
    pub fn trace_percent(&self) -> f64 {
        100.0 * self.trace_share
    }
}

/// The wrapper's throughput over raw Embree's on the same rays, from back-to-back pairs of
/// passes (in alternating order), so that drift on a shared machine cancels within each pair.
#[derive(Clone, Debug, PartialEq)]
pub struct PairedRatio {
    /// Embree through the wrapper.
    pub wrapper: Subject,
    /// Its raw counterpart (same quality and flags).
    pub raw: Subject,
    /// Which rays.
    pub workload: Workload,
    /// The wrapper's calls; raw Embree's are their counterpart ([`Mode::raw_counterpart`]:
    /// its batch for the wrapper's packets).
    pub mode: Mode,
    /// Threads.
    pub threads: usize,
    /// Median over pairs of `t_raw / t_wrapper` (1 is no overhead, 0.97 is 3% slower).
    pub median: f64,
    /// First and third quartiles of the per-pair ratios.
    pub quartiles: (f64, f64),
    /// How many pairs.
    pub pairs: usize,
}

/// Everything measured on one scene.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneResult {
    /// Its name.
    pub name: String,
    /// Triangles over all meshes.
    pub triangles: usize,
    /// Camera-ray image size.
    pub ray_image: (u32, u32),
    /// The scene's own render size and samples per pixel.
    pub render_image: (u32, u32, u32),
    /// Builds, one per subject.
    pub builds: Vec<BuildResult>,
    /// Throughput, per subject, workload, mode and thread count.
    pub throughput: Vec<ThroughputResult>,
    /// Renders (empty when rendering was off).
    pub renders: Vec<RenderResult>,
    /// Wrapper-over-raw ratios from paired passes (empty without a raw subject).
    pub paired: Vec<PairedRatio>,
    /// Per repetition of the throughput phase, how much faster the largest thread pool ran
    /// a fixed arithmetic loop (one copy per thread) than one thread ran one copy, scaled to
    /// the same work: what the machine itself gave in parallel at that moment (2.0 is two
    /// free cores).
    pub cpu_scaling: Vec<f64>,
    /// Load averages (1, 5, 15 minutes) when this scene's measurement began.
    pub load: Option<[f64; 3]>,
}

/// A thread-scaling figure: how many times faster the most threads measured ran than one
/// thread, from samples taken back to back.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scaling {
    /// The fewest and the most threads.
    pub threads: (usize, usize),
    /// Median over repetitions of `t(fewest) / t(most)` per unit of work.
    pub median: f64,
    /// Quartiles of the per-repetition ratios.
    pub quartiles: (f64, f64),
    /// How many repetitions.
    pub pairs: usize,
}

impl Scaling {
    /// The scaling of per-repetition ratios; `None` when there are none.
    pub fn of(threads: (usize, usize), ratios: &[f64]) -> Option<Self> {
        let ratios: Vec<f64> = ratios.iter().copied().filter(|r| r.is_finite()).collect();
        Some(Self {
            threads,
            median: median(&ratios),
            quartiles: quartiles(&ratios)?,
            pairs: ratios.len(),
        })
    }
}

/// What a procedural series varies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SeriesKind {
    /// More and more 1280-triangle icospheres scattered in a cube: the triangle count and the
    /// depth complexity (how many surfaces a ray passes near) grow together.
    Scattered,
    /// One bumpy sphere tessellated ever finer: only the triangle count changes.
    Sphere,
    /// The Stanford bunny scene refined by midpoint subdivision: only the triangle count
    /// changes.
    Bunny,
}

impl SeriesKind {
    /// Every kind, in report order.
    pub const ALL: [SeriesKind; 3] = [Self::Scattered, Self::Sphere, Self::Bunny];

    /// Short name: the prefix of its scenes' names and of its chart files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Scattered => "scattered",
            Self::Sphere => "sphere",
            Self::Bunny => "bunny",
        }
    }

    /// The heading of its section of the report.
    pub fn title(self) -> &'static str {
        match self {
            Self::Scattered => {
                "Scaling, scattered icospheres: triangle count and depth complexity together"
            }
            Self::Sphere => "Scaling, one bumpy sphere tessellated ever finer: triangle count only",
            Self::Bunny => {
                "Scaling, the bunny refined by midpoint subdivision: triangle count only"
            }
        }
    }

    /// What changes from size to size, for the report.
    pub fn varies(self) -> &'static str {
        match self {
            Self::Scattered => {
                "More and more icospheres of 1280 triangles scattered in the cube [-1, 1]³ \
                 (`mesh::procedural::scattered_spheres`), one light, the same camera: the \
                 triangle count grows and, with it, the depth complexity (how many surfaces a \
                 ray passes near), so per-ray cost shows both."
            }
            Self::Sphere => {
                "One closed surface, a sphere with gentle bumps (radius 1 ± 0.1), sampled by \
                 geodesic spheres of rising frequency (each icosahedron face cut into f² \
                 triangles, every vertex moved onto the surface), with the same camera, light \
                 and rays at every size: the silhouette, the bounds and the surfaces each ray \
                 passes stay the same; only the triangle count changes. The object is nearly \
                 convex: bounce rays leave it (almost none hits it again) after passing the \
                 triangles around their origin, and shadow rays are occluded where the surface \
                 faces away from the light."
            }
            Self::Bunny => {
                "`scenes/bunny.toml` (the Stanford bunny on its floor, its camera and lights) \
                 with every mesh cut by midpoint subdivision, each triangle into four coplanar \
                 ones: exactly the same surfaces, 4× the triangles per level. Unlike the \
                 sphere it is not convex: bounce rays from the floor hit the bunny and the \
                 bunny's hit its own folds and the floor."
            }
        }
    }

    /// Whether it belongs to the tessellation section (behind `--tessellation`) rather than
    /// to the main results.
    pub fn is_tessellation(self) -> bool {
        self != Self::Scattered
    }
}

/// One procedural series: what it varies, its sizes, and what was skipped.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Which series.
    pub kind: SeriesKind,
    /// One result per size, smallest first.
    pub sizes: Vec<SceneResult>,
    /// Sizes or subjects left out, with why (memory, missing meshes).
    pub skipped: Vec<String>,
}

impl Series {
    /// The subjects measured at some size, in the order of the first size that has each.
    pub fn subjects(&self) -> Vec<Subject> {
        let mut v: Vec<Subject> = Vec::new();
        for s in &self.sizes {
            for c in s.subjects() {
                if !v.contains(&c) {
                    v.push(c);
                }
            }
        }
        v
    }

    /// The thread counts measured, ascending.
    pub fn thread_counts(&self) -> Vec<usize> {
        distinct(self.sizes.iter().flat_map(|s| s.thread_counts()).collect())
    }

    /// `(triangles, y)` over the sizes where `y` is known and finite.
    pub fn points(&self, y: impl Fn(&SceneResult) -> Option<f64>) -> Vec<(f64, f64)> {
        self.sizes
            .iter()
            .filter_map(|s| {
                y(s).filter(|v| v.is_finite())
                    .map(|v| (s.triangles as f64, v))
            })
            .collect()
    }

    /// `(triangles, ns per ray)` of a subject's batched calls on `threads`.
    pub fn cost_points(&self, c: Subject, w: Workload, threads: usize) -> Vec<(f64, f64)> {
        self.points(|s| s.find(c, w, Mode::Batch, threads).map(|t| t.ns_per_ray()))
    }
}

/// `v` sorted ascending without repeats.
fn distinct(mut v: Vec<usize>) -> Vec<usize> {
    v.sort_unstable();
    v.dedup();
    v
}

impl SceneResult {
    /// The throughput figure for a combination, if measured.
    pub fn find(
        &self,
        subject: Subject,
        workload: Workload,
        mode: Mode,
        threads: usize,
    ) -> Option<&ThroughputResult> {
        self.throughput.iter().find(|t| {
            t.subject == subject && t.workload == workload && t.mode == mode && t.threads == threads
        })
    }

    /// The build figure of a subject.
    pub fn build(&self, subject: Subject) -> Option<&BuildResult> {
        self.builds.iter().find(|b| b.subject == subject)
    }

    /// The paired wrapper/raw ratio for a wrapper subject, if measured.
    pub fn paired(
        &self,
        wrapper: Subject,
        workload: Workload,
        mode: Mode,
        threads: usize,
    ) -> Option<&PairedRatio> {
        self.paired.iter().find(|p| {
            p.wrapper == wrapper && p.workload == workload && p.mode == mode && p.threads == threads
        })
    }

    /// How much faster `mode`'s calls ran on the most threads than on one, from the samples
    /// of each repetition (taken back to back).
    pub fn thread_scaling(
        &self,
        subject: Subject,
        workload: Workload,
        mode: Mode,
    ) -> Option<Scaling> {
        let t = self.thread_counts();
        let (&lo, &hi) = (t.first()?, t.last()?);
        if lo == hi {
            return None;
        }
        let a = self.find(subject, workload, mode, lo)?;
        let b = self.find(subject, workload, mode, hi)?;
        // Seconds per pass of the same rays: the ratio is the speed-up.
        let ratios: Vec<f64> = a
            .samples
            .iter()
            .zip(&b.samples)
            .map(|(x, y)| x / y)
            .collect();
        Scaling::of((lo, hi), &ratios)
    }

    /// Whether the samples of a throughput case were undisturbed on every thread count: the
    /// median share of their time that their threads waited for a CPU another process held
    /// is under `pass::DISTURBED` on each; `None` where that is unknown.
    pub fn undisturbed(&self, subject: Subject, workload: Workload, mode: Mode) -> Option<bool> {
        let mut all = true;
        for t in self.thread_counts() {
            let r = self.find(subject, workload, mode, t)?;
            if r.waited.is_empty() {
                return None;
            }
            all &= median(&r.waited) < super::pass::DISTURBED;
        }
        Some(all)
    }

    /// [`undisturbed`](Self::undisturbed) for a subject's renders.
    pub fn render_undisturbed(&self, subject: Subject) -> Option<bool> {
        let mut all = true;
        for t in self.render_thread_counts() {
            let r = self.render(subject, t)?;
            if r.waited.is_empty() {
                return None;
            }
            all &= median(&r.waited) < super::pass::DISTURBED;
        }
        Some(all)
    }

    /// How much faster a subject rendered on the most threads than on one, per repetition.
    pub fn render_scaling(&self, subject: Subject) -> Option<Scaling> {
        let t = self.render_thread_counts();
        let (&hi, &lo) = (t.first()?, t.last()?);
        if lo == hi {
            return None;
        }
        let a = self.render(subject, lo)?;
        let b = self.render(subject, hi)?;
        let ratios: Vec<f64> = a
            .samples
            .iter()
            .zip(&b.samples)
            .map(|(x, y)| x / y)
            .collect();
        Scaling::of((lo, hi), &ratios)
    }

    /// The median share of their time that the threads of the samples on `threads` waited
    /// for a CPU another process held (0: undisturbed); `None` where unknown.
    pub fn waited(&self, threads: usize) -> Option<f64> {
        let v: Vec<f64> = self
            .throughput
            .iter()
            .filter(|t| t.threads == threads)
            .flat_map(|t| t.waited.iter().copied())
            .collect();
        (!v.is_empty()).then(|| median(&v))
    }

    /// What the machine gave in parallel during the throughput phase ([`cpu_scaling`](Self::cpu_scaling)).
    pub fn cpu_check(&self) -> Option<Scaling> {
        let t = self.thread_counts();
        Scaling::of((*t.first()?, *t.last()?), &self.cpu_scaling)
    }

    /// The render figure of a subject at a thread count.
    pub fn render(&self, subject: Subject, threads: usize) -> Option<&RenderResult> {
        self.renders
            .iter()
            .find(|r| r.subject == subject && r.threads == threads)
    }

    /// The subjects measured, in the order they were given.
    pub fn subjects(&self) -> Vec<Subject> {
        self.builds.iter().map(|b| b.subject).collect()
    }

    /// The thread counts of the throughput figures, ascending.
    pub fn thread_counts(&self) -> Vec<usize> {
        distinct(self.throughput.iter().map(|t| t.threads).collect())
    }

    /// The thread counts of the render figures, descending (all threads first).
    pub fn render_thread_counts(&self) -> Vec<usize> {
        let mut t = distinct(self.renders.iter().map(|r| r.threads).collect());
        t.reverse();
        t
    }
}

/// Facts about the machine and the libraries, for the report.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Environment {
    /// CPU model name.
    pub cpu: String,
    /// Hardware threads.
    pub threads: usize,
    /// Embree library version and ISA.
    pub embree: String,
    /// whitted's version (and commit, when the caller knows it).
    pub whitted: String,
    /// The command line that produced the report.
    pub command: String,
    /// When (UTC, as the caller formats it).
    pub date: String,
    /// The CPU's caches (CPU 0's, from `/sys`).
    pub caches: Vec<Cache>,
    /// Installed memory, bytes.
    pub memory: Option<u64>,
    /// Load averages (1, 5, 15 minutes) when the run began and when it ended.
    pub load: (Option<[f64; 3]>, Option<[f64; 3]>),
    /// Latency of a dependent load against the size of the buffer walked
    /// (`machine::latency_profile`), where the run measured it: `(bytes, ns)`.
    pub latency: Vec<(u64, f64)>,
}

impl Environment {
    /// What can be read from the system here; `whitted`, `command` and `date` are left for
    /// the caller.
    pub fn detect() -> Self {
        let cpu = cpu_model().unwrap_or_else(|| std::env::consts::ARCH.to_string());
        let embree = whitted::embree::Device::new()
            .map(|d| {
                let i = d.info();
                format!(
                    "Embree {} ({}, packets {:?}, tasking {})",
                    i.version, i.isa, i.native_packets, i.tasking_system
                )
            })
            .unwrap_or_else(|e| format!("unavailable: {e}"));
        Self {
            cpu,
            threads: default_threads(),
            embree,
            caches: caches(),
            memory: mem_total(),
            load: (load_average(), None),
            ..Default::default()
        }
    }
}

/// A whole run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BenchReport {
    /// The machine.
    pub env: Environment,
    /// The named scenes.
    pub scenes: Vec<SceneResult>,
    /// The procedural series, in the order they were measured.
    pub series: Vec<Series>,
    /// Repetitions used (throughput, builds, renders).
    pub reps: (usize, usize, usize),
    /// Scenes skipped, with the reason.
    pub skipped: Vec<(String, String)>,
    /// Wall-clock seconds the run spent measuring what each section of the report holds.
    pub run_time: RunTime,
}

/// Wall-clock seconds spent on each part of a run, where the run had that part.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RunTime {
    /// The named scenes and the scattered series (the main results).
    pub main: Option<f64>,
    /// The tessellation series, the memory-latency profile that goes with it included.
    pub tessellation: Option<f64>,
}

impl BenchReport {
    /// The named scenes, then every size of every series.
    pub fn all_scenes(&self) -> impl Iterator<Item = &SceneResult> {
        self.scenes
            .iter()
            .chain(self.series.iter().flat_map(|s| &s.sizes))
    }

    /// The subjects of the named scenes (those of the first; every scene has the same).
    pub fn scene_subjects(&self) -> Vec<Subject> {
        self.scenes
            .first()
            .map(SceneResult::subjects)
            .unwrap_or_default()
    }

    /// The series of a kind, if it was measured.
    pub fn series_of(&self, kind: SeriesKind) -> Option<&Series> {
        self.series.iter().find(|s| s.kind == kind)
    }

    /// Whether the run measured what the main results section holds: named scenes or the
    /// scattered series.
    pub fn has_main_results(&self) -> bool {
        !self.scenes.is_empty() || self.series_of(SeriesKind::Scattered).is_some()
    }

    /// Whether the run measured a tessellation series.
    pub fn has_tessellation(&self) -> bool {
        self.series.iter().any(|s| s.kind.is_tessellation())
    }
}
