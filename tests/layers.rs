//! The crate's layers only look down. Each module may use the modules of lower layers and
//! never those of its own or a higher one; this test reads every source file of the library
//! and of the tools crate and fails on any `crate::` path (or `super::` path that leaves its
//! module) that climbs, naming the file and line.
//!
//! The layers, lowest first, are the table in `src/lib.rs`'s documentation. Packages enforce
//! the rest: the library depends on neither the tools nor the command line, the tools do not
//! depend on the command line.

use std::path::{Path, PathBuf};

/// The library's layers, lowest first; modules in one layer do not use each other.
const LIBRARY: &[&[&str]] = &[
    &["names", "rng", "ray"],
    &["mesh", "lanes"],
    &["embree"],
    &["accel"],
    &["scene"],
    &["shading"],
    &["integrator"],
    &["film"],
    &["render"],
];

/// The tools crate's layers: shared helpers below the tools, which do not use each other,
/// then the charts (drawn in the palette's colours), the HTML pages (which escape as the
/// charts do and inline them), then the tools.
const TOOLS: &[&[&str]] = &[
    &["machine", "palette", "stats"],
    &["chart"],
    &["html"],
    &["bench", "tradeoff", "fuzzing"],
];

/// Every `.rs` file under `dir`.
fn sources(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap_or_else(|e| panic!("{}: {e}", d.display())) {
            let p = entry.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|e| e == "rs") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// The top-level module a file belongs to (`src/scene/obj.rs` → `scene`), and how many
/// folders below it the file sits (`scene/obj.rs` is 0: `super` is `scene`; `scene/file/x.rs`
/// is 1), or `None` for the crate root (`lib.rs`).
fn module_of(src: &Path, file: &Path) -> Option<(String, usize)> {
    let rel = file.strip_prefix(src).unwrap();
    let parts: Vec<String> = rel
        .iter()
        .map(|c| c.to_string_lossy().into_owned())
        .collect();
    let first = parts[0].trim_end_matches(".rs").to_string();
    if first == "lib" || first == "main" {
        return None;
    }
    // `a.rs` and `a/mod.rs` are the module itself; `a/b.rs` is one level down, whose `super`
    // is `a`; `a/b/c.rs` two levels down.
    let depth = match parts.last().map(String::as_str) {
        _ if parts.len() == 1 => 0,
        Some("mod.rs") => parts.len() - 2,
        _ => parts.len() - 1,
    };
    Some((first, depth))
}

/// The code of a line: its `//` comment (doc comments included) removed and the contents of
/// its string literals blanked, so that neither can look like an import.
fn code(line: &str) -> String {
    let mut out = String::with_capacity(line.len());
    let mut chars = line.chars().peekable();
    let mut in_str = false;
    while let Some(c) = chars.next() {
        match c {
            '\\' if in_str => {
                chars.next();
            }
            '"' => {
                in_str = !in_str;
                out.push(c);
            }
            '/' if !in_str && chars.peek() == Some(&'/') => break,
            _ if in_str => out.push(' '),
            _ => out.push(c),
        }
    }
    out
}

/// The first identifiers after `prefix` at each place it occurs in `line`: `crate::a::b` gives
/// `a`; `crate::{a::x, b}` gives `a` and `b`.
fn roots_after(line: &str, prefix: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = line;
    while let Some(i) = rest.find(prefix) {
        let before = rest[..i].chars().last();
        rest = &rest[i + prefix.len()..];
        // `$crate::` (macro hygiene) names this crate too; `foo_crate::` does not.
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
            continue;
        }
        if let Some(group) = rest.strip_prefix('{') {
            let end = group.find('}').unwrap_or(group.len());
            let mut depth = 0;
            let mut item = String::new();
            for c in group[..end].chars().chain([',']) {
                match c {
                    '{' => depth += 1,
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        let name: String = item
                            .trim()
                            .chars()
                            .take_while(|c| c.is_alphanumeric() || *c == '_')
                            .collect();
                        if !name.is_empty() {
                            out.push(name);
                        }
                        item.clear();
                        continue;
                    }
                    _ => {}
                }
                item.push(c);
            }
        } else {
            let name: String = rest
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            if !name.is_empty() {
                out.push(name);
            }
        }
    }
    out
}

/// Every climbing import under `src`, as `file:line: text`.
fn climbing(src: &Path, layers: &[&[&str]]) -> Vec<String> {
    let layer_of = |m: &str| layers.iter().position(|l| l.contains(&m));
    let mut bad = Vec::new();
    for file in sources(src) {
        let Some((module, depth)) = module_of(src, &file) else {
            continue;
        };
        let Some(own) = layer_of(&module) else {
            bad.push(format!(
                "{}: module '{module}' is in no layer of the table",
                file.display()
            ));
            continue;
        };
        let text = std::fs::read_to_string(&file).unwrap();
        for (n, line) in text.lines().enumerate() {
            let c = code(line);
            let mut used = roots_after(&c, "crate::");
            // `super::` one level more than the file's depth reaches the crate root.
            let escape = "super::".repeat(depth + 1);
            used.extend(roots_after(&c, &escape));
            for m in used {
                if m == module {
                    continue;
                }
                match layer_of(&m) {
                    Some(l) if l < own => {}
                    Some(_) => bad.push(format!(
                        "{}:{}: '{module}' uses '{m}', which is not below it: {}",
                        file.display(),
                        n + 1,
                        line.trim()
                    )),
                    // Items of the crate root (re-exports such as `crate::Ray`) are fine;
                    // a module missing from the table is not.
                    None if src.join(format!("{m}.rs")).exists() || src.join(&m).is_dir() => bad
                        .push(format!(
                            "{}:{}: '{module}' uses '{m}', which is in no layer of the table",
                            file.display(),
                            n + 1
                        )),
                    None => {}
                }
            }
        }
    }
    bad
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn the_library_s_layers_only_look_down() {
    let bad = climbing(&root().join("src"), LIBRARY);
    assert!(bad.is_empty(), "imports that climb:\n{}", bad.join("\n"));
}

#[test]
fn the_tools_layers_only_look_down() {
    let bad = climbing(&root().join("crates/whitted-tools/src"), TOOLS);
    assert!(bad.is_empty(), "imports that climb:\n{}", bad.join("\n"));
}

#[test]
fn the_check_sees_climbing_imports() {
    // A scratch crate with one import of each kind the check must catch.
    let dir = std::env::temp_dir().join(format!("whitted-layers-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("low")).unwrap();
    let files = [
        ("lib.rs", "pub mod low;\npub mod high;\n"),
        ("high.rs", "use crate::low::X; // fine\n"),
        ("low/mod.rs", "mod inner;\nuse crate::high::Y;\n"),
        (
            "low/inner.rs",
            "use super::super::high::Z;\nuse crate::{low::A, high::B};\n// use crate::high::C;\nconst S: &str = \"crate::high\";\n",
        ),
    ];
    for (name, text) in files {
        std::fs::write(dir.join(name), text).unwrap();
    }
    let bad = climbing(&dir, &[&["low"], &["high"]]);
    let _ = std::fs::remove_dir_all(&dir);
    // `low/mod.rs:2`, `low/inner.rs:1` and `low/inner.rs:2`; not the comment or the string
    // (lines 3 and 4), not `high.rs`.
    let lines: Vec<&str> = bad.iter().map(|b| b.split(": ").next().unwrap()).collect();
    assert!(
        lines.iter().any(|l| l.ends_with("low/mod.rs:2"))
            && lines.iter().any(|l| l.ends_with("low/inner.rs:1"))
            && lines.iter().any(|l| l.ends_with("low/inner.rs:2"))
            && !lines.iter().any(|l| {
                l.ends_with("inner.rs:3") || l.ends_with("inner.rs:4") || l.contains("high.rs")
            }),
        "{bad:#?}"
    );
}
