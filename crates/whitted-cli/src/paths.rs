//! Links written into markdown documents and pages: paths as seen from the document's folder.

use std::path::{Path, PathBuf};

/// `target` as a link from the markdown file `doc`: relative to `doc`'s folder when `target`
/// lies under it (compared as given, then as absolute paths, so that `./out` and `out` agree;
/// neither needs to exist yet, so the link is the same on the first run as on later ones),
/// otherwise `target` as given.
pub fn link_from(doc: &Path, target: &Path) -> String {
    let base = match doc.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if let Ok(rel) = target.strip_prefix(base) {
        return rel.display().to_string();
    }
    let resolved = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    resolved(target)
        .strip_prefix(resolved(base))
        .map(|r| r.display().to_string())
        .unwrap_or_else(|_| target.display().to_string())
}

/// The folder of `file` (`.` for a bare file name).
pub fn folder(file: &Path) -> PathBuf {
    match file.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn links_are_relative_to_the_document_s_folder() {
        let l = |d: &str, t: &str| link_from(Path::new(d), Path::new(t));
        assert_eq!(
            l("docs/report.md", "docs/tradeoffs/bunny"),
            "tradeoffs/bunny"
        );
        assert_eq!(l("report.md", "out/a.svg"), "out/a.svg");
        assert_eq!(l("/nowhere/doc.md", "/elsewhere/a.svg"), "/elsewhere/a.svg");
    }
}
