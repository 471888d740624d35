//! The Embree backend: one Embree geometry per mesh in a committed scene, queried through the
//! safe wrapper, with batches going through Embree's widest native packets and ray packets
//! through 16-wide ones.
//!
//! Slivers: Embree's default (non-robust) triangle test builds the normal and the edge
//! functions from the two edges at the triangle's first vertex. When the angle there is tiny
//! (the tip of a needle) those edges are nearly parallel and their cross product cancels: a
//! needle 1e6 long and 2 wide listed tip first loses 1001 of 2439 interior pixel centres,
//! and listed in either other order none (tests/stability/slivers.rs). So the backend hands
//! Embree each such triangle rotated (the same winding) so that its first vertex is the
//! corner whose angle is closest to a right angle, and maps the barycentrics of its hits
//! back to the scene's vertex order. Triangles whose first angle is not small are left as
//! they are, and a scene with no such triangle pays nothing at query time; with the robust
//! flag nothing is rotated (its test does not cancel there). The price: a needle's first
//! vertex is then a corner of its short edge, so one of its long edges is the edge Embree's
//! test derives from the other two, and rays aimed exactly at a long edge two needles share
//! miss both a little more often (79 of 250 against 39, tests/stability/degenerate.rs).

use super::{
    AccelError, BuildStats, Coherence, EmbreeOptions, Geometry, Hit, HitPacket, Intersector,
    LaneMask, Ray, RayPacket,
};
use crate::embree::{CommittedScene, Device, SceneBuilder, SceneFlags};
use glam::Vec3;

/// An Embree scene behind the [`Intersector`] trait.
pub struct EmbreeBackend {
    scene: CommittedScene,
    name: String,
    /// Per mesh, the rotation of each triangle given to Embree (0, 1 or 2 places), or
    /// `None` when none of its triangles is rotated; empty when no mesh has one, so that
    /// queries skip the mapping with one test.
    rotations: Vec<Option<std::sync::Arc<Vec<u8>>>>,
}

/// A mesh's hit filter behind the rotation of its triangles: it gets the scene-order
/// barycentrics, as on every other backend.
struct Unrotated {
    inner: std::sync::Arc<dyn crate::mesh::HitFilter>,
    rotations: std::sync::Arc<Vec<u8>>,
}

impl crate::mesh::HitFilter for Unrotated {
    #[inline]
    fn accept(&self, prim_id: u32, u: f32, v: f32) -> bool {
        let k = self.rotations.get(prim_id as usize).copied().unwrap_or(0);
        let (u, v) = unrotate(k, u, v);
        self.inner.accept(prim_id, u, v)
    }
}

/// A first-vertex angle whose sine is below this is rotated away from: the cross product of
/// the edges there loses about `log2(1 / sin)` bits, at most 6 bits (a factor of 64) left
/// as they are.
const THIN_CORNER: f32 = 1.0 / 64.0;

/// The sine of the angle at `a` between the edges to `b` and to `c` (0 when degenerate).
fn corner_sine(a: Vec3, b: Vec3, c: Vec3) -> f32 {
    let (e1, e2) = ((b - a).as_dvec3(), (c - a).as_dvec3());
    let s = e1.cross(e2).length() / (e1.length() * e2.length());
    if s.is_finite() {
        s as f32
    } else {
        0.0
    }
}

/// How many places to rotate `t` (to `[t[k], t[k+1], t[k+2]]`, the same winding) so that
/// its first vertex has the corner closest to a right angle, when its first corner is thin;
/// 0 otherwise.
fn rotation(positions: &[Vec3], t: [u32; 3]) -> u8 {
    // Out-of-range indices are the wrapper's to refuse, with its message.
    let (Some(&a), Some(&b), Some(&c)) = (
        positions.get(t[0] as usize),
        positions.get(t[1] as usize),
        positions.get(t[2] as usize),
    ) else {
        return 0;
    };
    let first = corner_sine(a, b, c);
    if first >= THIN_CORNER {
        return 0;
    }
    let sines = [first, corner_sine(b, c, a), corner_sine(c, a, b)];
    let best = (0..3).fold(0, |k, i| if sines[i] > sines[k] { i } else { k });
    best as u8
}

/// The triangles of one mesh as Embree gets them, with their rotations, when any is rotated.
fn rotated_triangles(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
) -> Option<(Vec<[u32; 3]>, Vec<u8>)> {
    let rot: Vec<u8> = triangles.iter().map(|&t| rotation(positions, t)).collect();
    if rot.iter().all(|&r| r == 0) {
        return None;
    }
    let tris = triangles
        .iter()
        .zip(&rot)
        .map(|(&t, &k)| {
            let k = k as usize;
            [t[k], t[(k + 1) % 3], t[(k + 2) % 3]]
        })
        .collect();
    Some((tris, rot))
}

/// The scene-order barycentrics `(u, v)` of a hit at `(u', v')` on a triangle rotated `k`
/// places (Embree saw the vertices `t[k], t[k+1], t[k+2]`).
#[inline]
fn unrotate(k: u8, u: f32, v: f32) -> (f32, f32) {
    match k {
        1 => (1.0 - u - v, u),
        2 => (v, 1.0 - u - v),
        _ => (u, v),
    }
}

impl EmbreeBackend {
    /// Builds a scene on a new device with the given quality and robust flag.
    pub fn build(options: EmbreeOptions, meshes: &[Geometry<'_>]) -> Result<Self, AccelError> {
        Self::build_on(&Device::new()?, options, meshes)
    }

    /// Builds a scene on an existing device.
    pub fn build_on(
        device: &Device,
        options: EmbreeOptions,
        meshes: &[Geometry<'_>],
    ) -> Result<Self, AccelError> {
        let mut b = SceneBuilder::new(device)?;
        let mut rotations = Vec::with_capacity(meshes.len());
        for m in meshes {
            // The robust test is Plücker's, accurate at a needle's tip: nothing to rotate.
            let id = match (!options.robust)
                .then(|| rotated_triangles(m.positions, m.triangles))
                .flatten()
            {
                Some((tris, rot)) => {
                    let id = b.attach_triangle_mesh(m.name, m.positions, &tris)?;
                    let rot = std::sync::Arc::new(rot);
                    if let Some(f) = &m.filter {
                        // The filter sees Embree's barycentrics: map them back first.
                        let unrotated = Unrotated {
                            inner: f.clone(),
                            rotations: rot.clone(),
                        };
                        b.set_hit_filter(id, m.name, std::sync::Arc::new(unrotated))?;
                    }
                    rotations.push(Some(rot));
                    id
                }
                None => {
                    let id = b.attach_triangle_mesh(m.name, m.positions, m.triangles)?;
                    if let Some(f) = &m.filter {
                        b.set_hit_filter(id, m.name, f.clone())?;
                    }
                    rotations.push(None);
                    id
                }
            };
            debug_assert_eq!(id as usize, rotations.len() - 1);
        }
        if rotations.iter().all(Option::is_none) {
            rotations.clear();
        }
        b.set_build_quality(options.quality).set_flags(SceneFlags {
            robust: options.robust,
            compact: false,
        });
        let scene = b.commit()?;
        let name = if options.robust {
            "embree-robust".into()
        } else {
            "embree".into()
        };
        Ok(Self {
            scene,
            name,
            rotations,
        })
    }

    /// How many places Embree's copy of triangle `prim` of mesh `geom` is rotated (0 for a
    /// miss or an unrotated triangle).
    #[inline]
    fn rotation_of(&self, geom: u32, prim: u32) -> u8 {
        match self.rotations.get(geom as usize) {
            Some(Some(rot)) => rot.get(prim as usize).copied().unwrap_or(0),
            _ => 0,
        }
    }

    /// Maps a hit on a rotated triangle back to the scene's vertex order.
    #[inline]
    fn unrotate_hit(&self, h: &mut Hit) {
        (h.u, h.v) = unrotate(self.rotation_of(h.geom_id, h.prim_id), h.u, h.v);
    }

    /// The committed scene, for callers that want the wrapper's extra controls. Its hits
    /// are Embree's own: on triangles the backend rotated (thin first corners, see the
    /// module docs) their barycentrics refer to the rotated vertex order.
    pub fn scene(&self) -> &CommittedScene {
        &self.scene
    }
}

impl Intersector for EmbreeBackend {
    fn name(&self) -> &str {
        &self.name
    }

    fn stats(&self) -> BuildStats {
        BuildStats {
            build_time: self.scene.build_time(),
            memory_bytes: self.scene.memory_bytes(),
            triangles: self.scene.triangle_count(),
        }
    }

    #[inline]
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let mut hit = self.scene.intersect(ray);
        if !self.rotations.is_empty() {
            if let Some(h) = &mut hit {
                self.unrotate_hit(h);
            }
        }
        hit
    }

    #[inline]
    fn occluded(&self, ray: &Ray) -> bool {
        self.scene.occluded(ray)
    }

    fn filter_failures(&self) -> Vec<crate::mesh::FilterFailure> {
        self.scene.filter_failures()
    }

    fn intersect_batch(&self, rays: &[Ray], out: &mut [Option<Hit>], coherence: Coherence) {
        self.scene.intersect_batch(rays, out, coherence);
        if !self.rotations.is_empty() {
            for h in out.iter_mut().flatten() {
                self.unrotate_hit(h);
            }
        }
    }

    fn occluded_batch(&self, rays: &[Ray], out: &mut [bool], coherence: Coherence) {
        self.scene.occluded_batch(rays, out, coherence);
    }

    /// One `rtcIntersect16` per packet ([`CommittedScene::intersect_packets`]).
    fn intersect_packets(
        &self,
        rays: &[RayPacket],
        n: usize,
        hits: &mut [HitPacket],
        coherence: Coherence,
    ) {
        self.scene.intersect_packets(rays, n, hits, coherence);
        if !self.rotations.is_empty() {
            for p in hits.iter_mut().take(n.div_ceil(crate::ray::LANES)) {
                for l in 0..crate::ray::LANES {
                    let k = self.rotation_of(p.geom_id[l], p.prim_id[l]);
                    (p.u[l], p.v[l]) = unrotate(k, p.u[l], p.v[l]);
                }
            }
        }
    }

    /// One `rtcOccluded16` per packet ([`CommittedScene::occluded_packets`]).
    fn occluded_packets(
        &self,
        rays: &[RayPacket],
        active: &[LaneMask],
        occluded: &mut [LaneMask],
        coherence: Coherence,
    ) {
        self.scene
            .occluded_packets(rays, active, occluded, coherence);
    }
}
