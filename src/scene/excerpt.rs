//! Input quoted in messages, made safe to print: a file can hold terminal control sequences
//! (`ESC ] 0 ; title BEL` retitles a terminal, `ESC [ 2 J` clears it) or a megabyte of one
//! line, and an error or warning that quotes it verbatim hands them to the user's terminal.
//! [`excerpt`] escapes control characters and cuts long excerpts; [`escape_controls`] only
//! escapes, for whole messages and paths whose length is the user's own choice.

use std::borrow::Cow;
use std::fmt::Write as _;

/// The most characters of an input quoted in a message; the rest is counted, not shown.
pub const MAX_EXCERPT_CHARS: usize = 80;

/// Whether `c` must not reach a terminal as it is: control characters (C0, DEL, C1) and the
/// invisible marks that reorder the text around them (bidirectional overrides and isolates).
fn unsafe_char(c: char) -> bool {
    c.is_control()
        || matches!(
            c,
            '\u{061c}' | '\u{200e}' | '\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}'
        )
}

/// Appends `c` to `out`, escaped when it is unsafe (`\t`, `\n`, `\r`, else `\u{1b}` style).
fn push_char(out: &mut String, c: char) {
    match c {
        '\t' => out.push_str("\\t"),
        '\n' => out.push_str("\\n"),
        '\r' => out.push_str("\\r"),
        c if unsafe_char(c) => {
            let _ = write!(out, "\\u{{{:x}}}", c as u32);
        }
        c => out.push(c),
    }
}

/// `text` for a message that quotes input: control characters escaped, and cut after
/// [`MAX_EXCERPT_CHARS`] characters with `…(N more bytes)` saying how much was left out.
/// Borrowed when nothing had to change.
pub fn excerpt(text: &str) -> Cow<'_, str> {
    quote(text, MAX_EXCERPT_CHARS)
}

/// `text` escaped and cut after `max_chars` characters.
fn quote(text: &str, max_chars: usize) -> Cow<'_, str> {
    let cut = text
        .char_indices()
        .nth(max_chars)
        .map_or(text.len(), |(i, _)| i);
    if cut == text.len() && !text.chars().any(unsafe_char) {
        return Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(cut + 24);
    for c in text[..cut].chars() {
        push_char(&mut out, c);
    }
    if cut < text.len() {
        let _ = write!(out, "…({} more bytes)", text.len() - cut);
    }
    Cow::Owned(out)
}

/// `text` with its control characters escaped as [`excerpt`] does, but not cut: for whole
/// messages (whose quoted parts are already cut) and paths. Applying it twice changes
/// nothing more.
pub fn escape_controls(text: &str) -> Cow<'_, str> {
    if !text.chars().any(unsafe_char) {
        return Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len() + 16);
    for c in text.chars() {
        push_char(&mut out, c);
    }
    Cow::Owned(out)
}

/// The most characters of a path, key or value shown in a message: far above any real one
/// (Linux paths reach 4096 bytes only in theory), but a scene file can name a path or a key
/// of a megabyte.
const MAX_NAME_CHARS: usize = 1024;

/// A path, key path or value for a message: escaped as [`escape_controls`] does, and cut
/// only past [`MAX_NAME_CHARS`], so that real names are shown whole (their end is often
/// the part that matters).
pub(crate) fn name_text(text: &str) -> Cow<'_, str> {
    quote(text, MAX_NAME_CHARS)
}

/// [`name_text`] of a path (lossy for names that are not UTF-8).
pub(crate) fn path_text(path: &std::path::Path) -> String {
    name_text(&path.to_string_lossy()).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn terminal_sequences_are_escaped_and_long_text_is_cut() {
        assert!(matches!(excerpt("f 1 2 3"), Cow::Borrowed("f 1 2 3")));
        assert_eq!(
            excerpt("f 1 2 \x1b]0;title\x07\x1b[2J"),
            "f 1 2 \\u{1b}]0;title\\u{7}\\u{1b}[2J"
        );
        assert_eq!(excerpt("a\tb\r\n\u{202e}"), "a\\tb\\r\\n\\u{202e}");
        let long = "é".repeat(100);
        let e = excerpt(&long);
        assert!(e.starts_with(&"é".repeat(MAX_EXCERPT_CHARS)), "{e}");
        assert!(e.ends_with("…(40 more bytes)"), "{e}");
        let once = escape_controls("\x1b[2J");
        assert_eq!(escape_controls(&once), once);
    }
}
