//! Reference texture lookups for the texture tests, written independently of the renderer's:
//! the sRGB transfer function, the three glTF wrap modes and bilinear filtering between
//! texel centres. Also small images written with `image`.
#![allow(dead_code)]

use glam::{Vec2, Vec3, Vec4};

/// An 8-bit RGBA image, rows from the top.
pub struct Img {
    pub w: u32,
    pub h: u32,
    pub px: Vec<[u8; 4]>,
}

/// glTF sampler wrap codes.
pub const REPEAT: u32 = 10497;
pub const MIRRORED: u32 = 33648;
pub const CLAMP: u32 = 33071;

impl Img {
    /// A `w × h` image with a distinct colour per texel (and the given alpha per texel).
    pub fn distinct(w: u32, h: u32, alpha: impl Fn(u32, u32) -> u8) -> Self {
        let mut px = Vec::new();
        for y in 0..h {
            for x in 0..w {
                px.push([
                    (40 + 200 * x / w.max(2).saturating_sub(1).max(1)) as u8,
                    (30 + 190 * y / h.max(2).saturating_sub(1).max(1)) as u8,
                    ((x * 71 + y * 37) % 256) as u8,
                    alpha(x, y),
                ]);
            }
        }
        Self { w, h, px }
    }

    pub fn png(&self) -> Vec<u8> {
        self.encode(image::ImageFormat::Png)
    }

    fn encode(&self, format: image::ImageFormat) -> Vec<u8> {
        let img =
            image::RgbaImage::from_raw(self.w, self.h, self.px.as_flattened().to_vec()).unwrap();
        let mut out = Vec::new();
        if format == image::ImageFormat::Jpeg {
            image::DynamicImage::ImageRgba8(img)
                .to_rgb8()
                .write_to(&mut std::io::Cursor::new(&mut out), format)
                .unwrap();
        } else {
            img.write_to(&mut std::io::Cursor::new(&mut out), format)
                .unwrap();
        }
        out
    }

    /// The image as a JPEG, and the JPEG decoded again (what a renderer must sample: JPEG is
    /// lossy).
    pub fn jpeg(&self) -> (Vec<u8>, Img) {
        let bytes = self.encode(image::ImageFormat::Jpeg);
        let d = image::load_from_memory(&bytes).unwrap().to_rgba8();
        let (w, h) = d.dimensions();
        let px = d.pixels().map(|p| p.0).collect();
        (bytes, Img { w, h, px })
    }

    /// Linear RGBA of texel `(x, y)`, colour decoded from sRGB.
    pub fn texel(&self, x: usize, y: usize) -> Vec4 {
        let p = self.px[y * self.w as usize + x];
        let c = |v: u8| {
            let c = v as f64 / 255.0;
            (if c <= 0.04045 {
                c / 12.92
            } else {
                ((c + 0.055) / 1.055).powf(2.4)
            }) as f32
        };
        Vec4::new(c(p[0]), c(p[1]), c(p[2]), p[3] as f32 / 255.0)
    }

    /// The bilinear lookup at `uv` with wrap codes `(wrap_s, wrap_t)`.
    pub fn sample(&self, uv: Vec2, wrap: (u32, u32)) -> Vec4 {
        let fold = |i: i64, n: i64, mode: u32| -> usize {
            (match mode {
                CLAMP => i.clamp(0, n - 1),
                MIRRORED => {
                    let p = i.rem_euclid(2 * n);
                    if p < n {
                        p
                    } else {
                        2 * n - 1 - p
                    }
                }
                _ => i.rem_euclid(n),
            }) as usize
        };
        let x = uv.x as f64 * self.w as f64 - 0.5;
        let y = uv.y as f64 * self.h as f64 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = ((x - x0) as f32, (y - y0) as f32);
        let (w, h) = (self.w as i64, self.h as i64);
        let (xa, xb) = (fold(x0 as i64, w, wrap.0), fold(x0 as i64 + 1, w, wrap.0));
        let (ya, yb) = (fold(y0 as i64, h, wrap.1), fold(y0 as i64 + 1, h, wrap.1));
        let top = self.texel(xa, ya) * (1.0 - fx) + self.texel(xb, ya) * fx;
        let bottom = self.texel(xa, yb) * (1.0 - fx) + self.texel(xb, yb) * fx;
        top * (1.0 - fy) + bottom * fy
    }
}

/// The largest per-channel difference.
pub fn max_diff(a: Vec3, b: Vec3) -> f32 {
    (a - b).abs().max_element()
}
