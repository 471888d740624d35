//! The committed, immutable scene, [`CommittedScene`]: closest-hit and occlusion queries,
//! single rays and 4/8/16-wide packets, from any number of threads.

use super::builder::SceneHandle;
use super::settings::{coherence_flags, BuildQuality, PacketWidth, SceneFlags};
use super::sys;
use super::Device;
use crate::ray::{
    lanes_in, packets_for, Coherence, Hit, HitPacket, LaneMask, Ray, RayPacket, LANES,
};
use glam::{Vec3, Vec4};
use multiversion::multiversion;
use std::os::raw::c_int;
use std::time::Duration;

/// A committed, immutable Embree scene. `Send + Sync`: query it from any number of threads.
pub struct CommittedScene {
    // Field order matters for drop: the scene goes before our handle on the device.
    pub(super) scene: SceneHandle,
    pub(super) device: Device,
    pub(super) geometries: usize,
    pub(super) triangles: usize,
    pub(super) bounds: (Vec3, Vec3),
    pub(super) packet: PacketWidth,
    pub(super) build_time: Duration,
    pub(super) memory_bytes: usize,
    pub(super) quality: BuildQuality,
    pub(super) flags: SceneFlags,
    /// The hit filters the geometries' user pointers point to: dropped after `scene`
    /// (declared after it), so they outlive every query and the scene itself.
    pub(super) filters: Vec<std::sync::Arc<crate::mesh::filter::GuardedFilter>>,
}

// SAFETY: Embree allows `rtcIntersect*`/`rtcOccluded*` on a committed scene from any number
// of threads concurrently ("the scene must be committed ... then it may be traced from
// multiple threads"); `CommittedScene` offers nothing that modifies the scene.
unsafe impl Sync for CommittedScene {}

/// Lanes' `valid` masks must be aligned to the packet size (up to 64 bytes for 16 lanes).
#[repr(C, align(64))]
struct Valid<const N: usize>([c_int; N]);

/// Our ray as Embree's single-ray struct (all lanes of the mask, time 0), field by field: the
/// raw benchmark's conversion, done once before any timing. The queries use [`RayRows`].
#[cfg(feature = "raw-embree")]
#[inline]
pub(super) fn to_rtc_ray(r: &Ray) -> sys::RTCRay {
    sys::RTCRay {
        org_x: r.origin.x,
        org_y: r.origin.y,
        org_z: r.origin.z,
        tnear: r.tmin,
        dir_x: r.dir.x,
        dir_y: r.dir.y,
        dir_z: r.dir.z,
        time: 0.0,
        tfar: r.tmax,
        mask: u32::MAX,
        id: 0,
        flags: 0,
    }
}

/// Embree's `RTCRay` as the three 16-byte rows it is laid out in: `org_x, org_y, org_z,
/// tnear`; `dir_x, dir_y, dir_z, time`; `tfar` (its bits), `mask, id, flags`.
///
/// Embree starts a single-ray query with aligned 16-byte loads of the origin and direction
/// rows. Built field by field, the struct is written by stores of mixed widths (the fields of
/// [`Ray`] are ordered differently) that straddle those rows, and a load that spans several
/// recent stores cannot be forwarded from them: it waits until they reach the cache, a stall
/// on every call. Each row here is a [`Vec4`], a vector register on SIMD targets, so it is
/// assembled in a register and written with one 16-byte store (arrays of four floats are not
/// enough: the compiler merges their element stores with the neighbouring ones into the same
/// straddling pattern).
#[derive(Clone, Copy)]
#[repr(C, align(16))]
struct RayRows {
    org: Vec4,
    dir: Vec4,
    /// `mask`, `id` and `flags` are integers; a float lane carries their bits unchanged.
    rest: Vec4,
}

impl RayRows {
    /// `r` with all lanes of the mask, time 0, id 0 and no flags.
    #[inline(always)]
    fn new(r: &Ray) -> Self {
        Self {
            org: Vec4::new(r.origin.x, r.origin.y, r.origin.z, r.tmin),
            dir: Vec4::new(r.dir.x, r.dir.y, r.dir.z, 0.0),
            rest: Vec4::new(r.tmax, f32::from_bits(u32::MAX), 0.0, 0.0),
        }
    }

    /// `tfar` as Embree left it.
    #[inline(always)]
    fn tfar(&self) -> f32 {
        self.rest.x
    }
}

/// Embree's `RTCRayHit` with the ray as [`RayRows`].
#[repr(C, align(16))]
struct RayHitRows {
    ray: RayRows,
    hit: sys::RTCHit,
}

impl RayHitRows {
    /// `r`, and a hit record that says "no hit".
    #[inline(always)]
    fn new(r: &Ray) -> Self {
        Self {
            ray: RayRows::new(r),
            hit: sys::RTCHit {
                geomID: sys::RTC_INVALID_GEOMETRY_ID,
                ..Default::default()
            },
        }
    }
}

// The rows are the installed headers' structs byte for byte (the queries pass them to Embree
// as those structs): same size and alignment, and every field where the rows put it.
const _: () = {
    use std::mem::{align_of, offset_of, size_of};
    assert!(size_of::<RayRows>() == size_of::<sys::RTCRay>());
    assert!(align_of::<RayRows>() == align_of::<sys::RTCRay>());
    assert!(size_of::<Vec4>() == 16);
    assert!(offset_of!(sys::RTCRay, org_x) == offset_of!(RayRows, org));
    assert!(offset_of!(sys::RTCRay, org_y) == offset_of!(RayRows, org) + 4);
    assert!(offset_of!(sys::RTCRay, org_z) == offset_of!(RayRows, org) + 8);
    assert!(offset_of!(sys::RTCRay, tnear) == offset_of!(RayRows, org) + 12);
    assert!(offset_of!(sys::RTCRay, dir_x) == offset_of!(RayRows, dir));
    assert!(offset_of!(sys::RTCRay, dir_y) == offset_of!(RayRows, dir) + 4);
    assert!(offset_of!(sys::RTCRay, dir_z) == offset_of!(RayRows, dir) + 8);
    assert!(offset_of!(sys::RTCRay, time) == offset_of!(RayRows, dir) + 12);
    assert!(offset_of!(sys::RTCRay, tfar) == offset_of!(RayRows, rest));
    assert!(offset_of!(sys::RTCRay, mask) == offset_of!(RayRows, rest) + 4);
    assert!(offset_of!(sys::RTCRay, id) == offset_of!(RayRows, rest) + 8);
    assert!(offset_of!(sys::RTCRay, flags) == offset_of!(RayRows, rest) + 12);
    assert!(size_of::<RayHitRows>() == size_of::<sys::RTCRayHit>());
    assert!(align_of::<RayHitRows>() == align_of::<sys::RTCRayHit>());
    assert!(offset_of!(sys::RTCRayHit, ray) == offset_of!(RayHitRows, ray));
    assert!(offset_of!(sys::RTCRayHit, hit) == offset_of!(RayHitRows, hit));
};

/// Embree's Ng is `(v0 - v1) × (v2 - v0)`, which is `(v1 - v0) × (v2 - v0)` up to sign
/// and length; we return the unit normal of the documented winding (see [`Hit::normal`]).
#[inline]
fn hit_from(t: f32, geom: u32, prim: u32, u: f32, v: f32, ng: Vec3) -> Option<Hit> {
    (geom != sys::RTC_INVALID_GEOMETRY_ID).then(|| Hit {
        t,
        geom_id: geom,
        prim_id: prim,
        u,
        v,
        normal: ng * unit_scale(ng.x, ng.y, ng.z),
    })
}

/// The hit a single-ray query left in `rh`, if any.
#[inline]
fn single_hit(rh: &RayHitRows) -> Option<Hit> {
    let h = &rh.hit;
    // Embree has just written these fields one 4-byte store at a time. A load that spans two
    // of those stores cannot be forwarded from them and waits until both reach the cache,
    // and the compiler merged `Ng_x` with `Ng_y` and `u` with `v` into such 8-byte loads (the
    // `u, v` load held a fifth of the wrapper's own samples). Volatile reads keep those five
    // loads 4 bytes wide. `tfar`, `geomID` and `primID` are read with 4-byte loads as they
    // are (the compiled code was checked), and a single-ray caller uses every field anyway.
    let read = |f: &f32| {
        // SAFETY: `f` is a reference to an initialised, aligned `f32` in `rh`.
        unsafe { std::ptr::read_volatile(f) }
    };
    hit_from(
        rh.ray.tfar(),
        h.geomID,
        h.primID,
        read(&h.u),
        read(&h.v),
        Vec3::new(read(&h.Ng_x), read(&h.Ng_y), read(&h.Ng_z)),
    )
}

/// The factor that makes Embree's `Ng` a unit normal: `1 / |Ng|`, or 0 where that is not a
/// finite positive number, as [`Vec3::normalize_or_zero`] computes it. Every query path, single
/// rays included, scales `Ng` by it, so that they all agree bit for bit.
#[inline(always)]
fn unit_scale(x: f32, y: f32, z: f32) -> f32 {
    let rcp = 1.0 / (x * x + y * y + z * z).sqrt();
    // The factor `rcp.is_finite() && rcp > 0.0` would pick, in one comparison (the compiler
    // turns that test into integer tests of the bits, lane by lane, off the vector registers):
    // a sum of squares is never negative or -0, so `rcp` is +0 (a sum of +inf, where keeping
    // it gives 0 too), positive, +inf or NaN, and `< inf` fails for the last two only.
    if rcp < f32::INFINITY {
        rcp
    } else {
        0.0
    }
}

/// [`unit_scale`] per lane, in one loop over the arrays that the compiler vectorises, instead
/// of a scalar square root per hit.
#[inline(always)]
fn unit_scales<const N: usize>(x: &[f32; N], y: &[f32; N], z: &[f32; N]) -> [f32; N] {
    let mut k = [0f32; N];
    for i in 0..N {
        k[i] = unit_scale(x[i], y[i], z[i]);
    }
    k
}

/// Embree's `valid` mask for a packet whose first `lanes` lanes are in use.
#[inline(always)]
fn set_valid<const N: usize>(valid: &mut Valid<N>, lanes: usize) {
    for (i, v) in valid.0.iter_mut().enumerate() {
        *v = if i < lanes { -1 } else { 0 };
    }
}

// A lane that Embree reports no hit for is a miss in a `HitPacket` without translation.
const _: () = assert!(HitPacket::MISS == sys::RTC_INVALID_GEOMETRY_ID);

/// The packet loop of [`CommittedScene::intersect_packets`] (`rays` and `hits` hold exactly
/// the packets of the `n` rays), compiled for AVX-512 and AVX2 as well as baseline x86-64
/// and run on the best the CPU has: the copies into and out of Embree's packet and the
/// unit-normal scaling are 16-lane loops, one instruction per field on AVX-512 and four on
/// the baseline. Every path gives the same bits (copies, and correctly rounded square roots
/// and divisions).
#[multiversion(targets(
    "x86_64+avx512f+avx512vl+avx512bw+avx512dq+avx2+fma+bmi1+bmi2+lzcnt+popcnt",
    "x86_64+avx2+fma+bmi1+bmi2+lzcnt+popcnt"
))]
fn intersect_packets_in(
    scene: &CommittedScene,
    rays: &[RayPacket],
    n: usize,
    hits: &mut [HitPacket],
    coherence: Coherence,
) {
    let mut args = sys::intersect_arguments(coherence_flags(coherence));
    // Embree reads but never writes time, mask and flags: set them once, not per packet.
    let mut rh = sys::RTCRayHit16 {
        ray: sys::RTCRay16 {
            mask: [u32::MAX; LANES],
            ..Default::default()
        },
        ..Default::default()
    };
    let mut valid = Valid::<LANES>([0; LANES]);
    for (k, (p, out)) in rays.iter().zip(hits.iter_mut()).enumerate() {
        set_valid(&mut valid, lanes_in(k, n));
        rh.ray.org_x = p.org_x;
        rh.ray.org_y = p.org_y;
        rh.ray.org_z = p.org_z;
        rh.ray.tnear = p.tmin;
        rh.ray.dir_x = p.dir_x;
        rh.ray.dir_y = p.dir_y;
        rh.ray.dir_z = p.dir_z;
        rh.ray.tfar = p.tmax;
        rh.hit.geomID = [sys::RTC_INVALID_GEOMETRY_ID; LANES];
        // SAFETY: committed scene; `rh` has the installed header's layout and 64-byte
        // alignment (see build.rs), `valid` is aligned to 64 bytes and masks off the lanes
        // past `n`; `args` is initialised as the header's `rtcInitIntersectArguments` does.
        unsafe { sys::rtcIntersect16(valid.0.as_ptr(), scene.scene.0, &mut rh, &mut args) };
        let h = &rh.hit;
        let s = unit_scales(&h.Ng_x, &h.Ng_y, &h.Ng_z);
        out.t = rh.ray.tfar;
        out.u = h.u;
        out.v = h.v;
        out.geom_id = h.geomID;
        out.prim_id = h.primID;
        for (i, &k) in s.iter().enumerate() {
            out.ng_x[i] = h.Ng_x[i] * k;
            out.ng_y[i] = h.Ng_y[i] * k;
            out.ng_z[i] = h.Ng_z[i] * k;
        }
    }
}

/// The packet loop of [`CommittedScene::occluded_packets`] (`rays` and `occluded` hold the
/// packets `active` marks), compiled as [`intersect_packets_in`] is.
#[multiversion(targets(
    "x86_64+avx512f+avx512vl+avx512bw+avx512dq+avx2+fma+bmi1+bmi2+lzcnt+popcnt",
    "x86_64+avx2+fma+bmi1+bmi2+lzcnt+popcnt"
))]
fn occluded_packets_in(
    scene: &CommittedScene,
    rays: &[RayPacket],
    active: &[LaneMask],
    occluded: &mut [LaneMask],
    coherence: Coherence,
) {
    let mut args = sys::occluded_arguments(coherence_flags(coherence));
    // As above: time, mask and flags are only read by Embree.
    let mut ray = sys::RTCRay16 {
        mask: [u32::MAX; LANES],
        ..Default::default()
    };
    let mut valid = Valid::<LANES>([0; LANES]);
    for ((p, out), &lanes) in rays.iter().zip(occluded.iter_mut()).zip(active) {
        if lanes == 0 {
            *out = 0;
            continue;
        }
        for (i, v) in valid.0.iter_mut().enumerate() {
            *v = if lanes & (1 << i) != 0 { -1 } else { 0 };
        }
        ray.org_x = p.org_x;
        ray.org_y = p.org_y;
        ray.org_z = p.org_z;
        ray.tnear = p.tmin;
        ray.dir_x = p.dir_x;
        ray.dir_y = p.dir_y;
        ray.dir_z = p.dir_z;
        ray.tfar = p.tmax;
        // SAFETY: as in `intersect_packets_in`, for the ray part of the packet; `args` is
        // initialised as the header's `rtcInitOccludedArguments` does.
        unsafe { sys::rtcOccluded16(valid.0.as_ptr(), scene.scene.0, &mut ray, &mut args) };
        // Embree sets tfar to -inf for occluded rays. An inactive lane keeps the caller's
        // tmax, which may be anything (-inf too): its bit is cleared.
        let mut mask: LaneMask = 0;
        for (i, &t) in ray.tfar.iter().enumerate() {
            mask |= LaneMask::from(t == f32::NEG_INFINITY) << i;
        }
        *out = mask & lanes;
    }
}

macro_rules! packet_fns {
    ($intersect:ident, $occluded:ident, $n:literal, $RayHitN:ty, $RayN:ty, $rtc_i:path, $rtc_o:path) => {
        fn $intersect(
            &self,
            rays: &[Ray],
            out: &mut [Option<Hit>],
            args: &mut sys::RTCIntersectArguments,
        ) {
            let mut rh = <$RayHitN>::default();
            // Embree reads but never writes time, mask and flags: set them once, not per ray.
            rh.ray.mask = [u32::MAX; $n];
            let mut valid = Valid::<$n>([0; $n]);
            for (rays, out) in rays.chunks($n).zip(out.chunks_mut($n)) {
                for (i, r) in rays.iter().enumerate() {
                    valid.0[i] = -1;
                    rh.ray.org_x[i] = r.origin.x;
                    rh.ray.org_y[i] = r.origin.y;
                    rh.ray.org_z[i] = r.origin.z;
                    rh.ray.tnear[i] = r.tmin;
                    rh.ray.dir_x[i] = r.dir.x;
                    rh.ray.dir_y[i] = r.dir.y;
                    rh.ray.dir_z[i] = r.dir.z;
                    rh.ray.tfar[i] = r.tmax;
                }
                rh.hit.geomID = [sys::RTC_INVALID_GEOMETRY_ID; $n];
                for v in &mut valid.0[rays.len()..] {
                    *v = 0;
                }
                // SAFETY: committed scene; `rh` has the installed header's layout and alignment
                // (see build.rs), `valid` is aligned to 64 bytes; inactive lanes are masked off.
                unsafe { $rtc_i(valid.0.as_ptr(), self.scene.0, &mut rh, args) };
                let h = &rh.hit;
                let k = unit_scales(&h.Ng_x, &h.Ng_y, &h.Ng_z);
                for (i, o) in out.iter_mut().enumerate() {
                    *o = (h.geomID[i] != sys::RTC_INVALID_GEOMETRY_ID).then(|| Hit {
                        t: rh.ray.tfar[i],
                        geom_id: h.geomID[i],
                        prim_id: h.primID[i],
                        u: h.u[i],
                        v: h.v[i],
                        normal: Vec3::new(h.Ng_x[i], h.Ng_y[i], h.Ng_z[i]) * k[i],
                    });
                }
            }
        }

        fn $occluded(&self, rays: &[Ray], out: &mut [bool], args: &mut sys::RTCOccludedArguments) {
            let mut ray = <$RayN>::default();
            // As above: time, mask and flags are only read by Embree.
            ray.mask = [u32::MAX; $n];
            let mut valid = Valid::<$n>([0; $n]);
            for (rays, out) in rays.chunks($n).zip(out.chunks_mut($n)) {
                for (i, r) in rays.iter().enumerate() {
                    valid.0[i] = -1;
                    ray.org_x[i] = r.origin.x;
                    ray.org_y[i] = r.origin.y;
                    ray.org_z[i] = r.origin.z;
                    ray.tnear[i] = r.tmin;
                    ray.dir_x[i] = r.dir.x;
                    ray.dir_y[i] = r.dir.y;
                    ray.dir_z[i] = r.dir.z;
                    ray.tfar[i] = r.tmax;
                }
                for v in &mut valid.0[rays.len()..] {
                    *v = 0;
                }
                // SAFETY: as for the intersect packet above.
                unsafe { $rtc_o(valid.0.as_ptr(), self.scene.0, &mut ray, args) };
                for (i, o) in out.iter_mut().enumerate() {
                    // Embree sets tfar to -inf for occluded rays.
                    *o = ray.tfar[i] == f32::NEG_INFINITY;
                }
            }
        }
    };
}

impl CommittedScene {
    /// The closest hit along `ray` within `[tmin, tmax]`, or `None`.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let mut rh = RayHitRows::new(ray);
        let p: *mut RayHitRows = &mut rh;
        // SAFETY: committed scene; `rh` has the installed `RTCRayHit`'s size, alignment and
        // field offsets (checked at compile time above); null arguments mean Embree's defaults.
        unsafe { sys::rtcIntersect1(self.scene.0, p.cast(), std::ptr::null_mut()) };
        single_hit(&rh)
    }

    /// Whether anything blocks `ray` within `[tmin, tmax]`.
    #[inline]
    pub fn occluded(&self, ray: &Ray) -> bool {
        let mut r = RayRows::new(ray);
        let p: *mut RayRows = &mut r;
        // SAFETY: committed scene; `r` has the installed `RTCRay`'s size, alignment and field
        // offsets (checked at compile time above); null arguments mean Embree's defaults.
        unsafe { sys::rtcOccluded1(self.scene.0, p.cast(), std::ptr::null_mut()) };
        // Embree sets tfar to -inf for occluded rays.
        r.tfar() == f32::NEG_INFINITY
    }

    /// Closest hits for many rays, `out[i]` for `rays[i]`, through the widest native packets.
    ///
    /// # Panics
    /// If `rays` and `out` differ in length.
    pub fn intersect_batch(&self, rays: &[Ray], out: &mut [Option<Hit>], coherence: Coherence) {
        self.intersect_batch_width(rays, out, self.packet, coherence);
    }

    /// Occlusion for many rays, `out[i]` for `rays[i]`, through the widest native packets.
    ///
    /// # Panics
    /// If `rays` and `out` differ in length.
    pub fn occluded_batch(&self, rays: &[Ray], out: &mut [bool], coherence: Coherence) {
        self.occluded_batch_width(rays, out, self.packet, coherence);
    }

    /// [`intersect_batch`](Self::intersect_batch) with a chosen packet width.
    pub fn intersect_batch_width(
        &self,
        rays: &[Ray],
        out: &mut [Option<Hit>],
        width: PacketWidth,
        coherence: Coherence,
    ) {
        assert_eq!(
            rays.len(),
            out.len(),
            "intersect_batch: {} rays but {} outputs",
            rays.len(),
            out.len()
        );
        let mut args = sys::intersect_arguments(coherence_flags(coherence));
        match width {
            PacketWidth::One => {
                for (r, o) in rays.iter().zip(out) {
                    *o = self.intersect_with(r, &mut args);
                }
            }
            PacketWidth::Four => self.intersect4(rays, out, &mut args),
            PacketWidth::Eight => self.intersect8(rays, out, &mut args),
            PacketWidth::Sixteen => self.intersect16(rays, out, &mut args),
        }
    }

    /// [`occluded_batch`](Self::occluded_batch) with a chosen packet width.
    pub fn occluded_batch_width(
        &self,
        rays: &[Ray],
        out: &mut [bool],
        width: PacketWidth,
        coherence: Coherence,
    ) {
        assert_eq!(
            rays.len(),
            out.len(),
            "occluded_batch: {} rays but {} outputs",
            rays.len(),
            out.len()
        );
        let mut args = sys::occluded_arguments(coherence_flags(coherence));
        match width {
            PacketWidth::One => {
                for (r, o) in rays.iter().zip(out) {
                    let mut ray = RayRows::new(r);
                    let p: *mut RayRows = &mut ray;
                    // SAFETY: committed scene; `ray` has the installed `RTCRay`'s layout (checked
                    // at compile time above); `args` initialised as the header's
                    // `rtcInitOccludedArguments` does.
                    unsafe { sys::rtcOccluded1(self.scene.0, p.cast(), &mut args) };
                    *o = ray.tfar() == f32::NEG_INFINITY;
                }
            }
            PacketWidth::Four => self.occluded4(rays, out, &mut args),
            PacketWidth::Eight => self.occluded8(rays, out, &mut args),
            PacketWidth::Sixteen => self.occluded16(rays, out, &mut args),
        }
    }

    /// Closest hits of `n` rays held in packets: ray `i` is lane `i % LANES` of
    /// `rays[i / LANES]`, and its hit goes to the same lane of `hits` (a miss has
    /// `geom_id == HitPacket::MISS`). Lanes at or past `n` are not traced; their hits are
    /// unspecified. Each packet is one `rtcIntersect16` call, its arrays copied whole, with
    /// the coherence hint as query flags.
    ///
    /// The answers are those of [`intersect_batch_width`](Self::intersect_batch_width) with
    /// [`PacketWidth::Sixteen`] on the same rays, bit for bit, unit normals included: on a CPU
    /// with native 16-wide packets that is [`intersect_batch`](Self::intersect_batch). Below
    /// that width ([`packet_width`](Self::packet_width)) the call is the same: Embree then
    /// traces the lanes one by one with its single-ray kernel.
    ///
    /// # Panics
    /// If `rays` or `hits` holds fewer than `n.div_ceil(LANES)` packets.
    pub fn intersect_packets(
        &self,
        rays: &[RayPacket],
        n: usize,
        hits: &mut [HitPacket],
        coherence: Coherence,
    ) {
        let packets = packets_for(n);
        assert!(
            rays.len() >= packets && hits.len() >= packets,
            "intersect_packets: {n} rays need {packets} packets, got {} rays and {} hits",
            rays.len(),
            hits.len()
        );
        intersect_packets_in(self, &rays[..packets], n, &mut hits[..packets], coherence);
    }

    /// Occlusion of the rays in the lanes `active` marks, packet by packet (packets need not
    /// be full): bit `i` of `occluded[k]` is set when something blocks lane `i` of `rays[k]`;
    /// bits outside `active[k]` are zero. Each packet is one `rtcOccluded16` call whose valid
    /// mask is `active[k]`; the answers are those of
    /// [`occluded_batch_width`](Self::occluded_batch_width) with [`PacketWidth::Sixteen`], on
    /// any CPU (see [`intersect_packets`](Self::intersect_packets)).
    ///
    /// # Panics
    /// If `rays` or `occluded` holds fewer packets than `active`.
    pub fn occluded_packets(
        &self,
        rays: &[RayPacket],
        active: &[LaneMask],
        occluded: &mut [LaneMask],
        coherence: Coherence,
    ) {
        let packets = active.len();
        assert!(
            rays.len() >= packets && occluded.len() >= packets,
            "occluded_packets: {packets} packets of rays, got {} ray packets and {} masks",
            rays.len(),
            occluded.len()
        );
        occluded_packets_in(
            self,
            &rays[..packets],
            active,
            &mut occluded[..packets],
            coherence,
        );
    }

    #[inline]
    fn intersect_with(&self, ray: &Ray, args: &mut sys::RTCIntersectArguments) -> Option<Hit> {
        let mut rh = RayHitRows::new(ray);
        let p: *mut RayHitRows = &mut rh;
        // SAFETY: committed scene; `rh` has the installed `RTCRayHit`'s layout (checked at
        // compile time above); initialised arguments.
        unsafe { sys::rtcIntersect1(self.scene.0, p.cast(), args) };
        single_hit(&rh)
    }

    packet_fns!(
        intersect4,
        occluded4,
        4,
        sys::RTCRayHit4,
        sys::RTCRay4,
        sys::rtcIntersect4,
        sys::rtcOccluded4
    );
    packet_fns!(
        intersect8,
        occluded8,
        8,
        sys::RTCRayHit8,
        sys::RTCRay8,
        sys::rtcIntersect8,
        sys::rtcOccluded8
    );
    packet_fns!(
        intersect16,
        occluded16,
        16,
        sys::RTCRayHit16,
        sys::RTCRay16,
        sys::rtcIntersect16,
        sys::rtcOccluded16
    );

    /// The raw `RTCScene` handle, for code that measures the raw API against this wrapper.
    /// It stays valid while `self` lives; using it is as unsafe as the C API.
    pub fn as_raw(&self) -> sys::RTCScene {
        self.scene.0
    }

    /// The packet width the batched queries use by default (the widest native one).
    pub fn packet_width(&self) -> PacketWidth {
        self.packet
    }

    /// Number of meshes.
    pub fn geometry_count(&self) -> usize {
        self.geometries
    }

    /// Number of triangles over all meshes.
    pub fn triangle_count(&self) -> usize {
        self.triangles
    }

    /// Axis-aligned bounds `(lower, upper)` as Embree computed them.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.bounds
    }

    /// Wall-clock time of the commit (the BVH build).
    pub fn build_time(&self) -> Duration {
        self.build_time
    }

    /// Bytes Embree allocated for this scene (geometry buffers and BVH), from the device's
    /// memory monitor.
    pub fn memory_bytes(&self) -> usize {
        self.memory_bytes
    }

    /// The build quality it was committed with.
    pub fn build_quality(&self) -> BuildQuality {
        self.quality
    }

    /// The flags it was committed with.
    pub fn flags(&self) -> SceneFlags {
        self.flags
    }

    /// The hit filters that panicked so far (their hits were kept), one entry per geometry:
    /// check after the queries, since a filter cannot report from inside Embree.
    pub fn filter_failures(&self) -> Vec<crate::mesh::FilterFailure> {
        self.filters.iter().filter_map(|f| f.failure()).collect()
    }

    /// The device the scene lives on.
    pub fn device(&self) -> &Device {
        &self.device
    }
}

#[cfg(test)]
mod tests {
    use super::unit_scales;
    use crate::mesh::procedural::SplitMix64;

    /// The factor of `Vec3::normalize_or_zero`, written out.
    fn reference(x: f32, y: f32, z: f32) -> f32 {
        let rcp = 1.0 / (x * x + y * y + z * z).sqrt();
        if rcp.is_finite() && rcp > 0.0 {
            rcp
        } else {
            0.0
        }
    }

    /// `unit_scales` (and so `unit_scale`) gives `normalize_or_zero`'s factor bit for bit: on
    /// zero, subnormal, huge, infinite and NaN components, and on random bit patterns.
    #[test]
    fn unit_scales_match_normalize_or_zero() {
        let special = [
            0.0,
            -0.0,
            f32::MIN_POSITIVE,
            1e-30,
            -1e-40,
            1e-45,
            1.0,
            -3.5,
            1e19,
            -2e19,
            f32::MAX,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ];
        let mut cases: Vec<[f32; 3]> = Vec::new();
        for &x in &special {
            for &y in &special {
                for &z in &special {
                    cases.push([x, y, z]);
                }
            }
        }
        let mut rng = SplitMix64(11);
        cases.extend((0..10_000).map(|_| {
            let mut f = || f32::from_bits(rng.next_u64() as u32);
            [f(), f(), f()]
        }));
        for chunk in cases.chunks(16) {
            let mut xyz = [[0f32; 16]; 3];
            for (i, c) in chunk.iter().enumerate() {
                for a in 0..3 {
                    xyz[a][i] = c[a];
                }
            }
            let k = unit_scales(&xyz[0], &xyz[1], &xyz[2]);
            for (i, c) in chunk.iter().enumerate() {
                assert_eq!(
                    k[i].to_bits(),
                    reference(c[0], c[1], c[2]).to_bits(),
                    "{c:?}"
                );
            }
        }
    }
}
