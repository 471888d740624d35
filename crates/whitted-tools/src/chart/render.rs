//! Drawing a [`Figure`]: the layout (title, panels, the margins their tick labels need, the
//! legend right of or below each plot), the mapping of data to pixels, grid and ticks
//! (thinned until their labels do not touch), the layers clipped to the plot, then the
//! point labels placed clear of everything else.

use super::format::{count, number, text_width};
use super::labels::{self, Rect, Wanted};
use super::svg::{Anchor, MarkData, Stroke, Svg, TextStyle};
use super::ticks;
use super::{Axis, Figure, Format, Layer, LegendEntry, Panel, RuleAt, Scale, Symbol};
use crate::palette::Rgb;

/// Space around the figure, pixels.
const MARGIN: f64 = 16.0;
/// Font sizes, pixels: the figure's title, notes under it, a panel's title, tick labels, axis
/// titles, legends, point labels and reference lines' labels.
const TITLE: f64 = 17.0;
/// See [`TITLE`].
const NOTE: f64 = 13.0;
/// See [`TITLE`].
const PANEL_TITLE: f64 = 15.0;
/// See [`TITLE`].
const TICK: f64 = 13.0;
/// See [`TITLE`].
const AXIS_TITLE: f64 = 14.0;
/// See [`TITLE`].
const LEGEND: f64 = 13.0;
/// See [`TITLE`].
const LABEL: f64 = 13.0;
/// See [`TITLE`].
const RULE_LABEL: f64 = 12.0;
/// Width of the legend's symbols, and the gap to their text.
const SYMBOL: f64 = 26.0;
/// A legend wider than this fraction of the figure goes below the plot.
const LEGEND_SHARE: f64 = 0.36;

const TEXT: Rgb = Rgb::grey(34);
const AXIS_TEXT: Rgb = Rgb::grey(51);
const FRAME: Rgb = Rgb::grey(110);
const GRID: Rgb = Rgb::grey(221);
const MINOR_GRID: Rgb = Rgb::grey(240);
/// Dashes of fits and reference lines.
const DASH: &str = "7 5";

/// Data to pixels along one axis.
struct Map {
    lo: f64,
    hi: f64,
    log: bool,
    /// Pixels of `lo` and `hi`.
    p0: f64,
    p1: f64,
}

impl Map {
    fn new(a: &Axis, p0: f64, p1: f64) -> Map {
        let log = a.scale == Scale::Log;
        let (lo, hi) = if log {
            (a.range.0.ln(), a.range.1.ln())
        } else {
            a.range
        };
        Map {
            lo,
            hi,
            log,
            p0,
            p1,
        }
    }

    fn at(&self, v: f64) -> f64 {
        // A log axis draws what it cannot show (zero, negatives) at its low edge.
        let v = if self.log {
            v.max(f64::MIN_POSITIVE).ln().max(self.lo)
        } else {
            v
        };
        let span = if self.hi == self.lo {
            1.0
        } else {
            self.hi - self.lo
        };
        self.p0 + (v - self.lo) / span * (self.p1 - self.p0)
    }
}

/// Labelled ticks (value, text) and grid-only ones of an axis `length` pixels long, thinned
/// until neighbouring labels keep apart.
fn axis_ticks(a: &Axis, length: f64, horizontal: bool) -> (Vec<(f64, String)>, Vec<f64>) {
    let label = |v: f64| match a.format {
        Format::Number => number(v),
        Format::Count => count(v),
    };
    let t = match &a.scale {
        Scale::Categories(names) => {
            return (
                names
                    .iter()
                    .enumerate()
                    .map(|(i, n)| (i as f64, n.clone()))
                    .collect(),
                Vec::new(),
            )
        }
        Scale::Log => ticks::log(a.range.0, a.range.1),
        Scale::Linear => ticks::linear(a.range.0, a.range.1),
    };
    let (mut major, mut minor) = (t.major, t.minor);
    let map = Map::new(a, 0.0, length);
    let crowded = |major: &[f64]| {
        major.windows(2).any(|w| {
            let gap = (map.at(w[1]) - map.at(w[0])).abs();
            let need = if horizontal {
                (text_width(&label(w[0]), TICK) + text_width(&label(w[1]), TICK)) / 2.0 + 8.0
            } else {
                1.5 * TICK
            };
            gap < need
        })
    };
    while major.len() > 2 && crowded(&major) {
        let kept = match (a.scale == Scale::Log)
            .then(|| ticks::decades(&major))
            .flatten()
        {
            Some(d) => d,
            None => ticks::every_other(&major),
        };
        minor.extend(major.iter().filter(|v| !kept.contains(v)));
        major = kept;
    }
    (major.into_iter().map(|v| (v, label(v))).collect(), minor)
}

/// `text` broken into lines no wider than `width` at `size`.
fn wrap(text: &str, size: f64, width: f64) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in text.split_whitespace() {
        match lines.last_mut() {
            Some(l) if text_width(&format!("{l} {word}"), size) <= width => {
                l.push(' ');
                l.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    lines
}

/// The whole figure.
pub fn svg(f: &Figure) -> String {
    let mut s = Svg::default();
    let inner = f.width - 2.0 * MARGIN;
    let mut y = MARGIN;
    let mut title = TextStyle::new(TITLE, TEXT);
    title.bold = true;
    for line in wrap(&f.title, TITLE, inner) {
        y += 1.25 * TITLE;
        s.text((MARGIN, y), &line, &title);
    }
    for note in &f.notes {
        for line in wrap(note, NOTE, inner) {
            y += 1.35 * NOTE;
            s.text((MARGIN, y), &line, &TextStyle::new(NOTE, AXIS_TEXT));
        }
    }
    // Panels share their left and right margins, so that stacked plots line up.
    let gutters = (
        f.panels.iter().map(y_label_width).fold(0.0, f64::max),
        f.panels
            .iter()
            .map(|p| legend_width(p, f.width).1)
            .fold(0.0, f64::max),
    );
    for p in &f.panels {
        y = panel(&mut s, p, y + 14.0, f.width, gutters);
    }
    s.finish(f.width, y + MARGIN)
}

/// Whether the panel's legend goes below its plot, and the width it takes on the right.
fn legend_width(p: &Panel, width: f64) -> (bool, f64) {
    if p.legend.is_empty() {
        return (false, 0.0);
    }
    let w = p
        .legend
        .iter()
        .map(|e| text_width(&e.text, LEGEND))
        .fold(0.0, f64::max)
        + SYMBOL
        + 8.0
        + 24.0;
    if p.legend_below || w > LEGEND_SHARE * width {
        (true, 0.0)
    } else {
        (false, w)
    }
}

/// The width of the panel's widest y tick label.
fn y_label_width(p: &Panel) -> f64 {
    axis_ticks(&p.y, p.height, false)
        .0
        .iter()
        .map(|t| text_width(&t.1, TICK))
        .fold(0.0, f64::max)
}

/// Draws one panel from `top`, with room for `ytick_w` of y labels on the left and
/// `legend_w` of legend on the right; returns its bottom.
fn panel(s: &mut Svg, p: &Panel, top: f64, width: f64, (ytick_w, legend_w): (f64, f64)) -> f64 {
    let mut y = top;
    if let Some(t) = &p.title {
        y += PANEL_TITLE;
        let mut style = TextStyle::new(PANEL_TITLE, TEXT);
        style.bold = true;
        s.text((MARGIN, y), t, &style);
        y += 12.0;
    }
    y += 6.0;
    let (yticks, yminor) = axis_ticks(&p.y, p.height, false);
    let below = legend_width(p, width).0;
    let legend_w = if below { 0.0 } else { legend_w };
    let plot = Rect::new(
        MARGIN + 1.3 * AXIS_TITLE + 10.0 + ytick_w,
        y,
        width - MARGIN - legend_w,
        y + p.height,
    );
    let (xticks, xminor) = axis_ticks(&p.x, plot.x1 - plot.x0, true);
    let mx = Map::new(&p.x, plot.x0, plot.x1);
    let my = Map::new(&p.y, plot.y1, plot.y0);
    // Grid, minor then major, then the frame over it.
    let categories = matches!(p.x.scale, Scale::Categories(_));
    for (v, colour) in xminor
        .iter()
        .map(|&v| (v, MINOR_GRID))
        .chain(xticks.iter().map(|t| (t.0, GRID)))
        .filter(|_| !categories)
    {
        let x = mx.at(v);
        s.line((x, plot.y0), (x, plot.y1), Stroke::solid(colour, 1.5));
    }
    for (v, colour) in yminor
        .iter()
        .map(|&v| (v, MINOR_GRID))
        .chain(yticks.iter().map(|t| (t.0, GRID)))
    {
        let y = my.at(v);
        s.line((plot.x0, y), (plot.x1, y), Stroke::solid(colour, 1.5));
    }
    let tick = TextStyle::new(TICK, AXIS_TEXT);
    for (v, text) in &xticks {
        s.text(
            (mx.at(*v), plot.y1 + TICK + 6.0),
            text,
            &tick.at(Anchor::Middle),
        );
    }
    for (v, text) in &yticks {
        s.text(
            (plot.x0 - 7.0, my.at(*v) + 0.35 * TICK),
            text,
            &tick.at(Anchor::End),
        );
    }
    let axis_title = TextStyle::new(AXIS_TITLE, TEXT).at(Anchor::Middle);
    let x_title_y = plot.y1 + TICK + 10.0 + AXIS_TITLE + 4.0;
    s.text(
        ((plot.x0 + plot.x1) / 2.0, x_title_y),
        &p.x.title,
        &axis_title,
    );
    let mut vertical = axis_title;
    vertical.rotate = true;
    s.text(
        (MARGIN + AXIS_TITLE, (plot.y0 + plot.y1) / 2.0),
        &p.y.title,
        &vertical,
    );
    draw_layers(s, p, &plot, &mx, &my);
    let frame = vec![
        (plot.x0, plot.y0),
        (plot.x1, plot.y0),
        (plot.x1, plot.y1),
        (plot.x0, plot.y1),
        (plot.x0, plot.y0),
    ];
    s.path(&[frame], Stroke::solid(FRAME, 1.5));
    let bottom = x_title_y + 0.3 * AXIS_TITLE;
    if below {
        legend_below(s, &p.legend, plot.x0, plot.x1, bottom + 10.0)
    } else {
        legend_right(s, &p.legend, plot.x1 + 24.0, plot.y0 + 4.0);
        bottom
    }
}

/// The layers in order, clipped to the plot, then the point labels.
fn draw_layers(s: &mut Svg, p: &Panel, plot: &Rect, mx: &Map, my: &Map) {
    // What point labels must keep clear of (points, texts) and should avoid (lines).
    let mut obstacles: Vec<Rect> = Vec::new();
    let mut lines: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut wanted: Vec<(f64, f64, f64, &str)> = Vec::new();
    for layer in &p.layers {
        match layer {
            Layer::Line(l) => {
                let px: Vec<(f64, f64)> = l
                    .points
                    .iter()
                    .map(|&(x, y)| (mx.at(x), my.at(y)))
                    .collect();
                let runs = clipped(&px, plot);
                s.path(
                    &runs,
                    Stroke {
                        colour: l.colour,
                        width: l.width,
                        dash: l.dashed.then_some(DASH),
                    },
                );
                lines.extend(runs);
            }
            Layer::Points(pts) => {
                for q in &pts.points {
                    let at = (mx.at(q.x), my.at(q.y));
                    s.point(
                        at,
                        q.radius,
                        pts.colour,
                        &MarkData {
                            series: &pts.series,
                            x: q.x,
                            y: q.y,
                            key: q.key.as_deref(),
                            title: &q.hover,
                        },
                    );
                    obstacles.push(Rect::around(at, q.radius));
                    if let Some(l) = &q.label {
                        wanted.push((at.0, at.1, q.radius, l));
                    }
                }
            }
            Layer::Bars(b) => {
                let slot = 0.8 / b.slots.max(1) as f64;
                for bar in &b.bars {
                    let x0 = bar.category as f64 - 0.4 + b.slot as f64 * slot;
                    let (l, r) = (mx.at(x0), mx.at(x0 + 0.9 * slot));
                    let (top, base) = (my.at(bar.value), my.at(0.0).min(plot.y1));
                    s.bar(
                        (l, top.min(base), r - l, (base - top).abs()),
                        b.colour,
                        &MarkData {
                            series: &b.series,
                            x: bar.category as f64,
                            y: bar.value,
                            key: bar.key.as_deref(),
                            title: &bar.hover,
                        },
                    );
                }
            }
            Layer::Rule(r) => {
                let stroke = Stroke {
                    colour: r.colour,
                    width: 1.5,
                    dash: Some(DASH),
                };
                let style = TextStyle {
                    halo: true,
                    ..TextStyle::new(RULE_LABEL, r.colour)
                };
                let (run, at, style) = match r.at {
                    RuleAt::Y(v) => {
                        let y = my.at(v);
                        let ty = if r.below {
                            y + RULE_LABEL + 2.0
                        } else {
                            y - 5.0
                        };
                        (
                            vec![(plot.x0, y), (plot.x1, y)],
                            (plot.x1 - 6.0, ty),
                            style.at(Anchor::End),
                        )
                    }
                    RuleAt::X(v) => {
                        let x = mx.at(v);
                        let ty = plot.y0 + 4.0 + RULE_LABEL + 1.4 * RULE_LABEL * r.row as f64;
                        let fits = x + 5.0 + text_width(&r.label, RULE_LABEL) <= plot.x1 - 4.0;
                        if fits {
                            (vec![(x, plot.y0), (x, plot.y1)], (x + 5.0, ty), style)
                        } else {
                            (
                                vec![(x, plot.y0), (x, plot.y1)],
                                (x - 5.0, ty),
                                style.at(Anchor::End),
                            )
                        }
                    }
                };
                let shown = plot.grown(0.5);
                if run.iter().all(|q| {
                    (shown.x0..=shown.x1).contains(&q.0) && (shown.y0..=shown.y1).contains(&q.1)
                }) {
                    s.path(std::slice::from_ref(&run), stroke);
                    s.text(at, &r.label, &style);
                    obstacles.push(text_rect(at, &r.label, RULE_LABEL, style.anchor));
                    lines.push(run);
                }
            }
        }
    }
    let wanted: Vec<Wanted> = wanted
        .iter()
        .map(|&(x, y, radius, text)| Wanted {
            at: (x, y),
            radius,
            text,
        })
        .collect();
    let placed = labels::place(&wanted, LABEL, &plot.grown(-2.0), &obstacles, &lines);
    let style = TextStyle {
        halo: true,
        ..TextStyle::new(LABEL, TEXT)
    };
    for (w, pl) in wanted.iter().zip(&placed) {
        if let Some((a, b)) = pl.leader {
            s.line(a, b, Stroke::solid(Rgb::grey(140), 1.5));
        }
        s.text(pl.at, w.text, &style);
    }
}

/// The box of a text anchored at `at`.
fn text_rect(at: (f64, f64), text: &str, size: f64, anchor: Anchor) -> Rect {
    let w = text_width(text, size);
    let x = match anchor {
        Anchor::Start => at.0,
        Anchor::Middle => at.0 - w / 2.0,
        Anchor::End => at.0 - w,
    };
    Rect::of_text((x, at.1), text, size)
}

/// The runs of a polyline inside `plot`.
fn clipped(points: &[(f64, f64)], plot: &Rect) -> Vec<Vec<(f64, f64)>> {
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut open = false;
    for w in points.windows(2) {
        match plot.clip(w[0], w[1]) {
            Some((a, b)) => {
                if !open || runs.last().and_then(|r| r.last()) != Some(&a) {
                    runs.push(vec![a]);
                }
                runs.last_mut().expect("a run was just opened").push(b);
                open = b == w[1];
            }
            None => open = false,
        }
    }
    runs
}

/// One legend entry's symbol, `x` its left end, `y` its text's middle.
fn symbol(s: &mut Svg, e: &LegendEntry, x: f64, y: f64) {
    let line = |dash| Stroke {
        colour: e.colour,
        width: 2.5,
        dash,
    };
    match e.symbol {
        Symbol::Swatch => s.rect((x + 5.0, y - 7.0, 14.0, 14.0), e.colour, None),
        Symbol::LineDot => {
            s.line((x, y), (x + SYMBOL - 4.0, y), line(None));
            s.dot((x + (SYMBOL - 4.0) / 2.0, y), 4.5, e.colour);
        }
        Symbol::Line => s.line((x, y), (x + SYMBOL - 4.0, y), line(None)),
        Symbol::Dashed => s.line((x, y), (x + SYMBOL - 4.0, y), line(Some("6 4"))),
        Symbol::Dot => s.dot((x + 11.0, y), 6.0, e.colour),
    }
}

/// The legend in a column from `(x, y)`.
fn legend_right(s: &mut Svg, entries: &[LegendEntry], x: f64, y: f64) {
    let style = TextStyle::new(LEGEND, TEXT);
    for (i, e) in entries.iter().enumerate() {
        let cy = y + LEGEND * 0.5 + i as f64 * LEGEND * 1.75;
        symbol(s, e, x, cy);
        s.text((x + SYMBOL + 6.0, cy + 0.35 * LEGEND), &e.text, &style);
    }
}

/// The legend in rows between `x0` and `x1` from `y`; returns its bottom.
fn legend_below(s: &mut Svg, entries: &[LegendEntry], x0: f64, x1: f64, y: f64) -> f64 {
    let style = TextStyle::new(LEGEND, TEXT);
    let (mut x, mut cy) = (x0, y + LEGEND * 0.5);
    for e in entries {
        let w = SYMBOL + 6.0 + text_width(&e.text, LEGEND) + 22.0;
        if x > x0 && x + w > x1 {
            x = x0;
            cy += LEGEND * 1.75;
        }
        symbol(s, e, x, cy);
        s.text((x + SYMBOL + 6.0, cy + 0.35 * LEGEND), &e.text, &style);
        x += w;
    }
    cy + LEGEND
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polylines_are_clipped_into_runs() {
        let r = Rect::new(0.0, 0.0, 10.0, 10.0);
        let runs = clipped(
            &[
                (-5.0, 5.0),
                (5.0, 5.0),
                (8.0, 5.0),
                (8.0, 20.0),
                (8.0, 30.0),
                (2.0, 8.0),
            ],
            &r,
        );
        assert_eq!(runs.len(), 2, "{runs:?}");
        assert_eq!(runs[0], [(0.0, 5.0), (5.0, 5.0), (8.0, 5.0), (8.0, 10.0)]);
        assert_eq!(runs[1].last(), Some(&(2.0, 8.0)));
    }

    #[test]
    fn crowded_tick_labels_are_thinned() {
        let a = Axis::log("t", (1e-3, 1e3));
        let (major, _) = axis_ticks(&a, 400.0, true);
        // 6 decades on 400 pixels: 19 labels would touch; the decades fit.
        assert_eq!(
            major.iter().map(|t| t.1.as_str()).collect::<Vec<_>>(),
            ["0.001", "0.01", "0.1", "1", "10", "100", "1000"]
        );
        let (major, _) = axis_ticks(&a, 2000.0, true);
        assert_eq!(major.len(), 19);
    }

    #[test]
    fn long_titles_wrap() {
        let lines = wrap("a b c d e f", 10.0, 20.0);
        assert_eq!(lines, ["a b", "c d", "e f"]);
    }
}
