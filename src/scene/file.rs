//! The scene file: TOML structures (serde, unknown keys rejected), their translation into a
//! [`Scene`], and the loader that reads the OBJ files they name.
//!
//! Every value the rules check is kept with its byte span, so that a broken rule reports
//! the file's own key (`camera.fov`, `materials.glass.ior`) and its line, while the rules
//! themselves live once, in [`super::validate`].

use super::error::{Location, SceneError};
use super::obj::{self, ObjData};
use super::transform::Transform;
use super::validate::{self, fmt_vec3, Issue, Limits};
use super::{
    AreaLightMode, Attenuation, Camera, EffectSwitches, Material, MaterialId, Mesh, PointLight,
    Precision, RenderSettings, Scene, ShadingModel,
};
use crate::accel::{Backend, BackendKind, EmbreeOptions, EmbreeQuality, ObvhsPreset};
use glam::Vec3;
use rayon::prelude::*;
use serde::de::{self, Deserializer, IgnoredAny, SeqAccess, Visitor};
use serde::Deserialize;
use std::collections::{BTreeMap, HashMap};
use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use toml::Spanned;

// ---------------------------------------------------------------------------------------------
// Values

/// Three numbers `[x, y, z]`, and nothing else.
#[derive(Clone, Copy, Debug)]
struct V3(Vec3);

/// A number (all three components equal) or three numbers: colours and scales.
#[derive(Clone, Copy, Debug)]
struct Triple(Vec3);

struct TripleVisitor {
    scalar: bool,
}

impl TripleVisitor {
    fn scalar<E: de::Error>(&self, v: f64, unexpected: de::Unexpected<'_>) -> Result<Vec3, E> {
        if self.scalar {
            Ok(Vec3::splat(v as f32))
        } else {
            Err(E::invalid_type(unexpected, self))
        }
    }
}

impl<'de> Visitor<'de> for TripleVisitor {
    type Value = Vec3;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.scalar {
            f.write_str("a number or an array of 3 numbers")
        } else {
            f.write_str("an array of 3 numbers [x, y, z]")
        }
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Vec3, E> {
        self.scalar(v, de::Unexpected::Float(v))
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Vec3, E> {
        self.scalar(v as f64, de::Unexpected::Signed(v))
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Vec3, E> {
        self.scalar(v as f64, de::Unexpected::Unsigned(v))
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec3, A::Error> {
        let mut out = [0f32; 3];
        for (i, slot) in out.iter_mut().enumerate() {
            *slot = seq
                .next_element::<f32>()?
                .ok_or_else(|| de::Error::invalid_length(i, &self))?;
        }
        let mut extra = 0;
        while seq.next_element::<IgnoredAny>()?.is_some() {
            extra += 1;
        }
        if extra > 0 {
            return Err(de::Error::invalid_length(3 + extra, &self));
        }
        Ok(Vec3::from_array(out))
    }
}

impl<'de> Deserialize<'de> for V3 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(TripleVisitor { scalar: false }).map(V3)
    }
}

impl<'de> Deserialize<'de> for Triple {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(TripleVisitor { scalar: true })
            .map(Triple)
    }
}

// ---------------------------------------------------------------------------------------------
// The file's structure (see docs/scene-format.md)

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    camera: Spanned<CameraFile>,
    ambient: Option<Spanned<Triple>>,
    #[serde(default)]
    lights: Vec<Spanned<LightFile>>,
    #[serde(default)]
    materials: BTreeMap<Spanned<String>, Spanned<MaterialFile>>,
    #[serde(default)]
    meshes: Vec<Spanned<MeshFile>>,
    render: Option<Spanned<RenderFile>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraFile {
    position: Spanned<V3>,
    look_at: Spanned<V3>,
    up: Option<Spanned<V3>>,
    fov: Option<Spanned<f32>>,
    width: Option<Spanned<u32>>,
    height: Option<Spanned<u32>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LightFile {
    name: Option<String>,
    position: Spanned<V3>,
    intensity: Spanned<Triple>,
    attenuation: Option<Spanned<AttenuationFile>>,
    shadows: Option<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AttenuationFile {
    constant: Option<Spanned<f32>>,
    linear: Option<Spanned<f32>>,
    quadratic: Option<Spanned<f32>>,
    clamp: Option<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MaterialFile {
    ka: Option<Spanned<f32>>,
    kd: Option<Spanned<f32>>,
    ks: Option<Spanned<f32>>,
    shininess: Option<Spanned<f32>>,
    diffuse_color: Option<Spanned<Triple>>,
    specular_color: Option<Spanned<Triple>>,
    kr: Option<Spanned<f32>>,
    kt: Option<Spanned<f32>>,
    ior: Option<Spanned<f32>>,
    emission: Option<Spanned<Triple>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MeshFile {
    file: Spanned<String>,
    material: Option<Spanned<String>>,
    transform: Option<Spanned<TransformFile>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TransformFile {
    translate: Option<Spanned<V3>>,
    rotate: Option<Spanned<V3>>,
    scale: Option<Spanned<Triple>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RenderFile {
    spp: Option<Spanned<u32>>,
    max_depth: Option<Spanned<u32>>,
    #[serde(alias = "model")]
    shading: Option<ShadingModel>,
    backend: Option<BackendKind>,
    embree_quality: Option<EmbreeQuality>,
    embree_robust: Option<bool>,
    obvhs_preset: Option<ObvhsPreset>,
    seed: Option<u64>,
    exposure: Option<Spanned<f32>>,
    min_weight: Option<Spanned<f32>>,
    area_lights: Option<AreaLightMode>,
    area_light_samples: Option<Spanned<u32>>,
    precision: Option<Precision>,
    effects: Option<EffectsFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EffectsFile {
    ambient: Option<bool>,
    diffuse: Option<bool>,
    specular: Option<bool>,
    attenuation: Option<bool>,
    shadows: Option<bool>,
    reflection: Option<bool>,
    refraction: Option<bool>,
    antialiasing: Option<bool>,
    emission: Option<bool>,
}

// ---------------------------------------------------------------------------------------------
// Positions in the text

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
fn toml_key(k: &str) -> String {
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

fn syntax_error(text: &str, label: &str, e: toml::de::Error) -> SceneError {
    let (at, key) = match e.span() {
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
    SceneError::Syntax {
        at,
        key,
        message: e.message().trim_end().to_string(),
    }
}

/// Records, for every checked `Scene` field, the file's key and the span to blame.
struct Spans<'a> {
    text: &'a str,
    label: &'a str,
    map: HashMap<String, (String, Range<usize>)>,
}

impl<'a> Spans<'a> {
    fn at(&self, span: &Range<usize>) -> Location {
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

    /// Takes an optional value, records where it is (or, when it is absent, the table that
    /// would hold it), and returns it or the default.
    fn take<T: Clone>(
        &mut self,
        scene_key: impl Into<String>,
        file_key: impl Into<String>,
        value: &Option<Spanned<T>>,
        parent: &Range<usize>,
        default: T,
    ) -> T {
        match value {
            Some(v) => {
                self.put(scene_key.into(), file_key.into(), v.span());
                v.get_ref().clone()
            }
            None => {
                self.put(scene_key.into(), file_key.into(), parent.clone());
                default
            }
        }
    }

    fn invalid(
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
    fn issue(&self, issue: Issue) -> SceneError {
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

// ---------------------------------------------------------------------------------------------
// Reading files

/// Where the loader reads the files a scene names: the file system, or memory (the built-in
/// scene).
pub(crate) trait Files: Sync {
    /// The text of a file; invalid UTF-8 (e.g. Latin-1 comments) is replaced, not refused.
    fn read(&self, path: &Path) -> std::io::Result<String>;
}

/// The file system, refusing files over a size cap before reading them.
pub(crate) struct Disk {
    pub max_bytes: u64,
}

impl Disk {
    /// Fails with `FileTooLarge` (an `InvalidData` error whose message says how to raise the
    /// cap) when the file is larger than the cap.
    fn check_size(&self, path: &Path) -> std::io::Result<()> {
        let len = std::fs::metadata(path)?.len();
        if len > self.max_bytes {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!(
                    "the file is {len} bytes, over the limit of {} bytes; raise the limit with --max-file-size if this is intended",
                    self.max_bytes
                ),
            ));
        }
        Ok(())
    }

    /// A scene file's text (which, unlike OBJ comments, must be UTF-8, as TOML requires).
    pub(crate) fn read_scene(&self, path: &Path) -> std::io::Result<String> {
        self.check_size(path)?;
        std::fs::read_to_string(path)
    }
}

impl Files for Disk {
    fn read(&self, path: &Path) -> std::io::Result<String> {
        self.check_size(path)?;
        // Read as a stream that checks line lengths as it goes, so that a file of one enormous
        // line is refused without being read whole, and every other file is read once.
        let file = std::io::BufReader::new(std::fs::File::open(path)?);
        let mut bytes = Vec::new();
        if let Some(line) = obj::first_long_line_keeping(file, Some(&mut bytes))? {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                obj::long_line_message(line),
            ));
        }
        Ok(String::from_utf8(bytes)
            .unwrap_or_else(|e| String::from_utf8_lossy(e.as_bytes()).into_owned()))
    }
}

/// Files held in memory with owned text (fuzzing, tests).
pub(crate) struct InMemory<'a>(pub &'a [(PathBuf, String)]);

impl Files for InMemory<'_> {
    fn read(&self, path: &Path) -> std::io::Result<String> {
        self.0
            .iter()
            .find(|(p, _)| p == path)
            .map(|(_, text)| text.clone())
            .ok_or_else(|| {
                std::io::Error::new(
                    std::io::ErrorKind::NotFound,
                    "not among the in-memory files",
                )
            })
    }
}

/// Files held in memory, by path.
pub(crate) struct Embedded(pub &'static [(&'static str, &'static str)]);

impl Files for Embedded {
    fn read(&self, path: &Path) -> std::io::Result<String> {
        self.0
            .iter()
            .find(|(p, _)| Path::new(p) == path)
            .map(|(_, text)| text.to_string())
            .ok_or_else(|| {
                std::io::Error::new(std::io::ErrorKind::NotFound, "not among the embedded files")
            })
    }
}

// ---------------------------------------------------------------------------------------------
// The loader

/// What loading measured.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LoadStats {
    /// OBJ files read.
    pub obj_files: usize,
    /// Meshes in the scene (one per OBJ object/group and material).
    pub meshes: usize,
    /// Triangles kept (after triangulation and after dropping degenerate ones).
    pub triangles: usize,
    /// Vertices over all meshes.
    pub vertices: usize,
    /// Degenerate triangles (repeated index or zero area) dropped.
    pub degenerate_dropped: usize,
    /// Time spent parsing OBJ and MTL text, summed over files (they are parsed in parallel,
    /// so this can exceed the wall-clock time).
    pub obj_parse_time: Duration,
    /// Wall-clock time of the whole load.
    pub total_time: Duration,
}

/// A loaded scene with what the loader has to say about it.
#[derive(Clone, Debug)]
pub struct LoadedScene {
    /// The validated scene.
    pub scene: Scene,
    /// Things worth telling the user that did not stop the load (a missing MTL, dropped
    /// degenerate triangles, ignored normals, ...). Each names its file and line where known.
    pub warnings: Vec<String>,
    /// Counts and timings.
    pub stats: LoadStats,
}

/// A `[[meshes]]` entry after its own checks.
struct MeshEntry {
    /// `meshes[i]`.
    key: String,
    file: PathBuf,
    resolved: PathBuf,
    file_span: Range<usize>,
    material: Option<MaterialId>,
    transform: Transform,
    transform_span: Range<usize>,
}

fn check_transform(
    spans: &Spans<'_>,
    key: &str,
    t: &Spanned<TransformFile>,
) -> Result<Transform, SceneError> {
    let t = t.get_ref();
    let mut out = Transform::IDENTITY;
    if let Some(v) = &t.translate {
        out.translate = v.get_ref().0;
        if !out.translate.is_finite() {
            return Err(spans.invalid(
                &v.span(),
                format!("{key}.translate"),
                fmt_vec3(out.translate),
                format!("an array [x, y, z] of {}", validate::FINITE),
            ));
        }
    }
    if let Some(v) = &t.rotate {
        out.rotate_degrees = v.get_ref().0;
        if !out.rotate_degrees.is_finite() {
            return Err(spans.invalid(
                &v.span(),
                format!("{key}.rotate"),
                fmt_vec3(out.rotate_degrees),
                "finite angles in degrees [about x, about y, about z]",
            ));
        }
    }
    if let Some(v) = &t.scale {
        out.scale = v.get_ref().0;
        if !(out.scale.is_finite() && out.scale.cmpne(Vec3::ZERO).all()) {
            return Err(spans.invalid(
                &v.span(),
                format!("{key}.scale"),
                fmt_vec3(out.scale),
                "a finite, non-zero number or array [sx, sy, sz] of them (negative mirrors)",
            ));
        }
    }
    Ok(out)
}

/// Parses and checks a scene file's text and loads every OBJ it names through `files`.
pub(crate) fn load_with(
    files: &dyn Files,
    text: &str,
    base_dir: &Path,
    label: &str,
    limits: &Limits,
) -> Result<LoadedScene, SceneError> {
    let start = Instant::now();
    let file: SceneFile = toml::from_str(text).map_err(|e| syntax_error(text, label, e))?;
    let mut spans = Spans {
        text,
        label,
        map: HashMap::new(),
    };
    let mut warnings = Vec::new();

    // Camera.
    let cam_span = file.camera.span();
    let c = file.camera.get_ref();
    let camera = Camera {
        position: spans
            .take(
                "camera.position",
                "camera.position",
                &Some(c.position.clone()),
                &cam_span,
                V3(Vec3::ZERO),
            )
            .0,
        look_at: spans
            .take(
                "camera.look_at",
                "camera.look_at",
                &Some(c.look_at.clone()),
                &cam_span,
                V3(Vec3::ZERO),
            )
            .0,
        up: spans
            .take("camera.up", "camera.up", &c.up, &cam_span, V3(Vec3::Y))
            .0,
        fov_y_degrees: spans.take(
            "camera.fov_y_degrees",
            "camera.fov",
            &c.fov,
            &cam_span,
            45.0,
        ),
        width: spans.take("camera.width", "camera.width", &c.width, &cam_span, 640),
        height: spans.take("camera.height", "camera.height", &c.height, &cam_span, 480),
    };

    let ambient = spans
        .take(
            "ambient",
            "ambient",
            &file.ambient,
            &(0..0),
            Triple(Vec3::ZERO),
        )
        .0;

    // Lights.
    let mut lights = Vec::with_capacity(file.lights.len());
    for (i, l) in file.lights.iter().enumerate() {
        let l_span = l.span();
        let l = l.get_ref();
        let p = format!("lights[{i}]");
        let mut attenuation = Attenuation::default();
        if let Some(a) = &l.attenuation {
            let a_span = a.span();
            let a = a.get_ref();
            let ap = format!("{p}.attenuation");
            spans.put(ap.clone(), ap.clone(), a_span.clone());
            // A written table states the polynomial: omitted coefficients are 0.
            attenuation = Attenuation {
                constant: spans.take(
                    format!("{ap}.constant"),
                    format!("{ap}.constant"),
                    &a.constant,
                    &a_span,
                    0.0,
                ),
                linear: spans.take(
                    format!("{ap}.linear"),
                    format!("{ap}.linear"),
                    &a.linear,
                    &a_span,
                    0.0,
                ),
                quadratic: spans.take(
                    format!("{ap}.quadratic"),
                    format!("{ap}.quadratic"),
                    &a.quadratic,
                    &a_span,
                    0.0,
                ),
                clamp: a.clamp.unwrap_or(true),
            };
        }
        lights.push(PointLight {
            name: l.name.clone().unwrap_or_else(|| format!("light{i}")),
            position: spans
                .take(
                    format!("{p}.position"),
                    format!("{p}.position"),
                    &Some(l.position.clone()),
                    &l_span,
                    V3(Vec3::ZERO),
                )
                .0,
            intensity: spans
                .take(
                    format!("{p}.intensity"),
                    format!("{p}.intensity"),
                    &Some(l.intensity.clone()),
                    &l_span,
                    Triple(Vec3::ZERO),
                )
                .0,
            attenuation,
            shadows: l.shadows.unwrap_or(true),
        });
    }

    // Materials defined in the file come first, in name order.
    let mut materials = Vec::with_capacity(file.materials.len());
    let mut material_ids: HashMap<String, MaterialId> = HashMap::new();
    for (name, m) in &file.materials {
        let i = materials.len();
        let m_span = m.span();
        let m = m.get_ref();
        let sp = format!("materials[{i}]");
        let fp = format!("materials.{}", toml_key(name.get_ref()));
        let d = Material::default();
        let mut f = |field: &str, v: &Option<Spanned<f32>>, default: f32| {
            spans.take(
                format!("{sp}.{field}"),
                format!("{fp}.{field}"),
                v,
                &m_span,
                default,
            )
        };
        let ka = f("ka", &m.ka, d.ka);
        let kd = f("kd", &m.kd, d.kd);
        let ks = f("ks", &m.ks, d.ks);
        let shininess = f("shininess", &m.shininess, d.shininess);
        let kr = f("kr", &m.kr, d.kr);
        let kt = f("kt", &m.kt, d.kt);
        let ior = f("ior", &m.ior, d.ior);
        let mut c = |field: &str, v: &Option<Spanned<Triple>>, default: Vec3| {
            spans
                .take(
                    format!("{sp}.{field}"),
                    format!("{fp}.{field}"),
                    v,
                    &m_span,
                    Triple(default),
                )
                .0
        };
        let material = Material {
            name: name.get_ref().clone(),
            ka,
            kd,
            ks,
            shininess,
            diffuse_color: c("diffuse_color", &m.diffuse_color, d.diffuse_color),
            specular_color: c("specular_color", &m.specular_color, d.specular_color),
            kr,
            kt,
            ior,
            emission: c("emission", &m.emission, d.emission),
        };
        material_ids.insert(material.name.clone(), i as MaterialId);
        materials.push(material);
    }

    // Render settings.
    let mut render = RenderSettings::default();
    if let Some(r) = &file.render {
        let r_span = r.span();
        let r = r.get_ref();
        render.spp = spans.take("render.spp", "render.spp", &r.spp, &r_span, render.spp);
        render.max_depth = spans.take(
            "render.max_depth",
            "render.max_depth",
            &r.max_depth,
            &r_span,
            render.max_depth,
        );
        render.exposure = spans.take(
            "render.exposure",
            "render.exposure",
            &r.exposure,
            &r_span,
            render.exposure,
        );
        render.min_weight = spans.take(
            "render.min_weight",
            "render.min_weight",
            &r.min_weight,
            &r_span,
            render.min_weight,
        );
        render.area_light_samples = spans.take(
            "render.area_light_samples",
            "render.area_light_samples",
            &r.area_light_samples,
            &r_span,
            render.area_light_samples,
        );
        render.area_lights = r.area_lights.unwrap_or(render.area_lights);
        render.precision = r.precision.unwrap_or(render.precision);
        render.model = r.shading.unwrap_or(render.model);
        let d = Backend::default();
        render.backend = Backend {
            kind: r.backend.unwrap_or(d.kind),
            embree: EmbreeOptions {
                quality: r.embree_quality.unwrap_or(d.embree.quality),
                robust: r.embree_robust.unwrap_or(d.embree.robust),
            },
            obvhs_preset: r.obvhs_preset.unwrap_or(d.obvhs_preset),
        };
        render.seed = r.seed.unwrap_or(render.seed);
        if let Some(e) = &r.effects {
            let d = EffectSwitches::default();
            render.effects = EffectSwitches {
                ambient: e.ambient.unwrap_or(d.ambient),
                diffuse: e.diffuse.unwrap_or(d.diffuse),
                specular: e.specular.unwrap_or(d.specular),
                attenuation: e.attenuation.unwrap_or(d.attenuation),
                shadows: e.shadows.unwrap_or(d.shadows),
                reflection: e.reflection.unwrap_or(d.reflection),
                refraction: e.refraction.unwrap_or(d.refraction),
                antialiasing: e.antialiasing.unwrap_or(d.antialiasing),
                emission: e.emission.unwrap_or(d.emission),
            };
        }
    }

    let mut scene = Scene {
        camera,
        ambient,
        lights,
        materials,
        meshes: Vec::new(),
        render,
    };
    // Check what the file states before reading any OBJ: cheap errors first.
    validate::scene_fields(&scene).map_err(|e| spans.issue(e))?;

    // Mesh entries.
    let mut known: Vec<String> = scene.materials.iter().map(|m| m.name.clone()).collect();
    if !known.iter().any(|k| k == "default") {
        known.push("default".into());
    }
    let mut entries = Vec::with_capacity(file.meshes.len());
    for (i, m) in file.meshes.iter().enumerate() {
        let key = format!("meshes[{i}]");
        let m = m.get_ref();
        let path = PathBuf::from(m.file.get_ref());
        if m.file.get_ref().trim().is_empty() {
            return Err(spans.invalid(
                &m.file.span(),
                format!("{key}.file"),
                "\"\"",
                "the path of an OBJ file, relative to the scene file",
            ));
        }
        let material = match &m.material {
            None => None,
            Some(name) => match material_ids.get(name.get_ref()) {
                Some(&id) => Some(id),
                None if name.get_ref() == "default" => Some(default_material(&mut scene)),
                None => {
                    return Err(SceneError::UnknownMaterial {
                        at: spans.at(&name.span()),
                        key: format!("{key}.material"),
                        name: name.get_ref().clone(),
                        known,
                    })
                }
            },
        };
        let (transform, transform_span) = match &m.transform {
            Some(t) => (
                check_transform(&spans, &format!("{key}.transform"), t)?,
                t.span(),
            ),
            None => (Transform::IDENTITY, m.file.span()),
        };
        entries.push(MeshEntry {
            key,
            resolved: base_dir.join(&path),
            file: path,
            file_span: m.file.span(),
            material,
            transform,
            transform_span,
        });
    }

    // Read and parse every OBJ, in parallel; report the first error in file order.
    let parsed: Vec<Result<ObjData, SceneError>> = entries
        .par_iter()
        .map(|e| read_obj(files, &spans, e))
        .collect();
    let mut stats = LoadStats {
        obj_files: entries.len(),
        ..LoadStats::default()
    };
    let mut taken_names: HashMap<String, usize> = HashMap::new();
    for (entry, data) in entries.iter().zip(parsed) {
        let data = data?;
        stats.obj_parse_time += data.parse_time;
        warnings.extend(data.warnings.iter().cloned());
        add_obj(
            &mut scene,
            &spans,
            entry,
            data,
            &mut taken_names,
            &mut stats,
            &mut warnings,
        )?;
    }

    if scene.meshes.is_empty() {
        warnings.push(format!(
            "{label}: the scene has no meshes; add [[meshes]] entries with OBJ files"
        ));
    }
    if scene.lights.is_empty() && !scene.emitters_light() {
        warnings.push(format!(
            "{label}: the scene has no [[lights]] (and no emissive mesh with render.area_lights on); only ambient light and emission will show"
        ));
    }
    // Allowed (the lecture's model does not forbid it), but the user should know: the
    // reflected and refracted paths then carry more than the light that arrived.
    for (i, m) in scene.materials.iter().enumerate() {
        let used = scene.meshes.iter().any(|mesh| mesh.material as usize == i);
        if used && m.kr + m.kt > 1.0 {
            warnings.push(format!(
                "{label}: material '{}' has k_r + k_t = {} > 1, so it returns more light than reaches it (not energy conserving); k_r + k_t <= 1 keeps every path's energy from growing",
                m.name,
                m.kr + m.kt
            ));
        }
    }
    // The final safety net: everything the renderer relies on, with the same rules.
    scene.validate_with(limits).map_err(|e| match e {
        SceneError::Limit {
            what,
            value,
            limit,
            flag,
            ..
        } => SceneError::Limit {
            at: Location::file(label),
            what,
            value,
            limit,
            flag,
        },
        other => other,
    })?;
    stats.meshes = scene.meshes.len();
    stats.triangles = scene.triangle_count();
    stats.vertices = scene.meshes.iter().map(|m| m.positions.len()).sum();
    stats.total_time = start.elapsed();
    Ok(LoadedScene {
        scene,
        warnings,
        stats,
    })
}

/// The material used where none is given: the file's `[materials.default]` if it has one,
/// else [`Material::default`], added once.
fn default_material(scene: &mut Scene) -> MaterialId {
    if let Some(i) = scene.materials.iter().position(|m| m.name == "default") {
        return i as MaterialId;
    }
    scene.materials.push(Material::default());
    (scene.materials.len() - 1) as MaterialId
}

fn read_obj(files: &dyn Files, spans: &Spans<'_>, e: &MeshEntry) -> Result<ObjData, SceneError> {
    let text = files
        .read(&e.resolved)
        .map_err(|err| SceneError::MissingFile {
            at: spans.at(&e.file_span),
            key: format!("{}.file", e.key),
            path: e.file.clone(),
            resolved: e.resolved.clone(),
            source: err,
        })?;
    let label = e.resolved.display().to_string();
    let stem = e
        .resolved
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "mesh".into());
    let obj_dir = e
        .resolved
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let reader = |mtl: &Path| {
        let path = obj_dir.join(mtl);
        let label = path.display().to_string();
        let text = files.read(&path).map_err(|err| err.to_string());
        (label, text)
    };
    let mtl: Option<&obj::MtlReader<'_>> = if e.material.is_some() {
        None
    } else {
        Some(&reader)
    };
    obj::parse(&label, &stem, &text, mtl)
}

/// Places one OBJ's models into the scene: materials, transform, degenerate triangles, names.
fn add_obj(
    scene: &mut Scene,
    spans: &Spans<'_>,
    entry: &MeshEntry,
    data: ObjData,
    taken_names: &mut HashMap<String, usize>,
    stats: &mut LoadStats,
    warnings: &mut Vec<String>,
) -> Result<(), SceneError> {
    let label = entry.resolved.display().to_string();
    let file_name = entry
        .resolved
        .file_name()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| label.clone());

    // MTL materials → scene ids, sharing identical ones (the same OBJ used twice).
    let mut ids: Vec<Option<MaterialId>> = Vec::with_capacity(data.materials.len());
    for m in &data.materials {
        ids.push(
            m.as_ref()
                .map(|m| match scene.materials.iter().position(|x| x == m) {
                    Some(i) => i as MaterialId,
                    None => {
                        scene.materials.push(m.clone());
                        (scene.materials.len() - 1) as MaterialId
                    }
                }),
        );
    }

    // An object split by `usemtl` gets the material in its name.
    let mut parts: HashMap<&str, usize> = HashMap::new();
    for m in &data.models {
        *parts.entry(m.name.as_str()).or_default() += 1;
    }
    let parts: HashMap<String, usize> =
        parts.into_iter().map(|(k, v)| (k.to_string(), v)).collect();

    let mut dropped = 0;
    let mut empty = Vec::new();
    let before = scene.meshes.len();
    for model in data.models {
        let material = match entry.material {
            Some(id) => id,
            None => match model.material.and_then(|i| ids.get(i).copied().flatten()) {
                Some(id) => id,
                None => default_material(scene),
            },
        };
        let mut positions = model.positions;
        let mut normals = model.normals;
        let mut triangles = model.triangles;
        entry
            .transform
            .apply(&mut positions, normals.as_deref_mut(), &mut triangles);
        if let Some(p) = positions.iter().find(|p| !p.is_finite()) {
            return Err(spans.invalid(
                &entry.transform_span,
                format!("{}.transform", entry.key),
                fmt_vec3(*p),
                format!(
                    "a transform that keeps the vertices of '{label}' finite (a vertex became {})",
                    fmt_vec3(*p)
                ),
            ));
        }
        if normals.as_ref().is_some_and(|n| n.contains(&Vec3::ZERO)) {
            normals = None;
        }
        dropped += obj::drop_degenerate(&positions, &mut triangles);
        if triangles.is_empty() {
            empty.push(model.name);
            continue;
        }
        let mut name = format!("{file_name}/{}", model.name);
        if parts.get(&model.name).copied().unwrap_or(0) > 1 {
            name = format!("{name}/{}", scene.materials[material as usize].name);
        }
        let n = taken_names.entry(name.clone()).or_insert(0);
        *n += 1;
        if *n > 1 {
            name = format!("{name}#{n}");
        }
        scene.meshes.push(Mesh {
            name,
            positions,
            normals,
            triangles,
            material,
        });
    }
    stats.degenerate_dropped += dropped;
    if dropped > 0 {
        warnings.push(format!(
            "{label}: dropped {dropped} degenerate triangle(s) (repeated vertex or zero area)"
        ));
    }
    if !empty.is_empty() && scene.meshes.len() > before {
        warnings.push(format!(
            "{label}: object(s) without triangles skipped: {}",
            empty.join(", ")
        ));
    }
    if scene.meshes.len() == before {
        warnings.push(format!(
            "{}: `{}` has no triangles to render",
            spans.at(&entry.file_span),
            entry.file.display()
        ));
    }
    Ok(())
}
