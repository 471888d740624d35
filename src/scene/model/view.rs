//! The camera and light a model is rendered with: the model's own camera (by `--camera`
//! or the node tree's first perspective one), or a camera framing its bounds, and the one
//! point light a model without lights gets; each rule as `docs/scene-format.md` states it.

use super::{Convention, Model, ModelLight, ModelOptions, Projection};
use crate::scene::error::{Location, SceneError};
use crate::scene::validate::fmt_vec3;
use glam::{DMat3, DVec3, Vec3};

/// The default camera's vertical field of view, in degrees.
const FRAMING_FOV: f64 = 40.0;
/// How far above the horizontal the default camera looks down at the model, in degrees.
const FRAMING_ELEVATION: f64 = 15.0;
/// The default image size (the scene file's defaults).
const WIDTH: u32 = 640;
const HEIGHT: u32 = 480;
/// The ambient intensity used with the default light (none with the model's own lights:
/// glTF has no ambient light).
pub(super) const DEFAULT_AMBIENT: f32 = 0.1;

/// The camera the scene is rendered from, in world coordinates.
pub(super) struct View {
    pub eye: DVec3,
    pub look_at: DVec3,
    pub up: DVec3,
    /// The unit directions to the right of and above the image centre.
    pub right: DVec3,
    pub upward: DVec3,
    pub fov_y_degrees: f32,
    pub width: u32,
    pub height: u32,
}

/// The camera the options ask for, the model's first perspective camera, or the framing
/// camera.
pub(super) fn choose_camera(
    model: &Model,
    label: &str,
    options: &ModelOptions,
    (centre, radius): (DVec3, f64),
    (notes, warnings): (&mut Vec<String>, &mut Vec<String>),
) -> Result<View, SceneError> {
    let error = |path: Option<String>, problem: String, expected: String| SceneError::Model {
        at: Location::file(label),
        path,
        problem,
        expected,
    };
    let perspective: Vec<String> = model
        .camera_order
        .iter()
        .filter(|&&i| matches!(model.cameras[i].projection, Projection::Perspective { .. }))
        .map(|i| i.to_string())
        .collect();
    let others = || {
        if perspective.is_empty() {
            "no --camera (the model is then framed by the default camera)".to_string()
        } else {
            format!(
                "--camera with a perspective camera the scene places ({}), or none (the first of them)",
                perspective.join(", ")
            )
        }
    };
    let index =
        match options.camera {
            Some(n) if n >= model.cameras.len() => {
                return Err(error(
                    None,
                    format!(
                        "--camera {n} asks for a camera the model does not have (it has {})",
                        model.cameras.len()
                    ),
                    others(),
                ))
            }
            Some(n) => Some(n),
            None => {
                // Orthographic cameras are passed over (and named); asking for one is an error.
                let ortho: Vec<&str> = model
                    .camera_order
                    .iter()
                    .map(|&i| &model.cameras[i])
                    .filter(|c| matches!(c.projection, Projection::Orthographic))
                    .map(|c| c.label.as_str())
                    .collect();
                if !ortho.is_empty() {
                    warnings.push(format!(
                        "{label}: orthographic cameras are not supported; not used: {}",
                        ortho.join(", ")
                    ));
                }
                model.camera_order.iter().copied().find(|&i| {
                    matches!(model.cameras[i].projection, Projection::Perspective { .. })
                })
            }
        };
    let Some(index) = index else {
        let view = framing_view(centre, radius);
        notes.push(format!(
            "the model has no usable camera: framing its bounds (centre {}, radius {}) from the front (+z) and {FRAMING_ELEVATION}° above, vertical field of view {FRAMING_FOV}°, {WIDTH}×{HEIGHT}",
            fmt_vec3(centre.as_vec3()),
            super::short(radius)
        ));
        return Ok(view);
    };
    let cam = &model.cameras[index];
    let path = Some(format!("cameras[{index}]"));
    let Some((world, node)) = &cam.placed else {
        return Err(error(
            path,
            format!("{} is not placed by any node of the scene", cam.label),
            others(),
        ));
    };
    let (yfov, aspect) = match cam.projection {
        Projection::Perspective { yfov, aspect } => (yfov, aspect),
        Projection::Orthographic => {
            return Err(error(
                path,
                format!(
                    "{} is orthographic, and only perspective cameras are supported",
                    cam.label
                ),
                others(),
            ))
        }
    };
    let fov = f64::from(yfov).to_degrees();
    if !(fov > 0.0 && fov < 180.0) {
        return Err(error(
            Some(format!("cameras[{index}].perspective.yfov")),
            format!(
                "{} has a vertical field of view of {yfov} radians",
                cam.label
            ),
            "a field of view in (0, π) radians".into(),
        ));
    }
    let (width, height) = match aspect {
        Some(a) if a.is_finite() && a > 0.0 => {
            let w = (f64::from(HEIGHT) * f64::from(a)).round();
            if !(1.0..=f64::from(1u32 << 16)).contains(&w) {
                return Err(error(
                    Some(format!("cameras[{index}].perspective.aspectRatio")),
                    format!("{} has an aspect ratio of {a}", cam.label),
                    "an aspect ratio that gives an image 1 to 65536 pixels wide at 480 pixels high"
                        .into(),
                ));
            }
            (w as u32, HEIGHT)
        }
        Some(a) => {
            return Err(error(
                Some(format!("cameras[{index}].perspective.aspectRatio")),
                format!("{} has an aspect ratio of {a}", cam.label),
                "a finite aspect ratio > 0".into(),
            ))
        }
        None => (WIDTH, HEIGHT),
    };
    let eye = world.transform_point3(DVec3::ZERO);
    let m3 = DMat3::from_mat4(*world);
    let forward = (m3 * DVec3::NEG_Z).normalize_or_zero();
    let up = (m3 * DVec3::Y).normalize_or_zero();
    let right = forward.cross(up).normalize_or_zero();
    if !(eye.is_finite() && forward != DVec3::ZERO && right != DVec3::ZERO) {
        return Err(error(
            Some(node.clone()),
            format!(
                "its transform, which places {}, leaves the camera no view direction (it is singular or not finite)",
                cam.label
            ),
            "a camera node whose transform is an invertible rotation and translation".into(),
        ));
    }
    let distance = (centre - eye).length();
    let distance = if distance > 0.0 { distance } else { radius };
    notes.push(format!(
        "camera: {} on {node} at {}, vertical field of view {:.4}°, {width}×{height}{}",
        cam.label,
        fmt_vec3(eye.as_vec3()),
        fov,
        if model.cameras.len() > 1 {
            format!(
                " (the model has {} cameras; --camera N picks another)",
                model.cameras.len()
            )
        } else {
            String::new()
        }
    ));
    Ok(View {
        eye,
        look_at: eye + forward * distance,
        up,
        right,
        upward: right.cross(forward),
        fov_y_degrees: fov as f32,
        width,
        height,
    })
}

/// The framing camera: looking at the bounds' centre from the front (+z, glTF's front) and
/// `FRAMING_ELEVATION` degrees above, at the distance where the bounding sphere fits the image's
/// narrower field of view (the vertical one at 4:3), with 10% to spare.
fn framing_view(centre: DVec3, radius: f64) -> View {
    let half = (FRAMING_FOV * 0.5).to_radians();
    let distance = 1.1 * radius / half.sin();
    let elevation = FRAMING_ELEVATION.to_radians();
    let back = DVec3::new(0.0, elevation.sin(), elevation.cos());
    let forward = -back;
    let right = forward.cross(DVec3::Y).normalize();
    View {
        eye: centre + back * distance,
        look_at: centre,
        up: DVec3::Y,
        right,
        upward: right.cross(forward),
        fov_y_degrees: FRAMING_FOV as f32,
        width: WIDTH,
        height: HEIGHT,
    }
}

/// The light used when the model has none: up and to the right of the camera by the
/// bounding sphere's radius, with the intensity under which a white surface facing it at
/// the model's centre shades to 1 (`π·d²` for glTF, whose diffuse term is ρ/π, and `d²`
/// for OBJ, whose k_d·O_d is Kd).
pub(super) fn default_light(
    view: &View,
    (centre, radius): (DVec3, f64),
    convention: Convention,
) -> ModelLight {
    let position = view.eye + (view.right + view.upward) * radius;
    let d2 = (position - centre).length_squared();
    let scale = match convention {
        Convention::Gltf => std::f64::consts::PI,
        Convention::Obj => 1.0,
    };
    ModelLight {
        name: "default".into(),
        kind: crate::scene::LightKind::Point,
        position,
        intensity: Vec3::splat((scale * d2) as f32),
        range: None,
    }
}
