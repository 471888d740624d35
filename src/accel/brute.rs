//! The reference backend: every ray against every triangle with the watertight test.
//!
//! No acceleration at all, so it is slow (O(triangles) per ray) and obviously right: the
//! ground truth that the tests hold every fast backend to.

use super::watertight::{PackedTriangle, ShearedRay, TriangleHit};
use super::{BuildStats, Geometry, Hit, Intersector, Ray, TriangleSoup};
use std::time::Instant;

/// All triangles that have area, flattened, with their mesh and primitive ids.
pub struct BruteForce {
    triangles: Vec<PackedTriangle>,
    ids: Vec<(u32, u32)>,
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
            stats,
        }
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
        let s = ShearedRay::new(ray);
        let mut best: Option<(usize, TriangleHit)> = None;
        let mut tmax = ray.tmax;
        for (i, tri) in self.triangles.iter().enumerate() {
            // Strictly closer only, so that ties keep the lowest index: deterministic.
            if let Some(h) = s.intersect_packed(tri, tmax) {
                if best.is_none() || h.t < tmax {
                    tmax = h.t;
                    best = Some((i, h));
                }
            }
        }
        best.map(|(i, h)| h.into_hit(self.triangles[i].corners(), self.ids[i]))
    }

    fn occluded(&self, ray: &Ray) -> bool {
        let s = ShearedRay::new(ray);
        self.triangles
            .iter()
            .any(|tri| s.intersect_packed(tri, s.tmax).is_some())
    }
}
