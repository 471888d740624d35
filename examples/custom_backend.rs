//! Plugging your own intersector into whitted.
//!
//! `MedianBvh` is a deliberately small bounding volume hierarchy (median splits, a binary tree,
//! a stack traversal) built over the scene's triangles, using whitted's public watertight
//! ray/triangle test for the leaves. The renderer only ever talks to the `Intersector` trait,
//! so this is all it takes to render with your own acceleration structure: report hits with
//! `geom_id` = mesh index, `prim_id` = triangle index and Embree-convention barycentrics.
//!
//! Run: `cargo run --release --example custom_backend [scene.toml]` (writes
//! `custom_backend.png`; with no argument it renders the built-in scene).

use glam::Vec3;
use std::time::{Duration, Instant};
use whitted::accel::watertight::ShearedRay;
use whitted::accel::{BuildStats, Geometry, Intersector, TriangleSoup};
use whitted::{Hit, Ray};

/// A node: a box and either two children or a run of triangles.
struct Node {
    lo: Vec3,
    hi: Vec3,
    /// Leaf: first triangle and count. Inner: index of the left child (right is `left + 1`)
    /// and count 0.
    first: u32,
    count: u32,
}

/// A median-split BVH over triangle soup.
pub struct MedianBvh {
    nodes: Vec<Node>,
    tris: Vec<[Vec3; 3]>,
    ids: Vec<(u32, u32)>,
    build_time: Duration,
}

impl MedianBvh {
    /// Builds the tree over every triangle of `meshes`.
    pub fn build(meshes: &[Geometry<'_>]) -> Self {
        let start = Instant::now();
        // Every triangle with area, with its (mesh, triangle) ids: the library's helper.
        let TriangleSoup {
            triangles: tris,
            ids,
            ..
        } = TriangleSoup::new(meshes);
        let mut order: Vec<u32> = (0..tris.len() as u32).collect();
        let mut nodes = vec![Node {
            lo: Vec3::ZERO,
            hi: Vec3::ZERO,
            first: 0,
            count: 0,
        }];
        Self::split(&tris, &mut order, 0, 0, &mut nodes);
        let tris_sorted = order.iter().map(|&i| tris[i as usize]).collect();
        let ids_sorted = order.iter().map(|&i| ids[i as usize]).collect();
        Self {
            nodes,
            tris: tris_sorted,
            ids: ids_sorted,
            build_time: start.elapsed(),
        }
    }

    fn split(
        tris: &[[Vec3; 3]],
        order: &mut [u32],
        offset: u32,
        node: usize,
        nodes: &mut Vec<Node>,
    ) {
        let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
        for &i in order.iter() {
            for p in tris[i as usize] {
                lo = lo.min(p);
                hi = hi.max(p);
            }
        }
        nodes[node].lo = lo;
        nodes[node].hi = hi;
        if order.len() <= 4 {
            nodes[node].first = offset;
            nodes[node].count = order.len() as u32;
            return;
        }
        // Split at the median centroid along the longest axis.
        let axis = (hi - lo).max_position();
        let mid = order.len() / 2;
        let centroid = |i: &u32| tris[*i as usize].iter().map(|p| p[axis]).sum::<f32>();
        order.select_nth_unstable_by(mid, |a, b| centroid(a).total_cmp(&centroid(b)));
        let left = nodes.len();
        nodes.push(Node {
            lo,
            hi,
            first: 0,
            count: 0,
        });
        nodes.push(Node {
            lo,
            hi,
            first: 0,
            count: 0,
        });
        nodes[node].first = left as u32;
        let (a, b) = order.split_at_mut(mid);
        Self::split(tris, a, offset, left, nodes);
        Self::split(tris, b, offset + mid as u32, left + 1, nodes);
    }

    /// Slab test, conservative: widened by a few ulps so rays through box faces still enter.
    fn enters(n: &Node, o: Vec3, inv: Vec3, tmax: f32) -> bool {
        let t1 = (n.lo - o) * inv;
        let t2 = (n.hi - o) * inv;
        // NaN (0 · inf, a ray in a face's plane) must count as inside: min/max ignore NaN.
        let near = t1.min(t2).max_element().max(0.0);
        let far = t1.max(t2).min_element().min(tmax) * (1.0 + 4.0 * f32::EPSILON);
        near <= far
    }

    /// Visits leaves along `ray`, calling `leaf(triangle index, tmax so far)`; `leaf` returns
    /// a new tmax (or the old one) and `true` to stop.
    fn traverse(&self, ray: &Ray, mut leaf: impl FnMut(usize, f32) -> (f32, bool)) {
        let inv = ray.dir.recip();
        let mut tmax = ray.tmax;
        let mut stack = [0u32; 64];
        let mut sp = 1;
        while sp > 0 {
            sp -= 1;
            let n = &self.nodes[stack[sp] as usize];
            if !Self::enters(n, ray.origin, inv, tmax) {
                continue;
            }
            if n.count > 0 {
                for i in n.first..n.first + n.count {
                    let (t, stop) = leaf(i as usize, tmax);
                    tmax = t;
                    if stop {
                        return;
                    }
                }
            } else if sp + 2 <= stack.len() {
                stack[sp] = n.first;
                stack[sp + 1] = n.first + 1;
                sp += 2;
            }
        }
    }
}

impl Intersector for MedianBvh {
    fn name(&self) -> &str {
        "median-bvh (example)"
    }

    fn stats(&self) -> BuildStats {
        BuildStats {
            build_time: self.build_time,
            memory_bytes: self.nodes.len() * std::mem::size_of::<Node>() + self.tris.len() * 44,
            triangles: self.tris.len(),
        }
    }

    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let s = ShearedRay::new(ray);
        let mut best = None;
        self.traverse(ray, |i, tmax| {
            let [a, b, c] = self.tris[i];
            match s.intersect_until(a, b, c, tmax) {
                Some(h) if best.is_none() || h.t < tmax => {
                    best = Some((i, h));
                    (h.t, false)
                }
                _ => (tmax, false),
            }
        });
        // The library builds the hit record (normal from the winding) from the test's result.
        best.map(|(i, h)| h.into_hit(self.tris[i], self.ids[i]))
    }

    fn occluded(&self, ray: &Ray) -> bool {
        let s = ShearedRay::new(ray);
        let mut hit = false;
        self.traverse(ray, |i, tmax| {
            let [a, b, c] = self.tris[i];
            hit = s.intersect(a, b, c).is_some();
            (tmax, hit)
        });
        hit
    }
}

#[allow(dead_code)]
fn main() -> anyhow::Result<()> {
    let scene = match std::env::args().nth(1) {
        Some(path) => whitted::scene::load(std::path::Path::new(&path))?.scene,
        None => whitted::scene::default_scene(),
    };
    let bvh = MedianBvh::build(&scene.geometries());
    let out = whitted::render::render(&scene, &bvh, &whitted::render::RenderOptions::default())?;
    out.film.write(
        std::path::Path::new("custom_backend.png"),
        scene.render.exposure,
    )?;
    println!(
        "rendered {} triangles with the '{}' backend: {} rays in {:.2?} -> custom_backend.png",
        bvh.stats().triangles,
        bvh.name(),
        out.counts.total(),
        out.render_time
    );
    Ok(())
}
