//! The raw-Embree ceiling for benchmarks: a scene built and queried with plain Embree calls,
//! none of the wrapper's types ([`Device`](super::Device), [`CommittedScene`](super::CommittedScene),
//! [`Ray`], [`Hit`](crate::Hit)) on the query path.
//!
//! The benchmark harness pushes the same rays through the safe wrapper and through this
//! module; the ratio is the wrapper's overhead. To make this the honest ceiling, the rays are
//! converted to Embree's own layout once, outside the timed loop ([`RawRays`]), and a query
//! pass does only what a C program must do: copy the pristine ray into the struct Embree
//! overwrites, call `rtcIntersect1/16` or `rtcOccluded1/16`, and read the result (summed into a
//! [`RawTally`] so that the work cannot be optimised away). Structs come from [`sys`], whose
//! layouts match the installed headers; never from `embree4-sys`, whose 4.2-sized structs
//! Embree 4.3 writes past.

use super::{sys, Error, ErrorCode, Result};
use crate::mesh::{validate_triangles, Geometry};
use crate::ray::{Coherence, Ray};
use std::os::raw::c_int;
use std::time::{Duration, Instant};

/// A 16-lane `valid` mask, aligned as `rtcIntersect16` requires.
#[repr(C, align(64))]
#[derive(Clone, Copy)]
struct Valid16([c_int; 16]);

/// Rays in Embree's own layouts, ready to be copied into the query structs.
pub struct RawRays {
    /// One `RTCRayHit` per ray, hit fields set to "no hit".
    single: Vec<sys::RTCRayHit>,
    /// 16 rays per packet in input order; the last packet may be partial.
    packets: Vec<sys::RTCRayHit16>,
    /// The lanes in use per packet.
    valid: Vec<Valid16>,
}

impl RawRays {
    /// Converts `rays` (done once, outside any timing).
    pub fn new(rays: &[Ray]) -> Self {
        let single = rays
            .iter()
            .map(|r| sys::RTCRayHit {
                // Conversion happens once, outside any timing: sharing it costs the ceiling nothing.
                ray: super::committed::to_rtc_ray(r),
                hit: sys::RTCHit {
                    geomID: sys::RTC_INVALID_GEOMETRY_ID,
                    ..Default::default()
                },
            })
            .collect();
        let mut packets = Vec::with_capacity(rays.len().div_ceil(16));
        let mut valid = Vec::with_capacity(rays.len().div_ceil(16));
        for chunk in rays.chunks(16) {
            let mut p = sys::RTCRayHit16::default();
            let mut v = Valid16([0; 16]);
            for (i, r) in chunk.iter().enumerate() {
                v.0[i] = -1;
                p.ray.org_x[i] = r.origin.x;
                p.ray.org_y[i] = r.origin.y;
                p.ray.org_z[i] = r.origin.z;
                p.ray.tnear[i] = r.tmin;
                p.ray.dir_x[i] = r.dir.x;
                p.ray.dir_y[i] = r.dir.y;
                p.ray.dir_z[i] = r.dir.z;
                p.ray.tfar[i] = r.tmax;
                p.ray.mask[i] = u32::MAX;
                p.hit.geomID[i] = sys::RTC_INVALID_GEOMETRY_ID;
            }
            packets.push(p);
            valid.push(v);
        }
        Self {
            single,
            packets,
            valid,
        }
    }

    /// How many rays.
    pub fn len(&self) -> usize {
        self.single.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.single.is_empty()
    }
}

/// What a raw pass found: enough to check it against the wrapper, and to keep the compiler
/// from discarding the queries.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RawTally {
    /// Rays that hit (closest-hit queries) or were occluded (occlusion queries).
    pub hits: u64,
    /// Sum of hit distances (closest-hit queries only).
    pub t_sum: f64,
}

impl RawTally {
    /// Adds another tally.
    pub fn add(&mut self, o: RawTally) {
        self.hits += o.hits;
        self.t_sum += o.t_sum;
    }
}

/// An Embree device and one committed scene, made and released with raw calls.
pub struct RawScene {
    device: sys::RTCDevice,
    scene: sys::RTCScene,
    build_time: Duration,
}

// SAFETY: a committed Embree scene may be queried from any number of threads at once
// (Embree's rule for `rtcIntersect*`/`rtcOccluded*`); `RawScene` never modifies it after
// `build` returns, and devices are thread-safe.
unsafe impl Send for RawScene {}
// SAFETY: as above: `&RawScene` only allows queries of the committed scene.
unsafe impl Sync for RawScene {}

impl Drop for RawScene {
    fn drop(&mut self) {
        // SAFETY: both handles were created by `build` and are owned once; null handles
        // (a failed build) are skipped. The scene goes before the device.
        unsafe {
            if !self.scene.is_null() {
                sys::rtcReleaseScene(self.scene);
            }
            if !self.device.is_null() {
                sys::rtcReleaseDevice(self.device);
            }
        }
    }
}

impl RawScene {
    /// Builds one triangle geometry per mesh with the given quality and robust flag, on a new
    /// device with Embree's default configuration. Meshes are validated first (Embree does
    /// not check buffers).
    pub fn build(
        meshes: &[Geometry<'_>],
        quality: super::BuildQuality,
        robust: bool,
    ) -> Result<Self> {
        for m in meshes {
            validate_triangles(m.name, m.positions, m.triangles)?;
        }
        // SAFETY: a null config asks for the defaults.
        let device = unsafe { sys::rtcNewDevice(std::ptr::null()) };
        // Owned from here on, so that every early return releases what exists.
        let mut me = Self {
            device,
            scene: std::ptr::null_mut(),
            build_time: Duration::ZERO,
        };
        if device.is_null() {
            return Err(raw_error("rtcNewDevice", std::ptr::null_mut()));
        }
        // SAFETY: live device.
        me.scene = unsafe { sys::rtcNewScene(device) };
        if me.scene.is_null() {
            return Err(raw_error("rtcNewScene", device));
        }
        let mut geometries = Vec::with_capacity(meshes.len());
        for m in meshes {
            match attach_filled_geometry(device, me.scene, m) {
                Ok(g) => geometries.push(g),
                Err(e) => {
                    release_all(&geometries);
                    return Err(e);
                }
            }
        }
        me.build_time = me.commit(&geometries, quality, robust)?;
        Ok(me)
    }

    /// Commits the geometries and the scene with the build settings, timed like the
    /// wrapper's `commit`; releases our references to the geometries (the scene holds its
    /// own).
    fn commit(
        &mut self,
        geometries: &[sys::RTCGeometry],
        quality: super::BuildQuality,
        robust: bool,
    ) -> Result<Duration> {
        let q = quality.raw();
        let start = Instant::now();
        for &g in geometries {
            // SAFETY: live geometries with filled buffers; the scene holds its own references,
            // so ours are released here.
            unsafe {
                sys::rtcSetGeometryBuildQuality(g, q);
                sys::rtcCommitGeometry(g);
                sys::rtcReleaseGeometry(g);
            }
        }
        let scene_flags = super::SceneFlags {
            robust,
            compact: false,
        }
        .raw();
        // SAFETY: live scene with committed geometries, modified only here.
        unsafe {
            sys::rtcSetSceneFlags(self.scene, scene_flags);
            sys::rtcSetSceneBuildQuality(self.scene, q);
            sys::rtcCommitScene(self.scene);
        }
        let build_time = start.elapsed();
        // SAFETY: live device; reads and clears this thread's error code.
        let code = unsafe { sys::rtcGetDeviceError(self.device) };
        if !matches!(code, sys::RTCError::NONE) {
            return Err(raw_error("rtcCommitScene", self.device));
        }
        Ok(build_time)
    }

    /// Time of the geometry commits and `rtcCommitScene` (what the wrapper's commit times).
    pub fn build_time(&self) -> Duration {
        self.build_time
    }

    /// `rtcIntersect1` per ray with null arguments (what the wrapper's single-ray
    /// `intersect` does).
    pub fn intersect1(&self, rays: &RawRays) -> RawTally {
        let mut tally = RawTally::default();
        let mut rh = sys::RTCRayHit::default();
        for r in &rays.single {
            rh.ray = r.ray;
            rh.hit.geomID = sys::RTC_INVALID_GEOMETRY_ID;
            // SAFETY: committed scene; `rh` has the installed layout and alignment; null
            // arguments mean Embree's defaults.
            unsafe { sys::rtcIntersect1(self.scene, &mut rh, std::ptr::null_mut()) };
            if rh.hit.geomID != sys::RTC_INVALID_GEOMETRY_ID {
                tally.hits += 1;
                tally.t_sum += rh.ray.tfar as f64;
            }
        }
        tally
    }

    /// `rtcIntersect16` per 16 rays (input order) with the coherence hint as query flags
    /// (what the wrapper's batched `intersect_batch` does).
    pub fn intersect16(&self, rays: &RawRays, coherence: Coherence) -> RawTally {
        let mut args = sys::intersect_arguments(super::settings::coherence_flags(coherence));
        let mut tally = RawTally::default();
        let mut rh = sys::RTCRayHit16::default();
        for (p, v) in rays.packets.iter().zip(&rays.valid) {
            // What a C caller writes per packet: the ray inputs and "no hit"; Embree fills in
            // the rest of the hit.
            rh.ray = p.ray;
            rh.hit.geomID = [sys::RTC_INVALID_GEOMETRY_ID; 16];
            // SAFETY: committed scene; `rh` has the installed layout and 64-byte alignment,
            // `v` is aligned to 64 bytes and masks off unused lanes; `args` is initialised as
            // the header's `rtcInitIntersectArguments` does.
            unsafe { sys::rtcIntersect16(v.0.as_ptr(), self.scene, &mut rh, &mut args) };
            for i in 0..16 {
                if v.0[i] != 0 && rh.hit.geomID[i] != sys::RTC_INVALID_GEOMETRY_ID {
                    tally.hits += 1;
                    tally.t_sum += rh.ray.tfar[i] as f64;
                }
            }
        }
        tally
    }

    /// `rtcOccluded1` per ray with null arguments (the wrapper's single-ray `occluded`).
    pub fn occluded1(&self, rays: &RawRays) -> RawTally {
        let mut tally = RawTally::default();
        for r in &rays.single {
            let mut ray = r.ray;
            // SAFETY: committed scene; installed layout and alignment; default arguments.
            unsafe { sys::rtcOccluded1(self.scene, &mut ray, std::ptr::null_mut()) };
            tally.hits += u64::from(ray.tfar == f32::NEG_INFINITY);
        }
        tally
    }

    /// `rtcOccluded16` per 16 rays with the coherence hint (the wrapper's `occluded_batch`).
    pub fn occluded16(&self, rays: &RawRays, coherence: Coherence) -> RawTally {
        let mut args = sys::occluded_arguments(super::settings::coherence_flags(coherence));
        let mut tally = RawTally::default();
        for (p, v) in rays.packets.iter().zip(&rays.valid) {
            let mut ray = p.ray;
            // SAFETY: as in `intersect16`, for the ray part of the packet.
            unsafe { sys::rtcOccluded16(v.0.as_ptr(), self.scene, &mut ray, &mut args) };
            for i in 0..16 {
                tally.hits += u64::from(v.0[i] != 0 && ray.tfar[i] == f32::NEG_INFINITY);
            }
        }
        tally
    }
}

/// A new triangle geometry on `device` holding a copy of the validated mesh `m`, attached to
/// `scene`. The caller owns the returned reference.
fn attach_filled_geometry(
    device: sys::RTCDevice,
    scene: sys::RTCScene,
    m: &Geometry<'_>,
) -> Result<sys::RTCGeometry> {
    // SAFETY: live device, valid geometry type.
    let g = unsafe { sys::rtcNewGeometry(device, sys::RTCGeometryType::TRIANGLE) };
    if g.is_null() {
        return Err(raw_error("rtcNewGeometry", device));
    }
    // SAFETY: live geometry; Embree allocates the buffers (with the padding its 16-byte
    // vertex loads need) and returns them or null. The validated mesh gives the counts; the
    // copies fill exactly the allocated items. The scene takes its own reference on attach.
    unsafe {
        let vb = sys::rtcSetNewGeometryBuffer(
            g,
            sys::RTCBufferType::VERTEX,
            0,
            sys::RTCFormat::FLOAT3,
            12,
            m.positions.len(),
        ) as *mut [f32; 3];
        let ib = sys::rtcSetNewGeometryBuffer(
            g,
            sys::RTCBufferType::INDEX,
            0,
            sys::RTCFormat::UINT3,
            12,
            m.triangles.len(),
        ) as *mut [u32; 3];
        if vb.is_null() || ib.is_null() {
            sys::rtcReleaseGeometry(g);
            return Err(raw_error("rtcSetNewGeometryBuffer", device));
        }
        for (i, p) in m.positions.iter().enumerate() {
            vb.add(i).write([p.x, p.y, p.z]);
        }
        for (i, t) in m.triangles.iter().enumerate() {
            ib.add(i).write(*t);
        }
        sys::rtcAttachGeometry(scene, g);
    }
    Ok(g)
}

/// Releases our references to geometries on an early return.
fn release_all(geometries: &[sys::RTCGeometry]) {
    for &g in geometries {
        // SAFETY: each handle came from `rtcNewGeometry` and our reference is released once.
        unsafe { sys::rtcReleaseGeometry(g) };
    }
}

/// The pending error of `device` (or of device creation, when null) as a typed error.
fn raw_error(call: &'static str, device: sys::RTCDevice) -> Error {
    // SAFETY: `device` is live or null (which asks about device creation).
    let code = unsafe { sys::rtcGetDeviceError(device) };
    Error::Embree {
        call,
        code: ErrorCode::from_raw(code).unwrap_or(ErrorCode::Unknown),
        message: "reported by the raw benchmark path (no error callback installed)".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::embree::{Device, SceneBuilder};
    use crate::mesh::procedural::{scattered_rays, scattered_spheres};
    use glam::Vec3;

    /// The raw path finds what the wrapper finds, single and packet, hit and occluded.
    #[test]
    fn raw_queries_agree_with_the_wrapper() {
        let mesh = scattered_spheres(20, 2, 3);
        let geoms = [Geometry {
            filter: None,
            name: "spheres",
            positions: &mesh.positions,
            triangles: &mesh.triangles,
        }];
        let raw = RawScene::build(&geoms, super::super::BuildQuality::Medium, false).unwrap();
        let mut builder = SceneBuilder::new(&Device::new().unwrap()).unwrap();
        builder
            .attach_triangle_mesh("spheres", &mesh.positions, &mesh.triangles)
            .unwrap();
        let wrapped = builder.commit().unwrap();
        // 1003 rays: the last packet is partial.
        let rays = scattered_rays(1003, 9);
        let rr = RawRays::new(&rays);
        assert_eq!(rr.len(), 1003);
        let mut hits = vec![None; rays.len()];
        wrapped.intersect_batch(&rays, &mut hits, Coherence::Incoherent);
        let n_hits = hits.iter().flatten().count() as u64;
        let t_sum: f64 = hits.iter().flatten().map(|h| h.t as f64).sum();
        let mut occ = vec![false; rays.len()];
        wrapped.occluded_batch(&rays, &mut occ, Coherence::Incoherent);
        let n_occ = occ.iter().filter(|&&b| b).count() as u64;
        assert!(n_hits > 30 && n_hits < 1003, "{n_hits}");
        for tally in [
            raw.intersect1(&rr),
            raw.intersect16(&rr, Coherence::Incoherent),
        ] {
            assert_eq!(tally.hits, n_hits);
            assert!((tally.t_sum - t_sum).abs() < 1e-3 * t_sum.max(1.0));
        }
        assert_eq!(raw.occluded1(&rr).hits, n_occ);
        assert_eq!(raw.occluded16(&rr, Coherence::Coherent).hits, n_occ);
        assert!(raw.build_time() > Duration::ZERO);
    }

    #[test]
    fn raw_build_rejects_bad_meshes() {
        let p = [Vec3::ZERO, Vec3::X, Vec3::Y];
        let bad = [Geometry {
            filter: None,
            name: "bad",
            positions: &p,
            triangles: &[[0, 1, 7]],
        }];
        assert!(matches!(
            RawScene::build(&bad, super::super::BuildQuality::Low, true),
            Err(Error::InvalidMesh(_))
        ));
    }
}
