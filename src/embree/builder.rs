//! The editable scene, [`SceneBuilder`]: owned Embree handles, validated meshes in, a
//! [`CommittedScene`] out.

use super::committed::CommittedScene;
use super::settings::{BuildQuality, PacketWidth, SceneFlags};
use super::sys;
use super::{Device, Result};
use crate::mesh::filter::GuardedFilter;
use crate::mesh::{validate_triangles, HitFilter};
use glam::Vec3;
use std::cell::Cell;
use std::marker::PhantomData;
use std::sync::Arc;
use std::time::Instant;

/// Owns an `RTCScene` reference.
pub(super) struct SceneHandle(pub(super) sys::RTCScene);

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
    /// The id Embree gave each of `geometries`.
    ids: Vec<u32>,
    /// The filters whose addresses the geometries hold as user data: kept alive here, then
    /// by the committed scene.
    filters: Vec<Arc<GuardedFilter>>,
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
            ids: Vec::new(),
            filters: Vec::new(),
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
        self.ids.push(id);
        self.triangles += triangles.len();
        Ok(id)
    }

    /// Installs `filter` on the geometry `id` (as [`attach_triangle_mesh`] returned it) for
    /// both closest-hit and occlusion queries: a candidate hit it rejects is passed through.
    /// `name` names the geometry in [`CommittedScene::filter_failures`]. Geometries without
    /// a filter have none installed and pay nothing.
    ///
    /// [`attach_triangle_mesh`]: SceneBuilder::attach_triangle_mesh
    pub fn set_hit_filter(
        &mut self,
        id: u32,
        name: &str,
        filter: Arc<dyn HitFilter>,
    ) -> Result<()> {
        let Some(k) = self.ids.iter().position(|&g| g == id) else {
            return Err(super::Error::Embree {
                call: "rtcSetGeometryUserData",
                code: super::ErrorCode::InvalidArgument,
                message: format!("no geometry {id} in this scene"),
            });
        };
        let guarded = Arc::new(GuardedFilter::new(name, filter));
        let g = self.geometries[k].0;
        // SAFETY: live geometry owned by this builder, not yet committed. The user pointer
        // is the `GuardedFilter` inside `guarded`, which `self.filters` and then the
        // committed scene keep alive while the scene exists (it is released first); the
        // callback only reads it through `&`, and it is `Sync`.
        unsafe {
            sys::rtcSetGeometryUserData(g, Arc::as_ptr(&guarded) as *mut std::os::raw::c_void);
            sys::rtcSetGeometryIntersectFilterFunction(g, Some(super::filter::filter_callback));
            sys::rtcSetGeometryOccludedFilterFunction(g, Some(super::filter::filter_callback));
        }
        self.device.check("rtcSetGeometryIntersectFilterFunction")?;
        self.filters.push(guarded);
        Ok(())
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
            filters: self.filters,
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
