//! Moving a scene next to the origin before it is rendered in f32.
//!
//! f32 keeps 24 bits: at 1e4 neighbouring values are 1e-3 apart, at 1e5 0.008. A scene placed
//! there loses its small features to that spacing (a sphere 0.01 above a floor touches it)
//! and every error bound that grows with the coordinates grows with it. Rendering does not
//! depend on where the world's origin is, so the loader moves it: it places the meshes, the
//! camera and the lights in f64, takes the shift off, and only then rounds to f32. The scene
//! then renders with the precision of one at the origin; [`recentring_shift`] says when and
//! by how much.
//!
//! Recentring cannot help a scene that is itself huge (objects 1e5 apart): there the
//! spawned-ray offsets' own error bounds are what keep shadows right
//! (`shading::offset_distance`).

use super::Scene;
use glam::{DVec3, Vec3};

/// The shift that moves a scene whose geometry and camera lie in the box `[lo, hi]` next to
/// the origin: the world position that becomes the scene's `(0, 0, 0)`.
///
/// Per axis: zero where the box's centre is no farther from zero than the box is wide (its
/// largest side): moving it there would gain at most a bit or two, and leaving it keeps
/// those coordinates exactly as the file wrote them. A scene near the origin on every axis
/// is not moved at all. On the other axes, the box's centre rounded to a multiple of the
/// largest power of two not above half the width, so that the shift is a short number (a
/// scene translated by 1e4 is usually shifted back by exactly 1e4) and every coordinate on
/// those axes is afterwards at most 1.5 half-widths from zero. Zero for a box that is not
/// finite.
pub fn recentring_shift(lo: DVec3, hi: DVec3) -> DVec3 {
    if !(lo.is_finite() && hi.is_finite()) || lo.cmpgt(hi).any() {
        return DVec3::ZERO;
    }
    // Halves first: `lo + hi` overflows for boxes beyond about 9e307.
    let centre = lo * 0.5 + hi * 0.5;
    let width = (hi - lo).max_element();
    let far = centre.abs().cmpgt(DVec3::splat(width));
    if !far.any() {
        return DVec3::ZERO;
    }
    let half = width * 0.5;
    let shift = if half < f64::MIN_POSITIVE {
        centre
    } else {
        let step = 2f64.powi(half.log2().floor() as i32);
        (centre / step).round() * step
    };
    DVec3::select(far, shift, DVec3::ZERO)
}

/// The bounds of some points, in f64; empty until the first point.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Bounds {
    lo: DVec3,
    hi: DVec3,
}

impl Default for Bounds {
    fn default() -> Self {
        Self {
            lo: DVec3::INFINITY,
            hi: DVec3::NEG_INFINITY,
        }
    }
}

impl Bounds {
    /// Adds a point.
    #[inline]
    pub(crate) fn grow(&mut self, p: DVec3) {
        self.lo = self.lo.min(p);
        self.hi = self.hi.max(p);
    }

    /// [`recentring_shift`] of the points so far (zero for none).
    pub(crate) fn shift(&self) -> DVec3 {
        recentring_shift(self.lo, self.hi)
    }
}

/// `p − shift` in f64, rounded once.
#[inline]
pub(crate) fn shifted(p: DVec3, shift: DVec3) -> Vec3 {
    (p - shift).as_vec3()
}

impl Scene {
    /// Moves a scene built in code next to the origin, as loading does for a scene file:
    /// every mesh position, the camera's position and look-at point and every light's
    /// position, less [`recentring_shift`] of the meshes and the camera. Returns the shift
    /// (the world position of the scene's new origin); zero leaves the scene unchanged.
    ///
    /// Call it before building the intersector. Each coordinate is rounded once, from the
    /// exact f64 difference; it is exact when the coordinate and the shift are within a
    /// factor of 2 of each other (the difference of two such f32 values is an f32 value),
    /// otherwise off by at most half an ulp of the result.
    pub fn recentre(&mut self) -> DVec3 {
        let mut bounds = Bounds::default();
        for m in &self.meshes {
            for p in &m.positions {
                bounds.grow(p.as_dvec3());
            }
        }
        bounds.grow(self.camera.position.as_dvec3());
        let shift = bounds.shift();
        if shift == DVec3::ZERO {
            return shift;
        }
        let move_point = |p: &mut Vec3| *p = shifted(p.as_dvec3(), shift);
        for m in &mut self.meshes {
            m.positions.iter_mut().for_each(move_point);
        }
        move_point(&mut self.camera.position);
        move_point(&mut self.camera.look_at);
        for l in &mut self.lights {
            move_point(&mut l.position);
        }
        shift
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scenes_near_the_origin_stay_where_they_are() {
        let (lo, hi) = (DVec3::new(-1.0, 0.0, -2.0), DVec3::new(3.0, 2.0, 5.0));
        assert_eq!(recentring_shift(lo, hi), DVec3::ZERO);
        // Centred at 7 in x but 7 wide: still near.
        let (lo, hi) = (DVec3::new(3.5, 0.0, 0.0), DVec3::new(10.5, 1.0, 1.0));
        assert_eq!(recentring_shift(lo, hi), DVec3::ZERO);
        assert_eq!(
            recentring_shift(DVec3::splat(f64::NAN), DVec3::ONE),
            DVec3::ZERO
        );
        assert_eq!(recentring_shift(DVec3::ONE, DVec3::ZERO), DVec3::ZERO);
    }

    #[test]
    fn far_scenes_move_by_a_short_multiple_of_their_size() {
        let o = DVec3::new(1e4, 5e3, -7.5e3);
        let (lo, hi) = (
            o + DVec3::new(-3.0, 0.0, -3.0),
            o + DVec3::new(3.0, 1.5, 4.0),
        );
        let s = recentring_shift(lo, hi);
        // Half-width 3.5: steps of 2; the centre (1e4, 5000.75, -7499.5) rounds to o.
        assert_eq!(s, DVec3::new(1e4, 5000.0, -7500.0));
        let half = (hi - lo).max_element() / 2.0;
        assert!((lo - s).abs().max((hi - s).abs()).max_element() <= 1.5 * half + 1e-9);
        // Only the far axes move: y in [0.001, 3] stays as it is.
        let lo = DVec3::new(1e4 - 3.0, 0.001, -1.0);
        let hi = DVec3::new(1e4 + 3.0, 3.0, 1.0);
        assert_eq!(recentring_shift(lo, hi), DVec3::new(1e4, 0.0, 0.0));
        // Huge but finite boxes do not overflow.
        let s = recentring_shift(DVec3::splat(1e308), DVec3::splat(1.7e308));
        assert!(s.is_finite() && s.x > 1e308, "{s}");
        // A single far point moves to the origin exactly.
        let p = DVec3::new(123456.7, 0.0, 0.0);
        assert_eq!(recentring_shift(p, p), p);
    }
}
