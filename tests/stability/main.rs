//! Issue 6, "Hard cases stay numerically stable": one module per case, each run on every
//! backend (Embree with and without `RTC_SCENE_FLAG_ROBUST`, obvhs BVH2 and CWBVH, brute
//! force) and, where coordinates matter, at magnitudes 1e0, 1e2, 1e4 and 1e6.
//!
//! Every module's docs say what goes wrong in a naive ray tracer and what its tests assert.
//! The measured failure counts are printed as `[stability] ...` lines
//! (`cargo test --release --test stability -- --nocapture`) and tabulated in
//! `docs/stability.md`.

#[path = "../common/mod.rs"]
mod common;
mod support;

mod self_intersection;
mod light_leaks;
mod grazing;
mod degenerate;
mod extreme;
mod refraction;
mod axis_parallel;
mod camera;
mod shading_normals;
