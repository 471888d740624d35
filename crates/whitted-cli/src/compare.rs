//! `whitted compare A B`: how far two renders of the same size are apart, pixel by pixel, in
//! linear radiance (EXR) or 8-bit values (PNG): how many pixels differ, the largest absolute
//! and relative difference of a channel, and the mean relative difference per pixel. Exit
//! code 0 when they are within `--max-relative` (bit-identical by default), 1 when not, 2
//! when they cannot be compared, so a script can ask whether a change kept the image (the
//! files themselves may differ in their headers: the scene hash, the timings).

use anyhow::{bail, Context};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Compare arguments.
#[derive(clap::Args, Debug)]
pub struct CompareArgs {
    /// The first image (.exr or .png).
    pub a: PathBuf,
    /// The second image, the same size and kind.
    pub b: PathBuf,
    /// Accept a largest relative difference of a channel up to this (|a−b| / max(|a|, |b|));
    /// 0, the default, accepts only equal pixels.
    #[arg(long, default_value_t = 0.0)]
    pub max_relative: f64,
}

/// An image's RGB values, row by row.
struct Pixels {
    width: usize,
    height: usize,
    rgb: Vec<[f32; 3]>,
}

/// Reads the first RGB(A) layer of an EXR, or a PNG's 8-bit values (as 0–255).
fn read(path: &Path) -> anyhow::Result<Pixels> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    match ext.as_deref() {
        Some("exr") => {
            use exr::prelude::*;
            let img = read_first_rgba_layer_from_file(
                path,
                |res, _| {
                    (
                        res.width(),
                        res.height(),
                        vec![[0f32; 3]; res.width() * res.height()],
                    )
                },
                |(w, _, px): &mut (usize, usize, Vec<[f32; 3]>),
                 pos,
                 (r, g, b, _a): (f32, f32, f32, f32)| {
                    px[pos.y() * *w + pos.x()] = [r, g, b];
                },
            )
            .with_context(|| format!("reading {}", path.display()))?;
            let (width, height, rgb) = img.layer_data.channel_data.pixels;
            Ok(Pixels { width, height, rgb })
        }
        Some("png") => {
            let img = image::open(path)
                .with_context(|| format!("reading {}", path.display()))?
                .to_rgb8();
            let (w, h) = img.dimensions();
            let rgb = img
                .pixels()
                .map(|p| [p[0] as f32, p[1] as f32, p[2] as f32])
                .collect();
            Ok(Pixels {
                width: w as usize,
                height: h as usize,
                rgb,
            })
        }
        _ => bail!(
            "{}: not an image whitted compares (accepted: .exr, .png)",
            path.display()
        ),
    }
}

/// What the comparison found.
#[derive(Debug, Default, PartialEq)]
struct Difference {
    pixels: usize,
    differing: usize,
    max_abs: f64,
    max_rel: f64,
    mean_rel: f64,
}

/// A channel's relative difference: 0 for equal values (also two zeros), else
/// |a−b| / max(|a|, |b|); a NaN on one side only counts as the largest, 1.
fn relative(a: f32, b: f32) -> f64 {
    if a.to_bits() == b.to_bits() || a == b {
        return 0.0;
    }
    let (a, b) = (a as f64, b as f64);
    if a.is_nan() || b.is_nan() {
        return 1.0;
    }
    ((a - b).abs() / a.abs().max(b.abs())).min(1.0)
}

fn difference(a: &Pixels, b: &Pixels) -> Difference {
    let mut d = Difference {
        pixels: a.rgb.len(),
        ..Default::default()
    };
    let mut sum = 0.0;
    for (pa, pb) in a.rgb.iter().zip(&b.rgb) {
        let mut rel = 0f64;
        for k in 0..3 {
            let r = relative(pa[k], pb[k]);
            rel = rel.max(r);
            let abs = (pa[k] as f64 - pb[k] as f64).abs();
            if abs.is_finite() {
                d.max_abs = d.max_abs.max(abs);
            }
        }
        if rel > 0.0 {
            d.differing += 1;
        }
        d.max_rel = d.max_rel.max(rel);
        sum += rel;
    }
    d.mean_rel = sum / d.pixels.max(1) as f64;
    d
}

/// `whitted compare`: prints the difference and says whether it is within the bound: exit
/// code 0 within it, 1 beyond it, 2 when the images cannot be compared (as `cmp` and
/// `diff` do), so that "different" is never mistaken for "unreadable".
pub fn run(args: CompareArgs) -> anyhow::Result<ExitCode> {
    match compare(&args) {
        Ok(code) => Ok(code),
        Err(e) => {
            eprintln!(
                "error: {}",
                whitted::scene::escape_controls(&crate::message(&e))
            );
            Ok(ExitCode::from(2))
        }
    }
}

fn compare(args: &CompareArgs) -> anyhow::Result<ExitCode> {
    if args.max_relative.is_nan() || args.max_relative < 0.0 {
        bail!(
            "--max-relative {}: must be a number at least 0",
            args.max_relative
        );
    }
    let kind = |p: &Path| {
        p.extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
    };
    if kind(&args.a) != kind(&args.b) {
        bail!(
            "{} and {} are not the same kind of image (EXR holds linear radiance, PNG 8-bit sRGB): compare two EXR or two PNG files",
            args.a.display(),
            args.b.display()
        );
    }
    let (a, b) = (read(&args.a)?, read(&args.b)?);
    if (a.width, a.height) != (b.width, b.height) {
        bail!(
            "{} is {}×{}, {} is {}×{}: only images of one size compare",
            args.a.display(),
            a.width,
            a.height,
            args.b.display(),
            b.width,
            b.height
        );
    }
    let d = difference(&a, &b);
    println!(
        "{} of {} pixels differ; largest channel difference {:.3e} absolute, {:.3e} relative; mean relative difference per pixel {:.3e}",
        d.differing, d.pixels, d.max_abs, d.max_rel, d.mean_rel
    );
    Ok(if d.max_rel <= args.max_relative {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn img(rgb: Vec<[f32; 3]>) -> Pixels {
        Pixels {
            width: rgb.len(),
            height: 1,
            rgb,
        }
    }

    #[test]
    fn differences_per_pixel() {
        let a = img(vec![[1.0, 0.0, 2.0], [0.5, 0.5, 0.5]]);
        assert_eq!(difference(&a, &a).differing, 0);
        let b = img(vec![[1.0, 0.0, 2.0], [0.5, 0.4, 0.5]]);
        let d = difference(&a, &b);
        assert_eq!(d.differing, 1);
        assert!((d.max_rel - 0.2).abs() < 1e-6, "{d:?}");
        assert!((d.mean_rel - 0.1).abs() < 1e-6, "{d:?}");
        assert!((d.max_abs - 0.1).abs() < 1e-6, "{d:?}");
        assert_eq!(relative(f32::NAN, 1.0), 1.0);
        assert_eq!(relative(0.0, -0.0), 0.0);
    }
}
