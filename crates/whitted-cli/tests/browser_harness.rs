//! The browser harness (`tests/browser`) on small pages of its own, in a real headless
//! Chromium: each check it offers is shown to pass on a page that should pass it and to
//! fail on one that should not.
//!
//! - A click through `click_selector` on an inline SVG circle runs the page's own listener:
//!   an `<img>` beside it switches between two PNGs, in its `src` and in the screenshot's
//!   pixels; a click beside the circle changes nothing; hover enters and leaves.
//! - `console.error`, an uncaught exception, a missing relative image and a request to the
//!   network all show in `errors()`, so does a dialog (accepted at once); a good page has
//!   none. A script that never finishes fails after the time-out.
//! - The network is off: a page's request to a server on this machine never reaches it,
//!   and does once the network is switched on.
//! - A page's screenshot is not blank, a plain white page's is; element screenshots follow
//!   scrolling; `save_screenshot` writes the viewport as a PNG.
//!
//! One browser serves all the pages (its start takes seconds). Without Chromium the test
//! skips with a note; `WHITTED_REQUIRE_CHROMIUM=1` (as `.ci/run` sets it) makes that a
//! failure.

mod browser;

use std::io::{Read, Write};
use std::net::TcpListener;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;

use anyhow::Result;
use browser::{crop, distinct_colours, is_blank, Browser, Rect, TempDir};
use image::{Rgba, RgbaImage};
use serde_json::json;

const RED: Rgba<u8> = Rgba([255, 0, 0, 255]);
const BLUE: Rgba<u8> = Rgba([0, 0, 255, 255]);
const WHITE: Rgba<u8> = Rgba([255, 255, 255, 255]);

/// Writes a `w` × `h` PNG of one colour.
fn png(path: &Path, w: u32, h: u32, c: Rgba<u8>) {
    RgbaImage::from_pixel(w, h, c).save(path).unwrap();
}

/// Writes `body` as a page (with a white, margin-free body) and returns its path.
fn page(dir: &Path, name: &str, body: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    let html = format!(
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>{name}</title>\
         <style>body {{ margin: 0; background: #fff; }}</style></head><body>{body}</body></html>"
    );
    std::fs::write(&p, html).unwrap();
    p
}

/// Whether every pixel of `img` is `c`.
fn all(img: &RgbaImage, c: Rgba<u8>) -> bool {
    img.pixels().all(|p| *p == c)
}

/// The image's rectangle in the click page: 40 × 40 at (100, 20).
const SHOWN: Rect = Rect {
    x: 100.0,
    y: 20.0,
    width: 40.0,
    height: 40.0,
};

const CLICK_PAGE: &str = r##"
<svg width="80" height="80" style="position:absolute; left:0; top:0">
  <circle class="mark" data-key="a" cx="40" cy="40" r="20" fill="#333"/>
</svg>
<img id="shown" src="red.png" style="position:absolute; left:100px; top:20px; width:40px; height:40px">
<p id="hover" style="position:absolute; left:0; top:100px">none</p>
<div id="lid" style="position:absolute; left:300px; top:0; width:50px; height:50px; background:#0f0"></div>
<div id="under" style="position:absolute; left:310px; top:10px; width:10px; height:10px; z-index:-1"></div>
<script>
  const mark = document.querySelector('.mark');
  const img = document.getElementById('shown');
  mark.addEventListener('click', () => {
    img.src = img.getAttribute('src') === 'red.png' ? 'blue.png' : 'red.png';
  });
  mark.addEventListener('mouseenter', () => { document.getElementById('hover').textContent = 'in'; });
  mark.addEventListener('mouseleave', () => { document.getElementById('hover').textContent = 'out'; });
</script>"##;

fn clicks_and_pixels(chromium: &mut Browser, dir: &Path) -> Result<()> {
    png(&dir.join("red.png"), 40, 40, RED);
    png(&dir.join("blue.png"), 40, 40, BLUE);
    let path = page(dir, "click.html", CLICK_PAGE);
    let mut p = chromium.open(&path, 400, 200)?;
    let src = "document.getElementById('shown').getAttribute('src')";
    assert_eq!(p.eval(src)?, "red.png");
    // Exact colours: the PNGs carry no colour profile, so they are sRGB on an sRGB page.
    assert!(all(&crop(&p.screenshot()?, SHOWN), RED));

    let hover = "document.getElementById('hover').textContent";
    assert_eq!(p.eval(hover)?, "none");
    p.hover_selector(".mark")?;
    assert_eq!(p.eval(hover)?, "in");
    p.move_mouse(390.0, 190.0)?;
    assert_eq!(p.eval(hover)?, "out");

    p.click_selector(".mark")?;
    assert_eq!(p.eval(src)?, "blue.png");
    let shot = p.screenshot()?;
    assert!(
        all(&crop(&shot, SHOWN), BLUE),
        "after the click the image is blue"
    );
    assert!(
        !is_blank(&shot),
        "the page draws a circle and an image on white"
    );

    // Inside the SVG's box but outside the circle: the listener does not fire.
    p.click_at(5.0, 5.0)?;
    assert_eq!(p.eval(src)?, "blue.png");
    assert!(all(&crop(&p.screenshot()?, SHOWN), BLUE));
    p.click_selector(r#".mark[data-key="a"]"#)?;
    assert_eq!(p.eval(src)?, "red.png");
    assert!(all(&crop(&p.screenshot()?, SHOWN), RED));

    let e = p.click_selector(".nothing").unwrap_err();
    assert!(format!("{e:#}").contains("no element matches"), "{e:#}");
    let e = p.click_selector("#under").unwrap_err();
    assert!(format!("{e:#}").contains("covered by"), "{e:#}");

    assert_eq!(p.errors(), Vec::<String>::new());
    assert_eq!(p.broken_images()?, Vec::<String>::new());
    let requests = p.requests();
    assert_eq!(
        requests.len(),
        3,
        "the page and its two images: {requests:?}"
    );
    assert!(
        requests.iter().all(|u| u.starts_with("file:")),
        "{requests:?}"
    );
    Ok(())
}

/// Opens the page `name` made of `body` and checks that it has one error, which starts with
/// `start` and ends with `end`.
fn one_error<'b>(
    chromium: &'b mut Browser,
    dir: &Path,
    (name, body): (&str, &str),
    (start, end): (&str, &str),
) -> Result<browser::Page<'b>> {
    let mut p = chromium.open(&page(dir, name, body), 200, 100)?;
    let errors = p.errors();
    assert_eq!(errors.len(), 1, "{errors:?}");
    assert!(
        errors[0].starts_with(start) && errors[0].ends_with(end),
        "{errors:?}"
    );
    Ok(p)
}

fn errors_are_recorded(chromium: &mut Browser, dir: &Path) -> Result<()> {
    let console = (
        "console.html",
        "<script>console.error('bad thing', 42)</script>",
    );
    let said = ("console.error: bad thing 42 (file:", "console.html:1)");
    drop(one_error(chromium, dir, console, said)?);

    let throws = (
        "throws.html",
        "<p>x</p>\n<script>\nthrow new Error('boom')</script>",
    );
    let said = ("uncaught exception: Error: boom", "throws.html:3)");
    let mut p = one_error(chromium, dir, throws, said)?;
    // A script that throws in eval is an error with its text; a promise is awaited.
    let e = p.eval("null.x").unwrap_err();
    assert!(format!("{e:#}").contains("TypeError"), "{e:#}");
    assert_eq!(
        p.eval("new Promise(r => setTimeout(() => r([1, 'a']), 10))")?,
        json!([1, "a"])
    );
    assert_eq!(p.eval("undefined")?, serde_json::Value::Null);
    // A script that never finishes is an error after the time-out, and the page still works.
    p.set_timeout(Duration::from_secs(1));
    let e = p.eval("new Promise(() => {})").unwrap_err();
    let e = format!("{e:#}");
    assert!(
        e.contains("did not answer Runtime.evaluate within 1.0 s"),
        "{e}"
    );
    p.set_timeout(browser::TIMEOUT);
    assert_eq!(p.eval("1 + 1")?, 2);
    drop(p);

    // A dialog would wait for a user: it is accepted at once, and recorded.
    let alert = (
        "alert.html",
        "<script>alert('hello')</script><p id=after>after</p>",
    );
    let said = ("a dialog opened (alert): ", "): hello");
    let mut p = one_error(chromium, dir, alert, said)?;
    let after = p.eval("document.getElementById('after').textContent")?;
    assert_eq!(after, "after");
    drop(p);

    let path = page(dir, "missing.html", r#"<img src="missing.png">"#);
    let mut p = chromium.open(&path, 200, 100)?;
    let errors = p.errors();
    assert!(
        errors.iter().any(|e| e.starts_with("failed to load file:")
            && e.contains("/missing.png: net::ERR_FILE_NOT_FOUND")),
        "{errors:?}"
    );
    let broken = p.broken_images()?;
    assert!(
        broken.len() == 1 && broken[0].ends_with("/missing.png"),
        "{broken:?}"
    );
    drop(p);

    let path = page(
        dir,
        "remote.html",
        r#"<img src="http://example.com/x.png">"#,
    );
    let mut p = chromium.open(&path, 200, 100)?;
    let requests = p.requests();
    assert!(
        requests.iter().any(|u| u == "http://example.com/x.png"),
        "{requests:?}"
    );
    let errors = p.errors();
    assert!(
        errors.iter().any(|e| e == "failed to load http://example.com/x.png: net::ERR_INTERNET_DISCONNECTED"),
        "{errors:?}"
    );
    Ok(())
}

/// A server on this machine that answers every request with a tiny PNG and counts the
/// connections it accepted; it stops on drop.
struct Server {
    port: u16,
    connections: Arc<AtomicUsize>,
    stop: Arc<AtomicBool>,
}

impl Server {
    fn start(png_bytes: Vec<u8>) -> Server {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        listener.set_nonblocking(true).unwrap();
        let port = listener.local_addr().unwrap().port();
        let connections = Arc::new(AtomicUsize::new(0));
        let stop = Arc::new(AtomicBool::new(false));
        let (n, halt) = (connections.clone(), stop.clone());
        std::thread::spawn(move || {
            while !halt.load(Ordering::Relaxed) {
                let Ok((mut s, _)) = listener.accept() else {
                    std::thread::sleep(Duration::from_millis(20));
                    continue;
                };
                n.fetch_add(1, Ordering::Relaxed);
                let _ = s.set_nonblocking(false);
                let _ = s.set_read_timeout(Some(Duration::from_secs(5)));
                let mut buf = [0u8; 4096];
                let _ = s.read(&mut buf);
                let head = format!(
                    "HTTP/1.1 200 OK\r\nContent-Type: image/png\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
                    png_bytes.len()
                );
                let _ = s.write_all(head.as_bytes());
                let _ = s.write_all(&png_bytes);
            }
        });
        Server {
            port,
            connections,
            stop,
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

fn network_is_off(chromium: &mut Browser, dir: &Path) -> Result<()> {
    let img = dir.join("served.png");
    png(&img, 4, 4, BLUE);
    let server = Server::start(std::fs::read(&img)?);
    let url = format!("http://127.0.0.1:{}/x.png", server.port);
    let path = page(dir, "local.html", &format!(r#"<img id="i" src="{url}">"#));
    let mut p = chromium.open(&path, 200, 100)?;
    assert!(p.requests().contains(&url));
    let errors = p.errors();
    assert!(
        errors
            .iter()
            .any(|e| e.starts_with(&format!("failed to load {url}: "))),
        "{errors:?}"
    );
    assert_eq!(
        server.connections.load(Ordering::Relaxed),
        0,
        "offline, nothing reaches the server"
    );
    // The same page with the network on: the request does reach it and the image loads.
    p.set_offline(false)?;
    p.navigate(&browser::file_url(&path)?)?;
    assert!(server.connections.load(Ordering::Relaxed) >= 1);
    assert_eq!(p.eval("document.getElementById('i').naturalWidth")?, 4);
    Ok(())
}

fn screenshots(chromium: &mut Browser, dir: &Path) -> Result<()> {
    let path = page(dir, "white.html", "");
    let mut p = chromium.open(&path, 120, 80)?;
    let shot = p.screenshot()?;
    assert_eq!(shot.dimensions(), (120, 80));
    assert!(is_blank(&shot) && all(&shot, WHITE));
    let saved = dir.join("white-shot.png");
    p.save_screenshot(&saved)?;
    assert_eq!(image::open(&saved)?.to_rgba8(), shot);
    assert!(!dir.join("white-shot.png.partial").exists());
    drop(p);

    // One text line: not blank, and more colours than the two of a flat drawing (antialiasing).
    let path = page(dir, "text.html", "<p style=\"margin:8px\">whitted</p>");
    let mut p = chromium.open(&path, 120, 80)?;
    let shot = p.screenshot()?;
    assert!(!is_blank(&shot) && distinct_colours(&shot) > 2);
    drop(p);

    // An element far below the fold: scrolled into view and cropped to its own pixels.
    let body = r#"<div style="height:2000px"></div>
        <div id="far" style="width:30px; height:20px; background:#0000ff"></div>
        <img src="data:image/png;base64,iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mP8z8DwHwAFBQIAX8jx0gAAAABJRU5ErkJggg==">"#;
    let path = page(dir, "tall.html", body);
    let mut p = chromium.open(&path, 120, 80)?;
    let far = p.screenshot_selector("#far")?;
    assert_eq!(far.dimensions(), (30, 20));
    assert!(all(&far, BLUE));
    let requests = p.requests();
    assert!(
        requests
            .iter()
            .all(|u| u.starts_with("file:") || u.starts_with("data:")),
        "{requests:?}"
    );
    assert_eq!(p.errors(), Vec::<String>::new());
    Ok(())
}

#[test]
fn harness_in_a_real_chromium() -> Result<()> {
    let Some(mut chromium) = Browser::launch() else {
        return Ok(());
    };
    eprintln!(
        "browser: {} ({})",
        chromium.version(),
        chromium.executable().display()
    );
    let dir = TempDir::new("browser-harness")?;
    clicks_and_pixels(&mut chromium, dir.path())?;
    errors_are_recorded(&mut chromium, dir.path())?;
    network_is_off(&mut chromium, dir.path())?;
    screenshots(&mut chromium, dir.path())?;
    Ok(())
}

/// How the browser is found, with no browser involved.
#[test]
fn finding_the_browser() -> Result<()> {
    let dir = TempDir::new("browser-find")?;
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty)?;
    let e = browser::find_chromium_in(None, empty.as_os_str()).unwrap_err();
    assert!(
        e.contains("chromium, chromium-browser, google-chrome"),
        "{e}"
    );

    let bin = dir.path().join("bin");
    std::fs::create_dir(&bin)?;
    let fake = bin.join("chromium-browser");
    // A browser that says something and exits at once, as a broken installation would.
    std::fs::write(
        &fake,
        "#!/bin/sh\necho 'fake browser: cannot start' >&2\nexit 3\n",
    )?;
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755))?;
    let path = std::env::join_paths([empty.clone(), bin.clone()])?;
    assert_eq!(browser::find_chromium_in(None, &path), Ok(fake.clone()));
    // WHITTED_CHROMIUM, when set, is the only place looked at.
    let e = browser::find_chromium_in(Some(dir.path().join("nope").into()), &path).unwrap_err();
    assert!(
        e.contains("WHITTED_CHROMIUM=") && e.contains("not an executable file"),
        "{e}"
    );
    assert_eq!(
        browser::find_chromium_in(Some(fake.clone().into()), empty.as_os_str()),
        Ok(fake.clone())
    );

    let e = Browser::start(&fake)
        .err()
        .expect("the fake browser does not start");
    let e = format!("{e:#}");
    assert!(
        e.contains("exited") && e.contains("fake browser: cannot start"),
        "{e}"
    );
    Ok(())
}
