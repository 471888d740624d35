//! Which vector instructions the shading of a wave runs on. The release binary is built for
//! baseline x86-64 (SSE2) and runs anywhere; the wavefront's inner loops are compiled a second
//! and third time for AVX2 and AVX-512, and the best one the CPU has is chosen at run time.
//! Every path computes the same image, bit for bit (the lane code applies the scalar IEEE
//! operations per lane, without fused multiply-adds).
//!
//! The environment variable `WHITTED_ISA` (`baseline`, `avx2`, `avx512`) or
//! `RenderOptions::isa` asks for a path; a request beyond what the CPU has gets the best the
//! CPU has.

use crate::names::named_enum;

/// A vector instruction set the wavefront is compiled for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Isa {
    /// Baseline x86-64 (SSE2, 4 lanes per instruction), or any other architecture: the
    /// scalar fallback, which runs everywhere.
    Baseline,
    /// AVX2 with FMA (8 lanes per instruction; the FMA units are not used for shading):
    /// [`Isa::AVX2_FEATURES`].
    Avx2,
    /// AVX-512 as Ice Lake and later CPUs have it (16 lanes per instruction, one per packet
    /// lane): [`Isa::AVX512_FEATURES`]. A CPU with only the first AVX-512 subset (F, VL,
    /// BW, DQ, CD: Skylake and Cascade Lake servers) takes the AVX2 path.
    Avx512,
}

/// A list of target features and, on x86-64, a function telling whether this CPU has them
/// all, from one list of literals (the detection macro takes only literals).
macro_rules! features {
    ($list:ident, $detected:ident: $($f:tt),+ $(,)?) => {
        const $list: &[&str] = &[$($f),+];
        #[cfg(target_arch = "x86_64")]
        fn $detected() -> bool {
            true $(&& std::is_x86_feature_detected!($f))+
        }
    };
}

named_enum!(Isa, "instruction set", [
    Baseline => "baseline",
    Avx2 => "avx2",
    Avx512 => "avx512",
]);

// What the AVX2 copy needs: the `multiversion` target of `trace_avx2`, in name order.
features!(AVX2, avx2_detected: "avx2", "bmi1", "bmi2", "fma", "lzcnt", "popcnt");

// What the AVX-512 copy needs: the `multiversion` target of `trace_avx512` with what the
// crate adds to it, in name order.
features!(
    AVX512,
    avx512_detected: "avx2",
    "avx512bitalg",
    "avx512bw",
    "avx512cd",
    "avx512dq",
    "avx512f",
    "avx512ifma",
    "avx512vbmi",
    "avx512vbmi2",
    "avx512vl",
    "avx512vnni",
    "avx512vpopcntdq",
    "bmi1",
    "bmi2",
    "fma",
    "gfni",
    "lzcnt",
    "popcnt",
    "vaes",
    "vpclmulqdq",
);

/// The environment variable that asks for a path.
pub const ISA_VARIABLE: &str = "WHITTED_ISA";

impl Isa {
    /// The target features the AVX2 copy of the tile loop is compiled with (its bit
    /// manipulation too: a CPU, or a virtual machine, that hides those gets the baseline).
    pub const AVX2_FEATURES: &'static [&'static str] = AVX2;

    /// The target features the AVX-512 copy is compiled with. The `multiversion` crate adds
    /// Ice Lake's AVX-512 extensions (and GFNI, VAES, VPCLMULQDQ) to any AVX-512 target it
    /// is given, and its copy checks for all of them at run time, falling back to the
    /// baseline copy on a CPU without one. So the path is chosen by the same list: a CPU with
    /// only the first AVX-512 subset is told it runs AVX2, and does.
    pub const AVX512_FEATURES: &'static [&'static str] = AVX512;

    /// The best path this CPU runs.
    pub fn detected() -> Isa {
        #[cfg(target_arch = "x86_64")]
        {
            if avx512_detected() {
                return Isa::Avx512;
            }
            if avx2_detected() {
                return Isa::Avx2;
            }
        }
        Isa::Baseline
    }

    /// What `WHITTED_ISA` asks for: `None` when it is unset or empty.
    ///
    /// # Errors
    /// When it names no path (the message names the variable and the accepted values).
    pub fn from_env() -> Result<Option<Isa>, crate::UnknownName> {
        match std::env::var(ISA_VARIABLE) {
            Ok(v) if !v.trim().is_empty() => v.trim().parse::<Isa>().map(Some).map_err(|mut e| {
                e.what = "WHITTED_ISA instruction set";
                e
            }),
            _ => Ok(None),
        }
    }

    /// The path a render takes: `requested` (or else `WHITTED_ISA`, or else the best the CPU
    /// runs), capped at what the CPU runs.
    ///
    /// # Errors
    /// When `requested` is `None` and `WHITTED_ISA` names no path.
    pub fn resolve(requested: Option<Isa>) -> Result<Isa, crate::UnknownName> {
        let best = Isa::detected();
        let asked = match requested {
            Some(isa) => Some(isa),
            None => Isa::from_env()?,
        };
        Ok(asked.map_or(best, |a| a.min(best)))
    }

    /// A description for reports, e.g. "avx512 (16 f32 lanes per instruction)".
    pub fn describe(self) -> String {
        let lanes = match self {
            Isa::Baseline => 4,
            Isa::Avx2 => 8,
            Isa::Avx512 => 16,
        };
        format!("{} ({lanes} f32 lanes per instruction)", self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_request_never_exceeds_the_cpu() {
        let best = Isa::detected();
        for isa in Isa::ALL {
            assert_eq!(Isa::resolve(Some(isa)).unwrap(), isa.min(best));
        }
        assert_eq!(Isa::resolve(Some(Isa::Baseline)).unwrap(), Isa::Baseline);
    }
}
