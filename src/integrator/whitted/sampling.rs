//! The random numbers of a sample: one 64-bit hash of its identity (seed, pixel and sample
//! index, or its parent path), turned into jitter within strata. The same sample gets the
//! same numbers in every run, on every thread and in every tile schedule.

// One 64-bit hash of a sample's identity: the same sample gets the same jitter in every run
// and on every thread.
pub(super) use crate::rng::mix64 as hash;

/// Strata for `n` samples: `√n × √n` when `n` is a perfect square, otherwise `n × 1`.
pub(super) fn strata(n: u32) -> (u32, u32) {
    let n = n.max(1);
    let r = (n as f64).sqrt().round() as u32;
    if r * r == n {
        (r, r)
    } else {
        (n, 1)
    }
}

/// The cell of each of `n` samples in the strata of [`strata`]: sample `k` lies in column
/// `k mod sx` and row `k div sx`, as floats.
pub(super) fn strata_cells(n: u32) -> Vec<[f32; 2]> {
    let (sx, _) = strata(n);
    (0..n.max(1))
        .map(|k| [(k % sx) as f32, (k / sx) as f32])
        .collect()
}

/// Two floats in `[0, 1)` from disjoint 24-bit fields of one hash (bits 40..64 and 16..40).
#[inline]
pub(super) fn unit_floats(h: u64) -> (f32, f32) {
    let a = (h >> 40) as f32 * (1.0 / (1u64 << 24) as f32);
    let b = ((h >> 16) & 0xFF_FFFF) as f32 * (1.0 / (1u64 << 24) as f32);
    (a, b)
}
