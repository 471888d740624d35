//! Procedural meshes, and rays through them, for tests and benchmarks: reproducible at every
//! size, no files needed, and the deterministic generator ([`SplitMix64`]) they are made with.

use crate::ray::Ray;
use glam::Vec3;
use std::collections::HashMap;

/// Vertices and triangles of a generated mesh.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Triangles, as indices into `positions`, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// Moves every vertex by `offset` after scaling by `scale` about the origin.
    pub fn transformed(mut self, scale: f32, offset: Vec3) -> Self {
        for p in &mut self.positions {
            *p = *p * scale + offset;
        }
        self
    }

    /// Appends another mesh's triangles (re-indexed).
    pub fn append(&mut self, other: &TriMesh) {
        let base = self.positions.len() as u32;
        self.positions.extend_from_slice(&other.positions);
        self.triangles
            .extend(other.triangles.iter().map(|t| t.map(|i| i + base)));
    }
}

/// A unit icosphere: an icosahedron subdivided `level` times and projected onto the unit
/// sphere. It has `20 · 4^level` triangles and shares every edge between two of them.
pub fn icosphere(level: u32) -> TriMesh {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut positions: Vec<Vec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
    .collect();
    let mut triangles: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level {
        let mut midpoints: HashMap<(u32, u32), u32> = HashMap::new();
        let mut mid = |a: u32, b: u32, positions: &mut Vec<Vec3>| -> u32 {
            let key = (a.min(b), a.max(b));
            *midpoints.entry(key).or_insert_with(|| {
                positions.push(((positions[a as usize] + positions[b as usize]) * 0.5).normalize());
                positions.len() as u32 - 1
            })
        };
        let mut next = Vec::with_capacity(triangles.len() * 4);
        for [a, b, c] in triangles {
            let ab = mid(a, b, &mut positions);
            let bc = mid(b, c, &mut positions);
            let ca = mid(c, a, &mut positions);
            next.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        triangles = next;
    }
    TriMesh {
        positions,
        triangles,
    }
}

/// A flat `n × n` grid of quads (two triangles each) over `[-1, 1]²` in the plane `z = 0`,
/// facing `+z`. Every interior edge is shared by two triangles, every interior vertex by six.
pub fn grid(n: u32) -> TriMesh {
    let n = n.max(1);
    let mut positions = Vec::with_capacity(((n + 1) * (n + 1)) as usize);
    for j in 0..=n {
        for i in 0..=n {
            positions.push(Vec3::new(
                -1.0 + 2.0 * i as f32 / n as f32,
                -1.0 + 2.0 * j as f32 / n as f32,
                0.0,
            ));
        }
    }
    let mut triangles = Vec::with_capacity((2 * n * n) as usize);
    let id = |i: u32, j: u32| j * (n + 1) + i;
    for j in 0..n {
        for i in 0..n {
            triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    TriMesh {
        positions,
        triangles,
    }
}

/// A fan of `n` triangles around the origin in the plane `z = 0` (a regular `n`-gon of radius
/// 1), facing `+z`. All triangles share the centre vertex; neighbours share an edge.
pub fn fan(n: u32) -> TriMesh {
    let n = n.max(3);
    let mut positions = vec![Vec3::ZERO];
    for k in 0..n {
        let a = std::f32::consts::TAU * k as f32 / n as f32;
        positions.push(Vec3::new(a.cos(), a.sin(), 0.0));
    }
    let triangles = (0..n).map(|k| [0, 1 + k, 1 + (k + 1) % n]).collect();
    TriMesh {
        positions,
        triangles,
    }
}

/// An axis-aligned closed box from `lo` to `hi`, 12 triangles, normals facing outwards.
pub fn cuboid(lo: Vec3, hi: Vec3) -> TriMesh {
    let p = |x: bool, y: bool, z: bool| {
        Vec3::new(
            if x { hi.x } else { lo.x },
            if y { hi.y } else { lo.y },
            if z { hi.z } else { lo.z },
        )
    };
    let positions = vec![
        p(false, false, false),
        p(true, false, false),
        p(true, true, false),
        p(false, true, false),
        p(false, false, true),
        p(true, false, true),
        p(true, true, true),
        p(false, true, true),
    ];
    let triangles = vec![
        [0, 2, 1],
        [0, 3, 2], // z = lo, facing -z
        [4, 5, 6],
        [4, 6, 7], // z = hi, facing +z
        [0, 1, 5],
        [0, 5, 4], // y = lo, facing -y
        [3, 7, 6],
        [3, 6, 2], // y = hi, facing +y
        [0, 4, 7],
        [0, 7, 3], // x = lo, facing -x
        [1, 2, 6],
        [1, 6, 5], // x = hi, facing +x
    ];
    TriMesh {
        positions,
        triangles,
    }
}

pub use crate::rng::SplitMix64;

/// `count` icospheres of subdivision `level` with random radii, scattered in the cube
/// `[-1, 1]³` (they may overlap): the scalable benchmark scene. Triangle count is
/// `count · 20 · 4^level`.
pub fn scattered_spheres(count: u32, level: u32, seed: u64) -> TriMesh {
    let unit = icosphere(level);
    let mut rng = SplitMix64(seed);
    let mut out = TriMesh::default();
    let radius = 0.6 / (count as f32).cbrt();
    for _ in 0..count {
        let c = rng.in_box(Vec3::splat(-1.0), Vec3::splat(1.0));
        let r = radius * (0.5 + rng.next_f32());
        out.append(&unit.clone().transformed(r, c));
    }
    out
}

/// `count` rays in and around the cube of [`scattered_spheres`], for tests that trace the
/// same rays two ways: origins uniform in `[-2, 2]³`, uniform directions, and every other ray
/// a segment of length 0.5 (so that occlusion finds some blocked and some not).
pub fn scattered_rays(count: usize, seed: u64) -> Vec<Ray> {
    let mut rng = SplitMix64(seed);
    (0..count)
        .map(|i| {
            let o = rng.in_box(Vec3::splat(-2.0), Vec3::splat(2.0));
            let d = rng.direction();
            if i % 2 == 0 {
                Ray::new(o, d)
            } else {
                Ray::segment(o, d, 0.0, 0.5)
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn outward(m: &TriMesh, centre: Vec3) -> bool {
        m.triangles.iter().all(|t| {
            let [a, b, c] = t.map(|i| m.positions[i as usize]);
            (b - a).cross(c - a).dot((a + b + c) / 3.0 - centre) > 0.0
        })
    }

    #[test]
    fn icosphere_counts_and_winding() {
        for level in 0..4 {
            let m = icosphere(level);
            assert_eq!(m.triangles.len(), 20 * 4usize.pow(level));
            // Euler: V - E + F = 2 with E = 3F/2 for a closed triangle mesh.
            assert_eq!(m.positions.len(), 2 + m.triangles.len() / 2);
            assert!(outward(&m, Vec3::ZERO));
            assert!(m.positions.iter().all(|p| (p.length() - 1.0).abs() < 1e-6));
        }
    }

    #[test]
    fn cuboid_grid_fan_winding() {
        assert!(outward(
            &cuboid(Vec3::splat(-1.0), Vec3::new(1.0, 2.0, 3.0)),
            Vec3::new(0.0, 0.5, 1.0)
        ));
        for m in [grid(3), fan(7)] {
            assert!(m.triangles.iter().all(|t| {
                let [a, b, c] = t.map(|i| m.positions[i as usize]);
                (b - a).cross(c - a).z > 0.0
            }));
        }
        assert_eq!(grid(3).triangles.len(), 18);
    }

    #[test]
    fn rng_is_deterministic_and_in_range() {
        let (mut a, mut b) = (SplitMix64(7), SplitMix64(7));
        for _ in 0..1000 {
            let x = a.next_f32();
            assert_eq!(x, b.next_f32());
            assert!((0.0..1.0).contains(&x));
            assert!((a.direction().length() - 1.0).abs() < 1e-5);
            b.direction();
        }
    }
}
