//! Shading one hit: the surface point rebuilt from the barycentrics with its geometric and
//! shading normals, the ambient and emitted light added at once, then direct lighting
//! (`direct`) and the reflection and refraction rays of the next wave (`secondary`). Also the
//! saturation every contribution passes through, and the camera hit's AOV samples.

use super::wave::{Path, ShadeOut};
use super::{TileIntegrator, TileOutput};
use crate::integrator::RayCounts;
use crate::ray::{Hit, Ray};
use crate::scene::{Material, Mesh, Precision};
use crate::shading::triangle_scale;
use glam::Vec3;

/// Radiance contributions are saturated here, so that huge intensities cannot overflow a
/// pixel's sum to infinity (1e30 · 10^4 samples is still finite).
const MAX_CONTRIBUTION: f32 = 1e30;

/// `c`, or when it is not finite or beyond [`MAX_CONTRIBUTION`], its saturation (NaN
/// channels become 0), counted in `counts.nonfinite`.
#[inline]
pub(super) fn saturate(c: Vec3, counts: &mut RayCounts) -> Vec3 {
    if c.is_finite() && c.max_element() <= MAX_CONTRIBUTION {
        return c;
    }
    counts.nonfinite += 1;
    Vec3::select(
        c.is_nan_mask(),
        Vec3::ZERO,
        c.clamp(
            Vec3::splat(-MAX_CONTRIBUTION),
            Vec3::splat(MAX_CONTRIBUTION),
        ),
    )
}

/// Where a ray hit, as the direct-lighting and reflection code need it (single precision; the
/// double precision path recomputes what it needs from the mesh).
pub(super) struct Surface {
    pub(super) p: Vec3,
    /// Geometric normal on the side the ray came from.
    pub(super) ng: Vec3,
    pub(super) ns: Vec3,
    /// Unit direction towards the viewer (the negated ray direction).
    pub(super) v: Vec3,
    /// Whether the ray met the front (winding) side: it enters a refractive object there.
    pub(super) front: bool,
    pub(super) b: (f32, f32, f32),
    pub(super) tri: [u32; 3],
    pub(super) mesh: u32,
    /// Largest coordinate magnitude of the hit triangle, for offsetting spawned rays.
    pub(super) scale: f32,
}

impl Surface {
    /// The surface `ray` hit on `mesh`.
    #[inline]
    fn at(mesh: &Mesh, ray: &Ray, hit: &Hit) -> Self {
        let [i0, i1, i2] = mesh.triangles[hit.prim_id as usize];
        let (b0, b1, b2) = (1.0 - hit.u - hit.v, hit.u, hit.v);
        // Barycentric reconstruction: error of a few ulps of the vertices, not of t.
        let (a, b, c) = (
            mesh.positions[i0 as usize],
            mesh.positions[i1 as usize],
            mesh.positions[i2 as usize],
        );
        let p = a * b0 + b * b1 + c * b2;
        let scale = triangle_scale(a, b, c);
        let dir = ray.dir.normalize();
        let front = hit.normal.dot(dir) < 0.0;
        let ng = if front { hit.normal } else { -hit.normal };
        let v = -dir;
        // Shading normal: interpolated if the mesh has normals, turned to the viewer's side;
        // if it still faces away from the viewer (interpolation bent it below the
        // surface), the geometric normal is used instead (no black speckles, no light from
        // behind).
        let ns = match &mesh.normals {
            Some(nrm) => {
                let n = (nrm[i0 as usize] * b0 + nrm[i1 as usize] * b1 + nrm[i2 as usize] * b2)
                    .normalize_or_zero();
                let n = if n.dot(ng) < 0.0 { -n } else { n };
                if n.dot(v) > 0.0 {
                    n
                } else {
                    ng
                }
            }
            None => ng,
        };
        Self {
            p,
            ng,
            ns,
            v,
            front,
            b: (b0, b1, b2),
            tri: [i0, i1, i2],
            mesh: hit.geom_id,
            scale,
        }
    }
}

impl TileIntegrator<'_> {
    /// Shades one hit: adds its local light (or queues it behind a shadow ray) and queues
    /// the reflection and refraction rays of the next wave.
    #[inline]
    pub(super) fn shade(&self, depth: u32, ray: &Ray, path: Path, hit: &Hit, o: &mut ShadeOut<'_>) {
        let fx = self.effects;
        let mesh = &self.scene.meshes[hit.geom_id as usize];
        let m = &self.scene.materials[mesh.material as usize];
        let surface = Surface::at(mesh, ray, hit);
        self.add_emitted(m, path, o);
        if fx.diffuse || fx.specular {
            match self.precision {
                Precision::F32 => self.direct_single(&surface, m, path, depth, o),
                Precision::F64 => self.direct_double(&surface, m, path, depth, o),
            }
        }
        if depth < self.max_depth {
            self.spawn_secondary(&surface, m, path, o);
        }
    }

    /// Adds the light that needs no ray: `I_a k_a O_d` and the emitted radiance.
    #[inline]
    fn add_emitted(&self, m: &Material, path: Path, o: &mut ShadeOut<'_>) {
        let fx = self.effects;
        let w = path.weight;
        let pixel = path.pixel as usize;
        if fx.ambient && m.ka > 0.0 {
            let c = saturate(w * m.ka * self.scene.ambient * m.diffuse_color, o.counts);
            o.radiance[pixel] += c;
        }
        if fx.emission {
            let c = saturate(w * m.emission, o.counts);
            o.radiance[pixel] += c;
        }
    }

    /// Adds a camera hit to the AOV sums of its pixel: distance, the normal facing the
    /// camera, and the diffuse albedo.
    pub(super) fn record_aovs(&self, ray: &Ray, hit: &Hit, pixel: usize, out: &mut TileOutput) {
        let mesh = &self.scene.meshes[hit.geom_id as usize];
        let m = &self.scene.materials[mesh.material as usize];
        let n = if hit.normal.dot(ray.dir) > 0.0 {
            -hit.normal
        } else {
            hit.normal
        };
        out.depth[pixel] += hit.t * ray.dir.length();
        out.normal[pixel] += n;
        out.albedo[pixel] += m.kd * m.diffuse_color;
    }
}
