//! glTF textures: each image's bytes (a buffer view of the GLB or of a buffer, a data URI,
//! or a file relative to the glTF file, read under the same size cap), decoded once and
//! shared, with its sampler's wrap modes and `KHR_texture_transform`'s offset and scale. A
//! texture that cannot be used is a warning naming it and the material, which then keeps
//! its factor.

use super::{decode_data_uri, percent_decode, Reader};
use crate::scene::excerpt::{excerpt, path_text};
use crate::scene::file::Disk;
use crate::scene::texture::load::TextureCache;
use crate::scene::{TextureRef, Wrap};
use glam::Vec2;
use std::path::Path;

/// The textures of one glTF file, as its materials ask for them.
pub(super) struct Textures<'a> {
    pub base: &'a Path,
    pub disk: &'a Disk,
    pub cache: TextureCache,
}

/// A glTF sampler's wrap mode as ours.
fn wrap(mode: gltf::texture::WrappingMode) -> Wrap {
    match mode {
        gltf::texture::WrappingMode::ClampToEdge => Wrap::ClampToEdge,
        gltf::texture::WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
        gltf::texture::WrappingMode::Repeat => Wrap::Repeat,
    }
}

impl Textures<'_> {
    /// The image's name in messages and its bytes, or why they cannot be had.
    fn image_bytes(
        &self,
        r: &Reader<'_>,
        image: &gltf::image::Image<'_>,
    ) -> (String, Result<Vec<u8>, String>) {
        let inside = format!("{}#images[{}]", r.label, image.index());
        match image.source() {
            gltf::image::Source::View { view, .. } => (
                inside,
                r.view(&view).map(<[u8]>::to_vec).map_err(|e| e.to_string()),
            ),
            gltf::image::Source::Uri { uri, .. } => {
                if let Some(data) = uri.strip_prefix("data:") {
                    (
                        inside,
                        decode_data_uri(data)
                            .map_err(|why| format!("its data URI cannot be read: {why}")),
                    )
                } else if uri.contains("://") || uri.starts_with('/') {
                    (
                        inside,
                        Err(format!(
                            "its uri \"{}\" is not a relative file path",
                            excerpt(uri)
                        )),
                    )
                } else {
                    let resolved = self.base.join(percent_decode(uri));
                    let bytes = self.disk.read_scene(&resolved).map_err(|e| e.to_string());
                    (path_text(&resolved), bytes)
                }
            }
        }
    }

    /// The texture `info` of material `material` (its JSON path `at`), decoded as colour
    /// (`srgb`) or data; `None` with a warning when it cannot be used.
    pub(super) fn get(
        &mut self,
        r: &Reader<'_>,
        info: &gltf::texture::Info<'_>,
        srgb: bool,
        (material, at): (&str, &str),
        warnings: &mut Vec<String>,
    ) -> Option<TextureRef> {
        let texture = info.texture();
        let image = texture.source();
        let (source, bytes) = self.image_bytes(r, &image);
        let decoded = self.cache.get(&source, srgb, || bytes);
        let image = match decoded {
            Ok(i) => i,
            Err(why) => {
                warnings.push(format!(
                    "{}: {at}: material '{material}': the texture '{}' cannot be used: {why}; the material uses its factor instead",
                    r.label,
                    excerpt(&source)
                ));
                return None;
            }
        };
        let sampler = texture.sampler();
        let mut t = TextureRef {
            image,
            wrap: [wrap(sampler.wrap_s()), wrap(sampler.wrap_t())],
            scale: Vec2::ONE,
            offset: Vec2::ZERO,
        };
        let mut set = info.tex_coord();
        if let Some(tt) = info.texture_transform() {
            t.scale = Vec2::from(tt.scale());
            t.offset = Vec2::from(tt.offset());
            set = tt.tex_coord().unwrap_or(set);
            if tt.rotation() != 0.0 {
                warnings.push(format!(
                    "{}: {at}: material '{material}': KHR_texture_transform's rotation is not read (offset and scale are)",
                    r.label
                ));
            }
            if !(t.scale.is_finite() && t.offset.is_finite()) {
                t.scale = Vec2::ONE;
                t.offset = Vec2::ZERO;
                warnings.push(format!(
                    "{}: {at}: material '{material}': KHR_texture_transform has a value that is not finite; it is ignored",
                    r.label
                ));
            }
        }
        if set != 0 {
            warnings.push(format!(
                "{}: {at}: material '{material}': texture coordinate set {set} is not read; TEXCOORD_0 is used",
                r.label
            ));
        }
        Some(t)
    }
}
