//! The specular power `x^y` of the Phong and Blinn lobes, one lane or 16 at a time, with the
//! same bits either way.
//!
//! The C library's `powf` is one call per lane and cannot be vectorised, and on a specular
//! frame it was the largest single cost of the shading after the rays themselves. This power
//! is written in plain arithmetic instead, so that the compiler turns a loop over the lanes into
//! vector instructions: `log2 x` from the exponent of `x` and a series in
//! `s = (m − 1)/(m + 1)` for its mantissa `m`, then `2^(y log2 x)` from an integer power of two
//! and a Taylor series, all in double precision, rounded to `f32` once at the end. Its
//! double-precision error (a few units in 2^-52 of `y log2 x`, which is at most 160 in size
//! where it matters, so about 2^-44 of the result) is far below half an `f32` unit, so the
//! result is the correctly rounded `x^y` except where the exact value lies that close to a
//! rounding boundary; the tests check it against the double-precision `pow` of the C library
//! rounded to `f32`, and each series against the library's `log2` and `exp2`. Like the
//! library's `powf` it is within one unit in the last place of the correctly rounded result,
//! so the two disagree in the last bit now and then, and renders with a specular term differ
//! from the library power's by that much.
//!
//! The results assume the default floating-point environment (subnormals kept, not flushed
//! to zero), which nothing in the crate changes.
//!
//! No fused multiply-add is used: the compiler never contracts Rust's `a * b + c`, so every
//! instruction set computes the same bits.

use crate::lanes::{F32s, Mask};
use crate::ray::LANES;

/// Adding and subtracting it rounds a double of magnitude below 2^51 to an integer (ties to
/// even), and leaves that integer in the low bits of the sum.
const ROUND: f64 = 6_755_399_441_055_744.0; // 1.5 · 2^52

/// `2^64`: scales a subnormal `f32` into the normal range, exactly.
const TWO_64: f32 = 18_446_744_073_709_551_616.0;

/// Mantissas above it are halved (and the exponent raised), so that `m` lies in `[√½, √2]`
/// and `|s| ≤ 0.172`.
const SQRT_2: f32 = std::f32::consts::SQRT_2;

/// `y log2 x` is clamped to `[LOW, HIGH]`: `2^LOW` rounds to `+0` in `f32`, and the integer
/// part stays a small exponent of a normal double.
const LOW: f64 = -160.0;
/// The upper end of the clamp: `2^HIGH` rounds to `+∞` in `f32`.
const HIGH: f64 = 130.0;

/// The coefficients of `log2 m = s · Σ_k c_k s^(2k)`, `c_k = 2 / ((2k + 1) ln 2)`, for
/// `k = 0..=9`: the first term left out is below `2^-55` of the sum at `|s| ≤ 0.172`.
const LOG2_SERIES: [f64; 10] = {
    let mut c = [0.0; 10];
    let mut k = 0;
    while k < 10 {
        c[k] = 2.0 / ((2 * k + 1) as f64 * std::f64::consts::LN_2);
        k += 1;
    }
    c
};

/// `1 / k!` for `k = 0..=13`: the Taylor series of `e^g` for `|g| ≤ ln 2 / 2`, whose first
/// term left out is below `2^-55`.
const EXP_SERIES: [f64; 14] = {
    let mut c = [1.0; 14];
    let mut k = 1;
    while k < 14 {
        c[k] = c[k - 1] / k as f64;
        k += 1;
    }
    c
};

/// `0 ≤ v ≤ f32::MAX`: finite and non-negative (NaN excluded). Two comparisons joined by
/// `&`, not a range test joined by `&&`: LLVM folds some range tests into floating-point class
/// tests, which it compiles lane by lane (as `F32s::positive_finite` says of its test).
#[inline(always)]
#[allow(clippy::manual_range_contains)]
fn non_negative_finite(v: f32) -> bool {
    (v >= 0.0) & (v <= f32::MAX)
}

/// Whether [`lobe_power`] takes its own arithmetic for `(x, y)` rather than the C library's
/// `powf`: both finite and non-negative, the lobe's case (a clamped cosine and a validated
/// exponent).
#[inline(always)]
fn in_domain(x: f32, y: f32) -> bool {
    non_negative_finite(x) & non_negative_finite(y)
}

/// `log2 x` in double precision for a finite `x > 0` (`f32` subnormals included), without
/// branches.
#[inline(always)]
fn log2(x: f32) -> f64 {
    // x = m · 2^e with m in [1, 2), subnormals scaled up first.
    let tiny = x < f32::MIN_POSITIVE;
    let xs = if tiny { x * TWO_64 } else { x };
    let bits = xs.to_bits();
    let e = (bits >> 23) as i32 - if tiny { 127 + 64 } else { 127 };
    let m = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
    let high = m > SQRT_2;
    let m = if high { m * 0.5 } else { m };
    let e = if high { e + 1 } else { e };
    let m = m as f64;
    let s = (m - 1.0) / (m + 1.0);
    let s2 = s * s;
    let mut p = LOG2_SERIES[9];
    for &c in LOG2_SERIES[..9].iter().rev() {
        p = p * s2 + c;
    }
    e as f64 + s * p
}

/// `2^t` in double precision for `t` in `[LOW, HIGH]`, without branches.
#[inline(always)]
fn exp2(t: f64) -> f64 {
    // 2^t = 2^k · e^(f ln 2), k = round(t), |f| ≤ 1/2.
    let shifted = t + ROUND;
    let k = shifted - ROUND;
    let g = (t - k) * std::f64::consts::LN_2;
    let mut q = EXP_SERIES[13];
    for &c in EXP_SERIES[..13].iter().rev() {
        q = q * g + c;
    }
    // The low bits of `shifted` hold k (two's complement); k + 1023 is in [863, 1153], so the
    // shift leaves exactly the biased exponent of 2^k.
    let scale = f64::from_bits(shifted.to_bits().wrapping_add(1023) << 52);
    q * scale
}

/// `x^y` for `x, y` in the domain of [`in_domain`], without branches, so that a loop over
/// lanes of it vectorises.
#[inline(always)]
fn power_in_domain(x: f32, y: f32) -> f32 {
    let t = y as f64 * log2(x);
    let t = if t < LOW { LOW } else { t };
    let t = if t > HIGH { HIGH } else { t };
    let r = exp2(t) as f32;
    // 0^y = +0 for y > 0 (the lobe's zero bases; the sign of a zero base is dropped), x^0 = 1.
    let r = if x == 0.0 { 0.0 } else { r };
    if y == 0.0 {
        1.0
    } else {
        r
    }
}

/// The lobe's power `x^y`: for finite non-negative `x` and `y` the correctly rounded value
/// in all but rare cases and within one unit in the last place always (see the module
/// docs), with `x^0 = 1` and `0^y = +0` for `y > 0`; anything else (a NaN, an infinity, a
/// negative number) goes to `f32::powf`.
#[inline(always)]
pub fn lobe_power(x: f32, y: f32) -> f32 {
    if in_domain(x, y) {
        power_in_domain(x, y)
    } else {
        x.powf(y)
    }
}

/// [`lobe_power`] of every lane in `on`, bit for bit, in vector instructions; lanes outside
/// `on` give unspecified values.
#[inline(always)]
pub(crate) fn lobe_power_lanes(x: F32s, y: F32s, on: Mask) -> F32s {
    let mut out = F32s::splat(0.0);
    for i in 0..LANES {
        out.0[i] = power_in_domain(x.0[i], y.0[i]);
    }
    let outside = !(x.test(non_negative_finite) & y.test(non_negative_finite)) & on;
    if outside.any() {
        for i in 0..LANES {
            if outside.0[i] {
                out.0[i] = x.0[i].powf(y.0[i]);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    /// The correctly rounded `x^y` but for double rounding: the C library's double-precision
    /// `pow` (within one unit of 2^-52) rounded to `f32`.
    fn reference(x: f32, y: f32) -> f32 {
        (x as f64).powf(y as f64) as f32
    }

    /// How many `f32` steps apart two positive or zero floats are.
    fn ulps(a: f32, b: f32) -> u32 {
        a.to_bits().abs_diff(b.to_bits())
    }

    /// Each series alone, in double precision, against the C library's `log2` and `exp2`
    /// (each within about one unit of 2^-52): the `f32` results cannot show an error in the
    /// last terms of a series, these can. `log2` within 2^-51 of its value's size plus 2^-56
    /// absolute (for `x` near 1, where the value is near 0), `exp2` within 2^-51 relative: two
    /// units of 2^-52 or so, what the evaluation's roundings and the library's own error
    /// make. Leaving out the last term of either series fails it (checked when written).
    #[test]
    fn each_series_matches_the_library_in_double_precision() {
        let mut rng = SplitMix64(3);
        for _ in 0..200_000 {
            // Every float in (0, ∞): all exponents, subnormals included.
            let x = f32::from_bits((rng.next_u64() % 0x7f7f_ffff) as u32 + 1);
            let (got, want) = (log2(x), (x as f64).log2());
            assert!(
                (got - want).abs() <= want.abs() * 2f64.powi(-51) + 2f64.powi(-56),
                "log2({x:e}) = {got} against {want}"
            );
            let t = LOW + (HIGH - LOW) * rng.next_f32() as f64;
            let (got, want) = (exp2(t), t.exp2());
            assert!(
                (got - want).abs() <= want * 2f64.powi(-51),
                "exp2({t}) = {got:e} against {want:e}"
            );
        }
        // Near the reduction's ends and at whole exponents, where a mistake in the reduction
        // would show.
        for x in [
            1.0f32,
            2.0,
            0.5,
            std::f32::consts::SQRT_2,
            1.414_213_4,
            1.414_213_7,
        ] {
            let (got, want) = (log2(x), (x as f64).log2());
            assert!(
                (got - want).abs() <= want.abs() * 2f64.powi(-51) + 2f64.powi(-56),
                "log2({x}) = {got} against {want}"
            );
        }
        for k in -150..=127 {
            assert_eq!(exp2(k as f64), 2f64.powi(k), "2^{k}");
        }
    }

    /// Over 2.1 million cases of the lobe's range (bases in (0, 1] drawn both by value and by
    /// bit pattern, so that tiny and subnormal bases come up; exponents from 0 to 10^4, whole
    /// and fractional) and of bases above 1, the power is never more than one unit in the last
    /// place from the reference and equals it in all but a handful of cases: none when this
    /// was written. An error of about 2^-44 of the result (module docs) makes a case differ
    /// when the exact value lies within that of a rounding boundary, about 2^-19 of the time:
    /// some 4 cases expected here, 21 allowed (1 in 10^5). The C library's `powf` differs from
    /// the same reference in about 1 case in 1000, which the test prints for comparison.
    #[test]
    fn power_is_correctly_rounded_but_for_rare_cases() {
        let mut rng = SplitMix64(0x9e37_79b9_7f4a_7c15);
        let (mut cases, mut off, mut libm_off) = (0u64, 0u64, 0u64);
        let mut check = |x: f32, y: f32| {
            let (got, want) = (lobe_power(x, y), reference(x, y));
            assert!(
                ulps(got, want) <= 1,
                "{x:e}^{y:e}: {got:e}, reference {want:e}"
            );
            cases += 1;
            off += u64::from(got != want);
            libm_off += u64::from(x.powf(y) != want);
        };
        for _ in 0..600_000 {
            let x = rng.next_f32().max(f32::MIN_POSITIVE);
            let y = (rng.next_u64() % 2000) as f32 * 0.5;
            check(x, y);
        }
        for _ in 0..600_000 {
            // Any float in (0, 1]: bases spread over every exponent, subnormals included.
            let x = f32::from_bits((rng.next_u64() % 0x3f80_0000) as u32 + 1);
            let y = rng.next_f32() * 4.0;
            check(x, y);
        }
        for _ in 0..600_000 {
            let x = 1.0 - rng.next_f32() * 1e-3;
            let y = rng.next_f32() * 1e4;
            check(x, y);
        }
        for _ in 0..300_000 {
            let x = 1.0 + rng.next_f32() * 1e6;
            let y = rng.next_f32() * 6.0;
            check(x, y);
        }
        println!(
            "{off} of {cases} differ from the reference by one unit (the C library's powf: {libm_off})"
        );
        assert!(off * 100_000 <= cases, "{off} of {cases} off by one unit");
    }

    /// Results at the ends of the `f32` range round as the reference does: just above and
    /// below the smallest subnormal, and around the largest finite value.
    #[test]
    fn power_rounds_at_underflow_and_overflow() {
        for &(target, spread) in &[(-149.0f64, 1.5f64), (-126.0, 0.5), (127.9, 0.2)] {
            for i in 0..=2000 {
                let t = target - spread + 2.0 * spread * i as f64 / 2000.0;
                // x^y = 2^t with x = 0.5, y = -t, and with x = 2, y = t.
                for (x, y) in [(0.5f32, -t as f32), (2.0, t as f32)] {
                    if y < 0.0 {
                        continue;
                    }
                    let (got, want) = (lobe_power(x, y), reference(x, y));
                    assert!(ulps(got, want) <= 1, "{x}^{y}: {got:e} against {want:e}");
                }
            }
        }
        assert_eq!(lobe_power(0.5, 150.0), 0.0);
        assert_eq!(lobe_power(0.5, 149.0), f32::from_bits(1));
        assert_eq!(lobe_power(2.0, 128.0), f32::INFINITY);
        assert_eq!(lobe_power(1e-30, 1e30), 0.0);
        assert_eq!(lobe_power(3.0, 1e30), f32::INFINITY);
    }

    /// The special cases: `x^0 = 1` for every `x`, `0^y = +0`, `1^y = 1` exactly, whole
    /// exponents of 2 exact, and what lies outside the domain is `powf`'s answer.
    #[test]
    fn power_special_values() {
        for x in [0.0f32, -0.0, 1e-45, 0.5, 1.0, 7.0, f32::MAX] {
            assert_eq!(lobe_power(x, 0.0).to_bits(), 1.0f32.to_bits(), "{x}^0");
        }
        for y in [1e-30f32, 0.5, 1.0, 3.0, 1e30] {
            assert_eq!(lobe_power(0.0, y).to_bits(), 0, "0^{y}");
            assert_eq!(lobe_power(-0.0, y).to_bits(), 0, "-0^{y}");
            assert_eq!(lobe_power(1.0, y), 1.0, "1^{y}");
        }
        for k in 0..40 {
            assert_eq!(lobe_power(0.5, k as f32), 0.5f32.powi(k), "0.5^{k}");
        }
        for (x, y) in [
            (f32::NAN, 2.0),
            (f32::NAN, 0.0),
            (-0.5, 2.0),
            (-0.5, 0.5),
            (0.5, -2.0),
            (0.0, -1.0),
            (f32::INFINITY, 0.5),
            (0.5, f32::INFINITY),
            (1.0, f32::NAN),
        ] {
            let (got, want) = (lobe_power(x, y), x.powf(y));
            assert!(
                got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                "{x}^{y}: {got} against powf's {want}"
            );
        }
    }

    /// The lanes give the scalar function bit for bit, special lanes included, whether every
    /// lane is in `on` or only some (lanes outside `on` are not checked: unspecified).
    #[test]
    fn lanes_match_the_scalar_power() {
        let mut rng = SplitMix64(7);
        let specials = [0.0f32, -0.0, 1.0, f32::NAN, -0.25, f32::INFINITY, 1e-40];
        for round in 0..4000 {
            let x = F32s(std::array::from_fn(|i| {
                if (round + i) % 5 == 0 {
                    specials[(round + i) % specials.len()]
                } else {
                    rng.next_f32()
                }
            }));
            let y = F32s(std::array::from_fn(|i| match (round + i) % 7 {
                0 => 0.0,
                1 => rng.next_f32(),
                _ => (rng.next_u64() % 1000) as f32,
            }));
            let on = if round % 2 == 0 {
                Mask::splat(true)
            } else {
                let bits = rng.next_u64();
                Mask(std::array::from_fn(|i| (bits >> i) & 1 == 1))
            };
            let out = lobe_power_lanes(x, y, on);
            for i in (0..LANES).filter(|&i| on.0[i]) {
                let want = lobe_power(x.0[i], y.0[i]);
                assert!(
                    out.0[i].to_bits() == want.to_bits() || (out.0[i].is_nan() && want.is_nan()),
                    "lane {i}: {}^{}: {} against {want}",
                    x.0[i],
                    y.0[i],
                    out.0[i]
                );
            }
        }
    }
}
