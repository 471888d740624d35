//! The procedural scaling series ([`SeriesKind`]), size by size, builds and throughput only:
//!
//! - scattered icospheres ([`series_scene`], [`run_series`]): triangle count and depth
//!   complexity grow together;
//! - one bumpy sphere tessellated ever finer ([`sphere_scene`], [`run_sphere_series`]) and the
//!   bunny scene refined by midpoint subdivision ([`refined`], [`run_bunny_series`]): only the
//!   triangle count changes.
//!
//! Before each size the series checks that the mesh and the structures of every subject fit
//! in the memory the machine has available now (`MemAvailable`, which counts what other
//! processes hold), from what each subject took per triangle at the previous size, and leaves
//! out, with a message, what would not fit ([`plan`]).

use super::tessellation::{bumpy_sphere, frequency_for, subdivide};
use super::{run_scene, BenchError, BenchOptions, Mode, SceneResult, Series, SeriesKind, Subject};
use crate::machine::{bytes_text, mem_available};
use glam::Vec3;
use std::collections::HashMap;
use std::path::Path;
use std::rc::Rc;
use whitted::mesh::procedural::scattered_spheres;
use whitted::scene::{Attenuation, Camera, Light, Material, Mesh, RenderSettings, Scene};

/// Subdivision level of the scattered series' spheres (1280 triangles each).
const SERIES_LEVEL: u32 = 3;

/// A procedural scene around one mesh: seen from `eye` towards the origin (45°, 512²), one
/// point light with shadows, matte material, one sample per pixel, no bounces.
fn procedural_scene(name: String, mesh: whitted::mesh::procedural::TriMesh, eye: Vec3) -> Scene {
    Scene {
        camera: Camera {
            position: eye,
            look_at: Vec3::ZERO,
            up: Vec3::Y,
            fov_y_degrees: 45.0,
            width: 512,
            height: 512,
        },
        ambient: Vec3::ZERO,
        lights: vec![Light {
            name: "key".into(),
            position: Vec3::new(2.0, 3.0, 3.0),
            intensity: Vec3::splat(10.0),
            attenuation: Attenuation::INVERSE_SQUARE,
            shadows: true,
            ..Default::default()
        }],
        materials: vec![Material::default()],
        meshes: vec![Mesh {
            uvs: None,
            name,
            positions: mesh.positions,
            normals: None,
            triangles: mesh.triangles,
            material: 0,
        }],
        render: RenderSettings {
            spp: 1,
            max_depth: 0,
            ..Default::default()
        },
    }
}

/// The scattered series' scene of about `target_triangles` triangles: icospheres of 1280
/// triangles scattered in `[-1, 1]³` (`procedural::scattered_spheres`), seen from the front,
/// one point light with shadows, matte material, one sample per pixel, no bounces.
pub fn series_scene(target_triangles: usize, seed: u64) -> Scene {
    let per = 20 * 4usize.pow(SERIES_LEVEL);
    let count = (target_triangles as f64 / per as f64).round().max(1.0) as u32;
    let mesh = scattered_spheres(count, SERIES_LEVEL, seed);
    procedural_scene(format!("spheres-{count}"), mesh, Vec3::new(0.0, 0.4, 3.6))
}

/// The sphere series' scene of about `target_triangles` triangles: the bumpy sphere
/// (`tessellation::bumpy_sphere`) at the frequency nearest the target (`20 f²` triangles),
/// filling most of the frame, with the scattered series' light, material and settings. Every
/// size has the same camera and light and the same surface.
pub fn sphere_scene(target_triangles: usize) -> Scene {
    let mesh = bumpy_sphere(frequency_for(target_triangles));
    let n = mesh.triangles.len();
    procedural_scene(format!("sphere-{n}"), mesh, Vec3::new(0.0, 0.4, 2.9))
}

/// `scene` with every mesh cut once by midpoint subdivision (`tessellation::subdivide`):
/// the same surfaces, camera, lights and materials, four times the triangles.
pub fn refined(scene: &Scene) -> Scene {
    Scene {
        camera: scene.camera,
        ambient: scene.ambient,
        lights: scene.lights.clone(),
        materials: scene.materials.clone(),
        meshes: scene.meshes.iter().map(subdivide).collect(),
        render: scene.render.clone(),
    }
}

/// Memory kept free for everything else on the machine while a series runs.
pub const MEMORY_RESERVE: u64 = 2 << 30;

/// Bytes per triangle assumed for a subject before any size has measured it: above what any
/// backend took here (Embree about 110 resident, obvhs about 340 at its build's peak).
const FIRST_GUESS: (f64, f64) = (160.0, 480.0);

/// Bytes per triangle of a scene's meshes while the next size is made (positions, triangles,
/// and for a subdivision the parent mesh and the sorted edge keys).
const MESH_BYTES_PER_TRIANGLE: f64 = 40.0;

/// Margin on the per-triangle figures learnt at the previous size (they change by under 5%
/// from one size to the next here).
const MARGIN: f64 = 1.1;

/// What a subject needs, estimated: the bytes its structure keeps and the bytes it holds at
/// its build's peak.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Need {
    /// Kept while the subject is measured.
    pub resident: u64,
    /// At the build's peak (at least `resident`).
    pub peak: u64,
}

/// Per-triangle memory of each subject, learnt size by size.
#[derive(Default)]
struct MemoryModel {
    per_triangle: HashMap<Subject, (f64, f64)>,
}

impl MemoryModel {
    /// The estimate for `subject` at `triangles`.
    fn need(&self, subject: Subject, triangles: usize) -> Need {
        let (r, p) = self
            .per_triangle
            .get(&subject)
            .map_or(FIRST_GUESS, |&(r, p)| (r * MARGIN, p * MARGIN));
        let n = triangles as f64;
        Need {
            resident: (r * n) as u64,
            peak: (p.max(r) * n) as u64,
        }
    }

    /// Learns from one measured size: what each build kept and held at its peak (at least
    /// the backend's own figure for its structure).
    fn learn(&mut self, r: &SceneResult) {
        let n = r.triangles.max(1) as f64;
        for b in &r.builds {
            let resident = b.resident_bytes.unwrap_or(0).max(b.memory_bytes as u64) as f64;
            let peak = b.peak_bytes.unwrap_or(0) as f64;
            if resident > 0.0 {
                self.per_triangle
                    .insert(b.subject, (resident / n, peak.max(resident) / n));
            }
        }
    }
}

/// Which of `subjects` (with their needs) fit in `available` bytes beyond `reserve` together:
/// all their structures kept at once, plus the largest build peak above what it keeps (one
/// build runs at a time). Subjects are taken in order; one that would not fit is left out,
/// with the bytes it would have needed on top of those taken.
pub fn plan(
    subjects: &[(Subject, Need)],
    available: u64,
    reserve: u64,
) -> (Vec<Subject>, Vec<(Subject, u64)>) {
    let budget = available.saturating_sub(reserve);
    let (mut kept, mut scratch) = (0u64, 0u64);
    let (mut fit, mut left) = (Vec::new(), Vec::new());
    for &(s, need) in subjects {
        let k = kept + need.resident;
        let sc = scratch.max(need.peak.saturating_sub(need.resident));
        if k + sc <= budget {
            (kept, scratch) = (k, sc);
            fit.push(s);
        } else {
            left.push((s, k + sc));
        }
    }
    (fit, left)
}

/// Runs one series over `count` sizes: `triangles(i)` predicts size `i`'s triangle count and
/// `make(i)` makes its scene (shared, so that
/// a series refining one size into the next keeps a single copy). Before making a size, the mesh is checked against the memory
/// available, then the subjects ([`plan`]); a subject left out at one size is left out at
/// every larger one. `available` reads the machine's available memory (`None`: unknown, no
/// check).
#[allow(clippy::too_many_arguments)]
fn run_sizes(
    kind: SeriesKind,
    count: usize,
    triangles: &dyn Fn(usize) -> usize,
    make: &mut dyn FnMut(usize) -> Rc<Scene>,
    subjects: &[Subject],
    opts: &BenchOptions,
    camera_rays: usize,
    available: &dyn Fn() -> Option<u64>,
    log: &dyn Fn(&str),
) -> Result<Series, BenchError> {
    let mut series = Series {
        kind,
        sizes: Vec::new(),
        skipped: Vec::new(),
    };
    let mut model = MemoryModel::default();
    let mut active: Vec<Subject> = subjects.to_vec();
    let skip = |series: &mut Series, msg: String| {
        log(&format!("skipped {msg}"));
        series.skipped.push(msg);
    };
    for i in 0..count {
        let n = triangles(i);
        let name = format!("{}-{n}", kind.name());
        let mesh = (n as f64 * MESH_BYTES_PER_TRIANGLE) as u64;
        let avail = available();
        if let Some(a) = avail {
            if mesh + MEMORY_RESERVE > a {
                let rest = count - i;
                skip(
                    &mut series,
                    format!(
                        "{name}{}: making the mesh needs about {}, {} is available \
                         (keeping {} free)",
                        if rest > 1 {
                            " and every larger size"
                        } else {
                            ""
                        },
                        bytes_text(mesh),
                        bytes_text(a),
                        bytes_text(MEMORY_RESERVE)
                    ),
                );
                break;
            }
        }
        let scene = make(i);
        let n = scene.triangle_count();
        let name = format!("{}-{n}", kind.name());
        if let Some(a) = available() {
            let needs: Vec<(Subject, Need)> =
                active.iter().map(|&s| (s, model.need(s, n))).collect();
            let (fit, left) = plan(&needs, a, MEMORY_RESERVE);
            for (s, need) in left {
                skip(
                    &mut series,
                    format!(
                        "{s} from {name} on: it would need about {} with the others built, \
                         {} is available (keeping {} free)",
                        bytes_text(need),
                        bytes_text(a),
                        bytes_text(MEMORY_RESERVE)
                    ),
                );
            }
            active = fit;
        }
        if active.is_empty() {
            break;
        }
        let r = run_scene(&name, &scene, &active, opts, camera_rays, log)?;
        model.learn(&r);
        series.sizes.push(r);
    }
    Ok(series)
}

/// Options for the series: builds and throughput, no renders.
fn without_renders(opts: &BenchOptions) -> BenchOptions {
    BenchOptions {
        render_reps: 0,
        ..opts.clone()
    }
}

/// Runs the scattered series: one [`SceneResult`] per size, throughput and builds only (no
/// renders), with `opts.series_subjects`.
pub fn run_series(
    sizes: &[usize],
    opts: &BenchOptions,
    log: &dyn Fn(&str),
) -> Result<Series, BenchError> {
    let per = 20 * 4usize.pow(SERIES_LEVEL);
    let predicted = |i: usize| {
        let count = (sizes[i] as f64 / per as f64).round().max(1.0) as usize;
        count * per
    };
    run_sizes(
        SeriesKind::Scattered,
        sizes.len(),
        &predicted,
        &mut |i| Rc::new(series_scene(sizes[i], opts.seed)),
        &opts.series_subjects,
        &without_renders(opts),
        opts.series_camera_rays,
        &mem_available,
        log,
    )
}

/// Options for the tessellation series: batched calls only (the per-ray cost the series is
/// about), no renders.
fn tessellation_options(opts: &BenchOptions) -> BenchOptions {
    BenchOptions {
        calls: vec![Mode::Batch],
        ..without_renders(opts)
    }
}

/// Runs the sphere series at about `sizes` triangles each, with
/// `opts.tessellation_subjects`, batched calls only.
pub fn run_sphere_series(
    sizes: &[usize],
    opts: &BenchOptions,
    log: &dyn Fn(&str),
) -> Result<Series, BenchError> {
    run_sphere_series_with(sizes, opts, &mem_available, log)
}

/// [`run_sphere_series`] with the available memory read by `available`.
pub fn run_sphere_series_with(
    sizes: &[usize],
    opts: &BenchOptions,
    available: &dyn Fn() -> Option<u64>,
    log: &dyn Fn(&str),
) -> Result<Series, BenchError> {
    let predicted = |i: usize| super::tessellation::geodesic_triangles(frequency_for(sizes[i]));
    run_sizes(
        SeriesKind::Sphere,
        sizes.len(),
        &predicted,
        &mut |i| Rc::new(sphere_scene(sizes[i])),
        &opts.tessellation_subjects,
        &tessellation_options(opts),
        opts.tessellation_camera_rays,
        available,
        log,
    )
}

/// Runs the bunny series: the scene file `path` (normally `scenes/bunny.toml`) refined
/// `levels` times (ascending; 0 is the scene as it is), with `opts.tessellation_subjects`,
/// batched calls only. When the scene does not load (the shared meshes are absent), the
/// series has no sizes and says why in `skipped`.
pub fn run_bunny_series(
    path: &Path,
    levels: &[u32],
    opts: &BenchOptions,
    log: &dyn Fn(&str),
) -> Result<Series, BenchError> {
    let base = match whitted::scene::load(path) {
        Ok(l) => l.scene,
        Err(e) => {
            let msg = format!("the bunny series: {e}");
            log(&format!("skipped {msg}"));
            return Ok(Series {
                kind: SeriesKind::Bunny,
                sizes: Vec::new(),
                skipped: vec![msg],
            });
        }
    };
    let mut levels = levels.to_vec();
    levels.sort_unstable();
    levels.dedup();
    let base_triangles = base.triangle_count();
    let predicted = |i: usize| base_triangles * 4usize.pow(levels[i]);
    // The scene at `level`, refined from the last one made.
    let mut current: (u32, Rc<Scene>) = (0, Rc::new(base));
    let mut make = |i: usize| {
        while current.0 < levels[i] {
            current = (current.0 + 1, Rc::new(refined(&current.1)));
        }
        Rc::clone(&current.1)
    };
    run_sizes(
        SeriesKind::Bunny,
        levels.len(),
        &predicted,
        &mut make,
        &opts.tessellation_subjects,
        &tessellation_options(opts),
        opts.tessellation_camera_rays,
        &mem_available,
        log,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use whitted::accel::{self, Backend};
    use whitted::ray::Coherence;

    #[test]
    fn series_scene_sizes() {
        let s = series_scene(1000, 1);
        assert_eq!(s.triangle_count(), 1280);
        s.validate().unwrap();
        assert_eq!(series_scene(100_000, 1).triangle_count(), 78 * 1280);
    }

    /// Which of a 64×64 grid of camera rays hit the scene (Embree), and where.
    fn coverage(scene: &Scene) -> Vec<Option<f32>> {
        let cam = Camera {
            width: 64,
            height: 64,
            ..scene.camera
        };
        let frame = cam.frame().unwrap();
        let rays: Vec<_> = (0..64 * 64)
            .map(|k| frame.ray((k % 64) as f32 + 0.5, (k / 64) as f32 + 0.5))
            .collect();
        let a = accel::build(Backend::default(), &scene.geometries()).unwrap();
        let mut hits = vec![None; rays.len()];
        a.intersect_batch(&rays, &mut hits, Coherence::Coherent);
        hits.iter().map(|h| h.map(|h| h.t)).collect()
    }

    #[test]
    fn every_sphere_size_has_the_same_silhouette_bounds_and_surface() {
        // The series' first four sizes (980 to 64 980 triangles).
        let sizes = [1000, 4000, 16000, 64000];
        let scenes: Vec<Scene> = sizes.iter().map(|&n| sphere_scene(n)).collect();
        for (s, &n) in scenes.iter().zip(&sizes) {
            s.validate().unwrap();
            let f = frequency_for(n) as usize;
            assert_eq!(s.triangle_count(), 20 * f * f);
            assert_eq!(s.meshes[0].name, format!("sphere-{}", 20 * f * f));
        }
        assert_eq!(scenes[3].triangle_count(), 20 * 57 * 57);
        // The bounds of the surface are within 1% of the radius at every size.
        let (lo, hi) = scenes[3].bounds().unwrap();
        for s in &scenes {
            let (l, h) = s.bounds().unwrap();
            assert!((l - lo).abs().max_element() < 0.01, "{l} {lo}");
            assert!((h - hi).abs().max_element() < 0.01, "{h} {hi}");
        }
        // The same pixels are covered, and at the same depth, at every size: at 64² the
        // coarsest silhouette (980 triangles) changes under 1% of the covered pixels, and its
        // flat triangles lie within about 0.2% of the distance of the surface (median; 1% for
        // 95% of the pixels, the steep flanks of the bumps). Both shrink as the chords do,
        // about 4× per level (the chord error falls with the square of the frequency).
        let finest = coverage(&scenes[3]);
        let covered = finest.iter().flatten().count();
        assert!(covered > 64 * 64 / 2, "{covered}");
        let mut last = f32::INFINITY;
        for s in &scenes[..3] {
            let c = coverage(s);
            let differ = c
                .iter()
                .zip(&finest)
                .filter(|(a, b)| a.is_some() != b.is_some())
                .count();
            assert!(
                differ * 100 <= covered,
                "{differ} of {covered} pixels differ"
            );
            let mut dt: Vec<f32> = c
                .iter()
                .zip(&finest)
                .filter_map(|(a, b)| Some((a.as_ref()? - b.as_ref()?).abs()))
                .collect();
            dt.sort_by(f32::total_cmp);
            let (mid, p95) = (dt[dt.len() / 2], dt[dt.len() * 95 / 100]);
            assert!(
                mid < 0.01 && p95 < 0.04,
                "depth differences: median {mid}, 95% {p95}"
            );
            assert!(mid < last / 3.0, "median {mid} after {last}");
            last = mid;
        }
        // The camera, light and material are the same at every size.
        for s in &scenes {
            assert_eq!(s.camera, scenes[0].camera);
            assert_eq!(s.lights, scenes[0].lights);
        }
    }

    #[test]
    fn refining_keeps_every_surface_and_quadruples_the_count() {
        let base = series_scene(2000, 3);
        let r = refined(&base);
        assert_eq!(r.triangle_count(), 4 * base.triangle_count());
        assert_eq!(r.bounds(), base.bounds());
        assert_eq!((r.camera, &r.lights), (base.camera, &base.lights));
        // Every camera ray hits at the same distance (coplanar children), bar rays that
        // graze a new edge.
        let (a, b) = (coverage(&base), coverage(&r));
        let same = a
            .iter()
            .zip(&b)
            .filter(|(x, y)| match (x, y) {
                (Some(x), Some(y)) => (x - y).abs() < 1e-4,
                (None, None) => true,
                _ => false,
            })
            .count();
        assert!(same >= a.len() - 2, "{same} of {}", a.len());
    }

    #[test]
    fn the_bunny_series_skips_with_a_message_without_its_meshes() {
        let opts = BenchOptions::default();
        let s = run_bunny_series(
            Path::new("/nonexistent/bunny.toml"),
            &[0, 1],
            &opts,
            &|_| {},
        )
        .unwrap();
        assert_eq!(s.kind, SeriesKind::Bunny);
        assert!(s.sizes.is_empty());
        assert_eq!(s.skipped.len(), 1);
        assert!(
            s.skipped[0].starts_with("the bunny series: ") && s.skipped[0].contains("bunny.toml"),
            "{}",
            s.skipped[0]
        );
    }

    #[test]
    fn the_refined_bunny_keeps_its_bounds_and_silhouette() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/bunny.toml");
        let base = match whitted::scene::load(&path) {
            Ok(l) => l.scene,
            Err(e) => {
                assert!(
                    std::env::var_os("WHITTED_REQUIRE_SHARED").is_none_or(|v| v != "1"),
                    "WHITTED_REQUIRE_SHARED=1 but the bunny scene does not load: {e}"
                );
                eprintln!("skipped: the bunny scene does not load ({e})");
                return;
            }
        };
        let r = refined(&base);
        assert_eq!(r.triangle_count(), 4 * base.triangle_count());
        assert_eq!(r.meshes.len(), base.meshes.len());
        for (a, b) in base.meshes.iter().zip(&r.meshes) {
            assert_eq!(b.triangles.len(), 4 * a.triangles.len());
            assert_eq!((&a.name, a.material), (&b.name, b.material));
        }
        assert_eq!(r.bounds(), base.bounds());
        let (a, b) = (coverage(&base), coverage(&r));
        let same = a
            .iter()
            .zip(&b)
            .filter(|(x, y)| match (x, y) {
                (Some(x), Some(y)) => (x - y).abs() < 1e-4,
                (None, None) => true,
                _ => false,
            })
            .count();
        assert!(same >= a.len() - 2, "{same} of {}", a.len());
    }

    fn need(resident: u64, peak: u64) -> Need {
        Need { resident, peak }
    }

    #[test]
    fn the_plan_keeps_what_fits_and_says_what_it_needs() {
        let [a, b, c] = [
            Subject::EMBREE_MEDIUM,
            Subject::BVH2_MEDIUM,
            Subject::CWBVH_MEDIUM,
        ];
        // 10 available, 2 reserved: a (3, peak 5) and b (3, peak 4) fit with a's scratch (2):
        // 3 + 3 + 2 = 8; c (1, peak 1) would make 9.
        let subjects = [(a, need(3, 5)), (b, need(3, 4)), (c, need(1, 1))];
        let (fit, left) = plan(&subjects, 10, 2);
        assert_eq!(fit, vec![a, b]);
        assert_eq!(left, vec![(c, 9)]);
        // Everything fits with room to spare, nothing fits without any.
        assert_eq!(plan(&subjects, 100, 2).0.len(), 3);
        let (none, all) = plan(&subjects, 2, 2);
        assert!(none.is_empty() && all.len() == 3);
        // A subject too big on its own is left out while a later smaller one is kept.
        let (fit, left) = plan(&[(a, need(20, 20)), (c, need(1, 1))], 10, 2);
        assert_eq!((fit, left), (vec![c], vec![(a, 20)]));
    }

    #[test]
    fn a_series_skips_sizes_and_subjects_that_would_not_fit() {
        let opts = BenchOptions {
            tessellation_subjects: vec![Subject::EMBREE_MEDIUM, Subject::BVH2_MEDIUM],
            reps: 1,
            build_reps: 1,
            tessellation_camera_rays: 8 * 8,
            min_sample: std::time::Duration::ZERO,
            threads: vec![1],
            ..Default::default()
        };
        // Room for the reserve and a bit: the first size (500 triangles) fits, with the first
        // guess per triangle, for one subject only (its structure and its build's scratch);
        // the second size's mesh does not fit at all.
        assert_eq!(sphere_scene(500).triangle_count(), 500);
        let available = MEMORY_RESERVE + (FIRST_GUESS.1 * 500.0) as u64 + 4096;
        let big = super::super::tessellation::geodesic_triangles(frequency_for(10_000_000));
        let s = run_sphere_series_with(&[500, 10_000_000], &opts, &|| Some(available), &|_| {})
            .unwrap();
        assert_eq!(s.sizes.len(), 1);
        assert_eq!(s.sizes[0].subjects(), vec![Subject::EMBREE_MEDIUM]);
        assert_eq!(s.skipped.len(), 2, "{:?}", s.skipped);
        assert!(s.skipped[0].starts_with("obvhs-bvh2-medium from sphere-500 on"));
        assert!(
            s.skipped[1].starts_with(&format!("sphere-{big}: making the mesh needs about")),
            "{}",
            s.skipped[1]
        );
        // Batched calls only, on the one pool.
        assert!(s.sizes[0]
            .throughput
            .iter()
            .all(|t| t.mode == super::super::Mode::Batch));
    }
}
