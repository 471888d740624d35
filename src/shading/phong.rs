//! The lecture's local illumination model, per RGB channel, for one light:
//!
//! `f_att · I_p · [k_d O_d (N·L) + k_s O_s (R·V)^n]`, with `R = 2N(N·L) − L`, or `(N·H)^n`
//! with `H = (L+V)/|L+V|` for Blinn-Phong, plus the ambient term `I_a k_a O_d` once per hit.
//! Written once as a macro and instantiated in single ([`single`]) and double ([`double`])
//! precision.

use super::power::lobe_power_lanes;
use crate::lanes::{F32s, Mask, Vec3s};
use crate::scene::{Material, ShadingModel};
use glam::Vec3;

/// Which terms of the local model to evaluate: the integrator switches off what the scene
/// cannot produce.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Terms {
    /// Evaluate `k_d O_d (N·L)`.
    pub diffuse: bool,
    /// Evaluate `k_s O_s (lobe)^n`.
    pub specular: bool,
}

/// The Phong terms in one precision; instantiated for f32 ([`single`]) and f64 ([`double`]).
macro_rules! phong_terms {
    ($module:ident, $V:ty, $F:ty, $pow:path, $doc:literal) => {
        #[doc = $doc]
        pub mod $module {
            use super::Terms;
            use crate::scene::{Material, ShadingModel};

            /// The specular lobe value `(R·V)^n` (Phong) or `(N·H)^n` (Blinn), clamped to
            /// non-negative bases so that fractional exponents never take the power of a
            /// negative number.
            ///
            /// All vectors are unit length; `l` points to the light and `v` to the viewer.
            #[inline]
            pub fn specular_lobe(
                model: ShadingModel,
                n: $V,
                l: $V,
                v: $V,
                n_dot_l: $F,
                shininess: $F,
            ) -> $F {
                let base = match model {
                    ShadingModel::Phong => {
                        let r = n * (2.0 * n_dot_l) - l;
                        r.dot(v)
                    }
                    ShadingModel::Blinn => n.dot((l + v).normalize_or_zero()),
                };
                $pow(base.clamp(0.0, 1.0), shininess)
            }

            /// The bracket `k_d O_d (N·L) + k_s O_s (lobe)^n` of one light, per channel,
            /// before `f_att · I_p`. `n_dot_l` must be positive (the caller rejects lights
            /// below the surface).
            #[inline]
            pub fn local_brdf_term(
                m: &Material,
                model: ShadingModel,
                terms: Terms,
                n: $V,
                l: $V,
                v: $V,
                n_dot_l: $F,
            ) -> $V {
                let mut c = <$V>::ZERO;
                if terms.diffuse && m.kd > 0.0 {
                    c += <$V>::new(
                        m.diffuse_color.x as $F,
                        m.diffuse_color.y as $F,
                        m.diffuse_color.z as $F,
                    ) * (m.kd as $F * n_dot_l);
                }
                if terms.specular && m.ks > 0.0 {
                    let lobe = specular_lobe(model, n, l, v, n_dot_l, m.shininess as $F);
                    c += <$V>::new(
                        m.specular_color.x as $F,
                        m.specular_color.y as $F,
                        m.specular_color.z as $F,
                    ) * (m.ks as $F * lobe);
                }
                c
            }
        }
    };
}

phong_terms!(
    single,
    glam::Vec3,
    f32,
    crate::shading::power::lobe_power,
    "The Phong terms in single precision; the lobe's power is `shading::power`'s, which the \
     lanes share."
);
phong_terms!(
    double,
    glam::DVec3,
    f64,
    f64::powf,
    "The Phong terms in double precision."
);

/// The material terms [`local_brdf_term_lanes`] needs, one lane per shading point.
#[derive(Clone, Copy)]
pub(crate) struct MaterialLanes {
    /// `k_d`.
    pub(crate) kd: F32s,
    /// `k_s`.
    pub(crate) ks: F32s,
    /// The exponent `n`.
    pub(crate) shininess: F32s,
    /// `O_d`.
    pub(crate) diffuse_color: Vec3s,
    /// `O_s`.
    pub(crate) specular_color: Vec3s,
}

impl MaterialLanes {
    /// `m` in every lane.
    #[inline(always)]
    pub(crate) fn splat(m: &Material) -> Self {
        Self {
            kd: F32s::splat(m.kd),
            ks: F32s::splat(m.ks),
            shininess: F32s::splat(m.shininess),
            diffuse_color: Vec3s::splat(m.diffuse_color),
            specular_color: Vec3s::splat(m.specular_color),
        }
    }

    /// The materials `m(i)` of lanes `0..n` (later lanes get zeros).
    #[inline(always)]
    pub(crate) fn gather<'m>(n: usize, m: impl Fn(usize) -> &'m Material) -> Self {
        let mut out = Self {
            kd: F32s::splat(0.0),
            ks: F32s::splat(0.0),
            shininess: F32s::splat(0.0),
            diffuse_color: Vec3s::splat(Vec3::ZERO),
            specular_color: Vec3s::splat(Vec3::ZERO),
        };
        for i in 0..n {
            let m = m(i);
            out.kd.0[i] = m.kd;
            out.ks.0[i] = m.ks;
            out.shininess.0[i] = m.shininess;
            out.diffuse_color.set(i, m.diffuse_color);
            out.specular_color.set(i, m.specular_color);
        }
        out
    }
}

/// [`single::local_brdf_term`] in 16 lanes, bit for bit; lanes outside `live` are not
/// evaluated where that costs (the specular power) and give unspecified values.
#[inline(always)]
pub(crate) fn local_brdf_term_lanes(
    m: &MaterialLanes,
    model: ShadingModel,
    terms: Terms,
    live: Mask,
    (n, l, v): (Vec3s, Vec3s, Vec3s),
    n_dot_l: F32s,
) -> Vec3s {
    let zero = Vec3s::splat(Vec3::ZERO);
    let mut c = zero;
    if terms.diffuse {
        let on = m.kd.test(|k| k > 0.0);
        c = Vec3s::select(on, c + m.diffuse_color * (m.kd * n_dot_l), c);
    }
    if terms.specular {
        let on = m.ks.test(|k| k > 0.0) & live;
        if on.any() {
            let base = match model {
                ShadingModel::Phong => {
                    let r = n * (2.0 * n_dot_l) - l;
                    r.dot(v)
                }
                ShadingModel::Blinn => n.dot((l + v).normalize_or_zero()),
            };
            // Every lane's power in vector instructions; the sum it is added to is never -0
            // (it starts at +0 and only non-negative terms are added), so a zero lobe leaves
            // the sum's bits whatever its sign.
            let lobe = lobe_power_lanes(base.map(|b| b.clamp(0.0, 1.0)), m.shininess, on);
            c = Vec3s::select(on, c + m.specular_color * (m.ks * lobe), c);
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::single::specular_lobe;
    use super::{local_brdf_term_lanes, single, MaterialLanes, Terms};
    use crate::lanes::{F32s, Mask, Vec3s};
    use crate::ray::LANES;
    use crate::scene::{Material, ShadingModel};
    use glam::Vec3;

    /// The lanes give the scalar bracket bit for bit, above all at bases at or below zero
    /// (exactly -0 included, whose library power would be -0 for an odd integer exponent),
    /// and at a NaN base: with and without a diffuse term (without one the sum is +0 before
    /// the lobe is added), for exponents 0, 0.5, 1, 3 and 40, in both models.
    #[test]
    fn lanes_match_the_scalar_bracket_at_zero_negative_and_nan_bases() {
        let y = Vec3::Y;
        // (n, l, v): with n = l = Y the Phong mirror direction R is Y, so R·V is v.y, and
        // v = (-1, -0, -0) makes it exactly -0 (every product of the dot is -0).
        let cases = [
            (y, y, Vec3::new(-1.0, -0.0, -0.0)),
            (y, y, Vec3::X),
            (y, y, Vec3::new(0.6, -0.8, 0.0)),
            (y, y, Vec3::new(0.0, 0.6, 0.8)),
            (y, Vec3::new(0.6, 0.8, 0.0), Vec3::new(0.6, 0.8, 0.0)),
            (y, Vec3::new(0.6, 0.8, 0.0), Vec3::new(-0.6, 0.8, 0.0)),
            (y, Vec3::new(0.0, 0.6, 0.8), Vec3::new(0.0, -1.0, 0.0)),
            (y, y, Vec3::new(f32::NAN, 0.0, 0.0)),
        ];
        for model in [ShadingModel::Phong, ShadingModel::Blinn] {
            for kd in [0.0, 0.5] {
                for shininess in [0.0, 0.5, 1.0, 3.0, 40.0] {
                    let m = Material {
                        kd,
                        ks: 0.3,
                        shininess,
                        specular_color: Vec3::new(1.0, 0.5, 0.25),
                        ..Material::default()
                    };
                    let terms = Terms {
                        diffuse: true,
                        specular: true,
                    };
                    let zero = Vec3s::splat(Vec3::ZERO);
                    let (mut n, mut l, mut v) = (zero, zero, zero);
                    let mut n_dot_l = F32s::splat(0.0);
                    for i in 0..LANES {
                        let (cn, cl, cv) = cases[i % cases.len()];
                        n.set(i, cn);
                        l.set(i, cl);
                        v.set(i, cv);
                        n_dot_l.0[i] = cn.dot(cl);
                    }
                    let live = Mask::first(LANES);
                    let c = local_brdf_term_lanes(
                        &MaterialLanes::splat(&m),
                        model,
                        terms,
                        live,
                        (n, l, v),
                        n_dot_l,
                    );
                    for i in 0..LANES {
                        let (cn, cl, cv) = cases[i % cases.len()];
                        let want =
                            single::local_brdf_term(&m, model, terms, cn, cl, cv, n_dot_l.0[i]);
                        let got = c.get(i);
                        assert_eq!(
                            got.to_array().map(f32::to_bits),
                            want.to_array().map(f32::to_bits),
                            "{model:?} kd {kd} n {shininess} case {}: {got} against {want}",
                            i % cases.len()
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn specular_lobe_is_finite_for_extreme_exponents() {
        let (n, l) = (Vec3::Y, Vec3::new(1.0, 1.0, 0.0).normalize());
        let v_away = Vec3::new(1.0, 0.2, 0.0).normalize(); // R·V < 0
        for s in [0.0, 1e-3, 0.5, 1.0, 1e6] {
            for v in [Vec3::new(-1.0, 1.0, 0.0).normalize(), v_away] {
                for model in [ShadingModel::Phong, ShadingModel::Blinn] {
                    let x = specular_lobe(model, n, l, v, n.dot(l), s);
                    assert!(
                        x.is_finite() && (0.0..=1.0).contains(&x),
                        "{model:?} n={s}: {x}"
                    );
                }
            }
        }
        // At the mirror direction the Phong lobe is 1 up to rounding of R·V (an ulp below 1
        // raised to 1e3 is still within 1e-4 of 1).
        let v = Vec3::new(-1.0, 1.0, 0.0).normalize();
        assert!((specular_lobe(ShadingModel::Phong, n, l, v, n.dot(l), 1e3) - 1.0).abs() < 1e-4);
    }
}
