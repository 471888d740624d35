//! The scene file's tables turned into the [`Scene`](super::super::Scene)'s values: camera,
//! ambient light, lights, materials and render settings, each with the defaults the format
//! documents. Every value a rule checks is recorded in [`Spans`] as it is read; the rules
//! themselves run later, once, in `validate`.

use super::super::excerpt::excerpt;
use super::super::{
    Attenuation, Camera, EffectSwitches, Material, MaterialId, PointLight, RenderSettings,
};
use super::schema::{
    AttenuationFile, CameraFile, EffectsFile, LightFile, MaterialFile, RenderFile, Triple,
};
use super::spans::{toml_key, Spans, Table};
use crate::accel::{Backend, EmbreeOptions};
use glam::Vec3;
use std::collections::{BTreeMap, HashMap};
use toml::Spanned;

/// `[camera]`.
pub(super) fn camera(spans: &mut Spans<'_>, c: &Spanned<CameraFile>) -> Camera {
    let mut t = spans.table("camera", "camera", c.span());
    let c = c.get_ref();
    Camera {
        position: t.required("position", &c.position),
        look_at: t.required("look_at", &c.look_at),
        up: t.get("up", &c.up, Vec3::Y),
        fov_y_degrees: t.get_as("fov_y_degrees", "fov", &c.fov, 45.0),
        width: t.get("width", &c.width, 640),
        height: t.get("height", &c.height, 480),
    }
}

/// The top-level `ambient`, black when absent.
pub(super) fn ambient(spans: &mut Spans<'_>, ambient: &Option<Spanned<Triple>>) -> Vec3 {
    spans.root().get("ambient", ambient, Vec3::ZERO)
}

/// Every `[[lights]]` entry, in file order.
pub(super) fn lights(spans: &mut Spans<'_>, lights: &[Spanned<LightFile>]) -> Vec<PointLight> {
    lights
        .iter()
        .enumerate()
        .map(|(i, l)| light(spans, i, l))
        .collect()
}

fn light(spans: &mut Spans<'_>, i: usize, l: &Spanned<LightFile>) -> PointLight {
    let key = format!("lights[{i}]");
    let mut t = spans.table(key.clone(), key, l.span());
    let l = l.get_ref();
    let attenuation = match &l.attenuation {
        Some(a) => attenuation(&mut t, a),
        None => Attenuation::default(),
    };
    PointLight {
        name: l
            .name
            .as_deref()
            .map_or_else(|| format!("light{i}"), |n| excerpt(n).into_owned()),
        position: t.required("position", &l.position),
        intensity: t.required("intensity", &l.intensity),
        attenuation,
        shadows: l.shadows.unwrap_or(true),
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
