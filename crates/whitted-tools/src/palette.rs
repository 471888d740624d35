//! The colours of every chart the tools draw: one fixed palette, so that a series keeps its
//! colour from chart to chart.

/// A colour of 8-bit sRGB channels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    /// Black, for the base point and the lines that are no series.
    pub const BLACK: Rgb = Rgb(0, 0, 0);

    /// A grey of the given level (0 black, 255 white).
    pub const fn grey(level: u8) -> Rgb {
        Rgb(level, level, level)
    }

    /// The colour with `1 - keep` of white mixed in: a paler line of the same series.
    pub fn lighter(self, keep: f64) -> Rgb {
        let mix = |c: u8| (f64::from(c) * keep + 255.0 * (1.0 - keep)).round() as u8;
        Rgb(mix(self.0), mix(self.1), mix(self.2))
    }

    /// `#rrggbb`, as SVG attributes take it.
    pub fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.0, self.1, self.2)
    }
}

/// The `i`-th colour of a fixed, distinguishable palette.
pub fn colour(i: usize) -> Rgb {
    // A fixed, distinguishable palette (Tableau 20, dark then light).
    const C: [(u8, u8, u8); 20] = [
        (31, 119, 180),
        (255, 127, 14),
        (44, 160, 44),
        (214, 39, 40),
        (148, 103, 189),
        (140, 86, 75),
        (227, 119, 194),
        (127, 127, 127),
        (188, 189, 34),
        (23, 190, 207),
        (174, 199, 232),
        (255, 187, 120),
        (152, 223, 138),
        (255, 152, 150),
        (197, 176, 213),
        (196, 156, 148),
        (247, 182, 210),
        (199, 199, 199),
        (219, 219, 141),
        (158, 218, 229),
    ];
    let (r, g, b) = C[i % C.len()];
    Rgb(r, g, b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_are_hex_triplets() {
        assert_eq!(colour(0).hex(), "#1f77b4");
        assert_eq!(Rgb::grey(120).hex(), "#787878");
        assert_eq!(colour(20), colour(0));
        assert_eq!(Rgb::BLACK.lighter(0.5), Rgb::grey(128));
        assert_eq!(colour(3).lighter(1.0), colour(3));
    }
}
