//! The knobs a sweep turns: one name per knob, the one written into the CSV, the markdown
//! and the charts' legends.

use std::fmt;

/// What a measured setting varies against the scene's own settings.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Knob {
    /// Nothing: the scene's own settings.
    Base,
    /// Samples per pixel.
    Spp,
    /// Recursion depth.
    Depth,
    /// Area lights: the point approximation, or the number of samples per emitter.
    Area,
    /// The shading model.
    Model,
    /// Shading precision.
    Precision,
    /// Embree's robust mode.
    Robust,
    /// Embree's build quality.
    Quality,
    /// The acceleration backend.
    Backend,
    /// Samples per pixel and area-light samples together.
    SppArea,
    /// Samples per pixel and recursion depth together.
    SppDepth,
}

impl Knob {
    /// Every knob, in the order the sweep plans them and the charts' legends list them.
    pub const ALL: [Knob; 11] = [
        Knob::Base,
        Knob::Spp,
        Knob::Depth,
        Knob::Area,
        Knob::Model,
        Knob::Precision,
        Knob::Robust,
        Knob::Quality,
        Knob::Backend,
        Knob::SppArea,
        Knob::SppDepth,
    ];

    /// The knob's name in CSV files, markdown and legends (`spp`, `spp×area`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Knob::Base => "base",
            Knob::Spp => "spp",
            Knob::Depth => "depth",
            Knob::Area => "area",
            Knob::Model => "model",
            Knob::Precision => "precision",
            Knob::Robust => "robust",
            Knob::Quality => "quality",
            Knob::Backend => "backend",
            Knob::SppArea => "spp×area",
            Knob::SppDepth => "spp×depth",
        }
    }

    /// Whether the knob varies two settings at once, so that steps between its points
    /// compare nothing.
    pub fn is_combination(self) -> bool {
        matches!(self, Knob::SppArea | Knob::SppDepth)
    }
}

impl fmt::Display for Knob {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_knob_has_its_own_name() {
        let names: Vec<&str> = Knob::ALL.iter().map(|k| k.name()).collect();
        for (i, n) in names.iter().enumerate() {
            assert!(!names[..i].contains(n), "{n} twice");
        }
        assert_eq!(Knob::SppArea.to_string(), "spp×area");
    }
}
