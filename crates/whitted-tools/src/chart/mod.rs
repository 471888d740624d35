//! The tools' charts as data: a [`Figure`] is a title over one or more [`Panel`]s, each two
//! [`Axis`]es, layers of lines, points, bars and labelled reference lines, and a legend beside
//! or below it; [`Figure::svg`] draws it as one standalone SVG element (see `render`), and
//! [`Figure::write`] writes that file atomically.
//!
//! Every data mark (a point's circle, a bar's rectangle) has `class="mark"` and carries its
//! series, its data values, the caller's key and a hover text as `data-series`, `data-x`,
//! `data-y`, `data-key` and a `<title>`, so that a page inlining the chart can script it; the
//! SVG has no `id`, no `<style>` and no `<defs>`, so that a page can inline many.

mod format;
mod labels;
mod render;
mod svg;
pub mod ticks;

pub use self::format::{count, number, significant, text_width};
pub use self::labels::Rect;
pub use self::svg::escape;
pub use crate::palette::Rgb;
use std::io;
use std::path::Path;

/// A chart: a title, notes under it, and panels stacked top to bottom.
#[derive(Clone, Debug, Default)]
pub struct Figure {
    /// Width in pixels.
    pub width: f64,
    /// The title (wrapped to the width).
    pub title: String,
    /// Lines of smaller text under the title (each wrapped to the width).
    pub notes: Vec<String>,
    /// The panels, top to bottom.
    pub panels: Vec<Panel>,
}

/// One plot area with its axes, its layers and its legend.
#[derive(Clone, Debug, Default)]
pub struct Panel {
    /// The panel's own title, above it, if any.
    pub title: Option<String>,
    /// The horizontal axis.
    pub x: Axis,
    /// The vertical axis.
    pub y: Axis,
    /// Height of the plot area, pixels.
    pub height: f64,
    /// What is drawn, in order (later layers on top).
    pub layers: Vec<Layer>,
    /// The legend's entries.
    pub legend: Vec<LegendEntry>,
    /// Whether the legend goes below the plot (else right of it).
    pub legend_below: bool,
}

/// An axis: its title (with units), its scale and range, how its ticks are labelled.
#[derive(Clone, Debug)]
pub struct Axis {
    /// The title, with units.
    pub title: String,
    /// Linear, logarithmic or categories.
    pub scale: Scale,
    /// The range shown, in data units (for categories: ignored).
    pub range: (f64, f64),
    /// How tick values are written.
    pub format: Format,
}

impl Default for Axis {
    fn default() -> Axis {
        Axis {
            title: String::new(),
            scale: Scale::Linear,
            range: (0.0, 1.0),
            format: Format::Number,
        }
    }
}

impl Axis {
    /// A linear axis.
    pub fn linear(title: impl Into<String>, range: (f64, f64)) -> Axis {
        Axis {
            title: title.into(),
            scale: Scale::Linear,
            range,
            format: Format::Number,
        }
    }

    /// A logarithmic axis (the range must be above zero).
    pub fn log(title: impl Into<String>, range: (f64, f64)) -> Axis {
        Axis {
            scale: Scale::Log,
            ..Axis::linear(title, range)
        }
    }

    /// An axis of named categories at 0, 1, 2...
    pub fn categories(title: impl Into<String>, names: Vec<String>) -> Axis {
        let n = names.len().max(1) as f64;
        Axis {
            scale: Scale::Categories(names),
            ..Axis::linear(title, (-0.5, n - 0.5))
        }
    }

    /// The same axis with its ticks written as triangle counts (`20k`, `1.6M`).
    pub fn counts(self) -> Axis {
        Axis {
            format: Format::Count,
            ..self
        }
    }
}

/// How an axis maps data to position.
#[derive(Clone, Debug, PartialEq)]
pub enum Scale {
    /// Evenly.
    Linear,
    /// By the logarithm (ticks at 1, 2, 5 per decade).
    Log,
    /// Named places at 0, 1, 2... (for bars).
    Categories(Vec<String>),
}

/// How tick values are written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// [`number`]: `0.002`, `20`, `1e5`.
    Number,
    /// [`count`]: `20k`, `1.6M`.
    Count,
}

/// Something drawn in a panel.
#[derive(Clone, Debug)]
pub enum Layer {
    /// A line through points.
    Line(Line),
    /// Data points.
    Points(Points),
    /// Data bars.
    Bars(Bars),
    /// A labelled horizontal or vertical reference line across the plot.
    Rule(Rule),
}

/// A line through points in data units (clipped to the plot; drawn as one path).
#[derive(Clone, Debug)]
pub struct Line {
    /// The points, in order.
    pub points: Vec<(f64, f64)>,
    /// The colour.
    pub colour: Rgb,
    /// Width, pixels.
    pub width: f64,
    /// Whether it is dashed.
    pub dashed: bool,
}

/// A series of data points.
#[derive(Clone, Debug)]
pub struct Points {
    /// The series' name (`data-series`).
    pub series: String,
    /// The colour.
    pub colour: Rgb,
    /// The points.
    pub points: Vec<Point>,
}

/// One data point.
#[derive(Clone, Debug)]
pub struct Point {
    /// The data values (`data-x`, `data-y`); values a log axis cannot show are drawn at its
    /// edge.
    pub x: f64,
    /// See [`Point::x`].
    pub y: f64,
    /// The caller's key (`data-key`).
    pub key: Option<String>,
    /// What a hover shows.
    pub hover: String,
    /// A label drawn beside the point (placed clear of other points and labels).
    pub label: Option<String>,
    /// Radius, pixels.
    pub radius: f64,
}

/// A series of bars, one slot of each category's group.
#[derive(Clone, Debug)]
pub struct Bars {
    /// The series' name (`data-series`).
    pub series: String,
    /// The colour.
    pub colour: Rgb,
    /// This series' place in each group.
    pub slot: usize,
    /// How many series share each group.
    pub slots: usize,
    /// The bars.
    pub bars: Vec<Bar>,
}

/// One bar: its category (`data-x`), its value (`data-y`), key and hover text.
#[derive(Clone, Debug)]
pub struct Bar {
    /// The category's index.
    pub category: usize,
    /// The value.
    pub value: f64,
    /// The caller's key (`data-key`).
    pub key: Option<String>,
    /// What a hover shows.
    pub hover: String,
}

/// A reference line across the plot with its label: a horizontal one labelled at its right
/// end (above or below it), a vertical one at its top (right of it, or left near the edge).
#[derive(Clone, Debug)]
pub struct Rule {
    /// Where it crosses its axis.
    pub at: RuleAt,
    /// The label.
    pub label: String,
    /// The colour of line and label.
    pub colour: Rgb,
    /// For a horizontal rule: label below the line (else above). For a vertical one: the
    /// label's row from the top (so that neighbours' labels do not collide).
    pub below: bool,
    /// See [`Rule::below`].
    pub row: usize,
}

/// Where a [`Rule`] crosses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RuleAt {
    /// A vertical line at this x.
    X(f64),
    /// A horizontal line at this y.
    Y(f64),
}

/// A legend entry: a symbol in the series' colour and a text.
#[derive(Clone, Debug)]
pub struct LegendEntry {
    /// The text.
    pub text: String,
    /// The colour.
    pub colour: Rgb,
    /// The symbol.
    pub symbol: Symbol,
}

/// A legend entry's symbol.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Symbol {
    /// A filled square (bars).
    Swatch,
    /// A line with a dot (a series of points joined).
    LineDot,
    /// A line.
    Line,
    /// A dashed line.
    Dashed,
    /// A dot.
    Dot,
}

impl Figure {
    /// The figure as one standalone `<svg>` element.
    pub fn svg(&self) -> String {
        render::svg(self)
    }

    /// Writes [`Figure::svg`] to `path` through a temporary file beside it, renamed over it,
    /// so that a failed write leaves the old file (or none), never a partial one.
    pub fn write(&self, path: &Path) -> io::Result<()> {
        whitted::film::write_file_atomically(path, self.svg().as_bytes())
            .map_err(|e| io::Error::other(e.to_string()))
    }
}
