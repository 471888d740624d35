//! The rays every subject traces: the three workloads ([`Workload`]), generated once per scene
//! ([`make_rays`]) and chunked for the threads ([`RaySet`]), each chunk also in packets
//! ([`PacketRays`]); and the scaling of a scene's image to a number of pixels, which sizes
//! both the camera rays and the renders.

use super::CHUNK;
use glam::Vec3;
use std::borrow::Cow;
use whitted::accel::Intersector;
use whitted::embree::raw::RawRays;
use whitted::mesh::procedural::SplitMix64;
use whitted::ray::{lane_masks, Coherence, LaneMask, Ray, RayPacket, LANES};
use whitted::scene::{Camera, CameraFrame, Scene};
use whitted::shading::offset_ray_origin;

/// The three ray sets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Workload {
    /// Camera rays at pixel centres in 4×4 pixel blocks, closest hit, coherent hint.
    Camera,
    /// Cosine-distributed bounce rays from the camera hits, closest hit, incoherent hint.
    Incoherent,
    /// Rays from the camera hits to the scene's first light, occlusion, incoherent hint.
    Shadow,
}

impl Workload {
    /// All three, in report order.
    pub const ALL: [Workload; 3] = [Self::Camera, Self::Incoherent, Self::Shadow];

    /// Short name for tables and CSV.
    pub fn name(self) -> &'static str {
        match self {
            Self::Camera => "camera",
            Self::Incoherent => "incoherent",
            Self::Shadow => "shadow",
        }
    }

    /// The hint the workload's rays are traced with.
    pub fn coherence(self) -> Coherence {
        match self {
            Self::Camera => Coherence::Coherent,
            _ => Coherence::Incoherent,
        }
    }
}

/// One chunk of rays in the wrapper's packets, as [`Mode::Packets`](super::Mode::Packets)
/// reads them: converted once, outside any timing, as raw Embree's rays are ([`RawRays`]),
/// since the renderer generates its rays in packets and never converts them.
pub struct PacketRays {
    /// Ray `i` in lane `i % LANES` of packet `i / LANES`; the last packet may be partial.
    pub packets: Vec<RayPacket>,
    /// The lanes in use of each packet ([`lane_masks`]).
    pub active: Vec<LaneMask>,
    /// How many rays.
    pub len: usize,
}

impl PacketRays {
    /// Packs `rays` in order.
    pub fn new(rays: &[Ray]) -> Self {
        let packets = rays
            .chunks(LANES)
            .map(|c| {
                let mut p = RayPacket::default();
                for (i, r) in c.iter().enumerate() {
                    p.set(i, r);
                }
                p
            })
            .collect();
        Self {
            packets,
            active: lane_masks(rays.len()),
            len: rays.len(),
        }
    }
}

/// The rays of one scene, chunked for the threads.
pub struct RaySet {
    /// Camera-ray image size.
    pub width: u32,
    /// Camera-ray image size.
    pub height: u32,
    chunks: [Vec<Vec<Ray>>; 3],
    packets: [Vec<PacketRays>; 3],
    raw: Option<[Vec<RawRays>; 3]>,
}

impl RaySet {
    /// The chunks of one workload.
    pub(super) fn chunks(&self, w: Workload) -> &[Vec<Ray>] {
        &self.chunks[w as usize]
    }

    /// The chunks of one workload in packets.
    pub(super) fn packet_chunks(&self, w: Workload) -> &[PacketRays] {
        &self.packets[w as usize]
    }

    /// The chunks of one workload in Embree's own layout.
    ///
    /// # Panics
    ///
    /// If the set was made without them (`with_raw = false`).
    pub(super) fn raw_chunks(&self, w: Workload) -> &[RawRays] {
        &self.raw.as_ref().expect("raw rays were made")[w as usize]
    }

    /// How many rays a workload has.
    pub fn count(&self, w: Workload) -> usize {
        self.chunks(w).iter().map(Vec::len).sum()
    }

    /// All rays of a workload, in order.
    pub fn rays(&self, w: Workload) -> Vec<Ray> {
        self.chunks(w).concat()
    }
}

/// A unit vector around `n` with cosine-weighted density.
fn cosine_direction(n: Vec3, rng: &mut SplitMix64) -> Vec3 {
    let (u1, u2) = (rng.next_f32(), rng.next_f32());
    let r = u1.sqrt();
    let phi = std::f32::consts::TAU * u2;
    let (t, b) = n.any_orthonormal_pair();
    (t * (r * phi.cos()) + b * (r * phi.sin()) + n * (1.0 - u1).max(0.0).sqrt()).normalize()
}

/// The image size scaled down (aspect kept, at least 4×4) to at most `max_pixels`.
fn scaled_size(width: u32, height: u32, max_pixels: usize) -> (u32, u32) {
    let s = (max_pixels as f64 / (width as f64 * height as f64))
        .sqrt()
        .min(1.0);
    (
        ((width as f64 * s).round() as u32).max(4),
        ((height as f64 * s).round() as u32).max(4),
    )
}

/// The render size of `scene`: its image scaled down to at most `max_pixels`, or its own
/// size for 0.
pub(super) fn render_size(scene: &Scene, max_pixels: usize) -> (u32, u32) {
    let c = &scene.camera;
    if max_pixels == 0 {
        (c.width, c.height)
    } else {
        scaled_size(c.width, c.height, max_pixels)
    }
}

/// `scene` with its image scaled down to at most `max_pixels`; borrowed unchanged for 0 (the
/// scene's own resolution, the default), so that no mesh is copied.
pub(super) fn scaled(scene: &Scene, max_pixels: usize) -> Cow<'_, Scene> {
    if max_pixels == 0 {
        return Cow::Borrowed(scene);
    }
    let mut s = scene.clone();
    (s.camera.width, s.camera.height) = render_size(scene, max_pixels);
    Cow::Owned(s)
}

/// Rays through the pixel centres of a `width`×`height` image, in 4×4 pixel blocks (so that a
/// 16-ray packet is one block).
fn camera_rays(frame: &CameraFrame, width: u32, height: u32) -> Vec<Ray> {
    let mut camera = Vec::with_capacity((width * height) as usize);
    for by in (0..height).step_by(4) {
        for bx in (0..width).step_by(4) {
            for y in by..(by + 4).min(height) {
                for x in bx..(bx + 4).min(width) {
                    camera.push(frame.ray(x as f32 + 0.5, y as f32 + 0.5));
                }
            }
        }
    }
    camera
}

/// From every camera ray's hit (found with `reference`), one cosine-distributed bounce ray
/// and one shadow ray to the first light (or, without lights, to a point above the scene).
fn secondary_rays(
    scene: &Scene,
    camera: &[Ray],
    reference: &dyn Intersector,
    seed: u64,
) -> (Vec<Ray>, Vec<Ray>) {
    let mut hits = vec![None; camera.len()];
    reference.intersect_batch(camera, &mut hits, Coherence::Coherent);
    let bounds = scene.bounds();
    let light = scene.lights.first().map(|l| l.position).unwrap_or_else(|| {
        let (lo, hi) = bounds.unwrap_or((Vec3::ZERO, Vec3::ONE));
        (lo + hi) * 0.5 + Vec3::Y * (hi - lo).length()
    });
    let mut rng = SplitMix64(seed);
    let scene_scale = bounds.map_or(0.0, |(lo, hi)| lo.abs().max(hi.abs()).max_element());
    let (mut incoherent, mut shadow) = (Vec::new(), Vec::new());
    for (r, h) in camera.iter().zip(&hits) {
        let Some(h) = h else { continue };
        let n = if h.normal.dot(r.dir) > 0.0 {
            -h.normal
        } else {
            h.normal
        };
        // The hit triangle's vertices are not at hand here, and `origin + t·dir` is off by
        // an error proportional to t: 256 · ε of the scene's largest coordinate (256 to 512
        // of its ulps) covers both.
        let o = offset_ray_origin(r.at(h.t), n, scene_scale * 256.0 * f32::EPSILON);
        incoherent.push(Ray::new(o, cosine_direction(n, &mut rng)));
        shadow.push(Ray::shadow_to(o, light));
    }
    (incoherent, shadow)
}

/// Generates the three ray sets of `scene`: camera rays through the pixel centres of the
/// scene's camera scaled down to at most `max_camera_rays` pixels (aspect kept), in 4×4 pixel
/// blocks; and from every camera hit (found with `reference`), one cosine-distributed bounce
/// ray and one shadow ray to the first light (or, without lights, to a point above the scene).
/// Every chunk is also put in packets for the wrapper's packet calls; with `with_raw`, also
/// converted to Embree's layout for raw Embree.
/// The same seed gives the same rays; `None` when the camera is degenerate.
pub fn make_rays(
    scene: &Scene,
    max_camera_rays: usize,
    reference: &dyn Intersector,
    seed: u64,
    with_raw: bool,
) -> Option<RaySet> {
    let cam = &scene.camera;
    let (width, height) = scaled_size(cam.width, cam.height, max_camera_rays);
    let frame = Camera {
        width,
        height,
        ..*cam
    }
    .frame()?;
    let camera = camera_rays(&frame, width, height);
    let (incoherent, shadow) = secondary_rays(scene, &camera, reference, seed);
    let chunk = |v: Vec<Ray>| -> Vec<Vec<Ray>> { v.chunks(CHUNK).map(<[Ray]>::to_vec).collect() };
    let chunks = [chunk(camera), chunk(incoherent), chunk(shadow)];
    let packets = chunks
        .each_ref()
        .map(|c| c.iter().map(|c| PacketRays::new(c)).collect());
    let raw = with_raw.then(|| {
        chunks
            .each_ref()
            .map(|c| c.iter().map(|c| RawRays::new(c)).collect())
    });
    Some(RaySet {
        width,
        height,
        chunks,
        packets,
        raw,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cosine_directions_are_in_the_hemisphere() {
        let mut rng = SplitMix64(1);
        let n = Vec3::new(0.3, -0.5, 0.8).normalize();
        let mut mean_cos = 0.0;
        for _ in 0..4000 {
            let d = cosine_direction(n, &mut rng);
            assert!((d.length() - 1.0).abs() < 1e-4);
            assert!(d.dot(n) >= -1e-6);
            mean_cos += d.dot(n) / 4000.0;
        }
        // E[cos θ] = 2/3 for a cosine-weighted hemisphere.
        assert!((mean_cos - 2.0 / 3.0).abs() < 0.02, "{mean_cos}");
    }
}
