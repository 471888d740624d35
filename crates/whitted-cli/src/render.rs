//! `whitted render`: load, build, render with a progress bar, write, summarise.

use crate::args::{load_scene, RenderArgs};
use anyhow::Context;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use whitted::accel::Intersector;
use whitted::film::{Aovs, Film, Part, PartHeader, PartKind, PartTimes, PixelRect, TileGrid};
use whitted::integrator::RayCounts;
use whitted::render::{render, RenderOptions, RenderOutput};
use whitted::scene::Scene;

/// Set by the Ctrl-C handler; the renderer starts no new tile once it is set.
static CANCEL: AtomicBool = AtomicBool::new(false);

/// The exit status of an interrupted render (128 + SIGINT, as shells report it).
const INTERRUPTED: i32 = 130;

/// `out.png` → `out.partial.png`.
fn partial_path(output: &Path) -> PathBuf {
    let stem = output
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = output
        .extension()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    output.with_file_name(format!("{stem}.partial.{ext}"))
}

/// `whitted render`: renders the scene to the output image and prints the summary; on Ctrl-C
/// writes the finished tiles to a file marked partial and exits with [`INTERRUPTED`]. With
/// `--part` or `--crop`, renders that part to an EXR part file instead ([`run_part`]).
pub fn run(args: RenderArgs) -> anyhow::Result<ExitCode> {
    // Refused before the scene is loaded (the renderer would refuse it only after the build).
    if let Some(n) = args.threads {
        whitted::render::check_threads(n)?;
    }
    let kind = part_kind(&args)?;
    let crate::args::Loaded {
        mut scene,
        load_time,
        name,
        ..
    } = load_scene(args.scene.as_deref(), &args.overrides)?;
    if let Some(e) = args.exposure {
        scene.render.exposure = e;
    }
    let output = output_path(&args, &name, kind)?;
    if let Some(kind) = kind {
        return run_part(&args, &scene, &output, kind, load_time);
    }
    warn_if_huge(&scene);
    let (accel, build_time) = build(&scene)?;

    let bar = progress_bar(args.quiet);
    let progress = progress_of(&bar);
    install_interrupt_handler();
    let opts = render_options(&args, &progress);
    let out = render(&scene, accel.as_ref(), &opts)?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    warn_filter_failures(accel.as_ref());

    if !out.complete() {
        write_partial(&out, &output, scene.render.exposure)?;
        return Ok(ExitCode::from(INTERRUPTED as u8));
    }

    let t_write = Instant::now();
    // An EXR carries the frame's identity (a merge of parts writes the same); a PNG does not.
    let frame = whitted::render::fingerprint(&scene, &opts).frame_id();
    out.film
        .write_frame(&output, scene.render.exposure, frame)?;
    let times = Times {
        load: load_time,
        build: build_time,
        write: t_write.elapsed(),
    };
    print_summary(&args, &output, &scene, Some(accel.as_ref()), &out, &times);
    print_rays(&out);
    Ok(ExitCode::SUCCESS)
}

/// Warns about alpha cut-out filters that panicked during the render (their hits were kept,
/// so those meshes rendered partly opaque).
fn warn_filter_failures(accel: &dyn whitted::accel::Intersector) {
    for f in accel.filter_failures() {
        eprintln!("warning: {f}");
    }
}

/// Warns when the scene's ray tree could grow very large.
fn warn_if_huge(scene: &Scene) {
    let tree = whitted::integrator::Effects::analyse(scene).ray_tree(scene);
    if tree.is_huge() {
        eprintln!("warning: {}", tree.warning(scene));
    }
}

/// The part `--part K/N` or `--crop x0,y0,x1,y1` names, checked as far as it can be without
/// the scene (`K < N`, `N >= 1`); `None` for a whole frame.
fn part_kind(args: &RenderArgs) -> anyhow::Result<Option<PartKind>> {
    if let Some(p) = &args.part {
        return Ok(Some(PartKind::parse_split(p).context("--part")?));
    }
    if let Some(c) = &args.crop {
        return Ok(Some(PartKind::Crop(PixelRect::parse(c).context("--crop")?)));
    }
    Ok(None)
}

/// Builds the scene's acceleration structure, timed.
fn build(scene: &Scene) -> anyhow::Result<(Box<dyn Intersector>, Duration)> {
    let t_build = Instant::now();
    let accel =
        whitted::accel::build(scene.render.backend, &scene.geometries()).with_context(|| {
            format!(
                "building the {} acceleration structure",
                scene.render.backend
            )
        })?;
    Ok((accel, t_build.elapsed()))
}

/// `whitted render --part K/N` or `--crop`: renders the part's tiles and writes its EXR part
/// file, whose header carries what `whitted merge` checks and adds up. The part is checked
/// against the image before anything is built; an empty part (more parts than tiles) builds
/// and traces nothing and is written as an empty part file. An interrupted part writes
/// nothing: a part file is whole or absent.
fn run_part(
    args: &RenderArgs,
    scene: &Scene,
    output: &Path,
    kind: PartKind,
    load_time: Duration,
) -> anyhow::Result<ExitCode> {
    let bar = progress_bar(args.quiet);
    let progress = progress_of(&bar);
    let opts = render_options(args, &progress);
    let grid = whitted::render::grid(scene, &opts);
    let flag = if args.crop.is_some() {
        "--crop"
    } else {
        "--part"
    };
    let part = Part::resolve(kind, grid).context(flag)?;
    let fingerprint = whitted::render::fingerprint(scene, &opts);
    let mut build_time = Duration::ZERO;
    let mut accel = None;
    let mut out = None;
    if !part.is_empty() {
        warn_if_huge(scene);
        let (a, t) = build(scene)?;
        build_time = t;
        install_interrupt_handler();
        out = Some(whitted::render::render_part(scene, a.as_ref(), &opts, kind)?.output);
        warn_filter_failures(a.as_ref());
        accel = Some(a);
    }
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if out.as_ref().is_some_and(|o| !o.complete()) {
        eprintln!("interrupted: a part file is written whole or not at all; nothing written");
        return Ok(ExitCode::from(INTERRUPTED as u8));
    }
    let header = PartHeader {
        frame: fingerprint.frame_id(),
        settings: fingerprint.settings_text.clone(),
        grid,
        kind,
        aovs: args.aovs,
        exposure: scene.render.exposure,
        counts: out
            .as_ref()
            .map_or_else(|| RayCounts::new(scene.lights.len()), |o| o.counts.clone()),
        times: PartTimes {
            load: load_time,
            build: build_time,
            render: out.as_ref().map_or(Duration::ZERO, |o| o.render_time),
        },
        host: host_name(),
    };
    let t_write = Instant::now();
    match &out {
        Some(o) => o.film.write_part(output, &header, &part)?,
        None => empty_film(grid, args.aovs).write_part(output, &header, &part)?,
    }
    let times = Times {
        load: load_time,
        build: build_time,
        write: t_write.elapsed(),
    };
    match &out {
        Some(o) => print_summary(args, output, scene, accel.as_deref(), o, &times),
        None => println!("whitted: {} -> {}", scene_label(args), output.display()),
    }
    println!("  part     {}", part_line(&part));
    if let Some(o) = &out {
        print_rays(o);
    }
    Ok(ExitCode::SUCCESS)
}

/// A black film of the grid's image, with the AOV layers when `aovs`: what an empty part
/// writes (none of its pixels is read).
fn empty_film(grid: TileGrid, aovs: bool) -> Film {
    let mut f = Film::new(grid.width(), grid.height());
    if aovs {
        let n = f.rgb.len();
        f.aovs = Some(Aovs {
            depth: vec![0.0; n],
            normal: vec![glam::Vec3::ZERO; n],
            albedo: vec![glam::Vec3::ZERO; n],
        });
    }
    f
}

/// `1/3: every 3rd tile from tile 1 (400 of 1200), 102400 of 307200 pixels within
/// 16,0,640,480`, or what an empty part is.
pub fn part_line(part: &Part) -> String {
    let grid = part.grid();
    if part.is_empty() {
        return format!(
            "{} is empty: the image has only {} tiles, fewer than the parts (its part file delivers no pixel; a merge accepts it)",
            part.kind(),
            grid.count()
        );
    }
    format!(
        "{}: {}, {} of {} pixels within {}",
        part.kind(),
        part.tiles_text(),
        part.pixels(),
        grid.image().area(),
        part.bounds().unwrap_or(grid.image())
    )
}

/// This machine's host name, for the part file's header (`unknown` if it cannot be read).
fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok().filter(|s| !s.is_empty()))
        .unwrap_or_else(|| "unknown".into())
}

/// The scene as the summary names it.
fn scene_label(args: &RenderArgs) -> String {
    args.scene
        .as_ref()
        .map_or("built-in Cornell box".into(), |p| p.display().to_string())
}

/// The image to write (`<scene name>.png` unless given; `<scene name>.part-K-of-N.exr` or
/// `<scene name>.crop-x0-y0-x1-y1.exr` for a part), checked before rendering rather than
/// after: a known format, and `.exr` when AOVs or a part are asked for.
fn output_path(args: &RenderArgs, name: &str, kind: Option<PartKind>) -> anyhow::Result<PathBuf> {
    let default = match kind {
        None => format!("{name}.png"),
        Some(PartKind::Split { index, count }) => format!("{name}.part-{index}-of-{count}.exr"),
        Some(PartKind::Crop(r)) => {
            format!("{name}.crop-{}-{}-{}-{}.exr", r.x0, r.y0, r.x1, r.y1)
        }
    };
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(default));
    let format = whitted::film::check_output_path(&output)?;
    if kind.is_some() && format != whitted::film::Format::Exr {
        anyhow::bail!(
            "{} writes an EXR part file (whitted merge then writes the frame as PNG or EXR); got '{}'",
            if args.crop.is_some() { "--crop" } else { "--part" },
            output.display()
        );
    }
    if args.aovs && format != whitted::film::Format::Exr {
        anyhow::bail!(
            "--aovs needs an .exr output (depth, normal and albedo are float layers); got '{}'",
            output.display()
        );
    }
    Ok(output)
}

/// What a render reports its progress to: the bar, when there is one.
fn progress_of(bar: &Option<indicatif::ProgressBar>) -> impl Fn(usize, usize) + Sync + '_ {
    move |done, total| {
        if let Some(b) = bar {
            b.set_length(total as u64);
            b.set_position(done as u64);
        }
    }
}

/// The options of a whole-frame or part render from the command line: its threads and
/// layers, the progress bar and the interrupt flag.
fn render_options<'a>(
    args: &RenderArgs,
    progress: &'a (dyn Fn(usize, usize) + Sync),
) -> RenderOptions<'a> {
    RenderOptions {
        threads: args.threads,
        aovs: args.aovs,
        progress: Some(progress),
        cancel: Some(&CANCEL),
        ..Default::default()
    }
}

/// A progress bar of finished tiles on a terminal's standard error, unless `quiet`.
fn progress_bar(quiet: bool) -> Option<indicatif::ProgressBar> {
    (!quiet && std::io::stderr().is_terminal()).then(|| {
        let b = indicatif::ProgressBar::new(0);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} rendering [{bar:40}] {pos}/{len} tiles, {elapsed} (eta {eta})",
            )
            .expect("a valid template")
            .progress_chars("=> "),
        );
        b
    })
}

/// Ctrl-C: finish the tiles in flight, start no new ones, write what is done to a file
/// marked partial (never to the requested name), exit non-zero. A second Ctrl-C exits at
/// once; a temporary file never replaces a finished image.
fn install_interrupt_handler() {
    if let Err(e) = ctrlc::set_handler(|| {
        if CANCEL.swap(true, Ordering::SeqCst) {
            std::process::exit(INTERRUPTED);
        }
        eprintln!("\ninterrupted: finishing the tiles in flight (Ctrl-C again to quit now)");
    }) {
        eprintln!("warning: Ctrl-C will not save a partial image: {e}");
    }
}

/// Writes the finished tiles of an interrupted render beside `output`, marked partial (or
/// nothing, when no tile was finished), and says so.
fn write_partial(out: &RenderOutput, output: &Path, exposure: f32) -> anyhow::Result<()> {
    if out.tiles_done == 0 {
        eprintln!("interrupted before any tile was finished: nothing written");
    } else {
        let partial = partial_path(output);
        out.film.write(&partial, exposure)?;
        eprintln!(
            "interrupted: wrote the {} of {} finished tiles to {} (the rest is black)",
            out.tiles_done,
            out.tiles_total,
            partial.display()
        );
    }
    Ok(())
}

/// Wall-clock times of the steps around the render.
struct Times {
    load: Duration,
    build: Duration,
    write: Duration,
}

/// The summary's first lines: what was rendered where, the scene, the backend, the times.
fn print_summary(
    args: &RenderArgs,
    output: &Path,
    scene: &Scene,
    accel: Option<&dyn Intersector>,
    out: &RenderOutput,
    times: &Times,
) {
    println!("whitted: {} -> {}", scene_label(args), output.display());
    println!(
        "  scene    {} meshes, {} triangles, {} lights, {}x{} at {} spp (traced {}), depth {}",
        scene.meshes.len(),
        scene.triangle_count(),
        scene.lights.len(),
        scene.camera.width,
        scene.camera.height,
        scene.render.spp,
        out.effects.spp,
        scene.render.max_depth
    );
    if let Some(accel) = accel {
        println!(
            "  backend  {} ({} KiB)",
            accel.name(),
            accel.stats().memory_bytes / 1024
        );
    }
    println!(
        "  time     load {:.3}s, build {:.3}s, render {:.3}s, write {:.3}s",
        times.load.as_secs_f64(),
        times.build.as_secs_f64(),
        out.render_time.as_secs_f64(),
        times.write.as_secs_f64()
    );
}

/// The summary's last lines: rays by kind, speed, the effects and why, and a warning when
/// contributions had to be saturated.
fn print_rays(out: &RenderOutput) {
    let c = &out.counts;
    println!("  rays     {}", rays_line(c));
    println!(
        "  speed    {:.1} Mrays/s; {:.0}% of tile time inside the intersector; shaded on {}",
        out.mrays_per_second(),
        100.0 * out.trace_share(),
        out.isa.describe()
    );
    println!("  effects");
    print!("{}", out.effects.report());
    if c.nonfinite > 0 {
        eprintln!(
            "warning: {} non-finite contributions were saturated before reaching the film",
            c.nonfinite
        );
    }
}

/// Rays by kind, as the summary's `rays` line says them.
pub fn rays_line(c: &RayCounts) -> String {
    let shadow: Vec<String> = c.shadow.iter().map(u64::to_string).collect();
    format!(
        "{} camera ({} traced + {} culled: their 4x4 pixel block sees no triangle), {} shadow [per light {}; area lights {}], {} reflection, {} refraction ({} total internal reflections, {} cut off by weight)",
        c.camera + c.camera_culled,
        c.camera,
        c.camera_culled,
        c.shadow_total(),
        shadow.join(", "),
        c.area_shadow,
        c.reflection,
        c.refraction,
        c.total_internal_reflections,
        c.cut_off
    )
}
