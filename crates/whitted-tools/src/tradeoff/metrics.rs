//! Image error against a reference: RMSE and mean relative error in linear radiance, and
//! FLIP (NVIDIA's perceptual metric, through `nv-flip`) on the tone-mapped images.

use whitted::film::Film;

/// How far an image is from the reference.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ImageError {
    /// Root mean square of the per-channel difference in linear radiance.
    pub rmse: f64,
    /// Mean over pixels and channels of `|a − b| / (b + ε)`, with `ε` the reference's mean
    /// value times [`EPSILON_OF_MEAN`], so that black pixels do not divide by zero.
    pub mean_relative: f64,
    /// Mean FLIP error in [0, 1] of the 8-bit sRGB images after the scene's exposure
    /// (67 pixels per degree: a 0.7 m viewing distance from a 4K monitor's width).
    pub flip: f64,
}

/// The mean relative error's `ε` as a fraction of the reference's mean value.
pub const EPSILON_OF_MEAN: f64 = 1e-2;

/// RMSE and mean relative error; FLIP too when `with_flip`.
///
/// # Panics
/// If the films differ in size.
pub fn compare(test: &Film, reference: &Film, exposure: f32, with_flip: bool) -> ImageError {
    assert_eq!(
        (test.width, test.height),
        (reference.width, reference.height),
        "image sizes differ"
    );
    let n = (reference.rgb.len() * 3).max(1) as f64;
    let mean_ref: f64 = reference
        .rgb
        .iter()
        .map(|c| (c.x + c.y + c.z) as f64)
        .sum::<f64>()
        / n;
    let eps = (mean_ref * EPSILON_OF_MEAN).max(1e-12);
    let (mut se, mut rel) = (0.0f64, 0.0f64);
    for (a, b) in test.rgb.iter().zip(&reference.rgb) {
        for (x, y) in [(a.x, b.x), (a.y, b.y), (a.z, b.z)] {
            let d = (x as f64) - (y as f64);
            se += d * d;
            rel += d.abs() / (y.abs() as f64 + eps);
        }
    }
    ImageError {
        rmse: (se / n).sqrt(),
        mean_relative: rel / n,
        flip: if with_flip {
            flip(test, reference, exposure).0
        } else {
            0.0
        },
    }
}

/// Mean FLIP error and the per-pixel error map as magma-coloured RGB8.
pub fn flip(test: &Film, reference: &Film, exposure: f32) -> (f64, Vec<u8>) {
    let (w, h) = (reference.width, reference.height);
    let r = nv_flip::FlipImageRgb8::with_data(w, h, &reference.to_srgb8(exposure));
    let t = nv_flip::FlipImageRgb8::with_data(w, h, &test.to_srgb8(exposure));
    let map = nv_flip::flip(r, t, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    let mean = nv_flip::FlipPool::from_image(&map).mean() as f64;
    let colours = map.apply_color_lut(&nv_flip::magma_lut()).to_vec();
    (mean, colours)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn film(f: impl Fn(usize) -> Vec3) -> Film {
        let mut film = Film::new(32, 24);
        for (i, c) in film.rgb.iter_mut().enumerate() {
            *c = f(i);
        }
        film
    }

    #[test]
    fn an_image_against_itself_has_zero_error() {
        let a = film(|i| Vec3::new((i % 7) as f32 * 0.1, 0.3, (i % 3) as f32));
        let e = compare(&a, &a, 0.0, true);
        assert_eq!(
            e,
            ImageError {
                rmse: 0.0,
                mean_relative: 0.0,
                flip: 0.0
            }
        );
    }

    #[test]
    fn errors_grow_with_the_difference() {
        let a = film(|i| Vec3::splat(0.2 + (i % 5) as f32 * 0.1));
        let small = film(|i| Vec3::splat(0.2 + (i % 5) as f32 * 0.1 + 0.01));
        let large = film(|i| Vec3::splat(0.2 + (i % 5) as f32 * 0.1 + 0.1));
        let (es, el) = (
            compare(&small, &a, 0.0, true),
            compare(&large, &a, 0.0, true),
        );
        assert!(
            (es.rmse - 0.01).abs() < 1e-6,
            "a constant offset d has RMSE d"
        );
        assert!(el.rmse > es.rmse && el.mean_relative > es.mean_relative && el.flip > es.flip);
        assert!(es.flip > 0.0 && el.flip < 1.0);
    }
}
