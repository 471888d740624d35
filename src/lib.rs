//! whitted: a Whitted-style ray tracer on Embree 4 with a pluggable intersector.
//!
//! A scene (camera, point lights, Phong materials, triangle meshes, render settings) is loaded
//! or built as plain data ([`scene`]), an acceleration structure is built over its meshes by
//! one of the backends behind [`accel::Intersector`] ([`accel::build`] with an
//! [`accel::Backend`]), and [`render::render`] traces it tile by tile with the Whitted
//! integrator into a [`film::Film`]:
//!
//! ```no_run
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let scene = whitted::scene::load(std::path::Path::new("scenes/cornell_box.toml"))?.scene;
//! let accel = whitted::accel::build(scene.render.backend, &scene.geometries())?;
//! let out = whitted::render::render(&scene, accel.as_ref(), &Default::default())?;
//! out.film.write("cornell.png".as_ref(), scene.render.exposure)?;
//! # Ok(()) }
//! ```
//!
//! # The layers
//!
//! Each module uses only the modules of the layers below it (`tests/layers.rs` checks every
//! import), so data flows one way: the scene knows nothing of rendering, a backend nothing of
//! materials, the integrator sees only the scene and the [`accel::Intersector`] trait.
//!
//! | layer | module | owns |
//! |---|---|---|
//! | 0 | [`ray`] | [`Ray`], [`Hit`], their 16-lane packets and the shadow-ray convention every intersector speaks |
//! | 0 | `rng`, `names` (private) | the deterministic random numbers; option names written once |
//! | 1 | [`mesh`] | triangle meshes as backends see them ([`mesh::Geometry`]), their validation, generated meshes |
//! | 1 | `lanes` (private) | the 16-lane vector types the wavefront shades in |
//! | 2 | [`embree`] | the safe Embree 4 wrapper, the only `unsafe` code: device, scene builder, committed scene |
//! | 3 | [`accel`] | [`accel::Intersector`], the backend configuration, the backends (Embree, obvhs BVH2 and CWBVH, brute force) |
//! | 4 | [`scene`] | the scene model, scene files (TOML, OBJ/MTL), camera, validation, the built-in scene |
//! | 5 | [`shading`] | the Phong and Blinn-Phong terms, attenuation, reflect / refract, the robust ray offset |
//! | 6 | [`integrator`] | the effects analysis, the wavefront Whitted integrator, area lights, ray counts |
//! | 7 | [`film`] | the image: linear RGB and its layers, PNG / EXR output, parts of frames and their merge |
//! | 8 | [`render`] | tiles in parallel, cancellation and progress, assembly into the film, parts, the frame's fingerprint |
//!
//! Above the library, in their own crates of the workspace: `whitted-tools` (the backend
//! benchmark, the accuracy-against-time study, the fuzzing entry points) and `whitted-cli` (the
//! `whitted` command). The raw-Embree query loops the benchmark measures the wrapper against
//! are [`embree`]'s `raw` module behind the `raw-embree` feature; the `clap` feature derives
//! `clap::ValueEnum` for the option enums the command line takes.
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod accel;
pub mod embree;
pub mod film;
pub mod integrator;
mod lanes;
pub mod mesh;
mod names;
pub mod ray;
pub mod render;
mod rng;
pub mod scene;
pub mod shading;

pub use names::UnknownName;
pub use ray::{Coherence, Hit, HitPacket, LaneMask, Ray, RayPacket, LANES};
