//! The markdown the project's reports are written in, as HTML: headings (with ids, for the
//! page's contents), paragraphs, bullet and numbered lists (nested by indentation), tables
//! (with their column alignment), fenced code blocks, and inline code, bold, emphasis, links
//! and images; comment lines are dropped. That is the whole subset `whitted bench` and `whitted tradeoff` write and the
//! documents beside them use; anything else stays text, escaped, so a stray `<` can never
//! become markup.
//!
//! Images go through a caller's hook first, so that a report can put an inline, interactive
//! chart where the markdown links an SVG file.

use super::escape;
use std::fmt::Write as _;

/// What the converter asks of its caller for each image: the HTML to put in its place
/// (`None`: a plain `<img>`). Arguments: the alt text and the link, as written.
pub type ImageHook<'a> = &'a dyn Fn(&str, &str) -> Option<String>;

/// A heading met on the way: level, id and text, for a table of contents.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Heading {
    /// 1 for `#`, 2 for `##`, …
    pub level: usize,
    /// The id given to the element (unique in the document).
    pub id: String,
    /// The heading's text, without markup.
    pub text: String,
}

/// The converted document and its headings.
#[derive(Clone, Debug, Default)]
pub struct Converted {
    /// The HTML of the body.
    pub html: String,
    /// Every heading, in order.
    pub headings: Vec<Heading>,
}

/// Converts `md` to HTML, images through `image`.
pub fn to_html(md: &str, image: ImageHook) -> Converted {
    to_html_after(md, image, &[])
}

/// [`to_html`] for a part of a page that follows other parts: its heading ids differ from
/// those of `earlier`.
pub fn to_html_after(md: &str, image: ImageHook, earlier: &[Heading]) -> Converted {
    let mut c = Converter {
        out: Converted {
            html: String::new(),
            headings: earlier.to_vec(),
        },
        image,
        paragraph: Vec::new(),
        lists: Vec::new(),
    };
    let lines: Vec<&str> = md.lines().collect();
    let mut i = 0;
    while i < lines.len() {
        let line = lines[i];
        let trimmed = line.trim_start();
        if let Some(fence) = trimmed.strip_prefix("```") {
            c.close_blocks();
            let end = lines[i + 1..]
                .iter()
                .position(|l| l.trim_start().starts_with("```"))
                .map_or(lines.len(), |k| i + 1 + k);
            let lang = fence.trim();
            let class = if lang.is_empty() {
                String::new()
            } else {
                format!(" class=\"language-{}\"", escape(lang))
            };
            let body: Vec<String> = lines[i + 1..end].iter().map(|l| escape(l)).collect();
            let _ = writeln!(
                c.out.html,
                "<pre><code{class}>{}</code></pre>",
                body.join("\n")
            );
            i = end + 1;
            continue;
        }
        if trimmed.is_empty() || (trimmed.starts_with("<!--") && trimmed.ends_with("-->")) {
            // A comment line (the reports' section markers) shows nothing, as on GitHub.
            c.close_blocks();
        } else if let Some((level, text)) = heading(line) {
            c.close_blocks();
            c.heading(level, text);
        } else if trimmed.starts_with('|') && c.lists.is_empty() {
            c.close_blocks();
            let end = lines[i..]
                .iter()
                .position(|l| !l.trim_start().starts_with('|'))
                .map_or(lines.len(), |k| i + k);
            c.table(&lines[i..end]);
            i = end;
            continue;
        } else if let Some(item) = list_item(line) {
            c.flush_paragraph();
            c.list_item(item);
        } else if !c.lists.is_empty() && (line.starts_with(' ') || !c.paragraph.is_empty()) {
            // A continuation of the open item (indented, or a lazy continuation line).
            c.paragraph.push(trimmed.to_string());
        } else {
            if !c.lists.is_empty() {
                c.close_lists();
            }
            c.paragraph.push(trimmed.to_string());
        }
        i += 1;
    }
    c.close_blocks();
    c.out.headings.drain(..earlier.len());
    c.out
}

/// A list item: its indentation, whether it is numbered, and its text.
struct Item<'a> {
    indent: usize,
    ordered: bool,
    text: &'a str,
}

fn list_item(line: &str) -> Option<Item<'_>> {
    let indent = line.len() - line.trim_start().len();
    let t = line.trim_start();
    if let Some(text) = t.strip_prefix("- ").or_else(|| t.strip_prefix("* ")) {
        return Some(Item {
            indent,
            ordered: false,
            text,
        });
    }
    let digits = t.chars().take_while(char::is_ascii_digit).count();
    if digits > 0 {
        if let Some(text) = t[digits..].strip_prefix(". ") {
            return Some(Item {
                indent,
                ordered: true,
                text,
            });
        }
    }
    None
}

fn heading(line: &str) -> Option<(usize, &str)> {
    let hashes = line.chars().take_while(|&c| c == '#').count();
    if (1..=6).contains(&hashes) {
        if let Some(text) = line[hashes..].strip_prefix(' ') {
            return Some((hashes, text.trim().trim_end_matches('#').trim_end()));
        }
    }
    None
}

/// An open list: its indentation and whether it is numbered.
struct OpenList {
    indent: usize,
    ordered: bool,
}

struct Converter<'a> {
    out: Converted,
    image: ImageHook<'a>,
    /// Lines of the paragraph (or list item text) being collected.
    paragraph: Vec<String>,
    /// The lists open around the current line, outermost first; each has an open `<li>`.
    lists: Vec<OpenList>,
}

impl Converter<'_> {
    /// Ends the paragraph and every open list.
    fn close_blocks(&mut self) {
        self.flush_paragraph();
        self.close_lists();
    }

    fn close_lists(&mut self) {
        self.flush_paragraph();
        while let Some(l) = self.lists.pop() {
            let _ = writeln!(self.out.html, "</li></{}>", tag(l.ordered));
        }
    }

    /// Writes the collected lines: as a paragraph, or as the open list item's text. A
    /// paragraph that is only an image becomes a figure.
    fn flush_paragraph(&mut self) {
        if self.paragraph.is_empty() {
            return;
        }
        let text = self.paragraph.join(" ");
        self.paragraph.clear();
        if !self.lists.is_empty() {
            self.out.html.push_str(&self.inline(&text));
            return;
        }
        if let Some((alt, src)) = lone_image(&text).filter(|(_, src)| safe_link(src)) {
            match (self.image)(alt, src) {
                Some(html) => self.out.html.push_str(&html),
                None => {
                    let _ = write!(
                        self.out.html,
                        "<figure><img src=\"{}\" alt=\"{}\"></figure>",
                        escape(src),
                        escape(alt)
                    );
                }
            }
            self.out.html.push('\n');
            return;
        }
        let _ = writeln!(self.out.html, "<p>{}</p>", self.inline(&text));
    }

    fn list_item(&mut self, item: Item) {
        // Close lists deeper than this item, and the item open at its own depth.
        while let Some(l) = self.lists.last() {
            if l.indent > item.indent || (l.indent == item.indent && l.ordered != item.ordered) {
                let l = self.lists.pop().expect("checked");
                let _ = writeln!(self.out.html, "</li></{}>", tag(l.ordered));
            } else {
                break;
            }
        }
        match self.lists.last() {
            Some(l) if l.indent == item.indent => self.out.html.push_str("</li>\n<li>"),
            _ => {
                let _ = write!(self.out.html, "<{}>\n<li>", tag(item.ordered));
                self.lists.push(OpenList {
                    indent: item.indent,
                    ordered: item.ordered,
                });
            }
        }
        self.paragraph.push(item.text.to_string());
    }

    fn heading(&mut self, level: usize, text: &str) {
        let plain = plain_text(text);
        let base = slug(&plain);
        let mut id = base.clone();
        let mut k = 2;
        while self.out.headings.iter().any(|h| h.id == id) {
            id = format!("{base}-{k}");
            k += 1;
        }
        let _ = writeln!(
            self.out.html,
            "<h{level} id=\"{id}\">{}</h{level}>",
            self.inline(text)
        );
        self.out.headings.push(Heading {
            level,
            id,
            text: plain,
        });
    }

    /// A table: header, the rule (which gives each column's alignment), body rows.
    fn table(&mut self, rows: &[&str]) {
        let cells: Vec<Vec<String>> = rows.iter().map(|r| split_row(r)).collect();
        let is_rule = |r: &[String]| {
            !r.is_empty()
                && r.iter().all(|c| {
                    let c = c.trim();
                    !c.is_empty() && c.chars().all(|ch| matches!(ch, '-' | ':'))
                })
        };
        let (head, body) = match cells.get(1) {
            Some(rule) if is_rule(rule) => (Some((&cells[0], rule)), &cells[2..]),
            _ => (None, &cells[..]),
        };
        let align: Vec<&str> = head.map_or(Vec::new(), |(_, rule)| {
            rule.iter()
                .map(|c| {
                    let c = c.trim();
                    match (c.starts_with(':'), c.ends_with(':')) {
                        (true, true) => " class=\"c\"",
                        (false, true) => " class=\"r\"",
                        _ => "",
                    }
                })
                .collect()
        });
        let a = |k: usize| align.get(k).copied().unwrap_or("");
        self.out
            .html
            .push_str("<div class=\"table\"><table class=\"sortable\">\n");
        if let Some((h, _)) = head {
            self.out.html.push_str("<thead><tr>");
            for (k, c) in h.iter().enumerate() {
                let _ = write!(self.out.html, "<th{}>{}</th>", a(k), self.inline(c.trim()));
            }
            self.out.html.push_str("</tr></thead>\n");
        }
        self.out.html.push_str("<tbody>\n");
        for r in body {
            self.out.html.push_str("<tr>");
            for (k, c) in r.iter().enumerate() {
                let _ = write!(self.out.html, "<td{}>{}</td>", a(k), self.inline(c.trim()));
            }
            self.out.html.push_str("</tr>\n");
        }
        self.out.html.push_str("</tbody></table></div>\n");
    }

    /// Inline markup: code spans (taken literally), images, links, bold and emphasis; all
    /// other text escaped.
    fn inline(&self, text: &str) -> String {
        let mut out = String::new();
        let mut i = 0;
        let mut bold = false;
        let mut em = false;
        while let Some(c) = text[i..].chars().next() {
            let rest = &text[i..];
            let next = rest[c.len_utf8()..].chars().next();
            let prev = text[..i].chars().next_back();
            if c == '\\' && next.is_some_and(|n| n.is_ascii_punctuation()) {
                out.push_str(&escape(&rest[1..2]));
                i += 2;
                continue;
            }
            if c == '`' {
                let ticks = rest.len() - rest.trim_start_matches('`').len();
                if let Some(end) = rest[ticks..].find(&rest[..ticks]) {
                    let code = &rest[ticks..ticks + end];
                    let _ = write!(out, "<code>{}</code>", escape(code.trim()));
                    i += 2 * ticks + end;
                    continue;
                }
            }
            if let Some((alt, src, len)) = link_at(rest, true) {
                if !safe_link(src) {
                    out.push_str(&escape(alt));
                    i += len;
                    continue;
                }
                match (self.image)(alt, src) {
                    Some(html) => out.push_str(&html),
                    None => {
                        let _ =
                            write!(out, "<img src=\"{}\" alt=\"{}\">", escape(src), escape(alt));
                    }
                }
                i += len;
                continue;
            }
            if let Some((label, href, len)) = link_at(rest, false) {
                if !safe_link(href) {
                    out.push_str(&self.inline(label));
                    i += len;
                    continue;
                }
                let _ = write!(
                    out,
                    "<a href=\"{}\">{}</a>",
                    escape(href),
                    self.inline(label)
                );
                i += len;
                continue;
            }
            if rest.starts_with("**") && (bold || closes(&rest[2..], "**")) {
                out.push_str(if bold { "</strong>" } else { "<strong>" });
                bold = !bold;
                i += 2;
                continue;
            }
            let opens = next.is_some_and(|n| !n.is_whitespace())
                && prev.is_none_or(|p| !p.is_alphanumeric());
            let ends = prev.is_some_and(|p| !p.is_whitespace());
            if c == '*' && ((em && ends) || (!em && opens && closes(&rest[1..], "*"))) {
                out.push_str(if em { "</em>" } else { "<em>" });
                em = !em;
                i += 1;
                continue;
            }
            out.push_str(&escape(&rest[..c.len_utf8()]));
            i += c.len_utf8();
        }
        if em {
            out.push_str("</em>");
        }
        if bold {
            out.push_str("</strong>");
        }
        out
    }
}

/// Whether `marker` occurs in `rest` after a non-space, so that an opening marker is
/// matched (a single `*` not by the start of a `**`).
fn closes(rest: &str, marker: &str) -> bool {
    let mut search = 0;
    while let Some(k) = rest[search..].find(marker) {
        let at = search + k;
        let paired = marker == "*" && rest[at..].starts_with("**");
        if !paired
            && rest[..at]
                .chars()
                .next_back()
                .is_some_and(|b| !b.is_whitespace())
        {
            return true;
        }
        search = at + if paired { 2 } else { marker.len() };
    }
    false
}

/// `[label](href)` (or `![alt](src)` when `image`) at the start of `s`: label, target and
/// length in bytes.
fn link_at(s: &str, image: bool) -> Option<(&str, &str, usize)> {
    let body = if image {
        s.strip_prefix("![")?
    } else {
        s.strip_prefix('[')?
    };
    let close = body.find("](")?;
    let label = &body[..close];
    if label.contains('[') || label.contains(']') {
        return None;
    }
    let after = &body[close + 2..];
    // `<…>` holds a target with spaces or parentheses (see [`target`]).
    let (target, written) = if let Some(inner) = after.strip_prefix('<') {
        let end = inner.find(">)")?;
        (&inner[..end], end + 2)
    } else {
        let end = after.find(')')?;
        (&after[..end], end)
    };
    if written == target.len() && target.contains(char::is_whitespace) {
        return None;
    }
    let len = (if image { 2 } else { 1 }) + label.len() + 2 + written + 1;
    Some((label, target, len))
}

/// `link` as a markdown link target: in `<…>` when it holds spaces or parentheses, which
/// would otherwise end it.
pub fn target(link: &str) -> String {
    if link.contains(|c: char| c.is_whitespace() || c == '(' || c == ')') {
        format!("<{link}>")
    } else {
        link.to_string()
    }
}

/// Whether a link may be written as one: a relative path or anchor, or `http:`, `https:`,
/// `mailto:` (never `javascript:` or `data:`, which could run or show what the document
/// did not mean).
fn safe_link(link: &str) -> bool {
    match scheme(link) {
        None => true,
        Some(s) => ["http", "https", "mailto"].contains(&s.to_ascii_lowercase().as_str()),
    }
}

/// The scheme of a link (`https` of `https://…`), if it has one.
pub fn scheme(link: &str) -> Option<&str> {
    let (s, _) = link.split_once(':')?;
    let mut chars = s.chars();
    let first = chars.next()?;
    (first.is_ascii_alphabetic() && chars.all(|c| c.is_ascii_alphanumeric() || "+.-".contains(c)))
        .then_some(s)
}

/// The alt text and link of a paragraph that is a single image.
fn lone_image(text: &str) -> Option<(&str, &str)> {
    let (alt, src, len) = link_at(text, true)?;
    (len == text.len()).then_some((alt, src))
}

/// The cells of a table row, split at `|` outside code spans (and not at `\|`).
fn split_row(row: &str) -> Vec<String> {
    let row = row.trim();
    let row = row.strip_prefix('|').unwrap_or(row);
    let row = row.strip_suffix('|').unwrap_or(row);
    let mut cells = vec![String::new()];
    let mut in_code = false;
    let mut escaped = false;
    for c in row.chars() {
        let cell = cells.last_mut().expect("one cell at least");
        match c {
            _ if escaped => {
                cell.push(c);
                escaped = false;
            }
            '\\' => {
                cell.push(c);
                escaped = true;
            }
            '`' => {
                in_code = !in_code;
                cell.push(c);
            }
            '|' if !in_code => cells.push(String::new()),
            _ => cell.push(c),
        }
    }
    cells
}

fn tag(ordered: bool) -> &'static str {
    if ordered {
        "ol"
    } else {
        "ul"
    }
}

/// A heading's text without its markup: code ticks, emphasis and link targets dropped.
fn plain_text(s: &str) -> String {
    let mut out = String::new();
    let mut rest = s;
    while !rest.is_empty() {
        if let Some((label, _, len)) = link_at(rest, false) {
            out.push_str(label);
            rest = &rest[len..];
            continue;
        }
        let c = rest.chars().next().expect("not empty");
        if !matches!(c, '`' | '*') {
            out.push(c);
        }
        rest = &rest[c.len_utf8()..];
    }
    out
}

/// A heading's id: lower case, letters and digits, words joined by `-`.
pub fn slug(s: &str) -> String {
    let mut out = String::new();
    for c in s.chars().flat_map(char::to_lowercase) {
        if c.is_alphanumeric() {
            out.push(c);
        } else if !out.is_empty() && !out.ends_with('-') {
            out.push('-');
        }
    }
    let out = out.trim_end_matches('-').to_string();
    if out.is_empty() {
        "section".into()
    } else {
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn html(md: &str) -> String {
        to_html(md, &|_, _| None).html
    }

    #[test]
    fn blocks() {
        assert_eq!(
            html("# A *b*\n\ntext\nmore\n"),
            "<h1 id=\"a-b\">A <em>b</em></h1>\n<p>text more</p>\n"
        );
        assert_eq!(
            html("- a\n  - b\n  more\n- c\n\n1. x\n"),
            "<ul>\n<li>a<ul>\n<li>b more</li></ul>\n</li>\n<li>c</li></ul>\n<ol>\n<li>x</li></ol>\n"
        );
        assert_eq!(html("a\n<!-- BEGIN X -->\nb\n"), "<p>a</p>\n<p>b</p>\n");
        assert_eq!(
            html("```sh\na < b\n```\n"),
            "<pre><code class=\"language-sh\">a &lt; b</code></pre>\n"
        );
    }

    #[test]
    fn tables_keep_alignment_and_code_pipes() {
        let t = html("| a | b |\n|---|---:|\n| `x|y` | 2 |\n");
        assert!(t.contains("<th>a</th><th class=\"r\">b</th>"), "{t}");
        assert!(
            t.contains("<td><code>x|y</code></td><td class=\"r\">2</td>"),
            "{t}"
        );
    }

    #[test]
    fn inline_markup_and_escaping() {
        assert_eq!(
            html("**bold** and *em*, `a<b`, 2 * 3 * 4, [l](x.md) <script>"),
            "<p><strong>bold</strong> and <em>em</em>, <code>a&lt;b</code>, 2 * 3 * 4, <a href=\"x.md\">l</a> &lt;script&gt;</p>\n"
        );
    }

    #[test]
    fn images_go_through_the_hook() {
        let c = to_html("![chart](a/b.svg)\n\nsee ![x](c.png)\n", &|alt, src| {
            (src == "a/b.svg").then(|| format!("<svg>{alt}</svg>"))
        });
        assert_eq!(
            c.html,
            "<svg>chart</svg>\n<p>see <img src=\"c.png\" alt=\"x\"></p>\n"
        );
    }

    #[test]
    fn targets_with_spaces_and_unsafe_links() {
        assert_eq!(target("my runs/a.svg"), "<my runs/a.svg>");
        assert_eq!(target("a.svg"), "a.svg");
        let c = to_html("![c](<my runs/a (1).svg>)\n", &|_, src| {
            Some(format!("[{src}]"))
        });
        assert_eq!(c.html, "[my runs/a (1).svg]\n");
        assert_eq!(
            html("[x](javascript:alert) [y](HTTPS://e.org) ![z](data:image/png;base64,AA)"),
            "<p>x <a href=\"HTTPS://e.org\">y</a> z</p>\n"
        );
        assert_eq!(scheme("C:/x"), Some("C"));
        assert_eq!(scheme("a/b:c"), None);
    }

    #[test]
    fn heading_ids_are_unique() {
        let c = to_html("## Charts\n## Charts\n## `x` y\n", &|_, _| None);
        let ids: Vec<&str> = c.headings.iter().map(|h| h.id.as_str()).collect();
        assert_eq!(ids, ["charts", "charts-2", "x-y"]);
        let next = to_html_after("## Charts\n", &|_, _| None, &c.headings);
        assert_eq!(next.headings.len(), 1);
        assert_eq!(next.headings[0].id, "charts-3");
    }
}
