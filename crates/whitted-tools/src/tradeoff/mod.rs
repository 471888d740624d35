//! What accuracy costs in time: a reference render per scene ([`mod@reference`]), error metrics
//! ([`metrics`]), the knobs that trade accuracy for time ([`knob`]) and the settings planned
//! from them ([`mod@plan`]), the sweep that measures them ([`sweep`]) and the report it writes
//! ([`report`]). `whitted tradeoff` drives it.

pub mod knob;
pub mod metrics;
pub mod plan;
pub mod reference;
pub mod report;
pub mod sweep;

use std::path::PathBuf;

/// Errors of a sweep.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TradeoffError {
    /// The scene is not valid at the sweep's settings.
    #[error(transparent)]
    Scene(#[from] whitted::scene::SceneError),
    /// A backend could not be built.
    #[error(transparent)]
    Accel(#[from] whitted::accel::AccelError),
    /// Rendering failed.
    #[error(transparent)]
    Render(#[from] whitted::render::RenderError),
    /// An image could not be written.
    #[error(transparent)]
    Output(#[from] whitted::film::OutputError),
    /// A file or folder could not be written.
    #[error("cannot write '{}': {reason}", path.display())]
    Io {
        /// Which.
        path: PathBuf,
        /// Why.
        reason: String,
    },
}
