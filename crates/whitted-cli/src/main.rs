//! The `whitted` command line: `render`, `merge`, `info`, `compare` (and the benchmark
//! commands).
//!
//! Argument parsing, progress display and summaries live here; `anyhow` is used only here.

mod args;
mod bench;
mod compare;
mod export;
mod info;
mod merge;
mod paths;
mod render;
mod tradeoff;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args = args::Cli::parse();
    match args::run(args) {
        Ok(code) => code,
        Err(e) => {
            // Messages quote input (paths, keys, OBJ lines): no control character of it may
            // reach the terminal, whichever layer built the message.
            eprintln!("error: {}", whitted::scene::escape_controls(&message(&e)));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes on one line, leaving out a cause whose text the message already
/// contains (many library errors quote their source).
pub(crate) fn message(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if out.contains(&text) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&text);
    }
    out
}
