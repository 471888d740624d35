//! Backend comparison benchmarks: the measuring engine behind `whitted bench`.
//!
//! For each scene, every subject ([`Subject`]: Embree at each build quality with and without
//! `robust`, obvhs BVH2 / CWBVH at several presets, and raw Embree as the ceiling) is built,
//! then the same three ray sets ([`Workload`]: coherent camera rays, incoherent diffuse-bounce
//! rays, shadow rays) are pushed through it with single-ray, batched and packet calls
//! ([`Mode`]), on one thread and on all threads. Finally each subject renders the scene's own
//! Whitted frame. Everything is *interleaved*: each repetition visits every subject once (in a
//! rotated order), so that machine drift and a noisy neighbour hit them all alike, and the
//! figure reported is the median over repetitions.
//!
//! The ray sets are generated once per scene and shared by every subject, chunked into
//! [`CHUNK`]-ray pieces that the threads take in turn; the packet calls get the same chunks in
//! the wrapper's ray packets, and the raw-Embree path in Embree's own layout
//! ([`whitted::embree::raw`]), both converted beforehand.
//!
//! The parts: [`subject`] (what is measured, and the default sets), [`options`] (how often,
//! at which sizes), [`rays`] (the ray sets), [`pass`] (one timed pass through a built
//! subject), [`measure`] (one scene, phase by phase), [`series`] (the procedural scaling
//! series: scattered icospheres, and the tessellation series whose meshes [`tessellation`]
//! makes), [`results`] (the figures), [`error`]; [`report`] turns the results into markdown
//! and CSV, [`plot`] into SVG charts.

pub mod error;
pub mod measure;
pub mod options;
pub mod pass;
pub mod plot;
pub mod rays;
pub mod report;
pub mod results;
pub mod series;
pub mod subject;
pub mod tessellation;

pub use error::BenchError;
pub use measure::run_scene;
pub use options::BenchOptions;
pub use pass::{trace_raw, trace_wrapped, Built, ChunkOutput, Mode, Retry, Sample};
pub use rays::{make_rays, PacketRays, RaySet, Workload};
pub use results::{
    BenchReport, BuildResult, Environment, PairedRatio, RenderResult, RenderSample, RunTime,
    Scaling, SceneResult, Series, SeriesKind, ThroughputResult,
};
pub use series::{
    refined, run_bunny_series, run_series, run_sphere_series, series_scene, sphere_scene,
};
pub use subject::Subject;

/// Rays per piece of work handed to a thread (a multiple of 16, so Embree's packets stay whole
/// and keep the 4×4 pixel blocks of camera rays together). Small enough that the series'
/// sets of some 40 000 bounce and shadow rays make 40 pieces, so that two threads finish
/// together (with 4096 they made 10, and one thread could wait most of a piece for the
/// other); one thread's figures are the same either way.
pub const CHUNK: usize = 1024;
