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
    /// AVX2 with FMA (8 lanes per instruction; the FMA units are not used for shading).
    Avx2,
    /// AVX-512 F/VL/BW/DQ (16 lanes per instruction, one per packet lane).
    Avx512,
}

named_enum!(Isa, "instruction set", [
    Baseline => "baseline",
    Avx2 => "avx2",
    Avx512 => "avx512",
]);

/// The environment variable that asks for a path.
pub const ISA_VARIABLE: &str = "WHITTED_ISA";

impl Isa {
    /// The best path this CPU runs.
    pub fn detected() -> Isa {
        #[cfg(target_arch = "x86_64")]
        {
            // The bit-manipulation features the vector copies are compiled with too: a CPU
            // (or a virtual machine) that hides them gets the baseline copy, and says so.
            let bits = std::is_x86_feature_detected!("bmi1")
                && std::is_x86_feature_detected!("bmi2")
                && std::is_x86_feature_detected!("lzcnt")
                && std::is_x86_feature_detected!("popcnt");
            if !bits {
                return Isa::Baseline;
            }
            if std::is_x86_feature_detected!("avx512f")
                && std::is_x86_feature_detected!("avx512vl")
                && std::is_x86_feature_detected!("avx512bw")
                && std::is_x86_feature_detected!("avx512dq")
                && std::is_x86_feature_detected!("avx2")
                && std::is_x86_feature_detected!("fma")
            {
                return Isa::Avx512;
            }
            if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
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
