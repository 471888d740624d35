//! The obvhs backends (BVH2 and CWBVH from the pure-Rust `obvhs` 0.4 crate), made correct.
//!
//! obvhs 0.4.0 has defects that a naive use inherits; each is
//! handled here and has a regression test in `tests/obvhs_defects.rs`:
//!
//! 1. `Triangle::compute_barycentric` scales u, v by the triangle's doubled area. We never
//!    call it: leaves are tested with our own watertight test ([`super::watertight`]),
//!    which returns correct barycentrics.
//! 2. The CWBVH node test clamps the entry distance to `1e-4`, losing hits closer than that.
//!    We hand obvhs a direction scaled by an exact power of two so that its largest component
//!    is `2^-40`; distances in obvhs's units are then `2^40` times larger (exactly), and only
//!    hits closer than about `1e-16 · |dir|` could be lost.
//! 3. `ray::safe_inverse` turns a zero direction component into `±1/f32::EPSILON` (8.4e6),
//!    too small to exclude or include a slab correctly, and the slab tests are not
//!    conservative for rays that run inside a box face. We compute the inverse ourselves
//!    (finite, ±2^100 for zero components, with the sign the CWBVH octant test expects) and
//!    pad every primitive's box by `2^-20` of the scene's coordinate magnitude, so rays on a
//!    box face, or grazing it within rounding error, still enter it.
//! 4. Leaf ids passed to the traversal closure are BVH slots, not triangle numbers; we store
//!    the triangles in slot order so the closure reads them directly.
//!
//! Triangles without area are left out of the BVH ([`super::watertight::is_degenerate`]):
//! no ray can hit them, and the watertight test would report hits with a zero normal.

use super::watertight::{PackedTriangle, ShearedRay, TriangleHit};
use super::{BuildStats, Geometry, Hit, Intersector, ObvhsPreset, Ray, TriangleSoup};
use crate::mesh::filter::Filters;
use glam::{Vec3, Vec3A};
use obvhs::aabb::Aabb;
use obvhs::bvh2::reinsertion::ReinsertionOptimizer;
use obvhs::bvh2::Bvh2;
use obvhs::cwbvh::CwBvh;
use obvhs::ray::{Ray as ORay, RayHit};
use obvhs::BvhBuildParams;
use std::time::{Duration, Instant};

/// Which obvhs structure.
enum Tree {
    Bvh2(Bvh2),
    Cwbvh(CwBvh),
    /// Every triangle was degenerate: nothing can be hit (obvhs needs one primitive).
    Empty,
}

/// An obvhs BVH2 or CWBVH behind the [`Intersector`] trait.
pub struct ObvhsBackend {
    tree: Tree,
    /// Triangles by BVH slot (a triangle split by spatial splits appears more than once),
    /// packed for the leaf test.
    slot_tris: Vec<PackedTriangle>,
    /// `(geometry id, primitive id)` by BVH slot.
    slot_ids: Vec<(u32, u32)>,
    /// The meshes' hit filters, applied in the leaf test; empty when none has one.
    filters: Filters,
    stats: BuildStats,
    name: &'static str,
}

fn params(p: ObvhsPreset) -> BvhBuildParams {
    match p {
        ObvhsPreset::Fastest => BvhBuildParams::fastest_build(),
        ObvhsPreset::VeryFast => BvhBuildParams::very_fast_build(),
        ObvhsPreset::Fast => BvhBuildParams::fast_build(),
        ObvhsPreset::Medium => BvhBuildParams::medium_build(),
        ObvhsPreset::Slow => BvhBuildParams::slow_build(),
        ObvhsPreset::VerySlow => BvhBuildParams::very_slow_build(),
    }
}

/// The largest direction component obvhs sees (see defect 2 in the module docs).
const DIR_EXPONENT: i32 = -40;
/// Stand-in for 1/0 in slab tests: finite, so `0 · inv` is 0, not NaN; large enough that a
/// slab containing the origin spans every distance obvhs can see.
const INV_LIMIT: f32 = 1.2676506e30; // 2^100

/// `1 / d` per lane, or ±[`INV_LIMIT`] where that is infinite or larger (zero and subnormal
/// components), with the sign of `d`.
#[inline]
fn inverse(d: Vec3A) -> Vec3A {
    let inv = Vec3A::ONE / d;
    // Also for -0.0: CWBVH picks slab sides with `direction < 0.0`, which is false for -0.0.
    let limit = Vec3A::select(
        d.cmplt(Vec3A::ZERO),
        Vec3A::splat(-INV_LIMIT),
        Vec3A::splat(INV_LIMIT),
    );
    // Infinities and NaN fail the comparison too.
    Vec3A::select(inv.abs().cmple(Vec3A::splat(INV_LIMIT)), inv, limit)
}

/// A ray as obvhs sees it, with the exact power of two `k` such that `t = k · t_obvhs`.
struct Scaled {
    ray: ORay,
    k: f32,
    /// `1 / k`, also exact: dividing by `k` and multiplying by it give the same bits.
    inv_k: f32,
}

#[inline]
fn to_obvhs(r: &Ray) -> Scaled {
    let m = r.dir.abs().max_element();
    // k = 2^(DIR_EXPONENT - exponent(m)), exact; for m = 0 or non-finite, 1.
    let k = if m.is_normal() {
        let e = ((m.to_bits() >> 23) & 0xff) as i32 - 127;
        f32::from_bits(((DIR_EXPONENT - e + 127).clamp(1, 254) as u32) << 23)
    } else {
        1.0
    };
    let inv_k = 1.0 / k;
    let d = Vec3A::from(r.dir * k);
    Scaled {
        ray: ORay {
            origin: Vec3A::from(r.origin),
            direction: d,
            inv_direction: inverse(d),
            tmin: r.tmin * inv_k,
            tmax: r.tmax * inv_k,
        },
        k,
        inv_k,
    }
}

/// obvhs's BVH2 over `tris` as its PLOC builder and reinsertion optimiser make it for
/// `config`, with every box padded against defect 3.
fn padded_bvh2(
    tris: &[[Vec3; 3]],
    config: &BvhBuildParams,
    reinsertion: &mut ReinsertionOptimizer,
) -> Bvh2 {
    let otris: Vec<obvhs::triangle::Triangle> = tris
        .iter()
        .map(|[a, b, c]| obvhs::triangle::Triangle {
            v0: (*a).into(),
            v1: (*b).into(),
            v2: (*c).into(),
        })
        .collect();
    let mut aabbs: Vec<Aabb> = otris.iter().map(|t| t.aabb()).collect();
    let mut indices: Vec<u32> = (0..otris.len() as u32).collect();
    if config.pre_split {
        let (mut largest, mut avg) = (0.0f32, 0.0f32);
        for a in &aabbs {
            let h = a.half_area();
            largest = largest.max(h);
            avg += h;
        }
        avg /= aabbs.len() as f32;
        obvhs::splits::split_aabbs_preset(&mut aabbs, &mut indices, &otris, avg, largest);
    }
    // Defect 3: pad boxes by 2^-20 of the coordinate magnitude (about 8 ulps).
    let magnitude = aabbs.iter().fold(0.0f32, |m, a| {
        m.max(a.min.abs().max_element())
            .max(a.max.abs().max_element())
    });
    let pad = Vec3A::splat(magnitude * f32::powi(2.0, -20) + f32::MIN_POSITIVE);
    for a in &mut aabbs {
        a.min -= pad;
        a.max += pad;
    }
    let mut bvh2 = obvhs::ploc::PlocBuilder::with_capacity(aabbs.len()).build(
        config.ploc_search_distance,
        &aabbs,
        indices,
        config.sort_precision,
        config.search_depth_threshold,
    );
    bvh2.uses_spatial_splits = config.pre_split;
    reinsertion.run(&mut bvh2, config.reinsertion_batch_ratio, None);
    bvh2
}

/// The tree to traverse, made from `bvh2` (the CWBVH when `wide`, else the BVH2 with its
/// leaves collapsed and reinserted once more), with its primitive slots and node bytes.
fn finish_tree(
    mut bvh2: Bvh2,
    config: &BvhBuildParams,
    wide: bool,
    reinsertion: &mut ReinsertionOptimizer,
) -> (Tree, Vec<u32>, usize) {
    if wide {
        let cw = obvhs::cwbvh::bvh2_to_cwbvh::bvh2_to_cwbvh(
            &bvh2,
            config.max_prims_per_leaf.clamp(1, 3),
            true,
            false,
        );
        let slots = cw.primitive_indices.clone();
        let bytes = cw.nodes.len() * std::mem::size_of::<obvhs::cwbvh::node::CwBvhNode>();
        (Tree::Cwbvh(cw), slots, bytes)
    } else {
        obvhs::bvh2::leaf_collapser::collapse(
            &mut bvh2,
            config.max_prims_per_leaf.clamp(1, 255),
            config.collapse_traversal_cost,
        );
        reinsertion.run(
            &mut bvh2,
            config.reinsertion_batch_ratio
                * config.post_collapse_reinsertion_batch_ratio_multiplier,
            None,
        );
        let slots = bvh2.primitive_indices.clone();
        let bytes = bvh2.nodes.len() * std::mem::size_of::<obvhs::bvh2::node::Bvh2Node>();
        (Tree::Bvh2(bvh2), slots, bytes)
    }
}

impl ObvhsBackend {
    /// Builds an obvhs BVH2 with `preset`.
    pub fn build_bvh2(preset: ObvhsPreset, meshes: &[Geometry<'_>]) -> Self {
        Self::build(preset, meshes, false)
    }

    /// Builds an obvhs CWBVH with `preset`.
    pub fn build_cwbvh(preset: ObvhsPreset, meshes: &[Geometry<'_>]) -> Self {
        Self::build(preset, meshes, true)
    }

    fn build(preset: ObvhsPreset, meshes: &[Geometry<'_>], wide: bool) -> Self {
        let start = Instant::now();
        let config = params(preset);
        let TriangleSoup {
            triangles: tris,
            ids,
            total: count,
        } = TriangleSoup::new(meshes);
        let name = if wide { "obvhs-cwbvh" } else { "obvhs-bvh2" };
        if tris.is_empty() {
            return Self {
                tree: Tree::Empty,
                slot_tris: Vec::new(),
                slot_ids: Vec::new(),
                filters: Filters::default(),
                stats: BuildStats {
                    build_time: start.elapsed(),
                    memory_bytes: 0,
                    triangles: count,
                },
                name,
            };
        }
        // One optimiser for both reinsertion passes: it keeps its buffers.
        let mut reinsertion = ReinsertionOptimizer::default();
        let bvh2 = padded_bvh2(&tris, &config, &mut reinsertion);
        let (tree, slots, node_bytes) = finish_tree(bvh2, &config, wide, &mut reinsertion);
        let slot_tris: Vec<PackedTriangle> = slots
            .iter()
            .map(|&i| PackedTriangle::new(tris[i as usize]))
            .collect();
        let slot_ids: Vec<(u32, u32)> = slots.iter().map(|&i| ids[i as usize]).collect();
        let memory_bytes =
            node_bytes + slots.len() * (4 + std::mem::size_of::<PackedTriangle>() + 8);
        let build_time: Duration = start.elapsed();
        Self {
            tree,
            slot_tris,
            slot_ids,
            filters: Filters::of(meshes),
            stats: BuildStats {
                build_time,
                memory_bytes,
                triangles: count,
            },
            name,
        }
    }

    fn hit(&self, slot: usize, h: TriangleHit) -> Hit {
        h.into_hit(self.slot_tris[slot].corners(), self.slot_ids[slot])
    }

    /// Whether the candidate `h` on BVH slot `slot` passes its mesh's filter.
    #[inline]
    fn accepted(&self, slot: usize, h: &TriangleHit) -> bool {
        let (g, p) = self.slot_ids[slot];
        self.filters.accept(g, p, h.u, h.v)
    }

    /// The closest hit; a candidate the hit filters reject (only looked at when
    /// `FILTERED`) does not shorten the ray, so traversal goes on past it.
    #[inline]
    fn closest<const FILTERED: bool>(&self, ray: &Ray) -> Option<Hit> {
        let s = ShearedRay::new(ray);
        let Scaled {
            ray: oray,
            k,
            inv_k,
        } = to_obvhs(ray);
        // The leaf test never returns an infinite t, so infinity stands for "no hit yet".
        let mut best = (
            usize::MAX,
            TriangleHit {
                t: f32::INFINITY,
                u: 0.0,
                v: 0.0,
            },
        );
        let mut closure = |tr: &ORay, slot: usize| -> f32 {
            // tr.tmax is the closest hit so far in obvhs units; k·tmax is exact.
            match s.intersect_packed(&self.slot_tris[slot], (tr.tmax * k).min(ray.tmax)) {
                Some(h) if h.t < best.1.t && (!FILTERED || self.accepted(slot, &h)) => {
                    best = (slot, h);
                    h.t * inv_k
                }
                _ => f32::INFINITY,
            }
        };
        let mut rh = RayHit::none();
        match &self.tree {
            Tree::Bvh2(b) => b.ray_traverse(oray, &mut rh, &mut closure),
            Tree::Cwbvh(b) => b.ray_traverse(oray, &mut rh, &mut closure),
            Tree::Empty => false,
        };
        let (slot, h) = best;
        (slot != usize::MAX).then(|| self.hit(slot, h))
    }

    /// Whether any hit (that the filters accept, when `FILTERED`) exists.
    #[inline]
    fn any_hit<const FILTERED: bool>(&self, ray: &Ray) -> bool {
        let s = ShearedRay::new(ray);
        let oray = to_obvhs(ray).ray;
        let closure = |_: &ORay, slot: usize| -> f32 {
            match s.intersect_packed(&self.slot_tris[slot], s.tmax) {
                Some(h) if !FILTERED || self.accepted(slot, &h) => f32::NEG_INFINITY,
                _ => f32::INFINITY,
            }
        };
        let missed = match &self.tree {
            Tree::Bvh2(b) => b.ray_traverse_miss(oray, closure),
            Tree::Cwbvh(b) => b.ray_traverse_miss(oray, closure),
            Tree::Empty => true,
        };
        !missed
    }
}

impl Intersector for ObvhsBackend {
    fn name(&self) -> &str {
        self.name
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
        if self.filters.is_empty() {
            self.any_hit::<false>(ray)
        } else {
            self.any_hit::<true>(ray)
        }
    }

    fn filter_failures(&self) -> Vec<crate::mesh::FilterFailure> {
        self.filters.failures()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scaled_direction_is_exact_and_small() {
        let r = Ray::new(Vec3::new(1.0, 2.0, 3.0), Vec3::new(0.3, -5.0, 0.0));
        let Scaled { ray: o, k, inv_k } = to_obvhs(&r);
        assert_eq!(k * inv_k, 1.0);
        assert_eq!(
            o.direction.abs().max_element().log2().floor(),
            DIR_EXPONENT as f32
        );
        assert_eq!(
            Vec3::from(o.direction) / k,
            r.dir,
            "a power-of-two scale is exact"
        );
        assert_eq!(o.inv_direction.z, INV_LIMIT);
        assert_eq!(
            inverse(Vec3A::new(-0.0, -1e-45, 0.25)),
            Vec3A::new(INV_LIMIT, -INV_LIMIT, 4.0)
        );
    }
}
