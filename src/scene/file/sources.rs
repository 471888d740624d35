//! Where the loader reads the OBJ and MTL files a scene names: the file system with its size
//! and line-length caps ([`Disk`]), or text held in memory ([`InMemory`] for fuzzing and
//! tests, [`Embedded`] for the built-in scene).

use super::super::line_limit;
use std::path::{Path, PathBuf};

/// Where the loader reads the files a scene names: the file system, or memory (the built-in
/// scene).
pub(crate) trait Files: Sync {
    /// The text of a file; invalid UTF-8 (e.g. Latin-1 comments) is replaced, not refused.
    fn read(&self, path: &Path) -> std::io::Result<String>;
}

/// The file system, refusing files over a size cap before reading them.
pub(crate) struct Disk {
    /// The largest file read, in bytes.
    pub max_bytes: u64,
}

impl Disk {
    /// Fails with an `InvalidData` error, whose message says how to raise the cap, when the
    /// file is larger than the cap.
    fn check_size(&self, path: &Path) -> std::io::Result<()> {
        let len = std::fs::metadata(path)?.len();
        if len > self.max_bytes {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!(
                    "the file is {len} bytes, over the limit of {} bytes; raise the limit with --max-file-size if this is intended",
                    self.max_bytes
                ),
            ));
        }
        Ok(())
    }

    /// A scene file's text (which, unlike OBJ comments, must be UTF-8, as TOML requires).
    pub(crate) fn read_scene(&self, path: &Path) -> std::io::Result<String> {
        self.check_size(path)?;
        std::fs::read_to_string(path)
    }
}

impl Files for Disk {
    fn read(&self, path: &Path) -> std::io::Result<String> {
        self.check_size(path)?;
        // Read as a stream that checks line lengths as it goes, so that a file of one enormous
        // line is refused without being read whole, and every other file is read once.
        let file = std::io::BufReader::new(std::fs::File::open(path)?);
        let mut bytes = Vec::new();
        if let Some(line) = line_limit::first_long_line_keeping(file, Some(&mut bytes))? {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                line_limit::long_line_message(line),
            ));
        }
        Ok(String::from_utf8(bytes)
            .unwrap_or_else(|e| String::from_utf8_lossy(e.as_bytes()).into_owned()))
    }
}

/// Files held in memory with owned text (fuzzing, tests).
pub(crate) struct InMemory<'a>(pub &'a [(PathBuf, String)]);

impl Files for InMemory<'_> {
    fn read(&self, path: &Path) -> std::io::Result<String> {
        self.0
            .iter()
            .find(|(p, _)| p == path)
            .map(|(_, text)| text.clone())
            .ok_or_else(|| {
                std::io::Error::new(
                    std::io::ErrorKind::NotFound,
                    "not among the in-memory files",
                )
            })
    }
}

/// Files compiled into the binary, by path.
pub(crate) struct Embedded(pub &'static [(&'static str, &'static str)]);

impl Files for Embedded {
    fn read(&self, path: &Path) -> std::io::Result<String> {
        self.0
            .iter()
            .find(|(p, _)| Path::new(p) == path)
            .map(|(_, text)| text.to_string())
            .ok_or_else(|| {
                std::io::Error::new(std::io::ErrorKind::NotFound, "not among the embedded files")
            })
    }
}
