//! The MTL files an OBJ names: read through the caller's [`MtlReader`] when tobj asks for
//! them, checked (line lengths, [`mtl::check`]) before tobj parses them, and a broken one
//! costing its own materials (with a warning), never the load. Afterwards, tobj's merged
//! material list is mapped to Phong, each material with the file it came from, and `usemtl`
//! names that match no loaded material are reported.

use super::super::error::{Location, SceneError};
use super::super::excerpt::excerpt;
use super::super::line_limit;
use super::super::mtl::{self, CheckedMtl};
use super::super::texture::mtl::MapStatement;
use super::super::Material;
use super::MtlReader;
use std::cell::{Cell, RefCell};
use std::path::Path;

/// One MTL file as tobj merged it: where its materials start, its label and key lines.
pub(super) struct LoadedLib {
    first: usize,
    label: String,
    index: mtl::MtlIndex,
}

/// tobj's material loader for one OBJ file. tobj calls it once per `mtllib` through a shared
/// reference, hence the cells.
pub(super) struct Libraries<'a> {
    /// The OBJ file's label.
    label: &'a str,
    /// The `mtllib` lines of the OBJ, to place warnings.
    mtllib: &'a [(usize, String)],
    /// `None` skips every library (the scene overrides the material).
    reader: Option<&'a MtlReader<'a>>,
    libs: RefCell<Vec<LoadedLib>>,
    warnings: RefCell<Vec<String>>,
    /// Materials merged by tobj so far.
    merged: Cell<usize>,
}

impl<'a> Libraries<'a> {
    /// A loader for the OBJ file `label` whose `mtllib` lines are `mtllib`.
    pub(super) fn new(
        label: &'a str,
        mtllib: &'a [(usize, String)],
        reader: Option<&'a MtlReader<'a>>,
    ) -> Self {
        Self {
            label,
            mtllib,
            reader,
            libs: RefCell::new(Vec::new()),
            warnings: RefCell::new(Vec::new()),
            merged: Cell::new(0),
        }
    }

    /// Reads, checks and parses the library `path` (as the OBJ wrote it) for tobj.
    pub(super) fn load(&self, path: &Path) -> tobj::MTLLoadResult {
        let Some(reader) = self.reader else {
            return Ok((Vec::new(), Default::default()));
        };
        let written = path.to_string_lossy().to_string();
        let (mtl_label, read) = reader(path);
        let parsed = check_library(&mtl_label, read).and_then(|checked| {
            match tobj::load_mtl_buf(&mut checked.text.as_bytes()) {
                Ok(loaded) => Ok((checked.index, loaded)),
                Err(e) => Err((format!("tobj could not read '{mtl_label}': {e}"), e)),
            }
        });
        match parsed {
            Ok((index, loaded)) => {
                self.libs.borrow_mut().push(LoadedLib {
                    first: self.merged.get(),
                    label: mtl_label,
                    index,
                });
                self.merged.set(self.merged.get() + loaded.0.len());
                Ok(loaded)
            }
            Err((why, e)) => {
                self.warn(&written, &why);
                Err(e)
            }
        }
    }

    /// A library that could not be used, at its `mtllib` line.
    fn warn(&self, written: &str, why: &str) {
        let line = self
            .mtllib
            .iter()
            .find(|(_, p)| *p == written)
            .map(|(l, _)| *l);
        let at = match line {
            Some(l) => Location::line(self.label, l),
            None => Location::file(self.label),
        };
        self.warnings.borrow_mut().push(format!(
            "{at}: mtllib '{}': {why}; its materials fall back to the default material",
            excerpt(written)
        ));
    }

    /// The libraries tobj merged, in order, and the warnings about those it could not.
    pub(super) fn into_parts(self) -> (Vec<LoadedLib>, Vec<String>) {
        (self.libs.into_inner(), self.warnings.into_inner())
    }
}

/// An MTL file's text made safe for tobj, or why it cannot be used and the error to give
/// tobj.
fn check_library(
    label: &str,
    read: Result<String, String>,
) -> Result<CheckedMtl, (String, tobj::LoadError)> {
    let mut text = read.map_err(|reason| {
        (
            format!("cannot read '{label}': {reason}"),
            tobj::LoadError::OpenFileFailed,
        )
    })?;
    super::super::bom::drop_bom(&mut text);
    // Like every MTL problem (and an MTL over the file-size cap), a line over the limit
    // costs the file's materials, not the load.
    let broken = |why: String| {
        (
            format!("broken MTL: {why}"),
            tobj::LoadError::MaterialParseError,
        )
    };
    line_limit::check_line_lengths(label, &text).map_err(|e: SceneError| broken(e.to_string()))?;
    mtl::check(label, &text).map_err(broken)
}

/// The MTL file and texture statements of each material.
type Maps = Vec<(String, Vec<MapStatement>)>;

/// tobj's merged materials mapped to Phong, each located in the MTL file it came from;
/// `None` (with a warning) where the entry is broken. Also each material's MTL file and
/// texture statements.
pub(super) fn map_materials(
    label: &str,
    materials: &[tobj::Material],
    libs: &[LoadedLib],
    warnings: &mut Vec<String>,
) -> (Vec<Option<Material>>, Maps) {
    let no_index = mtl::MtlIndex::default();
    let mut mapped = Vec::with_capacity(materials.len());
    let mut maps = Vec::with_capacity(materials.len());
    for (i, m) in materials.iter().enumerate() {
        let lib = libs.iter().rev().find(|l| l.first <= i);
        let (mtl_label, index) = match lib {
            Some(l) => (l.label.as_str(), &l.index),
            None => (label, &no_index),
        };
        maps.push((
            mtl_label.to_string(),
            index.maps.get(&m.name).cloned().unwrap_or_default(),
        ));
        match mtl::map_material(m, mtl_label, index) {
            Ok((material, notes)) => {
                warnings.extend(notes);
                mapped.push(Some(material));
            }
            Err(w) => {
                warnings.push(w);
                mapped.push(None);
            }
        }
    }
    (mapped, maps)
}

/// One warning per `usemtl` name (at its first line) that names no loaded material.
pub(super) fn unknown_usemtl(
    label: &str,
    usemtl: &[(usize, String)],
    materials: &[tobj::Material],
) -> Vec<String> {
    let known: Vec<&str> = materials.iter().map(|m| m.name.as_str()).collect();
    let mut warned: Vec<&str> = Vec::new();
    let mut warnings = Vec::new();
    for (line, name) in usemtl {
        if !known.contains(&name.as_str()) && !warned.contains(&name.as_str()) {
            warned.push(name);
            let known_list = if known.is_empty() {
                "no MTL material is loaded".to_string()
            } else {
                let names: Vec<_> = known.iter().map(|k| excerpt(k)).collect();
                format!("known: {}", names.join(", "))
            };
            warnings.push(format!(
                "{}: usemtl '{}' names no loaded material ({known_list}); those faces use the default material",
                Location::line(label, *line),
                excerpt(name)
            ));
        }
    }
    warnings
}
