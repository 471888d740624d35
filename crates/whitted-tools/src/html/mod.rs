//! The HTML report pages: a report's markdown ([`markdown`]) in one self-contained page with
//! a table of contents, its style and script inline, its SVG charts inline (so that hovering a
//! point shows its values and a script can pick it), and images linked relative to the page.
//! Nothing on the page comes from the network; it works from `file://`.

pub mod markdown;

use markdown::{Converted, Heading};
use std::fmt::Write as _;
use std::path::{Component, Path, PathBuf};

/// The page's style sheet.
const CSS: &str = include_str!("page.css");
/// The page's script: sortable tables, hover values, the tradeoff viewer.
const JS: &str = include_str!("page.js");

/// `s` with the five characters HTML gives meaning to replaced by entities (the charts'
/// escaping: the same rules hold for SVG text and HTML).
pub use crate::chart::escape;

/// JSON for a `<script type="application/json">` element: `</` written as `<\/` so that no
/// string in it can end the element.
pub fn script_json(json: &str) -> String {
    json.replace("</", "<\\/")
}

/// The whole page: `title`, the contents (the body's level-2 and level-3 headings) and the
/// body.
pub fn page(title: &str, body: &Converted) -> String {
    let mut toc = String::new();
    for Heading { level, id, text } in &body.headings {
        if (2..=3).contains(level) {
            let _ = writeln!(
                toc,
                "<a class=\"l{level}\" href=\"#{id}\">{}</a>",
                escape(text)
            );
        }
    }
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{title}</title>\n<style>\n{CSS}</style>\n</head>\n<body>\n\
         <nav class=\"toc\"><strong>{title}</strong>\n{toc}</nav>\n<main>\n{}</main>\n\
         <script>\n{JS}</script>\n</body>\n</html>\n",
        body.html,
        title = escape(title),
    )
}

/// The chart at `path` as an inline figure with `caption`, or `None` when it is not a
/// readable SVG file or holds anything active (a script, an event attribute, a link, foreign
/// content): charts of our own have none, and any other SVG is only linked, as an image,
/// where the browser runs nothing of it.
pub fn inline_svg(path: &Path, caption: &str) -> Option<String> {
    let text = std::fs::read_to_string(path).ok()?;
    let lower = text.to_ascii_lowercase();
    let active = [
        "<script",
        "<foreignobject",
        "href",
        "javascript:",
        "<iframe",
        "<!entity",
    ]
    .iter()
    .any(|t| lower.contains(t))
        || lower.match_indices(" on").any(|(k, _)| {
            lower[k + 3..].starts_with(|c: char| c.is_ascii_alphabetic()) && {
                let name: String = lower[k + 3..]
                    .chars()
                    .take_while(char::is_ascii_alphabetic)
                    .collect();
                lower[k + 3 + name.len()..].trim_start().starts_with('=')
            }
        });
    if active {
        return None;
    }
    let start = text.find("<svg")?;
    let svg = text[start..].trim_end();
    svg.ends_with("</svg>").then(|| {
        format!(
            "<figure class=\"chart\">{svg}<figcaption>{}</figcaption></figure>",
            escape(caption)
        )
    })
}

/// `p` made absolute (against the current directory) and without `.` or `..` parts, so
/// that two paths can be compared part by part; nothing needs to exist.
fn normal(p: &Path) -> PathBuf {
    let abs = std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let mut out = PathBuf::new();
    for c in abs.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            c => out.push(c),
        }
    }
    out
}

/// The path of `target` as seen from the folder `from`, with `..` where needed, `/`
/// separated (for a link in a page in `from`).
pub fn relative(from: &Path, target: &Path) -> String {
    let (from, target) = (normal(from), normal(target));
    let a: Vec<Component> = from.components().collect();
    let b: Vec<Component> = target.components().collect();
    let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut parts: Vec<String> = vec!["..".to_string(); a.len() - common];
    parts.extend(
        b[common..]
            .iter()
            .map(|c| c.as_os_str().to_string_lossy().into_owned()),
    );
    if parts.is_empty() {
        ".".into()
    } else {
        parts.join("/")
    }
}

/// Where a markdown document's links point when its HTML page is written elsewhere: a link
/// of the document in `doc_dir` as the page in `page_dir` must write it, and the file it
/// names. Links with a scheme (`https:`, `mailto:`), anchors and absolute paths are kept.
pub fn rebase(link: &str, doc_dir: &Path, page_dir: &Path) -> (String, PathBuf) {
    let file = doc_dir.join(link);
    if markdown::scheme(link).is_some() || link.starts_with('#') || Path::new(link).is_absolute() {
        return (link.to_string(), PathBuf::from(link));
    }
    (relative(page_dir, &file), file)
}

/// Converts the markdown `md` of a document in `doc_dir` for a page to be written in
/// `page_dir`: links rebased, SVG charts inlined, other images linked; `extra` may replace
/// any image with HTML of its own (it gets the alt text and the file).
/// Heading ids differ from those of `earlier` (the page's parts before this one).
pub fn convert(
    md: &str,
    doc_dir: &Path,
    page_dir: &Path,
    extra: &dyn Fn(&str, &Path) -> Option<String>,
    earlier: &[Heading],
) -> Converted {
    let md = rebase_links(md, doc_dir, page_dir);
    let hook = |alt: &str, src: &str| {
        let file = page_dir.join(src);
        if let Some(html) = extra(alt, &file) {
            return Some(html);
        }
        if src.ends_with(".svg") {
            return inline_svg(&file, alt);
        }
        None
    };
    markdown::to_html_after(&md, &hook, earlier)
}

/// The page of a whole markdown document (see [`convert`]).
pub fn document(title: &str, md: &str, doc_dir: &Path, page_dir: &Path) -> String {
    page(title, &convert(md, doc_dir, page_dir, &|_, _| None, &[]))
}

/// Writes `html` to `path` whole or not at all (creating its folder).
pub fn write(path: &Path, html: &str) -> Result<(), whitted::film::OutputError> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| whitted::film::OutputError::Write {
            path: dir.to_path_buf(),
            reason: e.to_string(),
        })?;
    }
    whitted::film::write_file_atomically(path, html.as_bytes())
}

/// `md` with the targets of its links and images rebased from `doc_dir` to `page_dir`
/// (outside code spans and fenced blocks, where `](` is text).
fn rebase_links(md: &str, doc_dir: &Path, page_dir: &Path) -> String {
    if normal(doc_dir) == normal(page_dir) {
        return md.to_string();
    }
    let mut out = String::with_capacity(md.len());
    let mut fenced = false;
    for line in md.split_inclusive('\n') {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
        }
        if fenced {
            out.push_str(line);
            continue;
        }
        // Even pieces between backticks are text, odd ones code.
        for (k, piece) in line.split('`').enumerate() {
            if k > 0 {
                out.push('`');
            }
            if k % 2 == 1 {
                out.push_str(piece);
            } else {
                rebase_piece(piece, doc_dir, page_dir, &mut out);
            }
        }
    }
    out
}

/// One stretch of text with its link targets rebased (see [`rebase_links`]).
fn rebase_piece(text: &str, doc_dir: &Path, page_dir: &Path, out: &mut String) {
    let mut rest = text;
    while let Some(k) = rest.find("](") {
        out.push_str(&rest[..k + 2]);
        rest = &rest[k + 2..];
        let (link, written) = match rest.strip_prefix('<') {
            Some(inner) => match inner.find(">)") {
                Some(end) => (&inner[..end], end + 2),
                None => continue,
            },
            None => {
                let end = rest.find(')').unwrap_or(rest.len());
                (&rest[..end], end)
            }
        };
        if link.is_empty() || (written == link.len() && link.contains(char::is_whitespace)) {
            continue;
        }
        out.push_str(&markdown::target(&rebase(link, doc_dir, page_dir).0));
        rest = &rest[written..];
    }
    out.push_str(rest);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaping() {
        assert_eq!(escape("a<b & \"c\"'"), "a&lt;b &amp; &quot;c&quot;&apos;");
        assert_eq!(
            script_json("{\"a\":\"</script>\"}"),
            "{\"a\":\"<\\/script>\"}"
        );
    }

    #[test]
    fn relative_links() {
        assert_eq!(
            relative(Path::new("/a/b"), Path::new("/a/c/d.png")),
            "../c/d.png"
        );
        assert_eq!(relative(Path::new("/a"), Path::new("/a/./x/y")), "x/y");
        let (link, file) = rebase("tradeoffs/x.svg", Path::new("/r/docs"), Path::new("/r"));
        assert_eq!(link, "docs/tradeoffs/x.svg");
        assert_eq!(file, Path::new("/r/docs/tradeoffs/x.svg"));
        assert_eq!(
            rebase_links(
                "see ![c](a.svg) and [x](https://e.org)",
                Path::new("/r/d"),
                Path::new("/r")
            ),
            "see ![c](d/a.svg) and [x](https://e.org)"
        );
    }

    #[test]
    fn only_inactive_svg_is_inlined() {
        let dir = std::env::temp_dir().join(format!("whitted-svg-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("a.svg");
        let chart =
            "<svg xmlns=\"http://www.w3.org/2000/svg\"><circle class=\"mark\" data-x=\"1\"/></svg>";
        std::fs::write(&file, chart).unwrap();
        assert!(inline_svg(&file, "c").unwrap().contains(chart));
        for active in [
            "<svg><script>alert(1)</script></svg>",
            "<svg><circle onclick = \"x()\"/></svg>",
            "<svg><a href=\"x\"><text>t</text></a></svg>",
        ] {
            std::fs::write(&file, active).unwrap();
            assert_eq!(inline_svg(&file, "c"), None, "{active}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_page_is_whole_and_needs_nothing_from_outside() {
        let body = markdown::to_html("## One\n\ntext\n\n### Two\n", &|_, _| None);
        let html = page("T <1>", &body);
        assert!(html.starts_with("<!DOCTYPE html>"));
        assert!(html.contains("<title>T &lt;1&gt;</title>"));
        assert!(html.contains("href=\"#one\"") && html.contains("class=\"l3\" href=\"#two\""));
        for remote in ["http:", "https:", "//cdn", "src=\"http"] {
            assert!(!html.contains(remote), "{remote}");
        }
    }
}
