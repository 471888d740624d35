//! `whitted render`: load, build, render with a progress bar, write, summarise.

use crate::args::{load_scene, RenderArgs};
use anyhow::Context;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use whitted::accel::Intersector;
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
/// writes the finished tiles to a file marked partial and exits with [`INTERRUPTED`].
pub fn run(args: RenderArgs) -> anyhow::Result<ExitCode> {
    // Refused before the scene is loaded (the renderer would refuse it only after the build).
    if let Some(n) = args.threads {
        whitted::render::check_threads(n)?;
    }
    let crate::args::Loaded {
        mut scene,
        load_time,
        name,
        ..
    } = load_scene(args.scene.as_deref(), &args.overrides)?;
    if let Some(e) = args.exposure {
        scene.render.exposure = e;
    }
    let output = output_path(&args, &name)?;
    let tree = whitted::integrator::Effects::analyse(&scene).ray_tree(&scene);
    if tree.is_huge() {
        eprintln!("warning: {}", tree.warning(&scene));
    }

    let t_build = Instant::now();
    let accel =
        whitted::accel::build(scene.render.backend, &scene.geometries()).with_context(|| {
            format!(
                "building the {} acceleration structure",
                scene.render.backend
            )
        })?;
    let build_time = t_build.elapsed();

    let bar = progress_bar(args.quiet);
    let progress = |done: usize, total: usize| {
        if let Some(b) = &bar {
            b.set_length(total as u64);
            b.set_position(done as u64);
        }
    };
    install_interrupt_handler();
    let opts = RenderOptions {
        threads: args.threads,
        aovs: args.aovs,
        progress: Some(&progress),
        cancel: Some(&CANCEL),
        ..Default::default()
    };
    let out = render(&scene, accel.as_ref(), &opts)?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }

    if !out.complete() {
        write_partial(&out, &output, scene.render.exposure)?;
        return Ok(ExitCode::from(INTERRUPTED as u8));
    }

    let t_write = Instant::now();
    out.film.write(&output, scene.render.exposure)?;
    let times = Times {
        load: load_time,
        build: build_time,
        write: t_write.elapsed(),
    };
    print_summary(&args, &output, &scene, accel.as_ref(), &out, &times);
    print_rays(&out);
    Ok(ExitCode::SUCCESS)
}

/// The image to write (`<scene name>.png` unless given), checked before rendering rather
/// than after: a known format, and `.exr` when AOVs are asked for.
fn output_path(args: &RenderArgs, name: &str) -> anyhow::Result<PathBuf> {
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{name}.png")));
    let format = whitted::film::check_output_path(&output)?;
    if args.aovs && format != whitted::film::Format::Exr {
        anyhow::bail!(
            "--aovs needs an .exr output (depth, normal and albedo are float layers); got '{}'",
            output.display()
        );
    }
    Ok(output)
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
    accel: &dyn Intersector,
    out: &RenderOutput,
    times: &Times,
) {
    let stats = accel.stats();
    println!(
        "whitted: {} -> {}",
        args.scene
            .as_ref()
            .map_or("built-in Cornell box".into(), |p| p.display().to_string()),
        output.display()
    );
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
    println!(
        "  backend  {} ({} KiB)",
        accel.name(),
        stats.memory_bytes / 1024
    );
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
    let shadow: Vec<String> = c.shadow.iter().map(u64::to_string).collect();
    println!(
        "  rays     {} camera ({} traced + {} culled: their 4x4 pixel block sees no triangle), {} shadow [point lights {}; area lights {}], {} reflection, {} refraction ({} total internal reflections, {} cut off by weight)",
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
    );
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
