//! Emissive meshes as area lights: their triangles, areas, a sampling distribution, and
//! their far field for the point approximation. Also what a spot light's cone or a light's
//! range can reach ([`reach`]), for the effects analysis.

use crate::lanes::{F32s, Vec3s};
use crate::ray::LANES;
use crate::scene::{Light, LightKind, Scene};
use glam::{DVec3, Vec3};

/// Each mesh's axis-aligned bounds `(lower, upper)` in f64.
pub fn mesh_bounds(scene: &Scene) -> Vec<(DVec3, DVec3)> {
    scene
        .meshes
        .iter()
        .filter_map(|m| {
            let mut it = m.positions.iter().map(|p| p.as_dvec3());
            let first = it.next()?;
            Some(it.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p))))
        })
        .collect()
}

/// Whether `light` can reach any of the meshes bounded by `bounds` ([`mesh_bounds`]):
/// `Err` with the reason when it provably lights none of them, because each lies wholly
/// beyond its range (its box's nearest point farther than the range) or wholly outside its
/// cone: its bounding sphere outside the outer cone,
/// or its box wholly behind the plane through the light across the cone's axis (the cone
/// lies in front of it, its half-angle being at most 90°). The tests keep a margin of 1e-4
/// (relative in distance, radians in angle) far above the rounding of shading points, so
/// that a light they turn off would have contributed exactly nothing. Point lights without
/// a range and directional lights always reach.
pub fn reach(light: &Light, bounds: &[(DVec3, DVec3)]) -> Result<(), String> {
    const MARGIN: f64 = 1e-4;
    let apex = light.position.as_dvec3();
    let sphere = |&(lo, hi): &(DVec3, DVec3)| (lo * 0.5 + hi * 0.5, (hi - lo).length() * 0.5);
    let slack = |r: f64| MARGIN * (r + apex.abs().max_element());
    // The nearest point of the box to the light is the light clamped into it.
    let beyond_range = |&(lo, hi): &(DVec3, DVec3)| {
        light.range.is_some_and(|range| {
            let range = f64::from(range);
            let r = (hi - lo).length() * 0.5;
            (apex.clamp(lo, hi) - apex).length() > range * (1.0 + MARGIN) + slack(r)
        })
    };
    let outside_cone = |b: &(DVec3, DVec3)| match light.kind {
        LightKind::Spot {
            direction,
            outer_degrees,
            ..
        } => {
            let axis = direction.as_dvec3();
            let (lo, hi) = *b;
            // The box's farthest point along the axis, relative to the light.
            let ahead =
                (hi - apex).dot(axis.max(DVec3::ZERO)) + (lo - apex).dot(axis.min(DVec3::ZERO));
            let (c, r) = sphere(b);
            if ahead < -slack(r) {
                return true;
            }
            // Outside when the angle from the axis to the sphere's centre, less the angle
            // the sphere subtends, exceeds the outer half-angle.
            let r = r + slack(r);
            let to = c - apex;
            let dist = to.length();
            if dist <= r {
                return false;
            }
            let cos = (to.dot(axis) / dist).clamp(-1.0, 1.0);
            cos.acos() - (r / dist).asin() > f64::from(outer_degrees).to_radians() + MARGIN
        }
        _ => false,
    };
    if bounds.is_empty() {
        return Ok(());
    }
    if bounds.iter().all(beyond_range) {
        return Err(format!(
            "light '{}' lies farther than its range {} from every mesh",
            light.name,
            light.range.unwrap_or(0.0)
        ));
    }
    if bounds.iter().all(|b| beyond_range(b) || outside_cone(b)) {
        return Err(format!(
            "the cone of light '{}' misses every mesh{}",
            light.name,
            if light.range.is_some() {
                " within its range"
            } else {
                ""
            }
        ));
    }
    Ok(())
}

/// Orientation cells per axis of the octahedral map of the hemisphere that groups an
/// emitter's triangles into far-field lobes.
const LOBE_CELLS: usize = 8;

/// The most lobes an emitter can have: the point approximation evaluates each of them per
/// shading point, so a curved emitter of many triangles must not cost one term per triangle.
pub const MAX_LOBES: usize = LOBE_CELLS * LOBE_CELLS;

/// Groups `(unit normal, area)` pairs into at most [`MAX_LOBES`] lobes. Emitters emit on both
/// sides, so a normal and its opposite are one orientation: each is first turned into the
/// upper hemisphere, then binned on its octahedral map. Within a cell the lobe's normal is
/// the area-weighted mean and its area the sum; that is exact when the cell's normals agree
/// (a flat emitter split over cells is still exact, since `|n · ω|` adds), and a first-order
/// approximation for the ≤ 20° spread of a cell otherwise.
fn lobes(pieces: impl Iterator<Item = (Vec3, f64)>) -> Vec<(Vec3, f32)> {
    let mut cells = vec![(DVec3::ZERO, 0.0f64); MAX_LOBES];
    for (n, area) in pieces {
        if n == Vec3::ZERO || area.is_nan() || area <= 0.0 {
            continue;
        }
        let mut n = n.as_dvec3();
        if n.z < 0.0 || (n.z == 0.0 && (n.y < 0.0 || (n.y == 0.0 && n.x < 0.0))) {
            n = -n;
        }
        let l1 = n.x.abs() + n.y.abs() + n.z.abs();
        let cell =
            |c: f64| (((c / l1 + 1.0) * 0.5 * LOBE_CELLS as f64) as usize).min(LOBE_CELLS - 1);
        let (sum, total) = &mut cells[cell(n.y) * LOBE_CELLS + cell(n.x)];
        *sum += n * area;
        *total += area;
    }
    cells
        .into_iter()
        .filter(|(sum, total)| *total > 0.0 && sum.length() > 0.0)
        .map(|(sum, total)| (sum.normalize().as_vec3(), total as f32))
        .collect()
}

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
    /// The far field: `(unit normal, area)` of the emitter's triangles grouped by orientation,
    /// so that its intensity towards unit `ω` is `L_e · Σ_k A_k |n_k · ω|`
    /// ([`AreaLight::projected_area`]). One lobe for a flat emitter; at most
    /// [`MAX_LOBES`] for a curved one.
    pub lobes: Vec<(Vec3, f32)>,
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
                lobes: lobes(
                    normals
                        .iter()
                        .zip(&triangles)
                        .map(|(n, [a, b, c])| (*n, 0.5 * (*b - *a).cross(*c - *a).length() as f64)),
                ),
                triangles,
                normals,
                cdf,
            });
        }
        out
    }

    /// The emitter's area projected towards unit direction `dir`: `Σ_k A_k |n_k · dir|`, so
    /// that `L_e` times it is the far-field radiant intensity of the two-sided Lambertian
    /// emitter in that direction (`A |cos θ|` for a flat one; self-occlusion of a curved
    /// emitter is ignored). [`crate::scene::AreaLightMode::Point`] lights with it.
    pub fn projected_area(&self, dir: Vec3) -> f32 {
        self.lobes.iter().map(|(n, a)| a * n.dot(dir).abs()).sum()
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

impl AreaLight {
    /// [`AreaLight::sample`] in 16 lanes, bit for bit: the point and its triangle's normal
    /// for each lane's `(u, v)`.
    #[inline(always)]
    pub(crate) fn sample_lanes(&self, u: F32s, v: F32s) -> (Vec3s, Vec3s) {
        let last = self.cdf.len() - 1;
        let (mut lo, mut hi) = (F32s::splat(0.0), F32s::splat(0.0));
        let zero = Vec3s::splat(Vec3::ZERO);
        let (mut a, mut b, mut c, mut n) = (zero, zero, zero, zero);
        // The triangle per lane is how many cumulative fractions are ≤ u (what
        // `partition_point` finds, as the fractions never decrease). For the few triangles
        // of a typical emitter, each lane's triangle is picked by selects in lanes; for
        // many, searched and fetched per lane.
        if self.cdf.len() <= 8 {
            let mut count = F32s::splat(0.0);
            for &f in &self.cdf {
                count =
                    count + F32s::select(u.test(|u| f <= u), F32s::splat(1.0), F32s::splat(0.0));
            }
            let count = count.map(|c| c.min(last as f32));
            for (t, (&f, tri)) in self.cdf.iter().zip(&self.triangles).enumerate() {
                let here = count.test(|c| c == t as f32);
                let below = if t == 0 { 0.0 } else { self.cdf[t - 1] };
                lo = F32s::select(here, F32s::splat(below), lo);
                hi = F32s::select(here, F32s::splat(f), hi);
                a = Vec3s::select(here, Vec3s::splat(tri[0]), a);
                b = Vec3s::select(here, Vec3s::splat(tri[1]), b);
                c = Vec3s::select(here, Vec3s::splat(tri[2]), c);
                n = Vec3s::select(here, Vec3s::splat(self.normals[t]), n);
            }
        } else {
            for i in 0..LANES {
                let t = self.cdf.partition_point(|&f| f <= u.0[i]).min(last);
                lo.0[i] = if t == 0 { 0.0 } else { self.cdf[t - 1] };
                hi.0[i] = self.cdf[t];
                let [ta, tb, tc] = self.triangles[t];
                a.set(i, ta);
                b.set(i, tb);
                c.set(i, tc);
                n.set(i, self.normals[t]);
            }
        }
        let width = hi - lo;
        let rest = ((u - lo) / width).map(|x| x.clamp(0.0, 1.0));
        let u = F32s::select(width.test(|w| w > 0.0), rest, F32s::splat(0.5));
        let su = u.sqrt();
        let (b0, b1) = (1.0 - su, v * su);
        (a * b0 + b * b1 + c * (1.0 - b0 - b1), n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::procedural::SplitMix64;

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
            lobes: Vec::new(),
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

    #[test]
    fn lane_samples_are_the_scalar_samples_bit_for_bit() {
        // A flat quad (2 triangles: counted in lanes) and a sphere (5120: searched per lane),
        // with u at 0, 1 and cdf boundaries as well as random.
        let quad = crate::mesh::procedural::TriMesh {
            positions: vec![
                Vec3::ZERO,
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(1.0, 2.0, 0.0),
                Vec3::new(0.0, 2.0, 0.0),
            ],
            triangles: vec![[0, 1, 2], [0, 2, 3]],
        };
        let sphere = crate::mesh::procedural::icosphere(4);
        for m in [quad, sphere] {
            let mut scene = crate::scene::default_scene();
            scene.meshes = vec![crate::scene::Mesh {
                uvs: None,
                name: "e".into(),
                positions: m.positions.clone(),
                normals: None,
                triangles: m.triangles.clone(),
                material: 0,
            }];
            scene.materials = vec![crate::scene::Material {
                emission: Vec3::ONE,
                ..Default::default()
            }];
            let light = &AreaLight::collect(&scene)[0];
            let mut rng = SplitMix64(5);
            let mut us: Vec<f32> = light.cdf.iter().take(20).copied().collect();
            us.extend([0.0, 1.0, 0.999_999_94]);
            us.extend((0..200).map(|_| rng.next_f32()));
            for chunk in us.chunks(LANES) {
                let (mut u, mut v) = (F32s::splat(0.5), F32s::splat(0.0));
                for (i, &x) in chunk.iter().enumerate() {
                    u.0[i] = x;
                    v.0[i] = rng.next_f32();
                }
                let (q, n) = light.sample_lanes(u, v);
                for i in 0..chunk.len() {
                    let (sq, sn) = light.sample(u.0[i], v.0[i]);
                    assert_eq!(
                        q.get(i).to_array().map(f32::to_bits),
                        sq.to_array().map(f32::to_bits)
                    );
                    assert_eq!(n.get(i), sn);
                }
            }
        }
    }

    fn pieces(m: &crate::mesh::procedural::TriMesh) -> Vec<(Vec3, f64)> {
        m.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|k| m.positions[k as usize]);
                let cross = (b - a).cross(c - a);
                (cross.normalize_or_zero(), 0.5 * cross.length() as f64)
            })
            .collect()
    }

    fn light_with(lobes: Vec<(Vec3, f32)>) -> AreaLight {
        AreaLight {
            mesh: 0,
            emission: Vec3::ONE,
            area: 0.0,
            centroid: Vec3::ZERO,
            lobes,
            triangles: Vec::new(),
            normals: Vec::new(),
            cdf: Vec::new(),
        }
    }

    #[test]
    fn the_far_field_of_flat_and_boxed_emitters_is_exact() {
        let mut rng = SplitMix64(7);
        // A tilted flat quad of area 6 in two triangles, one of them wound the other way
        // (two-sided: the winding must not matter): A |cos θ| about its normal.
        let n = Vec3::new(1.0, 2.0, -2.0) / 3.0;
        let flat = light_with(lobes([(n, 2.5), (-n, 3.5)].into_iter()));
        // A box of sides 1, 2, 3: opposite faces are one orientation, so three lobes, and
        // Σ A |n · ω| = 2 (6 |ω_x| + 3 |ω_y| + 2 |ω_z|).
        let cuboid = crate::mesh::procedural::cuboid(Vec3::ZERO, Vec3::new(1.0, 2.0, 3.0));
        let boxed = light_with(lobes(pieces(&cuboid).into_iter()));
        assert_eq!(boxed.lobes.len(), 3, "{:?}", boxed.lobes);
        for _ in 0..100 {
            let w = rng.direction();
            let want = 6.0 * n.dot(w).abs();
            assert!((flat.projected_area(w) - want).abs() < 1e-5, "{w}");
            let want = 2.0 * (6.0 * w.x.abs() + 3.0 * w.y.abs() + 2.0 * w.z.abs());
            assert!((boxed.projected_area(w) - want).abs() < 1e-4 * want, "{w}");
        }
    }

    #[test]
    fn a_curved_emitter_has_few_lobes_and_a_close_far_field() {
        // An icosphere (5120 triangles), nearly a sphere: from any direction its silhouette
        // is a quarter of its area and is seen from both sides, so Σ A |n · ω| is half its
        // area. 64 lobes at most, each grouping ≤ 20° of normals: within 3% (measured 1.3%).
        let sphere = crate::mesh::procedural::icosphere(4);
        let p = pieces(&sphere);
        let total: f64 = p.iter().map(|(_, a)| a).sum();
        let light = light_with(lobes(p.into_iter()));
        assert!(light.lobes.len() <= MAX_LOBES && light.lobes.len() > 8);
        let area_sum: f32 = light.lobes.iter().map(|(_, a)| a).sum();
        assert!(
            (area_sum as f64 - total).abs() < 1e-3 * total,
            "areas are kept"
        );
        let mut rng = SplitMix64(3);
        for _ in 0..50 {
            let w = rng.direction();
            // Its own area, a little under 4π: its flat faces sit inside the unit sphere.
            let want = total as f32 / 2.0;
            let got = light.projected_area(w);
            assert!((got - want).abs() < 0.03 * want, "{w}: {got} vs {want}");
        }
    }
}
