//! The meshes of the tessellation series: one closed surface meshed ever finer, so that the
//! triangle count is the only thing that changes.
//!
//! - [`bumpy_sphere`]: a geodesic sphere of any frequency (each icosahedron face cut into
//!   `f²` triangles, [`geodesic_sphere`]) with every vertex moved onto one fixed, smooth,
//!   gently bumped surface ([`bumpy_radius`]); every level samples the same surface, so the
//!   silhouette, the bounds and what each ray passes stay the same while the count grows.
//! - [`subdivide`]: midpoint subdivision without smoothing: each triangle is cut into four
//!   coplanar ones, so a refined mesh (the Stanford bunny) covers exactly the same surface.

use glam::Vec3;
use whitted::mesh::procedural::TriMesh;
use whitted::scene::Mesh;

/// The 12 vertices of the icosahedron (unit length) and its 20 faces, counter-clockwise
/// from outside: the same as `whitted::mesh::procedural::icosphere(0)`.
fn icosahedron() -> TriMesh {
    whitted::mesh::procedural::icosphere(0)
}

/// Triangles of a geodesic sphere of `frequency`: `20 f²`.
pub fn geodesic_triangles(frequency: u32) -> usize {
    20 * frequency as usize * frequency as usize
}

/// The frequency whose geodesic sphere has the triangle count nearest `target` (at least 1).
pub fn frequency_for(target: usize) -> u32 {
    ((target as f64 / 20.0).sqrt().round() as u32).max(1)
}

/// A unit geodesic sphere of `frequency` (at least 1): each face of the icosahedron cut into
/// `frequency²` triangles on a regular grid, every vertex projected onto the unit sphere.
/// Vertices on the icosahedron's edges and corners are shared between faces (computed once,
/// from the edge), so the mesh is closed: `10 f² + 2` vertices, `20 f²` triangles, each edge
/// shared by two, counter-clockwise from outside. Frequency 1 is the icosahedron and 2 is
/// `icosphere(1)`; above that the grid is cut flat, then projected (the icosphere projects
/// after every halving), so the vertices differ from the icosphere's.
pub fn geodesic_sphere(frequency: u32) -> TriMesh {
    let f = frequency.max(1);
    let base = icosahedron();
    let corners = &base.positions;
    // The 30 edges, each once, as (low, high) corner index.
    let mut edges: Vec<(u32, u32)> = base
        .triangles
        .iter()
        .flat_map(|&[a, b, c]| [(a, b), (b, c), (c, a)])
        .map(|(a, b)| (a.min(b), a.max(b)))
        .collect();
    edges.sort_unstable();
    edges.dedup();
    debug_assert_eq!(edges.len(), 30);
    let fu = f as usize;
    let inner_edge = fu - 1;
    let inner_face = (fu.saturating_sub(1) * fu.saturating_sub(2)) / 2;
    let vertex_count = 12 + 30 * inner_edge + 20 * inner_face;
    let mut positions = Vec::with_capacity(vertex_count);
    positions.extend_from_slice(corners);
    let lerp = |a: Vec3, b: Vec3, t: f32| a + (b - a) * t;
    for &(u, v) in &edges {
        let (a, b) = (corners[u as usize], corners[v as usize]);
        for k in 1..f {
            positions.push(lerp(a, b, k as f32 / f as f32).normalize());
        }
    }
    let edge_base = |u: u32, v: u32| -> (usize, bool) {
        let key = (u.min(v), u.max(v));
        let e = edges.binary_search(&key).expect("an icosahedron edge");
        (12 + e * inner_edge, u > v)
    };
    // Row offsets of a face's interior vertices: (i, j) with i, j ≥ 1 and i + j ≤ f − 1.
    let row_start: Vec<usize> = (0..=fu)
        .scan(0usize, |acc, j| {
            let start = *acc;
            if j >= 1 {
                *acc += fu.saturating_sub(1 + j);
            }
            Some(start)
        })
        .collect();
    let mut triangles = Vec::with_capacity(geodesic_triangles(f));
    for (face, &[a, b, c]) in base.triangles.iter().enumerate() {
        let interior = 12 + 30 * inner_edge + face * inner_face;
        let (pa, pb, pc) = (
            corners[a as usize],
            corners[b as usize],
            corners[c as usize],
        );
        for j in 1..fu {
            for i in 1..(fu - j) {
                let p = pa + (pb - pa) * (i as f32 / f as f32) + (pc - pa) * (j as f32 / f as f32);
                positions.push(p.normalize());
            }
        }
        // Vertex (i, j) of this face: a + (b − a)·i/f + (c − a)·j/f.
        let on_edge = |u: u32, v: u32, k: usize| -> u32 {
            let (start, reversed) = edge_base(u, v);
            let k = if reversed { fu - k } else { k };
            (start + k - 1) as u32
        };
        let id = |i: usize, j: usize| -> u32 {
            match (i, j) {
                (0, 0) => a,
                _ if i == fu => b,
                _ if j == fu => c,
                (_, 0) => on_edge(a, b, i),
                (0, _) => on_edge(a, c, j),
                _ if i + j == fu => on_edge(b, c, j),
                _ => (interior + row_start[j] + i - 1) as u32,
            }
        };
        for j in 0..fu {
            for i in 0..(fu - j) {
                triangles.push([id(i, j), id(i + 1, j), id(i, j + 1)]);
                if i + j + 1 < fu {
                    triangles.push([id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
                }
            }
        }
    }
    debug_assert_eq!(positions.len(), vertex_count);
    TriMesh {
        positions,
        triangles,
    }
}

/// Amplitude of the bumps of [`bumpy_radius`], relative to the radius.
pub const BUMP_AMPLITUDE: f32 = 0.1;

/// The radius of the series' surface in unit direction `d`:
/// `1 + 0.1 · sin(4x + 0.5) · sin(4y + 1) · sin(4z + 1.5)`, a sphere with gentle bumps about
/// 1.6 wide, between 0.9 and 1.1: not a perfectly regular ball for the BVH builders, smooth
/// enough that 1000 triangles already follow it closely. It is nearly convex: bounce rays
/// from it leave it (fewer than 1% hit it again).
pub fn bumpy_radius(d: Vec3) -> f32 {
    1.0 + BUMP_AMPLITUDE
        * (4.0 * d.x + 0.5).sin()
        * (4.0 * d.y + 1.0).sin()
        * (4.0 * d.z + 1.5).sin()
}

/// The series' object at `frequency`: the [`geodesic_sphere`] with every vertex moved along
/// its direction onto the surface of [`bumpy_radius`]. Every frequency samples the same
/// surface; the triangle count is `20 f²`.
pub fn bumpy_sphere(frequency: u32) -> TriMesh {
    let mut m = geodesic_sphere(frequency);
    for p in &mut m.positions {
        *p *= bumpy_radius(*p);
    }
    m
}

/// `mesh` with every triangle cut into four at its edges' midpoints, without moving any
/// vertex: the same surface (each new triangle lies in its parent's plane) with four times
/// the triangles. Midpoints of shared edges are shared, so a closed mesh stays closed; normals,
/// where the mesh has them, are interpolated and renormalised. The name and material are kept.
pub fn subdivide(mesh: &Mesh) -> Mesh {
    let n = mesh.positions.len() as u64;
    let key = |a: u32, b: u32| u64::from(a.min(b)) * n + u64::from(a.max(b));
    let mut keys: Vec<u64> = mesh
        .triangles
        .iter()
        .flat_map(|&[a, b, c]| [key(a, b), key(b, c), key(c, a)])
        .collect();
    keys.sort_unstable();
    keys.dedup();
    let mut positions = Vec::with_capacity(mesh.positions.len() + keys.len());
    positions.extend_from_slice(&mesh.positions);
    let mut normals = mesh.normals.as_ref().map(|v| {
        let mut out = Vec::with_capacity(v.len() + keys.len());
        out.extend_from_slice(v);
        out
    });
    for &k in &keys {
        let (a, b) = ((k / n) as usize, (k % n) as usize);
        positions.push((mesh.positions[a] + mesh.positions[b]) * 0.5);
        if let (Some(out), Some(src)) = (normals.as_mut(), mesh.normals.as_ref()) {
            let s = src[a] + src[b];
            out.push(s.try_normalize().unwrap_or(src[a]));
        }
    }
    let mid = |a: u32, b: u32| -> u32 {
        let i = keys
            .binary_search(&key(a, b))
            .expect("every edge has a midpoint");
        (mesh.positions.len() + i) as u32
    };
    let mut triangles = Vec::with_capacity(mesh.triangles.len() * 4);
    for &[a, b, c] in &mesh.triangles {
        let (ab, bc, ca) = (mid(a, b), mid(b, c), mid(c, a));
        triangles.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
    }
    Mesh {
        uvs: None,
        name: mesh.name.clone(),
        positions,
        normals,
        triangles,
        material: mesh.material,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    /// Every undirected edge is used by exactly two triangles, once in each direction: closed
    /// and consistently wound.
    fn closed_and_consistent(triangles: &[[u32; 3]]) -> bool {
        let mut directed: HashMap<(u32, u32), u32> = HashMap::new();
        for &[a, b, c] in triangles {
            for e in [(a, b), (b, c), (c, a)] {
                *directed.entry(e).or_default() += 1;
            }
        }
        directed
            .iter()
            .all(|(&(u, v), &n)| n == 1 && directed.get(&(v, u)) == Some(&1))
    }

    fn outward(m: &TriMesh) -> bool {
        m.triangles.iter().all(|t| {
            let [a, b, c] = t.map(|i| m.positions[i as usize]);
            (b - a).cross(c - a).dot(a + b + c) > 0.0
        })
    }

    #[test]
    fn geodesic_sphere_counts_closure_and_winding() {
        for f in [1, 2, 3, 5, 8] {
            let m = geodesic_sphere(f);
            let f = f as usize;
            assert_eq!(m.triangles.len(), 20 * f * f);
            assert_eq!(m.triangles.len(), geodesic_triangles(f as u32));
            assert_eq!(m.positions.len(), 10 * f * f + 2);
            assert!(closed_and_consistent(&m.triangles), "frequency {f}");
            assert!(outward(&m), "frequency {f}");
            assert!(m.positions.iter().all(|p| (p.length() - 1.0).abs() < 1e-6));
            // No vertex is made twice: the shared edge vertices really are shared.
            let mut q: Vec<[i64; 3]> = m
                .positions
                .iter()
                .map(|p| p.to_array().map(|x| (x * 1e5).round() as i64))
                .collect();
            q.sort_unstable();
            q.dedup();
            assert_eq!(q.len(), m.positions.len(), "frequency {f}");
        }
    }

    #[test]
    fn frequency_two_is_the_first_icosphere() {
        let mut a: Vec<[i64; 3]> = geodesic_sphere(2)
            .positions
            .iter()
            .map(|p| p.to_array().map(|x| (x * 1e4).round() as i64))
            .collect();
        let mut b: Vec<[i64; 3]> = whitted::mesh::procedural::icosphere(1)
            .positions
            .iter()
            .map(|p| p.to_array().map(|x| (x * 1e4).round() as i64))
            .collect();
        a.sort_unstable();
        b.sort_unstable();
        assert_eq!(a, b);
    }

    #[test]
    fn frequency_for_targets() {
        assert_eq!(frequency_for(1000), 7);
        assert_eq!(frequency_for(16_000_000), 894);
        assert_eq!(geodesic_triangles(frequency_for(16_000_000)), 15_984_720);
        assert_eq!(frequency_for(0), 1);
    }

    #[test]
    fn bumpy_sphere_lies_on_one_surface() {
        for f in [3, 7, 20] {
            let m = bumpy_sphere(f);
            assert!(closed_and_consistent(&m.triangles));
            for p in &m.positions {
                let r = p.length();
                assert!((0.9 - 1e-5..=1.1 + 1e-5).contains(&r), "{r}");
                assert!((r - bumpy_radius(*p / r)).abs() < 1e-5);
            }
        }
    }

    #[test]
    fn subdivision_keeps_the_surface_and_quadruples_the_count() {
        let s = geodesic_sphere(3);
        let mesh = Mesh {
            uvs: None,
            name: "s".into(),
            normals: Some(s.positions.clone()),
            positions: s.positions,
            triangles: s.triangles,
            material: 0,
        };
        let r = subdivide(&mesh);
        assert_eq!(r.triangles.len(), 4 * mesh.triangles.len());
        // Euler: V − E + F = 2 stays true, so V = F/2 + 2.
        assert_eq!(r.positions.len(), r.triangles.len() / 2 + 2);
        assert!(closed_and_consistent(&r.triangles));
        assert_eq!(r.normals.as_ref().unwrap().len(), r.positions.len());
        // Every child lies in its parent's plane and inside it: the four children of parent k
        // are 4k..4k+4, their corners are the parent's corners or its edges' midpoints.
        for (k, &[a, b, c]) in mesh.triangles.iter().enumerate() {
            let [pa, pb, pc] = [a, b, c].map(|i| mesh.positions[i as usize]);
            let n = (pb - pa).cross(pc - pa);
            let area: f32 = (0..4)
                .map(|q| {
                    let t = r.triangles[4 * k + q].map(|i| r.positions[i as usize]);
                    for p in t {
                        assert!((p - pa).dot(n).abs() < 1e-6);
                    }
                    let m = (t[1] - t[0]).cross(t[2] - t[0]);
                    assert!(m.dot(n) > 0.0, "winding kept");
                    m.length()
                })
                .sum();
            assert!((area - n.length()).abs() < 1e-5 * n.length().max(1e-3));
        }
    }
}
