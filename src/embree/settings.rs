//! Embree's build and query settings as Rust types: build quality, scene flags, packet width
//! and the coherence hint.

use super::sys;
use crate::ray::Coherence;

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
