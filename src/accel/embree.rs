//! The Embree backend: one Embree geometry per mesh in a committed scene, queried through the
//! safe wrapper, with batches going through Embree's widest native packets and ray packets
//! through 16-wide ones.

use super::{
    AccelError, BuildStats, Coherence, EmbreeOptions, Geometry, Hit, HitPacket, Intersector,
    LaneMask, Ray, RayPacket,
};
use crate::embree::{CommittedScene, Device, SceneBuilder, SceneFlags};

/// An Embree scene behind the [`Intersector`] trait.
pub struct EmbreeBackend {
    scene: CommittedScene,
    name: String,
}

impl EmbreeBackend {
    /// Builds a scene on a new device with the given quality and robust flag.
    pub fn build(options: EmbreeOptions, meshes: &[Geometry<'_>]) -> Result<Self, AccelError> {
        Self::build_on(&Device::new()?, options, meshes)
    }

    /// Builds a scene on an existing device.
    pub fn build_on(
        device: &Device,
        options: EmbreeOptions,
        meshes: &[Geometry<'_>],
    ) -> Result<Self, AccelError> {
        let mut b = SceneBuilder::new(device)?;
        for m in meshes {
            b.attach_triangle_mesh(m.name, m.positions, m.triangles)?;
        }
        b.set_build_quality(options.quality).set_flags(SceneFlags {
            robust: options.robust,
            compact: false,
        });
        let scene = b.commit()?;
        let name = if options.robust {
            "embree-robust".into()
        } else {
            "embree".into()
        };
        Ok(Self { scene, name })
    }

    /// The committed scene, for callers that want the wrapper's extra controls.
    pub fn scene(&self) -> &CommittedScene {
        &self.scene
    }
}

impl Intersector for EmbreeBackend {
    fn name(&self) -> &str {
        &self.name
    }

    fn stats(&self) -> BuildStats {
        BuildStats {
            build_time: self.scene.build_time(),
            memory_bytes: self.scene.memory_bytes(),
            triangles: self.scene.triangle_count(),
        }
    }

    #[inline]
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        self.scene.intersect(ray)
    }

    #[inline]
    fn occluded(&self, ray: &Ray) -> bool {
        self.scene.occluded(ray)
    }

    fn intersect_batch(&self, rays: &[Ray], out: &mut [Option<Hit>], coherence: Coherence) {
        self.scene.intersect_batch(rays, out, coherence);
    }

    fn occluded_batch(&self, rays: &[Ray], out: &mut [bool], coherence: Coherence) {
        self.scene.occluded_batch(rays, out, coherence);
    }

    /// One `rtcIntersect16` per packet ([`CommittedScene::intersect_packets`]).
    fn intersect_packets(
        &self,
        rays: &[RayPacket],
        n: usize,
        hits: &mut [HitPacket],
        coherence: Coherence,
    ) {
        self.scene.intersect_packets(rays, n, hits, coherence);
    }

    /// One `rtcOccluded16` per packet ([`CommittedScene::occluded_packets`]).
    fn occluded_packets(
        &self,
        rays: &[RayPacket],
        active: &[LaneMask],
        occluded: &mut [LaneMask],
        coherence: Coherence,
    ) {
        self.scene
            .occluded_packets(rays, active, occluded, coherence);
    }
}
