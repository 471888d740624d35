//! Hit filters: a per-geometry test that can reject a candidate hit (alpha-tested cut-outs),
//! applied by every backend inside its traversal, so that a rejected hit lets the ray go on
//! to whatever lies behind it, and the guard that keeps a panicking filter from unwinding
//! through a backend (Embree calls filters from C).

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

/// Decides whether a candidate hit on a geometry counts.
///
/// Backends report candidates in no particular order (Embree's traversal order depends on the
/// packet width and the instruction set), and may test one candidate more than once, so the
/// answer must be a pure function of `(prim_id, u, v)`: the primitive (triangle index in its
/// mesh) and the barycentric weights of its second and third vertex. `Send + Sync`: backends
/// call it from many threads at once.
pub trait HitFilter: Send + Sync {
    /// `true` to keep the hit, `false` to let the ray pass through this point.
    fn accept(&self, prim_id: u32, u: f32, v: f32) -> bool;
}

/// A filter that panicked: how often, and the first panic's message.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FilterFailure {
    /// The geometry's name.
    pub mesh: String,
    /// How many calls panicked (each such hit was kept, as if the geometry had no filter).
    pub panics: u64,
    /// The first panic's message.
    pub message: String,
}

impl std::fmt::Display for FilterFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the hit filter of mesh '{}' panicked {} time(s) (those hits were kept): {}",
            self.mesh, self.panics, self.message
        )
    }
}

/// A [`HitFilter`] with its panics caught and counted: what backends call.
pub struct GuardedFilter {
    mesh: String,
    filter: Arc<dyn HitFilter>,
    panics: AtomicU64,
    first: Mutex<Option<String>>,
}

impl GuardedFilter {
    /// Guards `filter` of the geometry `mesh`.
    pub fn new(mesh: &str, filter: Arc<dyn HitFilter>) -> Self {
        Self {
            mesh: mesh.to_string(),
            filter,
            panics: AtomicU64::new(0),
            first: Mutex::new(None),
        }
    }

    /// The filter's answer; a panic is caught, recorded, and keeps the hit.
    #[inline]
    pub fn accept(&self, prim_id: u32, u: f32, v: f32) -> bool {
        match catch_unwind(AssertUnwindSafe(|| self.filter.accept(prim_id, u, v))) {
            Ok(keep) => keep,
            Err(payload) => {
                self.record(payload);
                true
            }
        }
    }

    #[cold]
    fn record(&self, payload: Box<dyn std::any::Any + Send>) {
        if self.panics.fetch_add(1, Ordering::Relaxed) == 0 {
            let message = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a panic without a message".into());
            // A poisoned lock only means another thread panicked while holding it, which
            // this code never does; the message is still worth keeping.
            let mut first = self.first.lock().unwrap_or_else(|e| e.into_inner());
            first.get_or_insert(message);
        }
    }

    /// What went wrong so far, if anything.
    pub fn failure(&self) -> Option<FilterFailure> {
        let panics = self.panics.load(Ordering::Relaxed);
        (panics > 0).then(|| FilterFailure {
            mesh: self.mesh.clone(),
            panics,
            message: self
                .first
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .clone()
                .unwrap_or_default(),
        })
    }
}

/// Each geometry's guarded filter, by geometry id (`None` for geometries without one), as a
/// backend keeps them.
#[derive(Default)]
pub struct Filters(pub Vec<Option<Arc<GuardedFilter>>>);

impl Filters {
    /// The guarded filters of `meshes`, or an empty list when none has a filter (the fast
    /// path: backends then never look at it).
    pub fn of(meshes: &[super::Geometry<'_>]) -> Self {
        if meshes.iter().all(|m| m.filter.is_none()) {
            return Self::default();
        }
        Self(
            meshes
                .iter()
                .map(|m| {
                    m.filter
                        .as_ref()
                        .map(|f| Arc::new(GuardedFilter::new(m.name, f.clone())))
                })
                .collect(),
        )
    }

    /// Whether no geometry has a filter.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Whether the hit `(prim_id, u, v)` on geometry `geom_id` counts.
    #[inline]
    pub fn accept(&self, geom_id: u32, prim_id: u32, u: f32, v: f32) -> bool {
        match self.0.get(geom_id as usize) {
            Some(Some(f)) => f.accept(prim_id, u, v),
            _ => true,
        }
    }

    /// Every filter that panicked.
    pub fn failures(&self) -> Vec<FilterFailure> {
        self.0
            .iter()
            .flatten()
            .filter_map(|f| f.failure())
            .collect()
    }
}
