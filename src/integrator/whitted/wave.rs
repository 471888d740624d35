//! The buffers of the wavefront: the rays of a wave and the paths they continue, the shadow
//! rays a wave queues with the radiance they carry, and the next wave being built. They live
//! in a [`Scratch`] reused from tile to tile, so per-ray work allocates nothing.

use crate::integrator::RayCounts;
use crate::ray::{Hit, Ray};
use glam::Vec3;

/// What a ray of a wave carries for the pixel it will contribute to.
#[derive(Clone, Copy, Debug)]
pub(super) struct Path {
    /// Pixel index within the tile.
    pub(super) pixel: u32,
    /// Product of k_r / k_t along the path.
    pub(super) weight: f32,
    /// Identity of the path for random numbers (area-light samples): derived from the seed,
    /// the pixel and the sample, then from the parent path, so that it does not depend on
    /// threads or tiles.
    pub(super) key: u64,
}

/// Radiance that reaches its pixel if the shadow ray queued with it is not occluded.
#[derive(Clone, Copy, Debug)]
pub(super) struct PendingShadow {
    pub(super) pixel: u32,
    /// Index of the point light, or `AREA` for an area-light sample.
    pub(super) light: u32,
    pub(super) radiance: Vec3,
}

/// `PendingShadow::light` of area-light samples.
pub(super) const AREA: u32 = u32::MAX;

/// Reusable per-thread buffers for tracing tiles.
#[derive(Default)]
pub struct Scratch {
    pub(super) rays: Vec<Ray>,
    /// Paths of the rays of a wave after the first (camera rays imply theirs).
    pub(super) paths: Vec<Path>,
    /// Per camera pixel, in generation order: its tile pixel index and its first sample's
    /// global index.
    pub(super) camera_pixels: Vec<(u32, u64)>,
    pub(super) hits: Vec<Option<Hit>>,
    pub(super) next_rays: Vec<Ray>,
    pub(super) next_paths: Vec<Path>,
    pub(super) shadow_rays: Vec<Ray>,
    pub(super) shadow_pending: Vec<PendingShadow>,
    pub(super) occluded: Vec<bool>,
}

/// What shading one hit may write: its pixel's radiance, the counters, and the queues of the
/// next wave and of the wave's shadow rays.
pub(super) struct ShadeOut<'b> {
    pub(super) radiance: &'b mut [Vec3],
    pub(super) counts: &'b mut RayCounts,
    pub(super) next_rays: &'b mut Vec<Ray>,
    pub(super) next_paths: &'b mut Vec<Path>,
    pub(super) shadow_rays: &'b mut Vec<Ray>,
    pub(super) shadow_pending: &'b mut Vec<PendingShadow>,
}
