//! The charts' SVG: one standalone element that parses as XML, safe to inline many times in a
//! page (no `id`, no `<style>`, no `<defs>`), with sizes that read at 100% and marks that carry
//! their data; on a figure built here and on the Pareto plots of a real quick sweep.

use std::path::PathBuf;
use whitted_tools::chart::{
    Axis, Bar, Bars, Figure, Layer, LegendEntry, Line, Panel, Point, Points, Rect, Rgb, Rule,
    RuleAt, Symbol,
};
use whitted_tools::tradeoff::report::pareto_figure;
use whitted_tools::tradeoff::sweep::{self, SweepOptions};

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("whitted-charts-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn number(n: roxmltree::Node, attr: &str) -> f64 {
    let v = n
        .attribute(attr)
        .unwrap_or_else(|| panic!("<{}> without {attr}", n.tag_name().name()));
    v.parse()
        .unwrap_or_else(|e| panic!("{attr}={v:?} is no plain number: {e}"))
}

/// Checks what every chart must be and returns the parsed document.
fn check(svg: &str) -> roxmltree::Document<'_> {
    let doc = roxmltree::Document::parse(svg).unwrap_or_else(|e| panic!("{e}\n{svg}"));
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    assert_eq!(
        root.tag_name().namespace(),
        Some("http://www.w3.org/2000/svg")
    );
    let (w, h) = (number(root, "width"), number(root, "height"));
    assert_eq!(
        root.attribute("viewBox"),
        Some(format!("0 0 {w} {h}").as_str())
    );
    assert!((900.0..=1100.0).contains(&w), "width {w}");
    assert!(!svg.contains("<style") && !svg.contains("<defs") && !svg.contains("<script"));
    for n in doc.descendants().filter(|n| n.is_element()) {
        assert!(
            n.attribute("id").is_none(),
            "an id on <{}>",
            n.tag_name().name()
        );
        if let Some(s) = n.attribute("font-size") {
            assert!(s.parse::<f64>().unwrap() >= 12.0, "font-size {s}");
        }
        if let Some(s) = n.attribute("stroke-width") {
            assert!(s.parse::<f64>().unwrap() >= 1.5, "stroke-width {s}");
        }
        if n.attribute("class") == Some("mark") {
            assert!(n.attribute("data-series").is_some());
            number(n, "data-x");
            number(n, "data-y");
            let title = n
                .children()
                .find(|c| c.has_tag_name("title"))
                .and_then(|t| t.text())
                .unwrap_or_default();
            assert!(!title.is_empty(), "a mark without a hover text");
            match n.tag_name().name() {
                "circle" => assert!(number(n, "r") >= 5.0),
                "rect" => assert!(number(n, "width") >= 5.0),
                other => panic!("a mark drawn as <{other}>"),
            }
        }
    }
    // A dashed line is one element, not one per dash.
    let dashed = doc
        .descendants()
        .filter(|n| n.attribute("stroke-dasharray").is_some())
        .count();
    assert!(dashed <= 64, "{dashed} dashed elements");
    doc
}

fn figure() -> Figure {
    let mark = |x: f64, y: f64, key: &str, label: Option<&str>| Point {
        x,
        y,
        key: Some(key.into()),
        hover: format!("{key}: {x}, {y}"),
        label: label.map(str::to_string),
        radius: 6.0,
    };
    Figure {
        width: 1000.0,
        title: r#"a <title> & "quotes""#.into(),
        notes: vec!["note & more".into()],
        panels: vec![
            Panel {
                title: Some("points".into()),
                x: Axis::log("triangles (log scale)", (500.0, 3e6)).counts(),
                y: Axis::linear("ns per ray", (0.0, 330.0)),
                height: 300.0,
                layers: vec![
                    Layer::Rule(Rule {
                        at: RuleAt::X(2e5),
                        label: "structures pass L2".into(),
                        colour: Rgb::grey(100),
                        below: false,
                        row: 0,
                    }),
                    Layer::Line(Line {
                        points: vec![(100.0, 10.0), (1e7, 400.0)],
                        colour: Rgb(31, 119, 180),
                        width: 1.5,
                        dashed: true,
                    }),
                    Layer::Points(Points {
                        series: "s<1>".into(),
                        colour: Rgb(31, 119, 180),
                        points: vec![
                            mark(1000.0, 100.0, "k<1>", Some("one")),
                            mark(1e5, 200.0, "k&2", Some("two")),
                            mark(0.0, 50.0, "off the axis", None),
                        ],
                    }),
                ],
                legend: vec![LegendEntry {
                    text: "s<1>: +1.0 ns/doubling".into(),
                    colour: Rgb(31, 119, 180),
                    symbol: Symbol::LineDot,
                }],
                legend_below: false,
            },
            Panel {
                x: Axis::categories("scene", vec!["bunny".into(), "a&b".into()]),
                y: Axis::linear("throughput (Mrays/s)", (0.0, 50.0)),
                height: 300.0,
                layers: vec![Layer::Bars(Bars {
                    series: "embree-medium".into(),
                    colour: Rgb(255, 127, 14),
                    slot: 0,
                    slots: 2,
                    bars: vec![Bar {
                        category: 1,
                        value: 41.25,
                        key: Some("a&b/embree-medium".into()),
                        hover: "a&b, embree-medium: 41.2 Mrays/s".into(),
                    }],
                })],
                legend: vec![LegendEntry {
                    text: "embree-medium".into(),
                    colour: Rgb(255, 127, 14),
                    symbol: Symbol::Swatch,
                }],
                ..Panel::default()
            },
        ],
    }
}

#[test]
fn a_figure_is_standalone_escaped_svg_whose_marks_carry_their_data() {
    let svg = figure().svg();
    assert!(
        svg.starts_with(r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 1000 "#),
        "{}",
        &svg[..100]
    );
    assert!(svg.contains("a &lt;title&gt; &amp; &quot;quotes&quot;"));
    let doc = check(&svg);
    let texts: Vec<&str> = doc.descendants().filter_map(|n| n.text()).collect();
    assert!(texts.contains(&r#"a <title> & "quotes""#), "{texts:?}");
    let marks: Vec<_> = doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("mark"))
        .collect();
    assert_eq!(marks.len(), 4);
    let keys: Vec<&str> = marks
        .iter()
        .filter_map(|n| n.attribute("data-key"))
        .collect();
    assert_eq!(keys, ["k<1>", "k&2", "off the axis", "a&b/embree-medium"]);
    assert_eq!(marks[0].attribute("data-series"), Some("s<1>"));
    // The data values, not pixels; a value the log axis cannot show keeps its value.
    assert_eq!(number(marks[1], "data-x"), 1e5);
    assert_eq!(number(marks[2], "data-x"), 0.0);
    assert_eq!(number(marks[3], "data-x"), 1.0);
    assert_eq!(number(marks[3], "data-y"), 41.25);
    // The log axis labels 1, 2, 5 per decade as counts; the linear one nice steps.
    for t in [
        "1k", "2k", "5k", "10k", "20k", "50k", "1M", "2M", "0", "50", "300",
    ] {
        assert!(texts.contains(&t), "tick {t} missing: {texts:?}");
    }
    // The cache line's label and the point labels are there, the unlabelled point has none.
    for t in ["structures pass L2", "one", "two"] {
        assert!(texts.contains(&t), "{t}");
    }
}

#[test]
fn a_figure_is_written_whole() {
    let dir = scratch("write");
    let f = figure();
    let path = dir.join("chart.svg");
    f.write(&path).unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap(), f.svg());
    // Only the file: no temporary left beside it.
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
    // Into a folder that does not exist: an error, and nothing written.
    assert!(f.write(&dir.join("missing").join("chart.svg")).is_err());
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn pareto_marks_carry_their_points_and_front_labels_keep_apart() {
    let mut s = whitted::scene::default_scene();
    s.camera.width = 32;
    s.camera.height = 32;
    let cache = scratch("sweep");
    // Tiny and quick: the marks' data and the labels' places are what is checked here.
    let mut opts = SweepOptions {
        quick: true,
        cache_dir: cache.clone(),
        threads: Some(2),
        ..SweepOptions::default()
    };
    (opts.width, opts.height, opts.runs) = (32, 32, 2);
    (opts.reference.spp, opts.reference.max_depth) = (16, 6);
    (opts.reference.area_samples, opts.reference.brute_up_to) = (8, 0);
    let r = sweep::run(&s, &opts, &|_| {}).unwrap();
    type Metric = fn(&whitted_tools::tradeoff::metrics::ImageError) -> f64;
    let metrics: [(&str, Metric); 2] = [("mean FLIP error", |e| e.flip), ("RMSE", |e| e.rmse)];
    for (name, metric) in metrics {
        let svg = pareto_figure(&r, "default: <Pareto> & co", name, &metric).svg();
        let doc = check(&svg);
        let marks: Vec<_> = doc
            .descendants()
            .filter(|n| n.attribute("class") == Some("mark"))
            .collect();
        assert_eq!(
            marks.len(),
            r.points.len(),
            "every point, on the front or not"
        );
        let mut boxes: Vec<Rect> = Vec::new();
        for m in &marks {
            let key = m.attribute("data-key").unwrap();
            let p = r.points.iter().find(|p| p.label() == key).unwrap();
            assert_eq!(number(*m, "data-x"), p.time(), "{key}");
            assert_eq!(number(*m, "data-y"), metric(&p.error), "{key}");
            assert_eq!(m.attribute("data-series"), Some(p.knob.name()));
            boxes.push(Rect::around(
                (number(*m, "cx"), number(*m, "cy")),
                number(*m, "r"),
            ));
        }
        // Front points are labelled once each, the others not at all.
        let front = r.pareto_front(metric);
        let mut labels: Vec<Rect> = Vec::new();
        for p in &r.points {
            let texts: Vec<_> = doc
                .descendants()
                .filter(|n| n.has_tag_name("text") && n.text() == Some(p.label().as_str()))
                .collect();
            let on_front = front.iter().any(|q| std::ptr::eq(*q, p));
            assert_eq!(texts.len(), usize::from(on_front), "{}", p.label());
            for t in texts {
                assert_eq!(t.attribute("text-anchor"), Some("start"));
                labels.push(Rect::of_text(
                    (number(t, "x"), number(t, "y")),
                    &p.label(),
                    number(t, "font-size"),
                ));
            }
        }
        assert_eq!(labels.len(), front.len());
        // By the estimated text widths, no front label touches another or any point.
        for (i, a) in labels.iter().enumerate() {
            for b in labels[i + 1..].iter().chain(&boxes) {
                assert!(!a.overlaps(b), "{name}: {a:?} overlaps {b:?}");
            }
        }
        // The noise floors are labelled in the plot.
        let texts: Vec<&str> = doc.descendants().filter_map(|n| n.text()).collect();
        assert!(texts.contains(&"as noisy as the reference"));
        assert!(texts.iter().any(|t| t.starts_with("noise floor")));
        assert!(texts.contains(&"default: <Pareto> & co"));
    }
    let _ = std::fs::remove_dir_all(cache);
}
