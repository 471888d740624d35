//! The DevTools protocol's transport: one websocket to the browser, commands sent by id
//! (with a session id for a page) and answered in turn, and the events that arrive in
//! between, kept for the pages they belong to.

use std::io::ErrorKind;
use std::net::TcpStream;
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use serde_json::{json, Value};
use tungstenite::{Message, WebSocket};

/// One websocket to the browser: commands by id, and the events that arrive meanwhile.
pub(super) struct Cdp {
    pub(super) ws: WebSocket<TcpStream>,
    pub(super) next_id: u64,
    /// Events not yet taken by a page, oldest first.
    pub(super) events: Vec<Value>,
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
    pub(super) fn call(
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
                    "the browser did not answer {method} within {:.1} s",
                    timeout.as_secs_f64()
                )
            };
            if msg.get("id").and_then(Value::as_u64) == Some(id) {
                if let Some(e) = msg.get("error") {
                    bail!("{method} failed: {e}");
                }
                return Ok(msg.get("result").cloned().unwrap_or(Value::Null));
            }
            self.keep(msg)?;
        }
    }

    /// Keeps an event for its page (answers to earlier commands that timed out are dropped).
    /// A dialog (`alert`, `confirm`, `prompt`) is accepted at once: the page would stop until
    /// a user answers, and the page's log records it as an error.
    fn keep(&mut self, msg: Value) -> Result<()> {
        if msg["method"] == "Page.javascriptDialogOpening" {
            let session = msg["sessionId"].as_str().map(str::to_string);
            let accept = json!({ "accept": true });
            self.send(session.as_deref(), "Page.handleJavaScriptDialog", accept)?;
        }
        if msg.get("method").is_some() {
            self.events.push(msg);
        }
        Ok(())
    }

    /// Reads one more message into `events`; false when `deadline` passed first.
    pub(super) fn pump(&mut self, deadline: Instant) -> Result<bool> {
        match self.read(deadline)? {
            Some(msg) => self.keep(msg).map(|()| true),
            None => Ok(false),
        }
    }
}
