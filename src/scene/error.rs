//! Scene errors: every message names the file, the line where it is known, the key or
//! element at fault, and what would have been accepted.

use super::excerpt::{escape_controls, excerpt, name_text, path_text};
use crate::mesh::MeshError;
use std::fmt;
use std::path::PathBuf;

/// Where a problem is: a file (or a label such as `scene` for scenes built in code) and, when
/// known, a 1-based line and column.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Location {
    /// The file as the user named it (or a label).
    pub file: String,
    /// 1-based line, when known.
    pub line: Option<u32>,
    /// 1-based column, when known.
    pub column: Option<u32>,
}

impl Location {
    /// A whole file (or label), no line.
    pub fn file(file: impl Into<String>) -> Self {
        Self {
            file: file.into(),
            line: None,
            column: None,
        }
    }

    /// A line of a file.
    pub fn line(file: impl Into<String>, line: usize) -> Self {
        Self {
            file: file.into(),
            line: Some(u32::try_from(line).unwrap_or(u32::MAX)),
            column: None,
        }
    }

    /// The label used for scenes built in code, which have no file.
    pub(crate) fn in_code() -> Self {
        Self::file("scene")
    }
}

impl fmt::Display for Location {
    /// `file:line:column`, the form editors and terminals turn into links.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&escape_controls(&self.file))?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
            if let Some(column) = self.column {
                write!(f, ":{column}")?;
            }
        }
        Ok(())
    }
}

/// What went wrong while reading or checking a scene.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SceneError {
    /// The scene file itself cannot be read.
    #[error(
        "cannot read scene file '{}': {source}; expected a readable TOML file",
        path_text(path)
    )]
    Read {
        /// The path given.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },

    /// The TOML is malformed, a value has the wrong type, a key is unknown or missing.
    #[error("{at}: {}{}", key.as_deref().map(|k| format!("in `{}`: ", name_text(k))).unwrap_or_default(), escape_controls(message))]
    Syntax {
        /// Where.
        at: Location,
        /// The key path (e.g. `camera.fov`), when the position lies inside one.
        key: Option<String>,
        /// The parser's message, which says what was expected.
        message: String,
    },

    /// An input exceeds a resource cap (file size, triangles, samples); a flag can raise it.
    #[error("{at}: {what} is {value}, over the limit of {limit}; raise the limit with {flag} if this is intended")]
    Limit {
        /// Where.
        at: Location,
        /// What was measured, e.g. "the file size in bytes".
        what: String,
        /// The measured value.
        value: u64,
        /// The cap.
        limit: u64,
        /// The command-line flag that raises it.
        flag: &'static str,
    },

    /// A value has the right type but makes no sense (negative, NaN, out of range, ...).
    #[error(
        "{at}: `{}` = {} is not accepted; expected {expected}",
        name_text(key),
        name_text(value)
    )]
    Invalid {
        /// Where.
        at: Location,
        /// The key path, in the scene file's names (or the `Scene` field path for scenes built
        /// in code).
        key: String,
        /// The offending value, as text.
        value: String,
        /// What would be accepted.
        expected: String,
    },

    /// A file that the scene refers to cannot be read.
    #[error("{at}: `{}` = \"{}\": cannot read '{}': {source}; expected a path to a readable file, relative to the folder of the scene file", name_text(key), path_text(path), path_text(resolved))]
    MissingFile {
        /// Where the reference is.
        at: Location,
        /// The key holding the path.
        key: String,
        /// The path as written.
        path: PathBuf,
        /// The path that was tried.
        resolved: PathBuf,
        /// Why it could not be read.
        #[source]
        source: std::io::Error,
    },

    /// An OBJ file is malformed or refers to something that does not exist.
    #[error("{at}: {}; expected {expected}", escape_controls(problem))]
    Obj {
        /// The OBJ file and line.
        at: Location,
        /// What is wrong.
        problem: String,
        /// What would be accepted.
        expected: String,
    },

    /// A model file (glTF, or an OBJ rendered without a scene file) is malformed, refers to
    /// something that is missing, or asks for what is not supported. `path` is the glTF JSON
    /// path of the element at fault (such as `meshes[2].primitives[0].indices`), when there
    /// is one.
    #[error("{at}: {}{}; expected {expected}", path.as_deref().map(|p| format!("`{}`: ", name_text(p))).unwrap_or_default(), escape_controls(problem))]
    Model {
        /// The file (and line, for JSON syntax errors).
        at: Location,
        /// The JSON path, when the problem lies in one element.
        path: Option<String>,
        /// What is wrong.
        problem: String,
        /// What would be accepted.
        expected: String,
    },

    /// A material name that no material has.
    #[error(
        "{at}: `{}` = \"{}\" names no known material; {}",
        name_text(key),
        excerpt(name),
        known_materials(known)
    )]
    UnknownMaterial {
        /// Where.
        at: Location,
        /// The key holding the name.
        key: String,
        /// The name given.
        name: String,
        /// The names that would be accepted.
        known: Vec<String>,
    },

    /// The scene file gives no triangle to render: no `[[meshes]]` entry, or every entry's
    /// triangles were dropped. Refused while loading, so that every command (`info` as well
    /// as `render`) says the same before any acceleration structure is built.
    #[error("{at}: the scene has nothing to render: {reason}; expected at least one [[meshes]] entry whose OBJ file has a face of three or more corners and non-zero area")]
    NothingToRender {
        /// The scene file.
        at: Location,
        /// What each entry gave and why none of it is left.
        reason: String,
    },

    /// A mesh fails the checks every backend relies on.
    #[error("{at}: {source}")]
    Mesh {
        /// The file it came from (or `scene`).
        at: Location,
        /// The problem.
        #[source]
        source: MeshError,
    },
}

fn known_materials(known: &[String]) -> String {
    if known.is_empty() {
        "no materials are defined: add a `[materials.NAME]` table".to_string()
    } else {
        let quoted: Vec<String> = known
            .iter()
            .map(|k| format!("\"{}\"", excerpt(k)))
            .collect();
        format!("expected one of: {}", quoted.join(", "))
    }
}

impl SceneError {
    /// The location the error points at, if it has one.
    pub fn location(&self) -> Option<&Location> {
        match self {
            Self::Read { .. } => None,
            Self::Syntax { at, .. }
            | Self::Invalid { at, .. }
            | Self::MissingFile { at, .. }
            | Self::Obj { at, .. }
            | Self::Model { at, .. }
            | Self::UnknownMaterial { at, .. }
            | Self::Mesh { at, .. }
            | Self::NothingToRender { at, .. }
            | Self::Limit { at, .. } => Some(at),
        }
    }
}
