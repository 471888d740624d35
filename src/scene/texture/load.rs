//! Decoding texture images (PNG and JPEG through `image`, with caps on their size) and the
//! cache that shares one decoded image between every material that uses it.

use super::Texture;
use std::collections::HashMap;
use std::sync::Arc;

/// The widest or tallest texture accepted: an image header is only a number, and a tiny file
/// can declare a huge image.
pub(crate) const MAX_TEXTURE_SIDE: u32 = 16384;

/// The most bytes decoding one texture may allocate.
const MAX_TEXTURE_ALLOC: u64 = 1 << 30;

/// Decodes a PNG or JPEG (recognised by its first bytes) into 8-bit RGBA; `source` names it.
pub(crate) fn decode(source: &str, bytes: &[u8], srgb: bool) -> Result<Texture, String> {
    let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| e.to_string())?;
    match reader.format() {
        Some(image::ImageFormat::Png | image::ImageFormat::Jpeg) => {}
        Some(other) => {
            return Err(format!(
                "it is a {other:?} image; only PNG and JPEG textures are read"
            ))
        }
        None => return Err("it is neither a PNG nor a JPEG image".into()),
    }
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_TEXTURE_SIDE);
    limits.max_image_height = Some(MAX_TEXTURE_SIDE);
    limits.max_alloc = Some(MAX_TEXTURE_ALLOC);
    reader.limits(limits);
    let img = reader.decode().map_err(|e| e.to_string())?;
    let has_alpha = img.color().has_alpha();
    let rgba = img.into_rgba8();
    let (w, h) = rgba.dimensions();
    if w == 0 || h == 0 {
        return Err("the image is empty".into());
    }
    let texels: Vec<[u8; 4]> = rgba.pixels().map(|p| p.0).collect();
    let mut t = Texture::new(source.to_string(), w, h, srgb, texels);
    t.has_alpha = has_alpha;
    Ok(t)
}

/// Decoded textures by source and colour space, so that materials using one file share it.
#[derive(Default)]
pub(crate) struct TextureCache {
    loaded: HashMap<(String, bool), Result<Arc<Texture>, String>>,
}

impl TextureCache {
    /// The texture `source` decoded as colour (`srgb`) or data; `bytes` reads the file the
    /// first time. The error says why it could not be used (the caller names the material).
    pub(crate) fn get(
        &mut self,
        source: &str,
        srgb: bool,
        bytes: impl FnOnce() -> Result<Vec<u8>, String>,
    ) -> Result<Arc<Texture>, String> {
        self.loaded
            .entry((source.to_string(), srgb))
            .or_insert_with(|| {
                let b = bytes()?;
                decode(source, &b, srgb).map(Arc::new)
            })
            .clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn png(w: u32, h: u32) -> Vec<u8> {
        let img = image::RgbaImage::from_pixel(w, h, image::Rgba([10, 20, 30, 40]));
        let mut out = Vec::new();
        img.write_to(&mut std::io::Cursor::new(&mut out), image::ImageFormat::Png)
            .unwrap();
        out
    }

    #[test]
    fn decodes_and_shares() {
        let mut cache = TextureCache::default();
        let a = cache.get("a.png", true, || Ok(png(3, 2))).unwrap();
        let b = cache.get("a.png", true, || panic!("read twice")).unwrap();
        assert!(Arc::ptr_eq(&a, &b));
        assert_eq!((a.width, a.height, a.has_alpha), (3, 2, true));
        let data = cache.get("a.png", false, || Ok(png(3, 2))).unwrap();
        assert!(!Arc::ptr_eq(&a, &data), "colour and data decodings differ");
    }

    #[test]
    fn refuses_other_bytes() {
        let e = decode("x", b"GIF89a....", true).unwrap_err();
        assert!(e.contains("PNG"), "{e}");
        let e = decode("x", b"not an image", true).unwrap_err();
        assert!(e.contains("PNG"), "{e}");
        let mut truncated = png(4, 4);
        truncated.truncate(30);
        assert!(decode("x", &truncated, true).is_err());
    }
}
