//! glTF 2.0 files (`.gltf` with external or data-URI buffers, `.glb`) read into a
//! [`Model`]: the `gltf` crate parses and validates the JSON (every reference in range,
//! the required extensions known), and this module reads the buffers, the accessors
//! ([`accessor`]), the meshes, the node tree with its transforms, cameras and lights
//! ([`nodes`]) and the materials ([`material`]) itself, with bounds checks and the JSON path
//! of the element at fault in every error. What is read, mapped and ignored is the glTF
//! table in `docs/scene-format.md`.

mod accessor;
mod material;
mod nodes;
mod textures;

use super::error::{Location, SceneError};
use super::file::{Disk, LoadStats};
use super::model::{Convention, Model, Part};
use super::validate::Limits;
use base64::Engine;
use gltf::mesh::Mode;
use std::path::Path;

/// The extensions this reader understands (the others get one warning each).
const UNDERSTOOD: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_materials_emissive_strength",
    "KHR_materials_transmission",
    "KHR_materials_ior",
    "KHR_texture_transform",
];

/// A parsed document with its buffers' bytes.
pub(super) struct Reader<'d> {
    /// The file, for messages.
    label: &'d str,
    document: &'d gltf::Document,
    buffers: Vec<Vec<u8>>,
    /// The most elements an accessor may have (three per allowed triangle), checked before
    /// anything is allocated for it: a count is only a number in the JSON.
    max_elements: u64,
}

impl Reader<'_> {
    /// An error at the JSON path `at`.
    fn error(&self, at: &str, problem: String, expected: String) -> SceneError {
        SceneError::Model {
            at: Location::file(self.label),
            path: Some(at.to_string()),
            problem,
            expected,
        }
    }

    /// The bytes of a buffer view, checked to lie within its buffer.
    fn view(&self, view: &gltf::buffer::View<'_>) -> Result<&[u8], SceneError> {
        let buffer = &self.buffers[view.buffer().index()];
        let (start, len) = (view.offset() as u128, view.length() as u128);
        if start + len > buffer.len() as u128 {
            return Err(self.error(
                &format!("bufferViews[{}]", view.index()),
                format!(
                    "the view (bytes {start} to {}) runs past the {} bytes of buffers[{}]",
                    start + len,
                    buffer.len(),
                    view.buffer().index()
                ),
                "a buffer view within its buffer".into(),
            ));
        }
        Ok(&buffer[view.offset()..view.offset() + view.length()])
    }
}

/// Reads a `.gltf` or `.glb` file and everything it refers to (buffers relative to its
/// folder), bounded by `limits`.
pub(crate) fn read(path: &Path, disk: &Disk, limits: &Limits) -> Result<Model, SceneError> {
    let label = path.display().to_string();
    let bytes = disk.read_scene(path).map_err(|e| SceneError::Model {
        at: Location::file(&label),
        path: None,
        problem: format!("cannot read it: {e}"),
        expected: "a readable .gltf or .glb file".into(),
    })?;
    let gltf = parse(&label, &bytes)?;
    drop(bytes);
    let base = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let mut warnings = Vec::new();
    let buffers = read_buffers(&label, &gltf, base, disk)?;
    let reader = Reader {
        label: &label,
        document: &gltf.document,
        buffers,
        max_elements: limits.max_triangles.saturating_mul(3),
    };
    for ext in gltf.document.extensions_used() {
        if !UNDERSTOOD.contains(&ext) {
            warnings.push(format!(
                "{label}: the extension {} is not read; what it adds is ignored",
                super::excerpt::excerpt(ext)
            ));
        }
    }
    let post_order = nodes::check_cycles(&reader)?;
    let mut textures = textures::Textures {
        base,
        disk,
        cache: Default::default(),
    };
    let materials = material::map_all(&reader, &mut textures, &mut warnings)?;
    let (parts, by_mesh) = read_meshes(&reader, &mut warnings)?;
    let mut model = Model {
        parts,
        instances: Vec::new(),
        materials: materials.materials,
        cameras: Vec::new(),
        camera_order: Vec::new(),
        lights: Vec::new(),
        skipped_lights: 0,
        warnings: Vec::new(),
        convention: Convention::Gltf,
        stats: LoadStats::default(),
    };
    // Primitives without a material use the glTF default material, added once.
    for part in &mut model.parts {
        if part.material == material::DEFAULT {
            part.material = model.materials.len() as u32;
        }
    }
    if model
        .parts
        .iter()
        .any(|p| p.material as usize == model.materials.len())
    {
        model.materials.push(material::default_material());
    }
    nodes::walk(
        &reader,
        &post_order,
        &by_mesh,
        limits,
        &mut model,
        &mut warnings,
    )?;
    model.warnings = warnings;
    Ok(model)
}

/// Parses and validates the JSON (or GLB container): syntax errors with their line and
/// column, validation errors with their JSON path.
fn parse(label: &str, bytes: &[u8]) -> Result<gltf::Gltf, SceneError> {
    let gltf = gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| match e {
        gltf::Error::Deserialize(e) => SceneError::Model {
            at: Location {
                file: label.to_string(),
                line: u32::try_from(e.line()).ok().filter(|&l| l > 0),
                column: u32::try_from(e.column()).ok().filter(|&c| c > 0),
            },
            path: None,
            problem: format!("the JSON cannot be read: {e}"),
            expected: "a glTF 2.0 JSON document".into(),
        },
        gltf::Error::Binary(e) => SceneError::Model {
            at: Location::file(label),
            path: None,
            problem: format!("the GLB container is malformed: {e:?}"),
            expected: "a GLB file: a 12-byte header, a JSON chunk and an optional BIN chunk, with lengths that match the file".into(),
        },
        other => SceneError::Model {
            at: Location::file(label),
            path: None,
            problem: format!("it cannot be read: {other}"),
            expected: "a glTF 2.0 file".into(),
        },
    })?;
    let root = gltf.document.as_json();
    // gltf-json's validation indexes the accessors with each primitive's POSITION before it
    // checks that index, and panics on one out of range: check it first.
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            for (semantic, index) in &prim.attributes {
                if index.value() >= root.accessors.len() {
                    let name = match semantic {
                        gltf::json::validation::Checked::Valid(s) => s.to_string(),
                        gltf::json::validation::Checked::Invalid => "?".into(),
                    };
                    return Err(SceneError::Model {
                        at: Location::file(label),
                        path: Some(format!(
                            "meshes[{m}].primitives[{p}].attributes[\"{name}\"]"
                        )),
                        problem: format!(
                            "refers to accessors[{}], which does not exist (the file has {})",
                            index.value(),
                            root.accessors.len()
                        ),
                        expected: "an index below the length of the array it refers to".into(),
                    });
                }
            }
        }
    }
    let mut errors = Vec::new();
    use gltf::json::validation::Validate;
    root.validate(root, gltf::json::Path::new, &mut |path, error| {
        errors.push((path(), error));
    });
    if let Some((path, error)) = errors.first() {
        use gltf::json::validation::Error as E;
        let (problem, expected) = match error {
            E::IndexOutOfBounds => (
                "refers to an element that does not exist".to_string(),
                "an index below the length of the array it refers to".to_string(),
            ),
            E::Missing => (
                "is required but missing".to_string(),
                "the property the glTF 2.0 specification requires here".to_string(),
            ),
            E::Invalid => (
                "has a value the glTF 2.0 specification does not allow".to_string(),
                "a value the specification allows".to_string(),
            ),
            E::Oversize => (
                "is larger than this machine can address".to_string(),
                "a smaller size".to_string(),
            ),
            E::Unsupported => (
                "names a required extension that is not supported".to_string(),
                format!("only these required extensions: {}", UNDERSTOOD.join(", ")),
            ),
        };
        let more = if errors.len() > 1 {
            format!(" (and {} more problem(s))", errors.len() - 1)
        } else {
            String::new()
        };
        let problem = format!("{problem}{more}");
        return Err(SceneError::Model {
            at: Location::file(label),
            path: Some(path.as_str().to_string()),
            problem,
            expected,
        });
    }
    Ok(gltf)
}

/// Every buffer's bytes: the GLB's BIN chunk, a data URI, or a file relative to `base`
/// (read with the same size cap as every other file), each at least as long as it declares.
fn read_buffers(
    label: &str,
    gltf: &gltf::Gltf,
    base: &Path,
    disk: &Disk,
) -> Result<Vec<Vec<u8>>, SceneError> {
    let error = |i: usize, problem: String, expected: &str| SceneError::Model {
        at: Location::file(label),
        path: Some(format!("buffers[{i}]")),
        problem,
        expected: expected.into(),
    };
    let mut out = Vec::new();
    for buffer in gltf.document.buffers() {
        let i = buffer.index();
        let data = match buffer.source() {
            gltf::buffer::Source::Bin => gltf.blob.clone().ok_or_else(|| {
                error(
                    i,
                    "has no uri, so it is the GLB's BIN chunk, but the file has none".into(),
                    "a uri, or a .glb file with a BIN chunk",
                )
            })?,
            gltf::buffer::Source::Uri(uri) => {
                if let Some(data) = uri.strip_prefix("data:") {
                    decode_data_uri(data).map_err(|why| {
                        error(
                            i,
                            format!("its data URI cannot be read: {why}"),
                            "a data URI of the form data:application/octet-stream;base64,...",
                        )
                    })?
                } else if uri.contains("://") || uri.starts_with('/') {
                    return Err(error(
                        i,
                        format!(
                            "its uri \"{}\" is not a relative file path",
                            super::excerpt::excerpt(uri)
                        ),
                        "a data URI or a path relative to the glTF file",
                    ));
                } else {
                    let relative = percent_decode(uri);
                    let resolved = base.join(&relative);
                    disk.read_scene(&resolved).map_err(|e| {
                        error(
                            i,
                            format!(
                                "cannot read '{}': {e}",
                                super::excerpt::path_text(&resolved)
                            ),
                            "a readable file, relative to the glTF file's folder",
                        )
                    })?
                }
            }
        };
        if data.len() < buffer.length() {
            return Err(SceneError::Model {
                at: Location::file(label),
                path: Some(format!("buffers[{i}].byteLength")),
                problem: format!(
                    "the buffer declares {} bytes, but its data has {}",
                    buffer.length(),
                    data.len()
                ),
                expected: "a byteLength no larger than the buffer's data".into(),
            });
        }
        out.push(data);
    }
    Ok(out)
}

/// The bytes of a data URI after `data:`: only base64 payloads, which is what glTF
/// writers produce.
fn decode_data_uri(data: &str) -> Result<Vec<u8>, String> {
    let (header, payload) = data
        .split_once(',')
        .ok_or_else(|| "it has no ',' before its data".to_string())?;
    if !header.ends_with(";base64") {
        return Err("it is not base64-encoded (no ;base64 before the ',')".into());
    }
    base64::engine::general_purpose::STANDARD
        .decode(payload.trim())
        .map_err(|e| format!("invalid base64: {e}"))
}

/// `%20` and the like decoded (a URI's path); invalid escapes are kept as written.
fn percent_decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = |c: u8| (c as char).to_digit(16);
        if b[i] == b'%' && i + 2 < b.len() {
            if let (Some(h), Some(l)) = (hex(b[i + 1]), hex(b[i + 2])) {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Every mesh's triangle primitives as parts, and for each mesh the parts it gave. Other
/// primitive modes are skipped with one warning per mesh.
fn read_meshes(
    r: &Reader<'_>,
    warnings: &mut Vec<String>,
) -> Result<(Vec<Part>, Vec<Vec<usize>>), SceneError> {
    let mut parts = Vec::new();
    let mut by_mesh = Vec::new();
    for mesh in r.document.meshes() {
        let m = mesh.index();
        let mesh_name = mesh
            .name()
            .map(|n| super::excerpt::excerpt(n).into_owned())
            .unwrap_or_else(|| format!("mesh{m}"));
        let mut mine = Vec::new();
        let mut skipped = Vec::new();
        for prim in mesh.primitives() {
            let p = prim.index();
            let at = format!("meshes[{m}].primitives[{p}]");
            let mode = prim.mode();
            if !matches!(
                mode,
                Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
            ) {
                skipped.push(format!("primitive {p} ({mode:?})"));
                continue;
            }
            let Some(pos) = prim.get(&gltf::Semantic::Positions) else {
                skipped.push(format!("primitive {p} (no POSITION)"));
                continue;
            };
            let positions = r.vec3s(&pos, &format!("{at}.attributes[\"POSITION\"]"))?;
            let normals = match prim.get(&gltf::Semantic::Normals) {
                None => None,
                Some(acc) => {
                    let key = format!("{at}.attributes[\"NORMAL\"]");
                    let n = r.vec3s(&acc, &key)?;
                    if n.len() != positions.len() {
                        return Err(r.error(
                            &key,
                            format!(
                                "accessors[{}] has {} normals for {} positions",
                                acc.index(),
                                n.len(),
                                positions.len()
                            ),
                            "one normal per position".into(),
                        ));
                    }
                    let n: Vec<_> = n.into_iter().map(|v| v.normalize_or_zero()).collect();
                    if n.contains(&glam::Vec3::ZERO) {
                        warnings.push(format!(
                            "{}: {at}: a NORMAL is zero, so mesh '{mesh_name}' is shaded with face normals",
                            r.label
                        ));
                        None
                    } else {
                        Some(n)
                    }
                }
            };
            let uvs = texcoords(r, &at, &prim, positions.len(), &mesh_name, warnings)?;
            let indices = match prim.indices() {
                Some(acc) => r.indices(&acc, &format!("{at}.indices"), positions.len())?,
                None => (0..positions.len() as u32).collect(),
            };
            let triangles = triangles(r, &at, mode, &indices)?;
            mine.push(parts.len());
            parts.push(Part {
                name: if mesh.primitives().len() > 1 {
                    format!("{mesh_name}/{p}")
                } else {
                    mesh_name.clone()
                },
                positions,
                normals,
                uvs,
                triangles,
                material: prim
                    .material()
                    .index()
                    .map_or(material::DEFAULT, |i| i as u32),
            });
        }
        if !skipped.is_empty() {
            warnings.push(format!(
                "{}: mesh '{mesh_name}' (meshes[{m}]): skipped {}; only triangle primitives are rendered",
                r.label,
                skipped.join(", ")
            ));
        }
        by_mesh.push(mine);
    }
    Ok((parts, by_mesh))
}

/// A primitive's TEXCOORD_0, one per position, when it has them as floats; other types
/// (normalized integers) are passed over with a warning.
fn texcoords(
    r: &Reader<'_>,
    at: &str,
    prim: &gltf::Primitive<'_>,
    vertices: usize,
    mesh_name: &str,
    warnings: &mut Vec<String>,
) -> Result<Option<Vec<glam::Vec2>>, SceneError> {
    let Some(acc) = prim.get(&gltf::Semantic::TexCoords(0)) else {
        return Ok(None);
    };
    let key = format!("{at}.attributes[\"TEXCOORD_0\"]");
    if acc.data_type() != gltf::accessor::DataType::F32 {
        warnings.push(format!(
            "{}: {key}: mesh '{mesh_name}' has {:?} texture coordinates; only FLOAT ones are read, so its textures are sampled at (0, 0)",
            r.label,
            acc.data_type()
        ));
        return Ok(None);
    }
    let uvs = r.vec2s(&acc, &key)?;
    if uvs.len() != vertices {
        return Err(r.error(
            &key,
            format!(
                "accessors[{}] has {} texture coordinates for {vertices} positions",
                acc.index(),
                uvs.len()
            ),
            "one texture coordinate per position".into(),
        ));
    }
    Ok(Some(uvs))
}

/// The triangles of a primitive's index list in its mode (triangles, strip or fan), all
/// counter-clockwise as the file means them.
fn triangles(
    r: &Reader<'_>,
    at: &str,
    mode: Mode,
    idx: &[u32],
) -> Result<Vec<[u32; 3]>, SceneError> {
    Ok(match mode {
        Mode::Triangles => {
            if idx.len() % 3 != 0 {
                return Err(r.error(
                    at,
                    format!(
                        "a TRIANGLES primitive has {} indices (or vertices, without indices)",
                        idx.len()
                    ),
                    "a multiple of 3".into(),
                ));
            }
            idx.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect()
        }
        // Every other triangle of a strip is wound the other way: swap its first two.
        Mode::TriangleStrip => (2..idx.len())
            .map(|i| {
                if i % 2 == 0 {
                    [idx[i - 2], idx[i - 1], idx[i]]
                } else {
                    [idx[i - 1], idx[i - 2], idx[i]]
                }
            })
            .collect(),
        _ => (2..idx.len())
            .map(|i| [idx[i - 1], idx[i], idx[0]])
            .collect(),
    })
}
