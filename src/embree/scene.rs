//! Scenes: the editable [`SceneBuilder`] and the immutable, queryable [`CommittedScene`].

use super::sys;
use super::{Device, Result};
use crate::mesh::validate_triangles;
use crate::ray::{Coherence, Hit, Ray};
use glam::Vec3;
use std::cell::Cell;
use std::marker::PhantomData;
use std::os::raw::c_int;
use std::time::{Duration, Instant};

/// Embree's BVH build quality.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum BuildQuality {
    /// Fastest build (Morton code builder), slower traversal.
    Low,
    /// Embree's default: binned SAH.
    #[default]
    Medium,
    /// Spatial splits: slowest build, fastest traversal (no effect with `robust`).
    High,
}

crate::names::named_enum!(BuildQuality, "Embree build quality", [
    Low => "low",
    Medium => "medium",
    High => "high",
]);

impl BuildQuality {
    pub(super) fn raw(self) -> sys::RTCBuildQuality {
        match self {
            Self::Low => sys::RTCBuildQuality::LOW,
            Self::Medium => sys::RTCBuildQuality::MEDIUM,
            Self::High => sys::RTCBuildQuality::HIGH,
        }
    }
}

/// Embree scene flags.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct SceneFlags {
    /// `RTC_SCENE_FLAG_ROBUST`: a watertight-leaning triangle test and the static builder
    /// (so `BuildQuality::High` has no effect). Costs traversal speed.
    pub robust: bool,
    /// `RTC_SCENE_FLAG_COMPACT`: a smaller, slower layout.
    pub compact: bool,
}

impl SceneFlags {
    pub(super) fn raw(self) -> sys::RTCSceneFlags {
        let mut f = sys::RTCSceneFlags::NONE;
        if self.robust {
            f |= sys::RTCSceneFlags::ROBUST;
        }
        if self.compact {
            f |= sys::RTCSceneFlags::COMPACT;
        }
        f
    }
}

/// How many rays one batched FFI call traces.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PacketWidth {
    /// `rtcIntersect1` / `rtcOccluded1` per ray.
    One,
    /// `rtcIntersect4` / `rtcOccluded4`.
    Four,
    /// `rtcIntersect8` / `rtcOccluded8`.
    Eight,
    /// `rtcIntersect16` / `rtcOccluded16`.
    Sixteen,
}

impl PacketWidth {
    /// The number of lanes.
    pub fn lanes(self) -> usize {
        match self {
            Self::One => 1,
            Self::Four => 4,
            Self::Eight => 8,
            Self::Sixteen => 16,
        }
    }
}

pub(super) fn coherence_flags(c: Coherence) -> sys::RTCRayQueryFlags {
    match c {
        Coherence::Coherent => sys::RTCRayQueryFlags::RTC_RAY_QUERY_FLAG_COHERENT,
        Coherence::Incoherent => sys::RTCRayQueryFlags::RTC_RAY_QUERY_FLAG_INCOHERENT,
    }
}

/// Owns an `RTCScene` reference.
struct SceneHandle(sys::RTCScene);

impl Drop for SceneHandle {
    fn drop(&mut self) {
        // SAFETY: the handle came from a successful `rtcNewScene` and is owned once.
        unsafe { sys::rtcReleaseScene(self.0) };
    }
}

// SAFETY: an Embree scene is not tied to the thread that made it; Embree only forbids
// modifying one scene from several threads at once, which `SceneBuilder` (`&mut self`, not
// `Sync`) rules out.
unsafe impl Send for SceneHandle {}

/// Owns an `RTCGeometry` reference.
struct GeometryHandle(sys::RTCGeometry);

impl Drop for GeometryHandle {
    fn drop(&mut self) {
        // SAFETY: the handle came from a successful `rtcNewGeometry` and is owned once; a scene
        // it is attached to holds its own reference.
        unsafe { sys::rtcReleaseGeometry(self.0) };
    }
}

// SAFETY: as for scenes, a geometry may be used from any thread, never from two at once
// (it lives inside a `SceneBuilder`).
unsafe impl Send for GeometryHandle {}

/// An editable Embree scene. Attach meshes, choose build settings, then [`commit`].
///
/// `Send` but not `Sync`: Embree forbids concurrent modification of a scene.
///
/// [`commit`]: SceneBuilder::commit
pub struct SceneBuilder {
    device: Device,
    scene: SceneHandle,
    geometries: Vec<GeometryHandle>,
    triangles: usize,
    quality: BuildQuality,
    flags: SceneFlags,
    bytes_before: i64,
    _not_sync: PhantomData<Cell<()>>,
}

/// The error for a constructor that returned null without reporting an error through the
/// device's callback: never go on with a null handle.
fn null_handle(call: &'static str) -> super::Error {
    super::Error::Embree {
        call,
        code: super::ErrorCode::Unknown,
        message: "returned a null handle without reporting an error".into(),
    }
}

impl SceneBuilder {
    /// A new, empty scene on `device`.
    pub fn new(device: &Device) -> Result<Self> {
        let bytes_before = device.memory_bytes();
        // SAFETY: `device.raw()` is a live device.
        let raw = unsafe { sys::rtcNewScene(device.raw()) };
        if raw.is_null() {
            device.check("rtcNewScene")?;
            return Err(null_handle("rtcNewScene"));
        }
        let scene = SceneHandle(raw);
        device.check("rtcNewScene")?;
        Ok(Self {
            device: device.clone(),
            scene,
            geometries: Vec::new(),
            triangles: 0,
            quality: BuildQuality::default(),
            flags: SceneFlags::default(),
            bytes_before,
            _not_sync: PhantomData,
        })
    }

    /// Sets the BVH build quality (for the scene and every mesh). Applied at commit.
    pub fn set_build_quality(&mut self, quality: BuildQuality) -> &mut Self {
        self.quality = quality;
        self
    }

    /// Sets the scene flags. Applied at commit.
    pub fn set_flags(&mut self, flags: SceneFlags) -> &mut Self {
        self.flags = flags;
        self
    }

    /// Validates a triangle mesh and attaches it; returns its geometry id (0, 1, 2, ... in
    /// attach order). Invalid meshes give [`super::Error::InvalidMesh`] and reach no Embree call.
    pub fn attach_triangle_mesh(
        &mut self,
        name: &str,
        vertices: &[Vec3],
        triangles: &[[u32; 3]],
    ) -> Result<u32> {
        validate_triangles(name, vertices, triangles)?;
        let dev = &self.device;
        // SAFETY: live device; TRIANGLE is a valid geometry type.
        let raw = unsafe { sys::rtcNewGeometry(dev.raw(), sys::RTCGeometryType::TRIANGLE) };
        if raw.is_null() {
            dev.check("rtcNewGeometry")?;
            return Err(null_handle("rtcNewGeometry"));
        }
        let geometry = GeometryHandle(raw);
        dev.check("rtcNewGeometry")?;

        // SAFETY: live geometry; Embree allocates `vertices.len()` items of 12 bytes (plus the
        // padding for its 16-byte loads) and returns the buffer, or null on error.
        let vb = unsafe {
            sys::rtcSetNewGeometryBuffer(
                geometry.0,
                sys::RTCBufferType::VERTEX,
                0,
                sys::RTCFormat::FLOAT3,
                12,
                vertices.len(),
            )
        } as *mut f32;
        dev.check("rtcSetNewGeometryBuffer(vertex)")?;
        // SAFETY: as above, `triangles.len()` items of three u32.
        let ib = unsafe {
            sys::rtcSetNewGeometryBuffer(
                geometry.0,
                sys::RTCBufferType::INDEX,
                0,
                sys::RTCFormat::UINT3,
                12,
                triangles.len(),
            )
        } as *mut u32;
        dev.check("rtcSetNewGeometryBuffer(index)")?;
        if vb.is_null() || ib.is_null() {
            return Err(super::Error::Embree {
                call: "rtcSetNewGeometryBuffer",
                code: super::ErrorCode::OutOfMemory,
                message: format!("no buffer for mesh '{name}'"),
            });
        }
        // SAFETY: Embree's buffers hold exactly this many floats / u32s, are suitably aligned
        // (Embree aligns to 16 bytes) and are not yet read by anything.
        unsafe {
            std::slice::from_raw_parts_mut(vb, vertices.len() * 3)
                .copy_from_slice(bytemuck_vec3(vertices));
            std::slice::from_raw_parts_mut(ib, triangles.len() * 3)
                .copy_from_slice(triangles.as_flattened());
        }
        // SAFETY: live scene and geometry; the scene is not being modified elsewhere (`&mut`).
        let id = unsafe { sys::rtcAttachGeometry(self.scene.0, geometry.0) };
        dev.check("rtcAttachGeometry")?;
        self.geometries.push(geometry);
        self.triangles += triangles.len();
        Ok(id)
    }

    /// Builds the BVH. Consumes the builder; the result can only be queried.
    pub fn commit(self) -> Result<CommittedScene> {
        let start = Instant::now();
        let dev = &self.device;
        for g in &self.geometries {
            // SAFETY: live geometry, owned by this builder; valid quality.
            unsafe { sys::rtcSetGeometryBuildQuality(g.0, self.quality.raw()) };
            dev.check("rtcSetGeometryBuildQuality")?;
            // SAFETY: live geometry whose buffers are filled.
            unsafe { sys::rtcCommitGeometry(g.0) };
            dev.check("rtcCommitGeometry")?;
        }
        // SAFETY: live scene, modified only here.
        unsafe {
            sys::rtcSetSceneFlags(self.scene.0, self.flags.raw());
            sys::rtcSetSceneBuildQuality(self.scene.0, self.quality.raw());
        }
        dev.check("rtcSetSceneFlags")?;
        // SAFETY: live scene with committed geometries.
        unsafe { sys::rtcCommitScene(self.scene.0) };
        dev.check("rtcCommitScene")?;
        let build_time = start.elapsed();

        let mut b = sys::RTCBounds::default();
        // SAFETY: committed scene; `b` is a valid, aligned RTCBounds.
        unsafe { sys::rtcGetSceneBounds(self.scene.0, &mut b) };
        let packet = match dev.native_packet_widths().last() {
            Some(16) => PacketWidth::Sixteen,
            Some(8) => PacketWidth::Eight,
            Some(4) => PacketWidth::Four,
            _ => PacketWidth::One,
        };
        Ok(CommittedScene {
            memory_bytes: (dev.memory_bytes() - self.bytes_before).max(0) as usize,
            device: self.device,
            scene: self.scene,
            geometries: self.geometries.len(),
            triangles: self.triangles,
            bounds: (
                Vec3::new(b.lower_x, b.lower_y, b.lower_z),
                Vec3::new(b.upper_x, b.upper_y, b.upper_z),
            ),
            packet,
            build_time,
            quality: self.quality,
            flags: self.flags,
        })
    }
}

fn bytemuck_vec3(v: &[Vec3]) -> &[f32] {
    // Vec3 is #[repr(C)] { x, y, z: f32 } with no padding; glam guarantees this layout.
    let arrays: &[[f32; 3]] = glam_as_arrays(v);
    arrays.as_flattened()
}

fn glam_as_arrays(v: &[Vec3]) -> &[[f32; 3]] {
    const _: () = assert!(std::mem::size_of::<Vec3>() == 12 && std::mem::align_of::<Vec3>() == 4);
    // SAFETY: `Vec3` is `#[repr(C)]` with three f32 fields (asserted size and alignment
    // above), so it has the same layout as `[f32; 3]`; the lifetime is carried over.
    unsafe { std::slice::from_raw_parts(v.as_ptr().cast::<[f32; 3]>(), v.len()) }
}

/// A committed, immutable Embree scene. `Send + Sync`: query it from any number of threads.
pub struct CommittedScene {
    // Field order matters for drop: the scene goes before our handle on the device.
    scene: SceneHandle,
    device: Device,
    geometries: usize,
    triangles: usize,
    bounds: (Vec3, Vec3),
    packet: PacketWidth,
    build_time: Duration,
    memory_bytes: usize,
    quality: BuildQuality,
    flags: SceneFlags,
}

// SAFETY: Embree allows `rtcIntersect*`/`rtcOccluded*` on a committed scene from any number
// of threads concurrently ("the scene must be committed ... then it may be traced from
// multiple threads"); `CommittedScene` offers nothing that modifies the scene.
unsafe impl Sync for CommittedScene {}

/// Lanes' `valid` masks must be aligned to the packet size (up to 64 bytes for 16 lanes).
#[repr(C, align(64))]
struct Valid<const N: usize>([c_int; N]);

/// Our ray as Embree's single-ray struct (all lanes of the mask, time 0).
#[inline]
pub(super) fn to_rtc_ray(r: &Ray) -> sys::RTCRay {
    sys::RTCRay {
        org_x: r.origin.x,
        org_y: r.origin.y,
        org_z: r.origin.z,
        tnear: r.tmin,
        dir_x: r.dir.x,
        dir_y: r.dir.y,
        dir_z: r.dir.z,
        time: 0.0,
        tfar: r.tmax,
        mask: u32::MAX,
        id: 0,
        flags: 0,
    }
}

/// Embree's Ng is `(v0 - v1) × (v2 - v0)`, which is `(v1 - v0) × (v2 - v0)` up to sign
/// and length; we return the unit normal of the documented winding (see [`Hit::normal`]).
#[inline]
fn hit_from(t: f32, geom: u32, prim: u32, u: f32, v: f32, ng: Vec3) -> Option<Hit> {
    (geom != sys::RTC_INVALID_GEOMETRY_ID).then(|| Hit {
        t,
        geom_id: geom,
        prim_id: prim,
        u,
        v,
        normal: ng.normalize_or_zero(),
    })
}

macro_rules! packet_fns {
    ($intersect:ident, $occluded:ident, $n:literal, $RayHitN:ty, $RayN:ty, $rtc_i:path, $rtc_o:path) => {
        fn $intersect(
            &self,
            rays: &[Ray],
            out: &mut [Option<Hit>],
            args: &mut sys::RTCIntersectArguments,
        ) {
            let mut rh = <$RayHitN>::default();
            // Embree reads but never writes time, mask and flags: set them once, not per ray.
            rh.ray.mask = [u32::MAX; $n];
            let mut valid = Valid::<$n>([0; $n]);
            for (rays, out) in rays.chunks($n).zip(out.chunks_mut($n)) {
                for (i, r) in rays.iter().enumerate() {
                    valid.0[i] = -1;
                    rh.ray.org_x[i] = r.origin.x;
                    rh.ray.org_y[i] = r.origin.y;
                    rh.ray.org_z[i] = r.origin.z;
                    rh.ray.tnear[i] = r.tmin;
                    rh.ray.dir_x[i] = r.dir.x;
                    rh.ray.dir_y[i] = r.dir.y;
                    rh.ray.dir_z[i] = r.dir.z;
                    rh.ray.tfar[i] = r.tmax;
                }
                rh.hit.geomID = [sys::RTC_INVALID_GEOMETRY_ID; $n];
                for v in &mut valid.0[rays.len()..] {
                    *v = 0;
                }
                // SAFETY: committed scene; `rh` has the installed header's layout and alignment
                // (see build.rs), `valid` is aligned to 64 bytes; inactive lanes are masked off.
                unsafe { $rtc_i(valid.0.as_ptr(), self.scene.0, &mut rh, args) };
                // Normal lengths for all lanes in one loop over the SoA arrays (the compiler
                // vectorises it), instead of one scalar square root per hit.
                let h = &rh.hit;
                let mut rcp = [0f32; $n];
                for i in 0..$n {
                    let l2 = h.Ng_x[i] * h.Ng_x[i] + h.Ng_y[i] * h.Ng_y[i] + h.Ng_z[i] * h.Ng_z[i];
                    rcp[i] = 1.0 / l2.sqrt();
                }
                for (i, o) in out.iter_mut().enumerate() {
                    *o = (h.geomID[i] != sys::RTC_INVALID_GEOMETRY_ID).then(|| {
                        let k = if rcp[i].is_finite() && rcp[i] > 0.0 {
                            rcp[i]
                        } else {
                            0.0
                        };
                        Hit {
                            t: rh.ray.tfar[i],
                            geom_id: h.geomID[i],
                            prim_id: h.primID[i],
                            u: h.u[i],
                            v: h.v[i],
                            normal: Vec3::new(h.Ng_x[i], h.Ng_y[i], h.Ng_z[i]) * k,
                        }
                    });
                }
            }
        }

        fn $occluded(&self, rays: &[Ray], out: &mut [bool], args: &mut sys::RTCOccludedArguments) {
            let mut ray = <$RayN>::default();
            // As above: time, mask and flags are only read by Embree.
            ray.mask = [u32::MAX; $n];
            let mut valid = Valid::<$n>([0; $n]);
            for (rays, out) in rays.chunks($n).zip(out.chunks_mut($n)) {
                for (i, r) in rays.iter().enumerate() {
                    valid.0[i] = -1;
                    ray.org_x[i] = r.origin.x;
                    ray.org_y[i] = r.origin.y;
                    ray.org_z[i] = r.origin.z;
                    ray.tnear[i] = r.tmin;
                    ray.dir_x[i] = r.dir.x;
                    ray.dir_y[i] = r.dir.y;
                    ray.dir_z[i] = r.dir.z;
                    ray.tfar[i] = r.tmax;
                }
                for v in &mut valid.0[rays.len()..] {
                    *v = 0;
                }
                // SAFETY: as for the intersect packet above.
                unsafe { $rtc_o(valid.0.as_ptr(), self.scene.0, &mut ray, args) };
                for (i, o) in out.iter_mut().enumerate() {
                    // Embree sets tfar to -inf for occluded rays.
                    *o = ray.tfar[i] == f32::NEG_INFINITY;
                }
            }
        }
    };
}

impl CommittedScene {
    /// The closest hit along `ray` within `[tmin, tmax]`, or `None`.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let mut rh = sys::RTCRayHit {
            ray: to_rtc_ray(ray),
            hit: sys::RTCHit {
                geomID: sys::RTC_INVALID_GEOMETRY_ID,
                ..Default::default()
            },
        };
        // SAFETY: committed scene; `rh` has the installed layout and 16-byte alignment; null
        // arguments mean Embree's defaults.
        unsafe { sys::rtcIntersect1(self.scene.0, &mut rh, std::ptr::null_mut()) };
        let h = &rh.hit;
        hit_from(
            rh.ray.tfar,
            h.geomID,
            h.primID,
            h.u,
            h.v,
            Vec3::new(h.Ng_x, h.Ng_y, h.Ng_z),
        )
    }

    /// Whether anything blocks `ray` within `[tmin, tmax]`.
    #[inline]
    pub fn occluded(&self, ray: &Ray) -> bool {
        let mut r = to_rtc_ray(ray);
        // SAFETY: committed scene; `r` has the installed layout and alignment.
        unsafe { sys::rtcOccluded1(self.scene.0, &mut r, std::ptr::null_mut()) };
        r.tfar == f32::NEG_INFINITY
    }

    /// Closest hits for many rays, `out[i]` for `rays[i]`, through the widest native packets.
    ///
    /// # Panics
    /// If `rays` and `out` differ in length.
    pub fn intersect_batch(&self, rays: &[Ray], out: &mut [Option<Hit>], coherence: Coherence) {
        self.intersect_batch_width(rays, out, self.packet, coherence);
    }

    /// Occlusion for many rays, `out[i]` for `rays[i]`, through the widest native packets.
    ///
    /// # Panics
    /// If `rays` and `out` differ in length.
    pub fn occluded_batch(&self, rays: &[Ray], out: &mut [bool], coherence: Coherence) {
        self.occluded_batch_width(rays, out, self.packet, coherence);
    }

    /// [`intersect_batch`](Self::intersect_batch) with a chosen packet width.
    pub fn intersect_batch_width(
        &self,
        rays: &[Ray],
        out: &mut [Option<Hit>],
        width: PacketWidth,
        coherence: Coherence,
    ) {
        assert_eq!(
            rays.len(),
            out.len(),
            "intersect_batch: {} rays but {} outputs",
            rays.len(),
            out.len()
        );
        let mut args = sys::intersect_arguments(coherence_flags(coherence));
        match width {
            PacketWidth::One => {
                for (r, o) in rays.iter().zip(out) {
                    *o = self.intersect_with(r, &mut args);
                }
            }
            PacketWidth::Four => self.intersect4(rays, out, &mut args),
            PacketWidth::Eight => self.intersect8(rays, out, &mut args),
            PacketWidth::Sixteen => self.intersect16(rays, out, &mut args),
        }
    }

    /// [`occluded_batch`](Self::occluded_batch) with a chosen packet width.
    pub fn occluded_batch_width(
        &self,
        rays: &[Ray],
        out: &mut [bool],
        width: PacketWidth,
        coherence: Coherence,
    ) {
        assert_eq!(
            rays.len(),
            out.len(),
            "occluded_batch: {} rays but {} outputs",
            rays.len(),
            out.len()
        );
        let mut args = sys::occluded_arguments(coherence_flags(coherence));
        match width {
            PacketWidth::One => {
                for (r, o) in rays.iter().zip(out) {
                    let mut ray = to_rtc_ray(r);
                    // SAFETY: committed scene; installed layout; `args` initialised as the
                    // header's `rtcInitOccludedArguments` does.
                    unsafe { sys::rtcOccluded1(self.scene.0, &mut ray, &mut args) };
                    *o = ray.tfar == f32::NEG_INFINITY;
                }
            }
            PacketWidth::Four => self.occluded4(rays, out, &mut args),
            PacketWidth::Eight => self.occluded8(rays, out, &mut args),
            PacketWidth::Sixteen => self.occluded16(rays, out, &mut args),
        }
    }

    #[inline]
    fn intersect_with(&self, ray: &Ray, args: &mut sys::RTCIntersectArguments) -> Option<Hit> {
        let mut rh = sys::RTCRayHit {
            ray: to_rtc_ray(ray),
            hit: sys::RTCHit {
                geomID: sys::RTC_INVALID_GEOMETRY_ID,
                ..Default::default()
            },
        };
        // SAFETY: committed scene; installed layout; initialised arguments.
        unsafe { sys::rtcIntersect1(self.scene.0, &mut rh, args) };
        let h = &rh.hit;
        hit_from(
            rh.ray.tfar,
            h.geomID,
            h.primID,
            h.u,
            h.v,
            Vec3::new(h.Ng_x, h.Ng_y, h.Ng_z),
        )
    }

    packet_fns!(
        intersect4,
        occluded4,
        4,
        sys::RTCRayHit4,
        sys::RTCRay4,
        sys::rtcIntersect4,
        sys::rtcOccluded4
    );
    packet_fns!(
        intersect8,
        occluded8,
        8,
        sys::RTCRayHit8,
        sys::RTCRay8,
        sys::rtcIntersect8,
        sys::rtcOccluded8
    );
    packet_fns!(
        intersect16,
        occluded16,
        16,
        sys::RTCRayHit16,
        sys::RTCRay16,
        sys::rtcIntersect16,
        sys::rtcOccluded16
    );

    /// The raw `RTCScene` handle, for code that measures the raw API against this wrapper.
    /// It stays valid while `self` lives; using it is as unsafe as the C API.
    pub fn as_raw(&self) -> sys::RTCScene {
        self.scene.0
    }

    /// The packet width the batched queries use by default (the widest native one).
    pub fn packet_width(&self) -> PacketWidth {
        self.packet
    }

    /// Number of meshes.
    pub fn geometry_count(&self) -> usize {
        self.geometries
    }

    /// Number of triangles over all meshes.
    pub fn triangle_count(&self) -> usize {
        self.triangles
    }

    /// Axis-aligned bounds `(lower, upper)` as Embree computed them.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.bounds
    }

    /// Wall-clock time of the commit (the BVH build).
    pub fn build_time(&self) -> Duration {
        self.build_time
    }

    /// Bytes Embree allocated for this scene (geometry buffers and BVH), from the device's
    /// memory monitor.
    pub fn memory_bytes(&self) -> usize {
        self.memory_bytes
    }

    /// The build quality it was committed with.
    pub fn build_quality(&self) -> BuildQuality {
        self.quality
    }

    /// The flags it was committed with.
    pub fn flags(&self) -> SceneFlags {
        self.flags
    }

    /// The device the scene lives on.
    pub fn device(&self) -> &Device {
        &self.device
    }
}
