//! The camera and lights a scene file takes from glTF files: `[camera] from_model = "m.glb"`
//! (with `index = N` for `cameras[N]`) and `[[lights]] from_model = "m.glb"` (every light
//! of the file). Each named file is read once, from disk, before the scene's tables are
//! read; what it gives is in the file's own coordinates (a `[[meshes]]` entry's transform
//! does not move it).

use super::super::error::SceneError;
use super::super::model::Model;
use super::super::validate::Limits;
use super::gltf_meshes::is_gltf;
use super::schema::SceneFile;
use super::sources::Files;
use super::spans::Spans;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// The glTF files a scene file takes its camera or lights from, read.
#[derive(Default)]
pub(super) struct Imports {
    models: HashMap<String, (PathBuf, Model)>,
}

impl Imports {
    /// Reads every file that a `from_model` key of `file` names (paths relative to
    /// `base_dir`), each once.
    pub(super) fn read(
        file: &SceneFile,
        files: &dyn Files,
        spans: &Spans<'_>,
        base_dir: &Path,
        limits: &Limits,
    ) -> Result<Self, SceneError> {
        let mut named: Vec<(String, &Spanned<String>)> = Vec::new();
        if let Some(m) = &file.camera.get_ref().from_model {
            named.push(("camera.from_model".into(), m));
        }
        for (i, l) in file.lights.iter().enumerate() {
            if let Some(m) = &l.get_ref().from_model {
                named.push((format!("lights[{i}].from_model"), m));
            }
        }
        let mut out = Self::default();
        for (key, path) in named {
            if out.models.contains_key(path.get_ref()) {
                continue;
            }
            let written = PathBuf::from(path.get_ref());
            let resolved = base_dir.join(&written);
            if !is_gltf(&written) {
                return Err(spans.invalid(
                    &path.span(),
                    key,
                    format!("{:?}", path.get_ref()),
                    "a glTF file (.gltf or .glb), relative to the scene file",
                ));
            }
            let Some(disk) = files.disk() else {
                return Err(spans.invalid(
                    &path.span(),
                    key,
                    format!("{:?}", path.get_ref()),
                    "nothing here: glTF files are read from disk only, and this scene's files are in memory",
                ));
            };
            std::fs::metadata(&resolved).map_err(|source| SceneError::MissingFile {
                at: spans.at(&path.span()),
                key: key.clone(),
                path: written.clone(),
                resolved: resolved.clone(),
                source,
            })?;
            let model = super::super::gltf_file::read(&resolved, disk, limits)?;
            out.models.insert(path.get_ref().clone(), (resolved, model));
        }
        Ok(out)
    }

    /// The model a `from_model` key names, with the path it was read from (read by
    /// [`Imports::read`]).
    pub(super) fn get(&self, path: &Spanned<String>) -> (&Path, &Model) {
        let (p, m) = &self.models[path.get_ref()];
        (p, m)
    }
}
