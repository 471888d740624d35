//! Where the loader reads the OBJ and MTL files a scene names: the file system with its size
//! and line-length caps ([`Disk`]), or text held in memory ([`InMemory`] for fuzzing and
//! tests, [`Embedded`] for the built-in scene).

use super::super::line_limit;
use std::io::Read;
use std::path::{Path, PathBuf};

/// Where the loader reads the files a scene names: the file system, or memory (the built-in
/// scene).
pub(crate) trait Files: Sync {
    /// The text of a file; invalid UTF-8 (e.g. Latin-1 comments) is replaced, not refused.
    fn read(&self, path: &Path) -> std::io::Result<String>;

    /// The file system, when the files are read from it (binary files such as glTF's are
    /// read from disk only).
    fn disk(&self) -> Option<&Disk> {
        None
    }

    /// The bytes of a binary file (a texture image), under the same caps as text.
    fn read_bytes(&self, path: &Path) -> std::io::Result<Vec<u8>> {
        self.read(path).map(String::into_bytes)
    }
}

/// The file system, refusing files over a size cap before reading them.
pub(crate) struct Disk {
    /// The largest file read, in bytes.
    pub max_bytes: u64,
}

impl Disk {
    /// The error for a file larger than the cap; its message says how to raise the cap.
    fn too_large(&self, len: u64) -> std::io::Error {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "the file is {len} bytes, over the limit of {} bytes; raise the limit with --max-file-size if this is intended",
                self.max_bytes
            ),
        )
    }

    /// Opens `path` for reading at most one byte more than the cap, refusing anything that is
    /// not a regular file: opening a FIFO without a writer blocks forever, and a device
    /// (`/dev/urandom`) reports size 0 and never ends. The path's metadata is checked first,
    /// so that most such files are never opened (opening some devices acts on them); then the
    /// file is opened without blocking and the *opened* file is checked again, since the path
    /// can be replaced by a FIFO between the two. The read is bounded too, for files whose
    /// size the metadata does not tell (`/proc`) or that grow.
    fn open(&self, path: &Path) -> std::io::Result<std::io::Take<std::fs::File>> {
        self.check_meta(&std::fs::metadata(path)?)?;
        let mut options = std::fs::OpenOptions::new();
        options.read(true);
        #[cfg(unix)]
        {
            // Without a writer, open(2) of a FIFO returns at once with O_NONBLOCK instead of
            // waiting; reads of a regular file ignore the flag.
            use std::os::unix::fs::OpenOptionsExt;
            options.custom_flags(libc::O_NONBLOCK);
        }
        let file = options.open(path)?;
        self.check_meta(&file.metadata()?)?;
        Ok(file.take(self.max_bytes.saturating_add(1)))
    }

    /// Refuses what is not a regular file, or is over the size cap.
    fn check_meta(&self, meta: &std::fs::Metadata) -> std::io::Result<()> {
        if !meta.is_file() {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!("it is {}, not a regular file", kind_of(&meta.file_type())),
            ));
        }
        if meta.len() > self.max_bytes {
            return Err(self.too_large(meta.len()));
        }
        Ok(())
    }

    /// Fails when a bounded read reached one byte past the cap.
    fn check_read(&self, read: usize) -> std::io::Result<()> {
        if read as u64 > self.max_bytes {
            return Err(self.too_large(read as u64));
        }
        Ok(())
    }

    /// A scene file's bytes (which, unlike OBJ comments, must be UTF-8, as TOML requires: the
    /// caller checks that, to say where they are not).
    pub(crate) fn read_scene(&self, path: &Path) -> std::io::Result<Vec<u8>> {
        let mut bytes = Vec::new();
        self.open(path)?.read_to_end(&mut bytes)?;
        self.check_read(bytes.len())?;
        Ok(bytes)
    }
}

/// What a file that is not a regular file is, for the message that refuses it (also used
/// for image outputs, which replace only regular files).
pub(crate) fn kind_of(t: &std::fs::FileType) -> &'static str {
    if t.is_dir() {
        return "a folder";
    }
    if t.is_symlink() {
        return "a symbolic link";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a named pipe (FIFO)";
        } else if t.is_char_device() {
            return "a character device";
        } else if t.is_block_device() {
            return "a block device";
        } else if t.is_socket() {
            return "a socket";
        }
    }
    "a special file"
}

impl Files for Disk {
    fn disk(&self) -> Option<&Disk> {
        Some(self)
    }

    fn read_bytes(&self, path: &Path) -> std::io::Result<Vec<u8>> {
        self.read_scene(path)
    }

    fn read(&self, path: &Path) -> std::io::Result<String> {
        // Read as a stream that checks line lengths as it goes, so that a file of one enormous
        // line is refused without being read whole, and every other file is read once.
        let file = std::io::BufReader::new(self.open(path)?);
        let mut bytes = Vec::new();
        if let Some(line) = line_limit::first_long_line_keeping(file, Some(&mut bytes))? {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                line_limit::long_line_message(line),
            ));
        }
        self.check_read(bytes.len())?;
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
