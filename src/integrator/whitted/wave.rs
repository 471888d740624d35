//! The buffers of the wavefront, as arrays per field: the rays of a wave in 16-lane packets
//! with the paths they continue, their hits, the shadow rays a wave queues with the radiance
//! they carry, and the next wave being built. They live in a [`Scratch`] reused from tile to
//! tile, so per-ray work allocates nothing.

use crate::lanes::{F32s, Mask, Vec3s};
use crate::ray::{HitPacket, LaneMask, Ray, RayPacket, LANES};
use glam::Vec3;

/// What a ray of a wave carries for the pixel it will contribute to.
#[derive(Clone, Copy, Debug)]
pub(super) struct Path {
    /// Pixel index within the tile.
    pub(super) pixel: u32,
    /// Product of k_r / k_t along the path.
    pub(super) weight: f32,
    /// Identity of the path for random numbers (area-light samples): derived from the seed,
    /// the pixel and the sample, then from the parent path, so that it does not depend on
    /// threads or tiles.
    pub(super) key: u64,
}

/// The rays of one wave in packets, with their paths (arrays per field).
#[derive(Default)]
pub(super) struct Wave {
    pub(super) rays: Vec<RayPacket>,
    pub(super) pixel: Vec<u32>,
    pub(super) weight: Vec<f32>,
    pub(super) key: Vec<u64>,
}

impl Wave {
    /// Rays in the wave.
    #[inline(always)]
    pub(super) fn len(&self) -> usize {
        self.pixel.len()
    }

    /// Empties the wave, keeping its memory.
    #[inline(always)]
    pub(super) fn clear(&mut self) {
        self.rays.clear();
        self.pixel.clear();
        self.weight.clear();
        self.key.clear();
    }

    /// Moves the rays from index `at` on into `tail` (emptied first), keeping their order.
    pub(super) fn split_off_into(&mut self, at: usize, tail: &mut Wave) {
        tail.clear();
        for j in at..self.len() {
            let ray = self.rays[j / LANES].get(j % LANES);
            let path = Path {
                pixel: self.pixel[j],
                weight: self.weight[j],
                key: self.key[j],
            };
            tail.push(&ray, path);
        }
        self.rays.truncate(at.div_ceil(LANES));
        self.pixel.truncate(at);
        self.weight.truncate(at);
        self.key.truncate(at);
    }

    /// Releases the memory beyond `rays` rays.
    pub(super) fn shrink_to(&mut self, rays: usize) {
        self.rays.shrink_to(rays.div_ceil(LANES));
        self.pixel.shrink_to(rays);
        self.weight.shrink_to(rays);
        self.key.shrink_to(rays);
    }

    /// Where the part of the wave starting at `start` ends: after at most `max` rays, at the
    /// last boundary between two pixels' rays within them (so that a pixel's rays are traced
    /// together, and its sums come out in the same order as without the bound), or after
    /// `max` rays if one pixel has more.
    pub(super) fn part_end(&self, start: usize, max: usize) -> usize {
        let end = (start + max).min(self.len());
        if end == self.len() {
            return end;
        }
        (start + 1..=end)
            .rev()
            .find(|&e| self.pixel[e] != self.pixel[e - 1])
            .unwrap_or(end)
    }

    /// Appends a ray with its path.
    #[inline(always)]
    pub(super) fn push(&mut self, ray: &Ray, path: Path) {
        let i = self.len();
        if i % LANES == 0 {
            self.rays.push(RayPacket::default());
        }
        self.rays[i / LANES].set(i % LANES, ray);
        self.pixel.push(path.pixel);
        self.weight.push(path.weight);
        self.key.push(path.key);
    }
}

/// The most rays a wave part holds: a wave that grows past it (by branching into reflection
/// and refraction, or a pixel's camera samples) is split into parts traced one after
/// another, depth first, so that the memory of a tile is bounded whatever the depth and the
/// branching.
pub const MAX_WAVE: usize = 2048;

/// The most packets the shadow queue holds before it is traced: a wave with many lights or
/// area-light samples traces its shadow rays in rounds.
pub const MAX_SHADOW_PACKETS: usize = 4096;

/// Emptied waves kept for reuse.
pub(super) const SPARE_WAVES: usize = 4;

/// `ShadowQueue::light` and `Contribution::light` of area-light samples.
pub(super) const AREA: u32 = u32::MAX;

/// Shadow rays queued by a wave, each with the radiance that reaches its pixel if the ray is
/// not occluded, in packets (arrays per field) with the lanes in use marked.
///
/// Packets come in groups, each resolved in the order its contributions were committed: a
/// group of lane packets holds one packet per light for 16 neighbouring surface points (lane
/// `i` of every packet is point `i`), so that a point's lights are added in light order,
/// point after point; a sequence holds rays queued one at a time, in that order.
#[derive(Default)]
pub(super) struct ShadowQueue {
    pub(super) rays: Vec<RayPacket>,
    /// Per packet: the lanes that hold a ray.
    pub(super) active: Vec<LaneMask>,
    /// Per packet and lane: the pixel it lights.
    pub(super) pixel: Vec<[u32; LANES]>,
    /// Per packet and lane: the index of the point light, or [`AREA`].
    pub(super) light: Vec<[u32; LANES]>,
    /// Per packet and lane: the radiance it carries.
    pub(super) radiance: Vec<Vec3s>,
    /// Per packet: one bit per lane, occluded.
    pub(super) occluded: Vec<LaneMask>,
    /// The groups, in commit order.
    pub(super) groups: Vec<ShadowGroup>,
    /// Rays queued.
    rays_queued: usize,
}

/// Consecutive packets of a [`ShadowQueue`] resolved together.
#[derive(Clone, Copy)]
pub(super) struct ShadowGroup {
    /// Its first packet.
    pub(super) start: u32,
    /// Its packets.
    pub(super) len: u32,
    /// Lane packets (lane-major order) or a sequence (packet-major order).
    pub(super) lane_major: bool,
}

impl ShadowQueue {
    /// Rays queued.
    #[inline(always)]
    pub(super) fn len(&self) -> usize {
        self.rays_queued
    }

    /// Empties the queue, keeping its memory.
    #[inline(always)]
    pub(super) fn clear(&mut self) {
        self.rays.clear();
        self.active.clear();
        self.pixel.clear();
        self.light.clear();
        self.radiance.clear();
        self.groups.clear();
        self.rays_queued = 0;
    }

    /// Starts a group of lane packets: those [`push_lanes`](Self::push_lanes) adds until the
    /// next group starts.
    #[inline(always)]
    pub(super) fn begin_lanes(&mut self) {
        self.groups.push(ShadowGroup {
            start: self.rays.len() as u32,
            len: 0,
            lane_major: true,
        });
    }

    /// Queues, in the lanes `active` marks, the shadow rays from `origin` along `dir` over
    /// `[0, tmax]` (to their targets at `t = 1` with `tmax` = [`Ray::SHADOW_END`], as
    /// [`Ray::shadow_to`]; infinite for a directional light) towards `light`, carrying
    /// `radiance` for `pixel`, as one packet of the current lane group.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn push_lanes(
        &mut self,
        origin: Vec3s,
        dir: Vec3s,
        tmax: f32,
        pixel: &[u32; LANES],
        light: u32,
        radiance: Vec3s,
        active: LaneMask,
    ) {
        self.rays.push(RayPacket {
            org_x: origin.x.0,
            org_y: origin.y.0,
            org_z: origin.z.0,
            tmin: [0.0; LANES],
            dir_x: dir.x.0,
            dir_y: dir.y.0,
            dir_z: dir.z.0,
            tmax: [tmax; LANES],
        });
        self.active.push(active);
        self.pixel.push(*pixel);
        self.light.push([light; LANES]);
        self.radiance.push(radiance);
        self.rays_queued += active.count_ones() as usize;
        if let Some(g) = self.groups.last_mut() {
            g.len += 1;
        }
    }

    /// Queues the shadow ray `ray` (from [`Ray::shadow_to`], or to infinity for a
    /// directional light) carrying `radiance` for `pixel`, after the rays queued before it.
    #[inline(always)]
    pub(super) fn push(&mut self, ray: &Ray, pixel: u32, light: u32, radiance: Vec3) {
        let (origin, dir) = (ray.origin, ray.dir);
        let in_sequence = self.groups.last().is_some_and(|g| !g.lane_major);
        let last = self.active.last().copied().unwrap_or(LaneMask::MAX);
        if !in_sequence || last == LaneMask::MAX {
            if !in_sequence {
                self.groups.push(ShadowGroup {
                    start: self.rays.len() as u32,
                    len: 0,
                    lane_major: false,
                });
            }
            self.rays.push(RayPacket {
                tmax: [Ray::SHADOW_END; LANES],
                ..RayPacket::default()
            });
            self.active.push(0);
            self.pixel.push([0; LANES]);
            self.light.push([0; LANES]);
            self.radiance.push(Vec3s::splat(Vec3::ZERO));
            if let Some(g) = self.groups.last_mut() {
                g.len += 1;
            }
        }
        let k = self.rays.len() - 1;
        // Sequences fill their lanes in order.
        let l = self.active[k].count_ones() as usize;
        let p = &mut self.rays[k];
        p.org_x[l] = origin.x;
        p.org_y[l] = origin.y;
        p.org_z[l] = origin.z;
        p.dir_x[l] = dir.x;
        p.dir_y[l] = dir.y;
        p.dir_z[l] = dir.z;
        p.tmax[l] = ray.tmax;
        self.active[k] |= 1 << l;
        self.pixel[k][l] = pixel;
        self.light[k][l] = light;
        self.radiance[k].set(l, radiance);
        self.rays_queued += 1;
    }

    /// Sizes the occlusion masks for the queued packets.
    #[inline(always)]
    pub(super) fn size_masks(&mut self) {
        let n = self.rays.len();
        if self.occluded.len() < n {
            self.occluded.resize(n, 0);
        }
    }
}

/// Up to 16 hits of a wave gathered into lanes, with what shading needs of each: the
/// surface point, its normals and the path that reached it.
pub(super) struct SurfaceLanes {
    /// Lanes in use.
    pub(super) n: usize,
    /// Lanes in use, as a mask.
    pub(super) live: Mask,
    /// Index in the wave of each lane's ray.
    pub(super) ray: [u32; LANES],
    /// Hit point, reconstructed from the barycentrics.
    pub(super) p: Vec3s,
    /// Geometric normal on the side the ray came from.
    pub(super) ng: Vec3s,
    /// Shading normal on the viewer's side.
    pub(super) ns: Vec3s,
    /// Unit direction towards the viewer.
    pub(super) v: Vec3s,
    /// Whether the ray met the front (winding) side.
    pub(super) front: Mask,
    /// How far spawned rays start off the surface (`shading::offset_distance`).
    pub(super) offset: F32s,
    /// Barycentrics `(1 − u − v, u, v)`.
    pub(super) b: [F32s; 3],
    /// The hit triangle's vertex indices.
    pub(super) tri: [[u32; 3]; LANES],
    /// The hit mesh.
    pub(super) mesh: [u32; LANES],
    /// The hit triangle's index in its mesh.
    pub(super) prim: [u32; LANES],
    /// Its material.
    pub(super) material: [u32; LANES],
    /// Whether every lane in use has the same material.
    pub(super) one_material: bool,
    /// The paths' weights.
    pub(super) weight: F32s,
    /// The paths' pixels.
    pub(super) pixel: [u32; LANES],
    /// The paths' keys.
    pub(super) key: [u64; LANES],
}

impl Default for SurfaceLanes {
    fn default() -> Self {
        let zero = Vec3s::splat(Vec3::ZERO);
        Self {
            n: 0,
            live: Mask::splat(false),
            ray: [0; LANES],
            p: zero,
            ng: zero,
            ns: zero,
            v: zero,
            front: Mask::splat(false),
            offset: F32s::splat(0.0),
            b: [F32s::splat(0.0); 3],
            tri: [[0; 3]; LANES],
            mesh: [0; LANES],
            prim: [0; LANES],
            material: [0; LANES],
            one_material: false,
            weight: F32s::splat(0.0),
            pixel: [0; LANES],
            key: [0; LANES],
        }
    }
}

/// One light's contribution at every lane of a [`SurfaceLanes`]: radiance where `lit`, and
/// the light's point, the target of the shadow ray when it casts shadows.
#[derive(Clone, Copy)]
pub(super) struct Contribution {
    /// The radiance per lane, before saturation (see `saturated`).
    pub(super) radiance: Vec3s,
    /// Lanes it reaches (subject to the shadow ray).
    pub(super) lit: Mask,
    /// Lanes whose radiance needed saturating (counted as non-finite).
    pub(super) saturated: Mask,
    /// The light's point per lane, the shadow ray's target; the unit direction towards the
    /// light when `to_infinity`.
    pub(super) target: Vec3s,
    /// Whether the shadow ray goes to infinity along `target` (a directional light) rather
    /// than to the point `target`.
    pub(super) to_infinity: bool,
    /// Whether a shadow ray decides it.
    pub(super) shadows: bool,
    /// Index of the point light, or [`AREA`].
    pub(super) light: u32,
}

/// A pixel whose camera rays a tile traces.
#[derive(Clone, Copy)]
pub(super) struct CameraPixel {
    /// Its top-left corner on the film, in pixels.
    pub(super) x: f32,
    pub(super) y: f32,
    /// The identity of its first sample, `(row · width + column) · spp`: sample `k` hashes
    /// `id + k`.
    pub(super) id: u64,
    /// Its index within the tile.
    pub(super) pixel: u32,
}

/// Reusable per-thread buffers for tracing tiles.
#[derive(Default)]
pub struct Scratch {
    pub(super) wave: Wave,
    pub(super) next: Wave,
    pub(super) hits: Vec<HitPacket>,
    pub(super) shadows: ShadowQueue,
    /// The pixels whose camera rays the tile traces.
    pub(super) camera_pixels: Vec<CameraPixel>,
    /// The lights' contributions at the lanes being shaded.
    pub(super) contributions: Vec<Contribution>,
    /// Wave indices of the rays that hit something.
    pub(super) hit_rays: Vec<u32>,
    /// The chunks of `hit_rays` shaded together, up to 16 lanes each.
    pub(super) chunks: Vec<std::ops::Range<u32>>,
    /// Parts of waves still to trace, with their depth: the next one to trace last.
    pub(super) pending: Vec<(u32, Wave)>,
    /// Emptied waves kept for reuse (at most [`SPARE_WAVES`]).
    pub(super) spare: Vec<Wave>,
}
