//! A `[[meshes]]` entry that names a glTF file (`.gltf`, `.glb`): the file read by the glTF
//! reader, and every mesh its node tree places turned into one model in the file's
//! coordinates (node transforms applied in f64 and rounded once, normals by the inverse
//! transpose, a mirroring node's winding flipped), with the file's materials, so that the
//! entry's `material` override, its `transform` and the scene's placement then work as for
//! an OBJ file.

use super::super::error::{Location, SceneError};
use super::super::gltf_file;
use super::super::model::placed_normals_and_triangles;
use super::super::obj::{ObjData, ObjModel};
use super::super::validate::{fmt_vec3, Limits};
use super::sources::Files;
use std::path::Path;
use std::time::Instant;

/// Whether `path` names a glTF file, by its extension.
pub(super) fn is_gltf(path: &Path) -> bool {
    path.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .is_some_and(|e| e == "gltf" || e == "glb")
}

/// Reads the glTF file `resolved` as the models of one `[[meshes]]` entry, with its
/// materials unless the entry overrides them (`own_materials` false). glTF files are binary
/// (GLB) or refer to binary buffers, so they are read from disk only.
pub(super) fn read(
    files: &dyn Files,
    resolved: &Path,
    own_materials: bool,
    limits: &Limits,
) -> Result<ObjData, SceneError> {
    let label = resolved.display().to_string();
    let Some(disk) = files.disk() else {
        return Err(SceneError::Model {
            at: Location::file(&label),
            path: None,
            problem: "glTF files are read from disk only, and this scene's files are in memory"
                .into(),
            expected: "an OBJ file, or a scene loaded from disk".into(),
        });
    };
    let start = Instant::now();
    let model = gltf_file::read(resolved, disk, limits)?;
    let mut models = Vec::with_capacity(model.instances.len());
    for inst in &model.instances {
        let part = &model.parts[inst.part];
        let world = inst.world;
        let mut positions = Vec::with_capacity(part.positions.len());
        for p in &part.positions {
            let w = world.transform_point3(p.as_dvec3()).as_vec3();
            if !w.is_finite() {
                return Err(SceneError::Model {
                    at: Location::file(&label),
                    path: Some(inst.key.clone()),
                    problem: format!(
                        "its transform takes vertex {} of '{}' beyond f32's range",
                        fmt_vec3(*p),
                        part.name
                    ),
                    expected: "transforms that keep the model within ±3.4e38".into(),
                });
            }
            positions.push(w);
        }
        let (normals, triangles) = placed_normals_and_triangles(part, world);
        models.push(ObjModel {
            name: part.name.clone(),
            positions,
            normals,
            uvs: part.uvs.clone(),
            triangles,
            material: own_materials.then_some(part.material as usize),
        });
    }
    Ok(ObjData {
        models,
        materials: if own_materials {
            model.materials.into_iter().map(Some).collect()
        } else {
            Vec::new()
        },
        // The glTF reader has attached the materials' textures already.
        maps: Vec::new(),
        warnings: model.warnings,
        parse_time: start.elapsed(),
    })
}
