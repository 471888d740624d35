//! The scene file's structure as serde reads it (see `docs/scene-format.md`): one struct per
//! table, unknown keys rejected, and every value a rule checks kept with its byte span. Also
//! the two vector forms a value can take, [`V3`] and [`Triple`].

use super::super::{AreaLightMode, Precision, ShadingModel};
use crate::accel::{BackendKind, EmbreeQuality, ObvhsPreset};
use glam::{DVec3, Vec3};
use serde::de::{self, Deserializer, IgnoredAny, SeqAccess, Visitor};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt;
use toml::Spanned;

// ---------------------------------------------------------------------------------------------
// Values

/// Three numbers `[x, y, z]`, and nothing else; kept in f64 as written, so that positions
/// far from the origin can be placed before they are rounded to f32.
#[derive(Clone, Copy, Debug)]
pub(super) struct V3(DVec3);

impl V3 {
    /// The value as the file wrote it (parsed to f64).
    pub(super) fn exact(&self) -> DVec3 {
        self.0
    }
}

/// A number (all three components equal) or three numbers: colours and scales.
#[derive(Clone, Copy, Debug)]
pub(super) struct Triple(DVec3);

/// A value as written in the file, and what the [`Scene`](super::super::Scene) holds of it:
/// the vector forms unwrap to a `Vec3`, numbers stay as they are.
pub(super) trait FileValue: Clone {
    /// The scene's type.
    type Value;
    /// The scene's value.
    fn value(self) -> Self::Value;
}

impl FileValue for V3 {
    type Value = Vec3;
    fn value(self) -> Vec3 {
        self.0.as_vec3()
    }
}

impl FileValue for Triple {
    type Value = Vec3;
    fn value(self) -> Vec3 {
        self.0.as_vec3()
    }
}

impl FileValue for f32 {
    type Value = f32;
    fn value(self) -> f32 {
        self
    }
}

impl FileValue for u32 {
    type Value = u32;
    fn value(self) -> u32 {
        self
    }
}

struct TripleVisitor {
    scalar: bool,
}

impl TripleVisitor {
    fn scalar<E: de::Error>(&self, v: f64, unexpected: de::Unexpected<'_>) -> Result<DVec3, E> {
        if self.scalar {
            Ok(DVec3::splat(v))
        } else {
            Err(E::invalid_type(unexpected, self))
        }
    }
}

impl<'de> Visitor<'de> for TripleVisitor {
    type Value = DVec3;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.scalar {
            f.write_str("a number or an array of 3 numbers")
        } else {
            f.write_str("an array of 3 numbers [x, y, z]")
        }
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<DVec3, E> {
        self.scalar(v, de::Unexpected::Float(v))
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<DVec3, E> {
        self.scalar(v as f64, de::Unexpected::Signed(v))
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<DVec3, E> {
        self.scalar(v as f64, de::Unexpected::Unsigned(v))
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<DVec3, A::Error> {
        let mut out = [0f64; 3];
        for (i, slot) in out.iter_mut().enumerate() {
            *slot = seq
                .next_element::<f64>()?
                .ok_or_else(|| de::Error::invalid_length(i, &self))?;
        }
        let mut extra = 0;
        while seq.next_element::<IgnoredAny>()?.is_some() {
            extra += 1;
        }
        if extra > 0 {
            return Err(de::Error::invalid_length(3 + extra, &self));
        }
        Ok(DVec3::from_array(out))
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
// Tables

/// The whole file.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SceneFile {
    pub camera: Spanned<CameraFile>,
    pub ambient: Option<Spanned<Triple>>,
    #[serde(default)]
    pub lights: Vec<Spanned<LightFile>>,
    #[serde(default)]
    pub materials: BTreeMap<Spanned<String>, Spanned<MaterialFile>>,
    #[serde(default)]
    pub meshes: Vec<Spanned<MeshFile>>,
    pub render: Option<Spanned<RenderFile>>,
}

/// `[camera]`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct CameraFile {
    pub position: Option<Spanned<V3>>,
    pub look_at: Option<Spanned<V3>>,
    /// A glTF file whose camera this is (`position`, `look_at`, `up` and `fov` then come from
    /// it), and which of its cameras.
    pub from_model: Option<Spanned<String>>,
    pub index: Option<Spanned<u32>>,
    pub up: Option<Spanned<V3>>,
    pub fov: Option<Spanned<f32>>,
    pub width: Option<Spanned<u32>>,
    pub height: Option<Spanned<u32>>,
}

/// One `[[lights]]` entry. Which keys a kind takes is checked in `tables`, so that the
/// error names the kind and the key.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct LightFile {
    pub name: Option<String>,
    pub kind: Option<Spanned<LightKindName>>,
    pub position: Option<Spanned<V3>>,
    pub direction: Option<Spanned<V3>>,
    pub inner_angle: Option<Spanned<f32>>,
    pub outer_angle: Option<Spanned<f32>>,
    pub intensity: Option<Spanned<Triple>>,
    /// A glTF file whose lights this entry stands for (every other key but `shadows` is
    /// then refused).
    pub from_model: Option<Spanned<String>>,
    pub attenuation: Option<Spanned<AttenuationFile>>,
    pub range: Option<Spanned<f32>>,
    pub shadows: Option<bool>,
}

/// A light's `kind`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum LightKindName {
    Point,
    Spot,
    Directional,
}

crate::names::named_enum!(LightKindName, "light kind", [
    Point => "point",
    Spot => "spot",
    Directional => "directional",
]);

/// A light's `attenuation` table.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct AttenuationFile {
    pub constant: Option<Spanned<f32>>,
    pub linear: Option<Spanned<f32>>,
    pub quadratic: Option<Spanned<f32>>,
    pub clamp: Option<bool>,
}

/// One `[materials.NAME]` table.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct MaterialFile {
    pub ka: Option<Spanned<f32>>,
    pub kd: Option<Spanned<f32>>,
    pub ks: Option<Spanned<f32>>,
    pub shininess: Option<Spanned<f32>>,
    pub diffuse_color: Option<Spanned<Triple>>,
    pub specular_color: Option<Spanned<Triple>>,
    pub kr: Option<Spanned<f32>>,
    pub kt: Option<Spanned<f32>>,
    pub ior: Option<Spanned<f32>>,
    pub emission: Option<Spanned<Triple>>,
}

/// One `[[meshes]]` entry.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct MeshFile {
    pub file: Spanned<String>,
    pub material: Option<Spanned<String>>,
    pub transform: Option<Spanned<TransformFile>>,
}

/// A mesh's `transform` table.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TransformFile {
    pub translate: Option<Spanned<V3>>,
    pub rotate: Option<Spanned<V3>>,
    pub scale: Option<Spanned<Triple>>,
}

/// `[render]`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RenderFile {
    pub spp: Option<Spanned<u32>>,
    pub max_depth: Option<Spanned<u32>>,
    #[serde(alias = "model")]
    pub shading: Option<ShadingModel>,
    pub backend: Option<BackendKind>,
    pub embree_quality: Option<EmbreeQuality>,
    pub embree_robust: Option<bool>,
    pub obvhs_preset: Option<ObvhsPreset>,
    pub seed: Option<u64>,
    pub exposure: Option<Spanned<f32>>,
    pub min_weight: Option<Spanned<f32>>,
    pub area_lights: Option<AreaLightMode>,
    pub area_light_samples: Option<Spanned<u32>>,
    pub precision: Option<Precision>,
    pub effects: Option<EffectsFile>,
}

/// `[render.effects]`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct EffectsFile {
    pub ambient: Option<bool>,
    pub diffuse: Option<bool>,
    pub specular: Option<bool>,
    pub attenuation: Option<bool>,
    pub shadows: Option<bool>,
    pub reflection: Option<bool>,
    pub refraction: Option<bool>,
    pub antialiasing: Option<bool>,
    pub emission: Option<bool>,
}
