//! The TOML parser's messages made to say what the user needs: which key is written twice
//! (the parser says only "duplicate key"), what an integer key accepts (serde says "expected
//! u32", or "as i128" for an integer past 64 bits), and input quoted in them cut to an
//! excerpt. Also the error for a scene file that is not UTF-8, with line, column and byte
//! offset.

use super::super::error::{Location, SceneError};
use super::super::excerpt::{excerpt, name_text};
use super::super::validate::{MAX_AREA_SAMPLES, MAX_DEPTH, MAX_PIXELS, MAX_SPP};
use std::ops::Range;

/// What an integer key accepts, by its key path; `None` for keys this file does not know.
fn integer_accepts(key: &str) -> Option<String> {
    Some(match key {
        "camera.width" | "camera.height" => format!(
            "a whole number of pixels from 1 to {}, with width × height at most {MAX_PIXELS}",
            u32::MAX
        ),
        "render.spp" => format!("a whole number of samples per pixel from 1 to {MAX_SPP}"),
        "render.max_depth" => format!("a whole recursion depth from 0 to {MAX_DEPTH}"),
        "render.area_light_samples" => {
            format!("a whole number of samples per emissive mesh from 1 to {MAX_AREA_SAMPLES}")
        }
        "render.seed" => format!("a whole number from 0 to {}", u64::MAX),
        _ => return None,
    })
}

/// The parser's message `raw` about the value at `span` of the key `key`, made specific.
pub(super) fn message(
    text: &str,
    span: Option<&Range<usize>>,
    key: Option<&str>,
    raw: &str,
) -> String {
    let mut m = raw.to_string();
    if m.starts_with("duplicate key") {
        if let Some(span) = span {
            m = duplicate(text, span);
        }
    }
    // serde's "expected u32" names a Rust type; the user needs the key's range.
    for ty in ["u32", "u64"] {
        let tail = format!("expected {ty}");
        if m.ends_with(&tail) {
            if let Some(accepts) = key.and_then(integer_accepts) {
                m.truncate(m.len() - tail.len());
                m.push_str("expected ");
                m.push_str(&accepts);
            }
        }
    }
    // An integer beyond 64 bits: serde reports its own intermediate type.
    if let Some(i) = m.find(" as i128") {
        m.replace_range(i..i + " as i128".len(), ", which is out of range");
        m = m.replacen("invalid type: integer", "invalid value: integer", 1);
    }
    cut_quoted(&m)
}

/// Every `` `quoted` `` part of a message cut to an excerpt (a key or value of the file can
/// be a megabyte long), and the whole bounded.
fn cut_quoted(m: &str) -> String {
    let parts: Vec<String> = m
        .split('`')
        .enumerate()
        .map(|(i, p)| {
            if i % 2 == 1 {
                excerpt(p).into_owned()
            } else {
                p.to_string()
            }
        })
        .collect();
    name_text(&parts.join("`")).into_owned()
}

/// 1-based line of a byte offset, and the start of that line.
fn line_of(text: &str, offset: usize) -> (usize, usize) {
    let before = text.get(..offset).unwrap_or(text);
    (
        before.matches('\n').count() + 1,
        before.rfind('\n').map_or(0, |i| i + 1),
    )
}

/// The message for a key or table written twice: which one, in which table, and where it
/// was first written when that can be found.
fn duplicate(text: &str, span: &Range<usize>) -> String {
    let written = text.get(span.clone()).unwrap_or("").trim();
    let (line, start) = line_of(text, span.start);
    let this_line = text[start..].lines().next().unwrap_or("").trim();
    let lines: Vec<&str> = text[..start].lines().collect();
    if this_line.starts_with('[') {
        // A table header (or array of tables' key) repeated.
        let header = this_line.split('#').next().unwrap_or(this_line).trim();
        let first = lines
            .iter()
            .position(|l| l.trim().split('#').next().unwrap_or("").trim() == header);
        return format!(
            "the table `{header}` is written twice (here, line {line}{}); write each table once and put all its keys there",
            first.map_or(String::new(), |i| format!(", and first at line {}", i + 1))
        );
    }
    // A key repeated: in the table whose header comes last before it.
    let header_at = lines.iter().rposition(|l| l.trim_start().starts_with('['));
    let table = header_at.map_or("the top level".to_string(), |i| {
        format!(
            "`{}`",
            lines[i].trim().split('#').next().unwrap_or("").trim()
        )
    });
    let from = header_at.map_or(0, |i| i + 1);
    let first = lines[from..].iter().position(|l| {
        l.trim_start()
            .strip_prefix(written)
            .is_some_and(|rest| rest.trim_start().starts_with(['=', '.']))
    });
    format!(
        "duplicate key `{written}` in {table} (line {line}{}); each key may be written once per table",
        first.map_or(String::new(), |i| format!(", first written at line {}", from + i + 1))
    )
}

/// The error for a scene file whose bytes are not UTF-8 (TOML text must be): where the first
/// bad byte is, by line, column and byte offset, and what it is.
pub(crate) fn not_utf8(label: &str, bytes: &[u8], e: &std::str::Utf8Error) -> SceneError {
    let offset = e.valid_up_to();
    let valid = std::str::from_utf8(&bytes[..offset]).unwrap_or_default();
    let (line, start) = line_of(valid, offset);
    let column = valid[start..].chars().count() + 1;
    let bad: Vec<String> = bytes[offset..]
        .iter()
        .take(e.error_len().unwrap_or(bytes.len() - offset).min(4))
        .map(|b| format!("0x{b:02X}"))
        .collect();
    let clamp = |n: usize| u32::try_from(n).unwrap_or(u32::MAX);
    SceneError::Syntax {
        at: Location {
            file: label.to_string(),
            line: Some(clamp(line)),
            column: Some(clamp(column)),
        },
        key: None,
        message: format!(
            "the byte{} {} at byte offset {offset} {} not valid UTF-8; a scene file must be UTF-8 text, as TOML requires (re-save it as UTF-8; Latin-1 `é` is the byte 0xE9)",
            if bad.len() == 1 { "" } else { "s" },
            bad.join(" "),
            if bad.len() == 1 { "is" } else { "are" },
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_duplicate_key_is_named_with_its_table_and_first_line() {
        let text = "[camera]\nfov = 3\n\n[render]\nspp = 4\nspp = 5\n";
        let at = text.rfind("spp").unwrap();
        let m = duplicate(text, &(at..at + 3));
        assert_eq!(
            m,
            "duplicate key `spp` in `[render]` (line 6, first written at line 5); each key may be written once per table"
        );
        let text = "[render]\nspp = 1\n[render]\n";
        let at = text.rfind("render").unwrap();
        let m = duplicate(text, &(at..at + 6));
        assert!(
            m.contains("`[render]` is written twice") && m.contains("first at line 1"),
            "{m}"
        );
    }

    #[test]
    fn integer_messages_say_what_the_key_accepts() {
        let m = message(
            "",
            None,
            Some("render.spp"),
            "invalid type: integer `99999999999999999999` as i128, expected u32",
        );
        assert_eq!(m, "invalid value: integer `99999999999999999999`, which is out of range, expected a whole number of samples per pixel from 1 to 65536");
    }
}
