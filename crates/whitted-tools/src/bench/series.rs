//! The procedural scaling series: scenes of scattered icospheres at a chosen triangle count
//! ([`series_scene`]), measured size by size for builds and throughput ([`run_series`]).

use super::{run_scene, BenchError, BenchOptions, SceneResult};
use glam::Vec3;
use whitted::mesh::procedural::scattered_spheres;
use whitted::scene::{Attenuation, Camera, Material, Mesh, PointLight, RenderSettings, Scene};

/// Subdivision level of the series' spheres (1280 triangles each).
const SERIES_LEVEL: u32 = 3;

/// The procedural scene of about `target_triangles` triangles: icospheres of 1280 triangles
/// scattered in `[-1, 1]³` (`procedural::scattered_spheres`), seen from the front, one point
/// light with shadows, matte material, one sample per pixel, no bounces.
pub fn series_scene(target_triangles: usize, seed: u64) -> Scene {
    let per = 20 * 4usize.pow(SERIES_LEVEL);
    let count = (target_triangles as f64 / per as f64).round().max(1.0) as u32;
    let mesh = scattered_spheres(count, SERIES_LEVEL, seed);
    Scene {
        camera: Camera {
            position: Vec3::new(0.0, 0.4, 3.6),
            look_at: Vec3::ZERO,
            up: Vec3::Y,
            fov_y_degrees: 45.0,
            width: 512,
            height: 512,
        },
        ambient: Vec3::ZERO,
        lights: vec![PointLight {
            name: "key".into(),
            position: Vec3::new(2.0, 3.0, 3.0),
            intensity: Vec3::splat(10.0),
            attenuation: Attenuation::INVERSE_SQUARE,
            shadows: true,
        }],
        materials: vec![Material::default()],
        meshes: vec![Mesh {
            name: format!("spheres-{count}"),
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

/// Runs the procedural series: one [`SceneResult`] per size, throughput and builds only (no
/// renders), with `opts.series_subjects`.
pub fn run_series(
    sizes: &[usize],
    opts: &BenchOptions,
    log: &dyn Fn(&str),
) -> Result<Vec<SceneResult>, BenchError> {
    let series_opts = BenchOptions {
        render_reps: 0,
        ..opts.clone()
    };
    sizes
        .iter()
        .map(|&n| {
            let scene = series_scene(n, opts.seed);
            let name = format!("spheres-{}", scene.triangle_count());
            run_scene(
                &name,
                &scene,
                &opts.series_subjects,
                &series_opts,
                opts.series_camera_rays,
                log,
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_scene_sizes() {
        let s = series_scene(1000, 1);
        assert_eq!(s.triangle_count(), 1280);
        s.validate().unwrap();
        assert_eq!(series_scene(100_000, 1).triangle_count(), 78 * 1280);
    }
}
