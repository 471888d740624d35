//! How a benchmark run is set up: [`BenchOptions`], which subjects it measures, how often and
//! at which sizes.

use super::{BenchError, Mode, Subject};
use crate::machine::default_threads;
use std::time::Duration;

/// What to measure and how often.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// Subjects for the named scenes.
    pub subjects: Vec<Subject>,
    /// Subjects for the scattered series.
    pub series_subjects: Vec<Subject>,
    /// Subjects for the tessellation series (the bumpy sphere and the refined bunny).
    pub tessellation_subjects: Vec<Subject>,
    /// Thread counts to measure ray throughput with (e.g. `[1, 2]`).
    pub threads: Vec<usize>,
    /// Interleaved repetitions of every throughput figure (median reported).
    pub reps: usize,
    /// Interleaved repetitions of every build (median reported).
    pub build_reps: usize,
    /// Interleaved repetitions of every render (median reported); 0 renders nothing.
    pub render_reps: usize,
    /// Subjects that render the scene (on all threads); raw Embree cannot render.
    pub render_subjects: Vec<Subject>,
    /// Of those, the ones that also render on one thread.
    pub render_single_thread: Vec<Subject>,
    /// Renders are scaled down (aspect kept) to at most this many pixels, 0 for the scene's
    /// own resolution (the default: the frame a user renders); depth, spp and effects are
    /// always the scene's.
    pub render_max_pixels: usize,
    /// Camera rays per scene at most (the scene's image is scaled down to fit).
    pub max_camera_rays: usize,
    /// Camera rays per size of the scattered series.
    pub series_camera_rays: usize,
    /// Camera rays per size of the tessellation series.
    pub tessellation_camera_rays: usize,
    /// The calls measured, each of the subjects that have it ([`Mode::measured_for`]): by
    /// default all of [`Mode::ALL`]; the tessellation series measures batches only.
    pub calls: Vec<Mode>,
    /// A timed sample repeats its pass until at least this long, then divides.
    pub min_sample: Duration,
    /// Attempts per timed sample and render: one whose threads waited for a CPU more than
    /// 3% of their time (another process held one of our cores) is taken again, up to this
    /// many times in all, and the least disturbed attempt kept (1: no retries).
    pub tries: usize,
    /// Seed for the bounce directions and the procedural scenes.
    pub seed: u64,
}

impl Default for BenchOptions {
    fn default() -> Self {
        Self {
            subjects: Subject::default_set(),
            series_subjects: Subject::series_set(),
            tessellation_subjects: Subject::tessellation_set(),
            threads: vec![1, default_threads()],
            reps: 3,
            build_reps: 3,
            render_reps: 3,
            render_subjects: Subject::render_set(),
            render_single_thread: Subject::render_single_thread_set(),
            render_max_pixels: 0,
            max_camera_rays: 256 * 512,
            series_camera_rays: 256 * 256,
            tessellation_camera_rays: 256 * 256,
            calls: Mode::ALL.to_vec(),
            min_sample: Duration::from_millis(30),
            tries: 3,
            seed: 7,
        }
    }
}

impl BenchOptions {
    /// Fails unless every repetition count that must be and every thread count is at least 1,
    /// and every thread count is one the renderer accepts ([`whitted::render::check_threads`]).
    pub fn check(&self) -> Result<(), BenchError> {
        if self.reps == 0 || self.build_reps == 0 || self.tries == 0 || self.threads.contains(&0) {
            return Err(BenchError::Option(
                "reps, build reps, tries and thread counts must be at least 1".into(),
            ));
        }
        for &n in &self.threads {
            whitted::render::check_threads(n).map_err(BenchError::TooManyThreads)?;
        }
        Ok(())
    }
}
