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

/// Lanes of a [`RayPacket`] and a [`HitPacket`]: Embree's widest native packet, and the
/// width the integrator shades in.
pub const LANES: usize = 16;

/// One bit per lane of a packet (bit `i` for lane `i`).
pub type LaneMask = u16;

/// Up to [`LANES`] rays as arrays per field (structure of arrays), aligned for 16-wide vector
/// loads: the layout ray generation writes and Embree's packets read. Which lanes are in use
/// is said by the caller (a count over a slice of packets), not stored.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
pub struct RayPacket {
    /// Origins, x.
    pub org_x: [f32; LANES],
    /// Origins, y.
    pub org_y: [f32; LANES],
    /// Origins, z.
    pub org_z: [f32; LANES],
    /// Nearest distances that count as hits.
    pub tmin: [f32; LANES],
    /// Directions, x (any non-zero length, as [`Ray::dir`]).
    pub dir_x: [f32; LANES],
    /// Directions, y.
    pub dir_y: [f32; LANES],
    /// Directions, z.
    pub dir_z: [f32; LANES],
    /// Farthest distances that count as hits.
    pub tmax: [f32; LANES],
}

impl Default for RayPacket {
    fn default() -> Self {
        Self {
            org_x: [0.0; LANES],
            org_y: [0.0; LANES],
            org_z: [0.0; LANES],
            tmin: [0.0; LANES],
            dir_x: [0.0; LANES],
            dir_y: [0.0; LANES],
            dir_z: [0.0; LANES],
            tmax: [0.0; LANES],
        }
    }
}

impl RayPacket {
    /// The ray in lane `i`.
    #[inline]
    pub fn get(&self, i: usize) -> Ray {
        Ray {
            origin: Vec3::new(self.org_x[i], self.org_y[i], self.org_z[i]),
            dir: Vec3::new(self.dir_x[i], self.dir_y[i], self.dir_z[i]),
            tmin: self.tmin[i],
            tmax: self.tmax[i],
        }
    }

    /// Puts `r` in lane `i`.
    #[inline]
    pub fn set(&mut self, i: usize, r: &Ray) {
        self.org_x[i] = r.origin.x;
        self.org_y[i] = r.origin.y;
        self.org_z[i] = r.origin.z;
        self.tmin[i] = r.tmin;
        self.dir_x[i] = r.dir.x;
        self.dir_y[i] = r.dir.y;
        self.dir_z[i] = r.dir.z;
        self.tmax[i] = r.tmax;
    }
}

/// The closest hits of a [`RayPacket`], as arrays per field. A lane without a hit has
/// `geom_id == HitPacket::MISS`; its other fields are unspecified.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
pub struct HitPacket {
    /// Distances along the rays ([`Hit::t`]).
    pub t: [f32; LANES],
    /// Barycentric weights of the second vertices ([`Hit::u`]).
    pub u: [f32; LANES],
    /// Barycentric weights of the third vertices ([`Hit::v`]).
    pub v: [f32; LANES],
    /// Unit geometric normals, x ([`Hit::normal`]).
    pub ng_x: [f32; LANES],
    /// Unit geometric normals, y.
    pub ng_y: [f32; LANES],
    /// Unit geometric normals, z.
    pub ng_z: [f32; LANES],
    /// Meshes hit ([`Hit::geom_id`]), or [`HitPacket::MISS`].
    pub geom_id: [u32; LANES],
    /// Triangles hit ([`Hit::prim_id`]).
    pub prim_id: [u32; LANES],
}

impl Default for HitPacket {
    fn default() -> Self {
        Self {
            t: [0.0; LANES],
            u: [0.0; LANES],
            v: [0.0; LANES],
            ng_x: [0.0; LANES],
            ng_y: [0.0; LANES],
            ng_z: [0.0; LANES],
            geom_id: [Self::MISS; LANES],
            prim_id: [0; LANES],
        }
    }
}

impl HitPacket {
    /// `geom_id` of a lane without a hit.
    pub const MISS: u32 = u32::MAX;

    /// The hit in lane `i`, if any.
    #[inline]
    pub fn get(&self, i: usize) -> Option<Hit> {
        (self.geom_id[i] != Self::MISS).then(|| Hit {
            t: self.t[i],
            geom_id: self.geom_id[i],
            prim_id: self.prim_id[i],
            u: self.u[i],
            v: self.v[i],
            normal: Vec3::new(self.ng_x[i], self.ng_y[i], self.ng_z[i]),
        })
    }

    /// Puts `h` (or a miss) in lane `i`.
    #[inline]
    pub fn set(&mut self, i: usize, h: Option<Hit>) {
        match h {
            Some(h) => {
                self.t[i] = h.t;
                self.geom_id[i] = h.geom_id;
                self.prim_id[i] = h.prim_id;
                self.u[i] = h.u;
                self.v[i] = h.v;
                self.ng_x[i] = h.normal.x;
                self.ng_y[i] = h.normal.y;
                self.ng_z[i] = h.normal.z;
            }
            None => self.geom_id[i] = Self::MISS,
        }
    }
}

/// Packets needed for `n` rays.
#[inline]
pub fn packets_for(n: usize) -> usize {
    n.div_ceil(LANES)
}

/// How many of the [`LANES`] lanes of packet `k` of `n` rays are in use.
#[inline]
pub fn lanes_in(k: usize, n: usize) -> usize {
    n.saturating_sub(k * LANES).min(LANES)
}

/// The lanes in use of each packet holding `n` rays one after another: every lane of the
/// full packets, the first `n mod LANES` of the last.
pub fn lane_masks(n: usize) -> Vec<LaneMask> {
    (0..packets_for(n))
        .map(|k| match lanes_in(k, n) {
            LANES => LaneMask::MAX,
            l => (1 << l) - 1,
        })
        .collect()
}
