//! `whitted merge`: part files put together into the whole frame, and a summary of the parts.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

/// Merge arguments.
#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// The part files of one frame, as `whitted render --part K/N` or `--crop` wrote them
    /// (any order; every pixel must be in exactly one of them).
    #[arg(required = true, value_name = "PARTS")]
    pub parts: Vec<PathBuf>,
    /// The frame to write: .exr (byte for byte the whole-frame render's EXR) or .png (8-bit
    /// sRGB at the parts' exposure).
    #[arg(short, long)]
    pub output: PathBuf,
}

/// `whitted merge`: checks the output path, reads and checks every part (scene, settings,
/// overlaps, missing parts, damaged files; see `whitted::film::merge`), and only then writes
/// the frame; prints one line per part and the rays and times added up.
pub fn run(args: MergeArgs) -> anyhow::Result<ExitCode> {
    whitted::film::check_output_path(&args.output)?;
    let t0 = Instant::now();
    let merged = whitted::film::merge(&args.parts)?;
    let read_time = t0.elapsed();
    let t_write = Instant::now();
    merged
        .film
        .write_frame(&args.output, merged.exposure, merged.frame)?;
    let write_time = t_write.elapsed();
    print_summary(&args, &merged, read_time, write_time);
    Ok(ExitCode::SUCCESS)
}

fn print_summary(
    args: &MergeArgs,
    m: &whitted::film::Merged,
    read_time: std::time::Duration,
    write_time: std::time::Duration,
) {
    let empty = m.parts.iter().filter(|p| p.part.is_empty()).count();
    println!(
        "whitted merge: {} part{} -> {}",
        m.parts.len(),
        if m.parts.len() == 1 { "" } else { "s" },
        args.output.display()
    );
    println!(
        "  frame    {}x{}, {} tiles of {} pixels; {}",
        m.grid.width(),
        m.grid.height(),
        m.grid.count(),
        m.grid.tile_size(),
        m.frame
    );
    println!("  settings {}", m.settings);
    println!(
        "  parts    part, tiles, pixels, host, load / build / render seconds, rays traced, file"
    );
    for p in &m.parts {
        let h = &p.header;
        let tiles = if p.part.is_empty() {
            "empty".to_string()
        } else {
            p.part.tiles_text()
        };
        println!(
            "    {:<10} {:<24} {:>9} px  {:<12} {:>8.3} {:>8.3} {:>9.3}  {:>12}  {}",
            h.kind.to_string(),
            tiles,
            p.part.pixels(),
            h.host,
            h.times.load.as_secs_f64(),
            h.times.build.as_secs_f64(),
            h.times.render.as_secs_f64(),
            h.counts.total(),
            p.path.display()
        );
    }
    if empty > 0 {
        println!(
            "  empty    {empty} of the parts have no tile (more parts than the {} tiles)",
            m.grid.count()
        );
    }
    println!(
        "  time     render {:.3}s summed over the parts (longest part {:.3}s), load {:.3}s and build {:.3}s summed; merge: read {:.3}s, write {:.3}s",
        m.times.render.as_secs_f64(),
        m.longest_render.as_secs_f64(),
        m.times.load.as_secs_f64(),
        m.times.build.as_secs_f64(),
        read_time.as_secs_f64(),
        write_time.as_secs_f64()
    );
    println!("  rays     {}", crate::render::rays_line(&m.counts));
}
