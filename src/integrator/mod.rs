//! Whitted's recursive ray tracing, traced in batches: the effects analysis ([`effects`]),
//! the per-tile wavefront integrator ([`whitted`]), what it needs to know about the scene
//! (camera [`coverage`], emissive meshes as [`lights`]), the instruction set it shades with
//! ([`isa`]) and the ray counters it reports ([`counts`]).

pub mod counts;
pub mod coverage;
pub mod effects;
pub mod isa;
pub mod lights;
pub mod whitted;

pub use counts::RayCounts;
pub use effects::{Decision, Effect, Effects};
pub use isa::Isa;
pub use whitted::{IntegratorError, Scratch, Settings, Tile, TileIntegrator, TileOutput};
