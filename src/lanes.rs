//! Thin 16-lane vector types for shading a wave: fixed arrays whose element-wise loops the
//! compiler turns into vector instructions of whatever width the enclosing function is
//! compiled for (SSE2, AVX2 or AVX-512, see `integrator::isa`).
//!
//! Every operation is the scalar IEEE operation applied per lane, in the order the scalar
//! code wrote it (no fused multiply-add, no reassociation), so a lane computes bit for bit
//! what the scalar code computed. Everything is `#[inline(always)]`: the types only exist in
//! registers of the function they are inlined into.

use crate::ray::LANES;
use glam::Vec3;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// 16 `f32` lanes.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
pub(crate) struct F32s(pub(crate) [f32; LANES]);

/// 16 lane conditions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Mask(pub(crate) [bool; LANES]);

/// 16 three-vectors, one array per coordinate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Vec3s {
    pub(crate) x: F32s,
    pub(crate) y: F32s,
    pub(crate) z: F32s,
}

/// `out[i] = f(i)` for every lane.
#[inline(always)]
fn lanes<T: Copy + Default>(f: impl Fn(usize) -> T) -> [T; LANES] {
    let mut out = [T::default(); LANES];
    for (i, o) in out.iter_mut().enumerate() {
        *o = f(i);
    }
    out
}

impl F32s {
    /// Every lane `x`.
    #[inline(always)]
    pub(crate) fn splat(x: f32) -> Self {
        Self([x; LANES])
    }

    /// `f` of every lane.
    #[inline(always)]
    pub(crate) fn map(self, f: impl Fn(f32) -> f32) -> Self {
        Self(lanes(|i| f(self.0[i])))
    }

    /// `f` of every pair of lanes.
    #[inline(always)]
    pub(crate) fn zip(self, o: Self, f: impl Fn(f32, f32) -> f32) -> Self {
        Self(lanes(|i| f(self.0[i], o.0[i])))
    }

    /// A condition per lane.
    #[inline(always)]
    pub(crate) fn test(self, f: impl Fn(f32) -> bool) -> Mask {
        Mask(lanes(|i| f(self.0[i])))
    }

    /// `f32::is_finite` per lane, as `|x| < ∞` (the same answer, NaN included): one vector
    /// comparison, where LLVM compiles `is_finite` (a test of the bits) lane by lane.
    #[inline(always)]
    pub(crate) fn is_finite(self) -> Mask {
        self.abs().test(|a| a < f32::INFINITY)
    }

    /// `x > 0 && x.is_finite()` per lane, written `0 < x ≤ f32::MAX` (the same answer, NaN
    /// included): LLVM folds `0 < x < ∞` into a floating-point class test that it compiles
    /// to scalar code lane by lane, but leaves these two vector comparisons alone.
    #[inline(always)]
    pub(crate) fn positive_finite(self) -> Mask {
        self.test(|x| (x > 0.0) & (x <= f32::MAX))
    }

    /// `f32::sqrt` per lane.
    #[inline(always)]
    pub(crate) fn sqrt(self) -> Self {
        self.map(f32::sqrt)
    }

    /// `f32::abs` per lane.
    #[inline(always)]
    pub(crate) fn abs(self) -> Self {
        self.map(f32::abs)
    }

    /// `a > b ? a : b` per lane: glam's `max_element` order (a NaN `a` gives `b`).
    #[inline(always)]
    pub(crate) fn max_gt(self, o: Self) -> Self {
        self.zip(o, |a, b| if a > b { a } else { b })
    }

    /// `a < b ? a : b` per lane: glam's `min` order.
    #[inline(always)]
    pub(crate) fn min_lt(self, o: Self) -> Self {
        self.zip(o, |a, b| if a < b { a } else { b })
    }

    /// `m ? a : b` per lane.
    #[inline(always)]
    pub(crate) fn select(m: Mask, a: Self, b: Self) -> Self {
        Self(lanes(|i| if m.0[i] { a.0[i] } else { b.0[i] }))
    }
}

macro_rules! f32s_op {
    ($Tr:ident, $f:ident, $op:tt) => {
        impl $Tr for F32s {
            type Output = F32s;
            #[inline(always)]
            fn $f(self, o: F32s) -> F32s {
                F32s(lanes(|i| self.0[i] $op o.0[i]))
            }
        }
        impl $Tr<f32> for F32s {
            type Output = F32s;
            #[inline(always)]
            fn $f(self, o: f32) -> F32s {
                F32s(lanes(|i| self.0[i] $op o))
            }
        }
        impl $Tr<F32s> for f32 {
            type Output = F32s;
            #[inline(always)]
            fn $f(self, o: F32s) -> F32s {
                F32s(lanes(|i| self $op o.0[i]))
            }
        }
    };
}
f32s_op!(Add, add, +);
f32s_op!(Sub, sub, -);
f32s_op!(Mul, mul, *);
f32s_op!(Div, div, /);

impl Neg for F32s {
    type Output = F32s;
    #[inline(always)]
    fn neg(self) -> F32s {
        self.map(|x| -x)
    }
}

impl Mask {
    /// Every lane `b`.
    #[inline(always)]
    pub(crate) fn splat(b: bool) -> Self {
        Self([b; LANES])
    }

    /// The first `n` lanes.
    #[inline(always)]
    pub(crate) fn first(n: usize) -> Self {
        Self(lanes(|i| i < n))
    }

    /// Whether any lane is set.
    #[inline(always)]
    pub(crate) fn any(self) -> bool {
        self.bits() != 0
    }

    /// Bit `i` for lane `i`.
    #[inline(always)]
    pub(crate) fn bits(self) -> u16 {
        let mut b = 0u16;
        for (i, &m) in self.0.iter().enumerate() {
            b |= (m as u16) << i;
        }
        b
    }
}

impl BitAnd for Mask {
    type Output = Mask;
    #[inline(always)]
    fn bitand(self, o: Mask) -> Mask {
        Mask(lanes(|i| self.0[i] & o.0[i]))
    }
}

impl BitOr for Mask {
    type Output = Mask;
    #[inline(always)]
    fn bitor(self, o: Mask) -> Mask {
        Mask(lanes(|i| self.0[i] | o.0[i]))
    }
}

impl Not for Mask {
    type Output = Mask;
    #[inline(always)]
    fn not(self) -> Mask {
        Mask(lanes(|i| !self.0[i]))
    }
}

impl Vec3s {
    /// Every lane `v`.
    #[inline(always)]
    pub(crate) fn splat(v: Vec3) -> Self {
        Self {
            x: F32s::splat(v.x),
            y: F32s::splat(v.y),
            z: F32s::splat(v.z),
        }
    }

    /// `v[j[i]]` in every lane `i`, each index clamped to `v` (zero lanes when `v` is
    /// empty). The clamp never changes an index in bounds, but it lets the compiler prove
    /// every load in bounds, so the loop compiles to vector gathers and shuffles in
    /// registers instead of a scalar load, a bounds check and three scalar stores per lane.
    #[inline(always)]
    pub(crate) fn gather(v: &[Vec3], j: &[u32; LANES]) -> Self {
        let mut o = Self::splat(Vec3::ZERO);
        let Some(last) = v.len().checked_sub(1) else {
            return o;
        };
        for i in 0..LANES {
            let p = v[(j[i] as usize).min(last)];
            o.x.0[i] = p.x;
            o.y.0[i] = p.y;
            o.z.0[i] = p.z;
        }
        o
    }

    /// Lane `i` as a `Vec3`.
    #[inline(always)]
    pub(crate) fn get(&self, i: usize) -> Vec3 {
        Vec3::new(self.x.0[i], self.y.0[i], self.z.0[i])
    }

    /// Sets lane `i`.
    #[inline(always)]
    pub(crate) fn set(&mut self, i: usize, v: Vec3) {
        self.x.0[i] = v.x;
        self.y.0[i] = v.y;
        self.z.0[i] = v.z;
    }

    /// glam's `dot`: `(x·x') + (y·y') + (z·z')`.
    #[inline(always)]
    pub(crate) fn dot(self, o: Self) -> F32s {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    /// glam's `length`.
    #[inline(always)]
    pub(crate) fn length(self) -> F32s {
        self.dot(self).sqrt()
    }

    /// glam's `normalize`: `self · (1 / length)`.
    #[inline(always)]
    pub(crate) fn normalize(self) -> Self {
        self * (1.0 / self.length())
    }

    /// glam's `normalize_or_zero`: zero where `1 / length` is not finite and positive.
    #[inline(always)]
    pub(crate) fn normalize_or_zero(self) -> Self {
        let rcp = 1.0 / self.length();
        let ok = rcp.positive_finite();
        Self::select(ok, self * rcp, Self::splat(Vec3::ZERO))
    }

    /// glam's `abs().max_element()`.
    #[inline(always)]
    pub(crate) fn abs_max_element(self) -> F32s {
        self.abs().max_element()
    }

    /// glam's `max_element`.
    #[inline(always)]
    pub(crate) fn max_element(self) -> F32s {
        self.x.max_gt(self.y).max_gt(self.z)
    }

    /// glam's `abs`.
    #[inline(always)]
    pub(crate) fn abs(self) -> Self {
        Self {
            x: self.x.abs(),
            y: self.y.abs(),
            z: self.z.abs(),
        }
    }

    /// glam's `min`, per coordinate.
    #[inline(always)]
    pub(crate) fn min(self, o: Self) -> Self {
        Self {
            x: self.x.min_lt(o.x),
            y: self.y.min_lt(o.y),
            z: self.z.min_lt(o.z),
        }
    }

    /// glam's `max`, per coordinate.
    #[inline(always)]
    pub(crate) fn max(self, o: Self) -> Self {
        Self {
            x: self.x.max_gt(o.x),
            y: self.y.max_gt(o.y),
            z: self.z.max_gt(o.z),
        }
    }

    /// `m ? a : b` per lane.
    #[inline(always)]
    pub(crate) fn select(m: Mask, a: Self, b: Self) -> Self {
        Self {
            x: F32s::select(m, a.x, b.x),
            y: F32s::select(m, a.y, b.y),
            z: F32s::select(m, a.z, b.z),
        }
    }

    /// Whether every coordinate of a lane is finite.
    #[inline(always)]
    pub(crate) fn is_finite(self) -> Mask {
        self.x.is_finite() & self.y.is_finite() & self.z.is_finite()
    }

    /// Whether every coordinate of a lane is zero.
    #[inline(always)]
    pub(crate) fn is_zero(self) -> Mask {
        self.x.test(|a| a == 0.0) & self.y.test(|a| a == 0.0) & self.z.test(|a| a == 0.0)
    }
}

macro_rules! vec3s_op {
    ($Tr:ident, $f:ident, $op:tt) => {
        impl $Tr for Vec3s {
            type Output = Vec3s;
            #[inline(always)]
            fn $f(self, o: Vec3s) -> Vec3s {
                Vec3s { x: self.x $op o.x, y: self.y $op o.y, z: self.z $op o.z }
            }
        }
        impl $Tr<F32s> for Vec3s {
            type Output = Vec3s;
            #[inline(always)]
            fn $f(self, o: F32s) -> Vec3s {
                Vec3s { x: self.x $op o, y: self.y $op o, z: self.z $op o }
            }
        }
        impl $Tr<f32> for Vec3s {
            type Output = Vec3s;
            #[inline(always)]
            fn $f(self, o: f32) -> Vec3s {
                Vec3s { x: self.x $op o, y: self.y $op o, z: self.z $op o }
            }
        }
        impl $Tr<Vec3> for Vec3s {
            type Output = Vec3s;
            #[inline(always)]
            fn $f(self, o: Vec3) -> Vec3s {
                Vec3s { x: self.x $op o.x, y: self.y $op o.y, z: self.z $op o.z }
            }
        }
    };
}
vec3s_op!(Add, add, +);
vec3s_op!(Sub, sub, -);
vec3s_op!(Mul, mul, *);

impl Sub<Vec3s> for Vec3 {
    type Output = Vec3s;
    #[inline(always)]
    fn sub(self, o: Vec3s) -> Vec3s {
        Vec3s {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }
}

impl Neg for Vec3s {
    type Output = Vec3s;
    #[inline(always)]
    fn neg(self) -> Vec3s {
        Vec3s {
            x: -self.x,
            y: -self.y,
            z: -self.z,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    /// Random vectors, some huge, tiny, zero or not finite, per lane.
    fn sample(rng: &mut SplitMix64) -> Vec3 {
        let pick = |rng: &mut SplitMix64| match rng.next_u64() % 8 {
            0 => 0.0,
            1 => f32::INFINITY,
            2 => 1e-30 * (rng.next_f32() - 0.5),
            3 => 1e30 * (rng.next_f32() - 0.5),
            _ => 10.0 * (rng.next_f32() - 0.5),
        };
        Vec3::new(pick(rng), pick(rng), pick(rng))
    }

    fn same(a: Vec3, b: Vec3) -> bool {
        let eq = |x: f32, y: f32| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan());
        eq(a.x, b.x) && eq(a.y, b.y) && eq(a.z, b.z)
    }

    #[test]
    fn lanes_compute_what_glam_computes_bit_for_bit() {
        let mut rng = SplitMix64(11);
        for _ in 0..200 {
            let (mut a, mut b) = (Vec3s::splat(Vec3::ZERO), Vec3s::splat(Vec3::ZERO));
            let mut va = [Vec3::ZERO; LANES];
            let mut vb = [Vec3::ZERO; LANES];
            for i in 0..LANES {
                va[i] = sample(&mut rng);
                vb[i] = sample(&mut rng);
                a.set(i, va[i]);
                b.set(i, vb[i]);
            }
            let (dot, len, amax) = (a.dot(b), a.length(), a.abs_max_element());
            let (n, nz, fin) = (a.normalize(), a.normalize_or_zero(), a.is_finite());
            for i in 0..LANES {
                let (x, y) = (va[i], vb[i]);
                assert!(same(Vec3::splat(dot.0[i]), Vec3::splat(x.dot(y))));
                assert!(same(Vec3::splat(len.0[i]), Vec3::splat(x.length())));
                assert!(same(
                    Vec3::splat(amax.0[i]),
                    Vec3::splat(x.abs().max_element())
                ));
                assert!(same(n.get(i), x * (1.0 / x.length())), "{x}");
                assert!(same(nz.get(i), x.normalize_or_zero()), "{x}");
                assert_eq!(fin.0[i], x.is_finite());
                assert!(same((a * 3.5 - b).get(i), x * 3.5 - y));
            }
        }
    }

    #[test]
    fn gathers_read_each_lane_s_index_and_clamp_only_past_the_end() {
        let v: Vec<Vec3> = (0..5)
            .map(|k| Vec3::new(k as f32, -(k as f32), 0.5))
            .collect();
        let mut j = [0u32; LANES];
        for (i, j) in j.iter_mut().enumerate() {
            *j = (i as u32 * 7) % 5;
        }
        // Past the end: the last element, never a panic.
        j[3] = 5;
        j[9] = u32::MAX;
        let g = Vec3s::gather(&v, &j);
        for (i, &k) in j.iter().enumerate() {
            assert_eq!(g.get(i), v[(k as usize).min(4)], "lane {i}");
        }
        assert_eq!(Vec3s::gather(&[], &j), Vec3s::splat(Vec3::ZERO));
    }

    #[test]
    fn vector_tests_answer_as_the_scalar_tests_for_every_class() {
        let xs = [
            0.0,
            -0.0,
            f32::MIN_POSITIVE,
            1e-45,
            -1e-45,
            1.0,
            f32::MAX,
            -f32::MAX,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            -f32::NAN,
            3.5,
            -2.0,
            1e30,
            -1e-30,
        ];
        let a = F32s(xs);
        let fin = a.is_finite();
        let apart = a.positive_finite();
        for (i, &x) in xs.iter().enumerate() {
            assert_eq!(fin.0[i], x.is_finite(), "{x}");
            assert_eq!(apart.0[i], x > 0.0 && x.is_finite(), "{x}");
        }
    }

    #[test]
    fn masks_count_their_lanes() {
        assert_eq!(Mask::first(3).bits(), 0b111);
        assert_eq!(Mask::first(16).bits(), u16::MAX);
        assert!(!Mask::first(0).any());
        assert_eq!((Mask::first(5) & !Mask::first(2)).bits(), 0b11100);
    }
}
