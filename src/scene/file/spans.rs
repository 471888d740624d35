//! Where things are in the scene file's text: line and column of a byte offset, the key path
//! at an offset (for syntax errors), and [`Spans`], which records for every checked `Scene`
//! field the file's key and span, so that a broken rule reports the file's own key
//! (`camera.fov`, `materials.glass.ior`) and its line.

use super::super::error::{Location, SceneError};
use super::super::validate::Issue;
use super::schema::FileValue;
use std::collections::HashMap;
use std::ops::Range;
use toml::Spanned;

/// 1-based line and column of a byte offset.
fn line_column(text: &str, offset: usize) -> (u32, u32) {
    let offset = offset.min(text.len());
    let before = text.get(..offset).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before
        .get(line_start..)
        .map_or(1, |s| s.chars().count() + 1);
    let clamp = |n: usize| u32::try_from(n).unwrap_or(u32::MAX);
    (clamp(line), clamp(column))
}

/// A TOML key as it must be written: bare when it can be, quoted otherwise.
pub(super) fn toml_key(k: &str) -> String {
    if !k.is_empty()
        && k.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        k.to_string()
    } else {
        format!("{k:?}")
    }
}

/// Every key of a parsed document with its span; `leaf` for values that are not tables or
/// arrays of tables.
fn collect_keys(
    value: &toml::de::DeValue<'_>,
    path: &str,
    out: &mut Vec<(String, Range<usize>, bool)>,
) {
    use toml::de::DeValue;
    match value {
        DeValue::Table(t) => {
            for (k, v) in t.iter() {
                let p = if path.is_empty() {
                    toml_key(k.get_ref())
                } else {
                    format!("{path}.{}", toml_key(k.get_ref()))
                };
                let leaf = !matches!(v.get_ref(), DeValue::Table(_) | DeValue::Array(_));
                let span = k.span().start.min(v.span().start)..k.span().end.max(v.span().end);
                out.push((p.clone(), span, leaf));
                collect_keys(v.get_ref(), &p, out);
            }
        }
        DeValue::Array(a) => {
            for (i, v) in a.into_iter().enumerate() {
                let p = format!("{path}[{i}]");
                let leaf = !matches!(v.get_ref(), DeValue::Table(_) | DeValue::Array(_));
                out.push((p.clone(), v.span(), leaf));
                collect_keys(v.get_ref(), &p, out);
            }
        }
        _ => {}
    }
}

/// The key path at a byte offset: the value or key that contains it, or else the closest
/// table header before it (a table's body follows its header).
fn key_path_at(text: &str, offset: usize) -> Option<String> {
    let doc = toml::de::DeTable::parse(text).ok()?;
    let mut keys = Vec::new();
    collect_keys(&toml::de::DeValue::Table(doc.into_inner()), "", &mut keys);
    let inside = |r: &Range<usize>| r.start <= offset && (offset < r.end || offset == r.start);
    keys.iter()
        .filter(|(_, r, leaf)| *leaf && inside(r))
        .max_by_key(|(p, r, _)| (r.start, p.len()))
        .or_else(|| {
            keys.iter()
                .filter(|(_, r, leaf)| !*leaf && r.start <= offset)
                .max_by_key(|(p, r, _)| (r.start, p.len()))
        })
        .map(|(p, _, _)| p.clone())
}

/// A TOML or serde error of the file `label`, with its line, column and key where known.
pub(super) fn syntax_error(text: &str, label: &str, e: toml::de::Error) -> SceneError {
    let span = e.span();
    let (at, key) = match span.clone() {
        Some(span) => {
            let (line, column) = line_column(text, span.start);
            (
                Location {
                    file: label.to_string(),
                    line: Some(line),
                    column: Some(column),
                },
                key_path_at(text, span.start),
            )
        }
        None => (Location::file(label), None),
    };
    let message =
        super::syntax::message(text, span.as_ref(), key.as_deref(), e.message().trim_end());
    SceneError::Syntax { at, key, message }
}

/// Records, for every checked `Scene` field, the file's key and the span to blame.
pub(super) struct Spans<'a> {
    text: &'a str,
    label: &'a str,
    map: HashMap<String, (String, Range<usize>)>,
}

impl<'a> Spans<'a> {
    /// Nothing recorded yet for the file `label` with text `text`.
    pub(super) fn new(text: &'a str, label: &'a str) -> Self {
        Self {
            text,
            label,
            map: HashMap::new(),
        }
    }

    /// The file, line and column of a span.
    pub(super) fn at(&self, span: &Range<usize>) -> Location {
        let (line, column) = line_column(self.text, span.start);
        Location {
            file: self.label.to_string(),
            line: Some(line),
            column: Some(column),
        }
    }

    fn put(&mut self, scene_key: String, file_key: String, span: Range<usize>) {
        self.map.insert(scene_key, (file_key, span));
    }

    /// The top level of the file, whose keys are the same in the scene and in the file; a
    /// missing key there is blamed on the file's start.
    pub(super) fn root(&mut self) -> Table<'_, 'a> {
        self.table("", "", 0..0)
    }

    /// A table whose keys are `scene.FIELD` in the [`Scene`](super::super::Scene) and
    /// `file.FIELD` in the file, written at `span`.
    pub(super) fn table(
        &mut self,
        scene: impl Into<String>,
        file: impl Into<String>,
        span: Range<usize>,
    ) -> Table<'_, 'a> {
        Table {
            spans: self,
            scene: scene.into(),
            file: file.into(),
            span,
        }
    }

    /// A value the file states that no rule accepts.
    pub(super) fn invalid(
        &self,
        span: &Range<usize>,
        key: impl Into<String>,
        value: impl Into<String>,
        expected: impl Into<String>,
    ) -> SceneError {
        SceneError::Invalid {
            at: self.at(span),
            key: key.into(),
            value: value.into(),
            expected: expected.into(),
        }
    }

    /// Translates a broken rule into the file's key and line.
    pub(super) fn issue(&self, issue: Issue) -> SceneError {
        let mut key = issue.key.as_str();
        loop {
            if let Some((file_key, span)) = self.map.get(key) {
                let rest = &issue.key[key.len()..];
                return SceneError::Invalid {
                    at: self.at(span),
                    key: format!("{file_key}{rest}"),
                    value: issue.value,
                    expected: issue.expected,
                };
            }
            match key.rfind(['.', '[']) {
                Some(i) => key = &key[..i],
                None => break,
            }
        }
        issue.into_error(Location::file(self.label))
    }
}

/// One table of the file as it is read: each value taken from it is recorded under its
/// scene and file keys, with its own span or, when it is absent, the table's.
pub(super) struct Table<'t, 'a> {
    spans: &'t mut Spans<'a>,
    scene: String,
    file: String,
    span: Range<usize>,
}

/// `prefix.field`, or `field` at the top level.
fn join(prefix: &str, field: &str) -> String {
    if prefix.is_empty() {
        field.to_string()
    } else {
        format!("{prefix}.{field}")
    }
}

impl<'a> Table<'_, 'a> {
    /// An optional value whose key is the same in the scene and in the file, or `default`.
    pub(super) fn get<T: FileValue>(
        &mut self,
        field: &str,
        value: &Option<Spanned<T>>,
        default: T::Value,
    ) -> T::Value {
        self.get_as(field, field, value, default)
    }

    /// [`Table::get`] for a value whose scene field is named differently from its key.
    pub(super) fn get_as<T: FileValue>(
        &mut self,
        scene_field: &str,
        file_field: &str,
        value: &Option<Spanned<T>>,
        default: T::Value,
    ) -> T::Value {
        let span = value
            .as_ref()
            .map_or_else(|| self.span.clone(), Spanned::span);
        self.record(scene_field, file_field, span);
        value
            .as_ref()
            .map_or(default, |v| v.get_ref().clone().value())
    }

    /// A value the file must state (serde has refused its absence).
    pub(super) fn required<T: FileValue>(&mut self, field: &str, value: &Spanned<T>) -> T::Value {
        self.record(field, field, value.span());
        value.get_ref().clone().value()
    }

    /// The table `field` inside this one, written at `span`; the table itself is recorded
    /// too, so that a rule over the whole table names it.
    pub(super) fn nested(&mut self, field: &str, span: Range<usize>) -> Table<'_, 'a> {
        self.record(field, field, span.clone());
        let (scene, file) = (join(&self.scene, field), join(&self.file, field));
        self.spans.table(scene, file, span)
    }

    /// Blames the scene field `scene_field` on the file's key `file_field` at `span` (a value
    /// the file did not write but took from elsewhere, such as a model file).
    pub(super) fn blame(&mut self, scene_field: &str, file_field: &str, span: Range<usize>) {
        self.record(scene_field, file_field, span);
    }

    fn record(&mut self, scene_field: &str, file_field: &str, span: Range<usize>) {
        let (scene, file) = (join(&self.scene, scene_field), join(&self.file, file_field));
        self.spans.put(scene, file, span);
    }
}
