//! A safe wrapper over Embree 4: the only `unsafe` code in the crate.
//!
//! - [`Device`]: an Embree device, shared (`Arc`), whose error callback records Embree's code
//!   and message so that every setup call returns `Result<_, Error>`.
//! - [`SceneBuilder`]: an editable scene (`Send`, not `Sync`, `&mut self`) that takes validated
//!   triangle meshes and build settings; [`SceneBuilder::commit`] consumes it.
//! - [`CommittedScene`]: the immutable, queryable scene (`Send + Sync`, `&self` queries from any
//!   number of threads), with single-ray and 4/8/16-wide packet queries.
//!
//! Raw Embree structs come from [`sys`], whose layouts match the installed headers (see
//! `build.rs`). Queries never check for errors (Embree's ray queries report none); setup
//! calls always do.
#![allow(unsafe_code)]

mod builder;
mod committed;
mod device;
mod filter;
#[cfg(feature = "raw-embree")]
pub mod raw;
mod settings;
pub mod sys;
#[cfg(test)]
mod tests;

pub use crate::ray::Coherence;
pub use builder::SceneBuilder;
pub use committed::CommittedScene;
pub use device::{Device, DeviceInfo};
pub use settings::{BuildQuality, PacketWidth, SceneFlags};

use crate::mesh::MeshError;

/// Embree's error codes (`RTCError`), as a Rust enum.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ErrorCode {
    /// `RTC_ERROR_UNKNOWN`
    Unknown,
    /// `RTC_ERROR_INVALID_ARGUMENT`
    InvalidArgument,
    /// `RTC_ERROR_INVALID_OPERATION`
    InvalidOperation,
    /// `RTC_ERROR_OUT_OF_MEMORY`
    OutOfMemory,
    /// `RTC_ERROR_UNSUPPORTED_CPU`
    UnsupportedCpu,
    /// `RTC_ERROR_CANCELLED`
    Cancelled,
    /// A code this wrapper does not know (a newer Embree).
    Other(u32),
}

impl ErrorCode {
    fn from_raw(code: sys::RTCError) -> Option<Self> {
        use sys::RTCError as E;
        Some(match code {
            E::NONE => return None,
            E::UNKNOWN => Self::Unknown,
            E::INVALID_ARGUMENT => Self::InvalidArgument,
            E::INVALID_OPERATION => Self::InvalidOperation,
            E::OUT_OF_MEMORY => Self::OutOfMemory,
            E::UNSUPPORTED_CPU => Self::UnsupportedCpu,
            E::CANCELLED => Self::Cancelled,
            #[allow(unreachable_patterns)]
            other => Self::Other(other as u32),
        })
    }
}

/// Errors from the Embree wrapper.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Embree reported an error from a setup call.
    #[error("Embree error {code:?} in {call}: {message}")]
    Embree {
        /// The Embree function that failed.
        call: &'static str,
        /// Embree's error code.
        code: ErrorCode,
        /// Embree's message (from its error callback).
        message: String,
    },
    /// The device configuration string contains a NUL byte.
    #[error("Embree device config {config:?} contains a NUL byte at position {position}; use a comma-separated list such as \"threads=2,verbose=1\"")]
    ConfigNul {
        /// The configuration as given.
        config: String,
        /// Where the NUL byte is.
        position: usize,
    },
    /// A mesh failed validation; nothing was passed to Embree.
    #[error(transparent)]
    InvalidMesh(#[from] MeshError),
}

/// The wrapper's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
