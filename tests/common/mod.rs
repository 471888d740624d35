//! Helpers shared by the integration tests: shared meshes, ray sets, backend lists.
#![allow(dead_code)]

use glam::Vec3;
use std::path::PathBuf;
use whitted::accel::{self, Backend, BackendKind, EmbreeOptions, Geometry, Intersector};
use whitted::mesh::procedural::{SplitMix64, TriMesh};
use whitted::Ray;

/// Whether `WHITTED_REQUIRE_SHARED=1` is set: then a missing `../shared/scenes/meshes` fails
/// the tests that need it instead of skipping them, so that a machine that is meant to have
/// the shared meshes cannot pass by silently testing less.
pub fn require_shared() -> bool {
    std::env::var_os("WHITTED_REQUIRE_SHARED").is_some_and(|v| v == "1")
}

/// `../shared/scenes/meshes` next to the repository, if it is there. Panics instead of
/// returning `None` under `WHITTED_REQUIRE_SHARED=1`.
pub fn shared_meshes() -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/scenes/meshes");
    if p.is_dir() {
        Some(p)
    } else if require_shared() {
        panic!(
            "WHITTED_REQUIRE_SHARED=1 but {} is not a folder: put the shared meshes there, or \
             unset WHITTED_REQUIRE_SHARED to skip the tests that need them",
            p.display()
        );
    } else {
        None
    }
}

/// Loads positions and triangles of a shared OBJ (all objects merged), or `None` (with a
/// message) when `../shared/scenes/meshes` is absent (a panic under `WHITTED_REQUIRE_SHARED=1`).
pub fn shared_obj(name: &str) -> Option<TriMesh> {
    let Some(dir) = shared_meshes() else {
        eprintln!("skipped {name}: ../shared/scenes/meshes is absent");
        return None;
    };
    let opts = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    let (models, _) = tobj::load_obj(dir.join(name), &opts).expect("shared OBJ loads");
    let mut out = TriMesh::default();
    for m in models {
        let base = out.positions.len() as u32;
        out.positions.extend(
            m.mesh
                .positions
                .chunks(3)
                .map(|p| Vec3::new(p[0], p[1], p[2])),
        );
        out.triangles.extend(
            m.mesh
                .indices
                .chunks(3)
                .map(|t| [t[0] + base, t[1] + base, t[2] + base]),
        );
    }
    // Drop degenerate triangles as the scene loader does: no backend ever sees them.
    let pos = out.positions.clone();
    out.triangles.retain(|t| {
        let [a, b, c] = t.map(|i| pos[i as usize]);
        t[0] != t[1] && t[1] != t[2] && t[0] != t[2] && (b - a).cross(c - a).length_squared() > 0.0
    });
    Some(out)
}

pub fn geometry<'a>(name: &'a str, m: &'a TriMesh) -> Geometry<'a> {
    Geometry {
        filter: None,
        name,
        positions: &m.positions,
        triangles: &m.triangles,
    }
}

pub fn bounds(m: &TriMesh) -> (Vec3, Vec3) {
    m.positions.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    )
}

/// The fast backends under test, each with a label.
pub fn fast_backends(meshes: &[Geometry<'_>]) -> Vec<Box<dyn Intersector>> {
    let robust = Backend::embree(EmbreeOptions {
        robust: true,
        ..Default::default()
    });
    [
        Backend::default(),
        robust,
        Backend::new(BackendKind::ObvhsBvh2),
        Backend::new(BackendKind::ObvhsCwbvh),
    ]
    .into_iter()
    .map(|b| accel::build(b, meshes).unwrap())
    .collect()
}

/// Pinhole camera rays from 1.5 bounding-box diagonals away, looking at the centre.
pub fn camera_rays(lo: Vec3, hi: Vec3, n: u32, from: Vec3) -> Vec<Ray> {
    let centre = (lo + hi) * 0.5;
    let diag = (hi - lo).length();
    let eye = centre + from.normalize() * 1.5 * diag;
    let cam = whitted::scene::Camera {
        position: eye,
        look_at: centre,
        up: Vec3::Y,
        fov_y_degrees: 45.0,
        width: n,
        height: n,
    };
    let f = cam.frame().expect("camera frame");
    (0..n * n)
        .map(|i| f.ray((i % n) as f32 + 0.5, (i / n) as f32 + 0.5))
        .collect()
}

/// Rays from uniform points inside the box in uniform directions.
pub fn random_rays(lo: Vec3, hi: Vec3, n: usize, seed: u64) -> Vec<Ray> {
    let mut rng = SplitMix64(seed);
    (0..n)
        .map(|_| Ray::new(rng.in_box(lo, hi), rng.direction()))
        .collect()
}

/// Edges used by two or more triangles, and vertices all of whose edges are such: the places
/// where a watertight test must hit one of the neighbours.
pub fn interior_edges_and_vertices(m: &TriMesh) -> (Vec<(u32, u32)>, Vec<u32>) {
    use std::collections::HashMap;
    let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
    for t in &m.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *edges.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    let mut boundary_vertex = vec![false; m.positions.len()];
    for (&(a, b), &n) in &edges {
        if n < 2 {
            boundary_vertex[a as usize] = true;
            boundary_vertex[b as usize] = true;
        }
    }
    let mut shared: Vec<(u32, u32)> = edges
        .iter()
        .filter(|&(_, &n)| n >= 2)
        .map(|(&e, _)| e)
        .collect();
    shared.sort_unstable();
    let mut used = vec![false; m.positions.len()];
    for t in &m.triangles {
        for &i in t {
            used[i as usize] = true;
        }
    }
    let vertices = (0..m.positions.len() as u32)
        .filter(|&i| used[i as usize] && !boundary_vertex[i as usize])
        .collect();
    (shared, vertices)
}

/// Rays from outside the bounding box aimed exactly at interior vertices and at midpoints of
/// shared edges (so they pass through them up to float rounding); `t = 1` is the target.
/// Even-numbered rays aim at vertices, odd-numbered ones at edges.
///
/// Left out, because there a hit and a miss are both right: boundary edges, and targets that
/// the ray may only graze. A ray is kept only if it crosses every triangle around its target
/// from the same side and at least 0.1 (in cosine, about 6°) away from parallel; otherwise it
/// can touch the surface at a silhouette vertex or edge and nowhere else, and near grazing
/// incidence the distance t is ill-conditioned for any float triangle test.
pub fn vertex_edge_rays(m: &TriMesh, n: usize, seed: u64) -> Vec<Ray> {
    use std::collections::HashMap;
    let (lo, hi) = bounds(m);
    let centre = (lo + hi) * 0.5;
    let r = (hi - lo).length();
    let (edges, vertices) = interior_edges_and_vertices(m);
    assert!(
        !edges.is_empty() && !vertices.is_empty(),
        "mesh has no interior edges and vertices"
    );
    // Unit normals of the triangles around each vertex and each edge.
    let mut around_vertex: HashMap<u32, Vec<Vec3>> = HashMap::new();
    let mut around_edge: HashMap<(u32, u32), Vec<Vec3>> = HashMap::new();
    for t in &m.triangles {
        let [a, b, c] = t.map(|i| m.positions[i as usize]);
        let normal = (b - a).cross(c - a).normalize_or_zero();
        for k in 0..3 {
            around_vertex.entry(t[k]).or_default().push(normal);
            let (u, v) = (t[k], t[(k + 1) % 3]);
            around_edge
                .entry((u.min(v), u.max(v)))
                .or_default()
                .push(normal);
        }
    }
    let crosses = |normals: &[Vec3], dir: Vec3| {
        let d = dir.normalize();
        normals.iter().all(|nrm| nrm.dot(d) >= 0.1) || normals.iter().all(|nrm| nrm.dot(d) <= -0.1)
    };
    let mut rng = SplitMix64(seed);
    let mut rays = Vec::with_capacity(n);
    let mut tries = 0;
    while rays.len() < n {
        tries += 1;
        assert!(
            tries <= 100 * n,
            "too few vertices and edges that a ray crosses"
        );
        let (target, normals) = if rays.len() % 2 == 0 {
            let i = vertices[(rng.next_u64() % vertices.len() as u64) as usize];
            (m.positions[i as usize], &around_vertex[&i])
        } else {
            let e = edges[(rng.next_u64() % edges.len() as u64) as usize];
            let (a, b) = (m.positions[e.0 as usize], m.positions[e.1 as usize]);
            ((a + b) * 0.5, &around_edge[&e])
        };
        let o = centre + rng.direction() * r;
        if crosses(normals, target - o) {
            rays.push(Ray::new(o, target - o));
        }
    }
    rays
}

use whitted::scene::{Attenuation, Camera, Light, Material, Mesh, RenderSettings, Scene};

/// A quad `c ± u ± v` as two triangles, facing `u × v`.
pub fn quad(name: &str, c: Vec3, u: Vec3, v: Vec3, material: u32) -> Mesh {
    Mesh {
        uvs: None,
        name: name.into(),
        positions: vec![c - u - v, c + u - v, c + u + v, c - u + v],
        normals: None,
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        material,
    }
}

/// A material with only the given coefficients non-zero.
pub fn material(name: &str) -> Material {
    Material {
        textures: Default::default(),
        name: name.into(),
        ka: 0.0,
        kd: 0.0,
        ks: 0.0,
        shininess: 1.0,
        diffuse_color: Vec3::ONE,
        specular_color: Vec3::ONE,
        kr: 0.0,
        kt: 0.0,
        ior: 1.0,
        emission: Vec3::ZERO,
    }
}

pub fn point_light(position: Vec3, intensity: f32, attenuation: Attenuation) -> Light {
    Light {
        name: format!("light@{position}"),
        position,
        intensity: Vec3::splat(intensity),
        attenuation,
        shadows: true,
        ..Default::default()
    }
}

pub fn camera(position: Vec3, look_at: Vec3, up: Vec3, fov: f32, w: u32, h: u32) -> Camera {
    Camera {
        position,
        look_at,
        up,
        fov_y_degrees: fov,
        width: w,
        height: h,
    }
}

/// A scene with one sample per pixel, no antialiasing jitter, seed 0.
pub fn scene(
    camera: Camera,
    lights: Vec<Light>,
    materials: Vec<Material>,
    meshes: Vec<Mesh>,
) -> Scene {
    Scene {
        camera,
        ambient: Vec3::ZERO,
        lights,
        materials,
        meshes,
        render: RenderSettings {
            spp: 1,
            max_depth: 5,
            ..Default::default()
        },
    }
}

/// Renders with the default options on the given backend.
pub fn render_with(s: &Scene, kind: BackendKind) -> whitted::render::RenderOutput {
    let backend = Backend {
        kind,
        ..s.render.backend
    };
    let accel = accel::build(backend, &s.geometries()).expect("build");
    render_on_every_isa(
        s,
        accel.as_ref(),
        &whitted::render::RenderOptions::default(),
    )
    .expect("render")
}

/// Renders `s` once on every instruction set this CPU runs (the vector paths and the
/// baseline fallback, `whitted::integrator::Isa`), asserts that the images (and their
/// layers) are the same bit for bit and the ray counts equal, and returns the render on the
/// best one. So every test that renders through this checks the fallback too.
pub fn render_on_every_isa(
    s: &Scene,
    accel: &dyn whitted::accel::Intersector,
    opts: &whitted::render::RenderOptions<'_>,
) -> Result<whitted::render::RenderOutput, whitted::render::RenderError> {
    use whitted::integrator::Isa;
    let best = Isa::detected();
    let mut first: Option<whitted::render::RenderOutput> = None;
    for isa in Isa::ALL.into_iter().rev().filter(|&i| i <= best) {
        let o = whitted::render::RenderOptions {
            isa: Some(isa),
            ..*opts
        };
        let out = whitted::render::render(s, accel, &o)?;
        assert_eq!(
            out.isa, isa,
            "the render ran on the instruction set it was asked for"
        );
        if let Some(f) = &first {
            let bits = |o: &whitted::render::RenderOutput| {
                let mut v: Vec<u32> = o
                    .film
                    .rgb
                    .iter()
                    .flat_map(|c| c.to_array())
                    .map(f32::to_bits)
                    .collect();
                if let Some(a) = &o.film.aovs {
                    v.extend(a.depth.iter().map(|d| d.to_bits()));
                    v.extend(a.normal.iter().flat_map(|c| c.to_array()).map(f32::to_bits));
                    v.extend(a.albedo.iter().flat_map(|c| c.to_array()).map(f32::to_bits));
                }
                v
            };
            assert!(
                bits(f) == bits(&out),
                "{isa} renders a different image than {}",
                f.isa
            );
            assert_eq!(
                f.counts, out.counts,
                "{isa} traces other rays than {}",
                f.isa
            );
        } else {
            first = Some(out);
        }
    }
    Ok(first.expect("the baseline always runs"))
}
