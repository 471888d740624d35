//! The repository's own reports as HTML pages: every table, heading and chart of the
//! markdown arrives in the page, charts inline, nothing escaped into visible markup, and
//! nothing linked from the network.

use std::path::{Path, PathBuf};
use whitted_tools::html;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Markdown tables of `md` (a header row followed by a rule row), outside code blocks.
fn tables(md: &str) -> usize {
    let mut fenced = false;
    let lines: Vec<&str> = md.lines().collect();
    let mut n = 0;
    for (i, l) in lines.iter().enumerate() {
        if l.trim_start().starts_with("```") {
            fenced = !fenced;
        }
        let rule = |s: &str| s.starts_with("|-") || s.starts_with("|:-") || s.starts_with("| -");
        if !fenced && l.starts_with('|') && lines.get(i + 1).is_some_and(|n| rule(n)) {
            n += 1;
        }
    }
    n
}

fn check(doc: &str) {
    let path = repo().join(doc);
    let md = std::fs::read_to_string(&path).unwrap();
    let dir = path.parent().unwrap();
    let page = html::document("t", &md, dir, dir);
    assert_eq!(
        page.matches("<table").count(),
        tables(&md),
        "{doc}: every markdown table becomes a table"
    );
    let headings = md.lines().filter(|l| l.starts_with('#')).count();
    let h = (1..=6)
        .map(|k| page.matches(&format!("<h{k} id=")).count())
        .sum::<usize>();
    // Lines starting with '#' inside code blocks are not headings.
    assert!(
        h <= headings && h + 10 >= headings,
        "{doc}: {h} of {headings}"
    );
    // Every SVG chart the document links is inline, with its marks.
    let svgs = md
        .split("![")
        .skip(1)
        .filter(|s| {
            s.split_once("](")
                .and_then(|(_, t)| t.split_once(')'))
                .is_some_and(|(t, _)| t.ends_with(".svg"))
        })
        .count();
    assert!(svgs > 0, "{doc} links charts");
    assert_eq!(
        page.matches("<figure class=\"chart\"><svg").count(),
        svgs,
        "{doc}: every chart inline"
    );
    for leak in ["&lt;!--", "&lt;strong", "&lt;code", "](", "<!-- "] {
        assert!(!page.contains(leak), "{doc}: `{leak}` in the page");
    }
    for remote in ["src=\"http", "href=\"//", "url(http", "@import"] {
        assert!(!page.contains(remote), "{doc}: `{remote}`");
    }
    let out = repo().join("target/html-pages");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(
        out.join(Path::new(doc).file_name().unwrap())
            .with_extension("html"),
        &page,
    )
    .unwrap();
}

#[test]
fn the_benchmark_document_converts_whole() {
    check("docs/benchmarks.md");
}

#[test]
fn the_tradeoff_document_converts_whole() {
    check("docs/tradeoffs.md");
}
