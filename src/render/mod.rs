//! Rendering a scene: tiles in parallel (rayon), deterministic assembly into a [`Film`].
//!
//! Each tile is traced independently by the wavefront integrator with its own reusable
//! scratch buffers, and written to its own place in the film; sample jitter depends only on
//! the seed, the pixel and the sample index. So the image is bit-identical for any number of
//! threads and any tile schedule, and each pixel of a part of the frame ([`render_part`]: a
//! `K/N` split of the tile grid or a crop, [`crate::film::part`]) is the whole frame's.

mod fingerprint;

pub use fingerprint::{fingerprint, Fingerprint};

use crate::accel::Intersector;
use crate::film::{Aovs, Film, Part, PartError, PartKind, TileGrid};
use crate::integrator::{
    Effects, IntegratorError, Isa, RayCounts, Scratch, Settings, Tile, TileIntegrator, TileOutput,
};
use crate::scene::Scene;
use glam::Vec3;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// Errors that stop a render before it starts.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RenderError {
    /// The camera has no valid frame.
    #[error("the camera is degenerate: look_at equals the position, up is parallel to the view direction, fov is outside (0, 180) or the image is empty")]
    DegenerateCamera,
    /// `WHITTED_ISA` names no instruction set.
    #[error(transparent)]
    Isa(crate::UnknownName),
    /// The thread pool could not be built.
    #[error("could not start {threads} render threads: {reason}")]
    Threads {
        /// Requested count.
        threads: usize,
        /// Why it failed.
        reason: String,
    },
    /// Far more threads than the machine runs at once: each adds only scheduling cost, which
    /// grows with their number (10,000 threads took minutes on a frame one thread renders in
    /// milliseconds).
    #[error("{threads} render threads is far above this machine's {cores} hardware threads; at most {limit} ({per_core} per hardware thread) are accepted")]
    TooManyThreads {
        /// Requested count.
        threads: usize,
        /// Hardware threads of the machine.
        cores: usize,
        /// The most accepted.
        limit: usize,
        /// The most accepted per hardware thread.
        per_core: usize,
    },
    /// A part the image does not have (`K/N` with `K >= N`, `K/0`, a crop that is empty or
    /// reaches outside the image).
    #[error(transparent)]
    Part(PartError),
}

/// The most render threads accepted per hardware thread: [`RenderOptions::threads`] above
/// this many times the machine's hardware threads is refused ([`RenderError::TooManyThreads`]).
pub const MAX_THREADS_PER_CORE: usize = 16;

/// Refuses a thread count above [`MAX_THREADS_PER_CORE`] times the machine's hardware threads
/// ([`RenderError::TooManyThreads`]). Every pool the renderer and its tools start (render,
/// benchmark, tradeoff study) is checked here, before any thread starts, so that they all
/// accept the same counts and refuse the rest with the same message.
pub fn check_threads(threads: usize) -> Result<(), RenderError> {
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    let limit = cores.saturating_mul(MAX_THREADS_PER_CORE);
    if threads > limit {
        return Err(RenderError::TooManyThreads {
            threads,
            cores,
            limit,
            per_core: MAX_THREADS_PER_CORE,
        });
    }
    Ok(())
}

/// How to run a render (the scene's own `[render]` settings say what to render).
pub struct RenderOptions<'a> {
    /// Worker threads; `None` uses rayon's global pool (one per core).
    pub threads: Option<usize>,
    /// Tile edge in pixels.
    pub tile_size: u32,
    /// Also produce depth / normal / albedo layers.
    pub aovs: bool,
    /// Simulate only the effects the scene needs (the default); `false` forces every
    /// switched-on effect, for tests that show the gating changes nothing.
    pub gated: bool,
    /// Resolve camera rays whose 4×4 pixel block sees no triangle without tracing them (the
    /// default, part of the gating); `false` traces every camera ray, for measuring what the
    /// culling saves. The image is the same either way.
    pub cull: bool,
    /// The instruction set to shade with; `None` for the environment variable `WHITTED_ISA`
    /// or else the best the CPU has ([`Isa::resolve`]). The image is the same on every one.
    pub isa: Option<Isa>,
    /// Called after each finished tile with (tiles done, tiles in all).
    pub progress: Option<&'a (dyn Fn(usize, usize) + Sync)>,
    /// When set, no new tile is started; the film holds the finished tiles.
    pub cancel: Option<&'a AtomicBool>,
}

impl Default for RenderOptions<'_> {
    fn default() -> Self {
        Self {
            threads: None,
            tile_size: 16,
            aovs: false,
            gated: true,
            cull: true,
            isa: None,
            progress: None,
            cancel: None,
        }
    }
}

/// What a render produced.
#[derive(Clone, Debug)]
pub struct RenderOutput {
    /// The image.
    pub film: Film,
    /// Rays by kind.
    pub counts: RayCounts,
    /// The effects that were simulated, and why.
    pub effects: Effects,
    /// Wall-clock time of the render.
    pub render_time: Duration,
    /// Time spent inside intersector calls, summed over threads.
    pub trace_time: Duration,
    /// Time spent in tiles (tracing and shading), summed over threads.
    pub tile_time: Duration,
    /// Tiles finished.
    pub tiles_done: usize,
    /// Tiles in all.
    pub tiles_total: usize,
    /// The instruction set the tiles were shaded with.
    pub isa: Isa,
}

impl RenderOutput {
    /// Whether every tile was rendered (a cancelled render is partial).
    pub fn complete(&self) -> bool {
        self.tiles_done == self.tiles_total
    }

    /// Rays per second of wall-clock time, in millions.
    pub fn mrays_per_second(&self) -> f64 {
        self.counts.total() as f64 / self.render_time.as_secs_f64().max(1e-9) / 1e6
    }

    /// The share of the tiles' time spent inside intersector calls, in `[0, 1]`: how much
    /// of a render is tracing rather than shading.
    pub fn trace_share(&self) -> f64 {
        self.trace_time.as_secs_f64() / self.tile_time.as_secs_f64().max(1e-12)
    }
}

/// The tile grid a render of `scene` with `opts` cuts the image into.
pub fn grid(scene: &Scene, opts: &RenderOptions<'_>) -> TileGrid {
    TileGrid::new(scene.camera.width, scene.camera.height, opts.tile_size)
}

/// The integrator's tiles for the grid's tiles `indices`.
fn tiles(grid: &TileGrid, indices: &[usize]) -> Vec<Tile> {
    indices
        .iter()
        .map(|&i| {
            let r = grid.tile(i);
            Tile {
                x0: r.x0,
                y0: r.y0,
                w: r.width(),
                h: r.height(),
            }
        })
        .collect()
}

/// Renders `scene` with `accel`.
pub fn render(
    scene: &Scene,
    accel: &dyn Intersector,
    opts: &RenderOptions<'_>,
) -> Result<RenderOutput, RenderError> {
    let part = Part::whole(grid(scene, opts));
    render_tiles(scene, accel, opts, part.tiles())
}

/// A part of a frame as rendered by [`render_part`].
#[derive(Clone, Debug)]
pub struct PartOutput {
    /// The render of the part's tiles: a film of the whole image size holding the traced
    /// tiles at their places (black elsewhere), their rays and times. `tiles_total` counts
    /// the part's tiles.
    pub output: RenderOutput,
    /// The part: its tiles and the pixels it delivers.
    pub part: Part,
}

/// Renders part `kind` of the frame: only the tiles of a `K/N` split of the tile grid, or
/// those a crop touches (see [`crate::film::part`]); every pixel of it is bit for bit the
/// pixel [`render`] gives. An empty part (more parts than tiles) traces nothing.
///
/// # Errors
/// [`RenderError::Part`] for a part the image does not have, before anything is traced;
/// otherwise as [`render`].
pub fn render_part(
    scene: &Scene,
    accel: &dyn Intersector,
    opts: &RenderOptions<'_>,
    kind: PartKind,
) -> Result<PartOutput, RenderError> {
    let part = Part::resolve(kind, grid(scene, opts)).map_err(RenderError::Part)?;
    let output = render_tiles(scene, accel, opts, part.tiles())?;
    Ok(PartOutput { output, part })
}

/// Renders the grid's tiles `indices` into a film of the whole image.
fn render_tiles(
    scene: &Scene,
    accel: &dyn Intersector,
    opts: &RenderOptions<'_>,
    indices: &[usize],
) -> Result<RenderOutput, RenderError> {
    match opts.threads {
        Some(n) => {
            check_threads(n)?;
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| RenderError::Threads {
                    threads: n,
                    reason: e.to_string(),
                })?;
            pool.install(|| render_in_pool(scene, accel, opts, indices))
        }
        None => render_in_pool(scene, accel, opts, indices),
    }
}

fn render_in_pool(
    scene: &Scene,
    accel: &dyn Intersector,
    opts: &RenderOptions<'_>,
    indices: &[usize],
) -> Result<RenderOutput, RenderError> {
    let start = Instant::now();
    let effects = if opts.gated {
        Effects::analyse(scene)
    } else {
        Effects::ungated(scene)
    };
    let settings = Settings {
        isa: opts.isa,
        aovs: opts.aovs,
        cull: opts.cull,
        ..Settings::default()
    };
    let integrator =
        TileIntegrator::new(scene, accel, &effects, settings).map_err(|e| match e {
            IntegratorError::Isa(e) => RenderError::Isa(e),
            _ => RenderError::DegenerateCamera,
        })?;
    let isa = integrator.isa();
    let grid = grid(scene, opts);
    let tiles = tiles(&grid, indices);
    let total = tiles.len();
    let outputs = trace_tiles(&integrator, &tiles, opts);
    let assembled = assemble(scene, &effects, opts.aovs, &grid, indices, outputs);
    Ok(RenderOutput {
        film: assembled.film,
        counts: assembled.counts,
        effects,
        render_time: start.elapsed(),
        trace_time: assembled.trace_time,
        tile_time: assembled.tile_time,
        tiles_done: assembled.tiles_done,
        tiles_total: total,
        isa,
    })
}

/// A finished tile: where it goes, what it produced, and how long it took.
type TraceResult = (Tile, TileOutput, Duration);

/// Traces `tiles` in parallel, each thread with its own scratch buffers, reporting progress
/// and starting none once cancelled (`None` for those).
fn trace_tiles(
    integrator: &TileIntegrator<'_>,
    tiles: &[Tile],
    opts: &RenderOptions<'_>,
) -> Vec<Option<TraceResult>> {
    let done = AtomicUsize::new(0);
    let total = tiles.len();
    tiles
        .par_iter()
        .map_init(Scratch::default, |scratch, &tile| {
            if opts.cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
                return None;
            }
            let t0 = Instant::now();
            let mut out = TileOutput::default();
            if !integrator.trace_tile(tile, scratch, &mut out, opts.cancel) {
                return None;
            }
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            if let Some(p) = opts.progress {
                p(n, total);
            }
            Some((tile, out, t0.elapsed()))
        })
        .collect()
}

/// The finished tiles put together, in tile order.
struct Assembled {
    film: Film,
    counts: RayCounts,
    trace_time: Duration,
    tile_time: Duration,
    tiles_done: usize,
}

/// Writes each finished tile's sums, divided by the samples traced, to its place in the film
/// (with the AOV layers when `aovs`), and sums the counters and times. `outputs[j]` is grid
/// tile `indices[j]`. The pixels are written in parallel, one band of tile rows per task:
/// at a few milliseconds a frame, a serial copy of the film is a share of the render one
/// thread alone would carry.
fn assemble(
    scene: &Scene,
    effects: &Effects,
    aovs: bool,
    grid: &TileGrid,
    indices: &[usize],
    outputs: Vec<Option<TraceResult>>,
) -> Assembled {
    let (w, h) = (scene.camera.width, scene.camera.height);
    let mut film = Film::new(w, h);
    let npix = film.rgb.len();
    let mut aovs = aovs.then(|| Aovs {
        depth: vec![0.0; npix],
        normal: vec![Vec3::ZERO; npix],
        albedo: vec![Vec3::ZERO; npix],
    });
    let mut counts = RayCounts::new(scene.lights.len());
    let (mut trace_time, mut tile_time, mut tiles_done) = (Duration::ZERO, Duration::ZERO, 0);
    // Which output each grid tile has, if any.
    let mut slot = vec![None; grid.count()];
    for (&i, out) in indices.iter().zip(&outputs) {
        if let Some((_, o, dt)) = out {
            slot[i] = out.as_ref();
            tiles_done += 1;
            counts.add(&o.counts);
            trace_time += o.trace_time;
            tile_time += *dt;
        }
    }
    let inv_spp = 1.0 / effects.spp as f32;
    // In usize, and the tile no taller than the image: a huge tile size must not overflow.
    let band = (grid.tile_size().min(h) as usize * w as usize).max(1);
    let columns = grid.columns() as usize;
    // One band of tile rows: each of its tiles' rows copied to the band's rows.
    let write_band = |row: usize, rgb: &mut [Vec3], mut layers: Option<AovBand<'_>>| {
        for t in slot[row * columns..(row + 1) * columns].iter().flatten() {
            let (tile, out, _) = t;
            for y in 0..tile.h as usize {
                let src = y * tile.w as usize;
                let dst = y * w as usize + tile.x0 as usize;
                let n = tile.w as usize;
                for (d, s) in rgb[dst..dst + n]
                    .iter_mut()
                    .zip(&out.radiance[src..src + n])
                {
                    *d = *s * inv_spp;
                }
                if let Some((depth, normal, albedo)) = layers.as_mut() {
                    for x in 0..n {
                        depth[dst + x] = out.depth[src + x] * inv_spp;
                        normal[dst + x] = out.normal[src + x].normalize_or_zero();
                        albedo[dst + x] = out.albedo[src + x] * inv_spp;
                    }
                }
            }
        }
    };
    let rgb = film.rgb.par_chunks_mut(band).enumerate();
    match aovs.as_mut() {
        Some(a) => rgb
            .zip(a.depth.par_chunks_mut(band))
            .zip(a.normal.par_chunks_mut(band))
            .zip(a.albedo.par_chunks_mut(band))
            .for_each(|((((row, rgb), depth), normal), albedo)| {
                write_band(row, rgb, Some((depth, normal, albedo)))
            }),
        None => rgb.for_each(|(row, rgb)| write_band(row, rgb, None)),
    }
    film.aovs = aovs;
    Assembled {
        film,
        counts,
        trace_time,
        tile_time,
        tiles_done,
    }
}

/// A band's rows of the depth, normal and albedo layers.
type AovBand<'a> = (&'a mut [f32], &'a mut [Vec3], &'a mut [Vec3]);
