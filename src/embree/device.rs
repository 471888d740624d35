//! The Embree device: creation, the error callback, memory accounting, properties.

use super::sys;
use super::{Error, ErrorCode, Result};
use std::ffi::{c_char, c_void, CStr, CString};
use std::sync::atomic::{AtomicI64, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::ThreadId;

/// What the callbacks write to. Boxed so that its address, handed to Embree as `userPtr`,
/// stays fixed for the device's life.
struct CallbackState {
    /// Messages from the error callback, by the thread that made the failing call (Embree
    /// reports an API error on the calling thread, so a thread only ever reads its own).
    errors: Mutex<Vec<(ThreadId, ErrorCode, String)>>,
    /// Bytes Embree currently has allocated on this device (from the memory monitor).
    bytes: AtomicI64,
    /// Allocations that would take `bytes` past this are refused (Embree then reports
    /// `RTC_ERROR_OUT_OF_MEMORY` from the call that needed them).
    limit: AtomicI64,
    /// Makes the error callback panic while it records (tests of the unwind guard).
    #[cfg(test)]
    panic_while_recording: std::sync::atomic::AtomicBool,
}

impl CallbackState {
    /// The recorded errors, also after a panic poisoned the lock: a poisoned list is still a
    /// valid list, and ignoring it would lose the errors of every later call.
    fn lock_errors(&self) -> std::sync::MutexGuard<'_, Vec<(ThreadId, ErrorCode, String)>> {
        self.errors.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

impl Default for CallbackState {
    fn default() -> Self {
        Self {
            errors: Mutex::default(),
            bytes: AtomicI64::new(0),
            limit: AtomicI64::new(i64::MAX),
            #[cfg(test)]
            panic_while_recording: Default::default(),
        }
    }
}

struct DeviceInner {
    raw: sys::RTCDevice,
    state: Box<CallbackState>,
}

impl Drop for DeviceInner {
    fn drop(&mut self) {
        // SAFETY: `raw` came from a successful `rtcNewDevice` and this is its only owner
        // (every `Device` clone shares this one `DeviceInner`), so it is released once.
        // Scenes retain the device in Embree's own refcount and keep a `Device` clone, so
        // no scene outlives it; `state` is dropped after the release, when no callback can
        // run any more.
        unsafe { sys::rtcReleaseDevice(self.raw) };
    }
}

// SAFETY: Embree devices are thread-safe: any thread may create scenes and geometries on a
// device and release it ("all API calls on a device are thread safe" except modifying one
// scene or geometry concurrently, which the builder types prevent). The callback state is
// behind a Mutex and an atomic.
unsafe impl Send for DeviceInner {}
// SAFETY: as above; `&DeviceInner` only allows thread-safe Embree calls.
unsafe impl Sync for DeviceInner {}

/// An Embree device. Cloning is cheap (`Arc`); the device is released when the last clone and
/// the last scene made from it are gone.
#[derive(Clone)]
pub struct Device {
    inner: Arc<DeviceInner>,
}

impl std::fmt::Debug for Device {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Device")
            .field("memory_bytes", &self.memory_bytes())
            .finish()
    }
}

/// What Embree reports about itself.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DeviceInfo {
    /// Library version, e.g. "4.3.3" (what the loaded library says, not the headers).
    pub version: String,
    /// Native packet widths the library was compiled for and the CPU supports.
    pub native_packets: Vec<u32>,
    /// The widest SIMD ISA implied by the native packet width.
    pub isa: &'static str,
    /// Whether the library was built with ray masks, backface culling and filter functions.
    pub ray_mask: bool,
    /// Backface culling compiled in.
    pub backface_culling: bool,
    /// The tasking system (0 internal, 1 TBB, 2 PPL).
    pub tasking_system: &'static str,
}

/// The error callback. Never unwinds: a panic in here would cross the FFI boundary (which
/// aborts the process), so the recording runs inside `catch_unwind`.
unsafe extern "C" fn error_callback(
    user: *mut c_void,
    code: sys::RTCError,
    message: *const c_char,
) {
    // SAFETY: `user` is the `CallbackState` pointer registered with this callback; it lives
    // as long as the device (see `DeviceInner::drop`).
    let state = unsafe { &*(user as *const CallbackState) };
    let text = if message.is_null() {
        None
    } else {
        // SAFETY: Embree passes a NUL-terminated string valid for the call; it is only
        // borrowed for the duration of this call.
        Some(unsafe { CStr::from_ptr(message) })
    };
    on_error(state, code, text);
}

/// The body of [`error_callback`]: records the error for the thread that made the failing
/// call. If recording panics, the panic stops here and the error is still recorded, with a
/// message saying that it was, so the caller still gets an `Err` for the call.
fn on_error(state: &CallbackState, code: sys::RTCError, message: Option<&CStr>) {
    let code = ErrorCode::from_raw(code).unwrap_or(ErrorCode::Unknown);
    let recorded = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        record_error(state, code, message)
    }));
    if let Err(payload) = recorded {
        // The fallback must not unwind either, nor may dropping the payload (whose `Drop`
        // could itself panic).
        let fallback = std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || {
            let why = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            drop(payload);
            // The lock may be poisoned by the panic; the list is still consistent (a push
            // either happened or did not).
            state.lock_errors().push((
                std::thread::current().id(),
                code,
                format!("(the wrapper panicked while recording Embree's message: {why})"),
            ));
        }));
        if let Err(second) = fallback {
            // Leaked rather than dropped: its `Drop` is what may have panicked.
            std::mem::forget(second);
        }
    }
}

fn record_error(state: &CallbackState, code: ErrorCode, message: Option<&CStr>) {
    let text = message.map_or_else(String::new, |m| m.to_string_lossy().into_owned());
    let mut errors = state.lock_errors();
    #[cfg(test)]
    if state.panic_while_recording.load(Ordering::Relaxed) {
        // Panics with the lock held, the worst place: the lock is poisoned.
        panic!("injected by a test");
    }
    errors.push((std::thread::current().id(), code, text));
}

/// The memory monitor: counts the bytes Embree holds, and refuses an allocation that would
/// exceed the device's limit (Embree asks before allocating, `post = false`, and reports
/// frees afterwards).
unsafe extern "C" fn memory_callback(user: *mut c_void, bytes: isize, post: bool) -> bool {
    // SAFETY: as in `error_callback`, `user` is the device's live `CallbackState`.
    let state = unsafe { &*(user as *const CallbackState) };
    let bytes = bytes as i64;
    let before = state.bytes.fetch_add(bytes, Ordering::Relaxed);
    if bytes > 0 && !post && before.saturating_add(bytes) > state.limit.load(Ordering::Relaxed) {
        state.bytes.fetch_sub(bytes, Ordering::Relaxed);
        return false;
    }
    true
}

/// The message Embree keeps for the last error on `device` (or device creation, when null).
fn last_error_message(device: sys::RTCDevice) -> Option<String> {
    #[cfg(embree_last_error_message)]
    {
        // SAFETY: Embree 4.3+ returns a pointer to a NUL-terminated string it owns (or null);
        // we copy it at once. A null device asks about device creation, which is allowed.
        let p = unsafe { sys::rtcGetDeviceLastErrorMessage(device) };
        if !p.is_null() {
            // SAFETY: non-null, NUL-terminated, valid until the next Embree call.
            let s = unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned();
            if !s.is_empty() {
                return Some(s);
            }
        }
    }
    #[cfg(not(embree_last_error_message))]
    let _ = device;
    None
}

impl Device {
    /// Creates a device with Embree's default configuration.
    pub fn new() -> Result<Self> {
        Self::with_config(None)
    }

    /// Creates a device from an Embree configuration string such as `"threads=2,verbose=1"`
    /// (see Embree's `rtcNewDevice`). A bad string gives [`Error::Embree`] with Embree's
    /// message.
    pub fn with_config(config: Option<&str>) -> Result<Self> {
        let c_config = match config {
            None => None,
            Some(s) => Some(CString::new(s).map_err(|e| Error::ConfigNul {
                config: s.to_string(),
                position: e.nul_position(),
            })?),
        };
        let ptr = c_config.as_ref().map_or(std::ptr::null(), |c| c.as_ptr());
        // SAFETY: `ptr` is null or a NUL-terminated string that outlives the call.
        let raw = unsafe { sys::rtcNewDevice(ptr) };
        if raw.is_null() {
            // SAFETY: a null device asks for the error of the failed device creation.
            let code = unsafe { sys::rtcGetDeviceError(std::ptr::null_mut()) };
            let message = last_error_message(std::ptr::null_mut())
                .unwrap_or_else(|| format!("rtcNewDevice({config:?}) returned no device"));
            return Err(Error::Embree {
                call: "rtcNewDevice",
                code: ErrorCode::from_raw(code).unwrap_or(ErrorCode::Unknown),
                message,
            });
        }
        // Owned from here on: an early return below releases it.
        let inner = DeviceInner {
            raw,
            state: Box::default(),
        };
        let user = &*inner.state as *const CallbackState as *mut c_void;
        // SAFETY: `raw` is a live device; the callbacks match Embree's signatures, never
        // unwind, and `user` points to state that outlives the device (see `Drop`).
        unsafe {
            sys::rtcSetDeviceErrorFunction(raw, Some(error_callback), user);
            sys::rtcSetDeviceMemoryMonitorFunction(raw, Some(memory_callback), user);
        }
        let device = Device {
            inner: Arc::new(inner),
        };
        device.check("rtcSetDeviceErrorFunction")?;
        Ok(device)
    }

    pub(super) fn raw(&self) -> sys::RTCDevice {
        self.inner.raw
    }

    /// Returns the pending Embree error of this thread, if any, as `Err`. Called after every
    /// setup call; never per ray.
    pub(super) fn check(&self, call: &'static str) -> Result<()> {
        // SAFETY: `raw` is a live device; `rtcGetDeviceError` reads and clears this thread's
        // error code.
        let code = unsafe { sys::rtcGetDeviceError(self.raw()) };
        let from_callback = self.take_callback_error();
        match (ErrorCode::from_raw(code), from_callback) {
            (None, None) => Ok(()),
            (Some(code), cb) => Err(Error::Embree {
                call,
                code,
                message: cb
                    .map(|(_, m)| m)
                    .or_else(|| last_error_message(self.raw()))
                    .unwrap_or_default(),
            }),
            (None, Some((code, message))) => Err(Error::Embree {
                call,
                code,
                message,
            }),
        }
    }

    fn take_callback_error(&self) -> Option<(ErrorCode, String)> {
        let me = std::thread::current().id();
        let mut errors = self.inner.state.lock_errors();
        let first = errors.iter().position(|(t, _, _)| *t == me)?;
        let (_, code, message) = errors.remove(first);
        errors.retain(|(t, _, _)| *t != me);
        Some((code, message))
    }

    /// Makes the error callback panic while recording (with its lock held), to test that the
    /// panic stays on this side of the FFI boundary.
    #[cfg(test)]
    pub(super) fn inject_callback_panic(&self, on: bool) {
        self.inner
            .state
            .panic_while_recording
            .store(on, Ordering::Relaxed);
    }

    /// Caps the bytes Embree may hold on this device (`None`: no cap). An Embree call that
    /// needs more fails with [`ErrorCode::OutOfMemory`], as a real allocation failure would.
    pub fn set_memory_limit(&self, bytes: Option<u64>) {
        let limit = bytes.map_or(i64::MAX, |b| b.min(i64::MAX as u64) as i64);
        self.inner.state.limit.store(limit, Ordering::Relaxed);
    }

    /// Bytes Embree currently holds on this device (all its scenes), from Embree's memory
    /// monitor callback.
    pub fn memory_bytes(&self) -> i64 {
        self.inner.state.bytes.load(Ordering::Relaxed)
    }

    fn property(&self, p: sys::RTCDeviceProperty) -> isize {
        // SAFETY: `raw` is a live device and `p` a property of this Embree version.
        unsafe { sys::rtcGetDeviceProperty(self.raw(), p) }
    }

    /// The native packet widths (4, 8, 16) Embree supports here, narrowest first.
    pub fn native_packet_widths(&self) -> Vec<u32> {
        use sys::RTCDeviceProperty as P;
        [
            (4, P::NATIVE_RAY4_SUPPORTED),
            (8, P::NATIVE_RAY8_SUPPORTED),
            (16, P::NATIVE_RAY16_SUPPORTED),
        ]
        .into_iter()
        .filter(|&(_, p)| self.property(p) != 0)
        .map(|(w, _)| w)
        .collect()
    }

    /// What the loaded Embree library reports about itself.
    pub fn info(&self) -> DeviceInfo {
        use sys::RTCDeviceProperty as P;
        let v = self.property(P::VERSION);
        let native_packets = self.native_packet_widths();
        let isa = match native_packets.last() {
            Some(16) => "AVX-512",
            Some(8) => "AVX/AVX2",
            Some(4) => "SSE",
            _ => "scalar",
        };
        DeviceInfo {
            version: format!("{}.{}.{}", v / 10000, (v / 100) % 100, v % 100),
            native_packets,
            isa,
            ray_mask: self.property(P::RAY_MASK_SUPPORTED) != 0,
            backface_culling: self.property(P::BACKFACE_CULLING_ENABLED) != 0,
            tasking_system: match self.property(P::TASKING_SYSTEM) {
                0 => "internal",
                1 => "TBB",
                2 => "PPL",
                _ => "unknown",
            },
        }
    }
}
