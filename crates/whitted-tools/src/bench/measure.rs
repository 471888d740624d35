//! Measuring one scene ([`run_scene`]), in phases: the builds, the ray sets, ray throughput,
//! the wrapper/raw ratios from paired passes, and the renders of the scene's own frame.
//!
//! Every phase is *interleaved*: each repetition visits every case once, in an order rotated
//! from the last, so that machine drift and a noisy neighbour hit them all
//! alike; the figure reported is the median over repetitions.

use super::pass::{least_disturbed, outputs, pass, sample, Built, ChunkOutput, Mode, Retry};
use super::rays::{render_size, scaled};
use super::{
    make_rays, BenchError, BenchOptions, BuildResult, PairedRatio, RaySet, RenderResult,
    RenderSample, SceneResult, Subject, ThroughputResult, Workload,
};
use crate::machine::{
    cpu_ticks, default_threads, load_average, others_share, reset_peak_rss, rss, sched_totals,
    wait_share,
};
use crate::stats::median;
use rayon::ThreadPool;
use std::time::{Duration, Instant};
use whitted::accel::{self, Backend, Intersector};
use whitted::render::{render, RenderOptions};
use whitted::scene::Scene;

/// One thread pool per thread count measured.
fn pools(threads: &[usize]) -> Result<Vec<(usize, ThreadPool)>, BenchError> {
    threads
        .iter()
        .map(|&n| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map(|p| (n, p))
                .map_err(|e| BenchError::Threads {
                    threads: n,
                    reason: e.to_string(),
                })
        })
        .collect()
}

/// `items` rotated left by `k`: each repetition starts with a different case.
fn rotated<T: Copy>(items: &[T], k: usize) -> Vec<T> {
    let mut v = items.to_vec();
    if !v.is_empty() {
        let n = v.len();
        v.rotate_left(k % n);
    }
    v
}

/// `0..n`, the indices of `n` cases.
fn ids(n: usize) -> Vec<usize> {
    (0..n).collect()
}

/// One throughput case: a subject (by index), a workload and a mode.
#[derive(Clone, Copy)]
struct Case {
    subject: usize,
    workload: Workload,
    mode: Mode,
}

/// What every phase of one scene's measurement reads.
struct SceneRun<'a> {
    name: &'a str,
    scene: &'a Scene,
    subjects: &'a [Subject],
    opts: &'a BenchOptions,
    pools: Vec<(usize, ThreadPool)>,
    log: &'a dyn Fn(&str),
}

/// Measures one scene: builds, throughput, paired ratios (for each wrapped Embree subject
/// whose raw counterpart is among `subjects`) and (when `render_reps > 0`) renders. `log` gets
/// one line per stage.
pub fn run_scene(
    name: &str,
    scene: &Scene,
    subjects: &[Subject],
    opts: &BenchOptions,
    max_camera_rays: usize,
    log: &dyn Fn(&str),
) -> Result<SceneResult, BenchError> {
    opts.check()?;
    let load = load_average();
    let run = SceneRun {
        name,
        scene,
        subjects,
        opts,
        pools: pools(&opts.threads)?,
        log,
    };
    let (built, builds) = run.builds()?;
    let set = run.rays(&built, max_camera_rays)?;
    // One set of output buffers per workload, shared by the throughput and paired phases.
    let mut outs: Vec<Vec<ChunkOutput>> = Workload::ALL.iter().map(|&w| outputs(&set, w)).collect();
    let (throughput, cpu_scaling) = run.throughput(&built, &set, &mut outs);
    let paired = run.paired(&built, &set, &mut outs);
    let renders = run.renders(&built)?;
    Ok(SceneResult {
        name: name.into(),
        triangles: scene.triangle_count(),
        ray_image: (set.width, set.height),
        render_image: {
            let (w, h) = render_size(scene, opts.render_max_pixels);
            (w, h, scene.render.spp.max(1))
        },
        builds,
        throughput,
        renders,
        paired,
        cpu_scaling,
        load,
    })
}

impl SceneRun<'_> {
    /// Builds every subject `build_reps` times, interleaved; the last build of each is kept
    /// for the ray measurements. Around each build the process's resident memory is read
    /// (its peak reset first), for the build's peak and what it keeps.
    fn builds(&self) -> Result<(Vec<Built>, Vec<BuildResult>), BenchError> {
        let n = self.subjects.len();
        let mut built: Vec<Option<Built>> = (0..n).map(|_| None).collect();
        let mut samples: Vec<Vec<f64>> = vec![Vec::new(); n];
        let mut peaks: Vec<Option<u64>> = vec![None; n];
        let mut resident: Vec<Option<u64>> = vec![None; n];
        let mut waited: Vec<Vec<f64>> = vec![Vec::new(); n];
        for rep in 0..self.opts.build_reps {
            for i in rotated(&ids(n), rep) {
                built[i] = None; // drop the previous build first: one structure alive per subject
                let before = rss().filter(|_| reset_peak_rss()).map(|(now, _)| now);
                let sched = sched_totals();
                let t0 = Instant::now();
                let b = Built::build(self.subjects[i], &self.scene.geometries(), self.name)?;
                let secs = t0.elapsed().as_secs_f64();
                samples[i].push(secs);
                waited[i].extend(wait_share(sched, secs, default_threads()));
                if let (Some(before), Some((now, peak))) = (before, rss()) {
                    let p = peak.saturating_sub(before);
                    peaks[i] = Some(peaks[i].map_or(p, |q: u64| q.max(p)));
                    if rep == 0 {
                        resident[i] = Some(now.saturating_sub(before));
                    }
                }
                built[i] = Some(b);
            }
        }
        let built: Vec<Built> = built.into_iter().map(|b| b.expect("built")).collect();
        let results = self
            .subjects
            .iter()
            .zip(&built)
            .zip(&samples)
            .enumerate()
            .map(|(i, ((&subject, b), s))| BuildResult {
                subject,
                build_time: Duration::from_secs_f64(median(s)),
                memory_bytes: b.memory_bytes(),
                reps: s.len(),
                peak_bytes: peaks[i],
                resident_bytes: resident[i],
                waited: (!waited[i].is_empty()).then(|| median(&waited[i])),
            })
            .collect();
        (self.log)(&format!(
            "{}: {} triangles, built {} configurations x{}",
            self.name,
            self.scene.triangle_count(),
            n,
            self.opts.build_reps
        ));
        Ok((built, results))
    }

    /// The scene's ray sets, found with the first wrapped build (or, when every subject is
    /// raw Embree, a default Embree build made for the purpose).
    fn rays(&self, built: &[Built], max_camera_rays: usize) -> Result<RaySet, BenchError> {
        let owned;
        let reference: &dyn Intersector = match built.iter().find_map(Built::intersector) {
            Some(a) => a,
            None => {
                owned = accel::build(Backend::default(), &self.scene.geometries()).map_err(
                    |source| BenchError::Build {
                        subject: "embree (ray generation)".into(),
                        scene: self.name.into(),
                        source,
                    },
                )?;
                owned.as_ref()
            }
        };
        let with_raw = self.subjects.iter().any(Subject::is_raw);
        let set = make_rays(
            self.scene,
            max_camera_rays,
            reference,
            self.opts.seed,
            with_raw,
        )
        .ok_or_else(|| BenchError::Camera {
            scene: self.name.into(),
        })?;
        (self.log)(&format!(
            "{}: {} camera, {} bounce, {} shadow rays ({}x{})",
            self.name,
            set.count(Workload::Camera),
            set.count(Workload::Incoherent),
            set.count(Workload::Shadow),
            set.width,
            set.height
        ));
        Ok(set)
    }

    /// Every throughput case, by subject, workload and mode.
    fn cases(&self) -> Vec<Case> {
        let mut cases = Vec::new();
        for (subject, &s) in self.subjects.iter().enumerate() {
            for workload in Workload::ALL {
                for mode in self.modes(s) {
                    cases.push(Case {
                        subject,
                        workload,
                        mode,
                    });
                }
            }
        }
        cases
    }

    /// The modes measured of subject `s`: those asked for that it has, in [`Mode::ALL`]'s
    /// order.
    fn modes(&self, s: Subject) -> impl Iterator<Item = Mode> + '_ {
        Mode::ALL
            .into_iter()
            .filter(move |&m| m.measured_for(s) && self.opts.calls.contains(&m))
    }

    /// How disturbed samples are retried.
    fn retry(&self) -> Retry {
        Retry {
            tries: self.opts.tries,
        }
    }

    /// One untimed pass of every case on the largest pool (caches, page faults, lazy
    /// initialisation inside the backends).
    fn warm_up(
        &self,
        cases: &[Case],
        built: &[Built],
        set: &RaySet,
        outs: &mut [Vec<ChunkOutput>],
    ) {
        if let Some((_, pool)) = self.pools.iter().max_by_key(|(n, _)| *n) {
            pool.install(|| {
                for c in cases {
                    let out = &mut outs[c.workload as usize];
                    pass(&built[c.subject], set, c.workload, c.mode, out);
                }
            });
        }
    }

    /// Ray throughput of every case on every pool: `reps` interleaved samples each, after a
    /// [warm-up](Self::warm_up). Within a repetition each case is sampled on every pool back
    /// to back (the pools' order alternating from one repetition to the next), so that the
    /// per-repetition ratio of one thread count to another sees the same state of the
    /// machine; each repetition also measures [`cpu_scaling`].
    fn throughput(
        &self,
        built: &[Built],
        set: &RaySet,
        outs: &mut [Vec<ChunkOutput>],
    ) -> (Vec<ThroughputResult>, Vec<f64>) {
        let cases = self.cases();
        self.warm_up(&cases, built, set, outs);
        let mut samples: Vec<Vec<Vec<f64>>> = vec![vec![Vec::new(); cases.len()]; self.pools.len()];
        let mut hits = vec![vec![0u64; cases.len()]; self.pools.len()];
        let mut waited: Vec<Vec<Vec<f64>>> = vec![vec![Vec::new(); cases.len()]; self.pools.len()];
        let retry = self.retry();
        let mut cpu = Vec::new();
        for rep in 0..self.opts.reps {
            let mut order: Vec<usize> = ids(self.pools.len());
            if rep % 2 == 1 {
                order.reverse();
            }
            cpu.extend(cpu_scaling(&self.pools, rep % 2 == 1));
            for k in rotated(&ids(cases.len()), rep * 7) {
                let c = cases[k];
                for &pi in &order {
                    let out = &mut outs[c.workload as usize];
                    let x = self.pools[pi].1.install(|| {
                        sample(
                            &built[c.subject],
                            set,
                            c.workload,
                            c.mode,
                            out,
                            self.opts.min_sample,
                            retry,
                        )
                    });
                    samples[pi][k].push(x.seconds);
                    hits[pi][k] = x.hits;
                    waited[pi][k].extend(x.waited);
                }
            }
            (self.log)(&format!(
                "{}: throughput rep {}/{}",
                self.name,
                rep + 1,
                self.opts.reps
            ));
        }
        let mut results = Vec::new();
        for (pi, (threads, _)) in self.pools.iter().enumerate() {
            for (k, c) in cases.iter().enumerate() {
                results.push(ThroughputResult {
                    subject: self.subjects[c.subject],
                    workload: c.workload,
                    mode: c.mode,
                    threads: *threads,
                    rays: set.count(c.workload),
                    seconds: median(&samples[pi][k]),
                    samples: samples[pi][k].clone(),
                    hits: hits[pi][k],
                    waited: waited[pi][k].clone(),
                });
            }
        }
        (results, cpu)
    }

    /// Wrapper against raw Embree, paired: for each wrapped Embree subject whose raw
    /// counterpart is measured too, and each of its cases, back-to-back passes of the two in
    /// alternating order (the wrapper's packets against raw Embree's batch,
    /// [`Mode::raw_counterpart`]); the per-pair ratio is insensitive to drift slower than a
    /// pass.
    fn paired(
        &self,
        built: &[Built],
        set: &RaySet,
        outs: &mut [Vec<ChunkOutput>],
    ) -> Vec<PairedRatio> {
        let mut paired = Vec::new();
        for (wi, &wrapper) in self.subjects.iter().enumerate() {
            let Some(raw) = wrapper.raw_counterpart() else {
                continue;
            };
            let Some(ri) = self.subjects.iter().position(|c| *c == raw) else {
                continue;
            };
            for (threads, pool) in &self.pools {
                for workload in Workload::ALL {
                    for mode in self.modes(wrapper) {
                        let out = &mut outs[workload as usize];
                        let (w, r, opts) = (&built[wi], &built[ri], self.opts);
                        let ratios =
                            pool.install(|| paired_ratios(opts, w, r, set, workload, mode, out));
                        paired.push(summarise_pairs(
                            wrapper, raw, workload, mode, *threads, ratios,
                        ));
                    }
                }
            }
            (self.log)(&format!(
                "{}: paired {wrapper} / {raw}, {} pairs per case",
                self.name,
                pairs(self.opts)
            ));
        }
        paired
    }

    /// The render cases, by subject: each rendering subject on all threads, and on one
    /// thread too where asked (and where that is a different count).
    fn render_cases(&self) -> Vec<(usize, Vec<usize>)> {
        let all = default_threads();
        let mut cases = Vec::new();
        for (i, s) in self.subjects.iter().enumerate() {
            if s.is_raw() || !self.opts.render_subjects.contains(s) {
                continue;
            }
            let mut threads = vec![all];
            if all != 1 && self.opts.render_single_thread.contains(s) {
                threads.push(1);
            }
            cases.push((i, threads));
        }
        cases
    }

    /// Renders of the scene's own Whitted frame, `render_reps` interleaved renders per case
    /// (a subject's thread counts back to back, their order alternating); the figures of the
    /// median render (by time) are reported, with every render's time.
    fn renders(&self, built: &[Built]) -> Result<Vec<RenderResult>, BenchError> {
        if self.opts.render_reps == 0 {
            return Ok(Vec::new());
        }
        let cases = self.render_cases();
        let mut samples: Vec<Vec<Vec<RenderSample>>> = cases
            .iter()
            .map(|(_, t)| vec![Vec::new(); t.len()])
            .collect();
        let render_scene = scaled(self.scene, self.opts.render_max_pixels);
        for rep in 0..self.opts.render_reps {
            for k in rotated(&ids(cases.len()), rep * 3) {
                let (i, threads) = &cases[k];
                let Some(accel) = built[*i].intersector() else {
                    continue;
                };
                let mut order = ids(threads.len());
                if rep % 2 == 1 {
                    order.reverse();
                }
                for ti in order {
                    let t = threads[ti];
                    // A render's threads end with it, before their scheduler statistics can
                    // be read: its disturbance is the CPU time other processes took meanwhile.
                    let (out, waited) = least_disturbed(self.opts.tries, || {
                        let ticks = cpu_ticks();
                        let t0 = Instant::now();
                        let out = render(
                            &render_scene,
                            accel,
                            &RenderOptions {
                                threads: Some(t),
                                ..Default::default()
                            },
                        );
                        let waited = others_share(ticks, t0.elapsed().as_secs_f64(), t);
                        (out, waited)
                    });
                    let out = out.map_err(|source| BenchError::Render {
                        subject: self.subjects[*i].label(),
                        scene: self.name.into(),
                        source,
                    })?;
                    samples[k][ti].push(RenderSample::of(&out, waited));
                }
            }
            (self.log)(&format!(
                "{}: render rep {}/{}",
                self.name,
                rep + 1,
                self.opts.render_reps
            ));
        }
        Ok(cases
            .iter()
            .zip(samples)
            .flat_map(|((i, threads), s)| {
                threads
                    .iter()
                    .zip(s)
                    .filter_map(|(&t, s)| median_render(self.subjects[*i], t, s))
                    .collect::<Vec<_>>()
            })
            .collect())
    }
}

/// Iterations of the arithmetic loop of [`cpu_scaling`] (about 10 ms on a 2020s core).
const SPIN: u64 = 4_000_000;

/// A fixed loop of dependent integer arithmetic that touches no memory: what a core does
/// when nothing but the core limits it.
fn spin(seed: u64) -> u64 {
    let mut x = seed | 1;
    for _ in 0..SPIN {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        x ^= x >> 29;
    }
    x
}

/// What the machine gives in parallel right now: one copy of [`spin`] on the smallest pool
/// against one copy per thread on the largest, back to back (`reverse`: largest first),
/// as the speed-up `threads · t(one) / t(all)`; `None` with a single pool.
fn cpu_scaling(pools: &[(usize, ThreadPool)], reverse: bool) -> Option<f64> {
    let (lo, hi) = (pools.first()?, pools.last()?);
    if lo.0 >= hi.0 {
        return None;
    }
    let one = || {
        let t0 = Instant::now();
        std::hint::black_box(lo.1.install(|| spin(std::hint::black_box(1))));
        t0.elapsed().as_secs_f64()
    };
    let all = || {
        let t0 = Instant::now();
        hi.1.install(|| {
            use rayon::prelude::*;
            let v: Vec<u64> = (0..hi.0 as u32)
                .into_par_iter()
                .with_max_len(1)
                .map(|k| spin(std::hint::black_box(u64::from(k) + 1)))
                .collect();
            std::hint::black_box(v);
        });
        t0.elapsed().as_secs_f64()
    };
    let (t1, tn) = if reverse {
        let tn = all();
        (one(), tn)
    } else {
        let t1 = one();
        (t1, all())
    };
    let speedup = hi.0 as f64 / lo.0 as f64 * t1 / tn;
    Some(speedup)
}

/// Pairs of samples per paired case.
fn pairs(opts: &BenchOptions) -> usize {
    (opts.reps * 5).max(1)
}

/// [`pairs`] ratios `t_raw / t_wrapper` of one case, each from back-to-back samples of the
/// two (a third of the minimum sample time each), the first of each pair alternating; on the
/// current pool. Raw Embree runs `mode`'s counterpart ([`trace_raw`](super::trace_raw)).
fn paired_ratios(
    opts: &BenchOptions,
    wrapper: &Built,
    raw: &Built,
    set: &RaySet,
    w: Workload,
    mode: Mode,
    out: &mut [ChunkOutput],
) -> Vec<f64> {
    let min = opts.min_sample / 3;
    let pairs = pairs(opts);
    let retry = Retry { tries: opts.tries };
    let mut ratios = Vec::with_capacity(pairs);
    for k in 0..pairs {
        let (tw, tr) = if k % 2 == 0 {
            let a = sample(wrapper, set, w, mode, out, min, retry).seconds;
            (a, sample(raw, set, w, mode, out, min, retry).seconds)
        } else {
            let b = sample(raw, set, w, mode, out, min, retry).seconds;
            (sample(wrapper, set, w, mode, out, min, retry).seconds, b)
        };
        ratios.push(tr / tw);
    }
    ratios
}

/// The median and quartiles of one case's paired ratios.
fn summarise_pairs(
    wrapper: Subject,
    raw: Subject,
    workload: Workload,
    mode: Mode,
    threads: usize,
    mut ratios: Vec<f64>,
) -> PairedRatio {
    ratios.sort_by(f64::total_cmp);
    let q = |f: f64| ratios[((ratios.len() - 1) as f64 * f).round() as usize];
    PairedRatio {
        wrapper,
        raw,
        workload,
        mode,
        threads,
        median: median(&ratios),
        quartiles: (q(0.25), q(0.75)),
        pairs: ratios.len(),
    }
}

/// The render figure of the median of `samples` by time (the upper one of an even count, so
/// that it is a render that happened); `None` without samples.
fn median_render(
    subject: Subject,
    threads: usize,
    mut samples: Vec<RenderSample>,
) -> Option<RenderResult> {
    let times: Vec<f64> = samples.iter().map(|s| s.seconds).collect();
    let waited: Vec<f64> = samples.iter().filter_map(|s| s.waited).collect();
    samples.sort_by(|a, b| a.seconds.total_cmp(&b.seconds));
    let m = *samples.get(samples.len() / 2)?;
    Some(RenderResult {
        subject,
        threads,
        render_time: Duration::from_secs_f64(m.seconds),
        rays: m.rays,
        trace_share: m.trace_share,
        reps: samples.len(),
        samples: times,
        waited,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_machine_check_runs_in_parallel() {
        let pools = pools(&[1, 2]).unwrap();
        let s = cpu_scaling(&pools, false).unwrap();
        // A ratio of two wall-clock times: what it is depends on the machine's load (another
        // process can hold a core during either sample), so only its being a measurement is
        // checked, not its size.
        assert!(s.is_finite() && s > 0.0, "{s}");
        assert!(cpu_scaling(&pools[..1], false).is_none());
    }

    #[test]
    fn rotation() {
        assert_eq!(rotated(&[1, 2, 3], 4), vec![2, 3, 1]);
        assert_eq!(rotated::<u8>(&[], 4), Vec::<u8>::new());
    }
}
