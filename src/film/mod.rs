//! The film (linear f32 RGB and optional depth, normal and albedo layers) and image output.
//!
//! The format follows the file extension: `.png` is 8-bit sRGB after an exposure of
//! `2^exposure`; `.exr` is linear 32-bit float RGB plus, when present, the layers
//! `Z`, `normal.{X,Y,Z}` and `albedo.{R,G,B}`. Files are written to a temporary file beside the
//! target and renamed over it, so a failed or interrupted write never leaves a broken image.
//! A symbolic link is written through to its final target (as `cp` and image editors do: the
//! link stays a link), and only a regular file is ever replaced: a device, FIFO, socket or
//! folder at the path is refused, since a rename would put an image in its place.
//!
//! A whole frame's EXR ([`Film::write_frame`]) carries one header attribute of its own,
//! `whitted:hash`: the [`FrameId`] of its scene and settings. It is the only one, so the file's
//! bytes depend only on the pixels and that identity (the `exr` crate writes custom
//! attributes in hash-map order, which changes from run to run once there are two): a frame
//! merged from parts ([`merge()`]) is written by the same code with the same attribute and is
//! byte for byte the file a whole-frame render writes. A part file ([`Film::write_part`],
//! [`part`]) carries everything a merge checks and adds up; the merged frame drops all of it
//! but the hash (times differ from run to run, and where the pixels came from is no property
//! of the image).

pub(crate) mod fnv;
pub mod merge;
pub mod part;

pub use merge::{merge, MergeError, Merged, MergedPart};
pub use part::{FrameId, Part, PartError, PartHeader, PartKind, PartTimes, PixelRect, TileGrid};

use glam::Vec3;
use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Errors from writing images.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputError {
    /// The extension is not one we write.
    #[error("cannot write '{path}': unknown image format '{ext}'; use a .png or .exr file name")]
    UnknownFormat {
        /// The path given.
        path: PathBuf,
        /// Its extension.
        ext: String,
    },
    /// The folder does not exist or cannot be written.
    #[error("cannot write '{path}': {reason}")]
    NotWritable {
        /// The path given.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
    /// Encoding or writing failed.
    #[error("writing '{path}' failed: {reason}")]
    Write {
        /// The path given.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
}

/// The image formats we write.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// 8-bit sRGB PNG.
    Png,
    /// 32-bit float OpenEXR.
    Exr,
}

impl Format {
    /// The format for a path's extension.
    pub fn from_path(path: &Path) -> Result<Self, OutputError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        match ext.as_str() {
            "png" => Ok(Self::Png),
            "exr" => Ok(Self::Exr),
            _ => Err(OutputError::UnknownFormat {
                path: path.to_path_buf(),
                ext,
            }),
        }
    }
}

/// Checks, before any rendering, that `path` has a known format, that what it names (through
/// symbolic links) is a regular file or nothing yet, and that the folder it lands in exists
/// and accepts a new file (by creating and removing a probe file there).
pub fn check_output_path(path: &Path) -> Result<Format, OutputError> {
    let format = Format::from_path(path)?;
    let target = resolve_target(path)?;
    let dir = folder_of(&target);
    let not_writable = |reason: String| OutputError::NotWritable {
        path: path.to_path_buf(),
        reason,
    };
    let through = |what: &str| {
        if target == path {
            what.to_string()
        } else {
            format!("{what} (the link leads to '{}')", target.display())
        }
    };
    if !dir.is_dir() {
        return Err(not_writable(through(&format!(
            "the folder '{}' does not exist",
            dir.display()
        ))));
    }
    let probe = temp_path(&target, "probe");
    new_file(&probe).map_err(|e| {
        not_writable(through(&format!(
            "the folder '{}' is not writable ({e})",
            dir.display()
        )))
    })?;
    let _ = fs::remove_file(&probe);
    Ok(format)
}

/// Symbolic links followed at most, as Linux does (`ELOOP` past 40).
const MAX_LINKS: usize = 40;

/// The file an output path finally names: symbolic links followed to their target (a
/// relative target is relative to the link's folder), which must be a regular file or not
/// exist yet (a dangling link is written through, as `cp` does, when the target's folder
/// exists). Anything else is refused with what it is: renaming over a device, FIFO, socket
/// or folder would replace it by an image.
fn resolve_target(path: &Path) -> Result<PathBuf, OutputError> {
    let refuse = |reason: String| OutputError::NotWritable {
        path: path.to_path_buf(),
        reason,
    };
    let mut p = path.to_path_buf();
    for _ in 0..=MAX_LINKS {
        let meta = match fs::symlink_metadata(&p) {
            Ok(m) => m,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(p),
            Err(e) => return Err(refuse(format!("cannot inspect '{}': {e}", p.display()))),
        };
        if meta.file_type().is_symlink() {
            let link = fs::read_link(&p)
                .map_err(|e| refuse(format!("cannot read the link '{}': {e}", p.display())))?;
            p = if link.is_absolute() {
                link
            } else {
                folder_of(&p).join(link)
            };
            continue;
        }
        if meta.is_file() {
            return Ok(p);
        }
        let what = crate::scene::kind_of(&meta.file_type());
        return Err(refuse(if p == path {
            format!("it is {what}; only a regular file is replaced by an image")
        } else {
            format!(
                "it is a link to '{}', which is {what}; only a regular file is replaced by an image",
                p.display()
            )
        }));
    }
    Err(refuse(format!(
        "more than {MAX_LINKS} symbolic links in a row (a loop?)"
    )))
}

/// The folder a file is in (`.` for a bare name).
fn folder_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Creates `path`, failing if anything is there already: a temporary name that someone else
/// took (a file, or a link planted to redirect the write) is never written through.
fn new_file(path: &Path) -> std::io::Result<fs::File> {
    fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)
}

/// A temporary file beside `path`, unique per process and call. Its name does not grow with
/// the output's, so that any output name the file system accepts (up to 255 bytes) also
/// leaves room for it.
fn temp_path(path: &Path, what: &str) -> PathBuf {
    static N: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    path.with_file_name(format!(".whitted-{}-{n}.{what}.tmp", std::process::id()))
}

/// A rendered image: linear radiance per pixel, row-major from the top-left.
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Linear RGB radiance, `width × height`.
    pub rgb: Vec<Vec3>,
    /// Optional layers for EXR output.
    pub aovs: Option<Aovs>,
}

/// Extra per-pixel layers, averaged over the camera samples of each pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct Aovs {
    /// Distance to the first hit (0 where nothing was hit).
    pub depth: Vec<f32>,
    /// Geometric normal at the first hit, facing the camera.
    pub normal: Vec<Vec3>,
    /// Diffuse albedo `k_d O_d` at the first hit.
    pub albedo: Vec<Vec3>,
}

/// The sRGB transfer function for a linear value in [0, 1].
#[inline]
pub fn linear_to_srgb(x: f32) -> f32 {
    if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// The 8-bit sRGB code of a linear value: NaN as 0, clamped to [0, 1], encoded with
/// [`linear_to_srgb`] and rounded.
#[inline]
pub fn srgb8(v: f32) -> u8 {
    let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    (linear_to_srgb(v) * 255.0 + 0.5) as u8
}

/// [`srgb8`] by table: where it steps up, and its code at the start of each run of floats that
/// share their top 16 bits.
///
/// [`srgb8`] never decreases as its argument grows (the tests check every float near each
/// step and a grid over the whole range), so it is fixed by its 255 steps: `steps[k]` is the
/// least float whose code exceeds `k`, found once by bisection over the bits of the floats in
/// [0, 1] (which order as the values do). No run of the floats of [0, 1) that share their top
/// 16 bits holds more than one step (checked when the table is made), so the code of a float
/// of run `b` is `base[b]`, plus one if the next step is at or below it: a load and a
/// comparison. The codes are [`srgb8`]'s, bit for bit.
struct Srgb8Steps {
    steps: [f32; 255],
    base: Vec<u8>,
}

impl Srgb8Steps {
    /// The table, made on first use.
    fn get() -> &'static Self {
        static TABLE: std::sync::OnceLock<Srgb8Steps> = std::sync::OnceLock::new();
        TABLE.get_or_init(|| {
            let mut steps = [0f32; 255];
            for (k, s) in steps.iter_mut().enumerate() {
                // The least bit pattern in (0, 1] whose code exceeds k (the code of 0 is 0, that
                // of 1 is 255).
                let (mut lo, mut hi) = (0u32, 1f32.to_bits());
                while hi - lo > 1 {
                    let mid = lo + (hi - lo) / 2;
                    if usize::from(srgb8(f32::from_bits(mid))) > k {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                *s = f32::from_bits(hi);
            }
            let runs = (1f32.to_bits() >> 16) as usize;
            let base: Vec<u8> = (0..runs)
                .map(|b| srgb8(f32::from_bits((b as u32) << 16)))
                .collect();
            for (b, &c) in base.iter().enumerate() {
                let last = f32::from_bits(((b as u32) << 16) | 0xFFFF);
                assert!(
                    srgb8(last) <= c.saturating_add(1),
                    "two sRGB steps among the floats {b:#x}xxxx"
                );
            }
            Srgb8Steps { steps, base }
        })
    }

    /// [`srgb8`] of `v`.
    #[inline]
    fn code(&self, v: f32) -> u8 {
        // NaN and anything at or below 0 has code 0; anything at or above 1, 255.
        if v >= 1.0 {
            255
        } else if v > 0.0 {
            let c = self.base[(v.to_bits() >> 16) as usize];
            c + u8::from(c < 255 && self.steps[usize::from(c)] <= v)
        } else {
            0
        }
    }
}

impl Film {
    /// A black film.
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            rgb: vec![Vec3::ZERO; (width as usize) * (height as usize)],
            aovs: None,
        }
    }

    /// The pixel at `(x, y)`.
    pub fn get(&self, x: u32, y: u32) -> Vec3 {
        self.rgb[(y * self.width + x) as usize]
    }

    /// 8-bit sRGB bytes (RGB, row-major) after scaling by `2^exposure` and clamping to [0, 1].
    ///
    /// Each byte is [`srgb8`] of its scaled channel, read from a table of that function's steps
    /// (made once) instead of computed through a power per channel.
    pub fn to_srgb8(&self, exposure: f32) -> Vec<u8> {
        let scale = exposure.exp2();
        let steps = Srgb8Steps::get();
        self.rgb
            .iter()
            .flat_map(|c| {
                let c = *c * scale;
                [c.x, c.y, c.z].map(|v| steps.code(v))
            })
            .collect()
    }

    /// Writes the film to `path` in the format of its extension (see the module docs), via a
    /// temporary file and a rename; through symbolic links, and never over anything but a
    /// regular file. The EXR carries no attribute of whitted's ([`Film::write_frame`] adds
    /// the frame's identity).
    pub fn write(&self, path: &Path, exposure: f32) -> Result<(), OutputError> {
        self.write_as(path, exposure, None)
    }

    /// [`Film::write`] for a whole frame: an EXR also carries `frame` as its one
    /// `whitted:hash` attribute (see the module docs); a PNG is what `write` writes.
    pub fn write_frame(
        &self,
        path: &Path,
        exposure: f32,
        frame: FrameId,
    ) -> Result<(), OutputError> {
        self.write_as(path, exposure, Some(frame))
    }

    fn write_as(
        &self,
        path: &Path,
        exposure: f32,
        frame: Option<FrameId>,
    ) -> Result<(), OutputError> {
        let format = Format::from_path(path)?;
        write_atomically(path, |w| match format {
            Format::Png => self.encode_png(w, exposure),
            Format::Exr => {
                let attrs = frame
                    .map(|f| vec![(part::attr::HASH, text(&f.to_string()))])
                    .unwrap_or_default();
                self.encode_exr(w, self.window(None), attrs, None)
            }
        })
    }

    /// Writes the pixels of `part` (this film holds them at their places in the whole image)
    /// as an EXR part file: its data window is the part's bounds in the image's display
    /// window (1×1 at the origin, all zero, for an empty part), pixels of the window outside
    /// the part are zero, and the header carries `header` (see [`part`] for the attributes).
    /// Atomic, like [`Film::write`]; the path must name an `.exr` file.
    pub fn write_part(
        &self,
        path: &Path,
        header: &PartHeader,
        part: &Part,
    ) -> Result<(), OutputError> {
        if Format::from_path(path)? != Format::Exr {
            return Err(OutputError::UnknownFormat {
                path: path.to_path_buf(),
                ext: format!(
                    "{} (a part file is an EXR: use a .exr file name)",
                    path.extension().and_then(|e| e.to_str()).unwrap_or("")
                ),
            });
        }
        use exr::prelude::AttributeValue as V;
        use part::attr;
        let h = header;
        let attrs = vec![
            (attr::FORMAT, text(attr::FORMAT_VALUE)),
            (attr::HASH, text(&h.frame.to_string())),
            (attr::SETTINGS, text(&h.settings)),
            (
                attr::IMAGE,
                text(&format!("{}x{}", h.grid.width(), h.grid.height())),
            ),
            (attr::TILE_SIZE, text(&h.grid.tile_size().to_string())),
            (attr::PART, text(&h.kind.attribute())),
            (attr::PIXELS, text(&part.regions_text())),
            (attr::TILES, text(&part.tiles().len().to_string())),
            (attr::EXPOSURE, V::F32(h.exposure)),
            (attr::RAYS, text(&part::rays_text(&h.counts))),
            (attr::LOAD_SECONDS, V::F64(h.times.load.as_secs_f64())),
            (attr::BUILD_SECONDS, V::F64(h.times.build.as_secs_f64())),
            (attr::RENDER_SECONDS, V::F64(h.times.render.as_secs_f64())),
            (attr::HOST, text(&h.host)),
        ];
        write_atomically(path, |w| {
            self.encode_exr(w, self.window(Some(part)), attrs, Some(part))
        })
    }

    /// The data window of an EXR of this film: the whole image, or a part's bounds (1×1 at
    /// the origin for an empty part, since an EXR's data window cannot be empty).
    fn window(&self, part: Option<&Part>) -> PixelRect {
        match part {
            None => PixelRect::new(0, 0, self.width, self.height),
            Some(p) => p.bounds().unwrap_or(PixelRect::new(0, 0, 1, 1)),
        }
    }

    fn encode_png<W: Write>(&self, w: &mut W, exposure: f32) -> Result<(), String> {
        use image::ImageEncoder;
        let bytes = self.to_srgb8(exposure);
        image::codecs::png::PngEncoder::new(w)
            .write_image(
                &bytes,
                self.width,
                self.height,
                image::ExtendedColorType::Rgb8,
            )
            .map_err(|e| e.to_string())
    }

    /// The EXR channels of the pixels of `window` (of the image's display window), zero
    /// outside `part`'s pixels when one is given, sorted by name as EXR stores them.
    fn channels(&self, window: PixelRect, part: Option<&Part>) -> Vec<(&'static str, Vec<f32>)> {
        let (ww, wh) = (window.width() as usize, window.height() as usize);
        let width = self.width as usize;
        // The film index of window sample `i`, or `None` where the part delivers nothing.
        let at = |i: usize| -> Option<usize> {
            let (x, y) = (window.x0 as usize + i % ww, window.y0 as usize + i / ww);
            let inside = x < width && y < self.height as usize;
            let kept = part.is_none_or(|p| p.contains(x as u32, y as u32));
            (inside && kept).then_some(y * width + x)
        };
        let chan = |name: &'static str, f: &dyn Fn(usize) -> f32| {
            (name, (0..ww * wh).map(|i| at(i).map_or(0.0, f)).collect())
        };
        let mut channels = vec![
            chan("R", &|i| self.rgb[i].x),
            chan("G", &|i| self.rgb[i].y),
            chan("B", &|i| self.rgb[i].z),
        ];
        if let Some(a) = &self.aovs {
            channels.push(chan("Z", &|i| a.depth[i]));
            channels.push(chan("normal.X", &|i| a.normal[i].x));
            channels.push(chan("normal.Y", &|i| a.normal[i].y));
            channels.push(chan("normal.Z", &|i| a.normal[i].z));
            channels.push(chan("albedo.R", &|i| a.albedo[i].x));
            channels.push(chan("albedo.G", &|i| a.albedo[i].y));
            channels.push(chan("albedo.B", &|i| a.albedo[i].z));
        }
        channels.sort_by_key(|(name, _)| *name);
        channels
    }

    /// Encodes the pixels of `window` (of the image's display window), zero outside `part`'s
    /// pixels when one is given, with the header attributes `attrs`; for a part, also the
    /// `whitted:pixelHash` of the samples written.
    fn encode_exr<W: Write + std::io::Seek>(
        &self,
        w: &mut W,
        window: PixelRect,
        mut attrs: Vec<(&str, exr::prelude::AttributeValue)>,
        part: Option<&Part>,
    ) -> Result<(), String> {
        use exr::prelude::*;
        let channels = self.channels(window, part);
        if part.is_some() {
            let h = part::pixel_hash(channels.iter().map(|(n, v)| (*n, v.as_slice())));
            attrs.push((part::attr::PIXEL_HASH, text(&format!("{h:016x}"))));
        }
        let list: SmallVec<[AnyChannel<FlatSamples>; 4]> = channels
            .into_iter()
            .map(|(name, v)| AnyChannel::new(name, FlatSamples::F32(v)))
            .collect();
        // Increasing line order: exr compresses blocks in parallel and would otherwise write
        // them in completion order, making the file's bytes differ from run to run.
        let encoding = Encoding {
            line_order: LineOrder::Increasing,
            ..Encoding::FAST_LOSSLESS
        };
        let mut layer_attributes = LayerAttributes::named("whitted");
        layer_attributes.layer_position = Vec2(window.x0 as i32, window.y0 as i32);
        for (name, value) in attrs {
            layer_attributes.other.insert(Text::from(name), value);
        }
        let size = (window.width() as usize, window.height() as usize);
        let layer = Layer::new(size, layer_attributes, encoding, AnyChannels::sort(list));
        let mut image = Image::from_layer(layer);
        image.attributes.display_window =
            IntegerBounds::from_dimensions((self.width as usize, self.height as usize));
        image.write().to_buffered(w).map_err(|e| e.to_string())
    }
}

/// A text attribute; characters an EXR text cannot hold (it is bytes, read as Latin-1 by
/// most tools) become `?`.
fn text(s: &str) -> exr::prelude::AttributeValue {
    let ascii: String = s
        .chars()
        .map(|c| {
            if c.is_ascii() && !c.is_ascii_control() {
                c
            } else {
                '?'
            }
        })
        .collect();
    exr::prelude::AttributeValue::Text(exr::prelude::Text::from(ascii.as_str()))
}

/// Writes `bytes` to `path` whole or not at all, as the images are written (see
/// `write_atomically`): a temporary file beside the target, synced, renamed over it, removed
/// on failure. For other files a program writes next to its images (reports, charts).
pub fn write_file_atomically(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    write_atomically(path, |w| w.write_all(bytes).map_err(|e| e.to_string()))
}

/// Writes `path` through `encode` into a temporary file beside its final target, synced and
/// renamed over the target, so that a failed or interrupted write leaves nothing behind.
fn write_atomically(
    path: &Path,
    encode: impl FnOnce(&mut BufWriter<fs::File>) -> Result<(), String>,
) -> Result<(), OutputError> {
    // The temporary goes beside the final target, so that the rename stays in one folder
    // (atomic) and replaces the target, not the link.
    let target = resolve_target(path)?;
    let tmp = temp_path(&target, "partial");
    let result = (|| -> Result<(), String> {
        let file = new_file(&tmp).map_err(|e| e.to_string())?;
        let mut w = BufWriter::new(file);
        encode(&mut w)?;
        let file = w.into_inner().map_err(|e| e.to_string())?;
        file.sync_all().map_err(|e| e.to_string())?;
        fs::rename(&tmp, &target).map_err(|e| e.to_string())
    })();
    if let Err(reason) = result {
        let _ = fs::remove_file(&tmp);
        return Err(OutputError::Write {
            path: path.to_path_buf(),
            reason,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The steps give `srgb8`'s code: at every float within 4096 ulps of each step (where a
    /// rounding glitch of the power would put the code out of order), on a grid of every
    /// 3001st float of [0, 1] (about 355,000 values, several between any two steps), and at
    /// values outside the range.
    #[test]
    fn srgb8_steps_agree_with_the_power() {
        let steps = Srgb8Steps::get();
        let check = |v: f32| assert_eq!(steps.code(v), srgb8(v), "{v:e} ({:#x})", v.to_bits());
        for s in steps.steps {
            let b = s.to_bits();
            (b.saturating_sub(4096)..=(b + 4096).min(1f32.to_bits()))
                .for_each(|b| check(f32::from_bits(b)));
        }
        (0..=1f32.to_bits())
            .step_by(3001)
            .for_each(|b| check(f32::from_bits(b)));
        for v in [
            0.0,
            -0.0,
            -1e-40,
            -1.0,
            1.0,
            1.0 + f32::EPSILON,
            2.0,
            f32::MAX,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            -f32::NAN,
            f32::MIN_POSITIVE,
            1e-45,
        ] {
            check(v);
        }
        // Strictly increasing steps: every code from 0 to 255 is reached.
        assert!(steps.steps.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn srgb_endpoints_and_exposure() {
        let mut f = Film::new(2, 1);
        f.rgb[0] = Vec3::new(0.0, 1.0, 0.5);
        f.rgb[1] = Vec3::new(f32::NAN, 2.0, 0.25);
        let b = f.to_srgb8(0.0);
        assert_eq!(&b[..3], &[0, 255, 188]);
        assert_eq!(&b[3..], &[0, 255, 137]);
        // One stop up: 0.25 becomes 0.5.
        assert_eq!(f.to_srgb8(1.0)[5], 188);
    }

    #[test]
    fn an_output_name_of_the_longest_legal_length_is_written() {
        let dir = std::env::temp_dir().join(format!("whitted-film-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // 255 bytes is the usual file-name limit (ext4, tmpfs); the temporary file's name
        // must fit beside it however long the output's is.
        let path = dir.join(format!("{}.png", "x".repeat(251)));
        check_output_path(&path).unwrap();
        Film::new(2, 2).write(&path, 0.0).unwrap();
        assert!(path.is_file());
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().flatten().collect();
        assert_eq!(left.len(), 1, "only the output is left: {left:?}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn unknown_extension_and_missing_folder_are_errors() {
        assert!(matches!(
            check_output_path(Path::new("out.jpg")),
            Err(OutputError::UnknownFormat { .. })
        ));
        let e = check_output_path(Path::new("/nonexistent-folder-xyz/out.png")).unwrap_err();
        assert!(e.to_string().contains("does not exist"), "{e}");
    }
}
