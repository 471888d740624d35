//! A mesh's alpha cut-out as the intersectors see it: a [`HitFilter`] that interpolates the
//! hit's texture coordinates from its barycentrics and rejects it where the alpha is below
//! the cut-off. A pure function of `(triangle, u, v)`, as filters must be.

use super::{texcoord, AlphaCut};
use crate::mesh::HitFilter;
use glam::Vec2;

/// The cut-out of one mesh, with its own copy of the texture coordinates (so that it lives
/// as long as the intersector that holds it, independently of the scene).
pub(crate) struct AlphaFilter {
    /// The mesh's triangles' texture coordinates, three per triangle; empty without them.
    corners: Vec<[Vec2; 3]>,
    cut: AlphaCut,
}

impl AlphaFilter {
    /// The filter of a mesh with `triangles`, texture coordinates `uvs` (per vertex) and
    /// cut-out `cut`.
    pub(crate) fn new(triangles: &[[u32; 3]], uvs: Option<&[Vec2]>, cut: &AlphaCut) -> Self {
        let corners = match uvs {
            Some(t) => triangles
                .iter()
                .map(|tri| tri.map(|i| t[i as usize]))
                .collect(),
            None => Vec::new(),
        };
        Self {
            corners,
            cut: cut.clone(),
        }
    }
}

impl HitFilter for AlphaFilter {
    #[inline]
    fn accept(&self, prim_id: u32, u: f32, v: f32) -> bool {
        let uv = match self.corners.get(prim_id as usize) {
            Some(c) => texcoord(Some(c), [0, 1, 2], u, v),
            None => Vec2::ZERO,
        };
        // Only a definite `alpha < cutoff` passes the ray: a NaN alpha keeps the hit (opaque).
        self.cut.alpha(uv).partial_cmp(&self.cut.cutoff) != Some(std::cmp::Ordering::Less)
    }
}
