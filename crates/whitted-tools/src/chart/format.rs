//! Numbers as a chart writes them: short tick labels without float noise (`0.002`, `20`,
//! `1e5`), triangle counts (`20k`, `1.6M`), three significant digits for hover texts, and the
//! estimated width of a text, by which labels are laid out.

/// A tick label: the shortest decimal of at most four significant digits, or `1e5`-style
/// from 10⁵ and below 10⁻⁴.
pub fn number(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return if v == 0.0 { "0".into() } else { v.to_string() };
    }
    if !(1e-4..1e5).contains(&v.abs()) {
        return exponent(v);
    }
    let digits = (3 - v.abs().log10().floor() as i32).max(0) as usize;
    trim(format!("{v:.digits$}"))
}

/// `2.5e5`, `1e-4`: up to three significant digits and the exponent.
fn exponent(v: f64) -> String {
    let e = v.abs().log10().floor() as i32;
    let mut m = v / super::ticks::scaled(1.0, e);
    let mut e = e;
    // 9.9996 rounds up to the next decade.
    if (m.abs() * 100.0).round() >= 1000.0 {
        m /= 10.0;
        e += 1;
    }
    format!("{}e{e}", trim(format!("{m:.2}")))
}

/// `1.50` → `1.5`, `2.00` → `2`.
fn trim(s: String) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// A triangle count: `800`, `1k`, `20k`, `1.6M`, `2G`.
pub fn count(v: f64) -> String {
    let (scale, unit) = match v.abs() {
        a if a >= 1e9 => (1e9, "G"),
        a if a >= 1e6 => (1e6, "M"),
        a if a >= 1e3 => (1e3, "k"),
        _ => (1.0, ""),
    };
    let m = v / scale;
    let digits = if m.abs() >= 100.0 { 0 } else { 1 };
    format!("{}{unit}", trim(format!("{m:.digits$}")))
}

/// Three significant digits and no float noise (`0.0123`, `2`, `1e-5`): for hover texts and
/// prose.
pub fn significant(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if !(1e-3..1e4).contains(&v.abs()) {
        return format!("{v:.0e}");
    }
    let digits = (2 - v.abs().log10().floor() as i32).max(0) as usize;
    trim(format!("{v:.digits$}"))
}

/// The width of `text` in a sans-serif face at `size` pixels, estimated a little wide (0.6
/// of the size per character, the average of Helvetica-like faces being about 0.5–0.55), so
/// that texts laid out apart by it do not touch whatever face the viewer picks.
pub fn text_width(text: &str, size: f64) -> f64 {
    0.6 * size * text.chars().count() as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_have_no_float_noise() {
        let cases = [
            (0.0, "0"),
            (0.002, "0.002"),
            (0.05, "0.05"),
            (0.1 + 0.2, "0.3"),
            (1.0, "1"),
            (20.0, "20"),
            (12.5, "12.5"),
            (1234.0, "1234"),
            (1e5, "1e5"),
            (2.5e5, "2.5e5"),
            (1e-4, "0.0001"),
            (5e-4, "0.0005"),
            (5e-5, "5e-5"),
            (9.9996e6, "1e7"),
            (-0.02, "-0.02"),
        ];
        for (v, want) in cases {
            assert_eq!(number(v), want, "{v}");
        }
    }

    #[test]
    fn counts_are_short() {
        let cases = [
            (800.0, "800"),
            (1000.0, "1k"),
            (2e4, "20k"),
            (1.6e6, "1.6M"),
            (1.6e7, "16M"),
            (2.5e5, "250k"),
            (2e9, "2G"),
        ];
        for (v, want) in cases {
            assert_eq!(count(v), want, "{v}");
        }
    }

    #[test]
    fn three_significant_digits() {
        assert_eq!(significant(0.0), "0");
        assert_eq!(significant(0.012345), "0.0123");
        assert_eq!(significant(2.0), "2");
        assert_eq!(significant(1e-5), "1e-5");
        assert_eq!(significant(41.234), "41.2");
    }

    #[test]
    fn wider_texts_are_wider() {
        assert_eq!(text_width("", 12.0), 0.0);
        assert!(text_width("spp=16", 12.0) > text_width("spp=1", 12.0));
        assert!(text_width("a", 16.0) > text_width("a", 12.0));
    }
}
