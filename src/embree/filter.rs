//! Hit filters on Embree geometries: the `extern "C"` callback Embree calls with a packet of
//! candidate hits ([`sys::RTCFilterFunctionNArguments`], any width N from 1 to 16), which
//! asks the geometry's [`GuardedFilter`] about each valid lane and rejects a candidate by
//! clearing its `valid` entry, so that traversal goes on past it.
//!
//! Sound by construction: the callback's user pointer is an `Arc<GuardedFilter>` that the
//! builder, then the committed scene, keep alive for as long as Embree can call it (the
//! scene is released before them); the filter is `Send + Sync` (Embree calls it from every
//! querying thread at once); and a panic in it is caught inside [`GuardedFilter::accept`]
//! and recorded, never unwound into Embree. Embree 4 invokes geometry filters when the
//! query's feature mask includes `RTC_FEATURE_FLAG_FILTER_FUNCTION_IN_GEOMETRY`, which the
//! default mask (`RTC_FEATURE_FLAG_ALL`, what every query here passes) does; no scene flag
//! is needed (`RTC_SCENE_FLAG_FILTER_FUNCTION_IN_ARGUMENTS` is for filters passed in the
//! query arguments).

use super::sys;
use crate::mesh::filter::GuardedFilter;

/// Embree's intersection and occlusion filter for geometries whose user data is a
/// `GuardedFilter`.
///
/// # Safety
/// Only for Embree to call, on a geometry whose user pointer was set to a live
/// `GuardedFilter` by [`super::SceneBuilder::set_hit_filter`].
pub(super) unsafe extern "C" fn filter_callback(args: *const sys::RTCFilterFunctionNArguments) {
    // SAFETY: Embree passes a valid argument struct for the duration of the call.
    let args = unsafe { &*args };
    // SAFETY: the user pointer is the `GuardedFilter` of an `Arc` the committed scene holds
    // (see the module docs), alive while any query runs; `&` access, since it is `Sync`.
    let filter = unsafe { &*(args.geometryUserPtr as *const GuardedFilter) };
    let n = args.N as usize;
    // SAFETY: Embree's `valid` holds N ints, which the filter may write (that is how it
    // rejects a hit); no one else touches them during the call.
    let valid = unsafe { std::slice::from_raw_parts_mut(args.valid, n) };
    let hit = args.hit as *const u8;
    for (i, ok) in valid.iter_mut().enumerate() {
        if *ok == 0 {
            continue;
        }
        // RTCHitN is structure-of-arrays with N lanes per field: Ng_x, Ng_y, Ng_z, u, v,
        // primID, ... (the header's RTCHitN_u/v/primID accessors: floats 3N+i and 4N+i, the
        // u32 at 5N+i).
        // SAFETY: the hit holds at least those fields for N lanes, 4-byte aligned.
        let (u, v, prim) = unsafe {
            (
                *(hit as *const f32).add(3 * n + i),
                *(hit as *const f32).add(4 * n + i),
                *(hit as *const u32).add(5 * n + i),
            )
        };
        // `accept` catches the filter's panics itself: nothing here can unwind.
        if !filter.accept(prim, u, v) {
            *ok = 0;
        }
    }
}
