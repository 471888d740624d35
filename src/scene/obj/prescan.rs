//! Reading OBJ text line by line with tobj's own rules, where tobj cannot help: the pre-pass
//! that runs before tobj (line lengths, face indices checked against the elements defined so
//! far, the `usemtl` and `mtllib` lines, polylines and polygons), and the diagnosis that
//! finds the line behind one of tobj's errors, which carry none.

use super::super::error::{Location, SceneError};
use super::super::excerpt::excerpt;
use super::super::line_limit;
use glam::Vec3;

/// What the pre-pass learned.
#[derive(Default)]
pub(super) struct Prescan {
    /// `usemtl` names with their lines, as tobj reads them.
    pub usemtl: Vec<(usize, String)>,
    /// `mtllib` paths with their lines.
    pub mtllib: Vec<(usize, String)>,
    /// Lines holding polylines (`l`), which tobj would turn into filled polygons.
    pub polylines: Vec<usize>,
    /// Lines holding faces with fewer than three vertices (a bare `f` among them), which
    /// tobj refuses as an "invalid polygon" without a line.
    pub short_faces: Vec<usize>,
}

/// The error for a face element's index `index` that refers to no existing `what`.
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
            "face element `{}` refers to {what} {index}, which does not exist ({defined} defined so far)",
            excerpt(element)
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
                    problem: format!(
                        "face element `{}` is not a vertex reference",
                        excerpt(element)
                    ),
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
                problem: format!(
                    "face element `{}` has more than three indices",
                    excerpt(element)
                ),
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

/// The pre-pass: refuses long lines and face indices that point at no element defined so
/// far, with their line, and notes what tobj would read differently from the file.
pub(super) fn prescan(label: &str, text: &str) -> Result<Prescan, SceneError> {
    line_limit::check_line_lengths(label, text)?;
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
                    scan.short_faces.push(i + 1);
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
pub(super) fn diagnose(label: &str, text: &str, err: tobj::LoadError) -> SceneError {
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
                problem: format!("`{}`: {problem}", excerpt(line.trim())),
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
pub(super) fn non_finite_vertex_line(text: &str) -> Option<(usize, String)> {
    text.lines().enumerate().find_map(|(i, line)| {
        let words: Vec<&str> = line.split_whitespace().collect();
        (words.first() == Some(&"v"))
            .then(|| parse_v(&words[1..]).ok())
            .flatten()
            .filter(|p| !p.is_finite())
            .map(|_| (i + 1, excerpt(line.trim()).into_owned()))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prescan_reports_the_line_of_a_bad_index() {
        let e = prescan("a.obj", "v 0 0 0\nv 1 0 0\n\nf 1 2 3\n")
            .err()
            .unwrap()
            .to_string();
        assert!(e.starts_with("a.obj:4:"), "{e}");
        assert!(e.contains("vertex 3") && e.contains("from 1 to 2"), "{e}");
    }

    #[test]
    fn prescan_refuses_a_long_line_first() {
        let long = format!("v 0 0 0\n\n#{}\nf 1 2 3\n", "x".repeat(1 << 20));
        let e = prescan("a.obj", &long).err().unwrap().to_string();
        assert!(
            e.starts_with("a.obj:3:") && e.contains("1048576 bytes"),
            "{e}"
        );
    }
}
