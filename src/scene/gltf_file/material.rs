//! glTF materials (metallic-roughness, emission, transmission, index of refraction) mapped
//! onto the Phong model by the table "glTF material → Phong" in `docs/scene-format.md`;
//! each formula below is a row of it, and the table gives the reasons.

use super::textures::Textures;
use super::Reader;
use crate::scene::error::SceneError;
use crate::scene::{AlphaCut, Material, MaterialId};
use glam::Vec3;
use std::f32::consts::PI;

/// Stands for "no material: the glTF default" in a part until the default is added.
pub(super) const DEFAULT: MaterialId = MaterialId::MAX;

/// The largest Blinn-Phong exponent a roughness maps to (roughness ≈ 0.12 and below).
pub(crate) const MAX_EXPONENT: f32 = 1e4;

/// The factors of one glTF material that the mapping reads.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Factors {
    pub base: Vec3,
    pub metallic: f32,
    pub roughness: f32,
    /// `emissiveFactor` times `emissiveStrength`.
    pub emission: Vec3,
    pub transmission: f32,
    pub ior: f32,
}

impl Default for Factors {
    /// The glTF specification's defaults (also its default material).
    fn default() -> Self {
        Self {
            base: Vec3::ONE,
            metallic: 1.0,
            roughness: 1.0,
            emission: Vec3::ZERO,
            transmission: 0.0,
            ior: 1.5,
        }
    }
}

/// The Phong material for glTF factors (the table in `docs/scene-format.md`).
pub(crate) fn phong(name: String, f: &Factors) -> Material {
    let (m, r, t) = (f.metallic, f.roughness, f.transmission);
    let brightest = f.base.max_element();
    let hue = if brightest > 0.0 {
        f.base / brightest
    } else {
        Vec3::ONE
    };
    // Specular reflectance at normal incidence: 4% for dielectrics, the base colour for metals.
    let f0 = Vec3::splat(0.04) * (1.0 - m) + f.base * m;
    let alpha = r * r;
    let exponent = if alpha > 0.0 {
        (2.0 / (alpha * alpha) - 2.0).min(MAX_EXPONENT)
    } else {
        MAX_EXPONENT
    };
    let f0_max = f0.max_element();
    Material {
        name,
        ka: brightest,
        kd: (1.0 - m) * (1.0 - t) * brightest / PI,
        ks: f0_max * (exponent + 8.0) / (8.0 * PI),
        shininess: exponent,
        diffuse_color: hue,
        specular_color: if f0_max > 0.0 { f0 / f0_max } else { Vec3::ONE },
        kr: m * brightest * (1.0 - 2.0 * r).max(0.0),
        kt: (1.0 - m) * t,
        ior: f.ior,
        emission: f.emission,
        textures: Default::default(),
    }
}

/// The glTF default material (for primitives that name none), mapped.
pub(super) fn default_material() -> Material {
    phong("gltf-default".into(), &Factors::default())
}

/// The scene's materials, one per glTF material in order.
pub(super) struct Materials {
    pub materials: Vec<Material>,
}

/// Maps every material, refusing factors outside the ranges glTF allows, with its base
/// colour and emissive textures and its `MASK` cut-out; warns once about the textures that
/// are not read and once about `BLEND`.
pub(super) fn map_all(
    r: &Reader<'_>,
    textures: &mut Textures<'_>,
    warnings: &mut Vec<String>,
) -> Result<Materials, SceneError> {
    let mut materials = Vec::new();
    let (mut textured, mut alpha) = (Vec::new(), Vec::new());
    for mat in r.document.materials() {
        let Some(i) = mat.index() else { continue };
        let name = mat
            .name()
            .map(|n| crate::scene::excerpt::excerpt(n).into_owned())
            .unwrap_or_else(|| format!("material{i}"));
        let at = format!("materials[{i}]");
        let pbr = mat.pbr_metallic_roughness();
        let c = pbr.base_color_factor();
        let unit = |v: f32, key: &str| -> Result<f32, SceneError> {
            if (0.0..=1.0).contains(&v) {
                Ok(v)
            } else {
                Err(r.error(
                    &format!("{at}.{key}"),
                    format!("material '{name}' has {v}"),
                    "a number in [0, 1]".into(),
                ))
            }
        };
        let mut base = Vec3::ZERO;
        for k in 0..3 {
            base[k] = unit(c[k], "pbrMetallicRoughness.baseColorFactor")?;
        }
        unit(c[3], "pbrMetallicRoughness.baseColorFactor")?;
        let e = mat.emissive_factor();
        let mut emissive = Vec3::ZERO;
        for k in 0..3 {
            emissive[k] = unit(e[k], "emissiveFactor")?;
        }
        let strength = mat.emissive_strength().unwrap_or(1.0);
        if !(strength.is_finite() && strength >= 0.0) {
            return Err(r.error(
                &format!("{at}.extensions.KHR_materials_emissive_strength.emissiveStrength"),
                format!("material '{name}' has {strength}"),
                "a finite number >= 0".into(),
            ));
        }
        let transmission = match mat.transmission() {
            Some(t) => unit(
                t.transmission_factor(),
                "extensions.KHR_materials_transmission.transmissionFactor",
            )?,
            None => 0.0,
        };
        let ior = mat.ior().unwrap_or(1.5);
        if !(ior.is_finite() && ior >= 1.0) {
            return Err(r.error(
                &format!("{at}.extensions.KHR_materials_ior.ior"),
                format!("material '{name}' has {ior}"),
                "a finite index of refraction >= 1".into(),
            ));
        }
        let factors = Factors {
            base,
            metallic: unit(pbr.metallic_factor(), "pbrMetallicRoughness.metallicFactor")?,
            roughness: unit(
                pbr.roughness_factor(),
                "pbrMetallicRoughness.roughnessFactor",
            )?,
            emission: emissive * strength,
            transmission,
            ior,
        };
        let mut unread = Vec::new();
        for (what, present) in [
            (
                "metallicRoughnessTexture",
                pbr.metallic_roughness_texture().is_some(),
            ),
            ("normalTexture", mat.normal_texture().is_some()),
            ("occlusionTexture", mat.occlusion_texture().is_some()),
            (
                "transmissionTexture",
                mat.transmission()
                    .is_some_and(|t| t.transmission_texture().is_some()),
            ),
        ] {
            if present {
                unread.push(what);
            }
        }
        if !unread.is_empty() {
            textured.push(format!("'{name}' ({})", unread.join(", ")));
        }
        let mut m = phong(name, &factors);
        let base_texture = pbr.base_color_texture().and_then(|info| {
            let key = format!("{at}.pbrMetallicRoughness.baseColorTexture");
            textures.get(r, &info, true, (&m.name, &key), warnings)
        });
        m.textures.emission = mat.emissive_texture().and_then(|info| {
            let key = format!("{at}.emissiveTexture");
            textures.get(r, &info, true, (&m.name, &key), warnings)
        });
        match mat.alpha_mode() {
            gltf::material::AlphaMode::Opaque => {}
            gltf::material::AlphaMode::Mask => {
                let cutoff = mat.alpha_cutoff().unwrap_or(0.5);
                if !(cutoff.is_finite() && cutoff >= 0.0) {
                    return Err(r.error(
                        &format!("{at}.alphaCutoff"),
                        format!("material '{}' has {cutoff}", m.name),
                        "a finite number >= 0".into(),
                    ));
                }
                m.textures.alpha = Some(AlphaCut {
                    factor: c[3],
                    // A base colour image without an alpha channel has alpha 1.
                    texture: base_texture.clone().filter(|t| t.image.has_alpha),
                    cutoff,
                });
            }
            gltf::material::AlphaMode::Blend => alpha.push(format!("'{}'", m.name)),
        }
        m.textures.diffuse = base_texture;
        materials.push(m);
    }
    if !textured.is_empty() {
        warnings.push(format!(
            "{}: only base colour and emissive textures are read; {} material(s) have others, which are ignored: {}",
            r.label,
            textured.len(),
            list(&textured)
        ));
    }
    if !alpha.is_empty() {
        warnings.push(format!(
            "{}: alphaMode BLEND is not supported; these material(s) are rendered opaque: {}",
            r.label,
            list(&alpha)
        ));
    }
    Ok(Materials { materials })
}

/// Names for a message: the first ten, and how many more.
fn list(names: &[String]) -> String {
    let shown: Vec<&str> = names.iter().take(10).map(String::as_str).collect();
    if names.len() > shown.len() {
        format!(
            "{}, and {} more",
            shown.join(", "),
            names.len() - shown.len()
        )
    } else {
        shown.join(", ")
    }
}
