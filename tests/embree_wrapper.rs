//! The safe Embree wrapper: errors, exact single-triangle answers, batched == single,
//! packets == batches, concurrent queries, mesh validation before FFI.

mod common;

use glam::Vec3;
use rayon::prelude::*;
use whitted::accel::{self, lane_masks, Backend, HitPacket, LaneMask, RayPacket, LANES};
use whitted::embree::{
    BuildQuality, Coherence, CommittedScene, Device, Error, ErrorCode, PacketWidth, SceneBuilder,
    SceneFlags,
};
use whitted::mesh::procedural::{icosphere, SplitMix64};
use whitted::mesh::MeshError;
use whitted::{Hit, Ray};

/// A right triangle 4 × 23 in the z = 0 plane, wound counter-clockwise seen from +z.
///
/// Sized so that every Embree ISA returns exact answers. Embree divides by the determinant
/// (here |Ng·dir| = 92 for a unit direction along z) with a reciprocal estimate (`rcpps` up to
/// AVX2, `vrcp14ps` on AVX-512) refined by one Newton step. With a power-of-two determinant the
/// result is exact on AVX-512 only: `rcpps(1.0)` is 1 − 2⁻¹² on this CPU, the Newton step gives
/// 1 − 2⁻²⁴ exactly, and t, u, v come out one ulp low. For 92, 92 · fl(1/92) = 1 + 0.31 · 2⁻²⁴,
/// near the middle of the interval that rounds a power-of-two quotient to itself, so t = 1,
/// u = 1/4, v = 1/2 come out exact whether the estimate is refined or exact (checked below on
/// every ISA the CPU and the library have, which also covers valgrind, where Embree runs AVX2).
const TRI: [Vec3; 3] = [
    Vec3::new(0.0, 0.0, 0.0),
    Vec3::new(4.0, 0.0, 0.0),
    Vec3::new(0.0, 23.0, 0.0),
];

/// The point of [`TRI`] with u = 1/4, v = 1/2: (1 − u − v)·v0 + u·v1 + v·v2.
const AT: Vec3 = Vec3::new(1.0, 11.5, 0.0);

/// Embree's `max_isa` settings, narrowest first; under valgrind (no AVX-512) the last one runs
/// AVX2 again.
const ISAS: [&str; 5] = ["sse2", "sse4.2", "avx", "avx2", "avx512"];

fn triangle_scene_on(device: &Device, flags: SceneFlags) -> CommittedScene {
    let mut b = SceneBuilder::new(device).unwrap();
    assert_eq!(
        b.attach_triangle_mesh("tri", &TRI, &[[0, 1, 2]]).unwrap(),
        0
    );
    b.set_flags(flags);
    b.commit().unwrap()
}

#[test]
fn bad_config_is_a_typed_error_with_embrees_message() {
    match Device::with_config(Some("threads=abc")) {
        Err(Error::Embree {
            call,
            code,
            message,
        }) => {
            assert_eq!(call, "rtcNewDevice");
            assert_eq!(code, ErrorCode::Unknown);
            assert!(
                message.contains("integer expected"),
                "message was {message:?}"
            );
        }
        other => panic!("expected an Embree error, got {other:?}"),
    }
    match Device::with_config(Some("threads=2\0verbose=1")) {
        Err(e @ Error::ConfigNul { position: 9, .. }) => assert!(e.to_string().contains("NUL")),
        other => panic!("expected ConfigNul, got {other:?}"),
    }
    assert!(Device::with_config(Some("threads=2")).is_ok());
}

#[test]
fn one_triangle_exact_answers() {
    let mut seen = Vec::new();
    for isa in ISAS {
        let device = Device::with_config(Some(&format!("max_isa={isa}"))).unwrap();
        let widths = device.native_packet_widths();
        seen.push(format!("{isa}: packets {widths:?}"));
        for robust in [false, true] {
            let flags = SceneFlags {
                robust,
                compact: false,
            };
            let s = triangle_scene_on(&device, flags);
            let at = format!("max_isa={isa} (packets {widths:?}), {flags:?}");
            one_triangle_checks(&s, &at);
        }
    }
    // SSE and AVX kernels must both have run, or the test proved less than it says.
    assert!(seen.iter().any(|s| s.ends_with("[4]")), "{seen:?}");
    assert!(seen.iter().any(|s| s.ends_with("[4, 8]")), "{seen:?}");
}

fn one_triangle_checks(s: &CommittedScene, at: &str) {
    let hit = s.intersect(&Ray::new(AT - Vec3::Z, Vec3::Z)).expect("hit");
    assert_eq!(
        hit,
        Hit {
            t: 1.0,
            geom_id: 0,
            prim_id: 0,
            u: 0.25,
            v: 0.5,
            normal: Vec3::Z
        },
        "{at}"
    );
    // From behind, with a non-unit direction: t is in units of dir.
    let hit = s
        .intersect(&Ray::new(AT + 4.0 * Vec3::Z, Vec3::new(0.0, 0.0, -2.0)))
        .unwrap();
    assert_eq!((hit.t, hit.u, hit.v), (2.0, 0.25, 0.5), "{at}");
    assert_eq!(
        hit.normal,
        Vec3::Z,
        "the normal follows the winding, not the ray ({at})"
    );
    // A miss beside the triangle, and one behind the origin.
    assert_eq!(
        s.intersect(&Ray::new(Vec3::new(5.0, 1.0, -1.0), Vec3::Z)),
        None,
        "{at}"
    );
    assert_eq!(s.intersect(&Ray::new(AT + Vec3::Z, Vec3::Z)), None, "{at}");

    let o = AT - Vec3::Z;
    // t = 1 exactly; 1e-6 relative is 8 ulps either side.
    assert!(
        !s.occluded(&Ray::segment(o, Vec3::Z, 0.0, 1.0 - 1e-6)),
        "{at}"
    );
    assert!(
        s.occluded(&Ray::segment(o, Vec3::Z, 0.0, 1.0 + 1e-6)),
        "{at}"
    );
    assert!(
        !s.occluded(&Ray::segment(o, Vec3::Z, 1.0 + 1e-6, 10.0)),
        "tmin beyond the hit ({at})"
    );
    assert!(
        s.intersect(&Ray::segment(o, Vec3::Z, 0.0, 1.0 - 1e-6))
            .is_none(),
        "{at}"
    );
    assert!(
        s.intersect(&Ray::segment(o, Vec3::Z, 0.0, 1.0 + 1e-6))
            .is_some(),
        "{at}"
    );
}

fn sphere_scene(flags: SceneFlags, quality: BuildQuality) -> CommittedScene {
    let device = Device::new().unwrap();
    let mut b = SceneBuilder::new(&device).unwrap();
    let m = icosphere(3);
    b.attach_triangle_mesh("sphere", &m.positions, &m.triangles)
        .unwrap();
    let m2 = icosphere(1).transformed(0.3, Vec3::new(1.5, 0.0, 0.0));
    assert_eq!(
        b.attach_triangle_mesh("small", &m2.positions, &m2.triangles)
            .unwrap(),
        1
    );
    b.set_flags(flags).set_build_quality(quality);
    let s = b.commit().unwrap();
    assert_eq!(s.geometry_count(), 2);
    assert_eq!(s.triangle_count(), m.triangles.len() + m2.triangles.len());
    s
}

/// Rays from random points in a box around the spheres towards random directions, with
/// random [tmin, tmax]: about half hit.
fn random_rays(n: usize, seed: u64) -> Vec<Ray> {
    let mut rng = SplitMix64(seed);
    (0..n)
        .map(|_| {
            let o = rng.in_box(Vec3::splat(-3.0), Vec3::splat(3.0));
            let target = rng.in_box(Vec3::new(-1.0, -1.0, -1.0), Vec3::new(2.0, 1.0, 1.0));
            let tmin = if rng.next_f32() < 0.2 {
                rng.next_f32() * 0.5
            } else {
                0.0
            };
            let tmax = if rng.next_f32() < 0.2 {
                0.5 + rng.next_f32()
            } else {
                f32::INFINITY
            };
            Ray::segment(o, target - o, tmin, tmax)
        })
        .collect()
}

#[test]
fn batched_queries_equal_single_ray_answers() {
    let s = sphere_scene(SceneFlags::default(), BuildQuality::Medium);
    let rays = random_rays(1000, 1);
    let single: Vec<Option<Hit>> = rays.iter().map(|r| s.intersect(r)).collect();
    let single_occ: Vec<bool> = rays.iter().map(|r| s.occluded(r)).collect();
    let hits = single.iter().filter(|h| h.is_some()).count();
    assert!(
        hits > 200 && hits < 900,
        "the ray set must mix hits and misses ({hits})"
    );
    for (h, &o) in single.iter().zip(&single_occ) {
        assert_eq!(h.is_some(), o, "occluded must agree with intersect");
    }
    for width in [
        PacketWidth::One,
        PacketWidth::Four,
        PacketWidth::Eight,
        PacketWidth::Sixteen,
    ] {
        for coherence in [Coherence::Coherent, Coherence::Incoherent] {
            // Every length from 0 to 40 exercises ragged last packets for all widths.
            for len in (0..=40).chain([999, 1000]) {
                let mut out = vec![None; len];
                s.intersect_batch_width(&rays[..len], &mut out, width, coherence);
                assert_eq!(
                    out,
                    single[..len],
                    "intersect {width:?} {coherence:?} len {len}"
                );
                let mut occ = vec![false; len];
                s.occluded_batch_width(&rays[..len], &mut occ, width, coherence);
                assert_eq!(
                    occ,
                    single_occ[..len],
                    "occluded {width:?} {coherence:?} len {len}"
                );
            }
        }
    }
    let mut out = vec![None; rays.len()];
    s.intersect_batch(&rays, &mut out, Coherence::Incoherent);
    assert_eq!(out, single);
}

/// Each query path gives from many threads exactly what it gives from one. Packets are
/// compared with packets of the same rays computed serially, not with single rays: on a
/// robust, compact scene Embree's AVX2 packet and single-ray kernels round differently
/// (measured here: 12,548 of these 20,000 answers differ in the last bit with `max_isa=avx2`,
/// none on AVX-512), and valgrind runs AVX2. `batched_queries_equal_single_ray_answers`
/// covers packets against single rays where every ISA agrees.
#[test]
fn many_threads_get_the_single_threaded_answers() {
    let batched = |s: &CommittedScene, rays: &[Ray]| -> Vec<Option<Hit>> {
        let mut out = vec![None; rays.len()];
        s.intersect_batch(rays, &mut out, Coherence::Incoherent);
        out
    };
    for flags in [
        SceneFlags::default(),
        SceneFlags {
            robust: true,
            compact: true,
        },
    ] {
        let s = sphere_scene(flags, BuildQuality::High);
        let rays = random_rays(20_000, 2);
        let serial: Vec<Option<Hit>> = rays.iter().map(|r| s.intersect(r)).collect();
        let serial_batched: Vec<Option<Hit>> =
            rays.chunks(37).flat_map(|c| batched(&s, c)).collect();
        let hits = serial.iter().filter(|h| h.is_some()).count();
        assert!(hits > 5_000 && hits < 15_000, "{hits} hits");
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(8)
            .build()
            .unwrap();
        let parallel: Vec<Option<Hit>> =
            pool.install(|| rays.par_iter().map(|r| s.intersect(r)).collect());
        assert_eq!(parallel, serial, "{flags:?}: single rays");
        let parallel_batched: Vec<Option<Hit>> = pool.install(|| {
            rays.par_chunks(37)
                .flat_map_iter(|c| batched(&s, c))
                .collect()
        });
        assert_eq!(parallel_batched, serial_batched, "{flags:?}: packets");
        let parallel_occluded: Vec<bool> =
            pool.install(|| rays.par_iter().map(|r| s.occluded(r)).collect());
        let serial_occluded: Vec<bool> = serial.iter().map(Option::is_some).collect();
        assert_eq!(parallel_occluded, serial_occluded, "{flags:?}: occlusion");
    }
}

#[test]
fn hits_are_geometrically_right_on_a_sphere() {
    let s = sphere_scene(SceneFlags::default(), BuildQuality::Low);
    let m = icosphere(3);
    for r in random_rays(2000, 3) {
        let Some(h) = s.intersect(&r) else { continue };
        if h.geom_id != 0 {
            continue;
        }
        let [a, b, c] = m.triangles[h.prim_id as usize].map(|i| m.positions[i as usize]);
        let p = a * (1.0 - h.u - h.v) + b * h.u + c * h.v;
        // Barycentric and parametric hit points agree to float rounding at unit scale.
        assert!((p - r.at(h.t)).length() < 1e-4 * (1.0 + r.dir.length() * h.t));
        let n = (b - a).cross(c - a).normalize();
        assert!(
            h.normal.dot(n) > 0.99999,
            "normal {:?} vs winding {:?}",
            h.normal,
            n
        );
        assert!(h.t >= r.tmin && h.t <= r.tmax);
    }
}

#[test]
fn invalid_meshes_are_rejected_before_embree() {
    let device = Device::new().unwrap();
    let mut b = SceneBuilder::new(&device).unwrap();
    let bytes = device.memory_bytes();
    let nan = [Vec3::ZERO, Vec3::X, Vec3::new(0.0, f32::NAN, 0.0)];
    match b.attach_triangle_mesh("bad-nan", &nan, &[[0, 1, 2]]) {
        Err(Error::InvalidMesh(MeshError::NonFiniteVertex {
            mesh, vertex: 2, ..
        })) => assert_eq!(mesh, "bad-nan"),
        other => panic!("{other:?}"),
    }
    let inf = [Vec3::ZERO, Vec3::new(f32::INFINITY, 0.0, 0.0), Vec3::Y];
    assert!(matches!(
        b.attach_triangle_mesh("bad-inf", &inf, &[[0, 1, 2]]),
        Err(Error::InvalidMesh(MeshError::NonFiniteVertex {
            vertex: 1,
            ..
        }))
    ));
    let e = b
        .attach_triangle_mesh("bad-index", &TRI, &[[0, 1, 2], [0, 3, 1]])
        .unwrap_err();
    assert_eq!(
        e,
        Error::InvalidMesh(MeshError::IndexOutOfRange {
            mesh: "bad-index".into(),
            triangle: 1,
            index: 3,
            vertices: 3
        })
    );
    assert!(
        e.to_string().contains("triangle 1 uses vertex index 3") && e.to_string().contains("0..=2"),
        "{e}"
    );
    assert!(matches!(
        b.attach_triangle_mesh("empty", &[], &[]),
        Err(Error::InvalidMesh(MeshError::Empty {
            vertices: 0,
            triangles: 0,
            ..
        }))
    ));
    assert!(matches!(
        b.attach_triangle_mesh("no-tris", &TRI, &[]),
        Err(Error::InvalidMesh(MeshError::Empty { .. }))
    ));
    // No geometry was created for any of them: Embree allocated nothing, and the first good
    // mesh still gets id 0.
    assert_eq!(device.memory_bytes(), bytes);
    assert_eq!(
        b.attach_triangle_mesh("good", &TRI, &[[0, 1, 2]]).unwrap(),
        0
    );
    let s = b.commit().unwrap();
    assert_eq!(s.geometry_count(), 1);
}

#[test]
fn build_reports_time_memory_bounds_and_settings() {
    let s = sphere_scene(
        SceneFlags {
            robust: true,
            compact: false,
        },
        BuildQuality::High,
    );
    assert!(
        s.memory_bytes() > 1280 * 12,
        "a 1.3k-triangle BVH needs more than its vertices"
    );
    let (lo, hi) = s.bounds();
    assert!((lo - Vec3::splat(-1.0)).abs().max_element() < 1e-5);
    assert!((hi - Vec3::new(1.8, 1.0, 1.0)).abs().max_element() < 1e-5);
    assert!(s.flags().robust && s.build_quality() == BuildQuality::High);
    assert!(s.device().info().version.starts_with('4'));
}

/// An allocation failure inside Embree's BVH build reaches the caller of `commit` as a typed
/// error (the device's memory limit refuses the build's allocations, as a real out-of-memory
/// would).
#[test]
fn errors_during_commit_are_typed() {
    let device = Device::new().unwrap();
    let mut b = SceneBuilder::new(&device).unwrap();
    let m = icosphere(5);
    b.attach_triangle_mesh("sphere", &m.positions, &m.triangles)
        .unwrap();
    // The buffers are allocated; the BVH is not.
    device.set_memory_limit(Some(device.memory_bytes() as u64 + 4096));
    match b.commit() {
        Err(Error::Embree {
            code: ErrorCode::OutOfMemory,
            call,
            ..
        }) => assert_eq!(call, "rtcCommitScene"),
        Err(e) => panic!("expected out of memory from the commit, got {e}"),
        Ok(_) => panic!("the commit should not fit in 4 KiB"),
    }
    // The device stays usable.
    device.set_memory_limit(None);
    let mut b = SceneBuilder::new(&device).unwrap();
    b.attach_triangle_mesh("sphere", &m.positions, &m.triangles)
        .unwrap();
    assert!(b.commit().is_ok());
}

/// A limit below the vertex buffer fails at the buffer call, before any commit. (Embree
/// 4.3.3 leaks a device reference on this path, inside the library: scripts/memcheck skips
/// this one test and says so.)
#[test]
fn allocation_failure_at_attach_is_typed() {
    let device = Device::new().unwrap();
    let m = icosphere(5);
    device.set_memory_limit(Some(device.memory_bytes() as u64 + 100));
    let mut b = SceneBuilder::new(&device).unwrap();
    match b.attach_triangle_mesh("sphere", &m.positions, &m.triangles) {
        Err(Error::Embree {
            code: ErrorCode::OutOfMemory,
            call,
            ..
        }) => assert!(call.starts_with("rtcSetNewGeometryBuffer")),
        other => panic!("expected out of memory, got {other:?}"),
    }
    device.set_memory_limit(None);
    assert!(b
        .attach_triangle_mesh("sphere", &m.positions, &m.triangles)
        .is_ok());
}

/// Devices, builders, committed scenes and geometries may be dropped in any order: each holds
/// what it needs (run under valgrind by scripts/memcheck to see no use after free).
#[test]
fn drop_orders_are_sound() {
    let m = icosphere(2);
    let r = Ray::new(Vec3::new(0.0, 0.0, -3.0), Vec3::Z);
    // Device first, then use the builder and the scene.
    let device = Device::new().unwrap();
    let mut b = SceneBuilder::new(&device).unwrap();
    drop(device);
    b.attach_triangle_mesh("a", &m.positions, &m.triangles)
        .unwrap();
    let s = b.commit().unwrap();
    assert!(s.intersect(&r).is_some());
    drop(s);
    // A builder with geometries dropped without committing, device still alive.
    let device = Device::new().unwrap();
    let mut b = SceneBuilder::new(&device).unwrap();
    b.attach_triangle_mesh("a", &m.positions, &m.triangles)
        .unwrap();
    drop(b);
    // Several scenes on one device, dropped in every order relative to the device.
    let mk = |d: &Device| {
        let mut b = SceneBuilder::new(d).unwrap();
        b.attach_triangle_mesh("a", &m.positions, &m.triangles)
            .unwrap();
        b.commit().unwrap()
    };
    let (s1, s2, s3) = (mk(&device), mk(&device), mk(&device));
    drop(s2);
    drop(device);
    assert!(s1.intersect(&r).is_some() && s3.occluded(&r));
    drop(s1);
    let device2 = s3.device().clone();
    drop(s3);
    assert!(SceneBuilder::new(&device2).is_ok());
    // Scenes moved to other threads and dropped there.
    let device = Device::new().unwrap();
    let scenes: Vec<_> = (0..4).map(|_| mk(&device)).collect();
    drop(device);
    std::thread::scope(|t| {
        for s in scenes {
            t.spawn(move || {
                assert!(s.intersect(&r).is_some());
                drop(s);
            });
        }
    });
}

/// `rays` in packets, lane `i % LANES` of packet `i / LANES`. The lanes past the last ray hold
/// rays that must not matter: a NaN origin and a tmax of -inf (what an occluded lane reports),
/// so that a wrapper which traced them or read their answers would be caught.
fn packed(rays: &[Ray]) -> Vec<RayPacket> {
    let junk = Ray::segment(Vec3::NAN, Vec3::X, 0.0, f32::NEG_INFINITY);
    (0..rays.len().div_ceil(LANES))
        .map(|k| {
            let mut p = RayPacket::default();
            for i in 0..LANES {
                p.set(i, rays.get(k * LANES + i).unwrap_or(&junk));
            }
            p
        })
        .collect()
}

/// Every bit of an answer: equal floats with different bits (0.0 and -0.0) count as
/// different, NaN as equal to itself.
fn bits(h: Option<Hit>) -> Option<[u32; 8]> {
    h.map(|h| {
        [
            h.t.to_bits(),
            h.geom_id,
            h.prim_id,
            h.u.to_bits(),
            h.v.to_bits(),
            h.normal.x.to_bits(),
            h.normal.y.to_bits(),
            h.normal.z.to_bits(),
        ]
    })
}

/// The lanes in use of `n` rays' hit packets, in ray order.
fn unpacked(hits: &[HitPacket], n: usize) -> Vec<Option<Hit>> {
    (0..n).map(|i| hits[i / LANES].get(i % LANES)).collect()
}

/// `intersect_packets` and `occluded_packets` against the 16-wide batches on the same rays, for
/// ray counts that fill no packet, exactly one, one and a bit, and many with a ragged end.
fn check_packets_against_batches(s: &CommittedScene, rays: &[Ray], what: &str) {
    for coherence in [Coherence::Coherent, Coherence::Incoherent] {
        for n in [0, 1, 15, 16, 17, 1000] {
            let rays = &rays[..n];
            let packets = packed(rays);
            let at = format!("{what}, {n} rays, {coherence:?}");

            let mut batch = vec![None; n];
            s.intersect_batch_width(rays, &mut batch, PacketWidth::Sixteen, coherence);
            // Stale answers in the output must not survive: start from hits everywhere.
            let mut hits = vec![
                HitPacket {
                    geom_id: [7; LANES],
                    ..Default::default()
                };
                packets.len()
            ];
            s.intersect_packets(&packets, n, &mut hits, coherence);
            let got = unpacked(&hits, n);
            for (i, (g, b)) in got.iter().zip(&batch).enumerate() {
                assert_eq!(bits(*g), bits(*b), "{at}: ray {i}");
            }
            if s.packet_width() == PacketWidth::Sixteen {
                let mut native = vec![None; n];
                s.intersect_batch(rays, &mut native, coherence);
                assert_eq!(
                    got.iter().map(|h| bits(*h)).collect::<Vec<_>>(),
                    native.iter().map(|h| bits(*h)).collect::<Vec<_>>(),
                    "{at}: against intersect_batch"
                );
            }

            let mut occ = vec![false; n];
            s.occluded_batch_width(rays, &mut occ, PacketWidth::Sixteen, coherence);
            let mut masks: Vec<LaneMask> = vec![LaneMask::MAX; packets.len()];
            s.occluded_packets(&packets, &lane_masks(n), &mut masks, coherence);
            for (i, &o) in occ.iter().enumerate() {
                assert_eq!(
                    masks[i / LANES] >> (i % LANES) & 1 == 1,
                    o,
                    "{at}: occlusion of ray {i}"
                );
            }
            for (k, &m) in masks.iter().enumerate() {
                let used = (n - k * LANES).min(LANES);
                assert_eq!(
                    u32::from(m) >> used,
                    0,
                    "{at}: packet {k} has bits set past its {used} lanes ({m:#06x})"
                );
            }

            // Sparse packets: only the lanes each mask marks are traced, and answered.
            let active: Vec<LaneMask> = (0..packets.len())
                .map(|k| (0x9E37u32.wrapping_mul(k as u32 + 1) >> 3) as LaneMask & lane_masks(n)[k])
                .collect();
            let mut sparse: Vec<LaneMask> = vec![LaneMask::MAX; packets.len()];
            s.occluded_packets(&packets, &active, &mut sparse, coherence);
            for (k, (&a, &m)) in active.iter().zip(&sparse).enumerate() {
                assert_eq!(m & !a, 0, "{at}: packet {k} answers lanes it was not given");
                for i in 0..LANES {
                    if a & (1 << i) != 0 {
                        assert_eq!(
                            m >> i & 1 == 1,
                            occ[k * LANES + i],
                            "{at}: sparse occlusion of ray {}",
                            k * LANES + i
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn packets_agree_bit_for_bit_with_batches() {
    let s = sphere_scene(SceneFlags::default(), BuildQuality::Medium);
    let rays = random_rays(1000, 4);
    let hits = rays.iter().filter(|r| s.intersect(r).is_some()).count();
    assert!(hits > 200 && hits < 900, "{hits} hits");
    check_packets_against_batches(&s, &rays, "spheres");
    let robust = sphere_scene(
        SceneFlags {
            robust: true,
            compact: true,
        },
        BuildQuality::High,
    );
    check_packets_against_batches(&robust, &rays, "spheres, robust and compact");
}

#[test]
fn packets_agree_bit_for_bit_with_batches_on_the_bunny() {
    let Some(m) = common::shared_obj("stanford-bunny.obj") else {
        return;
    };
    let mut b = SceneBuilder::new(&Device::new().unwrap()).unwrap();
    b.attach_triangle_mesh("bunny", &m.positions, &m.triangles)
        .unwrap();
    let s = b.commit().unwrap();
    let (lo, hi) = common::bounds(&m);
    // Camera rays (mostly hits, coherent) and rays from inside the bounds (mixed).
    let mut rays = common::camera_rays(lo, hi, 23, Vec3::new(0.3, 0.2, 1.0));
    rays.extend(common::random_rays(lo, hi, 1000 - rays.len(), 5));
    let hits = rays.iter().filter(|r| s.intersect(r).is_some()).count();
    assert!(hits > 200 && hits < 900, "{hits} hits");
    check_packets_against_batches(&s, &rays, "bunny");
}

/// The Embree backend answers the trait's packet queries with its own packets, which give what
/// its batches give.
#[test]
fn the_backend_overrides_the_packet_queries() {
    let m = icosphere(3);
    let geoms = [common::geometry("sphere", &m)];
    let a = accel::build(Backend::default(), &geoms).unwrap();
    let rays = random_rays(300, 6);
    let packets = packed(&rays);
    let mut batch = vec![None; rays.len()];
    a.intersect_batch(&rays, &mut batch, Coherence::Incoherent);
    let mut hits = vec![HitPacket::default(); packets.len()];
    a.intersect_packets(&packets, rays.len(), &mut hits, Coherence::Incoherent);
    let got = unpacked(&hits, rays.len());
    assert_eq!(
        got.iter().map(|h| bits(*h)).collect::<Vec<_>>(),
        batch.iter().map(|h| bits(*h)).collect::<Vec<_>>()
    );
    let mut occ = vec![false; rays.len()];
    a.occluded_batch(&rays, &mut occ, Coherence::Incoherent);
    let mut masks = vec![0; packets.len()];
    a.occluded_packets(
        &packets,
        &lane_masks(rays.len()),
        &mut masks,
        Coherence::Incoherent,
    );
    for (i, &o) in occ.iter().enumerate() {
        assert_eq!(masks[i / LANES] >> (i % LANES) & 1 == 1, o, "ray {i}");
    }
    assert_eq!(masks.last().copied().unwrap() >> (rays.len() % LANES), 0);
}

#[test]
#[should_panic(expected = "intersect_packets: 17 rays need 2 packets, got 1 rays and 2 hits")]
fn intersect_packets_panics_with_too_few_ray_packets() {
    let s = sphere_scene(SceneFlags::default(), BuildQuality::Low);
    let mut hits = vec![HitPacket::default(); 2];
    s.intersect_packets(&[RayPacket::default()], 17, &mut hits, Coherence::Coherent);
}

#[test]
#[should_panic(expected = "intersect_packets: 33 rays need 3 packets, got 3 rays and 2 hits")]
fn intersect_packets_panics_with_too_few_hit_packets() {
    let s = sphere_scene(SceneFlags::default(), BuildQuality::Low);
    let mut hits = vec![HitPacket::default(); 2];
    let rays = vec![RayPacket::default(); 3];
    s.intersect_packets(&rays, 33, &mut hits, Coherence::Coherent);
}

#[test]
#[should_panic(expected = "occluded_packets: 2 packets of rays, got 1 ray packets and 2 masks")]
fn occluded_packets_panics_with_too_few_ray_packets() {
    let s = sphere_scene(SceneFlags::default(), BuildQuality::Low);
    s.occluded_packets(
        &[RayPacket::default()],
        &lane_masks(17),
        &mut [0; 2],
        Coherence::Incoherent,
    );
}

#[test]
#[should_panic(expected = "occluded_packets: 1 packets of rays, got 1 ray packets and 0 masks")]
fn occluded_packets_panics_with_too_few_masks() {
    let s = sphere_scene(SceneFlags::default(), BuildQuality::Low);
    s.occluded_packets(
        &[RayPacket::default()],
        &lane_masks(16),
        &mut [],
        Coherence::Incoherent,
    );
}

#[test]
#[should_panic(expected = "intersect_packets: 17 rays need 2 packets")]
fn the_backend_panics_with_too_few_packets() {
    let m = icosphere(1);
    let a = accel::build(Backend::default(), &[common::geometry("sphere", &m)]).unwrap();
    let mut hits = vec![HitPacket::default(); 2];
    a.intersect_packets(&[RayPacket::default()], 17, &mut hits, Coherence::Coherent);
}
