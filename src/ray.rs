//! The ray and hit records that every intersector speaks.
//!
//! A hit is deliberately small (Tungsten's two-phase intersection): the distance, which
//! triangle, where on it, and its geometric normal. Shading data (interpolated normals,
//! materials) is looked up once for the final hit by the integrator, not by the backends.

use glam::Vec3;

/// A ray segment `origin + t·dir` for `t` in `[tmin, tmax]`.
///
/// `dir` need not be normalised; `t` is measured in units of `dir`. Backends expect
/// `0 <= tmin <= tmax` and a finite origin and direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Where the ray starts.
    pub origin: Vec3,
    /// Its direction (any non-zero length).
    pub dir: Vec3,
    /// The nearest distance that counts as a hit.
    pub tmin: f32,
    /// The farthest distance that counts as a hit.
    pub tmax: f32,
}

impl Ray {
    /// A ray over `[0, ∞)`.
    pub fn new(origin: Vec3, dir: Vec3) -> Self {
        Self {
            origin,
            dir,
            tmin: 0.0,
            tmax: f32::INFINITY,
        }
    }

    /// A ray over `[tmin, tmax]`.
    pub fn segment(origin: Vec3, dir: Vec3, tmin: f32, tmax: f32) -> Self {
        Self {
            origin,
            dir,
            tmin,
            tmax,
        }
    }

    /// Where every shadow ray of the crate stops, as a fraction of the way to its target:
    /// 2^-20 short (about 8 ulps of 1), so that a light sitting on a surface, or a sample point
    /// on an emitter, is not shadowed by that surface.
    pub const SHADOW_END: f32 = 1.0 - 1.0 / (1 << 20) as f32;

    /// The shadow ray from `origin` toward `target`: `dir = target − origin` (so `t = 1` is
    /// the target) over `[0, SHADOW_END]`. Occlusion queries on it ask whether anything lies
    /// between the two points.
    #[inline]
    pub fn shadow_to(origin: Vec3, target: Vec3) -> Self {
        Self::segment(origin, target - origin, 0.0, Self::SHADOW_END)
    }

    /// The point at distance `t`.
    #[inline]
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + self.dir * t
    }
}

/// The closest intersection of a ray with the scene.
///
/// Barycentrics follow Embree's convention: the hit point is
/// `(1 - u - v)·v0 + u·v1 + v·v2` for the triangle's vertices `v0, v1, v2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Distance along the ray, in units of `Ray::dir`.
    pub t: f32,
    /// Which mesh (the order meshes were given to the backend).
    pub geom_id: u32,
    /// Which triangle of that mesh (its index in the mesh's triangle list).
    pub prim_id: u32,
    /// Barycentric weight of the triangle's second vertex.
    pub u: f32,
    /// Barycentric weight of the triangle's third vertex.
    pub v: f32,
    /// Unit geometric normal, `normalize((v1 - v0) × (v2 - v0))`: it follows the winding,
    /// not the ray, so it may face away from the ray's origin.
    pub normal: Vec3,
}

/// A hint to a backend about the rays of one batch.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Coherence {
    /// Rays in the batch start close together and point roughly the same way (camera rays).
    Coherent,
    /// No assumption (bounce and shadow rays).
    #[default]
    Incoherent,
}
