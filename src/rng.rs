//! The deterministic pseudo-random numbers of the crate: SplitMix64, its finaliser as a hash
//! of a sample's identity (the integrator's jitter), and the uniform floats made from it. The
//! same numbers on every machine, in every run and on every thread.

use glam::Vec3;

/// SplitMix64's step: the golden-ratio increment of its state.
const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// SplitMix64's finaliser of `z + GOLDEN`: a 64-bit hash whose every output bit depends on
/// every input bit.
#[inline]
pub(crate) fn mix64(z: u64) -> u64 {
    let mut z = z.wrapping_add(GOLDEN);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A small deterministic PRNG (SplitMix64) so that generated scenes and ray sets are the same
/// on every machine and in every run.
#[derive(Clone, Debug)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let z = mix64(self.0);
        self.0 = self.0.wrapping_add(GOLDEN);
        z
    }

    /// A uniform float in `[0, 1)`.
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
    }

    /// A uniform point in the box `[lo, hi]`.
    pub fn in_box(&mut self, lo: Vec3, hi: Vec3) -> Vec3 {
        lo + (hi - lo) * Vec3::new(self.next_f32(), self.next_f32(), self.next_f32())
    }

    /// A uniform direction on the unit sphere.
    pub fn direction(&mut self) -> Vec3 {
        let z = 1.0 - 2.0 * self.next_f32();
        let r = (1.0 - z * z).max(0.0).sqrt();
        let phi = std::f32::consts::TAU * self.next_f32();
        Vec3::new(r * phi.cos(), r * phi.sin(), z)
    }
}
