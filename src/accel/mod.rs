//! Acceleration structures behind one trait, [`Intersector`]: the only thing the renderer
//! knows about geometry.
//!
//! Backends: [`embree`] (the safe Embree wrapper), [`obvhs`] (BVH2 and CWBVH from the
//! pure-Rust `obvhs` crate, with its known defects worked around) and [`brute`] (a watertight
//! test against every triangle: slow, and the ground truth for tests). [`build`] makes any of
//! them from a list of meshes; library users can implement [`Intersector`] for their own.

mod backend;
pub mod brute;
pub mod embree;
pub mod obvhs;
pub mod watertight;

pub use crate::mesh::Geometry;
pub use crate::ray::{lane_masks, Coherence, Hit, HitPacket, LaneMask, Ray, RayPacket, LANES};
pub use backend::{Backend, BackendKind, EmbreeOptions, EmbreeQuality, ObvhsPreset};
use glam::Vec3;
use std::time::Duration;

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

    /// The hit filters (alpha cut-outs) that panicked during the queries so far, one entry
    /// per mesh: a filter's panic is caught where it happens (inside Embree it cannot be
    /// reported), the hit is kept, and the caller learns of it here after the queries.
    fn filter_failures(&self) -> Vec<crate::mesh::FilterFailure> {
        Vec::new()
    }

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

    /// Closest hits of `n` rays held in packets: ray `i` is lane `i % LANES` of
    /// `rays[i / LANES]`, its hit goes to the same lane of `hits`. Lanes at or past `n` are
    /// not traced and their hits are left unspecified. This is the form the integrator
    /// traces its waves in; the default goes through [`Intersector::intersect`] per lane.
    ///
    /// # Panics
    /// If `rays` or `hits` holds fewer than `n.div_ceil(LANES)` packets.
    fn intersect_packets(
        &self,
        rays: &[RayPacket],
        n: usize,
        hits: &mut [HitPacket],
        coherence: Coherence,
    ) {
        let _ = coherence;
        let packets = crate::ray::packets_for(n);
        assert!(
            rays.len() >= packets && hits.len() >= packets,
            "intersect_packets: {n} rays need {packets} packets, got {} rays and {} hits",
            rays.len(),
            hits.len()
        );
        for (k, (r, h)) in rays.iter().zip(hits.iter_mut()).take(packets).enumerate() {
            for i in 0..crate::ray::lanes_in(k, n) {
                h.set(i, self.intersect(&r.get(i)));
            }
        }
    }

    /// Occlusion of the rays held in packets: lane `i` of `rays[k]` holds a ray when bit `i`
    /// of `active[k]` is set, and bit `i` of `occluded[k]` is then set when something blocks
    /// it. Other bits are zero, and other lanes are not traced (their contents do not
    /// matter). Packets need not be full, so that each can hold the shadow rays of 16
    /// neighbouring surface points towards one light, some of which need none. For `n` rays
    /// one after another, `active` is [`crate::ray::lane_masks`]`(n)`. The default goes
    /// through [`Intersector::occluded`] per lane.
    ///
    /// # Panics
    /// If `rays` or `occluded` holds fewer packets than `active`.
    fn occluded_packets(
        &self,
        rays: &[RayPacket],
        active: &[LaneMask],
        occluded: &mut [LaneMask],
        coherence: Coherence,
    ) {
        let _ = coherence;
        let packets = active.len();
        assert!(
            rays.len() >= packets && occluded.len() >= packets,
            "occluded_packets: {packets} packets of rays, got {} ray packets and {} masks",
            rays.len(),
            occluded.len()
        );
        for ((r, o), &a) in rays.iter().zip(occluded.iter_mut()).zip(active) {
            let mut mask: LaneMask = 0;
            for i in 0..crate::ray::LANES {
                if a & (1 << i) != 0 && self.occluded(&r.get(i)) {
                    mask |= 1 << i;
                }
            }
            *o = mask;
        }
    }
}

/// Errors from building an acceleration structure.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AccelError {
    /// A mesh failed validation (for every backend, Embree included); nothing was built.
    #[error(transparent)]
    Mesh(#[from] crate::mesh::MeshError),
    /// Embree failed (never with a mesh error: those arrive as [`AccelError::Mesh`]).
    #[error(transparent)]
    Embree(crate::embree::Error),
    /// There is nothing to build.
    #[error("the scene has no triangles to build an acceleration structure over")]
    NoGeometry,
}

impl From<crate::embree::Error> for AccelError {
    fn from(e: crate::embree::Error) -> Self {
        match e {
            crate::embree::Error::InvalidMesh(m) => Self::Mesh(m),
            other => Self::Embree(other),
        }
    }
}

/// Builds the chosen backend over `meshes`. Hits report `geom_id` as the index into `meshes`
/// and `prim_id` as the index into that mesh's triangles, for every backend.
///
/// Every mesh is validated first ([`crate::mesh::validate_triangles`]): by the Embree wrapper
/// as it attaches each mesh (it must, to be safe on its own), here for the other backends.
pub fn build(
    backend: Backend,
    meshes: &[Geometry<'_>],
) -> Result<Box<dyn Intersector>, AccelError> {
    if meshes.is_empty() {
        return Err(AccelError::NoGeometry);
    }
    if backend.kind != BackendKind::Embree {
        for m in meshes {
            crate::mesh::validate_triangles(m.name, m.positions, m.triangles)?;
        }
    }
    let preset = backend.obvhs_preset;
    Ok(match backend.kind {
        BackendKind::Embree => Box::new(embree::EmbreeBackend::build(backend.embree, meshes)?),
        BackendKind::ObvhsBvh2 => Box::new(obvhs::ObvhsBackend::build_bvh2(preset, meshes)),
        BackendKind::ObvhsCwbvh => Box::new(obvhs::ObvhsBackend::build_cwbvh(preset, meshes)),
        BackendKind::Brute => Box::new(brute::BruteForce::build(meshes)),
    })
}
