//! OBJ files through tobj: triangulated, one index per vertex (so per-vertex normals are
//! indexed like positions), one model per object, group and `usemtl` switch.
//!
//! tobj reports errors without line numbers, and a few malformed inputs (a texture or normal
//! index far out of range, a colour with fewer than three numbers in the MTL) make it
//! overflow or panic. So a fast pre-pass over the text ([`prescan`](mod@prescan)) checks
//! every face index against the elements defined so far, with the line; after tobj has
//! parsed the file, its (rare) errors are located by re-reading the text, which costs
//! nothing on the path that succeeds. The MTL files are read and checked by [`mtllib`].

mod mtllib;
mod prescan;

use super::error::{Location, SceneError};
use super::excerpt::excerpt;
use super::texture::load::TextureCache;
use super::texture::mtl::{attach, MapStatement};
use super::Material;
use glam::{DVec3, Vec3};
use mtllib::Libraries;
use prescan::{diagnose, non_finite_vertex_line, prescan, Prescan};
use std::borrow::Cow;
use std::path::Path;
use std::time::{Duration, Instant};

/// One tobj model: an object or group, with one material.
#[derive(Clone, Debug, Default)]
pub(crate) struct ObjModel {
    /// The object or group name (the file stem when the file has none).
    pub name: String,
    pub positions: Vec<Vec3>,
    /// Unit normals, one per position, when every face of the model had them.
    pub normals: Option<Vec<Vec3>>,
    /// Texture coordinates (`vt`, flipped to glTF's convention: `v` down), one per position,
    /// when every face of the model had them.
    pub uvs: Option<Vec<glam::Vec2>>,
    pub triangles: Vec<[u32; 3]>,
    /// Index into [`ObjData::materials`], `None` for "the default material".
    pub material: Option<usize>,
}

/// Everything read from one OBJ file and its MTL files.
#[derive(Clone, Debug, Default)]
pub(crate) struct ObjData {
    pub models: Vec<ObjModel>,
    /// The MTL materials in tobj's order, mapped to Phong; `None` where the MTL entry was
    /// broken (a warning says why, and the default material stands in).
    pub materials: Vec<Option<Material>>,
    /// Each material's MTL file (its label) and texture statements, read by
    /// [`load_textures`].
    pub maps: Vec<(String, Vec<MapStatement>)>,
    pub warnings: Vec<String>,
    /// Time spent in the pre-pass and in tobj.
    pub parse_time: Duration,
}

/// Reads an MTL file named by `mtllib`: given the path as written, returns a label for
/// messages (the resolved path) and the text or the reason it could not be read.
pub(crate) type MtlReader<'a> = dyn Fn(&Path) -> (String, Result<String, String>) + 'a;

/// Parses an OBJ text. `mtl` reads the files that `mtllib` names; `None` skips them (the
/// scene overrides the material), so that every face gets the default material.
pub(crate) fn parse(
    label: &str,
    stem: &str,
    text: &str,
    mtl: Option<&MtlReader<'_>>,
) -> Result<ObjData, SceneError> {
    let start = Instant::now();
    let text = super::bom::without_bom(text);
    let scan = prescan(label, text)?;
    let mut warnings = Vec::new();
    let text = hide_ignored(label, text, &scan, &mut warnings);

    let libraries = Libraries::new(label, &scan.mtllib, mtl);
    let options = tobj::LoadOptions {
        single_index: true,
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let result = tobj::load_obj_buf(&mut text.as_bytes(), &options, |path: &Path| {
        libraries.load(path)
    });
    let (models, materials) = result.map_err(|e| diagnose(label, &text, e))?;
    let parse_time = start.elapsed();
    let (libs, lib_warnings) = libraries.into_parts();
    warnings.extend(lib_warnings);

    // tobj returns an error instead of materials only when no library loaded at all, and
    // that has been reported above.
    let tobj_materials = materials.unwrap_or_default();
    let (materials, maps) = mtllib::map_materials(label, &tobj_materials, &libs, &mut warnings);
    if mtl.is_some() {
        warnings.extend(mtllib::unknown_usemtl(label, &scan.usemtl, &tobj_materials));
    }
    let models = convert_models(label, stem, &text, models, materials.len(), &mut warnings)?;
    Ok(ObjData {
        models,
        materials,
        maps,
        warnings,
        parse_time,
    })
}

/// Reads the texture maps of `data`'s materials: files relative to each MTL file, through
/// `read`, each image decoded once. A map that cannot be used is a warning, and its material
/// keeps the factor.
pub(crate) fn load_textures(data: &mut ObjData, read: &dyn Fn(&Path) -> Result<Vec<u8>, String>) {
    let mut cache = TextureCache::default();
    let ObjData {
        materials,
        maps,
        warnings,
        ..
    } = data;
    for (m, (mtl_label, statements)) in materials.iter_mut().zip(maps.iter()) {
        let (Some(m), false) = (m, statements.is_empty()) else {
            continue;
        };
        let dir = Path::new(mtl_label)
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        attach(m, statements, (mtl_label, &dir), read, &mut cache, warnings);
    }
}

/// The text with the lines that are ignored (with a warning) blanked: polylines (`l`), which
/// tobj parses as filled polygons, and faces with fewer than three vertices, which tobj
/// refuses without a line. Line numbers stay as they were.
fn hide_ignored<'t>(
    label: &str,
    text: &'t str,
    scan: &Prescan,
    warnings: &mut Vec<String>,
) -> Cow<'t, str> {
    if let Some(&first) = scan.polylines.first() {
        warnings.push(format!(
            "{}: {} polyline (`l`) statement(s) ignored; only faces (`f`) are rendered",
            Location::line(label, first),
            scan.polylines.len()
        ));
    }
    if let Some(&first) = scan.short_faces.first() {
        warnings.push(format!(
            "{}: {} face(s) with fewer than three vertices ignored (the first on this line); a face needs at least three corners",
            Location::line(label, first),
            scan.short_faces.len()
        ));
    }
    if scan.polylines.is_empty() && scan.short_faces.is_empty() {
        return Cow::Borrowed(text);
    }
    let mut hidden: Vec<usize> = scan
        .polylines
        .iter()
        .chain(&scan.short_faces)
        .copied()
        .collect();
    hidden.sort_unstable();
    let mut lines = hidden.iter().peekable();
    let filtered = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if lines.peek() == Some(&&(i + 1)) {
                lines.next();
                ""
            } else {
                l
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    Cow::Owned(filtered)
}

/// tobj's models as ours, in order; `materials` is how many materials were mapped.
fn convert_models(
    label: &str,
    stem: &str,
    text: &str,
    models: Vec<tobj::Model>,
    materials: usize,
    warnings: &mut Vec<String>,
) -> Result<Vec<ObjModel>, SceneError> {
    let mut out = Vec::with_capacity(models.len());
    let mut normals_dropped = Vec::new();
    for model in models {
        out.push(convert_model(
            label,
            stem,
            text,
            model,
            materials,
            &mut normals_dropped,
        )?);
    }
    if !normals_dropped.is_empty() {
        warnings.push(format!(
            "{label}: vertex normals ignored (face normals used instead) for {}",
            normals_dropped.join(", ")
        ));
    }
    Ok(out)
}

/// One tobj model as ours; a non-finite vertex is an error at its line.
fn convert_model(
    label: &str,
    stem: &str,
    text: &str,
    model: tobj::Model,
    materials: usize,
    normals_dropped: &mut Vec<String>,
) -> Result<ObjModel, SceneError> {
    let mesh = model.mesh;
    let positions: Vec<Vec3> = mesh
        .positions
        .chunks_exact(3)
        .map(|c| Vec3::new(c[0], c[1], c[2]))
        .collect();
    if positions.iter().any(|p| !p.is_finite()) {
        let (line, statement) = non_finite_vertex_line(text).unwrap_or_default();
        return Err(SceneError::Obj {
            at: if line > 0 {
                Location::line(label, line)
            } else {
                Location::file(label)
            },
            problem: format!(
                "vertex `{statement}` of object '{}' is not finite",
                excerpt(&model.name)
            ),
            expected: "finite coordinates (no NaN or infinity, and within ±3.4e38)".into(),
        });
    }
    let triangles: Vec<[u32; 3]> = mesh
        .indices
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    let normals = unit_normals(&mesh, &model.name, normals_dropped);
    // OBJ's `vt` has its origin at the image's bottom-left corner; ours is glTF's top-left.
    // tobj gives none unless every face has them; a non-finite one drops them all.
    let uvs = (mesh.texcoords.len() == 2 * positions.len() && !positions.is_empty())
        .then(|| {
            mesh.texcoords
                .chunks_exact(2)
                .map(|c| glam::Vec2::new(c[0], 1.0 - c[1]))
                .collect::<Vec<_>>()
        })
        .filter(|t| t.iter().all(|uv| uv.is_finite()));
    let name = if model.name == "unnamed_object" {
        stem.to_string()
    } else {
        model.name
    };
    Ok(ObjModel {
        name,
        positions,
        normals,
        uvs,
        triangles,
        material: mesh.material_id.filter(|&i| i < materials),
    })
}

/// A mesh's vertex normals, normalised, or `None` (noted in `dropped` under the model's
/// name) when some faces have none or one is zero or not finite.
fn unit_normals(mesh: &tobj::Mesh, name: &str, dropped: &mut Vec<String>) -> Option<Vec<Vec3>> {
    if mesh.normals.is_empty() {
        return None;
    }
    if mesh.normals.len() != mesh.positions.len() {
        dropped.push(format!("'{}' (some faces have none)", excerpt(name)));
        return None;
    }
    let n: Vec<Vec3> = mesh
        .normals
        .chunks_exact(3)
        .map(|c| Vec3::new(c[0], c[1], c[2]).normalize_or_zero())
        .collect();
    if n.contains(&Vec3::ZERO) {
        dropped.push(format!("'{}' (a zero or non-finite normal)", excerpt(name)));
        None
    } else {
        Some(n)
    }
}

/// Removes triangles that repeat a vertex index or have zero area (exactly collinear corners,
/// tested in f64 where the products of f32 coordinates are exact, or a cross product that
/// vanishes or overflows in f32, which is what the backends compute). Returns how many went.
pub(crate) fn drop_degenerate(positions: &[Vec3], triangles: &mut Vec<[u32; 3]>) -> usize {
    let before = triangles.len();
    triangles.retain(|&t| kept(positions, t));
    before - triangles.len()
}

/// Whether [`drop_degenerate`] keeps the triangle `[a, b, c]`.
pub(crate) fn kept(positions: &[Vec3], [a, b, c]: [u32; 3]) -> bool {
    if a == b || b == c || a == c {
        return false;
    }
    let (Some(&pa), Some(&pb), Some(&pc)) = (
        positions.get(a as usize),
        positions.get(b as usize),
        positions.get(c as usize),
    ) else {
        return false;
    };
    let n32 = (pb - pa).cross(pc - pa);
    if !n32.is_finite() || n32 == Vec3::ZERO {
        return false;
    }
    let (da, db, dc) = (pa.as_dvec3(), pb.as_dvec3(), pc.as_dvec3());
    (db - da).cross(dc - da) != DVec3::ZERO
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn degenerate_triangles_are_counted() {
        let p = [
            Vec3::ZERO,
            Vec3::X,
            Vec3::Y,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::ZERO,
        ];
        let mut t = vec![[0, 1, 2], [0, 0, 1], [0, 1, 3], [0, 4, 1], [0, 1, 9]];
        assert_eq!(drop_degenerate(&p, &mut t), 4);
        assert_eq!(t, vec![[0, 1, 2]]);
    }
}
