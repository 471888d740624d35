//! A model file rendered without a scene file (`whitted render model.glb`): what the glTF
//! and OBJ readers give ([`Model`]: parts, their placements in f64, materials, cameras and
//! lights), and turning it into a [`Scene`]: the model's own camera and lights when it has
//! them, otherwise a camera that frames its bounds and one light, by the rules stated in
//! `docs/scene-format.md`, with every choice reported in [`LoadedScene::notes`].
//!
//! Placement happens here, once, in f64: every part's vertices go through their node's
//! world matrix, the recentring shift of the placed geometry and the camera is taken off,
//! and only then are they rounded to f32, as the scene-file loader does.

use super::error::{Location, SceneError};
use super::file::{unique_name, validate_whole, LoadStats, LoadedScene};
use super::obj;
use super::recentre::{shifted, Bounds};
use super::validate::{fmt_vec3, Limits};
use super::{
    Attenuation, Camera, Material, MaterialId, Mesh, PointLight, RenderSettings, Scene,
    ShadingModel,
};
use glam::{DMat3, DMat4, DVec3, Mat3, Vec3};
use std::collections::HashMap;
use std::time::Instant;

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

/// A point light in world coordinates.
#[derive(Clone, Debug)]
pub(crate) struct ModelLight {
    pub name: String,
    pub position: DVec3,
    /// Radiant intensity per channel (W/sr).
    pub intensity: Vec3,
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

/// The default camera's vertical field of view, in degrees.
const FRAMING_FOV: f64 = 40.0;
/// How far above the horizontal the default camera looks down at the model, in degrees.
const FRAMING_ELEVATION: f64 = 15.0;
/// The default image size (the scene file's defaults).
const WIDTH: u32 = 640;
const HEIGHT: u32 = 480;
/// The ambient intensity used with the default light (none with the model's own lights:
/// glTF has no ambient light).
const DEFAULT_AMBIENT: f32 = 0.1;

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
        notes.push(format!(
            "lights: the model's {} point light(s), no ambient light",
            model.lights.len()
        ));
    }
    for l in &model.lights {
        let position = shifted(l.position, shift);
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
        scene.lights.push(PointLight {
            name: l.name.clone(),
            position,
            intensity: l.intensity,
            attenuation: Attenuation::INVERSE_SQUARE,
            shadows: true,
        });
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

/// The camera the scene is rendered from, in world coordinates.
struct View {
    eye: DVec3,
    look_at: DVec3,
    up: DVec3,
    /// The unit directions to the right of and above the image centre.
    right: DVec3,
    upward: DVec3,
    fov_y_degrees: f32,
    width: u32,
    height: u32,
}

/// The camera the options ask for, the model's first perspective camera, or the framing
/// camera.
fn choose_camera(
    model: &Model,
    label: &str,
    options: &ModelOptions,
    (centre, radius): (DVec3, f64),
    (notes, warnings): (&mut Vec<String>, &mut Vec<String>),
) -> Result<View, SceneError> {
    let error = |path: Option<String>, problem: String, expected: String| SceneError::Model {
        at: Location::file(label),
        path,
        problem,
        expected,
    };
    let perspective: Vec<String> = model
        .camera_order
        .iter()
        .filter(|&&i| matches!(model.cameras[i].projection, Projection::Perspective { .. }))
        .map(|i| i.to_string())
        .collect();
    let others = || {
        if perspective.is_empty() {
            "no --camera (the model is then framed by the default camera)".to_string()
        } else {
            format!(
                "--camera with a perspective camera the scene places ({}), or none (the first of them)",
                perspective.join(", ")
            )
        }
    };
    let index =
        match options.camera {
            Some(n) if n >= model.cameras.len() => {
                return Err(error(
                    None,
                    format!(
                        "--camera {n} asks for a camera the model does not have (it has {})",
                        model.cameras.len()
                    ),
                    others(),
                ))
            }
            Some(n) => Some(n),
            None => {
                // Orthographic cameras are passed over (and named); asking for one is an error.
                let ortho: Vec<&str> = model
                    .camera_order
                    .iter()
                    .map(|&i| &model.cameras[i])
                    .filter(|c| matches!(c.projection, Projection::Orthographic))
                    .map(|c| c.label.as_str())
                    .collect();
                if !ortho.is_empty() {
                    warnings.push(format!(
                        "{label}: orthographic cameras are not supported; not used: {}",
                        ortho.join(", ")
                    ));
                }
                model.camera_order.iter().copied().find(|&i| {
                    matches!(model.cameras[i].projection, Projection::Perspective { .. })
                })
            }
        };
    let Some(index) = index else {
        let view = framing_view(centre, radius);
        notes.push(format!(
            "the model has no usable camera: framing its bounds (centre {}, radius {}) from the front (+z) and {FRAMING_ELEVATION}° above, vertical field of view {FRAMING_FOV}°, {WIDTH}×{HEIGHT}",
            fmt_vec3(centre.as_vec3()),
            short(radius)
        ));
        return Ok(view);
    };
    let cam = &model.cameras[index];
    let path = Some(format!("cameras[{index}]"));
    let Some((world, node)) = &cam.placed else {
        return Err(error(
            path,
            format!("{} is not placed by any node of the scene", cam.label),
            others(),
        ));
    };
    let (yfov, aspect) = match cam.projection {
        Projection::Perspective { yfov, aspect } => (yfov, aspect),
        Projection::Orthographic => {
            return Err(error(
                path,
                format!(
                    "{} is orthographic, and only perspective cameras are supported",
                    cam.label
                ),
                others(),
            ))
        }
    };
    let fov = f64::from(yfov).to_degrees();
    if !(fov > 0.0 && fov < 180.0) {
        return Err(error(
            Some(format!("cameras[{index}].perspective.yfov")),
            format!(
                "{} has a vertical field of view of {yfov} radians",
                cam.label
            ),
            "a field of view in (0, π) radians".into(),
        ));
    }
    let (width, height) = match aspect {
        Some(a) if a.is_finite() && a > 0.0 => {
            let w = (f64::from(HEIGHT) * f64::from(a)).round();
            if !(1.0..=f64::from(1u32 << 16)).contains(&w) {
                return Err(error(
                    Some(format!("cameras[{index}].perspective.aspectRatio")),
                    format!("{} has an aspect ratio of {a}", cam.label),
                    "an aspect ratio that gives an image 1 to 65536 pixels wide at 480 pixels high"
                        .into(),
                ));
            }
            (w as u32, HEIGHT)
        }
        Some(a) => {
            return Err(error(
                Some(format!("cameras[{index}].perspective.aspectRatio")),
                format!("{} has an aspect ratio of {a}", cam.label),
                "a finite aspect ratio > 0".into(),
            ))
        }
        None => (WIDTH, HEIGHT),
    };
    let eye = world.transform_point3(DVec3::ZERO);
    let m3 = DMat3::from_mat4(*world);
    let forward = (m3 * DVec3::NEG_Z).normalize_or_zero();
    let up = (m3 * DVec3::Y).normalize_or_zero();
    let right = forward.cross(up).normalize_or_zero();
    if !(eye.is_finite() && forward != DVec3::ZERO && right != DVec3::ZERO) {
        return Err(error(
            Some(node.clone()),
            format!(
                "its transform, which places {}, leaves the camera no view direction (it is singular or not finite)",
                cam.label
            ),
            "a camera node whose transform is an invertible rotation and translation".into(),
        ));
    }
    let distance = (centre - eye).length();
    let distance = if distance > 0.0 { distance } else { radius };
    notes.push(format!(
        "camera: {} on {node} at {}, vertical field of view {:.4}°, {width}×{height}{}",
        cam.label,
        fmt_vec3(eye.as_vec3()),
        fov,
        if model.cameras.len() > 1 {
            format!(
                " (the model has {} cameras; --camera N picks another)",
                model.cameras.len()
            )
        } else {
            String::new()
        }
    ));
    Ok(View {
        eye,
        look_at: eye + forward * distance,
        up,
        right,
        upward: right.cross(forward),
        fov_y_degrees: fov as f32,
        width,
        height,
    })
}

/// The framing camera: looking at the bounds' centre from the front (+z, glTF's front) and
/// `FRAMING_ELEVATION` degrees above, at the distance where the bounding sphere fits the image's
/// narrower field of view (the vertical one at 4:3), with 10% to spare.
fn framing_view(centre: DVec3, radius: f64) -> View {
    let half = (FRAMING_FOV * 0.5).to_radians();
    let distance = 1.1 * radius / half.sin();
    let elevation = FRAMING_ELEVATION.to_radians();
    let back = DVec3::new(0.0, elevation.sin(), elevation.cos());
    let forward = -back;
    let right = forward.cross(DVec3::Y).normalize();
    View {
        eye: centre + back * distance,
        look_at: centre,
        up: DVec3::Y,
        right,
        upward: right.cross(forward),
        fov_y_degrees: FRAMING_FOV as f32,
        width: WIDTH,
        height: HEIGHT,
    }
}

/// The light used when the model has none: up and to the right of the camera by the
/// bounding sphere's radius, with the intensity under which a white surface facing it at
/// the model's centre shades to 1 (`π·d²` for glTF, whose diffuse term is ρ/π, and `d²`
/// for OBJ, whose k_d·O_d is Kd).
fn default_light(
    view: &View,
    (centre, radius): (DVec3, f64),
    convention: Convention,
) -> ModelLight {
    let position = view.eye + (view.right + view.upward) * radius;
    let d2 = (position - centre).length_squared();
    let scale = match convention {
        Convention::Gltf => std::f64::consts::PI,
        Convention::Obj => 1.0,
    };
    ModelLight {
        name: "default".into(),
        position,
        intensity: Vec3::splat((scale * d2) as f32),
    }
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
        dropped += obj::drop_degenerate(&positions, &mut triangles);
        if triangles.is_empty() {
            continue;
        }
        scene.meshes.push(Mesh {
            name: unique_name(format!("{file_name}/{}", part.name), &mut taken),
            positions,
            normals,
            triangles,
            material: part.material,
        });
    }
    Ok(dropped)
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

/// An OBJ file (and its MTL files, relative to it) as a model: one part per object, group
/// and material, placed where the file puts it.
pub(crate) fn from_obj(
    path: &std::path::Path,
    disk: &super::file::Disk,
) -> Result<Model, SceneError> {
    use super::file::Files;
    let label = path.display().to_string();
    let text = disk.read(path).map_err(|e| SceneError::Model {
        at: Location::file(&label),
        path: None,
        problem: format!("cannot read it: {e}"),
        expected: "a readable OBJ file".into(),
    })?;
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "mesh".into());
    let dir = path
        .parent()
        .map(std::path::Path::to_path_buf)
        .unwrap_or_default();
    let reader = |mtl: &std::path::Path| {
        let p = dir.join(mtl);
        (
            p.display().to_string(),
            disk.read(&p).map_err(|e| e.to_string()),
        )
    };
    let data = obj::parse(&label, &stem, &text, Some(&reader))?;
    let mut materials: Vec<Material> = Vec::new();
    let ids: Vec<Option<MaterialId>> = data
        .materials
        .iter()
        .map(|m| {
            m.as_ref().map(|m| {
                materials.push(m.clone());
                (materials.len() - 1) as MaterialId
            })
        })
        .collect();
    let mut default = None;
    let mut parts = Vec::new();
    for m in data.models {
        let material = match m.material.and_then(|i| ids.get(i).copied().flatten()) {
            Some(id) => id,
            None => *default.get_or_insert_with(|| {
                materials.push(Material::default());
                (materials.len() - 1) as MaterialId
            }),
        };
        parts.push(Part {
            name: m.name,
            positions: m.positions,
            normals: m.normals,
            triangles: m.triangles,
            material,
        });
    }
    let instances = (0..parts.len())
        .map(|part| Instance {
            part,
            key: label.clone(),
            world: DMat4::IDENTITY,
        })
        .collect();
    Ok(Model {
        parts,
        instances,
        materials,
        cameras: Vec::new(),
        camera_order: Vec::new(),
        lights: Vec::new(),
        skipped_lights: 0,
        warnings: data.warnings,
        convention: Convention::Obj,
        stats: LoadStats {
            obj_files: 1,
            obj_parse_time: data.parse_time,
            ..LoadStats::default()
        },
    })
}
