//! Textures: decoded images shared between the materials that use them ([`Texture`], behind
//! an `Arc`), how a material samples one ([`TextureRef`]: wrap modes, the MTL `-s`/`-o`
//! scale and offset, bilinear filtering, sRGB decoding of colour maps), the maps a material
//! has ([`MaterialTextures`]) and alpha cut-outs ([`AlphaCut`], and the hit filter that
//! `alpha` makes of one). Loading (PNG, JPEG, the cache that shares them) is in `load`, MTL
//! texture statements in `mtl`.
//!
//! Texture coordinates follow glTF's convention: `(0, 0)` is the top-left corner of the
//! image, `v` grows downwards; OBJ's `vt` (origin bottom-left) is flipped when it is read.

pub(crate) mod alpha;
pub(crate) mod load;
pub(crate) mod mtl;

use glam::{Vec2, Vec3, Vec4};
use std::sync::{Arc, OnceLock};

/// How texture coordinates outside `[0, 1]` are folded back (glTF sampler `wrapS`/`wrapT`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Wrap {
    /// The image tiles the plane (glTF's default, and MTL's).
    #[default]
    Repeat,
    /// Every other tile is mirrored.
    MirroredRepeat,
    /// The edge texels extend outwards.
    ClampToEdge,
}

/// A decoded image: 8-bit RGBA texels, rows from the top.
pub struct Texture {
    /// Where it came from (a path, or `file.glb#images[2]`), for messages and `whitted info`.
    pub source: String,
    /// Width in texels (at least 1).
    pub width: u32,
    /// Height in texels (at least 1).
    pub height: u32,
    /// Whether the colour channels are sRGB-encoded (colour maps) rather than linear data.
    pub srgb: bool,
    /// Whether the file had an alpha channel (else alpha is 1 everywhere).
    pub has_alpha: bool,
    texels: Vec<[u8; 4]>,
}

impl std::fmt::Debug for Texture {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Texture({}, {}x{}{})",
            self.source,
            self.width,
            self.height,
            if self.srgb { ", sRGB" } else { "" }
        )
    }
}

/// sRGB-encoded 8-bit values to linear, by the sRGB transfer function (IEC 61966-2-1).
fn srgb_table() -> &'static [f32; 256] {
    static TABLE: OnceLock<[f32; 256]> = OnceLock::new();
    TABLE.get_or_init(|| {
        let mut t = [0.0; 256];
        for (i, v) in t.iter_mut().enumerate() {
            let c = i as f32 / 255.0;
            *v = if c <= 0.04045 {
                c / 12.92
            } else {
                ((c + 0.055) / 1.055).powf(2.4)
            };
        }
        t
    })
}

impl Texture {
    /// A texture of `width × height` RGBA texels (rows from the top).
    ///
    /// # Panics
    /// If the sizes are zero or `texels` does not hold `width · height` texels.
    pub fn new(source: String, width: u32, height: u32, srgb: bool, texels: Vec<[u8; 4]>) -> Self {
        assert!(width > 0 && height > 0 && texels.len() == width as usize * height as usize);
        Self {
            source,
            width,
            height,
            srgb,
            has_alpha: true,
            texels,
        }
    }

    /// Texel `(x, y)` as linear RGBA (colour decoded from sRGB for colour maps; alpha is
    /// always linear).
    #[inline]
    pub fn texel(&self, x: usize, y: usize) -> Vec4 {
        let [r, g, b, a] = self.texels[y * self.width as usize + x];
        let a = a as f32 / 255.0;
        if self.srgb {
            let t = srgb_table();
            Vec4::new(t[r as usize], t[g as usize], t[b as usize], a)
        } else {
            Vec4::new(r as f32, g as f32, b as f32, a * 255.0) / 255.0
        }
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.texels.len() * 4
    }

    /// The texels as bytes, RGBA, rows from the top.
    pub fn texel_bytes(&self) -> &[u8] {
        self.texels.as_flattened()
    }
}

/// Texel index `i` of a row or column of `n` folded by `wrap`.
#[inline]
fn fold(i: i64, n: i64, wrap: Wrap) -> usize {
    (match wrap {
        Wrap::Repeat => i.rem_euclid(n),
        Wrap::ClampToEdge => i.clamp(0, n - 1),
        Wrap::MirroredRepeat => {
            let p = i.rem_euclid(2 * n);
            if p < n {
                p
            } else {
                2 * n - 1 - p
            }
        }
    }) as usize
}

/// One texture as a material uses it.
#[derive(Clone, Debug)]
pub struct TextureRef {
    /// The image, shared by every material that uses the same file.
    pub image: Arc<Texture>,
    /// Wrap mode along `u` and along `v`.
    pub wrap: [Wrap; 2],
    /// Texture coordinates are `uv · scale + offset` (MTL `-s`, `-o`; 1 and 0 otherwise).
    pub scale: Vec2,
    /// See `scale`.
    pub offset: Vec2,
}

impl PartialEq for TextureRef {
    /// The same image (by identity, or by source and colour space: two loads of one file)
    /// sampled the same way.
    fn eq(&self, o: &Self) -> bool {
        (Arc::ptr_eq(&self.image, &o.image)
            || (self.image.source == o.image.source && self.image.srgb == o.image.srgb))
            && self.wrap == o.wrap
            && self.scale == o.scale
            && self.offset == o.offset
    }
}

impl TextureRef {
    /// `image` repeated, unscaled.
    pub fn new(image: Arc<Texture>) -> Self {
        Self {
            image,
            wrap: [Wrap::Repeat; 2],
            scale: Vec2::ONE,
            offset: Vec2::ZERO,
        }
    }

    /// The bilinearly filtered linear RGBA at texture coordinates `uv`: texel centres sit at
    /// half-integer coordinates, and the four around the point are weighted by distance
    /// after decoding (filtering sRGB values would darken edges). Non-finite coordinates
    /// give some texel, never a panic.
    #[inline]
    pub fn sample(&self, uv: Vec2) -> Vec4 {
        let t = &*self.image;
        let uv = uv * self.scale + self.offset;
        let (w, h) = (t.width as i64, t.height as i64);
        let x = uv.x * t.width as f32 - 0.5;
        let y = uv.y * t.height as f32 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (fx, fy) = (
            if fx.is_finite() { fx } else { 0.0 },
            if fy.is_finite() { fy } else { 0.0 },
        );
        // `as` saturates (and turns NaN into 0), so the index arithmetic cannot overflow.
        let (ix, iy) = (x0 as i64, y0 as i64);
        let (xa, xb) = (
            fold(ix, w, self.wrap[0]),
            fold(ix.saturating_add(1), w, self.wrap[0]),
        );
        let (ya, yb) = (
            fold(iy, h, self.wrap[1]),
            fold(iy.saturating_add(1), h, self.wrap[1]),
        );
        let top = t.texel(xa, ya) * (1.0 - fx) + t.texel(xb, ya) * fx;
        let bottom = t.texel(xa, yb) * (1.0 - fx) + t.texel(xb, yb) * fx;
        top * (1.0 - fy) + bottom * fy
    }
}

/// Where a cut-out's alpha comes from and where it cuts.
#[derive(Clone, Debug, PartialEq)]
pub struct AlphaCut {
    /// A constant factor (glTF `baseColorFactor`'s alpha, MTL `d`).
    pub factor: f32,
    /// The texture whose alpha multiplies it, if any: its alpha channel, or its red channel
    /// for an image without one (MTL `map_d` is usually a grey image).
    pub texture: Option<TextureRef>,
    /// Hits where `alpha < cutoff` are passed through.
    pub cutoff: f32,
}

impl AlphaCut {
    /// The alpha at texture coordinates `uv`.
    #[inline]
    pub fn alpha(&self, uv: Vec2) -> f32 {
        match &self.texture {
            None => self.factor,
            Some(t) => {
                let s = t.sample(uv);
                self.factor * if t.image.has_alpha { s.w } else { s.x }
            }
        }
    }
}

/// The texture maps of a material; each multiplies the factor it belongs to.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MaterialTextures {
    /// Multiplies the diffuse colour `O_d` (glTF `baseColorTexture`, MTL `map_Kd`).
    pub diffuse: Option<TextureRef>,
    /// Multiplies the specular colour `O_s` (MTL `map_Ks`).
    pub specular: Option<TextureRef>,
    /// Multiplies the emission (glTF `emissiveTexture`, MTL `map_Ke`).
    pub emission: Option<TextureRef>,
    /// An alpha cut-out (glTF `alphaMode: MASK`, MTL `map_d`): rays pass where it is below
    /// its cut-off.
    pub alpha: Option<AlphaCut>,
}

/// The colours a textured material has at one point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TexturedColours {
    /// `O_d` times the diffuse map.
    pub diffuse: Vec3,
    /// `O_s` times the specular map.
    pub specular: Vec3,
    /// The emission times the emission map.
    pub emission: Vec3,
}

impl MaterialTextures {
    /// Whether any map changes a colour (the alpha cut-out does not: it acts in the
    /// intersectors).
    #[inline]
    pub fn colours(&self) -> bool {
        self.diffuse.is_some() || self.specular.is_some() || self.emission.is_some()
    }

    /// Every map this material uses, for reports.
    pub fn images(&self) -> impl Iterator<Item = &Arc<Texture>> {
        [&self.diffuse, &self.specular, &self.emission]
            .into_iter()
            .flatten()
            .chain(self.alpha.iter().filter_map(|a| a.texture.as_ref()))
            .map(|t| &t.image)
    }

    /// The colours of `m` at texture coordinates `uv`.
    #[inline]
    pub fn at(&self, m: &super::Material, uv: Vec2) -> TexturedColours {
        let map = |t: &Option<TextureRef>, c: Vec3| match t {
            Some(t) => c * t.sample(uv).truncate(),
            None => c,
        };
        TexturedColours {
            diffuse: map(&self.diffuse, m.diffuse_color),
            specular: map(&self.specular, m.specular_color),
            emission: map(&self.emission, m.emission),
        }
    }
}

/// The texture coordinates of barycentric point `(u, v)` of triangle `tri` (weights
/// `1 − u − v`, `u`, `v`), or `(0, 0)` for a mesh without coordinates.
#[inline]
pub fn texcoord(uvs: Option<&[Vec2]>, tri: [u32; 3], u: f32, v: f32) -> Vec2 {
    match uvs {
        None => Vec2::ZERO,
        Some(t) => {
            t[tri[0] as usize] * (1.0 - u - v) + t[tri[1] as usize] * u + t[tri[2] as usize] * v
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn checker() -> TextureRef {
        // 2 × 1: black, white (linear data, so values are exact).
        TextureRef::new(Arc::new(Texture::new(
            "t".into(),
            2,
            1,
            false,
            vec![[0, 0, 0, 255], [255, 255, 255, 255]],
        )))
    }

    #[test]
    fn bilinear_weights_and_texel_centres() {
        let t = checker();
        // Texel centres at u = 0.25 and 0.75; half-way between them is the mean.
        assert_eq!(t.sample(Vec2::new(0.25, 0.5)).x, 0.0);
        assert_eq!(t.sample(Vec2::new(0.75, 0.5)).x, 1.0);
        assert_eq!(t.sample(Vec2::new(0.5, 0.5)).x, 0.5);
    }

    #[test]
    fn wrap_modes() {
        let mut t = checker();
        // u = 1.25 is the first texel's centre when repeating, the second when mirrored
        // (1.25 mirrors to 0.75), and the last texel when clamped.
        assert_eq!(t.sample(Vec2::new(1.25, 0.5)).x, 0.0);
        t.wrap = [Wrap::MirroredRepeat; 2];
        assert_eq!(t.sample(Vec2::new(1.25, 0.5)).x, 1.0);
        assert_eq!(t.sample(Vec2::new(-0.25, 0.5)).x, 0.0);
        t.wrap = [Wrap::ClampToEdge; 2];
        assert_eq!(t.sample(Vec2::new(7.0, 0.5)).x, 1.0);
        assert_eq!(t.sample(Vec2::new(-7.0, 0.5)).x, 0.0);
        for bad in [f32::NAN, f32::INFINITY, -f32::INFINITY, 3e38] {
            let _ = t.sample(Vec2::new(bad, bad));
        }
    }

    #[test]
    fn srgb_decoding() {
        let t = Texture::new("s".into(), 1, 1, true, vec![[255, 188, 0, 128]]);
        let c = t.texel(0, 0);
        assert_eq!(c.x, 1.0);
        assert!(
            (c.y - 0.5).abs() < 0.003,
            "sRGB 188 is about 0.5 linear: {}",
            c.y
        );
        assert_eq!(c.z, 0.0);
        assert_eq!(c.w, 128.0 / 255.0);
    }
}
