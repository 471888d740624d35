//! The colours of every chart the tools draw: one fixed palette, so that a series keeps its
//! colour from chart to chart.

use plotters::style::RGBColor;

/// The `i`-th colour of a fixed, distinguishable palette.
pub fn colour(i: usize) -> RGBColor {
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
    RGBColor(r, g, b)
}
