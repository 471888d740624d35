//! What a page did, from its session's events: the URLs it requested, and everything that
//! went wrong (failed loads, console errors, uncaught exceptions, log errors, dialogs, a
//! crash) as one line each, with the URL and line where the browser says them.

use std::collections::HashMap;

use serde_json::Value;

/// What a page did, from its session's events.
#[derive(Default)]
pub(super) struct PageLog {
    /// Every URL requested, in order.
    pub(super) requests: Vec<String>,
    pub(super) urls: HashMap<String, String>,
    /// Failed loads, console errors, exceptions, log errors, crashes: one line each.
    pub(super) errors: Vec<String>,
    /// Every console message, as "level: text".
    pub(super) console: Vec<String>,
    /// Loader ids whose `load` lifecycle event arrived.
    pub(super) loaded: Vec<String>,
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
    pub(super) fn record(&mut self, method: &str, p: &Value) {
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
            "Page.javascriptDialogOpening" => self.errors.push(format!(
                "a dialog opened ({}): {}",
                p["type"].as_str().unwrap_or("?"),
                p["message"].as_str().unwrap_or("")
            )),
            _ => {}
        }
    }
}
