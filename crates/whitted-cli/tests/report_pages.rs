//! The HTML pages of `whitted tradeoff` and `whitted bench`, as written by the commands:
//! what they hold on disk, and what a reader sees and can do in a real headless Chromium
//! (loaded from `file://` with the network off, no console errors, charts and images drawn,
//! picking a point on a Pareto chart shows that setting's image, hovering a chart's mark
//! shows its values, a table sorts by its header).
//!
//! The browser tests skip with a note without Chromium (`bash scripts/install-deps
//! --chromium` installs it); `WHITTED_REQUIRE_CHROMIUM=1`, as `.ci/run` sets it, makes that a
//! failure. The screenshots under `docs/screenshots/` come from the ignored test
//! `docs_screenshots` (`cargo test --release -p whitted-cli --test report_pages --
//! --ignored`), which reads the repository's own pages.

mod browser;
mod support;

use browser::{is_blank, Browser, Page};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;
use support::{quick_series_bench, repo, scratch, succeeded};

/// The labels (`knob=value`) of a sweep's points, from its CSV (without the reference's own
/// rows).
fn labels(csv: &Path) -> Vec<String> {
    std::fs::read_to_string(csv)
        .unwrap()
        .lines()
        .skip(1)
        .filter(|l| !l.starts_with("reference,"))
        .map(|l| {
            let mut f = l.split(',');
            format!("{}={}", f.next().unwrap(), f.next().unwrap())
        })
        .collect()
}

/// The values of `"name":"…"` in `json`, in order.
fn string_fields(json: &str, name: &str) -> Vec<String> {
    let pat = format!("\"{name}\":\"");
    json.split(&pat)
        .skip(1)
        .map(|s| s[..s.find('"').unwrap()].to_string())
        .collect()
}

/// A quick sweep of the example scene with its page beside the document.
fn quick_tradeoff(dir: &Path) -> PathBuf {
    let out = Command::new(env!("CARGO_BIN_EXE_whitted"))
        .arg("tradeoff")
        .arg(repo().join("scenes/example.toml"))
        .args(["--quick", "--runs", "1", "--size", "96"])
        .args(["--reference-spp", "64", "--reference-area-samples", "4"])
        .arg("--cache-dir")
        .arg(dir.join("cache"))
        .arg("--out")
        .arg(dir.join("tradeoffs"))
        .arg("--doc")
        .arg(dir.join("tradeoffs.md"))
        .output()
        .unwrap();
    succeeded(&out);
    dir.join("tradeoffs.html")
}

#[test]
fn the_tradeoff_page_holds_every_point_with_its_images() {
    let dir = scratch("tradeoff-page");
    let page = quick_tradeoff(&dir);
    let html = std::fs::read_to_string(&page).unwrap();
    let scene = dir.join("tradeoffs/example");
    let data = &html[html.find("class=\"viewer-data\">").unwrap()..];
    let data = &data[..data.find("</script>").unwrap()];
    // One entry per measured point, in the CSV's order, each with both images on disk.
    let keys = string_fields(data, "key");
    assert_eq!(keys, labels(&scene.join("sweep.csv")));
    let images: Vec<String> = string_fields(data, "image")
        .into_iter()
        .chain(string_fields(data, "flip_image"))
        .collect();
    assert_eq!(images.len(), 2 * keys.len());
    for img in &images {
        assert!(img.starts_with("tradeoffs/example/points/"), "{img}");
        assert!(dir.join(img).is_file(), "{img} missing");
    }
    assert!(scene.join("points/reference.jpg").is_file());
    // The Pareto chart is inline, inside the scene's study section, before its viewer.
    let study = &html[html
        .find("<section class=\"study\" id=\"study-example\">")
        .unwrap()..];
    let chart = study.find("<figure class=\"chart\"><svg").unwrap();
    assert!(chart < study.find("<div class=\"viewer\">").unwrap());
    assert!(!html.contains("src=\"http"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Asserts what every page must show: no error of any kind, nothing but local files asked
/// for, every image decoded.
fn assert_clean(p: &mut Page) {
    assert_eq!(p.errors(), Vec::<String>::new(), "errors on the page");
    for url in p.requests() {
        assert!(
            url.starts_with("file:") || url.starts_with("data:"),
            "the page asked for {url}"
        );
    }
    assert_eq!(p.broken_images().unwrap(), Vec::<String>::new());
}

/// `js` evaluated to a string.
fn text(p: &mut Page, js: &str) -> String {
    match p.eval(js).unwrap() {
        Value::String(s) => s,
        v => panic!("{js} gave {v}"),
    }
}

#[test]
fn in_a_browser_picking_a_point_shows_that_setting() {
    let Some(mut b) = Browser::launch() else {
        return;
    };
    let dir = scratch("tradeoff-browser");
    let page = quick_tradeoff(&dir);
    let mut p = b.open(&page, 1400, 1000).unwrap();
    assert_clean(&mut p);
    let study = "#study-example";
    let viewer = format!("{study} .viewer");
    let shown = |p: &mut Page| {
        text(
            p,
            &format!("document.querySelector('{viewer}').dataset.shown"),
        )
    };
    let test_src = |p: &mut Page| {
        text(
            p,
            &format!("document.querySelector('{viewer} .panels img.test').src"),
        )
    };
    let flip_src = |p: &mut Page| {
        text(
            p,
            &format!("document.querySelector('{viewer} img.flip').src"),
        )
    };
    // The chart and the three panels are drawn.
    let chart = p
        .screenshot_selector(&format!("{study} figure.chart svg"))
        .unwrap();
    assert!(!is_blank(&chart), "the chart is blank");
    for img in ["img.test", "img.reference", "img.flip"] {
        let shot = p
            .screenshot_selector(&format!("{viewer} .panels {img}"))
            .unwrap();
        assert!(!is_blank(&shot), "{img} is blank");
    }
    // The scene's own settings are shown first.
    assert_eq!(shown(&mut p), "base=scene");
    let before = p
        .screenshot_selector(&format!("{viewer} .panels img.test"))
        .unwrap();
    let (src0, flip0) = (test_src(&mut p), flip_src(&mut p));
    // A click on the chart's point of 1 spp (a real mouse event at its centre) shows it.
    p.click_selector(&format!("{study} .mark[data-key='spp=1']"))
        .unwrap();
    p.settle().unwrap();
    assert_eq!(shown(&mut p), "spp=1");
    let (src1, flip1) = (test_src(&mut p), flip_src(&mut p));
    assert!(src1.ends_with("/points/01-spp_1.jpg"), "{src1}");
    assert!(src1 != src0 && flip1 != flip0);
    let after = p
        .screenshot_selector(&format!("{viewer} .panels img.test"))
        .unwrap();
    assert_ne!(before, after, "the shown image's pixels did not change");
    let info = text(
        &mut p,
        &format!("document.querySelector('{viewer} .info').textContent"),
    );
    assert!(info.starts_with("spp=1") && info.contains("FLIP"), "{info}");
    assert_eq!(
        text(&mut p, "location.hash"),
        "#example%3Aspp%3D1",
        "the pick is kept in the address"
    );
    assert_eq!(
        text(
            &mut p,
            &format!("document.querySelector('{study} .mark.selected').dataset.key")
        ),
        "spp=1"
    );
    // Hovering another point previews it; leaving the chart's points goes back to the pick.
    p.hover_selector(&format!("{study} .mark[data-key='spp=16']"))
        .unwrap();
    assert_eq!(shown(&mut p), "spp=16");
    p.hover_selector(&format!("{viewer} .info")).unwrap();
    assert_eq!(shown(&mut p), "spp=1");
    // The points' table sorts its settings with their numbers as numbers.
    p.eval(&format!(
        "document.querySelector('{study} tr[data-key]').closest('table').tHead.rows[0].cells[0].setAttribute('data-sort-test', '')"
    ))
    .unwrap();
    p.click_selector("th[data-sort-test]").unwrap();
    let order: Vec<String> = serde_json::from_value(
        p.eval(&format!(
            "Array.from(document.querySelectorAll('{study} tr[data-key]')).map(r => r.dataset.key)"
        ))
        .unwrap(),
    )
    .unwrap();
    let at = |k: &str| order.iter().position(|x| x == k).unwrap();
    assert!(
        at("spp=1") < at("spp=4") && at("spp=4") < at("spp=16"),
        "{order:?}"
    );
    // A row of the points' table picks its setting too.
    p.click_selector(&format!("{study} tr[data-key='depth=0']"))
        .unwrap();
    assert_eq!(shown(&mut p), "depth=0");
    // The slider shows the setting over the reference, and moves.
    p.click_selector(&format!("{viewer} button[data-mode='slider']"))
        .unwrap();
    let hidden = |p: &mut Page, css: &str| {
        p.eval(&format!("document.querySelector('{viewer} {css}').hidden"))
            .unwrap()
    };
    assert_eq!(hidden(&mut p, ".slider"), Value::Bool(false));
    assert_eq!(hidden(&mut p, ".panels"), Value::Bool(true));
    let slider = p.screenshot_selector(&format!("{viewer} .slider")).unwrap();
    assert!(!is_blank(&slider));
    // A real click on the range control, a fifth of the way along, moves the line there.
    let r = p.rect(&format!("{viewer} .slider input")).unwrap();
    p.click_at(r.x + 0.2 * r.width, r.y + r.height / 2.0)
        .unwrap();
    let width = text(
        &mut p,
        &format!("document.querySelector('{viewer} .slider .over').style.width"),
    );
    let percent: f64 = width.trim_end_matches('%').parse().unwrap();
    // The thumb's own width keeps a click from landing exactly on its value.
    assert!((10.0..=30.0).contains(&percent), "{width}");
    assert_clean(&mut p);
    // A pick written into the address (as a shared link carries it) is shown.
    p.eval("location.hash = '#example%3Amodel%3Dblinn'")
        .unwrap();
    p.settle().unwrap();
    assert_eq!(shown(&mut p), "model=blinn");
    assert_clean(&mut p);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A quick bench (the scattered series at two sizes) with its page beside the document.
fn quick_bench(dir: &Path) -> PathBuf {
    let doc = dir.join("bench.md");
    std::fs::write(
        &doc,
        "# Bench\n\n<!-- BEGIN RESULTS -->\n<!-- END RESULTS -->\n",
    )
    .unwrap();
    let out = quick_series_bench(dir, "embree-low,obvhs-bvh2-fastest")
        .arg("--doc")
        .arg(&doc)
        .output()
        .unwrap();
    succeeded(&out);
    dir.join("bench.html")
}

/// Marks the first table with at least three rows and a column of numbers only
/// (`data-test` on the table, `data-test-col` on that column's header) and returns the
/// column's index.
const MARK_NUMERIC_COLUMN: &str = "(() => {
  for (const t of document.querySelectorAll('table.sortable')) {
    const rows = Array.from(t.tBodies[0].rows);
    if (rows.length < 3) continue;
    const heads = t.tHead.rows[0].cells;
    for (let k = 0; k < heads.length; k++) {
      const v = rows.map(r => parseFloat(r.cells[k].textContent));
      if (v.every(Number.isFinite) && new Set(v).size > 1) {
        t.setAttribute('data-test', '');
        heads[k].setAttribute('data-test-col', '');
        return k;
      }
    }
  }
  return -1;
})()";

#[test]
fn in_a_browser_the_bench_page_shows_values_on_hover_and_sorts() {
    let Some(mut b) = Browser::launch() else {
        return;
    };
    let dir = scratch("bench-browser");
    let page = quick_bench(&dir);
    let mut p = b.open(&page, 1400, 1000).unwrap();
    assert_clean(&mut p);
    let chart = p.screenshot_selector("figure.chart svg").unwrap();
    assert!(!is_blank(&chart), "the chart is blank");
    // Hovering a chart's mark shows its values at once, beside the pointer.
    p.hover_selector("figure.chart .mark").unwrap();
    assert_eq!(
        text(
            &mut p,
            "getComputedStyle(document.getElementById('tip')).display"
        ),
        "block"
    );
    let tip = text(&mut p, "document.getElementById('tip').textContent");
    let title = text(
        &mut p,
        "document.querySelector('figure.chart .mark title').textContent",
    );
    assert!(!tip.is_empty());
    assert_eq!(tip, title);
    // A click on a header sorts its column up, a second one down.
    let k = p.eval(MARK_NUMERIC_COLUMN).unwrap().as_i64().unwrap();
    assert!(k >= 0, "no table with a column of numbers");
    let column = format!(
        "Array.from(document.querySelector('table[data-test]').tBodies[0].rows).map(r => parseFloat(r.cells[{k}].textContent))"
    );
    let values =
        |p: &mut Page| -> Vec<f64> { serde_json::from_value(p.eval(&column).unwrap()).unwrap() };
    let original = values(&mut p);
    p.click_selector("th[data-test-col]").unwrap();
    let up = values(&mut p);
    assert!(up.windows(2).all(|w| w[0] <= w[1]), "{up:?}");
    p.click_selector("th[data-test-col]").unwrap();
    let down = values(&mut p);
    assert!(down.windows(2).all(|w| w[0] >= w[1]), "{down:?}");
    let mut sorted = original.clone();
    sorted.sort_by(f64::total_cmp);
    assert_eq!(up, sorted, "sorting keeps every row");
    assert_clean(&mut p);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Writes the screenshots of the repository's own pages into `docs/screenshots/`: the
/// tradeoff page with a point picked on the Cornell box's chart, and the benchmark page with
/// the value of a bar of its throughput chart shown. Run on purpose (it changes files under `docs/`).
#[test]
#[ignore = "writes docs/screenshots; run with --ignored after regenerating the pages"]
fn docs_screenshots() {
    let Some(mut b) = Browser::launch() else {
        return;
    };
    let docs = repo().join("docs");
    let shots = docs.join("screenshots");
    std::fs::create_dir_all(&shots).unwrap();
    let mut p = b.open(&docs.join("tradeoffs.html"), 1480, 940).unwrap();
    assert_clean(&mut p);
    // A point of the spp line that no other point covers (equal settings of two knobs draw
    // on top of each other), marked for the click.
    let picked = p
        .eval(
            "(() => {
              document.querySelector('#study-cornell_box figure.chart').scrollIntoView();
              for (const key of ['spp=64', 'spp=32', 'spp=128', 'spp=8']) {
                const m = document.querySelector(`#study-cornell_box .mark[data-key='${key}']`);
                const r = m.getBoundingClientRect();
                if (document.elementFromPoint(r.x + r.width / 2, r.y + r.height / 2) === m) {
                  m.setAttribute('data-shot', '');
                  return key;
                }
              }
              return null;
            })()",
        )
        .unwrap();
    assert!(picked.is_string(), "every spp point is covered by another");
    p.click_selector("#study-cornell_box .mark[data-shot]")
        .unwrap();
    p.eval("document.querySelector('#study-cornell_box figure.chart').scrollIntoView({block: 'start', inline: 'nearest'})")
        .unwrap();
    p.settle().unwrap();
    p.save_screenshot(&shots.join("tradeoffs.png")).unwrap();
    drop(p);
    let mut p = b.open(&docs.join("benchmarks.html"), 1480, 940).unwrap();
    assert_clean(&mut p);
    // The camera rays' throughput chart, the value of a bar shown.
    p.eval(
        "(() => {
          const fig = Array.from(document.querySelectorAll('figure.chart'))
            .find(f => f.querySelector('figcaption').textContent === 'throughput_camera');
          fig.scrollIntoView({block: 'start', inline: 'nearest'});
          const marks = fig.querySelectorAll('.mark');
          marks[21].setAttribute('data-shot', '');
        })()",
    )
    .unwrap();
    p.hover_selector(".mark[data-shot]").unwrap();
    p.settle().unwrap();
    p.save_screenshot(&shots.join("benchmarks.png")).unwrap();
}
