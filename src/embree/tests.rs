//! Memory-safety tests of the struct layouts: they live here because they must call the raw
//! API (the only place `unsafe` is allowed).

use super::sys;
use super::sys::header_layout::{HEADER_OFFSETS, HEADER_SIZES};
use super::{Device, SceneBuilder};
use glam::Vec3;
use std::mem::{align_of, size_of};

fn header_size(ty: &str) -> usize {
    HEADER_SIZES
        .iter()
        .find(|(t, _)| *t == ty)
        .map(|(_, n)| *n)
        .unwrap_or_else(|| panic!("build.rs recorded no header size for {ty}"))
}

fn header_offset(field: &str) -> usize {
    HEADER_OFFSETS
        .iter()
        .find(|(f, _)| *f == field)
        .map(|(_, n)| *n)
        .unwrap_or_else(|| panic!("build.rs recorded no header offset for {field}"))
}

/// Our structs have the sizes clang computed from the installed headers.
#[test]
fn struct_sizes_match_installed_headers() {
    assert_eq!(size_of::<sys::RTCRay>(), header_size("RTCRay"));
    assert_eq!(size_of::<sys::RTCHit>(), header_size("RTCHit"));
    assert_eq!(size_of::<sys::RTCRayHit>(), header_size("RTCRayHit"));
    assert_eq!(size_of::<sys::RTCRayHit4>(), header_size("RTCRayHit4"));
    assert_eq!(size_of::<sys::RTCRayHit8>(), header_size("RTCRayHit8"));
    assert_eq!(size_of::<sys::RTCRayHit16>(), header_size("RTCRayHit16"));
    assert_eq!(size_of::<sys::RTCRay16>(), header_size("RTCRay16"));
    assert_eq!(
        size_of::<sys::RTCIntersectArguments>(),
        header_size("RTCIntersectArguments")
    );
    assert_eq!(
        size_of::<sys::RTCOccludedArguments>(),
        header_size("RTCOccludedArguments")
    );
    assert_eq!(
        size_of::<sys::RTCRayQueryContext>(),
        header_size("RTCRayQueryContext")
    );
    assert_eq!(align_of::<sys::RTCRayHit>(), 16);
    assert_eq!(align_of::<sys::RTCRayHit16>(), 64);
}

/// The concrete numbers for Embree 4.3 with instance arrays (Debian's 4.3.3): `RTCRayHit` is
/// 96 bytes with `instPrimID` at offset 80, `RTCRayHit16` 1344 bytes with it at 1280. On 4.3+ the 4.2-layout structs of embree4-sys are too small, which is
/// the trap this crate avoids.
#[test]
fn embree_4_3_sizes_and_the_embree4_sys_trap() {
    if (sys::RTC_VERSION_MAJOR, sys::RTC_VERSION_MINOR) < (4, 3) {
        eprintln!(
            "skipped: installed Embree {} predates 4.3",
            sys::HEADER_VERSION
        );
        return;
    }
    assert_eq!(size_of::<sys::RTCRayHit>(), 96);
    assert_eq!(header_offset("RTCHit::instPrimID"), 32);
    assert_eq!(header_offset("RTCRayHit::hit"), 48); // so instPrimID sits at byte 80
    assert_eq!(size_of::<sys::RTCRayHit16>(), 1344);
    assert_eq!(header_offset("RTCRayHit16::hit"), 768);
    assert_eq!(header_offset("RTCHit16::instPrimID"), 512);
    // 768 + 512 = 1280: Embree writes instPrimID exactly where embree4-sys's struct ends.
    assert_eq!(size_of::<sys::embree4_sys_layout::RTCRayHit>(), 80);
    assert_eq!(size_of::<sys::embree4_sys_layout::RTCRayHit16>(), 1280);
}

fn one_triangle() -> super::CommittedScene {
    let device = Device::new().expect("device");
    let mut b = SceneBuilder::new(&device).expect("scene");
    b.attach_triangle_mesh(
        "tri",
        &[
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ],
        &[[0, 1, 2]],
    )
    .expect("attach");
    b.commit().expect("commit")
}

const CANARY: u8 = 0xA5;

/// A ray-hit struct followed by canary bytes, in one allocation, so that a write past the
/// struct lands in the canary (inside our allocation) rather than in someone else's memory.
#[repr(C, align(64))]
struct Guarded<T> {
    value: T,
    canary: [u8; 256],
}

impl<T> Guarded<T> {
    fn new(value: T) -> Box<Self> {
        Box::new(Self {
            value,
            canary: [CANARY; 256],
        })
    }
    fn canaries_intact(&self) -> usize {
        self.canary.iter().take_while(|&&b| b == CANARY).count()
    }
}

/// Single and 16-wide ray-hit buffers with the installed layout: Embree writes nothing past
/// them on a hit.
#[test]
fn canaries_survive_single_and_packet_hits() {
    let scene = one_triangle();

    let mut single = Guarded::new(sys::RTCRayHit {
        ray: sys::RTCRay {
            org_z: -1.0,
            dir_z: 1.0,
            tfar: f32::INFINITY,
            mask: u32::MAX,
            ..Default::default()
        },
        hit: sys::RTCHit {
            geomID: sys::RTC_INVALID_GEOMETRY_ID,
            ..Default::default()
        },
    });
    // SAFETY: committed scene; struct with the installed layout and alignment.
    unsafe { sys::rtcIntersect1(scene.as_raw(), &mut single.value, std::ptr::null_mut()) };
    assert_eq!(
        single.value.hit.geomID, 0,
        "the ray must hit for the test to mean anything"
    );
    assert_eq!(
        single.canaries_intact(),
        256,
        "rtcIntersect1 wrote past RTCRayHit"
    );

    let mut packet = Guarded::new(sys::RTCRayHit16::default());
    for i in 0..16 {
        packet.value.ray.org_x[i] = (i as f32 - 8.0) * 0.01;
        packet.value.ray.org_z[i] = -1.0;
        packet.value.ray.dir_z[i] = 1.0;
        packet.value.ray.tfar[i] = f32::INFINITY;
        packet.value.ray.mask[i] = u32::MAX;
        packet.value.hit.geomID[i] = sys::RTC_INVALID_GEOMETRY_ID;
    }
    #[repr(C, align(64))]
    struct V([i32; 16]);
    let valid = V([-1; 16]);
    // SAFETY: committed scene; packet with the installed layout and 64-byte alignment.
    unsafe {
        sys::rtcIntersect16(
            valid.0.as_ptr(),
            scene.as_raw(),
            &mut packet.value,
            std::ptr::null_mut(),
        )
    };
    assert!(packet.value.hit.geomID.iter().all(|&g| g == 0));
    assert_eq!(
        packet.canaries_intact(),
        256,
        "rtcIntersect16 wrote past RTCRayHit16"
    );
}

/// The canary check has teeth: with embree4-sys's 4.2-layout structs, Embree 4.3 overwrites
/// the bytes right after them (inside our guarded allocation, so this test is itself sound).
#[test]
fn canaries_catch_the_embree4_sys_layout() {
    if (sys::RTC_VERSION_MAJOR, sys::RTC_VERSION_MINOR) < (4, 3) {
        eprintln!(
            "skipped: installed Embree {} predates 4.3",
            sys::HEADER_VERSION
        );
        return;
    }
    use embree4_sys as old;
    let scene = one_triangle();
    let mut single = Guarded::new(old::RTCRayHit {
        ray: old::RTCRay {
            org_z: -1.0,
            dir_z: 1.0,
            ..Default::default()
        },
        hit: old::RTCHit {
            Ng_x: 0.0,
            Ng_y: 0.0,
            Ng_z: 0.0,
            u: 0.0,
            v: 0.0,
            primID: 0,
            geomID: sys::RTC_INVALID_GEOMETRY_ID,
            instID: [sys::RTC_INVALID_GEOMETRY_ID; 1],
        },
    });
    // SAFETY: Embree writes 96 bytes into an 80-byte struct followed by 256 canary bytes of
    // the same allocation: the overrun stays inside memory we own.
    unsafe { old::rtcIntersect1(scene.as_raw(), &mut single.value, std::ptr::null_mut()) };
    assert_eq!(single.value.hit.geomID, 0);
    assert!(
        single.canaries_intact() < 256,
        "Embree 4.3 should write instPrimID past the 4.2 struct"
    );
}

/// A panic inside the error callback (here injected while it holds its lock, so the lock is
/// also poisoned) stays on the Rust side: were it to unwind into Embree, the process would
/// abort and this test binary with it. The failing call still returns Embree's error code,
/// with a message saying the wrapper panicked, and the device keeps reporting errors.
#[test]
fn a_panic_in_the_error_callback_does_not_cross_ffi() {
    let device = Device::new().expect("device");
    let sphere = crate::mesh::procedural::icosphere(4);
    let failing_commit = |device: &Device| {
        let mut b = SceneBuilder::new(device).expect("scene");
        b.attach_triangle_mesh("sphere", &sphere.positions, &sphere.triangles)
            .expect("attach");
        // Room for the buffers, none for the BVH: Embree reports out of memory from the
        // commit, through the error callback.
        device.set_memory_limit(Some(device.memory_bytes() as u64 + 4096));
        let result = b.commit();
        device.set_memory_limit(None);
        match result {
            Err(super::Error::Embree {
                call,
                code,
                message,
            }) => {
                assert_eq!(call, "rtcCommitScene");
                assert_eq!(code, super::ErrorCode::OutOfMemory);
                message
            }
            Err(e) => panic!("expected out of memory from the commit, got {e}"),
            Ok(_) => panic!("the commit should not fit in 4 KiB"),
        }
    };

    device.inject_callback_panic(true);
    let message = failing_commit(&device);
    device.inject_callback_panic(false);
    assert!(
        message.contains("panicked while recording") && message.contains("injected by a test"),
        "the callback's panic must be caught and reported in the error: {message:?}"
    );

    // The poisoned lock does not silence later errors: the next one has Embree's own message.
    let message = failing_commit(&device);
    assert!(
        !message.is_empty() && !message.contains("panicked"),
        "{message:?}"
    );
    let mut b = SceneBuilder::new(&device).expect("scene");
    b.attach_triangle_mesh("sphere", &sphere.positions, &sphere.triangles)
        .expect("attach");
    assert!(b.commit().is_ok(), "the device stays usable");
}
