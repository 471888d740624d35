//! OBJ files through tobj: triangulated, one index per vertex (so per-vertex normals are
//! indexed like positions), one model per object, group and `usemtl` switch.
//!
//! tobj reports errors without line numbers, and a few malformed inputs (a texture or normal
//! index far out of range, a colour with fewer than three numbers in the MTL) make it
//! overflow or panic. So a fast pre-pass over the text checks every face index against the
//! elements defined so far, with the line; after tobj has parsed the file, its (rare) errors
//! are located by re-reading the text, which costs nothing on the path that succeeds.
//!
//! The pre-pass first refuses any OBJ or MTL line longer than [`MAX_LINE_BYTES`]: tobj copies
//! each line into a buffer of its own, so a file that is one enormous line would be held
//! twice, and no real export writes such a line.

use super::error::{Location, SceneError};
use super::mtl;
use super::Material;
use glam::{DVec3, Vec3};
use std::cell::RefCell;
use std::io::BufRead;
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
    pub warnings: Vec<String>,
    /// Time spent in the pre-pass and in tobj.
    pub parse_time: Duration,
}

/// Reads an MTL file named by `mtllib`: given the path as written, returns a label for
/// messages (the resolved path) and the text or the reason it could not be read.
pub(crate) type MtlReader<'a> = dyn Fn(&Path) -> (String, Result<String, String>) + 'a;

/// The longest OBJ or MTL line accepted, in bytes, without its line break. Real exports stay
/// far below it (a face with ten thousand corners fits); a longer line is a broken or hostile
/// file.
pub(crate) const MAX_LINE_BYTES: usize = 1 << 20;

/// The 1-based number of the first line longer than [`MAX_LINE_BYTES`], if any. Reads as a
/// stream and stops one byte past the limit, so a gigantic line is never read whole (nor, with
/// a `BufReader`, held in memory beyond one buffer).
pub(crate) fn first_long_line(reader: impl BufRead) -> std::io::Result<Option<usize>> {
    first_long_line_keeping(reader, None)
}

/// [`first_long_line`], also appending every byte it reads to `keep`: one pass over a file
/// both checks its lines and reads it (`Disk::read`). On a long line `keep` holds what came
/// before it plus at most one line's limit.
pub(crate) fn first_long_line_keeping(
    mut reader: impl BufRead,
    mut keep: Option<&mut Vec<u8>>,
) -> std::io::Result<Option<usize>> {
    let (mut line, mut len) = (1usize, 0usize);
    loop {
        let buf = match reader.fill_buf() {
            Ok(buf) => buf,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        if buf.is_empty() {
            return Ok(None);
        }
        // Look no further than one byte past what this line may still take.
        let room = MAX_LINE_BYTES - len + 1;
        let look = &buf[..buf.len().min(room)];
        match look.iter().position(|&b| b == b'\n') {
            Some(i) => {
                if let Some(k) = keep.as_deref_mut() {
                    k.extend_from_slice(&look[..=i]);
                }
                reader.consume(i + 1);
                line += 1;
                len = 0;
            }
            None => {
                len += look.len();
                if len > MAX_LINE_BYTES {
                    return Ok(Some(line));
                }
                let n = look.len();
                if let Some(k) = keep.as_deref_mut() {
                    k.extend_from_slice(look);
                }
                reader.consume(n);
            }
        }
    }
}

/// What is wrong with line `line` when [`first_long_line`] found it.
pub(crate) fn long_line_message(line: usize) -> String {
    format!("line {line} is longer than {MAX_LINE_BYTES} bytes, the limit for an OBJ or MTL line")
}

/// The error for line `line` of `label` being longer than [`MAX_LINE_BYTES`].
fn long_line_error(label: &str, line: usize) -> SceneError {
    SceneError::Obj {
        at: Location::line(label, line),
        problem: long_line_message(line),
        expected: format!(
            "lines of at most {MAX_LINE_BYTES} bytes; a longer line means a broken file"
        ),
    }
}

/// Refuses a text with a line longer than [`MAX_LINE_BYTES`].
fn check_line_lengths(label: &str, text: &str) -> Result<(), SceneError> {
    match first_long_line(text.as_bytes()) {
        Ok(None) => Ok(()),
        Ok(Some(line)) => Err(long_line_error(label, line)),
        // Reading a byte slice cannot fail; report it as what it would mean.
        Err(e) => Err(SceneError::Obj {
            at: Location::file(label),
            problem: format!("cannot scan the text: {e}"),
            expected: "a readable text file".into(),
        }),
    }
}

/// What the pre-pass learned.
#[derive(Default)]
struct Prescan {
    /// `usemtl` names with their lines, as tobj reads them.
    usemtl: Vec<(usize, String)>,
    /// `mtllib` paths with their lines.
    mtllib: Vec<(usize, String)>,
    /// Lines holding polylines (`l`), which tobj would turn into filled polygons.
    polylines: Vec<usize>,
    /// Faces with fewer than three vertices.
    short_faces: usize,
    /// Faces with more than three vertices (triangulated as fans).
    polygons: usize,
}

fn index_problem(
    label: &str,
    line: usize,
    element: &str,
    what: &str,
    index: isize,
    defined: usize,
) -> SceneError {
    let expected = if defined == 0 {
        format!("an index of an existing {what}, but no {what} is defined before this line")
    } else {
        format!("an index from 1 to {defined}, or from -{defined} to -1 counting back")
    };
    SceneError::Obj {
        at: Location::line(label, line),
        problem: format!(
            "face element `{element}` refers to {what} {index}, which does not exist ({defined} defined so far)"
        ),
        expected,
    }
}

/// Checks one `f` statement's indices against the counts so far; returns how many vertices
/// the face has.
fn check_face<'a>(
    label: &str,
    line: usize,
    words: impl Iterator<Item = &'a str>,
    counts: [usize; 3],
) -> Result<usize, SceneError> {
    const WHAT: [&str; 3] = ["vertex", "texture coordinate", "normal"];
    let mut n = 0;
    for element in words {
        n += 1;
        let mut parts = element.split('/');
        for (k, what) in WHAT.iter().enumerate() {
            let Some(part) = parts.next() else { break };
            if part.is_empty() && k > 0 {
                continue;
            }
            let Ok(index) = part.parse::<isize>() else {
                return Err(SceneError::Obj {
                    at: Location::line(label, line),
                    problem: format!("face element `{element}` is not a vertex reference"),
                    expected: "v, v/vt, v/vt/vn or v//vn with integer indices".into(),
                });
            };
            let defined = counts[k];
            let ok = if index > 0 {
                index.unsigned_abs() <= defined
            } else {
                index < 0 && index.unsigned_abs() <= defined
            };
            if !ok {
                return Err(index_problem(label, line, element, what, index, defined));
            }
        }
        if parts.next().is_some() {
            return Err(SceneError::Obj {
                at: Location::line(label, line),
                problem: format!("face element `{element}` has more than three indices"),
                expected: "v, v/vt, v/vt/vn or v//vn".into(),
            });
        }
    }
    Ok(n)
}

/// tobj's reading of `usemtl NAME` / `mtllib PATH`: everything after the first space.
fn after_first_space(line: &str) -> String {
    line.split_once(' ')
        .unwrap_or_default()
        .1
        .trim()
        .to_string()
}

fn prescan(label: &str, text: &str) -> Result<Prescan, SceneError> {
    check_line_lengths(label, text)?;
    let mut scan = Prescan::default();
    let mut counts = [0usize; 3];
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => counts[0] += 1,
            Some("vt") => counts[1] += 1,
            Some("vn") => counts[2] += 1,
            Some("f") => {
                let n = check_face(label, i + 1, words, counts)?;
                if n < 3 {
                    scan.short_faces += 1;
                } else if n > 3 {
                    scan.polygons += 1;
                }
            }
            Some("l") => scan.polylines.push(i + 1),
            Some("usemtl") => scan.usemtl.push((i + 1, after_first_space(line))),
            Some("mtllib") => scan.mtllib.push((i + 1, after_first_space(line))),
            _ => {}
        }
    }
    Ok(scan)
}

/// tobj's reading of a `v` line (x y z, optionally w or r g b), or why it fails.
fn parse_v(words: &[&str]) -> Result<Vec3, &'static str> {
    let xyz: Vec<f32> = words
        .iter()
        .take(3)
        .map(|w| w.parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|_| "a coordinate is not a number")?;
    if xyz.len() < 3 {
        return Err("fewer than three coordinates");
    }
    let mut p = Vec3::new(xyz[0], xyz[1], xyz[2]);
    match words.len() {
        3 | 6 => {}
        4 => {
            let w: f32 = words[3]
                .parse()
                .map_err(|_| "the weight w is not a number")?;
            if w == 0.0 {
                return Err("the weight w is 0");
            }
            p /= w;
        }
        _ => return Err("a wrong number of values"),
    }
    Ok(p)
}

/// Finds the line that made tobj fail, by re-reading the text with tobj's rules.
fn diagnose(label: &str, text: &str, err: tobj::LoadError) -> SceneError {
    use tobj::LoadError as E;
    let (key, expected): (&str, &str) = match err {
        E::PositionParseError | E::ScalingByZeroError | E::ColorParseError => (
            "v",
            "`v x y z`, `v x y z w` with w != 0, or `v x y z r g b`, all numbers",
        ),
        E::NormalParseError => ("vn", "`vn x y z` with three numbers"),
        E::TexcoordParseError => ("vt", "`vt u v` with at least two numbers"),
        E::MaterialParseError => ("usemtl", "`usemtl NAME` with a name"),
        E::FaceColorOutOfBounds => (
            "v",
            "vertex colours on every `v` line (`v x y z r g b`) or on none",
        ),
        _ => ("", ""),
    };
    for (i, line) in text.lines().enumerate() {
        let words: Vec<&str> = line.split_whitespace().collect();
        if key.is_empty() || words.first() != Some(&key) {
            continue;
        }
        let args = &words[1..];
        let problem = match key {
            "v" if err == E::FaceColorOutOfBounds => {
                (args.len() != 6).then_some("no vertex colour, while other vertices have one")
            }
            "v" => parse_v(args).err(),
            "vn" => (args.len() < 3 || args[..3].iter().any(|w| w.parse::<f32>().is_err()))
                .then_some("fewer than three numbers"),
            "vt" => (args.len() < 2 || args[..2].iter().any(|w| w.parse::<f32>().is_err()))
                .then_some("fewer than two numbers"),
            _ => after_first_space(line).is_empty().then_some("no name"),
        };
        if let Some(problem) = problem {
            return SceneError::Obj {
                at: Location::line(label, i + 1),
                problem: format!("`{}`: {problem}", line.trim()),
                expected: expected.into(),
            };
        }
    }
    SceneError::Obj {
        at: Location::file(label),
        problem: format!("tobj could not read the file: {err}"),
        expected: "a Wavefront OBJ file".into(),
    }
}

/// The line of the first `v` statement whose position is not finite.
fn non_finite_vertex_line(text: &str) -> Option<(usize, String)> {
    text.lines().enumerate().find_map(|(i, line)| {
        let words: Vec<&str> = line.split_whitespace().collect();
        (words.first() == Some(&"v"))
            .then(|| parse_v(&words[1..]).ok())
            .flatten()
            .filter(|p| !p.is_finite())
            .map(|_| (i + 1, line.trim().to_string()))
    })
}

/// One MTL file as tobj merged it: where its materials start, its label and key lines.
struct LoadedLib {
    first: usize,
    label: String,
    index: mtl::MtlIndex,
}

/// Parses an OBJ text. `mtl` reads the files that `mtllib` names; `None` skips them (the
/// scene overrides the material), so that every face gets the default material.
pub(crate) fn parse(
    label: &str,
    stem: &str,
    text: &str,
    mtl: Option<&MtlReader<'_>>,
) -> Result<ObjData, SceneError> {
    let start = Instant::now();
    let scan = prescan(label, text)?;
    let mut warnings = Vec::new();

    // tobj parses `l a b c` as a filled triangle: hide polylines from it.
    let filtered;
    let text = if scan.polylines.is_empty() {
        text
    } else {
        warnings.push(format!(
            "{}: {} polyline (`l`) statement(s) ignored; only faces (`f`) are rendered",
            Location::line(label, scan.polylines[0]),
            scan.polylines.len()
        ));
        let mut lines = scan.polylines.iter().peekable();
        filtered = text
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
        &filtered
    };
    if scan.short_faces > 0 {
        warnings.push(format!(
            "{label}: {} face(s) with fewer than three vertices ignored",
            scan.short_faces
        ));
    }

    let libs: RefCell<Vec<LoadedLib>> = RefCell::new(Vec::new());
    let lib_warnings: RefCell<Vec<String>> = RefCell::new(Vec::new());
    let merged = RefCell::new(0usize);
    let options = tobj::LoadOptions {
        single_index: true,
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let result = tobj::load_obj_buf(&mut text.as_bytes(), &options, |path: &Path| {
        let Some(reader) = mtl else {
            return Ok((Vec::new(), Default::default()));
        };
        let written = path.to_string_lossy().to_string();
        let line = scan
            .mtllib
            .iter()
            .find(|(_, p)| *p == written)
            .map(|(l, _)| *l);
        let at = match line {
            Some(l) => Location::line(label, l),
            None => Location::file(label),
        };
        let (mtl_label, read) = reader(path);
        let fail = |why: String| {
            lib_warnings.borrow_mut().push(format!(
                "{at}: mtllib '{written}': {why}; its materials fall back to the default material"
            ));
        };
        let text = match read {
            Ok(t) => t,
            Err(reason) => {
                fail(format!("cannot read '{mtl_label}': {reason}"));
                return Err(tobj::LoadError::OpenFileFailed);
            }
        };
        // Like every MTL problem (and an MTL over the file-size cap), a line over the limit
        // costs the file's materials, not the load.
        if let Err(e) = check_line_lengths(&mtl_label, &text) {
            fail(format!("broken MTL: {e}"));
            return Err(tobj::LoadError::MaterialParseError);
        }
        let checked = match mtl::check(&mtl_label, &text) {
            Ok(c) => c,
            Err(why) => {
                fail(format!("broken MTL: {why}"));
                return Err(tobj::LoadError::MaterialParseError);
            }
        };
        match tobj::load_mtl_buf(&mut checked.text.as_bytes()) {
            Ok(loaded) => {
                let mut first = merged.borrow_mut();
                libs.borrow_mut().push(LoadedLib {
                    first: *first,
                    label: mtl_label,
                    index: checked.index,
                });
                *first += loaded.0.len();
                Ok(loaded)
            }
            Err(e) => {
                fail(format!("tobj could not read '{mtl_label}': {e}"));
                Err(e)
            }
        }
    });
    let (models, materials) = result.map_err(|e| diagnose(label, text, e))?;
    let parse_time = start.elapsed();
    warnings.extend(lib_warnings.into_inner());
    let libs = libs.into_inner();

    // tobj returns an error instead of materials only when no library loaded at all, and
    // that has been reported above.
    let tobj_materials = materials.unwrap_or_default();
    let mut mapped = Vec::with_capacity(tobj_materials.len());
    for (i, m) in tobj_materials.iter().enumerate() {
        let lib = libs.iter().rev().find(|l| l.first <= i);
        let (mtl_label, index) = match lib {
            Some(l) => (l.label.as_str(), &l.index),
            None => (label, &mtl::MtlIndex::default()),
        };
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

    if mtl.is_some() {
        let known: Vec<&str> = tobj_materials.iter().map(|m| m.name.as_str()).collect();
        let mut warned: Vec<&str> = Vec::new();
        for (line, name) in &scan.usemtl {
            if !known.contains(&name.as_str()) && !warned.contains(&name.as_str()) {
                warned.push(name);
                let known_list = if known.is_empty() {
                    "no MTL material is loaded".to_string()
                } else {
                    format!("known: {}", known.join(", "))
                };
                warnings.push(format!(
                    "{}: usemtl '{name}' names no loaded material ({known_list}); those faces use the default material",
                    Location::line(label, *line)
                ));
            }
        }
    }

    let mut out = Vec::with_capacity(models.len());
    let mut normals_dropped = Vec::new();
    for model in models {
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
                    model.name
                ),
                expected: "finite coordinates (no NaN or infinity, and within ±3.4e38)".into(),
            });
        }
        let triangles: Vec<[u32; 3]> = mesh
            .indices
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        let normals = if mesh.normals.is_empty() {
            None
        } else if mesh.normals.len() != mesh.positions.len() {
            normals_dropped.push(format!("'{}' (some faces have none)", model.name));
            None
        } else {
            let n: Vec<Vec3> = mesh
                .normals
                .chunks_exact(3)
                .map(|c| Vec3::new(c[0], c[1], c[2]).normalize_or_zero())
                .collect();
            if n.contains(&Vec3::ZERO) {
                normals_dropped.push(format!("'{}' (a zero or non-finite normal)", model.name));
                None
            } else {
                Some(n)
            }
        };
        let name = if model.name == "unnamed_object" {
            stem.to_string()
        } else {
            model.name
        };
        out.push(ObjModel {
            name,
            positions,
            normals,
            triangles,
            material: mesh.material_id.filter(|&i| i < mapped.len()),
        });
    }
    if !normals_dropped.is_empty() {
        warnings.push(format!(
            "{label}: vertex normals ignored (face normals used instead) for {}",
            normals_dropped.join(", ")
        ));
    }
    Ok(ObjData {
        models: out,
        materials: mapped,
        warnings,
        parse_time,
    })
}

/// Removes triangles that repeat a vertex index or have zero area (exactly collinear corners,
/// tested in f64 where the products of f32 coordinates are exact, or a cross product that
/// vanishes or overflows in f32, which is what the backends compute). Returns how many went.
pub(crate) fn drop_degenerate(positions: &[Vec3], triangles: &mut Vec<[u32; 3]>) -> usize {
    let before = triangles.len();
    triangles.retain(|&[a, b, c]| {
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
    });
    before - triangles.len()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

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

    /// A reader that counts what is read from it, to show where the scan stops.
    struct Counted<R> {
        inner: R,
        read: usize,
    }

    impl<R: Read> Read for Counted<R> {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            let n = self.inner.read(buf)?;
            self.read += n;
            Ok(n)
        }
    }

    #[test]
    fn line_lengths_are_checked_up_to_the_limit_and_no_further() {
        let ok = format!("v 0 0 0\n#{}\r\nf 1 1 1\n", "x".repeat(MAX_LINE_BYTES - 2));
        assert_eq!(
            first_long_line(ok.as_bytes()).unwrap(),
            None,
            "a line of exactly the limit"
        );
        let long = format!("v 0 0 0\n\n#{}\nv 1 0 0\n", "x".repeat(MAX_LINE_BYTES));
        assert_eq!(first_long_line(long.as_bytes()).unwrap(), Some(3));
        let e = prescan("a.obj", &long).err().unwrap().to_string();
        assert!(
            e.starts_with("a.obj:3:") && e.contains("1048576 bytes"),
            "{e}"
        );
        assert_eq!(first_long_line(&b""[..]).unwrap(), None);
        assert_eq!(first_long_line(&b"no line break"[..]).unwrap(), None);

        // 1 GiB of one line behind a small buffer: the scan gives up one byte past the limit.
        const BUFFER: usize = 64 << 10;
        let endless = b"v 0 0 0\n".chain(std::io::repeat(b'x').take(1 << 30));
        let mut r = std::io::BufReader::with_capacity(
            BUFFER,
            Counted {
                inner: endless,
                read: 0,
            },
        );
        assert_eq!(first_long_line(&mut r).unwrap(), Some(2));
        let read = r.get_ref().read;
        assert!(
            read > 8 + MAX_LINE_BYTES && read <= 8 + MAX_LINE_BYTES + 1 + BUFFER,
            "read {read} bytes"
        );
    }

    #[test]
    fn prescan_reports_the_line_of_a_bad_index() {
        let e = prescan("a.obj", "v 0 0 0\nv 1 0 0\n\nf 1 2 3\n")
            .err()
            .unwrap()
            .to_string();
        assert!(e.starts_with("a.obj:4:"), "{e}");
        assert!(e.contains("vertex 3") && e.contains("from 1 to 2"), "{e}");
    }
}
