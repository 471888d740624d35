//! The `whitted` command line: `render`, `info` (and the benchmark commands).
//!
//! Argument parsing, progress display and summaries live here; `anyhow` is used only here.

mod cli;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
