//! The scene file loader: parses the TOML ([`schema`]), turns its tables into a [`Scene`]
//! ([`tables`]), checks what the file states before reading any OBJ, reads the OBJ files it
//! names ([`meshes`], through [`Files`]), and ends with the whole-scene warnings and checks.
//!
//! Every value the rules check is kept with its byte span ([`spans`]), so that a broken rule
//! reports the file's own key (`camera.fov`, `materials.glass.ior`) and its line, while the
//! rules themselves live once, in [`super::validate`].

mod camera;
mod gltf_meshes;
mod imports;
mod meshes;
mod placement;
mod schema;
mod sources;
mod spans;
mod syntax;
mod tables;

pub(crate) use meshes::unique_name;
pub(crate) use sources::{kind_of, Disk, Embedded, Files, InMemory};

use super::error::{Location, SceneError};
use super::excerpt::escape_controls;
use super::recentre::shifted;
use super::validate::{self, Limits};
use super::Scene;
use glam::DVec3;
use schema::SceneFile;

use spans::{syntax_error, Spans};
use std::path::Path;
use std::time::{Duration, Instant};

/// What loading measured.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LoadStats {
    /// OBJ files read.
    pub obj_files: usize,
    /// Meshes in the scene (one per OBJ object/group and material).
    pub meshes: usize,
    /// Triangles kept (after triangulation and after dropping degenerate ones).
    pub triangles: usize,
    /// Vertices over all meshes.
    pub vertices: usize,
    /// Degenerate triangles (repeated index or zero area) dropped.
    pub degenerate_dropped: usize,
    /// Time spent parsing OBJ and MTL text, summed over files (they are parsed in parallel,
    /// so this can exceed the wall-clock time).
    pub obj_parse_time: Duration,
    /// Wall-clock time of the whole load.
    pub total_time: Duration,
}

/// A loaded scene with what the loader has to say about it.
#[derive(Clone, Debug)]
pub struct LoadedScene {
    /// The validated scene.
    pub scene: Scene,
    /// Things worth telling the user that did not stop the load (a missing MTL, dropped
    /// degenerate triangles, ignored normals, ...). Each names its file and line where known.
    pub warnings: Vec<String>,
    /// What the loader chose where the input left it open: the camera and lights of a model
    /// rendered without a scene file ([`load_model`](super::load_model)). Empty for scene
    /// files, which state everything.
    pub notes: Vec<String>,
    /// Counts and timings.
    pub stats: LoadStats,
    /// Where the scene's origin is in the file's coordinates: every position in `scene` is
    /// the file's less this shift (zero when the scene was already near the origin; see
    /// [`recentring_shift`](super::recentring_shift)).
    pub origin: DVec3,
}

/// A scene file's bytes as text; TOML must be UTF-8, and an error says where it is not.
pub(crate) fn scene_text(label: &str, bytes: Vec<u8>) -> Result<String, SceneError> {
    String::from_utf8(bytes).map_err(|e| syntax::not_utf8(label, e.as_bytes(), &e.utf8_error()))
}

/// Parses and checks a scene file's text and loads every OBJ it names through `files`.
pub(crate) fn load_with(
    files: &dyn Files,
    text: &str,
    base_dir: &Path,
    label: &str,
    limits: &Limits,
) -> Result<LoadedScene, SceneError> {
    let start = Instant::now();
    let text = super::bom::without_bom(text);
    let file: SceneFile = toml::from_str(text).map_err(|e| syntax_error(text, label, e))?;
    let mut spans = Spans::new(text, label);
    let mut warnings: Vec<String> = Vec::new();
    // The glTF files that a camera or lights are taken from, read once.
    let imports = imports::Imports::read(&file, files, &spans, base_dir, limits)?;
    let cam = tables::camera(&mut spans, &file.camera, &imports, &mut warnings)?;
    let ambient = tables::ambient(&mut spans, &file.ambient);
    let (lights, light_places) = tables::lights(&mut spans, &file.lights, &imports)?;
    drop(imports);
    let (materials, material_ids) = tables::materials(&mut spans, &file.materials);
    let render = tables::render(&mut spans, &file.render);
    let mut scene = Scene {
        camera: cam.camera,
        ambient,
        lights,
        materials,
        meshes: Vec::new(),
        render,
    };
    // Check what the file states before reading any OBJ: cheap errors first. The view
    // direction from the exact values: rounding both ends to f32 first could make them equal
    // far from the origin, where the scene is rendered recentred (and checked again then).
    let forward = (cam.look_at.0 - cam.position.0).as_vec3();
    validate::scene_fields_facing(&scene, forward).map_err(|e| spans.issue(e))?;

    let entries = meshes::entries(&spans, &file.meshes, &material_ids, base_dir, &mut scene)?;
    let mut stats = LoadStats {
        obj_files: entries.len(),
        ..LoadStats::default()
    };
    let placed = meshes::add_meshes(
        files,
        &spans,
        &entries,
        (cam.position.0, limits),
        &mut scene,
        &mut stats,
        &mut warnings,
    )?;
    let (empty, origin) = (placed.empty, placed.shift);
    if origin != DVec3::ZERO {
        // The shift comes from the meshes and the camera; a light far on the other side can
        // leave f32 after it, and is refused at its own key.
        let moved = |key: &str, (exact, span): &(DVec3, std::ops::Range<usize>)| {
            let p = shifted(*exact, origin);
            if p.is_finite() {
                Ok(p)
            } else {
                Err(spans.invalid(
                    span,
                    key,
                    super::validate::fmt_dvec3(*exact),
                    format!(
                        "a position within f32's range of the rest of the scene: the scene is rendered moved by {} (next to the origin), which takes this one to {}",
                        super::validate::fmt_vec3(origin.as_vec3()),
                        super::validate::fmt_vec3(p)
                    ),
                ))
            }
        };
        scene.camera.position = moved("camera.position", &cam.position)?;
        scene.camera.look_at = moved("camera.look_at", &cam.look_at)?;
        // A directional light has no position to move.
        for place in &light_places {
            scene.lights[place.light].position =
                moved(&place.key, &(place.exact, place.span.clone()))?;
        }
    }
    camera::check_placed(
        &spans,
        (cam.position.0, cam.look_at.0),
        &scene.camera,
        origin,
        label,
        &mut warnings,
    )?;
    if scene.triangle_count() == 0 {
        let reason = if empty.is_empty() {
            "it has no [[meshes]] entries".to_string()
        } else {
            empty.join("; ")
        };
        return Err(SceneError::NothingToRender {
            at: Location::file(label),
            reason,
        });
    }
    warnings.extend(scene_warnings(&scene, label));
    // Every warning quotes some input; whatever a message builder missed, no control
    // character reaches the terminal.
    let warnings = warnings
        .into_iter()
        .map(|w| escape_controls(&w).into_owned())
        .collect();
    validate_whole(&scene, limits, label)?;
    stats.meshes = scene.meshes.len();
    stats.triangles = scene.triangle_count();
    stats.vertices = scene.meshes.iter().map(|m| m.positions.len()).sum();
    stats.total_time = start.elapsed();
    Ok(LoadedScene {
        scene,
        warnings,
        notes: Vec::new(),
        stats,
        origin,
    })
}

/// What the loaded scene as a whole has to say: nothing lighting it, or
/// materials that return more light than reaches them.
fn scene_warnings(scene: &Scene, label: &str) -> Vec<String> {
    let mut warnings = Vec::new();
    if scene.lights.is_empty() && !scene.emitters_light() {
        warnings.push(format!(
            "{label}: the scene has no [[lights]] (and no emissive mesh with render.area_lights on); only ambient light and emission will show"
        ));
    }
    // Allowed (the lecture's model does not forbid it), but the user should know: the
    // reflected and refracted paths then carry more than the light that arrived.
    for (i, m) in scene.materials.iter().enumerate() {
        let used = scene.meshes.iter().any(|mesh| mesh.material as usize == i);
        if used && m.kr + m.kt > 1.0 {
            warnings.push(format!(
                "{label}: material '{}' has k_r + k_t = {} > 1, so it returns more light than reaches it (not energy conserving); k_r + k_t <= 1 keeps every path's energy from growing",
                m.name,
                m.kr + m.kt
            ));
        }
    }
    warnings
}

/// The final safety net: everything the renderer relies on, with the same rules; a broken
/// resource cap names the scene (or model) file.
pub(crate) fn validate_whole(
    scene: &Scene,
    limits: &Limits,
    label: &str,
) -> Result<(), SceneError> {
    scene.validate_with(limits).map_err(|e| match e {
        SceneError::Limit {
            what,
            value,
            limit,
            flag,
            ..
        } => SceneError::Limit {
            at: Location::file(label),
            what,
            value,
            limit,
            flag,
        },
        other => other,
    })
}
