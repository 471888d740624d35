//! The scene file's tables turned into the [`Scene`](super::super::Scene)'s values: camera
//! (stated, or a glTF file's), ambient light, lights (of every kind, or a glTF file's),
//! materials and render settings, each with the defaults the format documents. Every value a rule checks is recorded in [`Spans`] as it is read; the rules
//! themselves run later, once, in `validate`.

use super::super::error::SceneError;
use super::super::excerpt::excerpt;
use super::super::model::{camera_of, scene_light};
use super::super::validate::fmt_vec3;
use super::super::{
    Attenuation, Camera, EffectSwitches, Light, LightKind, Material, MaterialId, RenderSettings,
};
use super::imports::Imports;
use super::schema::{
    AttenuationFile, CameraFile, EffectsFile, LightFile, LightKindName, MaterialFile, RenderFile,
    Triple, V3,
};
use super::spans::{toml_key, Spans, Table};
use crate::accel::{Backend, EmbreeOptions};
use glam::{DVec3, Vec3};
use std::collections::{BTreeMap, HashMap};
use std::ops::Range;
use toml::Spanned;

/// The camera as the file states it, with its position and look-at point exactly (f64)
/// and where they are written (or the `from_model` key that gave them).
pub(super) struct FileCamera {
    pub camera: Camera,
    pub position: (DVec3, Range<usize>),
    pub look_at: (DVec3, Range<usize>),
}

/// `[camera]`: stated, or taken from a model file (`from_model`, with `index`).
pub(super) fn camera(
    spans: &mut Spans<'_>,
    c: &Spanned<CameraFile>,
    imports: &Imports,
    warnings: &mut Vec<String>,
) -> Result<FileCamera, SceneError> {
    let whole = c.span();
    let c = c.get_ref();
    if let Some(from) = &c.from_model {
        let given = [
            ("position", c.position.as_ref().map(Spanned::span)),
            ("look_at", c.look_at.as_ref().map(Spanned::span)),
            ("up", c.up.as_ref().map(Spanned::span)),
            ("fov", c.fov.as_ref().map(Spanned::span)),
        ];
        for (field, span) in given {
            if let Some(span) = span {
                return Err(spans.invalid(
                    &span,
                    format!("camera.{field}"),
                    "given with camera.from_model",
                    format!("no `{field}`: the model's camera gives it (only `index`, `width` and `height` go with `from_model`)"),
                ));
            }
        }
        let (path, model) = imports.get(from);
        let index = c.index.as_ref().map(|i| *i.get_ref() as usize);
        let v = camera_of(model, &path.display().to_string(), index, warnings)?;
        let mut t = spans.table("camera", "camera", whole);
        for field in ["position", "look_at", "up", "fov_y_degrees"] {
            t.blame(field, "from_model", from.span());
        }
        let camera = Camera {
            position: v.eye.as_vec3(),
            look_at: v.look_at.as_vec3(),
            up: v.up.as_vec3(),
            fov_y_degrees: v.fov_y_degrees,
            width: t.get("width", &c.width, v.width),
            height: t.get("height", &c.height, v.height),
        };
        return Ok(FileCamera {
            camera,
            position: (v.eye, from.span()),
            look_at: (v.look_at, from.span()),
        });
    }
    if let Some(i) = &c.index {
        return Err(spans.invalid(
            &i.span(),
            "camera.index",
            i.get_ref().to_string(),
            "no `index` without `from_model` (it picks one of a model file's cameras)",
        ));
    }
    let missing = |field: &str| {
        SceneError::Syntax {
        at: spans.at(&whole),
        key: Some("camera".into()),
        message: format!(
            "missing field `{field}`; write position and look_at, or from_model = \"FILE.glb\" to take a glTF file's camera"
        ),
    }
    };
    let position = c.position.as_ref().ok_or_else(|| missing("position"))?;
    let look_at = c.look_at.as_ref().ok_or_else(|| missing("look_at"))?;
    let mut t = spans.table("camera", "camera", whole);
    Ok(FileCamera {
        camera: Camera {
            position: t.required("position", position),
            look_at: t.required("look_at", look_at),
            up: t.get("up", &c.up, Vec3::Y),
            fov_y_degrees: t.get_as("fov_y_degrees", "fov", &c.fov, 45.0),
            width: t.get("width", &c.width, 640),
            height: t.get("height", &c.height, 480),
        },
        position: (position.get_ref().exact(), position.span()),
        look_at: (look_at.get_ref().exact(), look_at.span()),
    })
}

/// The top-level `ambient`, black when absent.
pub(super) fn ambient(spans: &mut Spans<'_>, ambient: &Option<Spanned<Triple>>) -> Vec3 {
    spans.root().get("ambient", ambient, Vec3::ZERO)
}

/// A light's position as the file states it (or its model file gave it), exactly, with
/// the key and span to blame when the scene's placement moves it out of f32's range.
pub(super) struct LightPlace {
    /// Index into the scene's lights.
    pub light: usize,
    pub key: String,
    pub exact: DVec3,
    pub span: Range<usize>,
}

/// Every `[[lights]]` entry, in file order (an entry with `from_model` stands for every
/// light of that file), with the positions to place.
pub(super) fn lights(
    spans: &mut Spans<'_>,
    lights: &[Spanned<LightFile>],
    imports: &Imports,
) -> Result<(Vec<Light>, Vec<LightPlace>), SceneError> {
    let (mut out, mut places) = (Vec::new(), Vec::new());
    for (i, l) in lights.iter().enumerate() {
        let key = format!("lights[{i}]");
        if let Some(from) = &l.get_ref().from_model {
            for (light, exact) in model_lights(spans, &key, l.get_ref(), from, imports)? {
                if let Some(exact) = exact {
                    places.push(LightPlace {
                        light: out.len(),
                        key: format!("{key}.from_model"),
                        exact,
                        span: from.span(),
                    });
                }
                out.push(light);
            }
            continue;
        }
        if let Some(p) = &l.get_ref().position {
            places.push(LightPlace {
                light: out.len(),
                key: format!("{key}.position"),
                exact: p.get_ref().exact(),
                span: p.span(),
            });
        }
        out.push(light(spans, i, l)?);
    }
    Ok((out, places))
}

/// The lights of the model file `from` for the entry `l` (`key`), which may say no more
/// than `shadows`, each with its exact position (none for a directional light).
fn model_lights(
    spans: &Spans<'_>,
    key: &str,
    l: &LightFile,
    from: &Spanned<String>,
    imports: &Imports,
) -> Result<Vec<(Light, Option<DVec3>)>, SceneError> {
    let given = [
        ("kind", l.kind.as_ref().map(Spanned::span)),
        ("position", l.position.as_ref().map(Spanned::span)),
        ("direction", l.direction.as_ref().map(Spanned::span)),
        ("inner_angle", l.inner_angle.as_ref().map(Spanned::span)),
        ("outer_angle", l.outer_angle.as_ref().map(Spanned::span)),
        ("intensity", l.intensity.as_ref().map(Spanned::span)),
        ("attenuation", l.attenuation.as_ref().map(Spanned::span)),
        ("range", l.range.as_ref().map(Spanned::span)),
    ];
    for (field, at) in given {
        if let Some(at) = at {
            return Err(spans.invalid(
                &at,
                format!("{key}.{field}"),
                "given with from_model",
                format!("no `{field}`: the model's lights give it (only `shadows` goes with `from_model`)"),
            ));
        }
    }
    if l.name.is_some() {
        return Err(spans.invalid(
            &from.span(),
            format!("{key}.name"),
            "given with from_model",
            "no `name`: the model's lights keep their own names",
        ));
    }
    let (path, model) = imports.get(from);
    if model.lights.is_empty() {
        return Err(spans.invalid(
            &from.span(),
            format!("{key}.from_model"),
            format!("{:?}", from.get_ref()),
            format!(
                "a glTF file with KHR_lights_punctual lights ('{}' has none)",
                super::super::excerpt::path_text(path)
            ),
        ));
    }
    Ok(model
        .lights
        .iter()
        .map(|m| {
            let directional = matches!(m.kind, LightKind::Directional { .. });
            let mut light = scene_light(
                m,
                if directional {
                    Vec3::ZERO
                } else {
                    m.position.as_vec3()
                },
            );
            light.shadows = l.shadows.unwrap_or(true);
            (light, (!directional).then_some(m.position))
        })
        .collect())
}

/// The keys each light kind takes beyond `name`, `kind`, `intensity` and `shadows`.
fn kind_keys(kind: LightKindName) -> &'static str {
    match kind {
        LightKindName::Point => "`position`, `attenuation`, `range`",
        LightKindName::Spot => {
            "`position`, `direction`, `inner_angle`, `outer_angle`, `attenuation`, `range`"
        }
        LightKindName::Directional => "`direction`",
    }
}

fn light(spans: &mut Spans<'_>, i: usize, l: &Spanned<LightFile>) -> Result<Light, SceneError> {
    let key = format!("lights[{i}]");
    let whole = l.span();
    let l = l.get_ref();
    let kind = l
        .kind
        .as_ref()
        .map_or(LightKindName::Point, |k| *k.get_ref());
    // A key the kind does not take is refused where it is written, naming the kind and the
    // keys it does take.
    let refuse = |field: &str, span: Range<usize>, why: &str| {
        spans.invalid(
            &span,
            format!("{key}.{field}"),
            format!("given for a {} light", kind.name()),
            format!(
                "no `{field}` on a {} light ({why}); it takes {} besides `name`, `kind`, `intensity` and `shadows`",
                kind.name(),
                kind_keys(kind)
            ),
        )
    };
    let directional = kind == LightKindName::Directional;
    if directional {
        if let Some(p) = &l.position {
            return Err(refuse(
                "position",
                p.span(),
                "it is infinitely far away; `direction` says where its light goes",
            ));
        }
        if let Some(a) = &l.attenuation {
            return Err(refuse(
                "attenuation",
                a.span(),
                "it does not fall off with distance",
            ));
        }
        if let Some(r) = &l.range {
            return Err(refuse("range", r.span(), "it lights everything it reaches"));
        }
    }
    if kind != LightKindName::Spot {
        for (field, v) in [
            ("inner_angle", &l.inner_angle),
            ("outer_angle", &l.outer_angle),
        ] {
            if let Some(v) = v {
                return Err(refuse(field, v.span(), "only spot lights have a cone"));
            }
        }
    }
    if kind == LightKindName::Point {
        if let Some(d) = &l.direction {
            return Err(refuse(
                "direction",
                d.span(),
                "it shines in every direction; write kind = \"spot\" for a cone",
            ));
        }
    }
    if l.intensity.is_none() {
        return Err(SceneError::Syntax {
            at: spans.at(&whole),
            key: Some(key.clone()),
            message: format!(
                "missing field `intensity`; a {} light needs one (or write from_model = \"FILE.glb\" alone to take a glTF file's lights)",
                kind.name()
            ),
        });
    }
    if !directional && l.position.is_none() {
        return Err(spans.invalid(
            &whole,
            format!("{key}.position"),
            "missing",
            format!("a position [x, y, z] for a {} light", kind.name()),
        ));
    }
    let direction = if kind == LightKindName::Point {
        Vec3::ZERO
    } else {
        light_direction(spans, &key, kind, &l.direction, &whole)?
    };
    let mut t = spans.table(key.clone(), key, whole);
    let attenuation = match &l.attenuation {
        Some(a) => attenuation(&mut t, a),
        None => Attenuation::default(),
    };
    let kind = match kind {
        LightKindName::Point => LightKind::Point,
        LightKindName::Spot => LightKind::Spot {
            direction,
            inner_degrees: t.get_as("kind.inner_degrees", "inner_angle", &l.inner_angle, 0.0),
            outer_degrees: t.get_as("kind.outer_degrees", "outer_angle", &l.outer_angle, 45.0),
        },
        LightKindName::Directional => LightKind::Directional { direction },
    };
    let range = l.range.as_ref().map(|r| {
        let r = Some(r.clone());
        t.get("range", &r, 0.0)
    });
    Ok(Light {
        name: l
            .name
            .as_deref()
            .map_or_else(|| format!("light{i}"), |n| excerpt(n).into_owned()),
        kind,
        position: t.get("position", &l.position, Vec3::ZERO),
        intensity: t.get("intensity", &l.intensity, Vec3::ZERO),
        attenuation,
        range,
        shadows: l.shadows.unwrap_or(true),
    })
}

/// A spot or directional light's `direction`, required, non-zero and finite, normalised.
fn light_direction(
    spans: &Spans<'_>,
    key: &str,
    kind: LightKindName,
    direction: &Option<Spanned<V3>>,
    whole: &Range<usize>,
) -> Result<Vec3, SceneError> {
    let expected = format!(
        "a finite, non-zero vector [x, y, z]: the direction a {} light's light travels{}",
        kind.name(),
        if kind == LightKindName::Spot {
            " (the cone's axis)"
        } else {
            ""
        }
    );
    let Some(d) = direction else {
        return Err(spans.invalid(whole, format!("{key}.direction"), "missing", expected));
    };
    let v = d.get_ref().exact();
    match v.try_normalize() {
        Some(n) if n.is_finite() && n.as_vec3().is_finite() => Ok(n.as_vec3()),
        _ => Err(spans.invalid(
            &d.span(),
            format!("{key}.direction"),
            fmt_vec3(v.as_vec3()),
            expected,
        )),
    }
}

/// A light's `attenuation` table.
fn attenuation(light: &mut Table<'_, '_>, a: &Spanned<AttenuationFile>) -> Attenuation {
    let mut t = light.nested("attenuation", a.span());
    let a = a.get_ref();
    // A written table states the polynomial: omitted coefficients are 0.
    Attenuation {
        constant: t.get("constant", &a.constant, 0.0),
        linear: t.get("linear", &a.linear, 0.0),
        quadratic: t.get("quadratic", &a.quadratic, 0.0),
        clamp: a.clamp.unwrap_or(true),
    }
}

/// The file's materials, in name order (they come first in the scene), and their ids by
/// name.
pub(super) fn materials(
    spans: &mut Spans<'_>,
    materials: &BTreeMap<Spanned<String>, Spanned<MaterialFile>>,
) -> (Vec<Material>, HashMap<String, MaterialId>) {
    let mut out = Vec::with_capacity(materials.len());
    let mut ids = HashMap::new();
    for (i, (name, m)) in materials.iter().enumerate() {
        let material = material(spans, i, name.get_ref(), m);
        // Meshes name materials as the file writes them; the material keeps the name as it
        // is shown.
        ids.insert(name.get_ref().clone(), i as MaterialId);
        out.push(material);
    }
    (out, ids)
}

/// `[materials.NAME]`, the `i`-th in name order; omitted keys take [`Material::default`]'s
/// values.
fn material(spans: &mut Spans<'_>, i: usize, name: &str, m: &Spanned<MaterialFile>) -> Material {
    let mut t = spans.table(
        format!("materials[{i}]"),
        format!("materials.{}", toml_key(name)),
        m.span(),
    );
    let m = m.get_ref();
    let d = Material::default();
    Material {
        name: excerpt(name).into_owned(),
        ka: t.get("ka", &m.ka, d.ka),
        kd: t.get("kd", &m.kd, d.kd),
        ks: t.get("ks", &m.ks, d.ks),
        shininess: t.get("shininess", &m.shininess, d.shininess),
        diffuse_color: t.get("diffuse_color", &m.diffuse_color, d.diffuse_color),
        specular_color: t.get("specular_color", &m.specular_color, d.specular_color),
        kr: t.get("kr", &m.kr, d.kr),
        kt: t.get("kt", &m.kt, d.kt),
        ior: t.get("ior", &m.ior, d.ior),
        emission: t.get("emission", &m.emission, d.emission),
        textures: Default::default(),
    }
}

/// `[render]` with its effects; [`RenderSettings::default`] without the table.
pub(super) fn render(spans: &mut Spans<'_>, r: &Option<Spanned<RenderFile>>) -> RenderSettings {
    let d = RenderSettings::default();
    let Some(r) = r else { return d };
    let mut t = spans.table("render", "render", r.span());
    let r = r.get_ref();
    RenderSettings {
        spp: t.get("spp", &r.spp, d.spp),
        max_depth: t.get("max_depth", &r.max_depth, d.max_depth),
        model: r.shading.unwrap_or(d.model),
        backend: backend(r),
        seed: r.seed.unwrap_or(d.seed),
        effects: r.effects.as_ref().map_or(d.effects, effects),
        exposure: t.get("exposure", &r.exposure, d.exposure),
        min_weight: t.get("min_weight", &r.min_weight, d.min_weight),
        area_lights: r.area_lights.unwrap_or(d.area_lights),
        area_light_samples: t.get(
            "area_light_samples",
            &r.area_light_samples,
            d.area_light_samples,
        ),
        precision: r.precision.unwrap_or(d.precision),
    }
}

/// The backend keys of `[render]`; omitted ones take [`Backend::default`]'s values.
fn backend(r: &RenderFile) -> Backend {
    let d = Backend::default();
    Backend {
        kind: r.backend.unwrap_or(d.kind),
        embree: EmbreeOptions {
            quality: r.embree_quality.unwrap_or(d.embree.quality),
            robust: r.embree_robust.unwrap_or(d.embree.robust),
        },
        obvhs_preset: r.obvhs_preset.unwrap_or(d.obvhs_preset),
    }
}

/// `[render.effects]`; omitted switches are on.
fn effects(e: &EffectsFile) -> EffectSwitches {
    let d = EffectSwitches::default();
    EffectSwitches {
        ambient: e.ambient.unwrap_or(d.ambient),
        diffuse: e.diffuse.unwrap_or(d.diffuse),
        specular: e.specular.unwrap_or(d.specular),
        attenuation: e.attenuation.unwrap_or(d.attenuation),
        shadows: e.shadows.unwrap_or(d.shadows),
        reflection: e.reflection.unwrap_or(d.reflection),
        refraction: e.refraction.unwrap_or(d.refraction),
        antialiasing: e.antialiasing.unwrap_or(d.antialiasing),
        emission: e.emission.unwrap_or(d.emission),
    }
}
