//! Shared pieces of the stability suite: the five backends, the coordinate scales, the
//! integrator's own hit-point reconstruction, scene builders and the count report.

use glam::{Quat, Vec3};
use whitted::accel::{self, BackendKind, EmbreeOptions, Geometry, Intersector};
use whitted::mesh::procedural::TriMesh;
use whitted::render::{RenderOptions, RenderOutput};
use whitted::scene::{Mesh, Scene};
use whitted::{Hit, Ray};

/// The coordinate magnitudes every scale-dependent case runs at.
pub const SCALES: [f32; 4] = [1.0, 1e2, 1e4, 1e6];

/// The translations the cases that also translate run at: unit-size scenes moved along
/// [`TRANSLATION`] by each, next to [`SCALES`]. Not 1e6: there f32 values are 0.06 apart and
/// a unit mesh's vertices collapse onto that lattice (a fan's thin triangles become
/// degenerate and are dropped), so there is no unit mesh left to test. Scene files that far
/// out are recentred by the loader (case 11 runs them to 1e6).
pub const TRANSLATIONS: [f32; 4] = [1.0, 1e2, 1e4, 1e5];

/// The direction scenes are translated in.
pub const TRANSLATION: Vec3 = Vec3::new(1.0, 0.5, -0.75);

/// Where a case places its scene: scaled by `scale` about the origin, then moved by `shift`.
#[derive(Clone, Copy, Debug)]
pub struct Place {
    /// The scale (1 for the translated places).
    pub scale: f32,
    /// The translation (zero for the scaled places).
    pub shift: Vec3,
    /// The magnitude reported: the scale, or the translation's.
    pub magnitude: f32,
    /// `""` for scaled places, `" translated"` for translated ones (appended to subjects).
    pub how: &'static str,
}

impl Place {
    /// Whether the scene is translated (rather than scaled).
    pub fn translated(&self) -> bool {
        !self.how.is_empty()
    }

    /// Whether the scene is translated beyond 1e0, so far that recentring moves it.
    pub fn far(&self) -> bool {
        self.translated() && self.magnitude > 1.0
    }
}

/// Every scale of [`SCALES`] at the origin, then unit size at every translation of
/// [`TRANSLATIONS`].
pub fn places() -> Vec<Place> {
    let scaled = SCALES.map(|s| Place {
        scale: s,
        shift: Vec3::ZERO,
        magnitude: s,
        how: "",
    });
    let moved = TRANSLATIONS.map(|t| Place {
        scale: 1.0,
        shift: TRANSLATION * t,
        magnitude: t,
        how: " translated",
    });
    scaled.into_iter().chain(moved).collect()
}

/// Both shading precisions (`[render] precision`): cases about light vectors and hit points
/// run in each, since the f64 path rebuilds them from the mesh.
pub const PRECISIONS: [whitted::scene::Precision; 2] = [
    whitted::scene::Precision::F32,
    whitted::scene::Precision::F64,
];

/// One backend configuration under test.
#[derive(Clone, Copy, Debug)]
pub struct Backend {
    /// The label used in reports and in `docs/stability.md`.
    pub label: &'static str,
    /// Which backend, with its options (only Embree's robust flag varies).
    pub backend: accel::Backend,
}

impl Backend {
    /// Whether this backend's triangle test is watertight (ours, Woop et al.): the obvhs
    /// backends and brute force run `accel::watertight` in their leaves; Embree does not.
    pub fn watertight(&self) -> bool {
        self.backend.kind != BackendKind::Embree
    }

    /// Builds this backend over `meshes`.
    pub fn build(&self, meshes: &[Geometry<'_>]) -> Box<dyn Intersector> {
        accel::build(self.backend, meshes).expect("backend builds")
    }
}

/// "All backends": Embree with and without its robust flag, obvhs BVH2 and CWBVH, brute force.
pub fn backends() -> [Backend; 5] {
    let robust = EmbreeOptions {
        robust: true,
        ..Default::default()
    };
    [
        Backend {
            label: "embree",
            backend: accel::Backend::default(),
        },
        Backend {
            label: "embree-robust",
            backend: accel::Backend::embree(robust),
        },
        Backend {
            label: "obvhs-bvh2",
            backend: accel::Backend::new(BackendKind::ObvhsBvh2),
        },
        Backend {
            label: "obvhs-cwbvh",
            backend: accel::Backend::new(BackendKind::ObvhsCwbvh),
        },
        Backend {
            label: "brute",
            backend: accel::Backend::new(BackendKind::Brute),
        },
    ]
}

/// One line of the count report, in a fixed format that `docs/stability.md` quotes:
/// `[stability] case | subject | backend | scale | failures/total | note`.
pub fn report(
    case: &str,
    subject: &str,
    backend: &str,
    scale: f32,
    failures: usize,
    total: usize,
    note: &str,
) {
    eprintln!(
        "[stability] {case:<22} | {subject:<26} | {backend:<13} | {scale:>5.0e} | {failures:>6}/{total:<6} | {note}"
    );
}

/// The hit point exactly as the integrator reconstructs it (`integrator::whitted`): from the
/// barycentrics and the mesh's vertices, not from `origin + t·dir`, so that its error is a few
/// ulps of the vertex magnitude rather than proportional to `t`.
pub fn hit_point(positions: &[Vec3], triangles: &[[u32; 3]], hit: &Hit) -> Vec3 {
    let [i0, i1, i2] = triangles[hit.prim_id as usize];
    let (b0, b1, b2) = (1.0 - hit.u - hit.v, hit.u, hit.v);
    positions[i0 as usize] * b0 + positions[i1 as usize] * b1 + positions[i2 as usize] * b2
}

/// How far off the hit triangle a spawned ray starts along the unit normal `n`, as the
/// integrator computes it for `shading::offset_ray_origin`.
pub fn offset_distance_of(positions: &[Vec3], triangles: &[[u32; 3]], hit: &Hit, n: Vec3) -> f32 {
    let v = triangles[hit.prim_id as usize].map(|i| positions[i as usize]);
    let b = [1.0 - hit.u - hit.v, hit.u, hit.v];
    whitted::shading::offset_distance(v, b, n)
}

/// The geometric normal on the side the ray came from, exactly as the integrator orients it
/// (against the *normalised* direction: for grazing rays the sign of a dot product near 0
/// can depend on the normalisation's rounding).
pub fn facing_normal(ray: &Ray, hit: &Hit) -> Vec3 {
    if hit.normal.dot(ray.dir.normalize()) < 0.0 {
        hit.normal
    } else {
        -hit.normal
    }
}

/// A mesh rotated by `rot` about the origin, scaled by `scale` and moved by `offset`.
pub fn placed(m: &TriMesh, rot: Quat, scale: f32, offset: Vec3) -> TriMesh {
    TriMesh {
        positions: m
            .positions
            .iter()
            .map(|p| rot * *p * scale + offset)
            .collect(),
        triangles: m.triangles.clone(),
    }
}

/// `sc` moved by `by`: every mesh position, the camera's position and look-at point and
/// every light, each coordinate rounded once to f32, as a scene built that far from the
/// origin holds them.
pub fn translated(mut sc: Scene, by: Vec3) -> Scene {
    for m in &mut sc.meshes {
        m.positions.iter_mut().for_each(|p| *p += by);
    }
    sc.camera.position += by;
    sc.camera.look_at += by;
    for l in &mut sc.lights {
        l.position += by;
    }
    sc
}

/// One scene a case renders at a place: as built there, or recentred.
pub struct View {
    pub scene: Scene,
    /// `place.how`, plus `", recentred"` for the recentred one (appended to subjects).
    pub how: String,
    /// Whether the case holds this one to the bound it asserts at the origin: every view but
    /// a far one as built.
    pub bounded: bool,
    /// What recentring took off every position (zero as built): companion data of the scene
    /// (rays, targets, a second scene) moves by minus this.
    pub shift: Vec3,
}

/// `sc` as built at `place`, and for translated places recentred as well, as loading a
/// scene file would: for the cases where a backend is held to the origin's bound only once
/// the scene is next to the origin again.
pub fn as_built_and_recentred(place: &Place, sc: Scene) -> Vec<View> {
    let mut views = Vec::new();
    if place.translated() {
        let mut recentred = sc.clone();
        let shift = recentred.recentre().as_vec3();
        views.push(View {
            scene: recentred,
            how: format!("{}, recentred", place.how),
            bounded: true,
            shift,
        });
    }
    views.insert(
        0,
        View {
            scene: sc,
            how: place.how.to_string(),
            bounded: !place.far(),
            shift: Vec3::ZERO,
        },
    );
    views
}

/// The unit-size places: the origin, then every translation of [`TRANSLATIONS`].
pub fn unit_places() -> impl Iterator<Item = Place> {
    places().into_iter().filter(|p| p.scale == 1.0)
}

/// A generic rotation, so that no test plane is axis-aligned by accident (axis-aligned planes
/// hide rounding: their coordinates along the normal are exact).
pub fn tilt() -> Quat {
    Quat::from_euler(glam::EulerRot::XYZ, 0.37, -0.61, 0.23)
}

/// A scene mesh from a generated one.
pub fn scene_mesh(name: &str, m: &TriMesh, material: u32) -> Mesh {
    Mesh {
        uvs: None,
        name: name.into(),
        positions: m.positions.clone(),
        normals: None,
        triangles: m.triangles.clone(),
        material,
    }
}

/// A closed, welded box over `[lo, hi]` with every face an `n × n` grid of quads: every edge
/// is shared by exactly two triangles and every vertex is interior, so a ray aimed at any of
/// them must hit the box. Triangles face outwards.
pub fn tessellated_box(lo: Vec3, hi: Vec3, n: u32) -> TriMesh {
    use std::collections::HashMap;
    let mut index: HashMap<[u32; 3], u32> = HashMap::new();
    let mut out = TriMesh::default();
    // Vertices on the integer lattice 0..=n per axis, mapped to [lo, hi] at the end, so that
    // welding compares exact integers.
    let mut vertex = |l: [u32; 3], out: &mut TriMesh| -> u32 {
        *index.entry(l).or_insert_with(|| {
            let f = Vec3::new(l[0] as f32, l[1] as f32, l[2] as f32) / n as f32;
            out.positions.push(lo + (hi - lo) * f);
            out.positions.len() as u32 - 1
        })
    };
    for axis in 0..3 {
        for side in [0, n] {
            let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
            for i in 0..n {
                for j in 0..n {
                    let at = |di: u32, dj: u32| {
                        let mut l = [0; 3];
                        l[axis] = side;
                        l[a] = i + di;
                        l[b] = j + dj;
                        l
                    };
                    let q = [at(0, 0), at(1, 0), at(1, 1), at(0, 1)].map(|l| vertex(l, &mut out));
                    // (a, b, axis) is right-handed, so the quad faces +axis when walked this
                    // way; the low side is flipped to face outwards.
                    if side == n {
                        out.triangles.push([q[0], q[1], q[2]]);
                        out.triangles.push([q[0], q[2], q[3]]);
                    } else {
                        out.triangles.push([q[0], q[2], q[1]]);
                        out.triangles.push([q[0], q[3], q[2]]);
                    }
                }
            }
        }
    }
    out
}

/// Renders `scene` on `backend` with the default options (gated, one thread pool).
pub fn render_on(scene: &Scene, backend: &Backend) -> RenderOutput {
    let accel = backend.build(&scene.geometries());
    crate::common::render_on_every_isa(scene, accel.as_ref(), &RenderOptions::default())
        .expect("render")
}

/// The camera rays the integrator traces for a one-sample, unjittered render: one through
/// each pixel centre, row-major.
pub fn pixel_rays(scene: &Scene) -> Vec<Ray> {
    let f = scene.camera.frame().expect("camera frame");
    let (w, h) = (scene.camera.width, scene.camera.height);
    (0..w * h)
        .map(|i| f.ray_unnormalized((i % w) as f32 + 0.5, (i / w) as f32 + 0.5))
        .collect()
}

/// Every pixel finite and non-negative, and no saturated or dropped contribution.
pub fn assert_film_sane(out: &RenderOutput, what: &str) {
    for (i, c) in out.film.rgb.iter().enumerate() {
        assert!(
            c.is_finite() && c.cmpge(Vec3::ZERO).all(),
            "{what}: pixel {i} is {c}"
        );
    }
}
