//! An OBJ file (with its MTL files) as a model, so that `whitted render model.obj` takes
//! the same path as a glTF file: framing camera, default light, f64 placement.

use super::{Convention, Instance, Model, Part};
use crate::scene::error::{Location, SceneError};
use crate::scene::file::{Disk, Files, LoadStats};
use crate::scene::{obj, Material, MaterialId};
use glam::DMat4;

/// An OBJ file (and its MTL files, relative to it) as a model: one part per object, group
/// and material, placed where the file puts it.
pub(crate) fn from_obj(path: &std::path::Path, disk: &Disk) -> Result<Model, SceneError> {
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
    let mut data = obj::parse(&label, &stem, &text, Some(&reader))?;
    obj::load_textures(&mut data, &|p| {
        disk.read_scene(p).map_err(|e| e.to_string())
    });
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
            uvs: m.uvs,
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
