//! One open tab: navigation, scripts, the page's log, real mouse input, screenshots, and
//! the pixel helpers that tests judge screenshots with.

use std::fs;
use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::{anyhow, bail, Context, Result};
use base64::Engine;
use image::RgbaImage;
use serde_json::{json, Value};

use super::events::PageLog;
use super::Browser;

/// A viewport rectangle in CSS pixels (= screenshot pixels).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    pub x: f64,
    pub y: f64,
    pub width: f64,
    pub height: f64,
}

impl Rect {
    pub fn centre(&self) -> (f64, f64) {
        (self.x + self.width / 2.0, self.y + self.height / 2.0)
    }
}

/// The script that waits for every `<img>` to be decoded (or to have failed) and for two
/// frames to be drawn, so that a screenshot shows what the page now says.
const SETTLE: &str = "(async () => {
  await Promise.all(Array.from(document.images, img => img.decode().catch(() => null)));
  await new Promise(done => requestAnimationFrame(() => requestAnimationFrame(done)));
  return true;
})()";

/// One open tab, attached through its own session; closed on drop.
pub struct Page<'b> {
    pub(super) browser: &'b mut Browser,
    pub(super) session: String,
    pub(super) target: String,
    pub(super) log: PageLog,
}

impl Page<'_> {
    /// Takes this session's events into the log (others stay for their pages).
    fn absorb(&mut self) {
        let events = std::mem::take(&mut self.browser.cdp().events);
        let (mine, rest): (Vec<Value>, Vec<Value>) = events
            .into_iter()
            .partition(|e| e["sessionId"].as_str() == Some(self.session.as_str()));
        self.browser.cdp().events = rest;
        for e in mine {
            self.log
                .record(e["method"].as_str().unwrap_or(""), &e["params"]);
        }
    }

    /// A command in this page's session.
    pub(super) fn cmd(&mut self, method: &str, params: Value) -> Result<Value> {
        let session = self.session.clone();
        let timeout = self.browser.timeout;
        let r = self
            .browser
            .cdp()
            .call(Some(&session), method, params, timeout);
        self.absorb();
        r.map_err(|e| anyhow!("{e:#}; {}", self.browser.log_tail()))
    }

    /// Turns the emulated network off (as [`Browser::open`] does) or on: offline, every
    /// request that is not `file:` or `data:` fails.
    pub fn set_offline(&mut self, offline: bool) -> Result<()> {
        let params = json!({
            "offline": offline,
            "latency": 0,
            "downloadThroughput": -1,
            "uploadThroughput": -1,
        });
        self.cmd("Network.emulateNetworkConditions", params)
            .map(drop)
    }

    /// Loads `url` in this tab and waits for its `load` event and decoded images.
    pub fn navigate(&mut self, url: &str) -> Result<()> {
        let r = self.cmd("Page.navigate", json!({ "url": url }))?;
        if let Some(e) = r["errorText"].as_str().filter(|e| !e.is_empty()) {
            bail!("navigating to {url} failed: {e}");
        }
        let loader = r["loaderId"].as_str().unwrap_or("").to_string();
        let timeout = self.browser.timeout;
        let deadline = Instant::now() + timeout;
        while !self.log.loaded.contains(&loader) {
            if !self.browser.cdp().pump(deadline)? {
                bail!(
                    "{url} did not finish loading within {:.1} s; {}",
                    timeout.as_secs_f64(),
                    self.browser.log_tail()
                );
            }
            self.absorb();
        }
        self.settle()
    }

    /// How long one command or page load may take from now on (for the whole browser).
    pub fn set_timeout(&mut self, timeout: Duration) {
        self.browser.set_timeout(timeout);
    }

    /// The `src` of every `<img>` that has no picture: failed to load, or still loading.
    pub fn broken_images(&mut self) -> Result<Vec<String>> {
        let js = "Array.from(document.images)
            .filter(i => !i.complete || i.naturalWidth === 0).map(i => i.src)";
        let v = self.eval(js)?;
        Ok(v.as_array()
            .into_iter()
            .flatten()
            .filter_map(|u| u.as_str().map(str::to_string))
            .collect())
    }

    /// Waits for pending images to decode and two frames to be drawn.
    pub fn settle(&mut self) -> Result<()> {
        self.eval(SETTLE).map(drop)
    }

    /// Runs `js` as an expression in the page and returns its value (a promise is awaited;
    /// `undefined` is `Null`). A script that throws is an error carrying the exception's text.
    pub fn eval(&mut self, js: &str) -> Result<Value> {
        let params = json!({
            "expression": js,
            "returnByValue": true,
            "awaitPromise": true,
            "userGesture": true,
        });
        let r = self.cmd("Runtime.evaluate", params)?;
        if let Some(d) = r.get("exceptionDetails") {
            let text = d["exception"]["description"]
                .as_str()
                .or(d["text"].as_str())
                .unwrap_or("");
            let line = d["lineNumber"].as_u64().unwrap_or(0) + 1;
            bail!("the script threw at its line {line}: {text}\nscript: {js}");
        }
        Ok(r["result"].get("value").cloned().unwrap_or(Value::Null))
    }

    /// Round trip, so that events sent before now are in the log.
    fn flush(&mut self) {
        if let Err(e) = self.cmd("Runtime.evaluate", json!({ "expression": "0" })) {
            self.log
                .errors
                .push(format!("the browser stopped answering: {e:#}"));
        }
    }

    /// Everything that went wrong so far: failed loads (with URL and reason), console errors
    /// and assertions, uncaught exceptions (with URL and line), log errors, a crash.
    pub fn errors(&mut self) -> Vec<String> {
        self.flush();
        self.log.errors.clone()
    }

    /// Every URL the page requested, in order (the page itself first).
    pub fn requests(&mut self) -> Vec<String> {
        self.flush();
        self.log.requests.clone()
    }

    /// Every console message so far, as "level: text".
    pub fn console(&mut self) -> Vec<String> {
        self.flush();
        self.log.console.clone()
    }

    /// The viewport rectangle of the first element matching `css`, scrolled into view first.
    pub fn rect(&mut self, css: &str) -> Result<Rect> {
        let js = format!(
            "(() => {{ const el = document.querySelector({sel});
               if (!el) return null;
               el.scrollIntoView({{ block: 'center', inline: 'center' }});
               const r = el.getBoundingClientRect();
               return [r.x, r.y, r.width, r.height]; }})()",
            sel = json!(css)
        );
        let v = self.eval(&js)?;
        let Some(r) = v.as_array().filter(|a| a.len() == 4) else {
            bail!("no element matches {css:?}");
        };
        let n = |i: usize| r[i].as_f64().unwrap_or(0.0);
        Ok(Rect {
            x: n(0),
            y: n(1),
            width: n(2),
            height: n(3),
        })
    }

    /// The centre of the element `css`, in view, checked to be the element a user would hit
    /// there (not covered by another one).
    fn target_point(&mut self, css: &str) -> Result<(f64, f64)> {
        let r = self.rect(css)?;
        if r.width <= 0.0 || r.height <= 0.0 {
            bail!("{css:?} has no area to point at ({r:?})");
        }
        let (x, y) = r.centre();
        let js = format!(
            "(() => {{ const el = document.querySelector({sel});
               const hit = document.elementFromPoint({x}, {y});
               if (hit && (el === hit || el.contains(hit))) return '';
               return hit ? hit.outerHTML.slice(0, 120) : 'nothing'; }})()",
            sel = json!(css)
        );
        match self.eval(&js)?.as_str() {
            Some("") => Ok((x, y)),
            other => bail!(
                "the centre ({x}, {y}) of {css:?} is covered by {}",
                other.unwrap_or("?")
            ),
        }
    }

    fn mouse(&mut self, kind: &str, x: f64, y: f64, button: &str) -> Result<()> {
        let buttons = if kind == "mousePressed" { 1 } else { 0 };
        let click_count = if button == "none" { 0 } else { 1 };
        let params = json!({
            "type": kind,
            "x": x,
            "y": y,
            "button": button,
            "buttons": buttons,
            "clickCount": click_count,
        });
        self.cmd("Input.dispatchMouseEvent", params).map(drop)
    }

    /// Moves the mouse to (`x`, `y`) in the viewport (hover), then lets the page settle.
    pub fn move_mouse(&mut self, x: f64, y: f64) -> Result<()> {
        self.mouse("mouseMoved", x, y, "none")?;
        self.settle()
    }

    /// A left click at (`x`, `y`): the mouse moves there, presses and releases, as a user's
    /// would; then the page settles (new images decoded).
    pub fn click_at(&mut self, x: f64, y: f64) -> Result<()> {
        self.mouse("mouseMoved", x, y, "none")?;
        self.mouse("mousePressed", x, y, "left")?;
        self.mouse("mouseReleased", x, y, "left")?;
        self.settle()
    }

    /// Clicks the centre of the first element matching `css` (scrolled into view).
    pub fn click_selector(&mut self, css: &str) -> Result<()> {
        let (x, y) = self.target_point(css)?;
        self.click_at(x, y)
    }

    /// Moves the mouse over the centre of the first element matching `css`.
    pub fn hover_selector(&mut self, css: &str) -> Result<()> {
        let (x, y) = self.target_point(css)?;
        self.move_mouse(x, y)
    }

    /// The viewport as the browser draws it, as PNG bytes.
    pub fn screenshot_png(&mut self) -> Result<Vec<u8>> {
        let r = self.cmd("Page.captureScreenshot", json!({ "format": "png" }))?;
        let data = r["data"]
            .as_str()
            .ok_or_else(|| anyhow!("Page.captureScreenshot gave no data"))?;
        base64::engine::general_purpose::STANDARD
            .decode(data)
            .context("the screenshot is not base64")
    }

    /// The viewport as the browser draws it.
    pub fn screenshot(&mut self) -> Result<RgbaImage> {
        let png = self.screenshot_png()?;
        Ok(image::load_from_memory_with_format(&png, image::ImageFormat::Png)?.to_rgba8())
    }

    /// The pixels of the first element matching `css` (scrolled into view; the part inside
    /// the viewport).
    pub fn screenshot_selector(&mut self, css: &str) -> Result<RgbaImage> {
        let r = self.rect(css)?;
        let shot = self.screenshot()?;
        Ok(crop(&shot, r))
    }

    /// Writes the viewport as a PNG to `path` (through a temporary file beside it, so that a
    /// failure leaves no partial file).
    pub fn save_screenshot(&mut self, path: &Path) -> Result<()> {
        let png = self.screenshot_png()?;
        let tmp = path.with_extension("png.partial");
        fs::write(&tmp, png).with_context(|| format!("writing {}", tmp.display()))?;
        fs::rename(&tmp, path)
            .with_context(|| format!("renaming {} to {}", tmp.display(), path.display()))
    }
}

impl Drop for Page<'_> {
    fn drop(&mut self) {
        let target = json!({ "targetId": self.target });
        let _ = self
            .browser
            .cdp()
            .call(None, "Target.closeTarget", target, Duration::from_secs(5));
    }
}

/// The pixels of `img` inside `r` (rounded outwards, clipped to the image).
pub fn crop(img: &RgbaImage, r: Rect) -> RgbaImage {
    let clamp = |v: f64, max: u32| v.clamp(0.0, max as f64) as u32;
    let (x0, y0) = (
        clamp(r.x.floor(), img.width()),
        clamp(r.y.floor(), img.height()),
    );
    let (x1, y1) = (
        clamp((r.x + r.width).ceil(), img.width()),
        clamp((r.y + r.height).ceil(), img.height()),
    );
    image::imageops::crop_imm(img, x0, y0, x1 - x0, y1 - y0).to_image()
}

/// How many different colours `img` has.
pub fn distinct_colours(img: &RgbaImage) -> usize {
    let mut colours: Vec<[u8; 4]> = img.pixels().map(|p| p.0).collect();
    colours.sort_unstable();
    colours.dedup();
    colours.len()
}

/// Whether `img` is one flat colour (nothing drawn on the background), or empty.
pub fn is_blank(img: &RgbaImage) -> bool {
    distinct_colours(img) <= 1
}
