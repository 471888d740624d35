//! The scene as plain, validated data: camera, lights, Phong materials, triangle meshes and
//! render settings.
//!
//! Everything downstream (backends, integrator, renderer) reads these types and nothing
//! else. A `Scene` is either loaded from a scene file (TOML + OBJ/MTL, see
//! `docs/scene-format.md`) with [`load`] or [`load_str`], from a model file alone (glTF 2.0
//! or OBJ, with its own or a default camera and light) with [`load_model`], built in code
//! (then it should pass [`Scene::validate`] before it is rendered), or the built-in Cornell
//! box, [`default_scene`].

mod bom;
mod builtin;
mod camera;
mod error;
mod excerpt;
mod file;
mod gltf_file;
mod line_limit;
mod model;
mod mtl;
mod obj;
mod recentre;
pub mod texture;
mod transform;
mod validate;

pub use builtin::default_scene;
pub use camera::{Camera, CameraFrame};
pub use error::{Location, SceneError};
pub use excerpt::{escape_controls, excerpt, MAX_EXCERPT_CHARS};
pub(crate) use file::kind_of;
pub use file::{LoadStats, LoadedScene};
pub use model::ModelOptions;
pub use recentre::recentring_shift;
pub use texture::{AlphaCut, MaterialTextures, Texture, TextureRef, Wrap};
pub use transform::Transform;
pub use validate::{Limits, MAX_DEPTH, MAX_PIXELS, MAX_SPP};

use std::path::Path;

/// Loads a scene file and the OBJ/MTL files it names (paths relative to the scene file's
/// folder), and validates the result, with the default [`Limits`]. Warnings are returned,
/// not printed.
pub fn load(path: &Path) -> Result<LoadedScene, SceneError> {
    load_with_limits(path, &Limits::default())
}

/// [`load`] with explicit resource caps (file size, triangles, samples).
pub fn load_with_limits(path: &Path, limits: &Limits) -> Result<LoadedScene, SceneError> {
    let disk = file::Disk {
        max_bytes: limits.max_file_bytes,
    };
    let bytes = disk.read_scene(path).map_err(|source| SceneError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let label = path.display().to_string();
    let text = file::scene_text(&label, bytes)?;
    let base_dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    file::load_with(&disk, &text, base_dir, &label, limits)
}

/// Loads a model file without a scene file: glTF 2.0 (`.gltf`, `.glb`) or OBJ (`.obj`, with
/// its MTL files), by the file's extension. The model's own camera and lights are used when
/// it has them, otherwise a camera framing its bounds and one point light (the rules are in
/// `docs/scene-format.md`); [`LoadedScene::notes`] says what was chosen. Positions are
/// placed in f64 and recentred like a scene file's.
pub fn load_model(
    path: &Path,
    options: &ModelOptions,
    limits: &Limits,
) -> Result<LoadedScene, SceneError> {
    let start = std::time::Instant::now();
    let disk = file::Disk {
        max_bytes: limits.max_file_bytes,
    };
    let label = path.display().to_string();
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let model = match ext.as_str() {
        "gltf" | "glb" => gltf_file::read(path, &disk, limits)?,
        "obj" => model::from_obj(path, &disk)?,
        _ => {
            return Err(SceneError::Model {
                at: Location::file(&label),
                path: None,
                problem: format!(
                    "the extension .{} is not a model format",
                    escape_controls(&ext)
                ),
                expected: "a .gltf, .glb or .obj file (or a .toml scene file)".into(),
            })
        }
    };
    if options.camera.is_some() && model.cameras.is_empty() {
        return Err(SceneError::Model {
            at: Location::file(&label),
            path: None,
            problem: "--camera was given, but the model has no cameras".into(),
            expected: "no --camera (the model is then framed by the default camera)".into(),
        });
    }
    model::assemble(model, &label, options, limits, start)
}

/// Loads a scene from TOML text; OBJ paths are relative to `base_dir`, and `label` names the
/// text in messages (usually its file name).
pub fn load_str(toml_text: &str, base_dir: &Path, label: &str) -> Result<LoadedScene, SceneError> {
    let limits = Limits::default();
    file::load_with(
        &file::Disk {
            max_bytes: limits.max_file_bytes,
        },
        toml_text,
        base_dir,
        label,
        &limits,
    )
}

/// Loads a scene from TOML text whose OBJ and MTL files are given in memory as
/// `(path, text)` pairs (paths as the scene file names them, relative to `""`). Nothing is
/// read from disk: for fuzzing and tests.
pub fn load_in_memory(
    toml_text: &str,
    files: &[(std::path::PathBuf, String)],
    label: &str,
) -> Result<LoadedScene, SceneError> {
    file::load_with(
        &file::InMemory(files),
        toml_text,
        Path::new(""),
        label,
        &Limits::default(),
    )
}

use crate::accel::{Backend, Geometry};
use crate::names::named_enum;
use glam::{Vec2, Vec3};

/// Index into [`Scene::materials`].
pub type MaterialId = u32;

/// Distance attenuation of a point light:
/// `f_att = 1 / (c1 + c2·d + c3·d²)`, and `min(f_att, 1)` when `clamp` is on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attenuation {
    /// c1
    pub constant: f32,
    /// c2
    pub linear: f32,
    /// c3
    pub quadratic: f32,
    /// Clamp the factor to at most 1 (the lecture's `min(·, 1)`).
    pub clamp: bool,
}

impl Default for Attenuation {
    /// No attenuation: `(1, 0, 0)`.
    fn default() -> Self {
        Self {
            constant: 1.0,
            linear: 0.0,
            quadratic: 0.0,
            clamp: true,
        }
    }
}

impl Attenuation {
    /// Physical inverse-square falloff: `(0, 0, 1)` without clamping.
    pub const INVERSE_SQUARE: Self = Self {
        constant: 0.0,
        linear: 0.0,
        quadratic: 1.0,
        clamp: false,
    };

    /// `true` for `(1, 0, 0)`, whose factor is 1 at every distance: no arithmetic needed.
    pub fn is_none(&self) -> bool {
        self.constant == 1.0 && self.linear == 0.0 && self.quadratic == 0.0
    }

    /// The attenuation factor at distance `d`. Finite for every `d >= 0` of a validated light
    /// except `d = 0` with `c1 = 0`, where it is `+inf` unless clamped (callers guard that).
    #[inline]
    pub fn factor(&self, d: f32) -> f32 {
        let f = 1.0 / (self.constant + d * (self.linear + d * self.quadratic));
        if self.clamp {
            f.min(1.0)
        } else {
            f
        }
    }
}

/// What kind of light a [`Light`] is, with what its kind adds to a position and intensity.
/// Directions are unit vectors along which the light travels (a spot light's axis points
/// away from it; a directional light shines along it).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum LightKind {
    /// Shines equally in every direction from `position`.
    #[default]
    Point,
    /// Shines from `position` in a cone about `direction`: full intensity within
    /// `inner_degrees` of the axis, none beyond `outer_degrees`, and between them the
    /// `KHR_lights_punctual` smooth falloff, `clamp((cos φ − cos θ_o) / (cos θ_i − cos θ_o),
    /// 0, 1)²` with the denominator at least 0.001 (φ the angle from the axis). Distance
    /// falloff and range as a point light's.
    Spot {
        /// Unit axis of the cone, pointing away from the light.
        direction: Vec3,
        /// Half-angle of the fully lit cone, degrees, in [0, `outer_degrees`).
        inner_degrees: f32,
        /// Half-angle beyond which nothing is lit, degrees, in (`inner_degrees`, 90].
        outer_degrees: f32,
    },
    /// Infinitely far away, shining along `direction` everywhere: `intensity` is then the
    /// irradiance (W/m²) on a surface facing it, with no distance falloff, no range and
    /// shadow rays to infinity. `position` is not used.
    Directional {
        /// Unit direction the light travels.
        direction: Vec3,
    },
}

impl LightKind {
    /// `"point"`, `"spot"` or `"directional"`, as the scene file names them.
    pub fn name(&self) -> &'static str {
        match self {
            LightKind::Point => "point",
            LightKind::Spot { .. } => "spot",
            LightKind::Directional { .. } => "directional",
        }
    }
}

/// A light: a point, spot or directional light ([`LightKind`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    /// Shown in reports.
    pub name: String,
    /// Point, spot or directional, with its direction and cone.
    pub kind: LightKind,
    /// Where it is (not used by a directional light).
    pub position: Vec3,
    /// Radiant intensity per RGB channel, W/sr (the lecture's I_p); the irradiance in W/m²
    /// of a directional light.
    pub intensity: Vec3,
    /// Distance falloff of a point or spot light; a directional light has none and must
    /// keep the default `(1, 0, 0)`.
    pub attenuation: Attenuation,
    /// The `KHR_lights_punctual` range of a point or spot light: beyond it the light is
    /// off, and within it the falloff is multiplied by the window
    /// `max(min(1 − (d/range)⁴, 1), 0)`. `None` for no window (infinite range).
    pub range: Option<f32>,
    /// Whether this light casts shadows (traces shadow rays).
    pub shadows: bool,
}

impl Default for Light {
    /// A point light at the origin of intensity 1, no attenuation or range, with shadows.
    fn default() -> Self {
        Self {
            name: "light".into(),
            kind: LightKind::Point,
            position: Vec3::ZERO,
            intensity: Vec3::ONE,
            attenuation: Attenuation::default(),
            range: None,
            shadows: true,
        }
    }
}

/// [`Light`]'s former name, from when every light was a point light.
pub type PointLight = Light;

/// A Phong material (the lecture's k_a, k_d, k_s, n, O_d, O_s) plus Whitted's k_r, k_t, η.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Its name (from the scene file or the MTL).
    pub name: String,
    /// Ambient coefficient k_a.
    pub ka: f32,
    /// Diffuse coefficient k_d.
    pub kd: f32,
    /// Specular coefficient k_s.
    pub ks: f32,
    /// Phong exponent n.
    pub shininess: f32,
    /// Object (diffuse) colour O_d.
    pub diffuse_color: Vec3,
    /// Specular colour O_s.
    pub specular_color: Vec3,
    /// Mirror reflectance k_r.
    pub kr: f32,
    /// Transmittance k_t.
    pub kt: f32,
    /// Index of refraction η of the material (the outside is η = 1).
    pub ior: f32,
    /// Emitted radiance L_e (W/(sr·m²)); seen directly, and the source of area lights.
    pub emission: Vec3,
    /// Texture maps multiplying `diffuse_color`, `specular_color` and `emission`, and an
    /// alpha cut-out (none by default).
    pub textures: MaterialTextures,
}

impl Default for Material {
    /// A matte grey: k_a = 0.1, k_d = 0.7, no specular, no mirror, no glass.
    fn default() -> Self {
        Self {
            name: "default".into(),
            ka: 0.1,
            kd: 0.7,
            ks: 0.0,
            shininess: 32.0,
            diffuse_color: Vec3::splat(0.8),
            specular_color: Vec3::ONE,
            kr: 0.0,
            kt: 0.0,
            ior: 1.5,
            emission: Vec3::ZERO,
            textures: MaterialTextures::default(),
        }
    }
}

/// A triangle mesh with one material.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Shown in errors and reports, e.g. `"bunny.obj/bunny"`.
    pub name: String,
    /// Vertex positions (after the scene file's transform).
    pub positions: Vec<Vec3>,
    /// Per-vertex unit normals, indexed like `positions` (smooth shading), if the file had them.
    pub normals: Option<Vec<Vec3>>,
    /// Per-vertex texture coordinates, indexed like `positions` (glTF's convention: `(0, 0)`
    /// at the image's top-left corner), if the file had them.
    pub uvs: Option<Vec<Vec2>>,
    /// Triangles as indices into `positions` (degenerate ones already removed).
    pub triangles: Vec<[u32; 3]>,
    /// Index into [`Scene::materials`].
    pub material: MaterialId,
}

/// Which specular lobe the Phong model uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ShadingModel {
    /// `(R·V)^n` with `R = 2N(N·L) − L`.
    #[default]
    Phong,
    /// `(N·H)^n` with `H = (L+V)/|L+V|`.
    Blinn,
}

named_enum!(ShadingModel, "shading model", [
    Phong => "phong",
    Blinn => "blinn",
]);

/// How emissive meshes light the scene.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum AreaLightMode {
    /// Emitters are seen (their emission is added where rays hit them) but light nothing:
    /// Whitted's model, where only point lights illuminate.
    #[default]
    Off,
    /// Each emissive mesh is replaced, for lighting, by one point light at its area-weighted
    /// centroid whose intensity is the emitter's far field, `L_e · Σ_k A_k |n_k · ω|`
    /// (`L_e · A · |cos θ|` about a flat emitter's normal; two-sided, like the emitters), with
    /// inverse-square falloff: the cheapest approximation of the area light.
    Point,
    /// The reflection equation over each emissive mesh, by Monte Carlo: `area_light_samples`
    /// stratified points per mesh, each with its own shadow ray.
    Sampled,
}

named_enum!(AreaLightMode, "area-light mode", [
    Off => "off",
    Point => "point",
    Sampled => "sampled",
]);

/// Arithmetic precision of shading (hit points, light vectors, the Phong terms).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Precision {
    /// Single precision, like the intersectors.
    #[default]
    F32,
    /// Double precision for shading; rays are still traced in single precision.
    F64,
}

named_enum!(Precision, "precision", [
    F32 => "f32",
    F64 => "f64",
]);

/// Explicit effect switches from the scene file: an effect that is switched off is never
/// simulated; one that is on is simulated only if the scene can produce it (see
/// `integrator::Effects`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct EffectSwitches {
    /// The ambient term I_a k_a O_d.
    pub ambient: bool,
    /// The diffuse term.
    pub diffuse: bool,
    /// The specular term.
    pub specular: bool,
    /// Light attenuation with distance.
    pub attenuation: bool,
    /// Shadow rays (for lights that have `shadows` on).
    pub shadows: bool,
    /// Mirror reflection rays.
    pub reflection: bool,
    /// Refraction rays.
    pub refraction: bool,
    /// More than one (stratified, jittered) sample per pixel.
    pub antialiasing: bool,
    /// Emitted radiance of emissive materials.
    pub emission: bool,
}

impl Default for EffectSwitches {
    fn default() -> Self {
        Self {
            ambient: true,
            diffuse: true,
            specular: true,
            attenuation: true,
            shadows: true,
            reflection: true,
            refraction: true,
            antialiasing: true,
            emission: true,
        }
    }
}

/// How to render.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    /// Samples per pixel (a perfect square is stratified as √n × √n; otherwise n × 1 strata).
    pub spp: u32,
    /// Maximum recursion depth: 0 traces camera rays only, 1 adds one bounce, ...
    pub max_depth: u32,
    /// Phong or Blinn-Phong.
    pub model: ShadingModel,
    /// Which intersector, with its build options.
    pub backend: Backend,
    /// Seed for the sample jitter.
    pub seed: u64,
    /// Explicit effect switches.
    pub effects: EffectSwitches,
    /// Exposure in stops for 8-bit output (the film is scaled by 2^exposure).
    pub exposure: f32,
    /// A path whose weight (the product of k_r / k_t along it) falls below this is not traced
    /// further.
    pub min_weight: f32,
    /// How emissive meshes light the scene.
    pub area_lights: AreaLightMode,
    /// Samples per emissive mesh and shading point with [`AreaLightMode::Sampled`].
    pub area_light_samples: u32,
    /// Shading precision.
    pub precision: Precision,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            spp: 4,
            max_depth: 5,
            model: ShadingModel::Phong,
            backend: Backend::default(),
            seed: 0,
            effects: EffectSwitches::default(),
            exposure: 0.0,
            min_weight: 1e-3,
            area_lights: AreaLightMode::Off,
            area_light_samples: 16,
            precision: Precision::F32,
        }
    }
}

/// A complete, renderable scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The camera.
    pub camera: Camera,
    /// Ambient intensity I_a per RGB channel.
    pub ambient: Vec3,
    /// Point, spot and directional lights.
    pub lights: Vec<Light>,
    /// Materials; meshes refer to them by index.
    pub materials: Vec<Material>,
    /// Triangle meshes.
    pub meshes: Vec<Mesh>,
    /// Render settings.
    pub render: RenderSettings,
}

impl Scene {
    /// The meshes as the backends see them (geometry id = index in `meshes`), each mesh
    /// whose material has an alpha cut-out with its [`crate::mesh::HitFilter`].
    pub fn geometries(&self) -> Vec<Geometry<'_>> {
        self.meshes
            .iter()
            .map(|m| Geometry {
                name: &m.name,
                positions: &m.positions,
                triangles: &m.triangles,
                filter: self
                    .materials
                    .get(m.material as usize)
                    .and_then(|mat| mat.textures.alpha.as_ref())
                    .map(|cut| {
                        std::sync::Arc::new(texture::alpha::AlphaFilter::new(
                            &m.triangles,
                            m.uvs.as_deref(),
                            cut,
                        )) as std::sync::Arc<dyn crate::mesh::HitFilter>
                    }),
            })
            .collect()
    }

    /// Whether some material has a colour texture (the integrator's texture step runs only
    /// then).
    pub fn has_colour_textures(&self) -> bool {
        self.materials.iter().any(|m| m.textures.colours())
    }

    /// Whether some mesh is alpha-tested (its rays pass where its cut-out is below the
    /// cut-off).
    pub fn has_alpha_cutouts(&self) -> bool {
        self.meshes.iter().any(|m| {
            self.materials
                .get(m.material as usize)
                .is_some_and(|mat| mat.textures.alpha.is_some())
        })
    }

    /// Whether emissive meshes light the scene: `render.area_lights` is not `"off"` and some
    /// mesh has a material with non-zero emission.
    pub fn emitters_light(&self) -> bool {
        self.render.area_lights != AreaLightMode::Off
            && self
                .meshes
                .iter()
                .any(|m| self.materials[m.material as usize].emission.max_element() > 0.0)
    }

    /// Triangles over all meshes.
    pub fn triangle_count(&self) -> usize {
        self.meshes.iter().map(|m| m.triangles.len()).sum()
    }

    /// Axis-aligned bounds `(lower, upper)` of every vertex, or `None` without geometry.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let mut it = self.meshes.iter().flat_map(|m| m.positions.iter().copied());
        let first = it.next()?;
        Some(it.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p))))
    }
}
