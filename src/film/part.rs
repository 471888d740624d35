//! Parts of a frame: the tile grid the renderer cuts an image into, the parts of that grid a
//! process can render on its own (`K/N` splits and crop rectangles), and what a part file's
//! EXR header says about its part.
//!
//! A part is made of whole tiles of the render's grid: tile `t` is traced exactly as in a
//! whole-frame render (the sample jitter depends only on the seed, the pixel and the sample
//! index, and a tile's sums only on its own pixels), so every pixel of a part equals the
//! whole frame's, bit for bit, and parts put together give the whole frame.
//!
//! - `K/N` ([`PartKind::Split`]): every `N`-th tile of the grid, starting with tile `K`
//!   (tiles `t` with `t mod N = K`, in row-major order), so that each part gets tiles from all
//!   over the image and the parts take about equally long however the cost is spread over it
//!   (with an object in the middle of the frame and background at the edges, runs of
//!   consecutive tiles were measured to take up to twice the mean at 4 parts: see
//!   docs/distributed.md). Their numbers differ by at most one. A part file's data window is
//!   the bounding box of its tiles (for `N > 1` usually the whole image), the other parts'
//!   tiles in it zero, which compresses to almost nothing. With more parts than tiles some
//!   parts are empty: an empty part is a valid part file that delivers no pixel.
//! - a crop ([`PartKind::Crop`]): the pixels of one rectangle. The tiles it touches are
//!   traced whole (so that its pixels are the whole frame's) and only the rectangle's pixels
//!   are delivered; its ray counts are those of the whole tiles.
//!
//! Its unit tests are in `part/tests.rs`.

use std::fmt;
use std::time::Duration;

/// A rectangle of pixels, half-open: columns `x0..x1`, rows `y0..y1` (`x1` and `y1` are not
/// in it). Written and parsed as `x0,y0,x1,y1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PixelRect {
    /// First column.
    pub x0: u32,
    /// First row.
    pub y0: u32,
    /// One past the last column.
    pub x1: u32,
    /// One past the last row.
    pub y1: u32,
}

impl PixelRect {
    /// The rectangle `x0..x1 × y0..y1`.
    pub const fn new(x0: u32, y0: u32, x1: u32, y1: u32) -> Self {
        Self { x0, y0, x1, y1 }
    }

    /// Columns in it (0 when empty).
    pub fn width(&self) -> u32 {
        self.x1.saturating_sub(self.x0)
    }

    /// Rows in it (0 when empty).
    pub fn height(&self) -> u32 {
        self.y1.saturating_sub(self.y0)
    }

    /// Pixels in it.
    pub fn area(&self) -> u64 {
        self.width() as u64 * self.height() as u64
    }

    /// Whether it holds no pixel.
    pub fn is_empty(&self) -> bool {
        self.area() == 0
    }

    /// The pixels in both, if any.
    pub fn intersection(&self, o: &PixelRect) -> Option<PixelRect> {
        let r = PixelRect::new(
            self.x0.max(o.x0),
            self.y0.max(o.y0),
            self.x1.min(o.x1),
            self.y1.min(o.y1),
        );
        (!r.is_empty()).then_some(r)
    }

    /// The smallest rectangle holding every non-empty one of `rects`, if any.
    pub fn bounds<'a>(rects: impl IntoIterator<Item = &'a PixelRect>) -> Option<PixelRect> {
        rects
            .into_iter()
            .filter(|r| !r.is_empty())
            .fold(None, |acc: Option<PixelRect>, r| {
                Some(match acc {
                    None => *r,
                    Some(a) => PixelRect::new(
                        a.x0.min(r.x0),
                        a.y0.min(r.y0),
                        a.x1.max(r.x1),
                        a.y1.max(r.y1),
                    ),
                })
            })
    }

    /// Parses `x0,y0,x1,y1` (four whole numbers); says what is expected otherwise.
    pub fn parse(s: &str) -> Result<PixelRect, PartError> {
        let syntax = || {
            PartError::Syntax {
            given: s.to_string(),
            expected: "x0,y0,x1,y1: four whole numbers, the first column and row and one past the last, as in 0,0,64,32",
        }
        };
        let v: Vec<u32> = s
            .split(',')
            .map(|t| t.trim().parse::<u32>())
            .collect::<Result<_, _>>()
            .map_err(|_| syntax())?;
        match v[..] {
            [x0, y0, x1, y1] => Ok(PixelRect::new(x0, y0, x1, y1)),
            _ => Err(syntax()),
        }
    }
}

impl fmt::Display for PixelRect {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{},{},{},{}", self.x0, self.y0, self.x1, self.y1)
    }
}

/// Errors of naming a part: its syntax, or a part the image does not have.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum PartError {
    /// Not of the expected form.
    #[error("cannot read '{given}': expected {expected}")]
    Syntax {
        /// What was given.
        given: String,
        /// The form expected.
        expected: &'static str,
    },
    /// `K/0`.
    #[error("part {index}/0 names no part: the number of parts must be at least 1")]
    NoParts {
        /// The index given.
        index: u32,
    },
    /// `K/N` with `K >= N`.
    #[error("part {index}/{count} does not exist: the {count} parts are numbered 0 to {last}", last = count - 1)]
    OutOfRange {
        /// The index given.
        index: u32,
        /// The number of parts.
        count: u32,
    },
    /// A crop without pixels.
    #[error("crop {0} is empty: it needs x0 < x1 and y0 < y1 (x1 and y1 are one past the last column and row)")]
    EmptyCrop(PixelRect),
    /// A crop reaching past the image.
    #[error("crop {rect} reaches outside the {width}x{height} image: x1 can be at most {width} and y1 at most {height}")]
    CropOutside {
        /// The crop given.
        rect: PixelRect,
        /// Image width.
        width: u32,
        /// Image height.
        height: u32,
    },
}

/// Which part of the frame a part is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PartKind {
    /// Run `index` of the tile grid cut into `count` runs (`K/N`, 0-based).
    Split {
        /// `K`.
        index: u32,
        /// `N`.
        count: u32,
    },
    /// The pixels of a rectangle.
    Crop(PixelRect),
}

impl PartKind {
    /// Parses `K/N` (two whole numbers) and checks that part `K` of `N` exists.
    pub fn parse_split(s: &str) -> Result<PartKind, PartError> {
        let syntax = || PartError::Syntax {
            given: s.to_string(),
            expected: "K/N: part K (0-based) of N parts, as in 0/4",
        };
        let (k, n) = s.split_once('/').ok_or_else(syntax)?;
        let k: u32 = k.trim().parse().map_err(|_| syntax())?;
        let n: u32 = n.trim().parse().map_err(|_| syntax())?;
        let kind = PartKind::Split { index: k, count: n };
        kind.check_split()?;
        Ok(kind)
    }

    /// Refuses `K/0` and `K/N` with `K >= N` (a crop passes).
    pub fn check_split(&self) -> Result<(), PartError> {
        match *self {
            PartKind::Split { index, count: 0 } => Err(PartError::NoParts { index }),
            PartKind::Split { index, count } if index >= count => {
                Err(PartError::OutOfRange { index, count })
            }
            _ => Ok(()),
        }
    }

    /// The text of the `whitted:part` attribute: `K/N` or `crop x0,y0,x1,y1`.
    pub(super) fn attribute(self) -> String {
        self.to_string()
    }

    /// Reads what [`Self::attribute`] writes.
    pub(super) fn read_attribute(s: &str) -> Result<PartKind, PartError> {
        match s.strip_prefix("crop ") {
            Some(rect) => Ok(PartKind::Crop(PixelRect::parse(rect)?)),
            None => PartKind::parse_split(s),
        }
    }
}

impl fmt::Display for PartKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PartKind::Split { index, count } => write!(f, "{index}/{count}"),
            PartKind::Crop(r) => write!(f, "crop {r}"),
        }
    }
}

/// The render's tile grid: the image cut into square tiles of `tile` pixels (smaller at the
/// right and bottom edges), numbered row by row from the top-left.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct TileGrid {
    width: u32,
    height: u32,
    tile: u32,
}

impl TileGrid {
    /// The grid of a `width × height` image with tiles of `tile` pixels (at least 1).
    pub fn new(width: u32, height: u32, tile: u32) -> Self {
        Self {
            width,
            height,
            tile: tile.max(1),
        }
    }

    /// Image width.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Image height.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Tile edge in pixels.
    pub fn tile_size(&self) -> u32 {
        self.tile
    }

    /// Tiles per row.
    pub fn columns(&self) -> u32 {
        self.width.div_ceil(self.tile)
    }

    /// Rows of tiles.
    pub fn rows(&self) -> u32 {
        self.height.div_ceil(self.tile)
    }

    /// Tiles in all.
    pub fn count(&self) -> usize {
        self.columns() as usize * self.rows() as usize
    }

    /// The whole image.
    pub fn image(&self) -> PixelRect {
        PixelRect::new(0, 0, self.width, self.height)
    }

    /// The pixels of tile `i`.
    pub fn tile(&self, i: usize) -> PixelRect {
        let c = self.columns() as usize;
        let (col, row) = ((i % c) as u32, (i / c) as u32);
        let (x0, y0) = (col * self.tile, row * self.tile);
        PixelRect::new(
            x0,
            y0,
            (x0 + self.tile).min(self.width),
            (y0 + self.tile).min(self.height),
        )
    }

    /// The tiles of part `index` of `count` (see the module docs): `index`,
    /// `index + count`, ...; none when there are more parts than tiles and this one has none.
    pub fn split(&self, index: u32, count: u32) -> Vec<usize> {
        (index as usize..self.count())
            .step_by(count.max(1) as usize)
            .collect()
    }

    /// The tiles that hold a pixel of `rect`, row by row.
    pub fn touching(&self, rect: PixelRect) -> Vec<usize> {
        let Some(r) = rect.intersection(&self.image()) else {
            return Vec::new();
        };
        let c = self.columns() as usize;
        let (c0, c1) = (r.x0 / self.tile, (r.x1 - 1) / self.tile);
        let (r0, r1) = (r.y0 / self.tile, (r.y1 - 1) / self.tile);
        (r0..=r1)
            .flat_map(|row| (c0..=c1).map(move |col| row as usize * c + col as usize))
            .collect()
    }

    /// The pixels of the tiles `tiles` (sorted, distinct), as few rectangles: tiles next to
    /// each other in a row are joined, then rectangles of the same columns in consecutive
    /// tile rows (so all tiles give one rectangle, and every other tile of an even row
    /// length gives columns of the image).
    pub fn regions(&self, tiles: &[usize]) -> Vec<PixelRect> {
        let c = self.columns() as usize;
        if c == 0 {
            return Vec::new();
        }
        // Runs within rows.
        let mut runs: Vec<PixelRect> = Vec::new();
        let mut i = 0;
        while i < tiles.len() {
            let (row, first) = (tiles[i] / c, tiles[i]);
            let mut last = first;
            while i + 1 < tiles.len() && tiles[i + 1] == last + 1 && tiles[i + 1] / c == row {
                i += 1;
                last = tiles[i];
            }
            let (a, b) = (self.tile(first), self.tile(last));
            runs.push(PixelRect::new(a.x0, a.y0, b.x1, a.y1));
            i += 1;
        }
        // A run of the same columns as a rectangle ending just above it extends it.
        let mut out: Vec<PixelRect> = Vec::with_capacity(runs.len());
        let mut open: std::collections::HashMap<(u32, u32), usize> = Default::default();
        for r in runs {
            match open.get(&(r.x0, r.x1)).copied() {
                Some(j) if out[j].y1 == r.y0 => out[j].y1 = r.y1,
                _ => {
                    open.insert((r.x0, r.x1), out.len());
                    out.push(r);
                }
            }
        }
        out.sort_by_key(|r| (r.y0, r.x0));
        out
    }
}

/// A part resolved against the tile grid: the tiles it traces and the pixels it delivers.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Part {
    kind: PartKind,
    grid: TileGrid,
    tiles: Vec<usize>,
    regions: Vec<PixelRect>,
}

impl Part {
    /// The part `kind` of the image `grid` cuts into tiles. Refuses `K/0`, `K/N` with
    /// `K >= N`, and crops that are empty or reach outside the image.
    pub fn resolve(kind: PartKind, grid: TileGrid) -> Result<Part, PartError> {
        kind.check_split()?;
        let (tiles, regions) = match kind {
            PartKind::Split { index, count } => {
                let tiles = grid.split(index, count);
                let regions = grid.regions(&tiles);
                (tiles, regions)
            }
            PartKind::Crop(r) => {
                if r.is_empty() {
                    return Err(PartError::EmptyCrop(r));
                }
                if r.x1 > grid.width || r.y1 > grid.height {
                    return Err(PartError::CropOutside {
                        rect: r,
                        width: grid.width,
                        height: grid.height,
                    });
                }
                (grid.touching(r), vec![r])
            }
        };
        Ok(Part {
            kind,
            grid,
            tiles,
            regions,
        })
    }

    /// The whole image as one part (`0/1`).
    pub fn whole(grid: TileGrid) -> Part {
        Part::resolve(PartKind::Split { index: 0, count: 1 }, grid).expect("0/1 exists")
    }

    /// Which part it is.
    pub fn kind(&self) -> PartKind {
        self.kind
    }

    /// The grid it is a part of.
    pub fn grid(&self) -> TileGrid {
        self.grid
    }

    /// The tiles it traces, in grid order.
    pub fn tiles(&self) -> &[usize] {
        &self.tiles
    }

    /// The pixels it delivers, as disjoint rectangles.
    pub fn regions(&self) -> &[PixelRect] {
        &self.regions
    }

    /// The smallest rectangle holding its pixels (`None` for an empty part).
    pub fn bounds(&self) -> Option<PixelRect> {
        PixelRect::bounds(&self.regions)
    }

    /// Pixels it delivers.
    pub fn pixels(&self) -> u64 {
        self.regions.iter().map(PixelRect::area).sum()
    }

    /// Whether it delivers no pixel (a run of a split with more parts than tiles).
    pub fn is_empty(&self) -> bool {
        self.pixels() == 0
    }

    /// Whether pixel `(x, y)` is one it delivers (in constant time: from its tile's number
    /// for a split, not by searching the rectangles).
    pub fn contains(&self, x: u32, y: u32) -> bool {
        if x >= self.grid.width || y >= self.grid.height {
            return false;
        }
        match self.kind {
            PartKind::Split { index, count } => {
                let t = (y / self.grid.tile) as usize * self.grid.columns() as usize
                    + (x / self.grid.tile) as usize;
                t % count as usize == index as usize
            }
            PartKind::Crop(r) => x >= r.x0 && x < r.x1 && y >= r.y0 && y < r.y1,
        }
    }

    /// Its pixels as the `whitted:pixels` attribute writes them: the rectangles separated by
    /// spaces, or `none`.
    pub fn regions_text(&self) -> String {
        if self.regions.is_empty() {
            return "none".into();
        }
        let v: Vec<String> = self.regions.iter().map(PixelRect::to_string).collect();
        v.join(" ")
    }

    /// The tiles it traces, for messages: `every 3rd tile from tile 1 (12 of 35)`, `all 35
    /// tiles`, `no tile of 16`, `12 tiles of 1200`.
    pub fn tiles_text(&self) -> String {
        let total = self.grid.count();
        let n = self.tiles.len();
        match self.kind {
            _ if n == 0 => format!("no tile of {total}"),
            _ if n == total => format!("all {total} tiles"),
            PartKind::Split { index, count } => format!(
                "every {} tile from tile {index} ({n} of {total})",
                ordinal(count)
            ),
            PartKind::Crop(_) => format!("{n} tiles of {total}"),
        }
    }
}

/// `2nd`, `3rd`, `11th`, `21st`.
fn ordinal(n: u32) -> String {
    let suffix = match (n % 10, n % 100) {
        (_, 11..=13) => "th",
        (1, _) => "st",
        (2, _) => "nd",
        (3, _) => "rd",
        _ => "th",
    };
    format!("{n}{suffix}")
}

/// The identity of a frame: a hash of its scene (geometry, materials, lights, camera) and
/// one of every setting that changes its pixels. Written `scene=<16 hex> settings=<16 hex>`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FrameId {
    /// The scene's hash.
    pub scene: u64,
    /// The settings' hash.
    pub settings: u64,
}

impl fmt::Display for FrameId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "scene={:016x} settings={:016x}",
            self.scene, self.settings
        )
    }
}

impl FrameId {
    /// Parses what `Display` writes.
    pub fn parse(s: &str) -> Option<FrameId> {
        let (a, b) = s.split_once(' ')?;
        let hex = |t: &str, key: &str| {
            let v = t.strip_prefix(key)?;
            (v.len() == 16)
                .then(|| u64::from_str_radix(v, 16).ok())
                .flatten()
        };
        Some(FrameId {
            scene: hex(a, "scene=")?,
            settings: hex(b, "settings=")?,
        })
    }
}

/// How long a part's process spent before and in its render.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PartTimes {
    /// Loading the scene file and its meshes.
    pub load: Duration,
    /// Building the acceleration structure.
    pub build: Duration,
    /// Rendering the part's tiles.
    pub render: Duration,
}

impl PartTimes {
    /// Adds another part's times.
    pub fn add(&mut self, o: &PartTimes) {
        self.load += o.load;
        self.build += o.build;
        self.render += o.render;
    }
}

/// What a part file's header carries besides its pixels: what a merge must check (the
/// frame's identity, the settings, the grid, which part) and what it adds up (rays, times).
#[derive(Clone, Debug, PartialEq)]
pub struct PartHeader {
    /// The scene's and the settings' hashes.
    pub frame: FrameId,
    /// The settings the hash covers, readable (`key=value` separated by spaces), for saying
    /// which ones differ.
    pub settings: String,
    /// The whole image's size and tile grid.
    pub grid: TileGrid,
    /// Which part.
    pub kind: PartKind,
    /// Whether the depth, normal and albedo layers are in it.
    pub aovs: bool,
    /// The exposure for 8-bit output, in stops.
    pub exposure: f32,
    /// The rays it traced.
    pub counts: crate::integrator::RayCounts,
    /// How long it took.
    pub times: PartTimes,
    /// The machine that rendered it.
    pub host: String,
}

/// Names of the header attributes of part files and frames.
pub(super) mod attr {
    /// The part file format: [`FORMAT_VALUE`].
    pub const FORMAT: &str = "whitted:format";
    /// The value of [`FORMAT`] this version writes and reads.
    pub const FORMAT_VALUE: &str = "whitted part 1";
    /// The frame's identity ([`super::FrameId`]); also in every whole frame's EXR.
    pub const HASH: &str = "whitted:hash";
    /// The settings, readable.
    pub const SETTINGS: &str = "whitted:settings";
    /// `WxH` of the whole image.
    pub const IMAGE: &str = "whitted:image";
    /// Tile edge of the grid.
    pub const TILE_SIZE: &str = "whitted:tileSize";
    /// `K/N` or `crop x0,y0,x1,y1`.
    pub const PART: &str = "whitted:part";
    /// The pixels delivered: rectangles `x0,y0,x1,y1` separated by spaces, or `none`.
    pub const PIXELS: &str = "whitted:pixels";
    /// The tiles traced, as a count.
    pub const TILES: &str = "whitted:tiles";
    /// Exposure in stops (float).
    pub const EXPOSURE: &str = "whitted:exposure";
    /// Ray counts, `kind=count` separated by commas.
    pub const RAYS: &str = "whitted:rays";
    /// Seconds loading the scene (double).
    pub const LOAD_SECONDS: &str = "whitted:loadSeconds";
    /// Seconds building the acceleration structure (double).
    pub const BUILD_SECONDS: &str = "whitted:buildSeconds";
    /// Seconds rendering (double).
    pub const RENDER_SECONDS: &str = "whitted:renderSeconds";
    /// The host name of the machine that rendered it.
    pub const HOST: &str = "whitted:host";
    /// A checksum of the pixels written: [`super::pixel_hash`] as 16 hex digits.
    pub const PIXEL_HASH: &str = "whitted:pixelHash";
}

/// The checksum of a part file's pixels: FNV-1a over each channel, in the order given (the
/// EXR's, sorted by name), of its name and the bit patterns of its samples, row by row over
/// the data window. A merge recomputes it from what it read, so a file damaged in a way the
/// EXR decoder does not notice (EXR has no checksum of its own) is refused too.
pub fn pixel_hash<'a>(channels: impl IntoIterator<Item = (&'a str, &'a [f32])>) -> u64 {
    let mut h = super::fnv::Fnv::new("whitted pixels 1");
    let mut buf = Vec::new();
    for (name, samples) in channels {
        h.text(name);
        h.len(samples.len());
        for chunk in samples.chunks(1 << 16) {
            buf.clear();
            for v in chunk {
                buf.extend_from_slice(&v.to_bits().to_le_bytes());
            }
            h.bytes(&buf);
        }
    }
    h.0
}

/// Ray counts as the `whitted:rays` attribute writes them.
pub(super) fn rays_text(c: &crate::integrator::RayCounts) -> String {
    let shadow: Vec<String> = c.shadow.iter().map(u64::to_string).collect();
    format!(
        "camera={},culled={},shadow={},area_shadow={},reflection={},refraction={},total_internal_reflections={},cut_off={},nonfinite={}",
        c.camera,
        c.camera_culled,
        if shadow.is_empty() { "none".into() } else { shadow.join("+") },
        c.area_shadow,
        c.reflection,
        c.refraction,
        c.total_internal_reflections,
        c.cut_off,
        c.nonfinite
    )
}

/// Reads what [`rays_text`] writes.
pub(super) fn parse_rays(s: &str) -> Option<crate::integrator::RayCounts> {
    let mut c = crate::integrator::RayCounts::default();
    let mut seen = 0;
    for field in s.split(',') {
        let (k, v) = field.split_once('=')?;
        let n = || v.parse::<u64>().ok();
        match k {
            "camera" => c.camera = n()?,
            "culled" => c.camera_culled = n()?,
            "shadow" if v == "none" => c.shadow = Vec::new(),
            "shadow" => {
                c.shadow = v
                    .split('+')
                    .map(|t| t.parse::<u64>().ok())
                    .collect::<Option<_>>()?
            }
            "area_shadow" => c.area_shadow = n()?,
            "reflection" => c.reflection = n()?,
            "refraction" => c.refraction = n()?,
            "total_internal_reflections" => c.total_internal_reflections = n()?,
            "cut_off" => c.cut_off = n()?,
            "nonfinite" => c.nonfinite = n()?,
            _ => return None,
        }
        seen += 1;
    }
    (seen == 9).then_some(c)
}

#[cfg(test)]
mod tests;
