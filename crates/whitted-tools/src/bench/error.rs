//! [`BenchError`]: why a benchmark run stops.

use whitted::accel::AccelError;
use whitted::render::RenderError;

/// Errors that stop a benchmark.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BenchError {
    /// A backend failed to build.
    #[error("building {subject} for {scene}: {source}")]
    Build {
        /// The subject's label.
        subject: String,
        /// The scene.
        scene: String,
        /// Why.
        source: AccelError,
    },
    /// Raw Embree failed to build.
    #[error("building raw Embree for {scene}: {source}")]
    RawBuild {
        /// The scene.
        scene: String,
        /// Why.
        source: whitted::embree::Error,
    },
    /// A render failed.
    #[error("rendering {scene} with {subject}: {source}")]
    Render {
        /// The subject's label.
        subject: String,
        /// The scene.
        scene: String,
        /// Why.
        source: RenderError,
    },
    /// A thread pool could not be made.
    #[error("could not start a pool of {threads} threads: {reason}")]
    Threads {
        /// Requested size.
        threads: usize,
        /// Why.
        reason: String,
    },
    /// A thread count far above the machine's (`whitted::render::check_threads`).
    #[error("--threads: {0}")]
    TooManyThreads(#[source] RenderError),
    /// The scene's camera is degenerate.
    #[error("the camera of {scene} is degenerate")]
    Camera {
        /// The scene.
        scene: String,
    },
    /// An option is out of range.
    #[error("invalid benchmark option: {0}")]
    Option(String),
    /// A file of a recorded run could not be read (`report::read`).
    #[error("reading {path}: {reason}")]
    ReadFile {
        /// The file.
        path: String,
        /// Why.
        reason: String,
    },
    /// A line of a recorded run's file is not what its writer writes (`report::read`).
    #[error("{path}:{line}: {reason}")]
    Parse {
        /// The file.
        path: String,
        /// The line, from 1.
        line: usize,
        /// What is wrong (the column or key, what it holds and what would be accepted).
        reason: String,
    },
    /// The machine facts could not be written as TOML.
    #[error("machine.toml: the run's facts cannot be written as TOML: {reason}")]
    MachineToml {
        /// Why.
        reason: String,
    },
    /// Writing a plot failed.
    #[error("writing plot {path}: {reason}")]
    Plot {
        /// The file.
        path: String,
        /// Why.
        reason: String,
    },
}
