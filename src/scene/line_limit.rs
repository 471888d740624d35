//! The cap on the length of an OBJ or MTL line. tobj copies each line into a buffer of its
//! own, so a file that is one enormous line would be held twice, and no real export writes
//! such a line: every OBJ and MTL text is refused, before it is parsed, when a line is longer
//! than [`MAX_LINE_BYTES`], and files on disk are checked as they are read.

use super::error::{Location, SceneError};
use std::io::BufRead;

/// The longest OBJ or MTL line accepted, in bytes, without its line break. Real exports stay
/// far below it (a face with ten thousand corners fits); a longer line is a broken or hostile
/// file.
const MAX_LINE_BYTES: usize = 1 << 20;

/// The 1-based number of the first line longer than [`MAX_LINE_BYTES`], if any. Reads as a
/// stream and stops one byte past the limit, so a gigantic line is never read whole (nor, with
/// a `BufReader`, held in memory beyond one buffer).
fn first_long_line(reader: impl BufRead) -> std::io::Result<Option<usize>> {
    first_long_line_keeping(reader, None)
}

/// [`first_long_line`], also appending every byte it reads to `keep`: one pass over a file
/// both checks its lines and reads it (the loader's `Disk`). On a long line `keep` holds what came
/// before it plus at most one line's limit.
pub(crate) fn first_long_line_keeping(
    mut reader: impl BufRead,
    mut keep: Option<&mut Vec<u8>>,
) -> std::io::Result<Option<usize>> {
    let (mut line, mut len) = (1usize, 0usize);
    loop {
        let buf = match reader.fill_buf() {
            Ok(buf) => buf,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        if buf.is_empty() {
            return Ok(None);
        }
        // Look no further than one byte past what this line may still take.
        let room = MAX_LINE_BYTES - len + 1;
        let look = &buf[..buf.len().min(room)];
        match look.iter().position(|&b| b == b'\n') {
            Some(i) => {
                if let Some(k) = keep.as_deref_mut() {
                    k.extend_from_slice(&look[..=i]);
                }
                reader.consume(i + 1);
                line += 1;
                len = 0;
            }
            None => {
                len += look.len();
                if len > MAX_LINE_BYTES {
                    return Ok(Some(line));
                }
                let n = look.len();
                if let Some(k) = keep.as_deref_mut() {
                    k.extend_from_slice(look);
                }
                reader.consume(n);
            }
        }
    }
}

/// What is wrong with line `line` when [`first_long_line`] found it.
pub(crate) fn long_line_message(line: usize) -> String {
    format!("line {line} is longer than {MAX_LINE_BYTES} bytes, the limit for an OBJ or MTL line")
}

/// The error for line `line` of `label` being longer than [`MAX_LINE_BYTES`].
fn long_line_error(label: &str, line: usize) -> SceneError {
    SceneError::Obj {
        at: Location::line(label, line),
        problem: long_line_message(line),
        expected: format!(
            "lines of at most {MAX_LINE_BYTES} bytes; a longer line means a broken file"
        ),
    }
}

/// Refuses a text with a line longer than [`MAX_LINE_BYTES`].
pub(crate) fn check_line_lengths(label: &str, text: &str) -> Result<(), SceneError> {
    match first_long_line(text.as_bytes()) {
        Ok(None) => Ok(()),
        Ok(Some(line)) => Err(long_line_error(label, line)),
        // Reading a byte slice cannot fail; report it as what it would mean.
        Err(e) => Err(SceneError::Obj {
            at: Location::file(label),
            problem: format!("cannot scan the text: {e}"),
            expected: "a readable text file".into(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    /// A reader that counts what is read from it, to show where the scan stops.
    struct Counted<R> {
        inner: R,
        read: usize,
    }

    impl<R: Read> Read for Counted<R> {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            let n = self.inner.read(buf)?;
            self.read += n;
            Ok(n)
        }
    }

    #[test]
    fn line_lengths_are_checked_up_to_the_limit_and_no_further() {
        let ok = format!("v 0 0 0\n#{}\r\nf 1 1 1\n", "x".repeat(MAX_LINE_BYTES - 2));
        assert_eq!(
            first_long_line(ok.as_bytes()).unwrap(),
            None,
            "a line of exactly the limit"
        );
        let long = format!("v 0 0 0\n\n#{}\nv 1 0 0\n", "x".repeat(MAX_LINE_BYTES));
        assert_eq!(first_long_line(long.as_bytes()).unwrap(), Some(3));
        let e = check_line_lengths("a.obj", &long)
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.starts_with("a.obj:3:") && e.contains("1048576 bytes"),
            "{e}"
        );
        assert_eq!(first_long_line(&b""[..]).unwrap(), None);
        assert_eq!(first_long_line(&b"no line break"[..]).unwrap(), None);

        // 1 GiB of one line behind a small buffer: the scan gives up one byte past the limit.
        const BUFFER: usize = 64 << 10;
        let endless = b"v 0 0 0\n".chain(std::io::repeat(b'x').take(1 << 30));
        let mut r = std::io::BufReader::with_capacity(
            BUFFER,
            Counted {
                inner: endless,
                read: 0,
            },
        );
        assert_eq!(first_long_line(&mut r).unwrap(), Some(2));
        let read = r.get_ref().read;
        assert!(
            read > 8 + MAX_LINE_BYTES && read <= 8 + MAX_LINE_BYTES + 1 + BUFFER,
            "read {read} bytes"
        );
    }
}
