//! The first wave of a tile: camera rays in 4×4 pixel blocks, so that each 16-wide packet is
//! coherent; blocks that no triangle covers are counted as culled instead of traced; each
//! pixel gets `spp` jittered, stratified samples, or its centre without antialiasing. The
//! film positions are drawn per sample, then turned into rays 16 at a time, straight into the
//! packets the intersector takes.

use super::sampling::{hash, unit_floats};
use super::wave::Scratch;
use super::{Tile, TileIntegrator};
use crate::integrator::RayCounts;
use crate::ray::{packets_for, RayPacket, LANES};

impl TileIntegrator<'_> {
    /// Replaces the wave of `s` by the camera rays of `tile`, and counts them (traced and
    /// culled) in `counts`.
    #[inline(always)]
    pub(super) fn push_camera_wave(&self, tile: Tile, s: &mut Scratch, counts: &mut RayCounts) {
        s.wave.clear();
        s.film_x.clear();
        s.film_y.clear();
        // Blocks that cannot see geometry trace nothing (their pixels stay black).
        let spp = self.effects.spp as u64;
        for by in (0..tile.h).step_by(4) {
            for bx in (0..tile.w).step_by(4) {
                let (bw, bh) = (4.min(tile.w - bx), 4.min(tile.h - by));
                let (x, y) = (tile.x0 + bx, tile.y0 + by);
                if self
                    .coverage
                    .as_ref()
                    .is_some_and(|c| !c.covered(x, y, x + bw, y + bh))
                {
                    let pixels = (bw * bh) as u64;
                    counts.camera_culled += pixels * spp;
                    continue;
                }
                for y in by..(by + 4).min(tile.h) {
                    for x in bx..(bx + 4).min(tile.w) {
                        self.push_camera_samples(tile.x0 + x, tile.y0 + y, y * tile.w + x, s);
                    }
                }
            }
        }
        let n = s.wave.len();
        counts.camera = n as u64;
        // The last packet's unused lanes get the film origin: rays that are never traced.
        s.film_x.resize(packets_for(n) * LANES, 0.0);
        s.film_y.resize(packets_for(n) * LANES, 0.0);
        s.wave.rays.resize(packets_for(n), RayPacket::default());
        let film = s
            .film_x
            .chunks_exact(LANES)
            .zip(s.film_y.chunks_exact(LANES));
        for (packet, (x, y)) in s.wave.rays.iter_mut().zip(film) {
            let (x, y) = (x.try_into().unwrap(), y.try_into().unwrap());
            self.frame.packet_unnormalized(x, y, packet);
        }
    }

    /// Queues the film positions and paths of the camera samples of pixel `(px, py)` (tile
    /// pixel index `pixel`): `spp` jittered, stratified samples, or the pixel centre without
    /// antialiasing. Directions are not normalised (the backends do not need it); shading
    /// normalises at hits only.
    #[inline(always)]
    fn push_camera_samples(&self, px: u32, py: u32, pixel: u32, s: &mut Scratch) {
        let n = self.effects.spp;
        // One hash per sample of (seed, pixel, sample): the same jitter on every thread. The
        // same hash is the path's key for its area-light samples.
        let base = (py as u64 * self.scene.camera.width as u64 + px as u64) * n as u64;
        let mut push = |x: f32, y: f32, key: u64| {
            s.film_x.push(x);
            s.film_y.push(y);
            s.wave.pixel.push(pixel);
            s.wave.weight.push(1.0);
            s.wave.key.push(key);
        };
        if !self.effects.antialiasing {
            push(px as f32 + 0.5, py as f32 + 0.5, hash(self.seed ^ base));
            return;
        }
        let (sx, sy) = self.strata;
        let (inv_x, inv_y) = (1.0 / sx as f32, 1.0 / sy as f32);
        let mut k = 0u64;
        for cy in 0..sy {
            for cx in 0..sx {
                let key = hash(self.seed ^ (base + k));
                let (jx, jy) = unit_floats(key);
                let x = px as f32 + (cx as f32 + jx) * inv_x;
                let y = py as f32 + (cy as f32 + jy) * inv_y;
                push(x, y, key);
                k += 1;
            }
        }
    }
}
