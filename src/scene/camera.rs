//! The pinhole camera: position, look-at, up, vertical field of view, image size.

use crate::ray::{Ray, RayPacket, LANES};
use glam::Vec3;

/// A pinhole camera as the scene file describes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Eye position.
    pub position: Vec3,
    /// The point at the image centre.
    pub look_at: Vec3,
    /// Roughly up; need not be perpendicular to the view direction, must not be parallel.
    pub up: Vec3,
    /// Vertical field of view in degrees, in (0, 180).
    pub fov_y_degrees: f32,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
}

/// The camera's precomputed orthonormal frame, for generating rays quickly.
///
/// Directions are `forward + (x − w/2)·dx + (y − h/2)·dy`, offsets from the image centre:
/// the centre ray is exactly `forward` and every offset is computed without cancellation.
/// (The textbook `corner + x·dx` cancels near the centre once `tan(fov/2)` is large: at
/// 179.9999° the centre ray was 2.5° off; tests/stability/camera.rs.)
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraFrame {
    origin: Vec3,
    /// The unit view direction, through the image centre.
    forward: Vec3,
    /// Step in direction per pixel to the right.
    dx: Vec3,
    /// Step in direction per pixel downwards.
    dy: Vec3,
    /// The image centre in pixels, `(w/2, h/2)`.
    centre_x: f32,
    /// See `centre_x`.
    centre_y: f32,
}

impl Camera {
    /// The orthonormal frame; `None` if the camera is degenerate (look-at at the eye, up
    /// parallel to the view direction, a field of view outside (0, 180) or so small that
    /// `tan(fov/2)` is 0 in f32, an empty image, or non-finite values).
    pub fn frame(&self) -> Option<CameraFrame> {
        let forward = (self.look_at - self.position).try_normalize()?;
        let right = forward.cross(self.up).try_normalize()?;
        let up = right.cross(forward);
        let fov = self.fov_y_degrees;
        if !(fov > 0.0 && fov < 180.0) {
            return None;
        }
        // In f64, where the half angle of a field of view just below 180° stays below π/2.
        let half_h = ((fov as f64).to_radians() * 0.5).tan() as f32;
        if !(half_h.is_finite() && half_h > 0.0) || self.width == 0 || self.height == 0 {
            return None;
        }
        // Per-pixel steps: 2 tan(fov/2) / h in both directions (square pixels).
        let step = 2.0 * half_h / self.height as f32;
        Some(CameraFrame {
            origin: self.position,
            forward,
            dx: right * step,
            dy: -up * step,
            centre_x: self.width as f32 * 0.5,
            centre_y: self.height as f32 * 0.5,
        })
    }
}

impl CameraFrame {
    /// The ray through image position `(x, y)` in pixels from the top-left corner
    /// (pixel `(i, j)` covers `[i, i+1) × [j, j+1)`). The direction is unit length, so `t`
    /// is a distance.
    #[inline]
    pub fn ray(&self, x: f32, y: f32) -> Ray {
        Ray::new(self.origin, self.ray_unnormalized(x, y).dir.normalize())
    }

    /// As [`ray`](Self::ray) but without normalising the direction (`t` is then not a
    /// distance): cheaper, for renderers that normalise only at hits.
    #[inline]
    pub fn ray_unnormalized(&self, x: f32, y: f32) -> Ray {
        // `x − w/2` is exactly 0 at the centre and off by at most an ulp of w elsewhere.
        let d = self.forward + self.dx * (x - self.centre_x) + self.dy * (y - self.centre_y);
        Ray::new(self.origin, d)
    }

    /// [`ray_unnormalized`](Self::ray_unnormalized) at 16 film positions at once, written
    /// straight into a ray packet (the same rays, bit for bit, in lanes).
    #[inline(always)]
    pub fn packet_unnormalized(&self, x: &[f32; LANES], y: &[f32; LANES], out: &mut RayPacket) {
        for i in 0..LANES {
            let (a, b) = (x[i] - self.centre_x, y[i] - self.centre_y);
            out.org_x[i] = self.origin.x;
            out.org_y[i] = self.origin.y;
            out.org_z[i] = self.origin.z;
            out.tmin[i] = 0.0;
            out.dir_x[i] = self.forward.x + self.dx.x * a + self.dy.x * b;
            out.dir_y[i] = self.forward.y + self.dx.y * a + self.dy.y * b;
            out.dir_z[i] = self.forward.z + self.dx.z * a + self.dy.z * b;
            out.tmax[i] = f32::INFINITY;
        }
    }

    /// The eye position.
    pub fn origin(&self) -> Vec3 {
        self.origin
    }

    /// Where `p` appears in the image, in pixels from the top-left corner (the inverse of
    /// [`ray`](Self::ray)), or `None` when it lies at or behind the eye's plane. Exact up to
    /// rounding.
    #[inline]
    pub fn project(&self, p: Vec3) -> Option<(f32, f32)> {
        let v = p - self.origin;
        let z = v.dot(self.forward);
        // Near or behind the eye's plane (or NaN): the projection is unbounded.
        if z.is_nan() || z <= 1e-6 * v.length() {
            return None;
        }
        let x = self.centre_x + v.dot(self.dx) / (self.dx.length_squared() * z);
        let y = self.centre_y + v.dot(self.dy) / (self.dy.length_squared() * z);
        (x.is_finite() && y.is_finite()).then_some((x, y))
    }

    /// The rectangle `(x0, y0, x1, y1)` in pixels that contains the image of the box
    /// `[lo, hi]`, or `None` when some corner lies at or behind the eye's plane (then the
    /// box may cover any pixel). A camera ray through a pixel outside the rectangle cannot
    /// hit anything inside the box. The rectangle is exact up to rounding; callers add a
    /// margin.
    pub fn project_box(&self, lo: Vec3, hi: Vec3) -> Option<(f32, f32, f32, f32)> {
        let mut r = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
        for k in 0..8 {
            let c = Vec3::new(
                if k & 1 == 0 { lo.x } else { hi.x },
                if k & 2 == 0 { lo.y } else { hi.y },
                if k & 4 == 0 { lo.z } else { hi.z },
            );
            let (x, y) = self.project(c)?;
            r = (r.0.min(x), r.1.min(y), r.2.max(x), r.3.max(y));
        }
        Some(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam(w: u32, h: u32, fov: f32) -> Camera {
        Camera {
            position: Vec3::new(0.0, 0.0, 5.0),
            look_at: Vec3::ZERO,
            up: Vec3::Y,
            fov_y_degrees: fov,
            width: w,
            height: h,
        }
    }

    #[test]
    fn centre_ray_looks_at_target_and_edges_span_the_fov() {
        let f = cam(200, 100, 90.0).frame().unwrap();
        let c = f.ray(100.0, 50.0);
        assert!((c.dir - Vec3::new(0.0, 0.0, -1.0)).length() < 1e-6);
        // Top edge centre is 45° up; right edge centre is atan(2) to the right (aspect 2).
        let top = f.ray(100.0, 0.0).dir;
        assert!((top.y.atan2(-top.z).to_degrees() - 45.0).abs() < 1e-4);
        let right = f.ray(200.0, 50.0).dir;
        assert!((right.x.atan2(-right.z) - 2f32.atan()).abs() < 1e-5);
    }

    #[test]
    fn projected_boxes_contain_the_pixels_whose_rays_hit_them() {
        let f = cam(64, 48, 50.0).frame().unwrap();
        let (lo, hi) = (Vec3::new(-1.0, -0.5, -1.0), Vec3::new(0.5, 1.0, 0.2));
        let (x0, y0, x1, y1) = f.project_box(lo, hi).unwrap();
        for y in 0..48 {
            for x in 0..64 {
                let r = f.ray(x as f32 + 0.5, y as f32 + 0.5);
                // Slab test of the ray against the box.
                let inv = r.dir.recip();
                let (t1, t2) = ((lo - r.origin) * inv, (hi - r.origin) * inv);
                let hits = t1.min(t2).max_element() <= t1.max(t2).min_element();
                let inside =
                    (x0..=x1).contains(&(x as f32 + 0.5)) && (y0..=y1).contains(&(y as f32 + 0.5));
                assert!(
                    !hits || inside,
                    "pixel ({x},{y}) hits the box outside {x0},{y0}..{x1},{y1}"
                );
            }
        }
        // A box around the eye has no bound.
        assert!(f
            .project_box(Vec3::splat(-10.0), Vec3::splat(10.0))
            .is_none());
    }

    #[test]
    fn degenerate_cameras_have_no_frame() {
        let mut c = cam(10, 10, 45.0);
        c.up = Vec3::new(0.0, 0.0, 1.0);
        assert!(c.frame().is_none());
        let mut c = cam(10, 10, 45.0);
        c.look_at = c.position;
        assert!(c.frame().is_none());
        assert!(cam(0, 10, 45.0).frame().is_none());
        assert!(cam(10, 10, 180.0).frame().is_none());
    }
}
