//! The `[[meshes]]` entries: their own checks (path, material, transform) before any OBJ is
//! read, then every OBJ (or glTF file, `gltf_meshes`) read and parsed in parallel and placed
//! into the scene in file order,
//! with its materials shared, its transform applied, its degenerate triangles dropped and
//! every mesh named uniquely.

use super::super::error::SceneError;
use super::super::excerpt::{escape_controls, excerpt, path_text};
use super::super::obj::{self, ObjData, ObjModel};
use super::super::recentre::Bounds;
use super::super::transform::Transform;
use super::super::validate::{self, fmt_vec3, Limits};
use super::super::{Material, MaterialId, Mesh, Scene};
use super::placement::{Dropped, PartSpans, Placement};
use super::schema::{FileValue, MeshFile, TransformFile};
use super::sources::Files;
use super::spans::Spans;
use super::LoadStats;
use glam::{DVec3, Vec3};
use rayon::prelude::*;
use std::collections::HashMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// A `[[meshes]]` entry after its own checks.
pub(super) struct MeshEntry {
    /// `meshes[i]`.
    key: String,
    file: PathBuf,
    resolved: PathBuf,
    file_span: Range<usize>,
    material: Option<MaterialId>,
    transform: Transform,
    transform_span: Range<usize>,
    /// Where the transform's parts are written.
    parts: PartSpans,
}

/// The materials a `[[meshes]]` entry may name.
struct MaterialNames<'m> {
    /// The file's materials by name.
    ids: &'m HashMap<String, MaterialId>,
    /// Their names and `default`, for the message about an unknown one.
    known: Vec<String>,
}

/// Checks every `[[meshes]]` entry, in file order, and stops at the first broken one. The
/// scene holds the file's materials; naming `default` without defining it adds
/// [`Material::default`] to them.
pub(super) fn entries(
    spans: &Spans<'_>,
    meshes: &[Spanned<MeshFile>],
    ids: &HashMap<String, MaterialId>,
    base_dir: &Path,
    scene: &mut Scene,
) -> Result<Vec<MeshEntry>, SceneError> {
    let mut known: Vec<String> = scene.materials.iter().map(|m| m.name.clone()).collect();
    if !known.iter().any(|k| k == "default") {
        known.push("default".into());
    }
    let names = MaterialNames { ids, known };
    meshes
        .iter()
        .enumerate()
        .map(|(i, m)| entry(spans, i, m.get_ref(), &names, base_dir, scene))
        .collect()
}

fn entry(
    spans: &Spans<'_>,
    i: usize,
    m: &MeshFile,
    names: &MaterialNames<'_>,
    base_dir: &Path,
    scene: &mut Scene,
) -> Result<MeshEntry, SceneError> {
    let key = format!("meshes[{i}]");
    let path = PathBuf::from(m.file.get_ref());
    if m.file.get_ref().trim().is_empty() {
        return Err(spans.invalid(
            &m.file.span(),
            format!("{key}.file"),
            "\"\"",
            "the path of an OBJ file (or a glTF file, .gltf or .glb), relative to the scene file",
        ));
    }
    let material = match &m.material {
        None => None,
        Some(name) => Some(entry_material(spans, &key, name, names, scene)?),
    };
    let (transform, transform_span) = match &m.transform {
        Some(t) => (
            check_transform(spans, &format!("{key}.transform"), t)?,
            t.span(),
        ),
        None => (Transform::IDENTITY, m.file.span()),
    };
    let parts = m.transform.as_ref().map_or_else(PartSpans::default, |t| {
        let t = t.get_ref();
        PartSpans {
            translate: t.translate.as_ref().map(Spanned::span),
            rotate: t.rotate.as_ref().map(Spanned::span),
            scale: t.scale.as_ref().map(Spanned::span),
        }
    });
    Ok(MeshEntry {
        key,
        resolved: base_dir.join(&path),
        file: path,
        file_span: m.file.span(),
        material,
        transform,
        transform_span,
        parts,
    })
}

/// The material an entry names: one of the file's, or the default material.
fn entry_material(
    spans: &Spans<'_>,
    key: &str,
    name: &Spanned<String>,
    names: &MaterialNames<'_>,
    scene: &mut Scene,
) -> Result<MaterialId, SceneError> {
    match names.ids.get(name.get_ref()) {
        Some(&id) => Ok(id),
        None if name.get_ref() == "default" => Ok(default_material(scene)),
        None => Err(SceneError::UnknownMaterial {
            at: spans.at(&name.span()),
            key: format!("{key}.material"),
            name: name.get_ref().clone(),
            known: names.known.clone(),
        }),
    }
}

/// A mesh's `transform` table, each part checked where it is written.
fn check_transform(
    spans: &Spans<'_>,
    key: &str,
    t: &Spanned<TransformFile>,
) -> Result<Transform, SceneError> {
    let t = t.get_ref();
    let id = Transform::IDENTITY;
    let translate = format!("an array [x, y, z] of {}", validate::FINITE);
    let rotate = "finite angles in degrees [about x, about y, about z]";
    let scale = "a finite, non-zero number or array [sx, sy, sz] of them (negative mirrors)";
    let non_zero = |s: Vec3| s.is_finite() && s.cmpne(Vec3::ZERO).all();
    // Checked as f32 (the scene's coordinates must fit it), kept in f64 as written.
    transform_part(
        spans,
        key,
        "translate",
        &t.translate,
        Vec3::is_finite,
        &translate,
    )?;
    Ok(Transform {
        translate: t
            .translate
            .as_ref()
            .map_or(id.translate, |v| v.get_ref().exact()),
        rotate_degrees: transform_part(spans, key, "rotate", &t.rotate, Vec3::is_finite, rotate)?
            .unwrap_or(id.rotate_degrees),
        scale: transform_part(spans, key, "scale", &t.scale, non_zero, scale)?.unwrap_or(id.scale),
    })
}

/// The part `field` of the transform table `key`, if it is written; refused at its span
/// unless `ok`.
fn transform_part<T: FileValue<Value = Vec3>>(
    spans: &Spans<'_>,
    key: &str,
    field: &str,
    value: &Option<Spanned<T>>,
    ok: fn(Vec3) -> bool,
    expected: &str,
) -> Result<Option<Vec3>, SceneError> {
    let Some(v) = value else { return Ok(None) };
    let vec = v.get_ref().clone().value();
    if ok(vec) {
        Ok(Some(vec))
    } else {
        Err(spans.invalid(&v.span(), format!("{key}.{field}"), fmt_vec3(vec), expected))
    }
}

/// What [`add_meshes`] placed.
pub(super) struct Placed {
    /// For each entry that gave no triangle, what it gave and where (for the error when no
    /// entry gave any).
    pub empty: Vec<String>,
    /// The recentring shift taken off every position (`recentre::recentring_shift` of the
    /// placed meshes and `camera`).
    pub shift: DVec3,
}

/// Reads and parses every entry's OBJ in parallel, then places them into `scene` in file
/// order, so that the first error, the mesh names and the shared materials do not depend on
/// which file finished first. Positions are placed in f64 and moved by the recentring shift
/// of the meshes and the `camera` position before they are rounded to f32; `limits` bounds
/// the glTF files.
pub(super) fn add_meshes(
    files: &dyn Files,
    spans: &Spans<'_>,
    entries: &[MeshEntry],
    (camera, limits): (DVec3, &Limits),
    scene: &mut Scene,
    stats: &mut LoadStats,
    warnings: &mut Vec<String>,
) -> Result<Placed, SceneError> {
    let parsed: Vec<Result<ObjData, SceneError>> = entries
        .par_iter()
        .map(|e| read_obj(files, spans, e, limits))
        .collect();
    let shift = placed_bounds(entries, &parsed, camera).shift();
    let mut taken_names: HashMap<String, usize> = HashMap::new();
    let mut empty = Vec::new();
    for (entry, data) in entries.iter().zip(parsed) {
        let data = data?;
        stats.obj_parse_time += data.parse_time;
        warnings.extend(data.warnings.iter().cloned());
        let (added, dropped) = add_obj(
            scene,
            spans,
            (entry, shift),
            data,
            &mut taken_names,
            stats,
            warnings,
        )?;
        if added == 0 {
            empty.push(format!(
                "{} `{}` ({}) gave no triangle: {}",
                entry.key,
                path_text(&entry.file),
                spans.at(&entry.file_span),
                if dropped > 0 {
                    format!("all its {dropped} triangle(s) are degenerate (repeated vertex or zero area) and were dropped")
                } else {
                    "it has no face of three or more corners".to_string()
                }
            ));
        }
    }
    Ok(Placed { empty, shift })
}

/// The bounds of every mesh as its transform places it, and of the camera, in f64 (files
/// that failed to parse are skipped: their error comes first anyway).
fn placed_bounds(
    entries: &[MeshEntry],
    parsed: &[Result<ObjData, SceneError>],
    camera: DVec3,
) -> Bounds {
    let mut bounds = Bounds::default();
    bounds.grow(camera);
    for (entry, data) in entries.iter().zip(parsed) {
        let Ok(data) = data else { continue };
        let t = &entry.transform;
        let linear = t.linear_f64();
        for p in data.models.iter().flat_map(|m| &m.positions) {
            bounds.grow(t.place(&linear, *p, DVec3::ZERO));
        }
    }
    bounds
}

/// The material used where none is given: the file's `[materials.default]` if it has one,
/// else [`Material::default`], added once.
fn default_material(scene: &mut Scene) -> MaterialId {
    if let Some(i) = scene.materials.iter().position(|m| m.name == "default") {
        return i as MaterialId;
    }
    scene.materials.push(Material::default());
    (scene.materials.len() - 1) as MaterialId
}

fn read_obj(
    files: &dyn Files,
    spans: &Spans<'_>,
    e: &MeshEntry,
    limits: &Limits,
) -> Result<ObjData, SceneError> {
    let missing = |err: std::io::Error| SceneError::MissingFile {
        at: spans.at(&e.file_span),
        key: format!("{}.file", e.key),
        path: e.file.clone(),
        resolved: e.resolved.clone(),
        source: err,
    };
    if super::gltf_meshes::is_gltf(&e.resolved) {
        if files.disk().is_some() {
            std::fs::metadata(&e.resolved).map_err(missing)?;
        }
        return super::gltf_meshes::read(files, &e.resolved, e.material.is_none(), limits);
    }
    let text = files.read(&e.resolved).map_err(missing)?;
    let label = e.resolved.display().to_string();
    let stem = e
        .resolved
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "mesh".into());
    let obj_dir = e
        .resolved
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let reader = |mtl: &Path| {
        let path = obj_dir.join(mtl);
        let label = path.display().to_string();
        let text = files.read(&path).map_err(|err| err.to_string());
        (label, text)
    };
    let mtl: Option<&obj::MtlReader<'_>> = if e.material.is_some() {
        None
    } else {
        Some(&reader)
    };
    let mut data = obj::parse(&label, &stem, &text, mtl)?;
    obj::load_textures(&mut data, &|p| {
        files.read_bytes(p).map_err(|e| e.to_string())
    });
    Ok(data)
}

/// Places one OBJ's models into the scene: materials, transform, degenerate triangles, names.
/// Returns how many meshes it added and how many degenerate triangles it dropped.
fn add_obj(
    scene: &mut Scene,
    spans: &Spans<'_>,
    (entry, shift): (&MeshEntry, DVec3),
    data: ObjData,
    taken_names: &mut HashMap<String, usize>,
    stats: &mut LoadStats,
    warnings: &mut Vec<String>,
) -> Result<(usize, usize), SceneError> {
    let label = entry.resolved.display().to_string();
    let file_name = entry
        .resolved
        .file_name()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| label.clone());
    let ids = share_materials(scene, &data.materials);
    let parts = part_counts(&data.models);

    let (mut dropped, mut by_transform) = (0, 0);
    let mut empty = Vec::new();
    let before = scene.meshes.len();
    for mut model in data.models {
        let material = match entry.material {
            Some(id) => id,
            None => match model.material.and_then(|i| ids.get(i).copied().flatten()) {
                Some(id) => id,
                None => default_material(scene),
            },
        };
        let d = transform_model(spans, (entry, shift), &label, &mut model)?;
        dropped += d.total;
        by_transform += d.by_transform;
        if model.triangles.is_empty() {
            empty.push(excerpt(&model.name).into_owned());
            continue;
        }
        // Names are shown (`whitted info`, messages): a hostile object name must not reach
        // the terminal as it is.
        let mut name = format!("{}/{}", escape_controls(&file_name), excerpt(&model.name));
        // An object split by `usemtl` gets the material in its name.
        if parts.get(&model.name).copied().unwrap_or(0) > 1 {
            name = format!("{name}/{}", scene.materials[material as usize].name);
        }
        scene.meshes.push(Mesh {
            name: unique_name(name, taken_names),
            positions: model.positions,
            normals: model.normals,
            uvs: model.uvs,
            triangles: model.triangles,
            material,
        });
    }
    stats.degenerate_dropped += dropped;
    let added = scene.meshes.len() - before;
    let dropped_by = (dropped, by_transform);
    warnings.extend(obj_warnings(
        spans, entry, &label, dropped_by, &empty, added,
    ));
    Ok((added, dropped))
}

/// The scene id of each MTL material, `None` where the MTL entry was broken. A material equal
/// to one the scene has already (the same OBJ used twice) shares its id.
fn share_materials(scene: &mut Scene, materials: &[Option<Material>]) -> Vec<Option<MaterialId>> {
    materials
        .iter()
        .map(|m| {
            m.as_ref()
                .map(|m| match scene.materials.iter().position(|x| x == m) {
                    Some(i) => i as MaterialId,
                    None => {
                        scene.materials.push(m.clone());
                        (scene.materials.len() - 1) as MaterialId
                    }
                })
        })
        .collect()
}

/// How many models bear each object name (more than one when `usemtl` split the object).
fn part_counts(models: &[ObjModel]) -> HashMap<String, usize> {
    let mut parts = HashMap::new();
    for m in models {
        *parts.entry(m.name.clone()).or_default() += 1;
    }
    parts
}

/// Applies the entry's transform to a model (refused when it overflowed or flattened it),
/// forgets normals it made unusable and drops the triangles it (or the file) made
/// degenerate.
fn transform_model(
    spans: &Spans<'_>,
    (entry, shift): (&MeshEntry, DVec3),
    label: &str,
    model: &mut ObjModel,
) -> Result<Dropped, SceneError> {
    let placement = Placement {
        key: &entry.key,
        transform: &entry.transform,
        shift,
        span: &entry.transform_span,
        parts: &entry.parts,
    };
    let dropped = placement.apply(spans, label, model)?;
    if model
        .normals
        .as_ref()
        .is_some_and(|n| n.contains(&Vec3::ZERO))
    {
        model.normals = None;
    }
    Ok(dropped)
}

/// `name`, or `name#n` for the `n`-th mesh of that name.
pub(crate) fn unique_name(name: String, taken_names: &mut HashMap<String, usize>) -> String {
    let n = taken_names.entry(name.clone()).or_insert(0);
    *n += 1;
    if *n > 1 {
        format!("{name}#{n}")
    } else {
        name
    }
}

/// What placing one OBJ has to say: dropped triangles, skipped objects, or nothing placed.
fn obj_warnings(
    spans: &Spans<'_>,
    entry: &MeshEntry,
    label: &str,
    (dropped, by_transform): (usize, usize),
    empty: &[String],
    added: usize,
) -> Vec<String> {
    let mut warnings = Vec::new();
    if dropped > 0 {
        warnings.push(format!(
            "{label}: dropped {dropped} degenerate triangle(s) (repeated vertex or zero area){}",
            if by_transform > 0 && entry.transform.is_identity() {
                format!(
                    ", {by_transform} of them made degenerate by moving the scene next to the origin (f32 rounding there brings their corners together)"
                )
            } else if by_transform > 0 {
                format!(
                    ", {by_transform} of them made degenerate by `{}.transform` (f32 rounding after it brings their corners together)",
                    entry.key
                )
            } else {
                String::new()
            }
        ));
    }
    if !empty.is_empty() && added > 0 {
        warnings.push(format!(
            "{label}: object(s) without triangles skipped: {}",
            empty.join(", ")
        ));
    }
    if added == 0 {
        warnings.push(format!(
            "{}: `{}` has no triangles to render",
            spans.at(&entry.file_span),
            path_text(&entry.file)
        ));
    }
    warnings
}
