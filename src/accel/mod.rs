//! Acceleration structures behind one trait, [`Intersector`]: the only thing the renderer
//! knows about geometry.
//!
//! Backends: [`embree`] (the safe Embree wrapper), [`obvhs`] (BVH2 and CWBVH from the
//! pure-Rust `obvhs` crate, with its known defects worked around) and [`brute`] (a watertight
//! test against every triangle: slow, and the ground truth for tests). [`build`] makes any of
//! them from a list of meshes; library users can implement [`Intersector`] for their own.

pub mod brute;
pub mod embree;
pub mod obvhs;
pub mod watertight;

pub use crate::ray::{Coherence, Hit, Ray};
use glam::Vec3;
use std::time::Duration;

/// One triangle mesh as a backend sees it: positions and triangles, nothing about materials.
#[derive(Clone, Copy, Debug)]
pub struct Geometry<'a> {
    /// Shown in errors.
    pub name: &'a str,
    /// Vertex positions.
    pub positions: &'a [Vec3],
    /// Triangles as vertex indices. Hits report `prim_id` as an index into this slice.
    pub triangles: &'a [[u32; 3]],
}

/// Every triangle of a list of meshes that has area, as vertex triples with their
/// `(geometry id, primitive id)`: what a backend that keeps its own copy of the geometry
/// builds from. Triangles without area ([`watertight::is_degenerate`]) are left out: no ray
/// can hit them, and a hit on one would have no normal.
#[derive(Clone, Debug, Default)]
pub struct TriangleSoup {
    /// Vertices of each kept triangle.
    pub triangles: Vec<[Vec3; 3]>,
    /// `(geometry id, primitive id)` of each kept triangle.
    pub ids: Vec<(u32, u32)>,
    /// Triangles before leaving out the degenerate ones.
    pub total: usize,
}

impl TriangleSoup {
    /// Flattens `meshes`.
    pub fn new(meshes: &[Geometry<'_>]) -> Self {
        let mut soup = Self::default();
        for (g, m) in meshes.iter().enumerate() {
            for (p, t) in m.triangles.iter().enumerate() {
                soup.total += 1;
                let [a, b, c] = t.map(|i| m.positions[i as usize]);
                if !watertight::is_degenerate(a, b, c) {
                    soup.triangles.push([a, b, c]);
                    soup.ids.push((g as u32, p as u32));
                }
            }
        }
        soup
    }
}

/// What a backend reports about its build.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BuildStats {
    /// Wall-clock time to build the acceleration structure.
    pub build_time: Duration,
    /// Bytes the acceleration structure (and any copy of the geometry it keeps) occupies.
    pub memory_bytes: usize,
    /// Triangles over all meshes.
    pub triangles: usize,
}

/// Closest-hit and any-hit queries over an immutable scene.
///
/// Implementations must be callable from many threads at once (`&self`). Batched forms have
/// default implementations that loop over the single-ray ones; a backend overrides them when
/// it has something better (Embree's packets).
pub trait Intersector: Send + Sync {
    /// A short name, e.g. "embree" or "obvhs-cwbvh".
    fn name(&self) -> &str;

    /// Build time, memory, triangle count.
    fn stats(&self) -> BuildStats;

    /// The closest hit with `t` in `[ray.tmin, ray.tmax]`.
    fn intersect(&self, ray: &Ray) -> Option<Hit>;

    /// Whether any hit exists with `t` in `[ray.tmin, ray.tmax]`.
    fn occluded(&self, ray: &Ray) -> bool;

    /// `out[i] = self.intersect(&rays[i])`.
    ///
    /// # Panics
    /// If the slices differ in length.
    fn intersect_batch(&self, rays: &[Ray], out: &mut [Option<Hit>], coherence: Coherence) {
        let _ = coherence;
        assert_eq!(
            rays.len(),
            out.len(),
            "intersect_batch: slice lengths differ"
        );
        for (r, o) in rays.iter().zip(out) {
            *o = self.intersect(r);
        }
    }

    /// `out[i] = self.occluded(&rays[i])`.
    ///
    /// # Panics
    /// If the slices differ in length.
    fn occluded_batch(&self, rays: &[Ray], out: &mut [bool], coherence: Coherence) {
        let _ = coherence;
        assert_eq!(
            rays.len(),
            out.len(),
            "occluded_batch: slice lengths differ"
        );
        for (r, o) in rays.iter().zip(out) {
            *o = self.occluded(r);
        }
    }
}

/// Which backend to build.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Deserialize, serde::Serialize,
)]
#[serde(rename_all = "kebab-case")]
pub enum BackendKind {
    /// Intel Embree 4 through the safe wrapper.
    #[default]
    Embree,
    /// obvhs's binary BVH.
    ObvhsBvh2,
    /// obvhs's compressed wide BVH (8-wide).
    ObvhsCwbvh,
    /// Every triangle against every ray: the reference.
    Brute,
}

impl BackendKind {
    /// All backends, in the order reports list them.
    pub const ALL: [BackendKind; 4] =
        [Self::Embree, Self::ObvhsBvh2, Self::ObvhsCwbvh, Self::Brute];

    /// The name used on the command line and in scene files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Embree => "embree",
            Self::ObvhsBvh2 => "obvhs-bvh2",
            Self::ObvhsCwbvh => "obvhs-cwbvh",
            Self::Brute => "brute",
        }
    }
}

impl std::fmt::Display for BackendKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for BackendKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                let names: Vec<_> = Self::ALL.iter().map(|k| k.name()).collect();
                format!(
                    "unknown backend '{s}'; expected one of: {}",
                    names.join(", ")
                )
            })
    }
}

/// obvhs build presets (`BvhBuildParams::*_build`).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Deserialize, serde::Serialize,
)]
#[serde(rename_all = "kebab-case")]
pub enum ObvhsPreset {
    /// `fastest_build`
    Fastest,
    /// `very_fast_build`
    VeryFast,
    /// `fast_build`
    Fast,
    /// `medium_build`
    #[default]
    Medium,
    /// `slow_build`
    Slow,
    /// `very_slow_build`
    VerySlow,
}

impl ObvhsPreset {
    /// All presets, fastest build first.
    pub const ALL: [ObvhsPreset; 6] = [
        Self::Fastest,
        Self::VeryFast,
        Self::Fast,
        Self::Medium,
        Self::Slow,
        Self::VerySlow,
    ];

    /// The name used on the command line and in scene files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Fastest => "fastest",
            Self::VeryFast => "very-fast",
            Self::Fast => "fast",
            Self::Medium => "medium",
            Self::Slow => "slow",
            Self::VerySlow => "very-slow",
        }
    }
}

/// Embree's build quality, re-exported for scene files and the command line.
pub use crate::embree::BuildQuality as EmbreeQuality;

/// Options that tune a backend's build; each backend reads its own.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct BackendOptions {
    /// Embree: BVH build quality.
    pub embree_quality: EmbreeQuality,
    /// Embree: `RTC_SCENE_FLAG_ROBUST`.
    pub embree_robust: bool,
    /// obvhs: build preset.
    pub obvhs_preset: ObvhsPreset,
}

/// Errors from building an acceleration structure.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AccelError {
    /// A mesh failed validation.
    #[error(transparent)]
    Mesh(#[from] crate::mesh::MeshError),
    /// Embree failed.
    #[error(transparent)]
    Embree(#[from] crate::embree::Error),
    /// There is nothing to build.
    #[error("the scene has no triangles to build an acceleration structure over")]
    NoGeometry,
}

/// Builds the chosen backend over `meshes`. Hits report `geom_id` as the index into `meshes`
/// and `prim_id` as the index into that mesh's triangles, for every backend.
pub fn build(
    kind: BackendKind,
    options: &BackendOptions,
    meshes: &[Geometry<'_>],
) -> Result<Box<dyn Intersector>, AccelError> {
    if meshes.is_empty() {
        return Err(AccelError::NoGeometry);
    }
    for m in meshes {
        crate::mesh::validate_triangles(m.name, m.positions, m.triangles)?;
    }
    Ok(match kind {
        BackendKind::Embree => Box::new(embree::EmbreeBackend::build(options, meshes)?),
        BackendKind::ObvhsBvh2 => Box::new(obvhs::ObvhsBackend::build_bvh2(options, meshes)),
        BackendKind::ObvhsCwbvh => Box::new(obvhs::ObvhsBackend::build_cwbvh(options, meshes)),
        BackendKind::Brute => Box::new(brute::BruteForce::build(meshes)),
    })
}
