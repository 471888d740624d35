//! What a benchmark run found: one figure type per measurement (builds, ray throughput,
//! renders, paired wrapper/raw ratios), gathered per scene ([`SceneResult`]) and per run
//! ([`BenchReport`]) with the machine they were measured on ([`Environment`]).

use super::{Mode, Subject, Workload};
use crate::machine::{cpu_model, default_threads};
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
    /// Single or batched calls.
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
}

impl RenderSample {
    /// The figures of one render's output.
    pub fn of(out: &RenderOutput) -> Self {
        Self {
            seconds: out.render_time.as_secs_f64(),
            trace_share: out.trace_share(),
            rays: out.counts.total(),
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
    /// Single or batched calls on both sides.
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
    /// The procedural series, smallest first.
    pub series: Vec<SceneResult>,
    /// Repetitions used (throughput, builds, renders).
    pub reps: (usize, usize, usize),
    /// Scenes skipped, with the reason.
    pub skipped: Vec<(String, String)>,
}

impl BenchReport {
    /// The named scenes, then the series.
    pub fn all_scenes(&self) -> impl Iterator<Item = &SceneResult> {
        self.scenes.iter().chain(&self.series)
    }

    /// The subjects of the named scenes (those of the first; every scene has the same).
    pub fn scene_subjects(&self) -> Vec<Subject> {
        self.scenes
            .first()
            .map(SceneResult::subjects)
            .unwrap_or_default()
    }

    /// The subjects of the series (those of its first size; every size has the same).
    pub fn series_subjects(&self) -> Vec<Subject> {
        self.series
            .first()
            .map(SceneResult::subjects)
            .unwrap_or_default()
    }

    /// The thread count the series' per-ray costs are compared at: the fewest measured.
    pub fn series_threads(&self) -> usize {
        self.series
            .first()
            .and_then(|s| s.thread_counts().first().copied())
            .unwrap_or(1)
    }
}
