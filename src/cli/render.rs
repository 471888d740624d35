//! `whitted render`: load, build, render with a progress bar, write, summarise.

use super::{load_scene, RenderArgs};
use anyhow::Context;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;
use whitted::render::{render, RenderOptions};

pub fn run(args: RenderArgs) -> anyhow::Result<ExitCode> {
    let (mut scene, load_time, name) = load_scene(args.scene.as_deref())?;
    args.overrides.apply(&mut scene);
    scene
        .validate()
        .context("the scene with the command-line overrides is not valid")?;
    if let Some(e) = args.exposure {
        scene.render.exposure = e;
    }

    let output = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{name}.png")));
    // Fail before rendering, not after.
    let format = whitted::film::check_output_path(&output)?;
    if args.aovs && format != whitted::film::Format::Exr {
        anyhow::bail!(
            "--aovs needs an .exr output (depth, normal and albedo are float layers); got '{}'",
            output.display()
        );
    }

    let t_build = Instant::now();
    let accel = whitted::accel::build(
        scene.render.backend,
        &scene.render.backend_options,
        &scene.geometries(),
    )
    .with_context(|| {
        format!(
            "building the {} acceleration structure",
            scene.render.backend
        )
    })?;
    let build_time = t_build.elapsed();

    let bar = (!args.quiet && std::io::stderr().is_terminal()).then(|| {
        let b = indicatif::ProgressBar::new(0);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} rendering [{bar:40}] {pos}/{len} tiles, {elapsed} (eta {eta})",
            )
            .expect("a valid template")
            .progress_chars("=> "),
        );
        b
    });
    let progress = |done: usize, total: usize| {
        if let Some(b) = &bar {
            b.set_length(total as u64);
            b.set_position(done as u64);
        }
    };
    let opts = RenderOptions {
        threads: args.threads,
        aovs: args.aovs,
        progress: Some(&progress),
        ..Default::default()
    };
    let out = render(&scene, accel.as_ref(), &opts)?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }

    let t_write = Instant::now();
    out.film.write(&output, scene.render.exposure)?;
    let write_time = t_write.elapsed();

    let c = &out.counts;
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
        load_time.as_secs_f64(),
        build_time.as_secs_f64(),
        out.render_time.as_secs_f64(),
        write_time.as_secs_f64()
    );
    let shadow: Vec<String> = c.shadow.iter().map(u64::to_string).collect();
    println!(
        "  rays     {} camera, {} shadow [{}], {} reflection, {} refraction ({} total internal reflections, {} cut off by weight)",
        c.camera,
        c.shadow_total(),
        shadow.join(", "),
        c.reflection,
        c.refraction,
        c.total_internal_reflections,
        c.cut_off
    );
    println!(
        "  speed    {:.1} Mrays/s; {:.0}% of tile time inside the intersector",
        out.mrays_per_second(),
        100.0 * out.trace_time.as_secs_f64() / out.tile_time.as_secs_f64().max(1e-9)
    );
    println!("  effects");
    print!("{}", out.effects.report());
    if c.nonfinite > 0 {
        eprintln!(
            "warning: {} non-finite contributions were saturated before reaching the film",
            c.nonfinite
        );
    }
    Ok(ExitCode::SUCCESS)
}
