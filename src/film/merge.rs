//! Putting part files together into the whole frame: [`merge`].
//!
//! Everything is checked before a pixel is taken: every file is a readable whitted part file
//! of this format, all are of the same scene and settings (the hashes of [`super::FrameId`],
//! and the readable settings to say which differ), the same image size and tile grid, the
//! same exposure, the same layers; no two deliver the same pixel; together they deliver
//! every pixel. Then each file's pixels are read (a truncated file fails here) and copied to
//! their places. The caller writes the frame only when all of that succeeded.
//!
//! Its unit tests are in `merge/tests.rs`.

use super::part::{attr, parse_rays, FrameId, Part, PartHeader, PartKind, PartTimes, TileGrid};
use super::{Aovs, Film, PixelRect};
use crate::integrator::RayCounts;
use glam::Vec3;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Why parts could not be merged. Every message names the files concerned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MergeError {
    /// No file given.
    #[error("nothing to merge: no part file given")]
    NoParts,
    /// A file that cannot be read as an EXR (missing, unreadable, truncated, not an EXR).
    #[error("cannot read the part file '{path}': {reason}")]
    Unreadable {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
    /// An EXR that is not a whitted part file, or whose header is damaged.
    #[error("'{path}' is not a whitted part file: {reason}")]
    NotAPart {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// Parts of different scenes.
    #[error("'{a}' and '{b}' are parts of different scenes (their geometry, materials, lights or camera differ: scene hash {ha:016x} against {hb:016x})")]
    DifferentScenes {
        /// One file.
        a: PathBuf,
        /// The other.
        b: PathBuf,
        /// The first's scene hash.
        ha: u64,
        /// The second's.
        hb: u64,
    },
    /// Parts rendered with different settings.
    #[error("'{a}' and '{b}' were rendered with different settings: {differences}")]
    DifferentSettings {
        /// One file.
        a: PathBuf,
        /// The other.
        b: PathBuf,
        /// `key: value against value`, for each setting that differs.
        differences: String,
    },
    /// Parts of different splits (`K/N` with different `N`).
    #[error("'{a}' (part {ka}) and '{b}' (part {kb}) are parts of different splits")]
    DifferentSplits {
        /// One file.
        a: PathBuf,
        /// Its part.
        ka: PartKind,
        /// The other.
        b: PathBuf,
        /// Its part.
        kb: PartKind,
    },
    /// The same part twice.
    #[error("part {part} is given twice: '{a}' and '{b}'")]
    Duplicate {
        /// The part.
        part: PartKind,
        /// One file.
        a: PathBuf,
        /// The other.
        b: PathBuf,
    },
    /// Two parts deliver the same pixels.
    #[error("'{a}' and '{b}' overlap: both hold the pixels {rect}")]
    Overlap {
        /// One file.
        a: PathBuf,
        /// The other.
        b: PathBuf,
        /// Pixels both deliver.
        rect: PixelRect,
    },
    /// Pixels no part delivers, in parts of a split that are not given.
    #[error("missing part{} {} of {count} ({}); given: {given}", plural(missing.len()), ranges(missing), render_hint(missing, *count))]
    MissingParts {
        /// The parts not given.
        missing: Vec<u32>,
        /// `N`.
        count: u32,
        /// What was given, for the message.
        given: String,
    },
    /// Pixels no part delivers (when no split says which part they belong to).
    #[error("{pixels} pixels are in no part: tiles {} of the {tile}-pixel grid are not covered; given: {given}", ranges(tiles))]
    MissingPixels {
        /// Pixels missing.
        pixels: u64,
        /// Tiles with a missing pixel.
        tiles: Vec<u32>,
        /// Tile edge.
        tile: u32,
        /// What was given, for the message.
        given: String,
    },
}

/// How to render the missing parts.
fn render_hint(missing: &[u32], count: u32) -> String {
    match missing {
        [k] => format!("render it with --part {k}/{count}"),
        _ => format!("render each with --part K/{count}"),
    }
}

fn plural(n: usize) -> &'static str {
    if n == 1 {
        ""
    } else {
        "s"
    }
}

/// `1, 3-5, 9` for `[1, 3, 4, 5, 9]` (sorted), with at most 12 runs shown.
fn ranges(v: &[u32]) -> String {
    let mut runs: Vec<(u32, u32)> = Vec::new();
    for &x in v {
        match runs.last_mut() {
            Some((_, b)) if *b + 1 == x => *b = x,
            _ => runs.push((x, x)),
        }
    }
    let shown: Vec<String> = runs
        .iter()
        .take(12)
        .map(|&(a, b)| {
            if a == b {
                a.to_string()
            } else {
                format!("{a}-{b}")
            }
        })
        .collect();
    let more = runs.len().saturating_sub(12);
    if more > 0 {
        format!("{} and {more} more runs", shown.join(", "))
    } else {
        shown.join(", ")
    }
}

/// One part of a merged frame.
#[derive(Clone, Debug, PartialEq)]
pub struct MergedPart {
    /// Its file.
    pub path: PathBuf,
    /// What its header said.
    pub header: PartHeader,
    /// Its tiles and pixels.
    pub part: Part,
}

/// A frame put together from parts.
#[derive(Clone, Debug, PartialEq)]
pub struct Merged {
    /// The whole image.
    pub film: Film,
    /// Its identity (to write with [`Film::write_frame`]).
    pub frame: FrameId,
    /// Its exposure for 8-bit output.
    pub exposure: f32,
    /// Its settings, readable.
    pub settings: String,
    /// Its tile grid.
    pub grid: TileGrid,
    /// The parts, in the order given.
    pub parts: Vec<MergedPart>,
    /// The rays of all parts.
    pub counts: RayCounts,
    /// The parts' times, summed.
    pub times: PartTimes,
    /// The longest render time of a part.
    pub longest_render: Duration,
}

/// A part file's header, read and checked.
struct Header {
    header: PartHeader,
    part: Part,
    /// The data window in image pixels.
    window: PixelRect,
    channels: Vec<String>,
    /// The checksum of its pixels the header states.
    pixel_hash: u64,
}

/// The channel names of a film with or without the AOV layers, sorted as EXR stores them.
fn expected_channels(aovs: bool) -> Vec<String> {
    let mut v = vec!["B", "G", "R"];
    if aovs {
        v = vec![
            "B", "G", "R", "Z", "albedo.B", "albedo.G", "albedo.R", "normal.X", "normal.Y",
            "normal.Z",
        ];
    }
    v.into_iter().map(String::from).collect()
}

/// What went wrong reading an EXR, with a hint where the decoder's words are terse.
fn exr_reason(path: &Path, e: exr::error::Error) -> String {
    match e {
        exr::error::Error::Invalid(what) => {
            let size =
                std::fs::metadata(path).map_or(String::new(), |m| format!("{} bytes, ", m.len()));
            format!("{what} ({size}truncated or damaged?)")
        }
        other => other.to_string(),
    }
}

/// Reads and checks the header of the part file `path`.
fn read_header(path: &Path) -> Result<Header, MergeError> {
    use exr::prelude::AttributeValue as V;
    let unreadable = |reason: String| MergeError::Unreadable {
        path: path.to_path_buf(),
        reason,
    };
    let not_part = |reason: String| MergeError::NotAPart {
        path: path.to_path_buf(),
        reason,
    };
    let meta = exr::meta::MetaData::read_from_file(path, true)
        .map_err(|e| unreadable(exr_reason(path, e)))?;
    let [h] = &meta.headers[..] else {
        return Err(not_part(format!(
            "it has {} layers; a part file has one",
            meta.headers.len()
        )));
    };
    let other = &h.own_attributes.other;
    let get = |name: &str| other.get(&exr::prelude::Text::from(name));
    let text = |name: &str| -> Result<String, MergeError> {
        match get(name) {
            Some(V::Text(t)) => Ok(t.to_string()),
            Some(_) => Err(not_part(format!("its {name} attribute is not text"))),
            None => Err(not_part(format!("its header has no {name} attribute"))),
        }
    };
    let seconds = |name: &str| -> Result<Duration, MergeError> {
        match get(name) {
            Some(V::F64(s)) if s.is_finite() && *s >= 0.0 => Ok(Duration::from_secs_f64(*s)),
            _ => Err(not_part(format!(
                "its {name} attribute is not a number of seconds"
            ))),
        }
    };
    let Some(V::Text(part_text)) = get(attr::PART) else {
        let why = if get(attr::HASH).is_some() {
            "its header has no whitted:part attribute (it is a whole frame, not a part)"
        } else {
            "its header has no whitted:part attribute"
        };
        return Err(not_part(why.into()));
    };
    let format = text(attr::FORMAT)?;
    if format != attr::FORMAT_VALUE {
        return Err(not_part(format!(
            "it is of the format '{format}'; this whitted reads '{}'",
            attr::FORMAT_VALUE
        )));
    }
    let bad = |name: &str, value: &str| {
        not_part(format!("its {name} attribute '{value}' cannot be read"))
    };
    let frame_text = text(attr::HASH)?;
    let frame = FrameId::parse(&frame_text).ok_or_else(|| bad(attr::HASH, &frame_text))?;
    let image = text(attr::IMAGE)?;
    let (w, hgt) = image
        .split_once('x')
        .and_then(|(a, b)| Some((a.parse::<u32>().ok()?, b.parse::<u32>().ok()?)))
        .filter(|&(a, b)| a > 0 && b > 0)
        .ok_or_else(|| bad(attr::IMAGE, &image))?;
    let tile_text = text(attr::TILE_SIZE)?;
    let tile = tile_text
        .parse::<u32>()
        .ok()
        .filter(|&t| t > 0)
        .ok_or_else(|| bad(attr::TILE_SIZE, &tile_text))?;
    let grid = TileGrid::new(w, hgt, tile);
    let part_text = part_text.to_string();
    let kind = PartKind::read_attribute(&part_text)
        .map_err(|e| not_part(format!("its whitted:part: {e}")))?;
    let part = Part::resolve(kind, grid).map_err(|e| not_part(format!("its whitted:part: {e}")))?;
    let pixels = text(attr::PIXELS)?;
    if pixels != part.regions_text() {
        let shown: String = pixels.chars().take(80).collect();
        let more = if shown.len() < pixels.len() {
            "..."
        } else {
            ""
        };
        return Err(not_part(format!(
            "its whitted:pixels '{shown}{more}' are not the pixels of part {kind} of a {w}x{hgt} image with {tile}-pixel tiles"
        )));
    }
    let rays_text = text(attr::RAYS)?;
    let counts = parse_rays(&rays_text).ok_or_else(|| bad(attr::RAYS, &rays_text))?;
    let exposure = match get(attr::EXPOSURE) {
        Some(V::F32(e)) if e.is_finite() => *e,
        _ => {
            return Err(not_part(
                "its whitted:exposure attribute is not a finite number".into(),
            ))
        }
    };
    let times = PartTimes {
        load: seconds(attr::LOAD_SECONDS)?,
        build: seconds(attr::BUILD_SECONDS)?,
        render: seconds(attr::RENDER_SECONDS)?,
    };
    // The windows: the whole image is the display window, the part's bounds the data window.
    let display = &h.shared_attributes.display_window;
    if display.position.0 != 0
        || display.position.1 != 0
        || display.size.0 != w as usize
        || display.size.1 != hgt as usize
    {
        return Err(not_part(format!(
            "its display window is {}x{} at ({}, {}), not the {w}x{hgt} image its header names",
            display.size.0, display.size.1, display.position.0, display.position.1
        )));
    }
    let expected_window = part.bounds().unwrap_or(PixelRect::new(0, 0, 1, 1));
    let pos = h.own_attributes.layer_position;
    let window_ok = pos.0 == expected_window.x0 as i32
        && pos.1 == expected_window.y0 as i32
        && h.layer_size.0 == expected_window.width() as usize
        && h.layer_size.1 == expected_window.height() as usize;
    if !window_ok {
        return Err(not_part(format!(
            "its data window is {}x{} at ({}, {}), not the bounds {expected_window} of part {kind}",
            h.layer_size.0, h.layer_size.1, pos.0, pos.1
        )));
    }
    let mut channels: Vec<String> = h.channels.list.iter().map(|c| c.name.to_string()).collect();
    channels.sort();
    let all_f32 = h
        .channels
        .list
        .iter()
        .all(|c| c.sample_type == exr::meta::attribute::SampleType::F32);
    let aovs = if channels == expected_channels(true) {
        true
    } else if channels == expected_channels(false) {
        false
    } else {
        return Err(not_part(format!(
            "its channels are {}; a part has R, G, B and, with --aovs, Z, normal.XYZ and albedo.RGB",
            channels.join(", ")
        )));
    };
    if !all_f32 {
        return Err(not_part("its channels are not all 32-bit floats".into()));
    }
    let hash_text = text(attr::PIXEL_HASH)?;
    let pixel_hash = (hash_text.len() == 16)
        .then(|| u64::from_str_radix(&hash_text, 16).ok())
        .flatten()
        .ok_or_else(|| bad(attr::PIXEL_HASH, &hash_text))?;
    let header = PartHeader {
        frame,
        settings: text(attr::SETTINGS)?,
        grid,
        kind,
        aovs,
        exposure,
        counts,
        times,
        host: text(attr::HOST)?,
    };
    Ok(Header {
        header,
        part,
        window: expected_window,
        channels,
        pixel_hash,
    })
}

/// The settings that differ between two readable settings texts, as
/// `spp 4 against 16, depth 5 against 3`.
fn settings_differences(a: &str, b: &str) -> String {
    let map = |s: &str| -> BTreeMap<String, String> {
        s.split_whitespace()
            .map(|kv| match kv.split_once('=') {
                Some((k, v)) => (k.to_string(), v.to_string()),
                None => (kv.to_string(), String::new()),
            })
            .collect()
    };
    let (ma, mb) = (map(a), map(b));
    let mut keys: Vec<&String> = ma.keys().chain(mb.keys()).collect();
    keys.sort();
    keys.dedup();
    let none = String::from("(none)");
    let diffs: Vec<String> = keys
        .into_iter()
        .filter(|k| ma.get(*k) != mb.get(*k))
        .map(|k| {
            format!(
                "{k} {} against {}",
                ma.get(k).unwrap_or(&none),
                mb.get(k).unwrap_or(&none)
            )
        })
        .collect();
    if diffs.is_empty() {
        "the settings hashes differ though their texts agree (a part written by another version of whitted?)".into()
    } else {
        diffs.join(", ")
    }
}

/// One bit per pixel of the image: which pixels a part delivers.
struct Coverage {
    width: usize,
    bits: Vec<u64>,
}

impl Coverage {
    fn new(grid: &TileGrid) -> Self {
        let n = grid.width() as usize * grid.height() as usize;
        Self {
            width: grid.width() as usize,
            bits: vec![0; n.div_ceil(64)],
        }
    }

    /// Marks the pixels of `r`; `false` if one of them was marked already (then some may be
    /// marked, which does not matter: the merge stops).
    fn mark(&mut self, r: &PixelRect) -> bool {
        let mut fresh = true;
        for y in r.y0 as usize..r.y1 as usize {
            let (a, b) = (
                y * self.width + r.x0 as usize,
                y * self.width + r.x1 as usize,
            );
            fresh &= self.visit(a, b, true);
        }
        fresh
    }

    /// Whether every pixel of `r` is marked.
    fn full(&mut self, r: &PixelRect) -> bool {
        (r.y0 as usize..r.y1 as usize).all(|y| {
            let (a, b) = (
                y * self.width + r.x0 as usize,
                y * self.width + r.x1 as usize,
            );
            self.visit(a, b, false)
        })
    }

    /// Bits `a..b`: with `set`, sets them and says whether none was set before; without,
    /// says whether all are set.
    fn visit(&mut self, a: usize, b: usize, set: bool) -> bool {
        let mut ok = true;
        let mut i = a;
        while i < b {
            let word = i / 64;
            let lo = i % 64;
            let hi = (b - word * 64).min(64);
            let mask = if hi - lo == 64 {
                !0u64
            } else {
                ((1u64 << (hi - lo)) - 1) << lo
            };
            if set {
                ok &= self.bits[word] & mask == 0;
                self.bits[word] |= mask;
            } else {
                ok &= self.bits[word] & mask == mask;
            }
            i = word * 64 + hi;
        }
        ok
    }
}

/// Reads, checks and assembles the part files `paths` (see the module docs). Nothing is
/// written; on any error no frame results.
pub fn merge(paths: &[PathBuf]) -> Result<Merged, MergeError> {
    let first_path = paths.first().ok_or(MergeError::NoParts)?;
    let headers: Vec<Header> = paths
        .iter()
        .map(|p| read_header(p))
        .collect::<Result<_, _>>()?;
    let reference = &headers[0].header;
    // One scene, one set of settings, one grid, one exposure.
    for (h, path) in headers.iter().zip(paths).skip(1) {
        let x = &h.header;
        if x.frame.scene != reference.frame.scene {
            return Err(MergeError::DifferentScenes {
                a: first_path.clone(),
                b: path.clone(),
                ha: reference.frame.scene,
                hb: x.frame.scene,
            });
        }
        let mut diffs = Vec::new();
        if x.frame.settings != reference.frame.settings || x.settings != reference.settings {
            diffs.push(settings_differences(&reference.settings, &x.settings));
        }
        if x.grid != reference.grid && x.frame.settings == reference.frame.settings {
            diffs.push(format!(
                "grid {}x{}/{} against {}x{}/{}",
                reference.grid.width(),
                reference.grid.height(),
                reference.grid.tile_size(),
                x.grid.width(),
                x.grid.height(),
                x.grid.tile_size()
            ));
        }
        if x.aovs != reference.aovs && x.frame.settings == reference.frame.settings {
            diffs.push(format!(
                "layers {} against {}",
                layers(reference.aovs),
                layers(x.aovs)
            ));
        }
        if x.exposure.to_bits() != reference.exposure.to_bits() {
            diffs.push(format!(
                "exposure {} against {}",
                reference.exposure, x.exposure
            ));
        }
        if !diffs.is_empty() {
            return Err(MergeError::DifferentSettings {
                a: first_path.clone(),
                b: path.clone(),
                differences: diffs.join(", "),
            });
        }
    }
    // One split; each of its parts once.
    let mut split: Option<(usize, u32)> = None;
    let mut seen: BTreeMap<u32, usize> = BTreeMap::new();
    for (i, h) in headers.iter().enumerate() {
        if let PartKind::Split { index, count } = h.header.kind {
            match split {
                Some((j, n)) if n != count => {
                    return Err(MergeError::DifferentSplits {
                        a: paths[j].clone(),
                        ka: headers[j].header.kind,
                        b: paths[i].clone(),
                        kb: h.header.kind,
                    })
                }
                None => split = Some((i, count)),
                _ => {}
            }
            if let Some(&j) = seen.get(&index) {
                return Err(MergeError::Duplicate {
                    part: h.header.kind,
                    a: paths[j].clone(),
                    b: paths[i].clone(),
                });
            }
            seen.insert(index, i);
        }
    }
    // Each pixel from one part, every pixel from some part.
    let grid = reference.grid;
    let mut coverage = Coverage::new(&grid);
    for (i, h) in headers.iter().enumerate() {
        for r in h.part.regions() {
            if !coverage.mark(r) {
                let (j, rect) = headers[..i]
                    .iter()
                    .enumerate()
                    .find_map(|(j, o)| {
                        o.part
                            .regions()
                            .iter()
                            .find_map(|q| q.intersection(r))
                            .map(|x| (j, x))
                    })
                    .unwrap_or((i, *r));
                return Err(MergeError::Overlap {
                    a: paths[j].clone(),
                    b: paths[i].clone(),
                    rect,
                });
            }
        }
    }
    let missing_tiles: Vec<u32> = (0..grid.count())
        .filter(|&t| !coverage.full(&grid.tile(t)))
        .map(|t| t as u32)
        .collect();
    if !missing_tiles.is_empty() {
        let given = given_text(paths, &headers);
        if let Some((_, count)) = split {
            let missing: Vec<u32> = (0..count)
                .filter(|k| !seen.contains_key(k))
                .filter(|&k| missing_tiles.iter().any(|&t| t % count == k))
                .collect();
            if !missing.is_empty() {
                return Err(MergeError::MissingParts {
                    missing,
                    count,
                    given,
                });
            }
        }
        let covered: u64 = headers.iter().map(|h| h.part.pixels()).sum();
        return Err(MergeError::MissingPixels {
            pixels: grid.image().area() - covered,
            tiles: missing_tiles,
            tile: grid.tile_size(),
            given,
        });
    }
    // The pixels.
    let mut film = Film::new(grid.width(), grid.height());
    let npix = film.rgb.len();
    if reference.aovs {
        film.aovs = Some(Aovs {
            depth: vec![0.0; npix],
            normal: vec![Vec3::ZERO; npix],
            albedo: vec![Vec3::ZERO; npix],
        });
    }
    let mut counts = RayCounts::default();
    let mut times = PartTimes::default();
    let mut longest_render = Duration::ZERO;
    let mut parts = Vec::with_capacity(headers.len());
    for (h, path) in headers.into_iter().zip(paths) {
        if !h.part.is_empty() {
            copy_pixels(path, &h, &mut film)?;
        }
        counts.add(&h.header.counts);
        times.add(&h.header.times);
        longest_render = longest_render.max(h.header.times.render);
        parts.push(MergedPart {
            path: path.clone(),
            header: h.header,
            part: h.part,
        });
    }
    let first = &parts[0].header;
    Ok(Merged {
        film,
        frame: first.frame,
        exposure: first.exposure,
        settings: first.settings.clone(),
        grid,
        counts,
        times,
        longest_render,
        parts,
    })
}

fn layers(aovs: bool) -> &'static str {
    if aovs {
        "rgb+aovs"
    } else {
        "rgb"
    }
}

/// `part 0/3 (a.exr), crop 0,0,8,8 (b.exr)`, the first eight.
fn given_text(paths: &[PathBuf], headers: &[Header]) -> String {
    let mut v: Vec<String> = paths
        .iter()
        .zip(headers)
        .take(8)
        .map(|(p, h)| match h.header.kind {
            k @ PartKind::Split { .. } => format!("part {k} ('{}')", p.display()),
            k => format!("{k} ('{}')", p.display()),
        })
        .collect();
    if paths.len() > 8 {
        v.push(format!("and {} more", paths.len() - 8));
    }
    v.join(", ")
}

/// Reads the pixels of the part file `path` (header `h`) and copies the part's pixels to
/// their places in `film`.
fn copy_pixels(path: &Path, h: &Header, film: &mut Film) -> Result<(), MergeError> {
    use exr::prelude::*;
    let unreadable = |reason: String| MergeError::Unreadable {
        path: path.to_path_buf(),
        reason,
    };
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .all_layers()
        .all_attributes()
        .pedantic()
        .from_file(path)
        .map_err(|e| unreadable(exr_reason(path, e)))?;
    let [layer] = &image.layer_data[..] else {
        return Err(unreadable("its layers changed while it was read".into()));
    };
    let w = h.window;
    let (ww, n) = (w.width() as usize, w.area() as usize);
    let mut by_name: BTreeMap<String, &[f32]> = BTreeMap::new();
    for c in &layer.channel_data.list {
        match &c.sample_data {
            FlatSamples::F32(v) if v.len() == n => {
                by_name.insert(c.name.to_string(), v.as_slice());
            }
            _ => {
                return Err(unreadable(format!(
                    "its channel {} is not {n} 32-bit floats",
                    c.name
                )))
            }
        }
    }
    if by_name.keys().cloned().collect::<Vec<_>>() != h.channels {
        return Err(unreadable("its channels changed while it was read".into()));
    }
    let hash = super::part::pixel_hash(by_name.iter().map(|(n, v)| (n.as_str(), *v)));
    if hash != h.pixel_hash {
        return Err(unreadable(format!(
            "its pixels are damaged: their checksum is {hash:016x}, its header says {:016x}",
            h.pixel_hash
        )));
    }
    let ch = |name: &str| by_name[name];
    let (r, g, b) = (ch("R"), ch("G"), ch("B"));
    let width = film.width as usize;
    for region in h.part.regions() {
        for y in region.y0..region.y1 {
            for x in region.x0..region.x1 {
                let src = (y - w.y0) as usize * ww + (x - w.x0) as usize;
                let dst = y as usize * width + x as usize;
                film.rgb[dst] = Vec3::new(r[src], g[src], b[src]);
                if let Some(a) = film.aovs.as_mut() {
                    a.depth[dst] = ch("Z")[src];
                    a.normal[dst] = Vec3::new(
                        ch("normal.X")[src],
                        ch("normal.Y")[src],
                        ch("normal.Z")[src],
                    );
                    a.albedo[dst] = Vec3::new(
                        ch("albedo.R")[src],
                        ch("albedo.G")[src],
                        ch("albedo.B")[src],
                    );
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests;
