//! Hard cases stay numerically stable: one module per case, each run on every
//! backend (Embree with and without `RTC_SCENE_FLAG_ROBUST`, obvhs BVH2 and CWBVH, brute
//! force) and, where coordinates matter, at magnitudes 1e0, 1e2, 1e4 and 1e6 (scaled), and
//! translated by 1e0 … 1e6 (`translation`, `self_intersection`) or 1e0 … 1e5 (every other
//! family: unit-size scenes moved that far, where f32 values are 0.008 apart).
//!
//! Cases and modules: 1 `self_intersection`, 2 `light_leaks`, 3 `grazing`, 4 `degenerate`,
//! 5 `extreme`, 6 `refraction`, 7 `axis_parallel`, 8 `camera`, 9 `shading_normals`,
//! 10 `slivers`, 11 `translation`; shared helpers in `support` (and `tests/common`). Every
//! module's docs say what goes wrong in a naive ray tracer and what its tests assert.
//! The measured failure counts are printed as `[stability] ...` lines
//! (`cargo test --release --test stability -- --nocapture --test-threads=1`) and tabulated in
//! `docs/stability.md`.

#[path = "../common/mod.rs"]
mod common;
mod support;

mod axis_parallel;
mod camera;
mod degenerate;
mod extreme;
mod grazing;
mod light_leaks;
mod refraction;
mod self_intersection;
mod shading_normals;
mod slivers;
mod translation;
