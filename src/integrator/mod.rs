//! Whitted's recursive ray tracing, traced in batches: the effects analysis ([`effects`]),
//! the per-tile wavefront integrator ([`whitted`]), what it needs to know about the scene
//! (camera [`coverage`], emissive meshes as [`lights`], the worst case of its [`ray_tree`]),
//! the instruction set it shades with ([`isa`]) and the ray counters it reports
//! ([`counts`]).

pub mod counts;
pub mod coverage;
pub mod effects;
pub mod isa;
pub mod lights;
pub mod ray_tree;
pub mod whitted;

pub use counts::RayCounts;
pub use effects::{Decision, Effect, Effects};
pub use isa::Isa;
pub use ray_tree::{RayTree, WARN_RAYS_PER_CAMERA_RAY};
pub use whitted::{
    IntegratorError, Scratch, Settings, Tile, TileIntegrator, TileOutput, MAX_SHADOW_PACKETS,
    MAX_WAVE,
};
