//! whitted: a Whitted-style ray tracer on Embree 4 with a pluggable intersector.
//!
//! All `unsafe` code lives in [`embree`]; the rest of the crate forbids it.
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod accel;
pub mod embree;
pub mod film;
pub mod integrator;
pub mod mesh;
mod names;
pub mod ray;
pub mod render;
mod rng;
pub mod scene;
pub mod shading;

pub use names::UnknownName;
pub use ray::{Coherence, Hit, Ray};
