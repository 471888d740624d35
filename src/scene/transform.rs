//! A mesh's placement in the scene: scale, then rotate about X, Y and Z (degrees, fixed
//! axes, in that order), then translate. Normals go through the inverse transpose, and a
//! mirroring transform (negative determinant) flips the winding so that faces keep pointing
//! the same way relative to their normals.

use glam::{Mat3, Vec3};

/// Scale, rotation (Euler degrees about the fixed X, Y, Z axes, applied in that order) and
/// translation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Added last.
    pub translate: Vec3,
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
        translate: Vec3::ZERO,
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

    /// Whether the transform mirrors (an odd number of negative scale factors), which turns
    /// counter-clockwise triangles clockwise.
    pub fn mirrors(&self) -> bool {
        self.scale.x * self.scale.y * self.scale.z < 0.0
    }

    /// Applies the transform in place: positions, normals (inverse transpose, renormalized)
    /// and, for a mirroring transform, the triangle winding.
    pub fn apply(
        &self,
        positions: &mut [Vec3],
        normals: Option<&mut [Vec3]>,
        triangles: &mut [[u32; 3]],
    ) {
        if self.is_identity() {
            return;
        }
        let linear = self.linear();
        for p in positions.iter_mut() {
            *p = linear * *p + self.translate;
        }
        if let Some(normals) = normals {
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
            translate: Vec3::new(10.0, 0.0, 0.0),
            rotate_degrees: Vec3::new(0.0, 0.0, 90.0),
            scale: Vec3::new(2.0, 1.0, 1.0),
        };
        let mut p = [Vec3::X];
        t.apply(&mut p, None, &mut []);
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
        t.apply(&mut [], Some(&mut n), &mut []);
        assert!((n[0] - Vec3::new(1.0, 2.0, 0.0).normalize()).length() < 1e-5);

        let m = Transform {
            scale: Vec3::new(-1.0, 1.0, 1.0),
            ..Transform::IDENTITY
        };
        let mut tris = [[0, 1, 2]];
        m.apply(&mut [], None, &mut tris);
        assert_eq!(tris, [[0, 2, 1]]);
    }
}
