//! A mesh's placement in the scene: scale, then rotate about X, Y and Z (degrees, fixed
//! axes, in that order), then translate. Normals go through the inverse transpose, and a
//! mirroring transform (negative determinant) flips the winding so that faces keep pointing
//! the same way relative to their normals.
//!
//! Positions are placed in f64 and rounded to f32 once, after the scene's recentring shift
//! is taken off (see `recentre`): a mesh translated to 1e5 is then as precise as one at the
//! origin, instead of being rounded to the f32 spacing at 1e5 (0.008) first.

use glam::{DMat3, DVec3, Mat3, Vec3};

/// Scale, rotation (Euler degrees about the fixed X, Y, Z axes, applied in that order) and
/// translation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Added last, in f64 as the file wrote it.
    pub translate: DVec3,
    /// Degrees about X, then Y, then Z.
    pub rotate_degrees: Vec3,
    /// Per-axis scale, applied first; each component non-zero (negative mirrors).
    pub scale: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Transform {
    /// Leaves everything where it is.
    pub const IDENTITY: Self = Self {
        translate: DVec3::ZERO,
        rotate_degrees: Vec3::ZERO,
        scale: Vec3::ONE,
    };

    /// Whether this is the identity (so that loading can skip the arithmetic).
    pub fn is_identity(&self) -> bool {
        *self == Self::IDENTITY
    }

    /// The linear part `R · S`.
    pub fn linear(&self) -> Mat3 {
        let r = self.rotate_degrees * (std::f32::consts::PI / 180.0);
        Mat3::from_rotation_z(r.z)
            * Mat3::from_rotation_y(r.y)
            * Mat3::from_rotation_x(r.x)
            * Mat3::from_diagonal(self.scale)
    }

    /// [`linear`](Self::linear) in f64.
    pub fn linear_f64(&self) -> DMat3 {
        let r = self
            .rotate_degrees
            .as_dvec3()
            .to_array()
            .map(f64::to_radians);
        DMat3::from_rotation_z(r[2])
            * DMat3::from_rotation_y(r[1])
            * DMat3::from_rotation_x(r[0])
            * DMat3::from_diagonal(self.scale.as_dvec3())
    }

    /// Where the transform takes `p`, less `shift`, in f64.
    #[inline]
    pub fn place(&self, linear: &DMat3, p: Vec3, shift: DVec3) -> DVec3 {
        *linear * p.as_dvec3() + (self.translate - shift)
    }

    /// Whether the transform mirrors (an odd number of negative scale factors), which turns
    /// counter-clockwise triangles clockwise.
    pub fn mirrors(&self) -> bool {
        self.scale.x * self.scale.y * self.scale.z < 0.0
    }

    /// Applies the transform in place and takes `shift` off the positions (the scene's
    /// recentring): positions (in f64, rounded once), normals (inverse transpose,
    /// renormalized) and, for a mirroring transform, the triangle winding.
    pub fn apply(
        &self,
        shift: DVec3,
        positions: &mut [Vec3],
        normals: Option<&mut [Vec3]>,
        triangles: &mut [[u32; 3]],
    ) {
        if self.is_identity() {
            if shift != DVec3::ZERO {
                for p in positions.iter_mut() {
                    *p = (p.as_dvec3() - shift).as_vec3();
                }
            }
            return;
        }
        let linear = self.linear_f64();
        for p in positions.iter_mut() {
            *p = self.place(&linear, *p, shift).as_vec3();
        }
        if let Some(normals) = normals {
            let linear = self.linear();
            // R·S⁻¹ is the inverse transpose of R·S for a rotation R and a diagonal S.
            let normal_matrix = linear.inverse().transpose();
            for n in normals.iter_mut() {
                *n = (normal_matrix * *n).normalize_or_zero();
            }
        }
        if self.mirrors() {
            for t in triangles.iter_mut() {
                t.swap(1, 2);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn order_is_scale_rotate_translate() {
        let t = Transform {
            translate: DVec3::new(10.0, 0.0, 0.0),
            rotate_degrees: Vec3::new(0.0, 0.0, 90.0),
            scale: Vec3::new(2.0, 1.0, 1.0),
        };
        let mut p = [Vec3::X];
        t.apply(DVec3::ZERO, &mut p, None, &mut []);
        // (1,0,0) → scale (2,0,0) → rotate 90° about Z (0,2,0) → translate (10,2,0).
        assert!(
            (p[0] - Vec3::new(10.0, 2.0, 0.0)).length() < 1e-5,
            "{:?}",
            p[0]
        );
    }

    #[test]
    fn normals_use_the_inverse_transpose_and_mirrors_flip_winding() {
        // A plane x + y = 0 has normal (1,1,0)/√2; squash x by 2: points (1,-1) → (2,-1), the
        // plane becomes x/2 + y = 0 with normal ∝ (1, 2, 0).
        let t = Transform {
            scale: Vec3::new(2.0, 1.0, 1.0),
            ..Transform::IDENTITY
        };
        let mut n = [Vec3::new(1.0, 1.0, 0.0).normalize()];
        t.apply(DVec3::ZERO, &mut [], Some(&mut n), &mut []);
        assert!((n[0] - Vec3::new(1.0, 2.0, 0.0).normalize()).length() < 1e-5);

        let m = Transform {
            scale: Vec3::new(-1.0, 1.0, 1.0),
            ..Transform::IDENTITY
        };
        let mut tris = [[0, 1, 2]];
        m.apply(DVec3::ZERO, &mut [], None, &mut tris);
        assert_eq!(tris, [[0, 2, 1]]);
    }
}
