//! Emissive meshes as area lights: their triangles, areas and a sampling distribution.

use crate::scene::Scene;
use glam::Vec3;

/// One emissive mesh, ready to be sampled uniformly by area.
#[derive(Clone, Debug)]
pub struct AreaLight {
    /// Index of the mesh in `Scene::meshes`.
    pub mesh: usize,
    /// Emitted radiance L_e (the material's emission).
    pub emission: Vec3,
    /// Total area.
    pub area: f32,
    /// Area-weighted centroid (where [`crate::scene::AreaLightMode::Point`] puts its light).
    pub centroid: Vec3,
    triangles: Vec<[Vec3; 3]>,
    normals: Vec<Vec3>,
    /// Cumulative area fractions, ending at 1.
    cdf: Vec<f32>,
}

impl AreaLight {
    /// Every mesh whose material emits, with non-zero area.
    pub fn collect(scene: &Scene) -> Vec<AreaLight> {
        let mut out = Vec::new();
        for (i, m) in scene.meshes.iter().enumerate() {
            let mat = &scene.materials[m.material as usize];
            if mat.emission.max_element() <= 0.0 {
                continue;
            }
            let triangles: Vec<[Vec3; 3]> = m
                .triangles
                .iter()
                .map(|t| t.map(|k| m.positions[k as usize]))
                .collect();
            let mut total = 0.0f64;
            let mut centroid = glam::DVec3::ZERO;
            let mut cdf = Vec::with_capacity(triangles.len());
            let mut normals = Vec::with_capacity(triangles.len());
            for [a, b, c] in &triangles {
                let cross = (*b - *a).cross(*c - *a);
                let area = 0.5 * cross.length() as f64;
                total += area;
                centroid += ((*a + *b + *c) / 3.0).as_dvec3() * area;
                cdf.push(total);
                normals.push(cross.normalize_or_zero());
            }
            if !(total > 0.0 && total.is_finite()) {
                continue;
            }
            let cdf = cdf.iter().map(|c| (c / total) as f32).collect();
            out.push(AreaLight {
                mesh: i,
                emission: mat.emission,
                area: total as f32,
                centroid: (centroid / total).as_vec3(),
                triangles,
                normals,
                cdf,
            });
        }
        out
    }

    /// A point distributed uniformly by area for `(u, v)` uniform in [0, 1)², with the unit
    /// normal of its triangle. `u` picks the triangle (stratifying `u` stratifies the area).
    #[inline]
    pub fn sample(&self, u: f32, v: f32) -> (Vec3, Vec3) {
        let i = self
            .cdf
            .partition_point(|&c| c <= u)
            .min(self.cdf.len() - 1);
        let lo = if i == 0 { 0.0 } else { self.cdf[i - 1] };
        let width = self.cdf[i] - lo;
        // Reuse what is left of u inside the chosen triangle.
        let u = if width > 0.0 {
            ((u - lo) / width).clamp(0.0, 1.0)
        } else {
            0.5
        };
        let su = u.sqrt();
        let (b0, b1) = (1.0 - su, v * su);
        let [a, b, c] = self.triangles[i];
        (a * b0 + b * b1 + c * (1.0 - b0 - b1), self.normals[i])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::procedural::SplitMix64;

    #[test]
    fn samples_are_uniform_by_area() {
        // Two triangles of areas 1 and 3 (a 1x2 and 3x2 right triangle pair).
        let tris = vec![
            [
                Vec3::ZERO,
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(0.0, 2.0, 0.0),
            ],
            [
                Vec3::new(10.0, 0.0, 0.0),
                Vec3::new(13.0, 0.0, 0.0),
                Vec3::new(10.0, 2.0, 0.0),
            ],
        ];
        let light = AreaLight {
            mesh: 0,
            emission: Vec3::ONE,
            area: 4.0,
            centroid: Vec3::ZERO,
            normals: vec![Vec3::Z; 2],
            cdf: vec![0.25, 1.0],
            triangles: tris,
        };
        let mut rng = SplitMix64(1);
        let n = 100_000;
        let mut in_second = 0;
        let mut mean_first = Vec3::ZERO;
        for k in 0..n {
            let u = (k as f32 + rng.next_f32()) / n as f32;
            let (p, nrm) = light.sample(u, rng.next_f32());
            assert_eq!(nrm, Vec3::Z);
            if p.x >= 10.0 {
                in_second += 1;
            } else {
                assert!(p.x >= 0.0 && p.y >= 0.0 && p.x / 1.0 + p.y / 2.0 <= 1.0 + 1e-6);
                mean_first += p;
            }
        }
        assert_eq!(in_second, 75_000, "stratified u splits exactly by area");
        // The centroid of the first triangle is (1/3, 2/3); 25,000 samples: ±0.01.
        let m = mean_first / 25_000.0;
        assert!(
            (m - Vec3::new(1.0 / 3.0, 2.0 / 3.0, 0.0)).length() < 0.01,
            "{m}"
        );
    }
}
