//! The error images: a setting's render, the reference and the FLIP error map side by side
//! (PNG).

use super::io;
use crate::tradeoff::metrics::flip;
use crate::tradeoff::sweep::SweepResult;
use crate::tradeoff::TradeoffError;
use std::path::Path;
use whitted::film::Film;

/// Pixels between the three panels.
const GAP: u32 = 4;

/// `[test | reference | FLIP error]` side by side, as one PNG.
pub fn error_image(
    r: &SweepResult,
    label: &str,
    test: &Film,
    exposure: f32,
    path: &Path,
) -> Result<(), TradeoffError> {
    let (w, h) = (test.width, test.height);
    let a = test.to_srgb8(exposure);
    let b = r.reference.film.to_srgb8(exposure);
    let (_, map) = flip(test, &r.reference.film, exposure);
    let mut out = image::RgbImage::new(3 * w + 2 * GAP, h);
    for (k, src) in [&a, &b, &map].iter().enumerate() {
        for y in 0..h {
            for x in 0..w {
                let i = ((y * w + x) * 3) as usize;
                out.put_pixel(
                    k as u32 * (w + GAP) + x,
                    y,
                    image::Rgb([src[i], src[i + 1], src[i + 2]]),
                );
            }
        }
    }
    out.save(path)
        .map_err(|e| io(path, format!("{label}: {e}")))
}
