//! Triangle meshes as every backend sees them ([`Geometry`]: positions and triangles, nothing
//! about materials), their validation, and generated meshes ([`procedural`]).
//!
//! Embree (and our other backends) trust their buffers: a NaN vertex or an out-of-range
//! index is undefined behaviour or a silent wrong answer deep inside a BVH build. So every
//! mesh is checked here, before any backend sees it, and the error names the mesh and the
//! first bad element.

pub mod filter;
pub mod procedural;

pub use filter::{FilterFailure, HitFilter};
use glam::Vec3;
use std::sync::Arc;

/// One triangle mesh as a backend sees it: positions and triangles, nothing about materials
/// (but an alpha cut-out, if it has one, as a [`HitFilter`]).
#[derive(Clone)]
pub struct Geometry<'a> {
    /// Shown in errors.
    pub name: &'a str,
    /// Vertex positions.
    pub positions: &'a [Vec3],
    /// Triangles as vertex indices. Hits report `prim_id` as an index into this slice.
    pub triangles: &'a [[u32; 3]],
    /// A test that rejects some hits on this geometry (rays pass there), or `None`: the fast
    /// path, with nothing installed in any backend.
    pub filter: Option<Arc<dyn HitFilter>>,
}

impl std::fmt::Debug for Geometry<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Geometry")
            .field("name", &self.name)
            .field("vertices", &self.positions.len())
            .field("triangles", &self.triangles.len())
            .field("filter", &self.filter.is_some())
            .finish()
    }
}

/// What is wrong with a mesh handed to a backend.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MeshError {
    /// The mesh has no vertices or no triangles.
    #[error("mesh '{mesh}' is empty ({vertices} vertices, {triangles} triangles); a mesh needs at least 3 vertices and 1 triangle")]
    Empty {
        /// The mesh's name.
        mesh: String,
        /// Its vertex count.
        vertices: usize,
        /// Its triangle count.
        triangles: usize,
    },
    /// A vertex coordinate is NaN or infinite.
    #[error("mesh '{mesh}': vertex {vertex} is not finite ({value}); every coordinate must be a finite number")]
    NonFiniteVertex {
        /// The mesh's name.
        mesh: String,
        /// Index of the first bad vertex.
        vertex: usize,
        /// Its value.
        value: Vec3,
    },
    /// A triangle refers to a vertex that does not exist.
    #[error("mesh '{mesh}': triangle {triangle} uses vertex index {index}, but the mesh has {vertices} vertices (valid: 0..={max})", max = vertices.saturating_sub(1))]
    IndexOutOfRange {
        /// The mesh's name.
        mesh: String,
        /// Index of the first bad triangle.
        triangle: usize,
        /// The bad vertex index.
        index: u32,
        /// How many vertices the mesh has.
        vertices: usize,
    },
    /// More vertices or triangles than 32-bit indices (and Embree) can address.
    #[error("mesh '{mesh}' has {count} {what}; at most {max} are supported")]
    TooLarge {
        /// The mesh's name.
        mesh: String,
        /// "vertices" or "triangles".
        what: &'static str,
        /// The count given.
        count: usize,
        /// The limit.
        max: usize,
    },
}

/// Checks that a triangle mesh can be handed to any backend: non-empty, finite vertices,
/// indices in range, and counts that fit 32-bit ids.
pub fn validate_triangles(
    mesh: &str,
    vertices: &[Vec3],
    triangles: &[[u32; 3]],
) -> Result<(), MeshError> {
    if vertices.is_empty() || triangles.is_empty() {
        return Err(MeshError::Empty {
            mesh: mesh.to_string(),
            vertices: vertices.len(),
            triangles: triangles.len(),
        });
    }
    // Ids must stay below u32::MAX, which Embree reserves as "invalid".
    let max = (u32::MAX - 1) as usize;
    for (what, count) in [("vertices", vertices.len()), ("triangles", triangles.len())] {
        if count > max {
            return Err(MeshError::TooLarge {
                mesh: mesh.to_string(),
                what,
                count,
                max,
            });
        }
    }
    if let Some((vertex, value)) = vertices.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(MeshError::NonFiniteVertex {
            mesh: mesh.to_string(),
            vertex,
            value: *value,
        });
    }
    let n = vertices.len();
    for (triangle, tri) in triangles.iter().enumerate() {
        if let Some(&index) = tri.iter().find(|&&i| i as usize >= n) {
            return Err(MeshError::IndexOutOfRange {
                mesh: mesh.to_string(),
                triangle,
                index,
                vertices: n,
            });
        }
    }
    Ok(())
}
