//! 64-bit FNV-1a, the crate's stable hash (the same in every build and Rust release): the
//! frame identity of [`crate::render::fingerprint`] and the pixel checksum of part files.
//! Integers are fed as little-endian bytes, `f32` as the bytes of their bit pattern, `bool`
//! as one byte, text and lists preceded by their length as 8 bytes.

use glam::Vec3;

/// 64-bit FNV-1a.
pub(crate) struct Fnv(pub(crate) u64);

impl Fnv {
    pub(crate) const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
    pub(crate) const PRIME: u64 = 0x0000_0100_0000_01b3;

    pub(crate) fn new(tag: &str) -> Self {
        let mut h = Fnv(Self::OFFSET);
        h.text(tag);
        h
    }

    pub(crate) fn bytes(&mut self, b: &[u8]) {
        let mut h = self.0;
        for &x in b {
            h ^= x as u64;
            h = h.wrapping_mul(Self::PRIME);
        }
        self.0 = h;
    }

    pub(crate) fn u32(&mut self, v: u32) {
        self.bytes(&v.to_le_bytes());
    }

    pub(crate) fn u64(&mut self, v: u64) {
        self.bytes(&v.to_le_bytes());
    }

    pub(crate) fn len(&mut self, n: usize) {
        self.u64(n as u64);
    }

    pub(crate) fn f32(&mut self, v: f32) {
        self.u32(v.to_bits());
    }

    pub(crate) fn vec3(&mut self, v: Vec3) {
        self.f32(v.x);
        self.f32(v.y);
        self.f32(v.z);
    }

    pub(crate) fn bool(&mut self, v: bool) {
        self.bytes(&[v as u8]);
    }

    pub(crate) fn text(&mut self, s: &str) {
        self.len(s.len());
        self.bytes(s.as_bytes());
    }

    pub(crate) fn vec3s(&mut self, v: &[Vec3]) {
        self.len(v.len());
        // The bit patterns of x, y, z of each in turn, as `vec3` writes them, in one pass.
        let mut buf = Vec::with_capacity(12 * v.len().min(1 << 16));
        for chunk in v.chunks(1 << 16) {
            buf.clear();
            for p in chunk {
                for c in [p.x, p.y, p.z] {
                    buf.extend_from_slice(&c.to_bits().to_le_bytes());
                }
            }
            self.bytes(&buf);
        }
    }
}
