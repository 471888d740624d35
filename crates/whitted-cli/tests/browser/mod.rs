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

mod cdp;
mod events;
mod page;

use std::ffi::{OsStr, OsString};
use std::fs::{self, File};
use std::net::{Ipv4Addr, SocketAddr, TcpStream};
use std::os::unix::fs::PermissionsExt;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use anyhow::{anyhow, bail, Context, Result};
use serde_json::{json, Value};

use cdp::Cdp;
// Each test file that uses the harness compiles it anew and uses only part of it.
#[allow(unused_imports)]
pub use page::{crop, distinct_colours, is_blank, Page, Rect};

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

/// A running headless Chromium with its own profile folder; killed, with its whole process
/// group, and the folder removed on drop.
pub struct Browser {
    child: Child,
    cdp: Option<Cdp>,
    /// The profile and the browser's log (stdout and stderr).
    dir: TempDir,
    exe: PathBuf,
    version: String,
    /// How long one command or page load may take.
    timeout: Duration,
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
                    panic!(
                        "WHITTED_REQUIRE_CHROMIUM=1 but there is no browser: {why}; \
                         install Chromium with `{INSTALL}`"
                    );
                }
                eprintln!(
                    "skipped the browser tests: {why}; install Chromium with `{INSTALL}` (or \
                     point WHITTED_CHROMIUM at one), or set WHITTED_REQUIRE_CHROMIUM=1 to make \
                     this a failure"
                );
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
            timeout: TIMEOUT,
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

    /// How long one command or page load may take from now on ([`TIMEOUT`] at first).
    pub fn set_timeout(&mut self, timeout: Duration) {
        self.timeout = timeout;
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
        let timeout = self.timeout;
        let r = self.cdp().call(None, method, params, timeout);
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
            log: events::PageLog::default(),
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
