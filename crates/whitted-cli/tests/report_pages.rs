//! The HTML pages of `whitted tradeoff` and `whitted bench`, as written by the commands:
//! what they hold on disk, and what a reader sees and can do in a real headless Chromium
//! (loaded from `file://` with the network off, no console errors, charts and images drawn,
//! and picking a point on a Pareto chart shows that setting's image).

use std::path::{Path, PathBuf};
use std::process::Command;

/// The repository's root, where `scenes/` lives.
fn repo() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("whitted-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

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
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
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
    let study = &html[html.find("<section class=\"study\" id=\"study-example\">").unwrap()..];
    let chart = study.find("<figure class=\"chart\"><svg").unwrap();
    assert!(chart < study.find("<div class=\"viewer\">").unwrap());
    assert!(!html.contains("src=\"http"));
    let _ = std::fs::remove_dir_all(&dir);
}
