//! `whitted info`: what a scene holds and which effects rendering it would simulate.

use crate::args::{load_scene, Overrides};
use std::path::Path;
use std::process::ExitCode;
use std::time::Duration;
use whitted::integrator::Effects;
use whitted::scene::Scene;

/// Meshes listed one per line; the rest are counted.
const LISTED_MESHES: usize = 20;

/// `whitted info`: prints the scene at `path` (the built-in one when `None`) after the
/// overrides, and the effects plan for rendering it.
pub fn run(path: Option<&Path>, overrides: &Overrides) -> anyhow::Result<ExitCode> {
    let loaded = load_scene(path, overrides)?;
    let (scene, load_time) = (&loaded.scene, loaded.load_time);
    println!(
        "scene: {}",
        path.map_or("built-in Cornell box".into(), |p| p.display().to_string())
    );
    print_camera(scene);
    print_meshes(scene, load_time);
    print_origin(loaded.origin);
    print_materials(scene);
    print_lights(scene);
    let r = &scene.render;
    println!(
        "render: {} spp, depth {}, {:?}, backend {}, seed {}",
        r.spp, r.max_depth, r.model, r.backend, r.seed
    );
    let best = whitted::integrator::Isa::detected();
    match whitted::integrator::Isa::resolve(None) {
        Ok(isa) if isa == best => println!("shading: {} (the best this CPU runs)", isa.describe()),
        Ok(isa) => println!(
            "shading: {} (asked by {}; this CPU runs up to {})",
            isa.describe(),
            whitted::integrator::isa::ISA_VARIABLE,
            best.name()
        ),
        Err(e) => println!("shading: {e}"),
    }
    let fx = Effects::analyse(scene);
    println!("effects (traced spp {}):", fx.spp);
    print!("{}", fx.report());
    let tree = fx.ray_tree(scene);
    println!(
        "ray tree: each camera ray becomes at most {} reflection/refraction ray(s) (itself included)",
        format_rays(tree.rays_per_camera_ray)
    );
    if tree.is_huge() {
        eprintln!("warning: {}", tree.warning(scene));
    }
    Ok(ExitCode::SUCCESS)
}

/// Where the camera is, where it looks, and the image size.
fn print_camera(scene: &Scene) {
    let c = &scene.camera;
    println!(
        "camera: at {:?} looking at {:?}, up {:?}, fov {}°, {}x{}",
        c.position.to_array(),
        c.look_at.to_array(),
        c.up.to_array(),
        c.fov_y_degrees,
        c.width,
        c.height
    );
}

/// The mesh totals, the first [`LISTED_MESHES`] meshes and the scene's bounds.
fn print_meshes(scene: &Scene, load_time: Duration) {
    let verts: usize = scene.meshes.iter().map(|m| m.positions.len()).sum();
    println!(
        "meshes: {} ({} triangles, {} vertices), loaded in {:.3}s",
        scene.meshes.len(),
        scene.triangle_count(),
        verts,
        load_time.as_secs_f64()
    );
    for m in scene.meshes.iter().take(LISTED_MESHES) {
        println!(
            "  {:<40} {:>8} triangles  {:<7} material {}",
            m.name,
            m.triangles.len(),
            if m.normals.is_some() {
                "smooth"
            } else {
                "flat"
            },
            scene.materials[m.material as usize].name
        );
    }
    if scene.meshes.len() > LISTED_MESHES {
        println!("  ... and {} more", scene.meshes.len() - LISTED_MESHES);
    }
    if let Some((lo, hi)) = scene.bounds() {
        println!("bounds: {:?} to {:?}", lo.to_array(), hi.to_array());
    }
}

/// Where the scene was moved to be rendered near the origin, when it was.
fn print_origin(origin: glam::DVec3) {
    if origin != glam::DVec3::ZERO {
        println!(
            "origin: {:?} (the scene is far from the file's origin: it is rendered, and its positions above are given, relative to this point, for f32 precision)",
            origin.to_array()
        );
    }
}

/// Every material's coefficients, and its emission when it emits.
fn print_materials(scene: &Scene) {
    println!("materials: {}", scene.materials.len());
    for m in &scene.materials {
        println!(
            "  {:<24} ka {:.2} kd {:.2} ks {:.2} n {:<6} Od {:?} kr {:.2} kt {:.2} ior {:.2}{}",
            m.name,
            m.ka,
            m.kd,
            m.ks,
            m.shininess,
            m.diffuse_color.to_array(),
            m.kr,
            m.kt,
            m.ior,
            if m.emission.max_element() > 0.0 {
                format!(" emits {:?}", m.emission.to_array())
            } else {
                String::new()
            }
        );
    }
}

/// The ambient intensity and the lights, with their kinds.
fn print_lights(scene: &Scene) {
    use whitted::scene::LightKind;
    println!("ambient: {:?}", scene.ambient.to_array());
    println!("lights: {}", scene.lights.len());
    for l in &scene.lights {
        let a = &l.attenuation;
        let place = match l.kind {
            LightKind::Point => format!("point at {:?}", l.position.to_array()),
            LightKind::Spot {
                direction,
                inner_degrees,
                outer_degrees,
            } => format!(
                "spot at {:?} towards {:?} cone {inner_degrees}°..{outer_degrees}°",
                l.position.to_array(),
                direction.to_array()
            ),
            LightKind::Directional { direction } => {
                format!("directional towards {:?}", direction.to_array())
            }
        };
        let falloff = if matches!(l.kind, LightKind::Directional { .. }) {
            " (W/m², no falloff)".to_string()
        } else {
            format!(
                " attenuation ({}, {}, {}){}{}",
                a.constant,
                a.linear,
                a.quadratic,
                if a.clamp { " clamped" } else { "" },
                l.range.map_or(String::new(), |r| format!(" range {r}"))
            )
        };
        println!(
            "  {:<16} {place} I {:?}{falloff} shadows {}",
            l.name,
            l.intensity.to_array(),
            if l.shadows { "on" } else { "off" }
        );
    }
}

/// A ray count exactly while it is small, in scientific notation when it is not.
fn format_rays(n: f64) -> String {
    if n < 1e6 {
        format!("{n:.0}")
    } else {
        format!("{n:.3e}")
    }
}
