//! The UTF-8 byte-order mark that Windows tools write at the start of text files. Left in, it
//! is read as part of the first line (an OBJ's first vertex lost, every later index shifted by
//! one), so each parser (scene TOML, OBJ, MTL) drops it from the text it is given, whatever
//! the text's source.

const BOM: char = '\u{feff}';

/// `text` without a leading byte-order mark.
pub(crate) fn without_bom(text: &str) -> &str {
    text.strip_prefix(BOM).unwrap_or(text)
}

/// Drops a leading byte-order mark from `text` in place (no copy of the text).
pub(crate) fn drop_bom(text: &mut String) {
    if text.starts_with(BOM) {
        text.drain(..BOM.len_utf8());
    }
}
