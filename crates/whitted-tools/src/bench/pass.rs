//! One timed pass of a workload's rays through a built subject ([`Built`]): single-ray,
//! batched or packet calls ([`Mode`]), through the wrapper's [`Intersector`] or raw Embree,
//! over the chunks of a [`RaySet`] on the current rayon pool; and a sample, passes repeated
//! until a minimum time has elapsed.

use super::rays::PacketRays;
use super::{BenchError, RaySet, Subject, Workload};
use rayon::prelude::*;
use std::time::{Duration, Instant};
use whitted::accel::{self, Intersector};
use whitted::embree::raw::{RawRays, RawScene, RawTally};
use whitted::mesh::Geometry;
use whitted::ray::{lanes_in, packets_for, Hit, HitPacket, LaneMask, Ray};

/// Single-ray calls, batched calls over rays, or calls over ray packets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Mode {
    /// `intersect_batch` / `occluded_batch` per chunk of [`Ray`]s (Embree: converted to
    /// 16-wide packets and back inside the call; raw: `rtcIntersect16` / `rtcOccluded16`).
    Batch,
    /// `intersect_packets` / `occluded_packets` per chunk of ray packets built beforehand
    /// ([`PacketRays`]), the calls the renderer traces with (Embree through the wrapper only,
    /// [`Subject::has_packet_mode`]; its raw counterpart is raw Embree's batch).
    Packets,
    /// One `intersect` / `occluded` call per ray (raw: `rtcIntersect1` / `rtcOccluded1`).
    Single,
}

impl Mode {
    /// Short name for tables and CSV.
    pub fn name(self) -> &'static str {
        match self {
            Self::Batch => "batch",
            Self::Packets => "packets",
            Self::Single => "single",
        }
    }

    /// Every mode, in the order throughput figures are measured and listed.
    pub const ALL: [Mode; 3] = [Self::Batch, Self::Packets, Self::Single];

    /// Whether this mode is measured of `subject`: batches always, single rays and packets
    /// where they are a different code path ([`Subject::has_single_mode`],
    /// [`Subject::has_packet_mode`]).
    pub fn measured_for(self, subject: Subject) -> bool {
        match self {
            Self::Batch => true,
            Self::Packets => subject.has_packet_mode(),
            Self::Single => subject.has_single_mode(),
        }
    }

    /// The mode of raw Embree that does the same work as this mode of the wrapper: raw
    /// Embree's batch already reads packets built beforehand, so it stands for packets too.
    pub fn raw_counterpart(self) -> Mode {
        match self {
            Self::Packets => Self::Batch,
            m => m,
        }
    }
}

/// A subject, built: the structure its rays are traced through.
pub enum Built {
    /// A backend behind the wrapper's trait.
    Wrapped(Box<dyn Intersector>),
    /// Raw Embree.
    Raw(RawScene),
}

impl Built {
    /// Builds `subject` over `geoms`; `scene` names the scene in the error.
    pub fn build(
        subject: Subject,
        geoms: &[Geometry<'_>],
        scene: &str,
    ) -> Result<Self, BenchError> {
        match subject {
            Subject::RawEmbree(o) => RawScene::build(geoms, o.quality, o.robust)
                .map(Built::Raw)
                .map_err(|source| BenchError::RawBuild {
                    scene: scene.into(),
                    source,
                }),
            Subject::Backend(backend) => {
                accel::build(backend, geoms)
                    .map(Built::Wrapped)
                    .map_err(|source| BenchError::Build {
                        subject: subject.label(),
                        scene: scene.into(),
                        source,
                    })
            }
        }
    }

    /// The wrapped intersector (`None` for raw Embree).
    pub fn intersector(&self) -> Option<&dyn Intersector> {
        match self {
            Built::Wrapped(a) => Some(a.as_ref()),
            Built::Raw(_) => None,
        }
    }

    /// Bytes of the structure as the backend reports them; 0 for raw Embree, which has no
    /// memory monitor.
    pub fn memory_bytes(&self) -> usize {
        self.intersector().map_or(0, |a| a.stats().memory_bytes)
    }
}

/// The output buffers of one chunk's batched and packet calls, reused across passes.
pub struct ChunkOutput {
    hits: Vec<Option<Hit>>,
    occluded: Vec<bool>,
    hit_packets: Vec<HitPacket>,
    occluded_masks: Vec<LaneMask>,
}

impl ChunkOutput {
    /// Buffers for `n` rays.
    pub fn new(n: usize) -> Self {
        Self {
            hits: vec![None; n],
            occluded: vec![false; n],
            hit_packets: vec![HitPacket::default(); packets_for(n)],
            occluded_masks: vec![0; packets_for(n)],
        }
    }
}

/// Traces one chunk of workload `w`'s rays through a wrapped intersector (occlusion for
/// shadow rays, closest hit otherwise) and tallies what it found as [`trace_raw`] does, so
/// that a pass of either reads every result once and the two compare like for like.
///
/// Single-ray calls are tallied as they return, the way the raw loop reads Embree's result in
/// place. Storing every `Option<Hit>` first and counting afterwards is the benchmark's work,
/// not the wrapper's: it cost the wrapper 3–8% of a pass against raw Embree, which stores
/// nothing. Batched and packet calls fill `out` (their interfaces write a slice) and are
/// tallied from it, in ray order, so that every mode sums the same distances in the same
/// order. Packet calls read `packets`, the same rays as `rays` converted beforehand (as raw
/// Embree's are), and are given every lane of them ([`PacketRays::active`]).
pub fn trace_wrapped(
    accel: &dyn Intersector,
    w: Workload,
    mode: Mode,
    rays: &[Ray],
    packets: &PacketRays,
    out: &mut ChunkOutput,
) -> RawTally {
    let c = w.coherence();
    let mut tally = RawTally::default();
    match (w, mode) {
        (Workload::Shadow, Mode::Batch) => {
            accel.occluded_batch(rays, &mut out.occluded, c);
            tally.hits = out.occluded.iter().map(|&o| u64::from(o)).sum();
        }
        (Workload::Shadow, Mode::Packets) => {
            let masks = &mut out.occluded_masks;
            accel.occluded_packets(&packets.packets, &packets.active, masks, c);
            tally.hits = masks.iter().map(|m| u64::from(m.count_ones())).sum();
        }
        (Workload::Shadow, Mode::Single) => {
            for r in rays {
                tally.hits += u64::from(accel.occluded(r));
            }
        }
        (_, Mode::Batch) => {
            accel.intersect_batch(rays, &mut out.hits, c);
            for h in out.hits.iter().flatten() {
                tally.hits += 1;
                tally.t_sum += f64::from(h.t);
            }
        }
        (_, Mode::Packets) => {
            let n = packets.len;
            accel.intersect_packets(&packets.packets, n, &mut out.hit_packets, c);
            for (k, h) in out.hit_packets.iter().enumerate() {
                for i in 0..lanes_in(k, n) {
                    if h.geom_id[i] != HitPacket::MISS {
                        tally.hits += 1;
                        tally.t_sum += f64::from(h.t[i]);
                    }
                }
            }
        }
        (_, Mode::Single) => {
            for r in rays {
                if let Some(h) = accel.intersect(r) {
                    tally.hits += 1;
                    tally.t_sum += f64::from(h.t);
                }
            }
        }
    }
    tally
}

/// Traces one chunk of workload `w`'s rays through raw Embree. Packets are its batch
/// ([`Mode::raw_counterpart`]): its rays are in packets before any call.
pub fn trace_raw(raw: &RawScene, w: Workload, mode: Mode, rays: &RawRays) -> RawTally {
    let c = w.coherence();
    match (w, mode.raw_counterpart()) {
        (Workload::Shadow, Mode::Single) => raw.occluded1(rays),
        (Workload::Shadow, _) => raw.occluded16(rays, c),
        (_, Mode::Single) => raw.intersect1(rays),
        (_, _) => raw.intersect16(rays, c),
    }
}

/// Output buffers for every chunk of one workload.
pub(super) fn outputs(set: &RaySet, w: Workload) -> Vec<ChunkOutput> {
    set.chunks(w)
        .iter()
        .map(|c| ChunkOutput::new(c.len()))
        .collect()
}

/// One pass of a workload through a built subject on the current rayon pool, the threads
/// taking chunks in turn; returns the hit count.
pub(super) fn pass(
    built: &Built,
    set: &RaySet,
    w: Workload,
    mode: Mode,
    out: &mut [ChunkOutput],
) -> u64 {
    match built {
        Built::Wrapped(accel) => {
            let accel = accel.as_ref();
            set.chunks(w)
                .par_iter()
                .zip(set.packet_chunks(w))
                .zip(out.par_iter_mut())
                // The whole tally is kept, as the raw pass's is (its loops are compiled apart),
                // so that the sum of distances is not optimised away on this side only.
                .map(|((rays, packets), out)| {
                    std::hint::black_box(trace_wrapped(accel, w, mode, rays, packets, out)).hits
                })
                .sum()
        }
        Built::Raw(raw) => {
            set.raw_chunks(w)
                .par_iter()
                .map(|rays| trace_raw(raw, w, mode, rays))
                .reduce(RawTally::default, |mut a, b| {
                    a.add(b);
                    a
                })
                .hits
        }
    }
}

/// A timed sample: seconds per pass, the hit count, and the share of the threads' time they
/// waited for a CPU that another process held (`None` where `/proc` does not tell).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Wall-clock seconds per pass.
    pub seconds: f64,
    /// Hits (or occluded rays) in one pass.
    pub hits: u64,
    /// [`crate::machine::wait_share`] over the sample.
    pub waited: Option<f64>,
}

/// A sample is taken again (up to [`Retry::tries`] times in all) when its threads waited for a
/// CPU for more than this share of their time: a neighbour held one of our cores.
pub const DISTURBED: f64 = 0.03;

/// How often a disturbed sample is taken again.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Retry {
    /// Attempts in all, at least 1.
    pub tries: usize,
}

/// Of `tries` attempts of `take` (stopping at the first undisturbed one), the least
/// disturbed; attempts that cannot tell their disturbance are taken as they are.
pub fn least_disturbed<T>(
    tries: usize,
    mut take: impl FnMut() -> (T, Option<f64>),
) -> (T, Option<f64>) {
    let mut best = take();
    for _ in 1..tries.max(1) {
        match best.1 {
            Some(w) if w > DISTURBED => {}
            _ => break,
        }
        let next = take();
        if next.1.is_some_and(|w| w < best.1.unwrap_or(f64::INFINITY)) {
            best = next;
        }
    }
    best
}

/// A sample: passes repeated until `min` has elapsed; seconds per pass and the hit count,
/// on the current pool (`threads` of them), taken again as [`least_disturbed`] says.
pub(super) fn sample(
    built: &Built,
    set: &RaySet,
    w: Workload,
    mode: Mode,
    out: &mut [ChunkOutput],
    min: Duration,
    retry: Retry,
) -> Sample {
    let threads = rayon::current_num_threads();
    let (s, waited) = least_disturbed(retry.tries, || {
        let sched = crate::machine::sched_totals();
        let start = Instant::now();
        let mut passes = 0u32;
        let mut hits;
        loop {
            hits = pass(built, set, w, mode, out);
            passes += 1;
            if start.elapsed() >= min {
                break;
            }
        }
        let wall = start.elapsed().as_secs_f64();
        let waited = crate::machine::wait_share(sched, wall, threads);
        ((wall / passes as f64, hits), waited)
    });
    Sample {
        seconds: s.0,
        hits: s.1,
        waited,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use whitted::mesh::procedural::{scattered_rays, scattered_spheres};

    /// On the same rays, in chunks of which some are not a multiple of 16 rays long, the
    /// wrapper's packet pass finds exactly the hits and the sum of distances of its single and
    /// batched passes, and of raw Embree's; for closest hits with either hint, and occlusion.
    #[test]
    fn every_mode_tallies_the_same_hits_and_distances() {
        let mesh = scattered_spheres(20, 2, 3);
        let geoms = [Geometry {
            filter: None,
            name: "spheres",
            positions: &mesh.positions,
            triangles: &mesh.triangles,
        }];
        let wrapped = Built::build(Subject::EMBREE_MEDIUM, &geoms, "spheres").unwrap();
        let raw = Built::build(Subject::RAW_EMBREE_MEDIUM, &geoms, "spheres").unwrap();
        let (Built::Wrapped(accel), Built::Raw(raw)) = (&wrapped, &raw) else {
            panic!("an Embree build and a raw one");
        };
        // Half the rays are short segments, so that occlusion finds some blocked and some not.
        let rays = scattered_rays(1200, 9);
        // 1024, 163 (ten packets and three lanes), 13 (one partial packet).
        let chunks = [&rays[..1024], &rays[1024..1187], &rays[1187..]];
        for w in Workload::ALL {
            let tally = |mode: Mode| {
                let mut all = RawTally::default();
                for c in chunks {
                    let packets = PacketRays::new(c);
                    let mut out = ChunkOutput::new(c.len());
                    all.add(trace_wrapped(
                        accel.as_ref(),
                        w,
                        mode,
                        c,
                        &packets,
                        &mut out,
                    ));
                }
                all
            };
            let raw_tally = |mode: Mode| {
                let mut all = RawTally::default();
                for c in chunks {
                    all.add(trace_raw(raw, w, mode, &RawRays::new(c)));
                }
                all
            };
            let packets = tally(Mode::Packets);
            assert!(
                packets.hits > 50 && packets.hits < 1150,
                "{w:?}: {packets:?}"
            );
            assert_eq!(
                packets.t_sum > 0.0,
                w != Workload::Shadow,
                "{w:?}: {packets:?}"
            );
            for (what, other) in [
                ("batch", tally(Mode::Batch)),
                ("single", tally(Mode::Single)),
                ("raw rtc*16", raw_tally(Mode::Batch)),
                ("raw packets", raw_tally(Mode::Packets)),
                ("raw rtc*1", raw_tally(Mode::Single)),
            ] {
                assert_eq!(packets, other, "{w:?}: packets against {what}");
            }
        }
    }

    #[test]
    fn the_least_disturbed_attempt_is_kept() {
        // Disturbed, more disturbed, quiet: stops at the quiet one.
        let mut waits = [0.2, 0.5, 0.01, 0.0].into_iter();
        let mut n = 0;
        let (v, w) = least_disturbed(5, || {
            n += 1;
            (n, waits.next())
        });
        assert_eq!((v, w, n), (3, Some(0.01), 3));
        // Never quiet: the least disturbed of the three attempts.
        let mut waits = [0.2, 0.1, 0.4].into_iter();
        let mut n = 0;
        let (v, w) = least_disturbed(3, || {
            n += 1;
            (n, waits.next())
        });
        assert_eq!((v, w), (2, Some(0.1)));
        // Quiet at once, or no way to tell: one attempt.
        let mut n = 0;
        assert_eq!(
            least_disturbed(3, || {
                n += 1;
                (n, Some(0.0))
            }),
            (1, Some(0.0))
        );
        let mut n = 0;
        assert_eq!(
            least_disturbed(3, || {
                n += 1;
                (n, None)
            }),
            (1, None)
        );
    }
}
