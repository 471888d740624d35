//! The first wave of a tile: camera rays in 4×4 pixel blocks, so that each 16-wide packet is
//! coherent; blocks that no triangle covers are counted as culled instead of traced; each
//! pixel gets `spp` jittered, stratified samples, or its centre without antialiasing.

use super::sampling::{hash, unit_floats};
use super::wave::{Path, Scratch};
use super::{Tile, TileIntegrator};
use crate::integrator::RayCounts;

impl TileIntegrator<'_> {
    /// Replaces the rays of `s` by the camera rays of `tile`, and counts them (traced and
    /// culled) in `counts`.
    pub(super) fn push_camera_wave(&self, tile: Tile, s: &mut Scratch, counts: &mut RayCounts) {
        s.rays.clear();
        s.paths.clear();
        s.camera_pixels.clear();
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
                        self.push_camera_rays(tile.x0 + x, tile.y0 + y, y * tile.w + x, s);
                    }
                }
            }
        }
        counts.camera = s.rays.len() as u64;
    }

    /// Pushes the camera rays of pixel `(px, py)` (tile pixel index `pixel`): `spp` jittered,
    /// stratified samples, or the pixel centre without antialiasing. Directions are not
    /// normalised here (the backends do not need it); shading normalises at hits only.
    #[inline]
    fn push_camera_rays(&self, px: u32, py: u32, pixel: u32, s: &mut Scratch) {
        let n = self.effects.spp;
        // One hash per sample of (seed, pixel, sample): the same jitter on every thread.
        let base = (py as u64 * self.scene.camera.width as u64 + px as u64) * n as u64;
        // The path of a camera ray is implied by its index: pixel = index / spp (see
        // `camera_path`), so only the ray is stored.
        s.camera_pixels.push((pixel, base));
        if !self.effects.antialiasing {
            s.rays.push(
                self.frame
                    .ray_unnormalized(px as f32 + 0.5, py as f32 + 0.5),
            );
            return;
        }
        let (sx, sy) = self.strata;
        let (inv_x, inv_y) = (1.0 / sx as f32, 1.0 / sy as f32);
        let mut k = 0u64;
        for cy in 0..sy {
            for cx in 0..sx {
                let (jx, jy) = unit_floats(hash(self.seed ^ (base + k)));
                let x = px as f32 + (cx as f32 + jx) * inv_x;
                let y = py as f32 + (cy as f32 + jy) * inv_y;
                s.rays.push(self.frame.ray_unnormalized(x, y));
                k += 1;
            }
        }
    }

    /// The path of camera ray `i` of the tile: its pixel from the order the rays were
    /// generated in, weight 1, and the same key the jitter was drawn from.
    #[inline]
    pub(super) fn camera_path(&self, i: usize, s: &Scratch) -> Path {
        let n = self.effects.spp as usize;
        let (pixel, base) = s.camera_pixels[i / n];
        Path {
            pixel,
            weight: 1.0,
            key: hash(self.seed ^ (base + (i % n) as u64)),
        }
    }
}
