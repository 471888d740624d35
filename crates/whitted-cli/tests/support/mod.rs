//! What the tools' end-to-end tests share (`mod support;`): the repository's root, a fresh
//! scratch folder per test, a quick bench run, and the check that a command succeeded.
#![allow(dead_code)] // each test file uses part of it

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository's root, where `scenes/` lives.
pub fn repo() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// An empty folder of its own for the test `name` (emptied if an earlier run left it).
pub fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("whitted-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `whitted bench --quick` of the scattered series alone, 300 and 2000 triangles, with the
/// configurations `configs`, into `out`.
pub fn quick_series_bench(out: &Path, configs: &str) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_whitted"));
    c.args(["bench", "--quick", "--series-only", "--series", "300,2000"])
        .args(["--series-configs", configs])
        .arg("--out")
        .arg(out);
    c
}

/// The standard error of a command that must have succeeded.
pub fn succeeded(out: &Output) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{stderr}");
    stderr
}
