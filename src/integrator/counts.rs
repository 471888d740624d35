//! Exact counts of the rays a render traced, by kind: each tile reports its own, the render
//! sums them.

/// Rays traced, by kind, counted exactly.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RayCounts {
    /// Primary rays from the camera that were traced.
    pub camera: u64,
    /// Camera rays resolved without tracing: no triangle's image covers their 4×4 pixel
    /// block (`integrator::coverage`), so they provably miss. `camera + camera_culled` is
    /// width × height × samples.
    pub camera_culled: u64,
    /// Shadow rays, per light (index as in `Scene::lights`).
    pub shadow: Vec<u64>,
    /// Shadow rays towards area-light samples (or their point approximations).
    pub area_shadow: u64,
    /// Mirror reflection rays (including those that total internal reflection produced).
    pub reflection: u64,
    /// Refraction rays.
    pub refraction: u64,
    /// Refractions that turned into reflections (beyond the critical angle).
    pub total_internal_reflections: u64,
    /// Reflection or refraction rays not traced because their weight fell below the cutoff.
    pub cut_off: u64,
    /// Contributions that were not finite and were saturated or dropped before reaching the
    /// film (should stay 0; tests assert it).
    pub nonfinite: u64,
}

impl RayCounts {
    /// Counters for a scene with `lights` lights.
    pub fn new(lights: usize) -> Self {
        Self {
            shadow: vec![0; lights],
            ..Default::default()
        }
    }

    /// Adds another set of counters (same light count) to this one.
    pub fn add(&mut self, o: &RayCounts) {
        self.camera += o.camera;
        self.camera_culled += o.camera_culled;
        if self.shadow.len() < o.shadow.len() {
            self.shadow.resize(o.shadow.len(), 0);
        }
        for (a, b) in self.shadow.iter_mut().zip(&o.shadow) {
            *a += b;
        }
        self.area_shadow += o.area_shadow;
        self.reflection += o.reflection;
        self.refraction += o.refraction;
        self.total_internal_reflections += o.total_internal_reflections;
        self.cut_off += o.cut_off;
        self.nonfinite += o.nonfinite;
    }

    /// All shadow rays (point and area lights).
    pub fn shadow_total(&self) -> u64 {
        self.shadow.iter().sum::<u64>() + self.area_shadow
    }

    /// Every ray traced (culled camera rays are not traced).
    pub fn total(&self) -> u64 {
        self.camera + self.shadow_total() + self.reflection + self.refraction
    }
}
