//! The camera of a scene file where it is rendered: the file states it in f64, the
//! renderer holds it in f32 after the scene has been placed (and recentred, when it lies far
//! from the origin). A camera far from any origin the scene can be moved to may lose its view
//! direction there, or turn: both are said at the camera's own keys.

use super::super::camera::Camera;
use super::super::error::SceneError;
use super::super::validate::{self, fmt_dvec3};
use super::spans::Spans;
use glam::DVec3;

/// An angle between the file's view direction and the rendered one above which the view
/// is said to turn: about a pixel of a 1000-pixel-wide image with a 60° field of view.
const TURN_WARNING_RADIANS: f64 = 1e-3;

/// Checks the camera as it is rendered (`placed`, in f32, the scene moved by `origin`)
/// against the file's `position` and `look_at` (exact): refused at its key when rounding left it without a usable view
/// direction, with a warning when rounding turned the direction by more than
/// [`TURN_WARNING_RADIANS`].
pub(super) fn check_placed(
    spans: &Spans<'_>,
    (position, look_at): (DVec3, DVec3),
    placed: &Camera,
    origin: DVec3,
    label: &str,
    warnings: &mut Vec<String>,
) -> Result<(), SceneError> {
    let exact = look_at - position;
    let rendered = (placed.look_at - placed.position).as_dvec3();
    let where_rendered = if origin == DVec3::ZERO {
        "where the scene is rendered (it spans too much to be moved next to the origin)".into()
    } else {
        format!(
            "where the scene is rendered, with its origin moved to {}",
            fmt_dvec3(origin)
        )
    };
    let remedy = format!(
        "camera.position {} and camera.look_at are {:.2e} apart in the file, within a few of f32's steps {where_rendered}; put the look-at point farther away",
        fmt_dvec3(position),
        exact.length()
    );
    if let Err(mut issue) = validate::camera_facing(placed, rendered.as_vec3()) {
        // Quote what the file wrote, not its rounding.
        match issue.key.as_str() {
            "camera.look_at" => issue.value = fmt_dvec3(look_at),
            "camera.position" => issue.value = fmt_dvec3(position),
            _ => {}
        }
        issue.expected = format!("{}, after rounding to f32: {remedy}", issue.expected);
        return Err(spans.issue(issue));
    }
    let turn = rendered.angle_between(exact);
    if turn > TURN_WARNING_RADIANS {
        warnings.push(format!(
            "{label}: camera.look_at: the view direction turns by {:.3}° when rounded to f32: {remedy}",
            turn.to_degrees()
        ));
    }
    Ok(())
}
