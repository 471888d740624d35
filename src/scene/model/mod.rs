//! A model file rendered without a scene file (`whitted render model.glb`): what the glTF
//! and OBJ readers give ([`Model`]: parts, their placements in f64, materials, cameras and
//! lights), and turning it into a [`Scene`]: the model's own camera and lights when it has
//! them, otherwise a camera that frames its bounds and one light, by the rules stated in
//! `docs/scene-format.md`, with every choice reported in [`LoadedScene::notes`].
//!
//! Placement happens here, once, in f64: every part's vertices go through their node's
//! world matrix, the recentring shift of the placed geometry and the camera is taken off,
//! and only then are they rounded to f32, as the scene-file loader does. The camera and
//! light rules are in [`view`]; OBJ files become models in [`obj_model`].

use super::error::{Location, SceneError};
use super::file::{unique_name, validate_whole, LoadStats, LoadedScene};
use super::obj;
use super::recentre::{shifted, Bounds};
use super::validate::{fmt_vec3, Limits};
use super::{
    Attenuation, Camera, Light, LightKind, Material, MaterialId, Mesh, RenderSettings, Scene,
    ShadingModel,
};
use glam::{DMat3, DMat4, DVec3, Mat3, Vec3};
use std::collections::HashMap;
use std::time::Instant;
use view::{choose_camera, default_light, DEFAULT_AMBIENT};

mod obj_model;
mod view;

pub(crate) use obj_model::from_obj;

/// How to turn a model into a scene.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ModelOptions {
    /// The model's camera to use, by its index in the file (glTF `cameras[N]`); `None` takes
    /// the first camera the scene's node tree places, or frames the model when it has none.
    pub camera: Option<usize>,
}

/// Triangles with one material, in the coordinates of the file (before any node transform).
#[derive(Clone, Debug, Default)]
pub(crate) struct Part {
    /// `mesh/primitive` names, for the scene's mesh names.
    pub name: String,
    pub positions: Vec<Vec3>,
    /// Unit normals, one per position.
    pub normals: Option<Vec<Vec3>>,
    /// Texture coordinates, one per position (glTF's convention).
    pub uvs: Option<Vec<glam::Vec2>>,
    pub triangles: Vec<[u32; 3]>,
    pub material: MaterialId,
}

/// A part placed by a node.
#[derive(Clone, Debug)]
pub(crate) struct Instance {
    /// Index into [`Model::parts`].
    pub part: usize,
    /// The node's JSON path (`nodes[3]`) for errors, or the file's name for an OBJ.
    pub key: String,
    /// Object-to-world matrix.
    pub world: DMat4,
}

/// How a model describes its camera.
#[derive(Clone, Debug)]
pub(crate) enum Projection {
    /// Vertical field of view in radians (as the file wrote it; checked when chosen) and
    /// the aspect ratio, when given.
    Perspective { yfov: f32, aspect: Option<f32> },
    /// Not supported.
    Orthographic,
}

/// A camera of the file (`cameras[i]`), with where the node tree first places it.
#[derive(Clone, Debug)]
pub(crate) struct ModelCamera {
    /// `cameras[i] 'name'`, for messages.
    pub label: String,
    pub projection: Projection,
    /// The world matrix and JSON path of the first node that places it.
    pub placed: Option<(DMat4, String)>,
}

/// A light in world coordinates.
#[derive(Clone, Debug)]
pub(crate) struct ModelLight {
    pub name: String,
    /// Point, spot or directional, with its world direction.
    pub kind: LightKind,
    /// Where it is (not used by a directional light).
    pub position: DVec3,
    /// Radiant intensity per channel (W/sr), or a directional light's irradiance (W/m²).
    pub intensity: Vec3,
    /// The specification's range window, if the file gives one.
    pub range: Option<f32>,
}

/// Which conventions the model's materials follow, for the default light's intensity and
/// the shading model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Convention {
    /// glTF: k_d·O_d = ρ/π, Blinn-Phong exponents.
    Gltf,
    /// OBJ/MTL: k_d·O_d = Kd, Phong exponents.
    Obj,
}

/// What a model file gives, before it becomes a scene.
#[derive(Clone, Debug)]
pub(crate) struct Model {
    pub parts: Vec<Part>,
    pub instances: Vec<Instance>,
    pub materials: Vec<Material>,
    /// Every camera of the file, by index.
    pub cameras: Vec<ModelCamera>,
    /// The cameras in the order the node tree first places them.
    pub camera_order: Vec<usize>,
    pub lights: Vec<ModelLight>,
    /// Lights of the file that were skipped (with a warning).
    pub skipped_lights: usize,
    pub warnings: Vec<String>,
    pub convention: Convention,
    pub stats: LoadStats,
}

/// Turns a model into a validated scene.
pub(crate) fn assemble(
    mut model: Model,
    label: &str,
    options: &ModelOptions,
    limits: &Limits,
    start: Instant,
) -> Result<LoadedScene, SceneError> {
    let mut notes = Vec::new();
    let (lo, hi) = placed_bounds(&model, label, limits)?;
    let centre = lo * 0.5 + hi * 0.5;
    // The bounding sphere's radius; a single point (every triangle degenerate) still gets
    // a view.
    let radius = {
        let r = (hi - lo).length() * 0.5;
        if r > 0.0 {
            r
        } else {
            1.0
        }
    };
    let mut camera_warnings = Vec::new();
    let view = choose_camera(
        &model,
        label,
        options,
        (centre, radius),
        (&mut notes, &mut camera_warnings),
    )?;
    model.warnings.extend(camera_warnings);
    let mut bounds = Bounds::default();
    bounds.grow(lo);
    bounds.grow(hi);
    bounds.grow(view.eye);
    let shift = bounds.shift();
    if shift != DVec3::ZERO {
        notes.push(format!(
            "the model is rendered moved by {} (next to the origin), for f32's precision",
            fmt_vec3(shift.as_vec3())
        ));
    }

    let mut scene = Scene {
        camera: Camera {
            position: shifted(view.eye, shift),
            look_at: shifted(view.look_at, shift),
            up: view.up.as_vec3(),
            fov_y_degrees: view.fov_y_degrees,
            width: view.width,
            height: view.height,
        },
        ambient: Vec3::ZERO,
        lights: Vec::new(),
        materials: std::mem::take(&mut model.materials),
        meshes: Vec::new(),
        render: RenderSettings {
            model: match model.convention {
                Convention::Gltf => ShadingModel::Blinn,
                Convention::Obj => ShadingModel::Phong,
            },
            ..RenderSettings::default()
        },
    };
    let dropped = place_meshes(&model, label, shift, &mut scene)?;
    if dropped > 0 {
        model.stats.degenerate_dropped += dropped;
        model.warnings.push(format!(
            "{label}: dropped {dropped} degenerate triangle(s) (repeated vertex or zero area, in the file or after its node transforms)"
        ));
    }
    if model.lights.is_empty() {
        let light = default_light(&view, (centre, radius), model.convention);
        notes.push(format!(
            "{}: one point light '{}' at {} (up and to the right of the camera by the model's radius {}), intensity {} W/sr with inverse-square falloff, and ambient {DEFAULT_AMBIENT}",
            if model.skipped_lights > 0 {
                "none of the model's lights is supported"
            } else {
                "the model has no lights"
            },
            light.name,
            fmt_vec3(light.position.as_vec3()),
            short(radius),
            short(f64::from(light.intensity.x)),
        ));
        model.lights.push(light);
        scene.ambient = Vec3::splat(DEFAULT_AMBIENT);
    } else {
        let kinds = light_kinds(&model.lights);
        notes.push(
            if model
                .lights
                .iter()
                .all(|l| matches!(l.kind, LightKind::Point))
            {
                format!(
                    "lights: the model's {} point light(s), no ambient light",
                    model.lights.len()
                )
            } else {
                format!(
                    "lights: the model's {} light(s) ({kinds}), no ambient light",
                    model.lights.len()
                )
            },
        );
    }
    for l in &model.lights {
        let directional = matches!(l.kind, LightKind::Directional { .. });
        // A directional light has no position (it is infinitely far away).
        let position = if directional {
            Vec3::ZERO
        } else {
            shifted(l.position, shift)
        };
        if !position.is_finite() {
            return Err(SceneError::Model {
                at: Location::file(label),
                path: None,
                problem: format!(
                    "light '{}' is at {}, beyond f32's range",
                    l.name,
                    fmt_vec3(l.position.as_vec3())
                ),
                expected: "lights within ±3.4e38 of the model".into(),
            });
        }
        scene.lights.push(scene_light(l, position));
    }
    if scene.triangle_count() == 0 {
        return Err(SceneError::NothingToRender {
            at: Location::file(label),
            reason: "the model has no triangle of non-zero area".into(),
        });
    }
    validate_whole(&scene, limits, label)?;
    let mut stats = model.stats;
    stats.meshes = scene.meshes.len();
    stats.triangles = scene.triangle_count();
    stats.vertices = scene.meshes.iter().map(|m| m.positions.len()).sum();
    stats.total_time = start.elapsed();
    let escape = |v: Vec<String>| {
        v.into_iter()
            .map(|w| super::excerpt::escape_controls(&w).into_owned())
            .collect()
    };
    Ok(LoadedScene {
        scene,
        warnings: escape(model.warnings),
        notes: escape(notes),
        stats,
        origin: shift,
    })
}

/// The bounds of every placed vertex in f64, after checking the placed triangle and vertex
/// counts against the limits (instancing can multiply a small file's triangles).
fn placed_bounds(
    model: &Model,
    label: &str,
    limits: &Limits,
) -> Result<(DVec3, DVec3), SceneError> {
    let (mut triangles, mut vertices) = (0u64, 0u64);
    for inst in &model.instances {
        let part = &model.parts[inst.part];
        triangles += part.triangles.len() as u64;
        vertices += part.positions.len() as u64;
    }
    let limit = |what: &str, value: u64, limit: u64| SceneError::Limit {
        at: Location::file(label),
        what: what.into(),
        value,
        limit,
        flag: "--max-triangles",
    };
    if triangles > limits.max_triangles {
        return Err(limit(
            "the triangle count over all placed meshes",
            triangles,
            limits.max_triangles,
        ));
    }
    // Vertices that no triangle uses still cost memory: allow three per triangle.
    let max_vertices = limits.max_triangles.saturating_mul(3);
    if vertices > max_vertices {
        return Err(limit(
            "the vertex count over all placed meshes (at most three per allowed triangle)",
            vertices,
            max_vertices,
        ));
    }
    let mut bounds = (DVec3::INFINITY, DVec3::NEG_INFINITY);
    for inst in &model.instances {
        for p in &model.parts[inst.part].positions {
            let w = inst.world.transform_point3(p.as_dvec3());
            bounds = (bounds.0.min(w), bounds.1.max(w));
        }
    }
    if !(bounds.0.is_finite() && bounds.1.is_finite()) {
        return Err(SceneError::NothingToRender {
            at: Location::file(label),
            reason: "the model has no vertex that a node places".into(),
        });
    }
    Ok(bounds)
}

/// Places every instance into the scene: vertices in f64 less the shift, rounded once;
/// normals by the inverse transpose; mirrored winding flipped; degenerate triangles dropped
/// (their count is returned).
fn place_meshes(
    model: &Model,
    label: &str,
    shift: DVec3,
    scene: &mut Scene,
) -> Result<usize, SceneError> {
    let file_name = std::path::Path::new(label)
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| label.to_string());
    let mut taken = HashMap::new();
    let mut dropped = 0;
    for inst in &model.instances {
        let part = &model.parts[inst.part];
        let world = inst.world;
        let mut positions = Vec::with_capacity(part.positions.len());
        for p in &part.positions {
            let w = world.transform_point3(p.as_dvec3());
            let placed = shifted(w, shift);
            if !placed.is_finite() {
                return Err(SceneError::Model {
                    at: Location::file(label),
                    path: Some(inst.key.clone()),
                    problem: format!(
                        "its transform takes vertex {} of '{}' to {}, beyond f32's range",
                        fmt_vec3(*p),
                        part.name,
                        fmt_vec3(w.as_vec3())
                    ),
                    expected: "transforms that keep the model within ±3.4e38".into(),
                });
            }
            positions.push(placed);
        }
        let (normals, mut triangles) = placed_normals_and_triangles(part, world);
        dropped += obj::drop_degenerate(&positions, &mut triangles);
        if triangles.is_empty() {
            continue;
        }
        scene.meshes.push(Mesh {
            name: unique_name(format!("{file_name}/{}", part.name), &mut taken),
            positions,
            normals,
            uvs: part.uvs.clone(),
            triangles,
            material: part.material,
        });
    }
    Ok(dropped)
}

/// A model's light as the scene's light at `position` (placed already): the
/// specification's inverse square for point and spot lights, no falloff for a directional
/// light, shadows on.
pub(crate) fn scene_light(l: &ModelLight, position: Vec3) -> Light {
    let directional = matches!(l.kind, LightKind::Directional { .. });
    Light {
        name: l.name.clone(),
        kind: l.kind,
        position,
        intensity: l.intensity,
        attenuation: if directional {
            Attenuation::default()
        } else {
            Attenuation::INVERSE_SQUARE
        },
        range: l.range,
        shadows: true,
    }
}

/// A model's camera in the model file's coordinates (f64), for a scene file that takes it.
pub(crate) struct ModelView {
    pub eye: DVec3,
    pub look_at: DVec3,
    pub up: DVec3,
    pub fov_y_degrees: f32,
    /// The image size its aspect ratio gives (480 rows).
    pub width: u32,
    pub height: u32,
}

/// The model's camera `index` (`cameras[N]`), or the first perspective camera its node
/// tree places, as [`load_model`](super::load_model) would choose it; an error when it has
/// none. Warnings (orthographic cameras passed over) go to `warnings`.
pub(crate) fn camera_of(
    model: &Model,
    label: &str,
    index: Option<usize>,
    warnings: &mut Vec<String>,
) -> Result<ModelView, SceneError> {
    let placed_perspective = model
        .camera_order
        .iter()
        .any(|&i| matches!(model.cameras[i].projection, Projection::Perspective { .. }));
    if index.is_none() && !placed_perspective {
        return Err(SceneError::Model {
            at: Location::file(label),
            path: None,
            problem: "the model has no perspective camera that its node tree places".into(),
            expected: "a model with a camera, or a [camera] with position and look_at".into(),
        });
    }
    // The look-at point is put at the model's centre's distance, as for a model alone.
    let mut bounds = (DVec3::INFINITY, DVec3::NEG_INFINITY);
    for inst in &model.instances {
        for p in &model.parts[inst.part].positions {
            let w = inst.world.transform_point3(p.as_dvec3());
            bounds = (bounds.0.min(w), bounds.1.max(w));
        }
    }
    let (centre, radius) = if bounds.0.is_finite() && bounds.1.is_finite() {
        let r = (bounds.1 - bounds.0).length() * 0.5;
        (
            bounds.0 * 0.5 + bounds.1 * 0.5,
            if r > 0.0 { r } else { 1.0 },
        )
    } else {
        (DVec3::ZERO, 1.0)
    };
    let mut notes = Vec::new();
    let view = choose_camera(
        model,
        label,
        &ModelOptions { camera: index },
        (centre, radius),
        (&mut notes, warnings),
    )
    // The messages speak of the command line's flag; here it is the scene file's key.
    .map_err(|e| match e {
        SceneError::Model {
            at,
            path,
            problem,
            expected,
        } => SceneError::Model {
            at,
            path,
            problem: problem.replace("--camera", "camera.index"),
            expected: expected.replace("--camera", "camera.index"),
        },
        other => other,
    })?;
    Ok(ModelView {
        eye: view.eye,
        look_at: view.look_at,
        up: view.up,
        fov_y_degrees: view.fov_y_degrees,
        width: view.width,
        height: view.height,
    })
}

/// How many lights of each kind, as `2 point, 1 spot`.
fn light_kinds(lights: &[ModelLight]) -> String {
    let mut out = Vec::new();
    for kind in ["point", "spot", "directional"] {
        let n = lights.iter().filter(|l| l.kind.name() == kind).count();
        if n > 0 {
            out.push(format!("{n} {kind}"));
        }
    }
    out.join(", ")
}

/// A part's normals and triangles as `world` places it: normals by the inverse transpose
/// (none when it is singular, or turns a normal to zero), and the winding flipped when it
/// mirrors.
pub(crate) fn placed_normals_and_triangles(
    part: &Part,
    world: DMat4,
) -> (Option<Vec<Vec3>>, Vec<[u32; 3]>) {
    let linear = DMat3::from_mat4(world);
    let det = linear.determinant();
    let normals = part.normals.as_ref().and_then(|normals| {
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let m: Mat3 = linear.inverse().transpose().as_mat3();
        let n: Vec<Vec3> = normals
            .iter()
            .map(|&n| (m * n).normalize_or_zero())
            .collect();
        (!n.contains(&Vec3::ZERO)).then_some(n)
    });
    let mut triangles = part.triangles.clone();
    if det < 0.0 {
        for t in &mut triangles {
            t.swap(1, 2);
        }
    }
    (normals, triangles)
}

/// A number for a message, in a short form.
fn short(x: f64) -> String {
    if x == 0.0 || (1e-3..1e6).contains(&x.abs()) {
        format!("{:.4}", x)
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    } else {
        format!("{x:.3e}")
    }
}
