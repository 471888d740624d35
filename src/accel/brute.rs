//! The reference backend: every ray against every triangle with the watertight test.
//!
//! No acceleration at all, so it is slow (O(triangles) per ray) and obviously right: the
//! ground truth that the tests hold every fast backend to.

use super::watertight::{PackedTriangle, ShearedRay, TriangleHit};
use super::{BuildStats, Geometry, Hit, Intersector, Ray, TriangleSoup};
use crate::mesh::filter::Filters;
use std::time::Instant;

/// All triangles that have area, flattened, with their mesh and primitive ids.
pub struct BruteForce {
    triangles: Vec<PackedTriangle>,
    ids: Vec<(u32, u32)>,
    /// The meshes' hit filters; empty when none has one.
    filters: Filters,
    stats: BuildStats,
}

impl BruteForce {
    /// Copies the triangles of `meshes` (already validated by [`super::build`]), leaving out
    /// those without area ([`super::watertight::is_degenerate`]): no ray can hit them, and the watertight test
    /// would report hits with a zero normal on them.
    pub fn build(meshes: &[Geometry<'_>]) -> Self {
        let start = Instant::now();
        let TriangleSoup {
            triangles,
            ids,
            total: count,
        } = TriangleSoup::new(meshes);
        let triangles: Vec<PackedTriangle> =
            triangles.into_iter().map(PackedTriangle::new).collect();
        let memory_bytes = triangles.len() * std::mem::size_of::<PackedTriangle>() + ids.len() * 8;
        let stats = BuildStats {
            build_time: start.elapsed(),
            memory_bytes,
            triangles: count,
        };
        Self {
            triangles,
            ids,
            filters: Filters::of(meshes),
            stats,
        }
    }

    /// The closest hit, with the hit filters applied when `FILTERED`.
    #[inline]
    fn closest<const FILTERED: bool>(&self, ray: &Ray) -> Option<Hit> {
        let s = ShearedRay::new(ray);
        let mut best: Option<(usize, TriangleHit)> = None;
        let mut tmax = ray.tmax;
        for (i, tri) in self.triangles.iter().enumerate() {
            // Strictly closer only, so that ties keep the lowest index: deterministic.
            if let Some(h) = s.intersect_packed(tri, tmax) {
                if FILTERED {
                    let (g, p) = self.ids[i];
                    if !self.filters.accept(g, p, h.u, h.v) {
                        continue;
                    }
                }
                if best.is_none() || h.t < tmax {
                    tmax = h.t;
                    best = Some((i, h));
                }
            }
        }
        best.map(|(i, h)| h.into_hit(self.triangles[i].corners(), self.ids[i]))
    }
}

impl Intersector for BruteForce {
    fn name(&self) -> &str {
        "brute"
    }

    fn stats(&self) -> BuildStats {
        self.stats.clone()
    }

    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        if self.filters.is_empty() {
            self.closest::<false>(ray)
        } else {
            self.closest::<true>(ray)
        }
    }

    fn occluded(&self, ray: &Ray) -> bool {
        let s = ShearedRay::new(ray);
        if self.filters.is_empty() {
            return self
                .triangles
                .iter()
                .any(|tri| s.intersect_packed(tri, s.tmax).is_some());
        }
        self.triangles.iter().zip(&self.ids).any(|(tri, &(g, p))| {
            s.intersect_packed(tri, s.tmax)
                .is_some_and(|h| self.filters.accept(g, p, h.u, h.v))
        })
    }

    fn filter_failures(&self) -> Vec<crate::mesh::FilterFailure> {
        self.filters.failures()
    }
}
