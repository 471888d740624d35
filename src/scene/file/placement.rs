//! A `[[meshes]]` entry's transform applied to one OBJ model, and what it did to it. Huge
//! factors do not fail loudly in f32: a scale of 1e38 keeps every vertex finite but makes
//! every edge's cross product infinite, and a translation of 1e38 moves a small mesh where
//! neighbouring f32 values are 1e31 apart, so that it collapses flat. Either way the
//! triangles would only be counted as "degenerate", so the transform is named instead: an
//! overflow or a whole collapse is an error at the key that caused it, and triangles that
//! only some rounding made degenerate are counted in the warning with the transform named.

use super::super::error::SceneError;
use super::super::obj::{self, ObjModel};
use super::super::transform::Transform;
use super::super::validate::fmt_vec3;
use super::spans::Spans;
use glam::{DVec3, Vec3};
use std::ops::Range;

/// Where each part of a transform table is written, when it is.
#[derive(Clone, Debug, Default)]
pub(super) struct PartSpans {
    pub translate: Option<Range<usize>>,
    pub rotate: Option<Range<usize>>,
    pub scale: Option<Range<usize>>,
}

/// The transform of one `[[meshes]]` entry, as the file wrote it.
pub(super) struct Placement<'a> {
    /// `meshes[i]`.
    pub key: &'a str,
    pub transform: &'a Transform,
    /// The scene's recentring shift, taken off every position.
    pub shift: DVec3,
    /// Where the `transform` table is (or the entry, without one).
    pub span: &'a Range<usize>,
    pub parts: &'a PartSpans,
}

/// What placing a model dropped.
pub(super) struct Dropped {
    /// Degenerate triangles dropped, for whatever reason.
    pub total: usize,
    /// Of those, the ones that were not degenerate in the file: the transform's rounding
    /// made them so.
    pub by_transform: usize,
}

/// The largest finite f32, for messages.
const F32_MAX: &str = "3.4e38";

impl Placement<'_> {
    /// The error for the transform part `part` (`scale`, `rotate`, `translate`) of the model
    /// in `label`; `why` completes "expected a {part} ...".
    fn error(&self, spans: &Spans<'_>, part: &str, value: Vec3, why: String) -> SceneError {
        let span = match part {
            "scale" => &self.parts.scale,
            "rotate" => &self.parts.rotate,
            _ => &self.parts.translate,
        };
        spans.invalid(
            span.as_ref().unwrap_or(self.span),
            format!("{}.transform.{part}", self.key),
            fmt_vec3(value),
            why,
        )
    }

    /// Applies the transform to `model` (positions, normals, winding), refuses it when it
    /// overflowed or flattened the model, and drops the degenerate triangles.
    pub(super) fn apply(
        &self,
        spans: &Spans<'_>,
        label: &str,
        model: &mut ObjModel,
    ) -> Result<Dropped, SceneError> {
        let t = self.transform;
        if t.is_identity() && self.shift == DVec3::ZERO {
            let total = obj::drop_degenerate(&model.positions, &mut model.triangles);
            return Ok(Dropped {
                total,
                by_transform: 0,
            });
        }
        let kept_before: Vec<bool> = model
            .triangles
            .iter()
            .map(|&tri| obj::kept(&model.positions, tri))
            .collect();
        let linear = t.linear();
        // The model's extent without the translation, to tell a collapse by translation.
        let extent = extent(model.positions.iter().map(|&p| linear * p));
        let original = model.positions.clone();
        t.apply(
            self.shift,
            &mut model.positions,
            model.normals.as_deref_mut(),
            &mut model.triangles,
        );
        if let Some(i) = model.positions.iter().position(|p| !p.is_finite()) {
            return Err(self.vertex_overflow(spans, label, original[i], model.positions[i]));
        }
        self.check_edges(spans, label, model, &kept_before)?;
        self.check_collapse(spans, label, extent, extent_of(&model.positions))?;
        let by_transform = model
            .triangles
            .iter()
            .zip(&kept_before)
            .filter(|&(&tri, &was)| was && !obj::kept(&model.positions, tri))
            .count();
        let total = obj::drop_degenerate(&model.positions, &mut model.triangles);
        Ok(Dropped {
            total,
            by_transform,
        })
    }

    /// A vertex that became infinite: blamed on the scale, on the rotation of the scaled
    /// vertex, or on the translation, whichever step first left the f32 range.
    fn vertex_overflow(&self, spans: &Spans<'_>, label: &str, from: Vec3, to: Vec3) -> SceneError {
        let t = self.transform;
        let scaled = from * t.scale;
        let rotated = (t.linear() * from).is_finite();
        let (part, noun, value) = if !scaled.is_finite() {
            ("scale", "a scale", t.scale)
        } else if !rotated {
            (
                "rotate",
                "a rotation (of the scaled vertices)",
                t.rotate_degrees,
            )
        } else {
            ("translate", "a translation", t.translate.as_vec3())
        };
        self.error(
            spans,
            part,
            value,
            format!(
                "{noun} under which the vertices of '{label}' stay finite: the transform overflows f32 (beyond ±{F32_MAX}), taking the vertex {} to {}",
                fmt_vec3(from),
                fmt_vec3(to)
            ),
        )
    }

    /// Triangles that were fine in the file but whose edges or area overflow f32 after the
    /// transform (what every backend computes first): only the scale can do that.
    fn check_edges(
        &self,
        spans: &Spans<'_>,
        label: &str,
        model: &ObjModel,
        kept_before: &[bool],
    ) -> Result<(), SceneError> {
        let p = &model.positions;
        let overflowing = model
            .triangles
            .iter()
            .zip(kept_before)
            .position(|(&[a, b, c], &was)| {
                let (Some(&pa), Some(&pb), Some(&pc)) =
                    (p.get(a as usize), p.get(b as usize), p.get(c as usize))
                else {
                    return false;
                };
                was && !(pb - pa).cross(pc - pa).is_finite()
            });
        let Some(i) = overflowing else { return Ok(()) };
        let part = if self.parts.scale.is_some() || self.parts.rotate.is_none() {
            ("scale", "a scale", self.transform.scale)
        } else {
            ("rotate", "a rotation", self.transform.rotate_degrees)
        };
        Err(self.error(
            spans,
            part.0,
            part.2,
            format!(
                "{} under which the triangles of '{label}' stay within f32: the transform overflows the edges of triangle {} of object '{}' (their cross product, from which normals and hits are computed, passes ±{F32_MAX})",
                part.1,
                i + 1,
                super::super::excerpt::excerpt(&model.name)
            ),
        ))
    }

    /// A translation that moved the model where f32 values are further apart than the
    /// model is wide, so that it collapses flat along an axis.
    fn check_collapse(
        &self,
        spans: &Spans<'_>,
        label: &str,
        before: Option<(Vec3, Vec3)>,
        after: Option<(Vec3, Vec3)>,
    ) -> Result<(), SceneError> {
        let (Some((lo0, hi0)), Some((lo1, hi1))) = (before, after) else {
            return Ok(());
        };
        let (w0, w1) = (hi0 - lo0, hi1 - lo1);
        for axis in 0..3 {
            if w0[axis] > 0.0 && w1[axis] == 0.0 {
                let at = lo1[axis];
                let spacing = next_up(at.abs()) - at.abs();
                return Err(self.error(
                    spans,
                    "translate",
                    self.transform.translate.as_vec3(),
                    format!(
                        "a translation at which '{label}' keeps its shape in f32: it moves the mesh, {} across in {}, to {} = {}, where neighbouring f32 values are {} apart, so it collapses flat",
                        short(w0[axis]),
                        ["x", "y", "z"][axis],
                        ["x", "y", "z"][axis],
                        short(at),
                        short(spacing)
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// A number for a message: plain in the usual range, in exponent form outside it (f32's
/// `Display` writes 1e38 with 39 digits).
fn short(x: f32) -> String {
    if x == 0.0 || (1e-4..1e7).contains(&x.abs()) {
        x.to_string()
    } else {
        format!("{x:e}")
    }
}

/// The next f32 above a finite `x >= 0`.
fn next_up(x: f32) -> f32 {
    f32::from_bits(x.to_bits() + 1)
}

/// Bounds of some points, `None` for none.
fn extent(mut points: impl Iterator<Item = Vec3>) -> Option<(Vec3, Vec3)> {
    let first = points.next()?;
    Some(points.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p))))
}

fn extent_of(points: &[Vec3]) -> Option<(Vec3, Vec3)> {
    extent(points.iter().copied())
}
