//! The first wave of a tile: camera rays in 4×4 pixel blocks, so that each 16-wide packet is
//! coherent; blocks that no triangle covers are counted as culled instead of traced; each
//! pixel gets `spp` jittered, stratified samples, or its centre without antialiasing.
//!
//! Two passes: the tile's traced pixels are listed in block order, then their samples are
//! made 16 at a time in lanes (the sample hash, the jitter within its stratum, the film
//! position and the ray), straight into the packets the intersector takes.

use super::sampling::hash;
use super::wave::{CameraPixel, Scratch};
use super::{Tile, TileIntegrator};
use crate::integrator::RayCounts;
use crate::ray::{RayPacket, LANES};

/// `1 / 2^24`: a 24-bit field of a hash as a float in `[0, 1)`.
const UNIT: f32 = 1.0 / (1u64 << 24) as f32;

impl TileIntegrator<'_> {
    /// Camera samples per listed pixel: `spp`, or 1 (the centre) without antialiasing.
    #[inline(always)]
    pub(super) fn samples_per_pixel(&self) -> u32 {
        if self.effects.antialiasing {
            self.effects.spp
        } else {
            1
        }
    }

    /// Replaces the wave of `s` by the camera rays of samples `start..start + count` of the
    /// pixels `list_camera_pixels` listed (sample `j` is sample `j mod spp` of pixel
    /// `j div spp`), and counts them in `counts`.
    #[inline(always)]
    pub(super) fn push_camera_wave(
        &self,
        start: usize,
        count: usize,
        s: &mut Scratch,
        counts: &mut RayCounts,
    ) {
        s.wave.clear();
        let per_pixel = self.samples_per_pixel();
        counts.camera += count as u64;
        // The sample each lane makes: its pixel in the list and its index within the pixel,
        // counted up across the lanes (no division per lane).
        let (mut q, mut k) = (
            start / per_pixel as usize,
            (start % per_pixel as usize) as u32,
        );
        let (n, mut start) = (count, 0);
        while start < n {
            let len = LANES.min(n - start);
            let mut pixel = [0u32; LANES];
            let mut cell = [[0.5f32; 2]; LANES];
            let mut corner = [[0.0f32; 2]; LANES];
            let mut id = [0u64; LANES];
            let pattern = len == LANES && k == 0 && LANES % per_pixel as usize == 0;
            if pattern {
                // A full packet of whole pixels (1, 2, 4, 8 or 16 samples each): every lane's
                // pixel and sample follow from its position, so the lanes fill without a
                // counter or a branch, in vector stores.
                let cp = &s.camera_pixels;
                let cells = &self.strata_cells;
                let aa = self.effects.antialiasing;
                let fill = (&mut pixel, &mut corner, &mut id, &mut cell);
                match per_pixel {
                    1 => fill_lanes::<1>(cp, q, cells, aa, fill),
                    2 => fill_lanes::<2>(cp, q, cells, aa, fill),
                    4 => fill_lanes::<4>(cp, q, cells, aa, fill),
                    8 => fill_lanes::<8>(cp, q, cells, aa, fill),
                    _ => fill_lanes::<16>(cp, q, cells, aa, fill),
                }
                q += LANES / per_pixel as usize;
            } else {
                for i in 0..len {
                    let c = &s.camera_pixels[q];
                    pixel[i] = c.pixel;
                    corner[i] = [c.x, c.y];
                    id[i] = c.id + k as u64;
                    if self.effects.antialiasing {
                        cell[i] = self.strata_cells[k as usize];
                    }
                    k += 1;
                    if k == per_pixel {
                        k = 0;
                        q += 1;
                    }
                }
            }
            // One hash per sample of (seed, pixel, sample): the same jitter on every thread.
            // The same hash is the path's key for its area-light samples.
            let mut key = [0u64; LANES];
            for (k, &id) in key.iter_mut().zip(&id) {
                *k = hash(self.seed ^ id);
            }
            let mut x = [0.0f32; LANES];
            let mut y = [0.0f32; LANES];
            if self.effects.antialiasing {
                let (inv_x, inv_y) = (1.0 / self.strata.0 as f32, 1.0 / self.strata.1 as f32);
                for i in 0..LANES {
                    // Two disjoint 24-bit fields of the hash (bits 40..64 and 16..40), as
                    // `sampling::unit_floats` takes them.
                    let jx = ((key[i] >> 40) as u32) as f32 * UNIT;
                    let jy = (((key[i] >> 16) & 0xFF_FFFF) as u32) as f32 * UNIT;
                    x[i] = corner[i][0] + (cell[i][0] + jx) * inv_x;
                    y[i] = corner[i][1] + (cell[i][1] + jy) * inv_y;
                }
            } else {
                for i in 0..LANES {
                    x[i] = corner[i][0] + cell[i][0];
                    y[i] = corner[i][1] + cell[i][1];
                }
            }
            // The last packet's unused lanes get rays too; they are never traced. The packet
            // is written where the wave keeps it, not built aside and copied in (512 bytes).
            s.wave.rays.push(RayPacket::default());
            let packet = s.wave.rays.last_mut().expect("a packet was just pushed");
            self.frame.packet_unnormalized(&x, &y, packet);
            s.wave.pixel.extend_from_slice(&pixel[..len]);
            s.wave.weight.extend_from_slice(&[1.0; LANES][..len]);
            s.wave.key.extend_from_slice(&key[..len]);
            start += len;
        }
    }

    /// Lists the pixels of `tile` whose camera rays are traced, in 4×4 blocks, and counts
    /// the samples of the others as culled: blocks that cannot see geometry trace nothing
    /// (their pixels stay black).
    #[inline(always)]
    pub(super) fn list_camera_pixels(&self, tile: Tile, s: &mut Scratch, counts: &mut RayCounts) {
        s.camera_pixels.clear();
        let spp = self.effects.spp as u64;
        let width = self.scene.camera.width as u64;
        for by in (0..tile.h).step_by(4) {
            for bx in (0..tile.w).step_by(4) {
                let (bw, bh) = (4.min(tile.w - bx), 4.min(tile.h - by));
                let (x, y) = (tile.x0 + bx, tile.y0 + by);
                if self
                    .coverage
                    .as_ref()
                    .is_some_and(|c| !c.covered(x, y, x + bw, y + bh))
                {
                    counts.camera_culled += (bw * bh) as u64 * spp;
                    continue;
                }
                for y in by..by + bh {
                    for x in bx..bx + bw {
                        let (px, py) = (tile.x0 + x, tile.y0 + y);
                        s.camera_pixels.push(CameraPixel {
                            x: px as f32,
                            y: py as f32,
                            id: (py as u64 * width + px as u64) * spp,
                            pixel: y * tile.w + x,
                        });
                    }
                }
            }
        }
    }
}

/// Per lane of a packet: the pixel, the film corner, the sample identity and the stratum cell.
type LaneSamples<'a> = (
    &'a mut [u32; LANES],
    &'a mut [[f32; 2]; LANES],
    &'a mut [u64; LANES],
    &'a mut [[f32; 2]; LANES],
);

/// The pixel, film corner, sample identity and stratum cell of each lane of a full packet of
/// whole pixels of `SPP` samples each, the first of them `cp[q]`: lane `i` is sample
/// `i mod SPP` of pixel `q + i div SPP`, as the counting loop of `push_camera_wave` makes it.
#[inline(always)]
fn fill_lanes<const SPP: usize>(
    cp: &[CameraPixel],
    q: usize,
    cells: &[[f32; 2]],
    antialiasing: bool,
    (pixel, corner, id, cell): LaneSamples<'_>,
) {
    let cp = &cp[q..q + LANES / SPP];
    for i in 0..LANES {
        let c = &cp[i / SPP];
        pixel[i] = c.pixel;
        corner[i] = [c.x, c.y];
        id[i] = c.id + (i % SPP) as u64;
    }
    if antialiasing {
        let cells = &cells[..SPP];
        for i in 0..LANES {
            cell[i] = cells[i % SPP];
        }
    }
}
