//! A real headless Chromium for tests of HTML pages, driven over the DevTools protocol (CDP)
//! through one websocket: launch, open a `file://` page with the network off, watch what it
//! requests, logs and throws, run scripts in it, click and hover with real mouse events, and
//! take screenshots.
//!
//! ```ignore
//! mod browser;
//! let Some(mut chromium) = browser::Browser::launch() else { return Ok(()) }; // skipped
//! let mut page = chromium.open(&dir.join("report.html"), 1000, 700)?;
//! page.click_selector(r#".mark[data-key="spp=4"]"#)?;
//! assert_eq!(page.eval("document.querySelector('#detail img').getAttribute('src')")?, "a.png");
//! assert!(page.errors().is_empty(), "{:#?}", page.errors());
//! ```
//!
//! The browser is found as `$WHITTED_CHROMIUM` (when set, only there), else `chromium`,
//! `chromium-browser` or `google-chrome` on `PATH`. Without one, [`Browser::launch`] says so
//! and returns `None` (the test skips), or panics under `WHITTED_REQUIRE_CHROMIUM=1`.
//! Every wait has a time-out ([`TIMEOUT`]) and fails with what it waited for and the tail of
//! the browser's own log, so no test can hang on a browser that stops answering.
#![allow(dead_code)]

use std::collections::HashMap;
use std::ffi::{OsStr, OsString};
use std::fs::{self, File};
use std::io::ErrorKind;
use std::net::{Ipv4Addr, SocketAddr, TcpStream};
use std::os::unix::fs::PermissionsExt;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use anyhow::{anyhow, bail, Context, Result};
use base64::Engine;
use image::RgbaImage;
use serde_json::{json, Value};
use tungstenite::{Message, WebSocket};

/// The longest any single step may take: the browser's start, one protocol command, a page
/// load. Generous, since the machine may be busy with builds; a step that takes it fails.
pub const TIMEOUT: Duration = Duration::from_secs(30);

/// How the tests' machine gets a browser.
pub const INSTALL: &str = "bash scripts/install-deps --chromium";

/// How often a blocked read wakes up to look at the clock.
const POLL: Duration = Duration::from_millis(200);

/// The executables looked for on `PATH`, in order.
const NAMES: [&str; 3] = ["chromium", "chromium-browser", "google-chrome"];

/// Whether `WHITTED_REQUIRE_CHROMIUM=1` is set (as CI sets it): a missing browser is then a
/// failure, not a skip.
pub fn require_chromium() -> bool {
    std::env::var_os("WHITTED_REQUIRE_CHROMIUM").is_some_and(|v| v == "1")
}

/// The browser to launch, or why there is none.
pub fn find_chromium() -> std::result::Result<PathBuf, String> {
    find_chromium_in(
        std::env::var_os("WHITTED_CHROMIUM"),
        &std::env::var_os("PATH").unwrap_or_default(),
    )
}

/// The browser to launch given the values of `WHITTED_CHROMIUM` and `PATH`.
pub fn find_chromium_in(
    chosen: Option<OsString>,
    path: &OsStr,
) -> std::result::Result<PathBuf, String> {
    let executable = |p: &Path| {
        fs::metadata(p).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
    };
    if let Some(p) = chosen.filter(|v| !v.is_empty()) {
        let p = PathBuf::from(p);
        // Set means "this one": a wrong path is an error, not a fall back to another browser.
        return if executable(&p) {
            Ok(p)
        } else {
            Err(format!(
                "WHITTED_CHROMIUM={} is not an executable file",
                p.display()
            ))
        };
    }
    for name in NAMES {
        for dir in std::env::split_paths(path) {
            let p = dir.join(name);
            if executable(&p) {
                return Ok(p);
            }
        }
    }
    Err(format!(
        "none of {} is on PATH and WHITTED_CHROMIUM is not set",
        NAMES.join(", ")
    ))
}

/// A folder of its own under the system's temp dir, removed on drop.
pub struct TempDir(PathBuf);

impl TempDir {
    /// A new empty folder whose name starts with `whitted-{label}-` and the process id.
    pub fn new(label: &str) -> Result<TempDir> {
        static NEXT: AtomicUsize = AtomicUsize::new(0);
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        let p = std::env::temp_dir().join(format!("whitted-{label}-{}-{n}", std::process::id()));
        let _ = fs::remove_dir_all(&p);
        fs::create_dir_all(&p).with_context(|| format!("creating {}", p.display()))?;
        Ok(TempDir(p))
    }

    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = fs::remove_dir_all(&self.0);
    }
}

/// The `file://` URL of an existing file (absolute, percent-encoded).
pub fn file_url(path: &Path) -> Result<String> {
    let abs = path
        .canonicalize()
        .with_context(|| format!("no page at {}", path.display()))?;
    let mut url = String::from("file://");
    for &b in abs.as_os_str().as_encoded_bytes() {
        if b.is_ascii_alphanumeric() || b"/-._~".contains(&b) {
            url.push(b as char);
        } else {
            url.push_str(&format!("%{b:02X}"));
        }
    }
    Ok(url)
}

/// One websocket to the browser: commands by id, and the events that arrive meanwhile.
struct Cdp {
    ws: WebSocket<TcpStream>,
    next_id: u64,
    /// Events not yet taken by a page, oldest first.
    events: Vec<Value>,
}

impl Cdp {
    fn send(&mut self, session: Option<&str>, method: &str, params: Value) -> Result<u64> {
        self.next_id += 1;
        let mut msg = json!({ "id": self.next_id, "method": method, "params": params });
        if let Some(s) = session {
            msg["sessionId"] = json!(s);
        }
        self.ws
            .send(Message::text(msg.to_string()))
            .with_context(|| format!("sending {method} to the browser"))?;
        Ok(self.next_id)
    }

    /// The next message, or `None` when `deadline` passes first.
    fn read(&mut self, deadline: Instant) -> Result<Option<Value>> {
        loop {
            match self.ws.read() {
                Ok(Message::Text(t)) => {
                    return serde_json::from_str(t.as_str()).map(Some).with_context(|| {
                        format!("the browser sent a message that is not JSON: {t}")
                    })
                }
                Ok(Message::Close(c)) => bail!("the browser closed the connection ({c:?})"),
                Ok(_) => {}
                Err(tungstenite::Error::Io(e))
                    if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) =>
                {
                    if Instant::now() >= deadline {
                        return Ok(None);
                    }
                }
                Err(e) => return Err(e).context("reading from the browser"),
            }
        }
    }

    /// Sends a command and waits for its answer, keeping the events that arrive first.
    fn call(
        &mut self,
        session: Option<&str>,
        method: &str,
        params: Value,
        timeout: Duration,
    ) -> Result<Value> {
        let id = self.send(session, method, params)?;
        let deadline = Instant::now() + timeout;
        loop {
            let Some(msg) = self.read(deadline)? else {
                bail!(
                    "the browser did not answer {method} within {} s",
                    timeout.as_secs()
                )
            };
            if msg.get("id").and_then(Value::as_u64) == Some(id) {
                if let Some(e) = msg.get("error") {
                    bail!("{method} failed: {e}");
                }
                return Ok(msg.get("result").cloned().unwrap_or(Value::Null));
            }
            if msg.get("method").is_some() {
                self.events.push(msg);
            }
        }
    }

    /// Reads one more message into `events`; false when `deadline` passed first.
    fn pump(&mut self, deadline: Instant) -> Result<bool> {
        match self.read(deadline)? {
            Some(msg) => {
                if msg.get("method").is_some() {
                    self.events.push(msg);
                }
                Ok(true)
            }
            None => Ok(false),
        }
    }
}

/// A running headless Chromium with its own profile folder; killed, with its whole process
/// group, and the folder removed on drop.
pub struct Browser {
    child: Child,
    cdp: Option<Cdp>,
    /// The profile and the browser's log (stdout and stderr).
    dir: TempDir,
    exe: PathBuf,
    version: String,
}

impl Browser {
    /// Starts the browser, or `None` (after saying why on stderr) when there is none; a
    /// missing browser panics under `WHITTED_REQUIRE_CHROMIUM=1`, and a browser that is there
    /// but does not start always panics.
    pub fn launch() -> Option<Browser> {
        let exe = match find_chromium() {
            Ok(exe) => exe,
            Err(why) => {
                if require_chromium() {
                    panic!("WHITTED_REQUIRE_CHROMIUM=1 but there is no browser: {why}; install Chromium with `{INSTALL}`");
                }
                eprintln!("skipped the browser tests: {why}; install Chromium with `{INSTALL}` (or point WHITTED_CHROMIUM at one), or set WHITTED_REQUIRE_CHROMIUM=1 to make this a failure");
                return None;
            }
        };
        match Browser::start(&exe) {
            Ok(b) => Some(b),
            Err(e) => panic!("{} did not start: {e:#}", exe.display()),
        }
    }

    /// Starts `exe` headless and connects to it.
    pub fn start(exe: &Path) -> Result<Browser> {
        let dir = TempDir::new("chromium")?;
        let profile = dir.path().join("profile");
        fs::create_dir(&profile)?;
        let log = File::create(dir.path().join("chromium.log"))?;
        let child = Command::new(exe)
            .args([
                "--headless=new",
                // Root (as in CI containers) cannot use the sandbox; the pages are our own.
                "--no-sandbox",
                "--disable-gpu",
                "--remote-debugging-port=0",
                "--no-first-run",
                "--no-default-browser-check",
                "--disable-extensions",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
                "--disable-dev-shm-usage",
                // Screenshots without scroll bars, whatever the page's height.
                "--hide-scrollbars",
                "--mute-audio",
            ])
            .arg(format!("--user-data-dir={}", profile.display()))
            .arg("about:blank")
            .stdin(Stdio::null())
            .stdout(log.try_clone()?)
            .stderr(log)
            // Its own process group, so that drop ends the renderers and helpers too.
            .process_group(0)
            .spawn()
            .with_context(|| format!("running {}", exe.display()))?;
        let mut b = Browser {
            child,
            cdp: None,
            dir,
            exe: exe.to_path_buf(),
            version: String::new(),
        };
        let ws_url = b.wait_for_port(&profile.join("DevToolsActivePort"))?;
        b.connect(&ws_url)?;
        let v = b.call("Browser.getVersion", json!({}))?;
        b.version = v["product"].as_str().unwrap_or("unknown").to_string();
        Ok(b)
    }

    /// The browser's `product` (e.g. `Chrome/156.0.8078.149`; headless reports `HeadlessChrome`).
    pub fn version(&self) -> &str {
        &self.version
    }

    /// The executable that runs.
    pub fn executable(&self) -> &Path {
        &self.exe
    }

    /// The last lines of the browser's own log, for error messages.
    fn log_tail(&self) -> String {
        let text = fs::read_to_string(self.dir.path().join("chromium.log")).unwrap_or_default();
        let lines: Vec<&str> = text.lines().collect();
        let tail = lines[lines.len().saturating_sub(15)..].join("\n    ");
        format!("{}'s log ends:\n    {tail}", self.exe.display())
    }

    /// The websocket URL from `DevToolsActivePort` (port, then path), once the browser wrote it.
    fn wait_for_port(&mut self, file: &Path) -> Result<String> {
        let deadline = Instant::now() + TIMEOUT;
        loop {
            if let Ok(text) = fs::read_to_string(file) {
                let mut lines = text.lines();
                if let (Some(port), Some(path)) = (lines.next(), lines.next()) {
                    if let Ok(port) = port.trim().parse::<u16>() {
                        return Ok(format!("ws://127.0.0.1:{port}{}", path.trim()));
                    }
                }
            }
            if let Some(status) = self.child.try_wait()? {
                bail!("it exited ({status}) before listening; {}", self.log_tail());
            }
            if Instant::now() >= deadline {
                bail!(
                    "it wrote no {} within {} s; {}",
                    file.display(),
                    TIMEOUT.as_secs(),
                    self.log_tail()
                );
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    fn connect(&mut self, ws_url: &str) -> Result<()> {
        let port: u16 = ws_url["ws://127.0.0.1:".len()..]
            .split('/')
            .next()
            .and_then(|p| p.parse().ok())
            .ok_or_else(|| anyhow!("no port in {ws_url}"))?;
        let addr = SocketAddr::from((Ipv4Addr::LOCALHOST, port));
        let stream = TcpStream::connect_timeout(&addr, TIMEOUT)
            .with_context(|| format!("connecting to {addr}"))?;
        stream.set_nodelay(true)?;
        stream.set_write_timeout(Some(TIMEOUT))?;
        stream.set_read_timeout(Some(TIMEOUT))?;
        // Screenshots arrive as one base64 message: allow large ones.
        let config = tungstenite::protocol::WebSocketConfig::default()
            .max_message_size(Some(512 << 20))
            .max_frame_size(Some(512 << 20));
        let (ws, _) = tungstenite::client::client_with_config(ws_url, stream, Some(config))
            .map_err(|e| anyhow!("websocket handshake with {ws_url}: {e}"))?;
        // From here a blocked read wakes up every POLL to check its own deadline.
        ws.get_ref().set_read_timeout(Some(POLL))?;
        self.cdp = Some(Cdp {
            ws,
            next_id: 0,
            events: Vec::new(),
        });
        Ok(())
    }

    fn cdp(&mut self) -> &mut Cdp {
        self.cdp.as_mut().expect("connected in start")
    }

    /// A browser-level command (no session).
    fn call(&mut self, method: &str, params: Value) -> Result<Value> {
        let r = self.cdp().call(None, method, params, TIMEOUT);
        r.map_err(|e| anyhow!("{e:#}; {}", self.log_tail()))
    }

    /// Opens `path` in a new tab of `width` × `height` CSS pixels (device scale 1, so one CSS
    /// pixel is one screenshot pixel) with the network off, and waits until it has loaded and
    /// its images are decoded.
    pub fn open(&mut self, path: &Path, width: u32, height: u32) -> Result<Page<'_>> {
        let url = file_url(path)?;
        let target = self.call("Target.createTarget", json!({ "url": "about:blank" }))?;
        let target = target["targetId"].as_str().unwrap_or_default().to_string();
        let attached = self.call(
            "Target.attachToTarget",
            json!({ "targetId": target, "flatten": true }),
        )?;
        let session = attached["sessionId"]
            .as_str()
            .ok_or_else(|| anyhow!("Target.attachToTarget gave no sessionId: {attached}"))?
            .to_string();
        let mut page = Page {
            browser: self,
            session,
            target,
            log: PageLog::default(),
        };
        for domain in ["Page", "Runtime", "Log", "Network"] {
            page.cmd(&format!("{domain}.enable"), json!({}))?;
        }
        page.cmd("Page.setLifecycleEventsEnabled", json!({ "enabled": true }))?;
        page.cmd(
            "Emulation.setDeviceMetricsOverride",
            json!({ "width": width, "height": height, "deviceScaleFactor": 1, "mobile": false }),
        )?;
        page.set_offline(true)?;
        page.navigate(&url)?;
        Ok(page)
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        // Ask first (the browser then ends its helpers itself), then kill the group anyway.
        if let Some(cdp) = self.cdp.as_mut() {
            let _ = cdp.call(None, "Browser.close", json!({}), Duration::from_secs(5));
        }
        let deadline = Instant::now() + Duration::from_secs(5);
        while Instant::now() < deadline && matches!(self.child.try_wait(), Ok(None)) {
            std::thread::sleep(Duration::from_millis(50));
        }
        let group = format!("-{}", self.child.id());
        let killed = Command::new("kill")
            .args(["-KILL", "--", &group])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status();
        if killed.is_err() {
            let _ = self.child.kill();
        }
        let _ = self.child.wait();
    }
}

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

/// What a page did, from its session's events.
#[derive(Default)]
struct PageLog {
    /// Every URL requested, in order.
    requests: Vec<String>,
    urls: HashMap<String, String>,
    /// Failed loads, console errors, exceptions, log errors, crashes: one line each.
    errors: Vec<String>,
    /// Every console message, as "level: text".
    console: Vec<String>,
    /// Loader ids whose `load` lifecycle event arrived.
    loaded: Vec<String>,
}

/// Where an event happened, as " (url:line)" when known (lines 1-based).
fn location(url: Option<&Value>, line: Option<&Value>) -> String {
    let url = url.and_then(Value::as_str).unwrap_or("");
    match line.and_then(Value::as_u64) {
        _ if url.is_empty() => String::new(),
        Some(l) => format!(" ({url}:{})", l + 1),
        None => format!(" ({url})"),
    }
}

/// A remote object as text: its value, else its description.
fn remote_text(o: &Value) -> String {
    match o.get("value") {
        Some(Value::String(s)) => s.clone(),
        Some(v) => v.to_string(),
        None => o["description"].as_str().unwrap_or("").to_string(),
    }
}

impl PageLog {
    fn record(&mut self, method: &str, p: &Value) {
        match method {
            "Network.requestWillBeSent" => {
                let url = p["request"]["url"].as_str().unwrap_or("").to_string();
                let id = p["requestId"].as_str().unwrap_or("").to_string();
                self.requests.push(url.clone());
                self.urls.insert(id, url);
            }
            "Network.loadingFailed" => {
                let id = p["requestId"].as_str().unwrap_or("");
                let url = self.urls.get(id).map_or("?", String::as_str);
                let why = p["blockedReason"]
                    .as_str()
                    .map_or(String::new(), |b| format!(", blocked: {b}"));
                let text = p["errorText"].as_str().unwrap_or("");
                self.errors
                    .push(format!("failed to load {url}: {text}{why}"));
            }
            "Network.responseReceived" => {
                let r = &p["response"];
                if r["status"].as_u64().is_some_and(|s| s >= 400) {
                    self.errors
                        .push(format!("HTTP {} for {}", r["status"], r["url"]));
                }
            }
            "Runtime.consoleAPICalled" => {
                let level = p["type"].as_str().unwrap_or("log");
                let args = p["args"].as_array().map(Vec::as_slice).unwrap_or(&[]);
                let text: Vec<String> = args.iter().map(remote_text).collect();
                let text = text.join(" ");
                let frame = &p["stackTrace"]["callFrames"][0];
                let at = location(frame.get("url"), frame.get("lineNumber"));
                if matches!(level, "error" | "assert") {
                    self.errors.push(format!("console.{level}: {text}{at}"));
                }
                self.console.push(format!("{level}: {text}"));
            }
            "Runtime.exceptionThrown" => {
                let d = &p["exceptionDetails"];
                let text = d["exception"]["description"]
                    .as_str()
                    .or(d["text"].as_str())
                    .unwrap_or("");
                let at = location(d.get("url"), d.get("lineNumber"));
                self.errors.push(format!("uncaught exception: {text}{at}"));
            }
            "Log.entryAdded" => {
                let e = &p["entry"];
                if e["level"] == "error" {
                    let at = location(e.get("url"), e.get("lineNumber"));
                    self.errors.push(format!(
                        "log ({}): {}{at}",
                        e["source"].as_str().unwrap_or("?"),
                        e["text"].as_str().unwrap_or("")
                    ));
                }
            }
            "Page.lifecycleEvent" if p["name"] == "load" => {
                self.loaded
                    .push(p["loaderId"].as_str().unwrap_or("").to_string());
            }
            "Inspector.targetCrashed" => self.errors.push("the page crashed".into()),
            _ => {}
        }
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
    browser: &'b mut Browser,
    session: String,
    target: String,
    log: PageLog,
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
    fn cmd(&mut self, method: &str, params: Value) -> Result<Value> {
        let session = self.session.clone();
        let r = self
            .browser
            .cdp()
            .call(Some(&session), method, params, TIMEOUT);
        self.absorb();
        r.map_err(|e| anyhow!("{e:#}; {}", self.browser.log_tail()))
    }

    /// Turns the emulated network off (as [`Browser::open`] does) or on: offline, every
    /// request that is not `file:` or `data:` fails.
    pub fn set_offline(&mut self, offline: bool) -> Result<()> {
        let params = json!({ "offline": offline, "latency": 0, "downloadThroughput": -1, "uploadThroughput": -1 });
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
        let deadline = Instant::now() + TIMEOUT;
        while !self.log.loaded.contains(&loader) {
            if !self.browser.cdp().pump(deadline)? {
                bail!(
                    "{url} did not finish loading within {} s; {}",
                    TIMEOUT.as_secs(),
                    self.browser.log_tail()
                );
            }
            self.absorb();
        }
        self.settle()
    }

    /// Waits for pending images to decode and two frames to be drawn.
    pub fn settle(&mut self) -> Result<()> {
        self.eval(SETTLE).map(drop)
    }

    /// Runs `js` as an expression in the page and returns its value (a promise is awaited;
    /// `undefined` is `Null`). A script that throws is an error carrying the exception's text.
    pub fn eval(&mut self, js: &str) -> Result<Value> {
        let params = json!({ "expression": js, "returnByValue": true, "awaitPromise": true, "userGesture": true });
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
            "(() => {{ const el = document.querySelector({sel}); const hit = document.elementFromPoint({x}, {y});
               return hit && (el === hit || el.contains(hit)) ? '' : (hit ? hit.outerHTML.slice(0, 120) : 'nothing'); }})()",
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
        let params = json!({ "type": kind, "x": x, "y": y, "button": button, "buttons": buttons, "clickCount": click_count });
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
