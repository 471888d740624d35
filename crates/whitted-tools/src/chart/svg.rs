//! The SVG text itself: escaping, number formatting of coordinates, and one method per
//! element the charts draw. Styling is by attributes only (no `id`, no `<style>`, no
//! `<defs>`), so that a page can inline many charts without their names clashing.

use crate::palette::Rgb;
use std::fmt::Write;

/// `s` with the five XML special characters escaped, safe in text and in attribute values.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// A pixel coordinate: one decimal is below what a screen shows, and keeps the files short.
fn px(v: f64) -> String {
    let s = format!("{v:.1}");
    s.strip_suffix(".0").map_or(s.clone(), str::to_string)
}

/// How a text is anchored at its point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    /// The point is the text's left end.
    Start,
    /// The point is the text's middle.
    Middle,
    /// The point is the text's right end.
    End,
}

impl Anchor {
    fn attr(self) -> &'static str {
        match self {
            Anchor::Start => "start",
            Anchor::Middle => "middle",
            Anchor::End => "end",
        }
    }
}

/// How a text is drawn.
#[derive(Clone, Copy, Debug)]
pub struct TextStyle {
    /// Font size, pixels.
    pub size: f64,
    /// Where the point is on the text.
    pub anchor: Anchor,
    /// The colour.
    pub colour: Rgb,
    /// Bold.
    pub bold: bool,
    /// Turned counter-clockwise by 90° about its point (a vertical axis title).
    pub rotate: bool,
    /// A white rim, so that the text reads over grid lines and data.
    pub halo: bool,
}

impl TextStyle {
    /// Plain text of `size` pixels in `colour`, starting at its point.
    pub fn new(size: f64, colour: Rgb) -> TextStyle {
        TextStyle {
            size,
            anchor: Anchor::Start,
            colour,
            bold: false,
            rotate: false,
            halo: false,
        }
    }

    /// The same, anchored at `anchor`.
    pub fn at(self, anchor: Anchor) -> TextStyle {
        TextStyle { anchor, ..self }
    }
}

/// A stroke: colour, width in pixels, and an optional dash pattern (`"6 4"`).
#[derive(Clone, Copy, Debug)]
pub struct Stroke {
    /// The colour.
    pub colour: Rgb,
    /// Width, pixels.
    pub width: f64,
    /// `stroke-dasharray`, or none for a solid line.
    pub dash: Option<&'static str>,
}

impl Stroke {
    /// A solid stroke.
    pub fn solid(colour: Rgb, width: f64) -> Stroke {
        Stroke {
            colour,
            width,
            dash: None,
        }
    }

    fn attrs(&self) -> String {
        let mut a = format!(
            r#"fill="none" stroke="{}" stroke-width="{}""#,
            self.colour.hex(),
            px(self.width)
        );
        if let Some(d) = self.dash {
            let _ = write!(a, r#" stroke-dasharray="{d}""#);
        }
        a
    }
}

/// The data a mark carries for a page's scripts: its series, its values and the caller's key,
/// with a hover text.
pub struct MarkData<'a> {
    /// `data-series`.
    pub series: &'a str,
    /// `data-x`, the data value (not pixels).
    pub x: f64,
    /// `data-y`, the data value.
    pub y: f64,
    /// `data-key`, when the caller gave one.
    pub key: Option<&'a str>,
    /// The `<title>` child: what a hover shows.
    pub title: &'a str,
}

impl MarkData<'_> {
    fn attrs(&self) -> String {
        // `{}` of an f64 is the shortest text that reads back as the same number, without an
        // exponent: a plain number for any parser.
        let mut a = format!(
            r#"class="mark" data-series="{}" data-x="{}" data-y="{}""#,
            escape(self.series),
            self.x,
            self.y
        );
        if let Some(k) = self.key {
            let _ = write!(a, r#" data-key="{}""#, escape(k));
        }
        a
    }
}

/// The body of an SVG document being written, element by element.
#[derive(Default)]
pub struct Svg {
    body: String,
}

impl Svg {
    /// A straight line.
    pub fn line(&mut self, (x0, y0): (f64, f64), (x1, y1): (f64, f64), s: Stroke) {
        let _ = writeln!(
            self.body,
            r#"<line x1="{}" y1="{}" x2="{}" y2="{}" {}/>"#,
            px(x0),
            px(y0),
            px(x1),
            px(y1),
            s.attrs()
        );
    }

    /// One path of several runs of connected points (a dashed line stays one element, so its
    /// dashes run on across the points).
    pub fn path(&mut self, runs: &[Vec<(f64, f64)>], s: Stroke) {
        let mut d = String::new();
        for run in runs.iter().filter(|r| r.len() > 1) {
            for (i, &(x, y)) in run.iter().enumerate() {
                let _ = write!(d, "{}{} {} ", if i == 0 { 'M' } else { 'L' }, px(x), px(y));
            }
        }
        if d.is_empty() {
            return;
        }
        let _ = writeln!(
            self.body,
            r#"<path d="{}" stroke-linejoin="round" {}/>"#,
            d.trim_end(),
            s.attrs()
        );
    }

    /// A filled rectangle, with an optional outline.
    pub fn rect(&mut self, (x, y, w, h): (f64, f64, f64, f64), fill: Rgb, outline: Option<Stroke>) {
        let _ = write!(
            self.body,
            r#"<rect x="{}" y="{}" width="{}" height="{}" fill="{}""#,
            px(x),
            px(y),
            px(w),
            px(h),
            fill.hex()
        );
        if let Some(s) = outline {
            let _ = write!(
                self.body,
                r#" stroke="{}" stroke-width="{}""#,
                s.colour.hex(),
                px(s.width)
            );
        }
        self.body.push_str("/>\n");
    }

    /// A data bar: a rectangle carrying its data.
    pub fn bar(&mut self, (x, y, w, h): (f64, f64, f64, f64), fill: Rgb, data: &MarkData) {
        let _ = writeln!(
            self.body,
            r#"<rect {} x="{}" y="{}" width="{}" height="{}" fill="{}"><title>{}</title></rect>"#,
            data.attrs(),
            px(x),
            px(y),
            px(w),
            px(h),
            fill.hex(),
            escape(data.title)
        );
    }

    /// A data point: a circle carrying its data, white-rimmed so that neighbours stay apart.
    pub fn point(&mut self, (x, y): (f64, f64), r: f64, fill: Rgb, data: &MarkData) {
        let _ = writeln!(
            self.body,
            r##"<circle {} cx="{}" cy="{}" r="{}" fill="{}" stroke="#ffffff" stroke-width="1.5"><title>{}</title></circle>"##,
            data.attrs(),
            px(x),
            px(y),
            px(r),
            fill.hex(),
            escape(data.title)
        );
    }

    /// A dot that is no data (a legend's symbol).
    pub fn dot(&mut self, (x, y): (f64, f64), r: f64, fill: Rgb) {
        let _ = writeln!(
            self.body,
            r#"<circle cx="{}" cy="{}" r="{}" fill="{}"/>"#,
            px(x),
            px(y),
            px(r),
            fill.hex()
        );
    }

    /// A text whose baseline starts, centres or ends at `at`.
    pub fn text(&mut self, (x, y): (f64, f64), text: &str, style: &TextStyle) {
        let _ = write!(
            self.body,
            r#"<text x="{}" y="{}" font-family="sans-serif" font-size="{}" text-anchor="{}" fill="{}""#,
            px(x),
            px(y),
            px(style.size),
            style.anchor.attr(),
            style.colour.hex()
        );
        if style.bold {
            self.body.push_str(r#" font-weight="bold""#);
        }
        if style.rotate {
            let _ = write!(self.body, r#" transform="rotate(-90 {} {})""#, px(x), px(y));
        }
        if style.halo {
            self.body.push_str(
                r##" stroke="#ffffff" stroke-width="4" stroke-linejoin="round" paint-order="stroke""##,
            );
        }
        let _ = writeln!(self.body, ">{}</text>", escape(text));
    }

    /// The whole document: the element with its size around a white background and the body.
    pub fn finish(self, width: f64, height: f64) -> String {
        let (w, h) = (px(width.ceil()), px(height.ceil()));
        format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 {w} {h}\" width=\"{w}\" height=\"{h}\">\n<rect x=\"0\" y=\"0\" width=\"{w}\" height=\"{h}\" fill=\"#ffffff\"/>\n{}</svg>\n",
            self.body
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_and_attributes_are_escaped() {
        assert_eq!(
            escape(r#"a<b & "c" 'd'>"#),
            "a&lt;b &amp; &quot;c&quot; &apos;d&apos;&gt;"
        );
        let mut s = Svg::default();
        s.point(
            (1.0, 2.0),
            5.0,
            Rgb::BLACK,
            &MarkData {
                series: "a\"b",
                x: 0.1,
                y: 1e-7,
                key: Some("k<1>"),
                title: "t&t",
            },
        );
        let out = s.finish(10.0, 10.0);
        assert!(
            out.contains(
                r#"data-series="a&quot;b" data-x="0.1" data-y="0.0000001" data-key="k&lt;1&gt;""#
            ),
            "{out}"
        );
        assert!(out.contains("<title>t&amp;t</title>"), "{out}");
    }

    #[test]
    fn coordinates_have_one_decimal_at_most() {
        assert_eq!(px(1.0), "1");
        assert_eq!(px(1.26), "1.3");
        assert_eq!(px(-3.06), "-3.1");
    }
}
