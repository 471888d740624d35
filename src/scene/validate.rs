//! The rules a renderable scene obeys, in one place: [`Scene::validate`] applies them to
//! scenes built in code, and the loader applies the same rules and then translates the
//! offending field into the scene file's key and line.

use super::error::{Location, SceneError};
use super::{Attenuation, Camera, Light, LightKind, Material, Mesh, RenderSettings, Scene};
use glam::Vec3;

/// Largest accepted image: 2^27 pixels (e.g. 16384 × 8192), so that a typo cannot ask for a
/// film that exhausts memory.
pub const MAX_PIXELS: u64 = 1 << 27;
/// Largest accepted recursion depth; the integrator recurses, so this bounds its stack.
pub const MAX_DEPTH: u32 = 64;
/// Largest accepted area-light samples per emissive mesh and shading point.
pub const MAX_AREA_SAMPLES: u32 = 4096;
/// Largest accepted samples per pixel.
pub const MAX_SPP: u32 = 1 << 16;

/// Resource caps that keep hostile or mistaken input from exhausting memory or time. The
/// defaults are generous for real scenes; each has a command-line flag that raises it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Largest scene, OBJ or MTL file read, in bytes (`--max-file-size`). Checked before
    /// reading, so a huge file costs nothing.
    pub max_file_bytes: u64,
    /// Most triangles over all meshes (`--max-triangles`).
    pub max_triangles: u64,
    /// Most camera samples, width × height × spp (`--max-samples`).
    pub max_samples: u64,
}

impl Default for Limits {
    /// 512 MiB files, 50 million triangles, 2^33 (8.6 billion) samples.
    fn default() -> Self {
        Self {
            max_file_bytes: 512 << 20,
            max_triangles: 50_000_000,
            max_samples: 1 << 33,
        }
    }
}

impl Limits {
    /// Checks the scene-wide caps (triangles, samples) of a scene.
    pub fn check(&self, s: &Scene) -> Result<(), SceneError> {
        let at = Location::in_code();
        let triangles = s.triangle_count() as u64;
        if triangles > self.max_triangles {
            return Err(SceneError::Limit {
                at,
                what: "the triangle count over all meshes".into(),
                value: triangles,
                limit: self.max_triangles,
                flag: "--max-triangles",
            });
        }
        let samples =
            u64::from(s.camera.width) * u64::from(s.camera.height) * u64::from(s.render.spp);
        if samples > self.max_samples {
            return Err(SceneError::Limit {
                at,
                what: format!(
                    "the number of camera samples ({} × {} pixels × {} spp)",
                    s.camera.width, s.camera.height, s.render.spp
                ),
                value: samples,
                limit: self.max_samples,
                flag: "--max-samples",
            });
        }
        Ok(())
    }
}

/// One broken rule: which field (as a `Scene` path such as `lights[0].intensity`), its value
/// as text, and what would be accepted.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Issue {
    pub key: String,
    pub value: String,
    pub expected: String,
}

impl Issue {
    fn new(key: impl Into<String>, value: impl Into<String>, expected: impl Into<String>) -> Self {
        Self {
            key: key.into(),
            value: value.into(),
            expected: expected.into(),
        }
    }

    /// As an error for a scene that has no file.
    pub(crate) fn into_error(self, at: Location) -> SceneError {
        SceneError::Invalid {
            at,
            key: self.key,
            value: self.value,
            expected: self.expected,
        }
    }
}

/// `[x, y, z]` with the shortest float forms.
pub(crate) fn fmt_vec3(v: Vec3) -> String {
    format!("[{}, {}, {}]", v.x, v.y, v.z)
}

/// [`fmt_vec3`] of an f64 vector (a value as a scene file states it).
pub(crate) fn fmt_dvec3(v: glam::DVec3) -> String {
    format!("[{}, {}, {}]", v.x, v.y, v.z)
}

pub(crate) const FINITE: &str = "finite numbers (not NaN or infinite)";
pub(crate) const NON_NEGATIVE: &str = "a finite number >= 0";
pub(crate) const RGB_NON_NEGATIVE: &str =
    "finite, non-negative numbers: a number or an array [r, g, b] with every component >= 0";
pub(crate) const UNIT: &str = "a finite number in [0, 1]";

pub(crate) fn finite_vec(key: &str, v: Vec3) -> Result<(), Issue> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(Issue::new(
            key,
            fmt_vec3(v),
            format!("an array [x, y, z] of {FINITE}"),
        ))
    }
}

pub(crate) fn non_negative(key: &str, v: f32) -> Result<(), Issue> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(Issue::new(key, v.to_string(), NON_NEGATIVE))
    }
}

pub(crate) fn unit_interval(key: &str, v: f32) -> Result<(), Issue> {
    if v.is_finite() && (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        Err(Issue::new(key, v.to_string(), UNIT))
    }
}

pub(crate) fn rgb(key: &str, v: Vec3) -> Result<(), Issue> {
    if v.is_finite() && v.cmpge(Vec3::ZERO).all() {
        Ok(())
    } else {
        Err(Issue::new(key, fmt_vec3(v), RGB_NON_NEGATIVE))
    }
}

/// The camera with its view direction `forward` (`look_at − position`, which a scene file
/// gives in f64: a camera far from the origin whose look-at point is nearer to it than f32's
/// spacing there, 0.06 at 1e6, still has a direction, which recentring the scene keeps):
/// finite vectors, a view direction, an up vector not parallel to it, a field of view in
/// (0, 180) and a non-empty image of bounded size.
pub(crate) fn camera_facing(c: &Camera, forward: Vec3) -> Result<(), Issue> {
    finite_vec("camera.position", c.position)?;
    finite_vec("camera.look_at", c.look_at)?;
    finite_vec("camera.up", c.up)?;
    if forward.length_squared() == 0.0 || !forward.length_squared().is_finite() {
        return Err(Issue::new(
            "camera.look_at",
            fmt_vec3(c.look_at),
            format!(
                "a point different from camera.position {} (the view direction is look_at - position)",
                fmt_vec3(c.position)
            ),
        ));
    }
    if forward.cross(c.up).try_normalize().is_none() {
        return Err(Issue::new(
            "camera.up",
            fmt_vec3(c.up),
            format!(
                "a non-zero vector that is not parallel to the view direction {}",
                fmt_vec3(forward)
            ),
        ));
    }
    let fov = c.fov_y_degrees;
    if !(fov.is_finite() && fov > 0.0 && fov < 180.0) {
        return Err(Issue::new(
            "camera.fov_y_degrees",
            fov.to_string(),
            "a vertical field of view in degrees in (0, 180), both ends excluded",
        ));
    }
    // The camera frame's own condition (`Camera::frame`: tan(fov/2) a positive f32), so that
    // a scene that validates always renders; it only rejects fields of view below 1e-43°.
    let half_tan = ((fov as f64).to_radians() * 0.5).tan() as f32;
    if !(half_tan > 0.0 && half_tan.is_finite()) {
        return Err(Issue::new(
            "camera.fov_y_degrees",
            fov.to_string(),
            "a vertical field of view of at least 1e-43 degrees (below that tan(fov/2) is 0 in f32 and there is no image plane)",
        ));
    }
    for (key, v) in [("camera.width", c.width), ("camera.height", c.height)] {
        if v == 0 {
            return Err(Issue::new(key, "0", "an image size of at least 1 pixel"));
        }
    }
    let pixels = u64::from(c.width) * u64::from(c.height);
    if pixels > MAX_PIXELS {
        return Err(Issue::new(
            "camera.width",
            format!("{} (× height {} = {pixels} pixels)", c.width, c.height),
            format!("width × height of at most {MAX_PIXELS} pixels"),
        ));
    }
    Ok(())
}

/// Attenuation coefficients: finite, non-negative, and not all zero (which would divide by
/// zero at every distance).
pub(crate) fn attenuation(prefix: &str, a: &Attenuation) -> Result<(), Issue> {
    non_negative(&format!("{prefix}.constant"), a.constant)?;
    non_negative(&format!("{prefix}.linear"), a.linear)?;
    non_negative(&format!("{prefix}.quadratic"), a.quadratic)?;
    if a.constant == 0.0 && a.linear == 0.0 && a.quadratic == 0.0 {
        return Err(Issue::new(
            prefix,
            "{ constant = 0, linear = 0, quadratic = 0 }",
            "at least one coefficient > 0: f_att = 1/(c1 + c2·d + c3·d²) would divide by zero \
             (use constant = 1 for no attenuation, quadratic = 1 for inverse-square)",
        ));
    }
    Ok(())
}

pub(crate) fn light(i: usize, l: &Light) -> Result<(), Issue> {
    let p = format!("lights[{i}]");
    finite_vec(&format!("{p}.position"), l.position)?;
    rgb(&format!("{p}.intensity"), l.intensity)?;
    attenuation(&format!("{p}.attenuation"), &l.attenuation)?;
    if let Some(range) = l.range {
        if !(range.is_finite() && range > 0.0) {
            return Err(Issue::new(
                format!("{p}.range"),
                range.to_string(),
                "a finite distance > 0 beyond which the light is off (omit it for no limit)",
            ));
        }
    }
    match l.kind {
        LightKind::Point => Ok(()),
        LightKind::Spot {
            direction,
            inner_degrees,
            outer_degrees,
        } => {
            unit_direction(&format!("{p}.kind.direction"), direction)?;
            if !(outer_degrees.is_finite() && outer_degrees > 0.0 && outer_degrees <= 90.0) {
                return Err(Issue::new(
                    format!("{p}.kind.outer_degrees"),
                    outer_degrees.to_string(),
                    "the cone's outer half-angle in degrees, in (0, 90]",
                ));
            }
            if !(inner_degrees.is_finite() && inner_degrees >= 0.0 && inner_degrees < outer_degrees)
            {
                return Err(Issue::new(
                    format!("{p}.kind.inner_degrees"),
                    inner_degrees.to_string(),
                    format!(
                        "the fully lit cone's half-angle in degrees, >= 0 and below the outer angle {outer_degrees}"
                    ),
                ));
            }
            Ok(())
        }
        LightKind::Directional { direction } => {
            unit_direction(&format!("{p}.kind.direction"), direction)?;
            if l.attenuation != Attenuation::default() {
                return Err(Issue::new(
                    format!("{p}.attenuation"),
                    fmt_attenuation(&l.attenuation),
                    "no attenuation: a directional light is infinitely far away and does not fall off with distance (remove it)",
                ));
            }
            if let Some(range) = l.range {
                return Err(Issue::new(
                    format!("{p}.range"),
                    range.to_string(),
                    "no range: a directional light lights everything (remove it)",
                ));
            }
            Ok(())
        }
    }
}

/// A light's direction: finite and of unit length (within 1e-3).
fn unit_direction(key: &str, d: Vec3) -> Result<(), Issue> {
    if d.is_finite() && (d.length() - 1.0).abs() <= 1e-3 {
        Ok(())
    } else {
        Err(Issue::new(
            key,
            fmt_vec3(d),
            "a finite unit vector [x, y, z]",
        ))
    }
}

/// An attenuation as a scene file writes it.
fn fmt_attenuation(a: &Attenuation) -> String {
    format!(
        "{{ constant = {}, linear = {}, quadratic = {}, clamp = {} }}",
        a.constant, a.linear, a.quadratic, a.clamp
    )
}

pub(crate) fn material(i: usize, m: &Material) -> Result<(), Issue> {
    let p = format!("materials[{i}]");
    non_negative(&format!("{p}.ka"), m.ka)?;
    non_negative(&format!("{p}.kd"), m.kd)?;
    non_negative(&format!("{p}.ks"), m.ks)?;
    non_negative(&format!("{p}.shininess"), m.shininess)?;
    rgb(&format!("{p}.diffuse_color"), m.diffuse_color)?;
    rgb(&format!("{p}.specular_color"), m.specular_color)?;
    unit_interval(&format!("{p}.kr"), m.kr)?;
    unit_interval(&format!("{p}.kt"), m.kt)?;
    if !(m.ior.is_finite() && m.ior > 0.0) {
        return Err(Issue::new(
            format!("{p}.ior"),
            m.ior.to_string(),
            "an index of refraction: a finite number > 0 (glass is about 1.5, water 1.33)",
        ));
    }
    rgb(&format!("{p}.emission"), m.emission)
}

pub(crate) fn render(r: &RenderSettings) -> Result<(), Issue> {
    if r.spp == 0 || r.spp > MAX_SPP {
        return Err(Issue::new(
            "render.spp",
            r.spp.to_string(),
            format!("samples per pixel from 1 to {MAX_SPP}"),
        ));
    }
    if r.max_depth > MAX_DEPTH {
        return Err(Issue::new(
            "render.max_depth",
            r.max_depth.to_string(),
            format!("a recursion depth from 0 (camera rays only) to {MAX_DEPTH}"),
        ));
    }
    if !r.exposure.is_finite() {
        return Err(Issue::new(
            "render.exposure",
            r.exposure.to_string(),
            "a finite number of stops (0 leaves the film as it is)",
        ));
    }
    if r.area_light_samples == 0 || r.area_light_samples > MAX_AREA_SAMPLES {
        return Err(Issue::new(
            "render.area_light_samples",
            r.area_light_samples.to_string(),
            format!("samples per emissive mesh from 1 to {MAX_AREA_SAMPLES}"),
        ));
    }
    unit_interval("render.min_weight", r.min_weight)
}

/// A mesh's own checks beyond [`crate::mesh::validate_triangles`]: its material exists and
/// its normals (if any) match its vertices and are unit length.
pub(crate) fn mesh_extra(i: usize, m: &Mesh, materials: usize) -> Result<(), Issue> {
    if m.material as usize >= materials {
        return Err(Issue::new(
            format!("meshes[{i}].material"),
            m.material.to_string(),
            format!(
                "an index into Scene::materials, below {materials} (mesh '{}')",
                m.name
            ),
        ));
    }
    if let Some(normals) = &m.normals {
        if normals.len() != m.positions.len() {
            return Err(Issue::new(
                format!("meshes[{i}].normals"),
                format!("{} normals", normals.len()),
                format!(
                    "one normal per vertex ({} for mesh '{}'), or None",
                    m.positions.len(),
                    m.name
                ),
            ));
        }
        if let Some((j, n)) = normals
            .iter()
            .enumerate()
            .find(|(_, n)| !(n.is_finite() && (n.length() - 1.0).abs() <= 1e-3))
        {
            return Err(Issue::new(
                format!("meshes[{i}].normals[{j}]"),
                fmt_vec3(*n),
                format!("a finite unit vector (mesh '{}')", m.name),
            ));
        }
    }
    Ok(())
}

/// Every rule except the per-mesh geometry checks, which report [`crate::mesh::MeshError`].
pub(crate) fn scene_fields(s: &Scene) -> Result<(), Issue> {
    scene_fields_facing(s, s.camera.look_at - s.camera.position)
}

/// [`scene_fields`] with the camera's view direction given (see [`camera_facing`]).
pub(crate) fn scene_fields_facing(s: &Scene, forward: Vec3) -> Result<(), Issue> {
    camera_facing(&s.camera, forward)?;
    rgb("ambient", s.ambient)?;
    for (i, l) in s.lights.iter().enumerate() {
        light(i, l)?;
    }
    for (i, m) in s.materials.iter().enumerate() {
        material(i, m)?;
    }
    render(&s.render)
}

impl Scene {
    /// Checks every rule a renderable scene obeys, the same ones the loader applies to scene
    /// files: finite camera vectors with a usable view direction and up vector, a field of
    /// view in (0, 180) degrees, a non-empty image of at most [`MAX_PIXELS`] pixels, finite
    /// non-negative colours and coefficients, attenuation that never divides by zero,
    /// `k_r` and `k_t` in [0, 1], `ior > 0`, material indices in range, unit normals (one per
    /// vertex), finite vertices, triangle indices in range, `spp` in 1..=[`MAX_SPP`] and
    /// `max_depth <= `[`MAX_DEPTH`].
    pub fn validate(&self) -> Result<(), SceneError> {
        self.validate_with(&Limits::default())
    }

    /// [`validate`](Self::validate) with the given resource caps instead of the defaults.
    pub fn validate_with(&self, limits: &Limits) -> Result<(), SceneError> {
        limits.check(self)?;
        scene_fields(self).map_err(|e| e.into_error(Location::in_code()))?;
        for (i, m) in self.meshes.iter().enumerate() {
            crate::mesh::validate_triangles(&m.name, &m.positions, &m.triangles).map_err(
                |source| SceneError::Mesh {
                    at: Location::in_code(),
                    source,
                },
            )?;
            mesh_extra(i, m, self.materials.len())
                .map_err(|e| e.into_error(Location::in_code()))?;
        }
        Ok(())
    }
}
