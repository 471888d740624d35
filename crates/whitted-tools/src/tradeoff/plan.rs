//! What a sweep measures: the scene's own settings, then one knob at a time, then
//! combinations of the sampling knobs; and which of them the report shows as images.

use super::knob::Knob;
use whitted::accel::{BackendKind, EmbreeQuality};
use whitted::scene::{AreaLightMode, Precision, RenderSettings, ShadingModel};

/// One setting to measure.
#[derive(Clone, Debug)]
pub struct Planned {
    /// The knob it varies.
    pub knob: Knob,
    /// The knob's value, e.g. "16" or "point".
    pub value: String,
    /// The settings to render.
    pub settings: RenderSettings,
}

/// The settings to measure: the base, one knob at a time, and combinations. `quick` keeps
/// fewer values per knob and leaves out the backend knobs and the combinations.
pub fn plan(base: &RenderSettings, has_area_lights: bool, quick: bool) -> Vec<Planned> {
    let mut p = Plan {
        base,
        out: vec![Planned {
            knob: Knob::Base,
            value: "scene".to_string(),
            settings: base.clone(),
        }],
    };
    p.sampling(has_area_lights, quick);
    p.shading();
    if !quick {
        p.backends();
        p.combinations(has_area_lights);
    }
    p.out
}

/// The labels (knob and value) whose images the report shows next to the reference.
pub const SHOWN: &[(Knob, &str)] = &[
    (Knob::Base, "scene"),
    (Knob::Spp, "1"),
    (Knob::Spp, "16"),
    (Knob::Depth, "0"),
    (Knob::Area, "point"),
    (Knob::Area, "4"),
    (Knob::Model, "blinn"),
];

/// Whether the report shows the image of `knob` at `value`.
pub fn shown(knob: Knob, value: &str) -> bool {
    SHOWN.iter().any(|&(k, v)| k == knob && v == value)
}

/// The full sweep's sample counts (samples per pixel, area samples per emitter).
const SAMPLES: &[u32] = &[1, 2, 4, 8, 16, 32, 64, 128, 256];
/// The quick sweep's.
const QUICK_SAMPLES: &[u32] = &[1, 4, 16];

/// The plan as it grows: every setting is the base with one change.
struct Plan<'a> {
    base: &'a RenderSettings,
    out: Vec<Planned>,
}

impl Plan<'_> {
    fn push(&mut self, knob: Knob, value: String, change: impl Fn(&mut RenderSettings)) {
        let mut settings = self.base.clone();
        change(&mut settings);
        self.out.push(Planned {
            knob,
            value,
            settings,
        });
    }

    /// Samples per pixel, recursion depth and, where emitters light the scene, the area
    /// lights: the point approximation, then samples per emitter.
    fn sampling(&mut self, has_area_lights: bool, quick: bool) {
        let samples = if quick { QUICK_SAMPLES } else { SAMPLES };
        for &n in samples {
            self.push(Knob::Spp, n.to_string(), |s| s.spp = n);
        }
        let depths: &[u32] = if quick {
            &[0, 2]
        } else {
            &[0, 1, 2, 3, 4, 6, 8]
        };
        for &d in depths {
            self.push(Knob::Depth, d.to_string(), |s| s.max_depth = d);
        }
        if has_area_lights {
            self.push(Knob::Area, AreaLightMode::Point.name().into(), |s| {
                s.area_lights = AreaLightMode::Point
            });
            for &n in samples {
                self.push(Knob::Area, n.to_string(), |s| {
                    s.area_lights = AreaLightMode::Sampled;
                    s.area_light_samples = n;
                });
            }
        }
    }

    /// The shading model and the shading precision.
    fn shading(&mut self) {
        for m in ShadingModel::ALL {
            self.push(Knob::Model, m.name().into(), |s| s.model = m);
        }
        for p in Precision::ALL {
            self.push(Knob::Precision, p.name().into(), |s| s.precision = p);
        }
    }

    /// Embree's robust mode and build quality, then the backends themselves.
    fn backends(&mut self) {
        for robust in [false, true] {
            self.push(Knob::Robust, robust.to_string(), |s| {
                s.backend.kind = BackendKind::Embree;
                s.backend.embree.robust = robust;
            });
        }
        for q in EmbreeQuality::ALL {
            self.push(Knob::Quality, q.name().into(), |s| {
                s.backend.kind = BackendKind::Embree;
                s.backend.embree.quality = q;
            });
        }
        // Brute force is the reference's backend on small scenes, not a setting to trade.
        for b in [
            BackendKind::Embree,
            BackendKind::ObvhsBvh2,
            BackendKind::ObvhsCwbvh,
        ] {
            self.push(Knob::Backend, b.name().into(), |s| s.backend.kind = b);
        }
    }

    /// Samples per pixel with area samples (where emitters light the scene) and with depth.
    fn combinations(&mut self, has_area_lights: bool) {
        if has_area_lights {
            for &n in &[1u32, 4, 16, 64] {
                for &a in &[1u32, 4, 16, 64] {
                    self.push(Knob::SppArea, format!("{n}×{a}"), |s| {
                        s.spp = n;
                        s.area_lights = AreaLightMode::Sampled;
                        s.area_light_samples = a;
                    });
                }
            }
        }
        for &n in &[1u32, 4, 16] {
            for &d in &[1u32, 3, 6] {
                self.push(Knob::SppDepth, format!("{n}×{d}"), |s| {
                    s.spp = n;
                    s.max_depth = d;
                });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_plan_lists_its_knobs_in_order() {
        let base = RenderSettings::default();
        let quick = plan(&base, true, true);
        assert_eq!(quick[0].knob, Knob::Base);
        let labels: Vec<String> = quick
            .iter()
            .map(|p| format!("{}={}", p.knob, p.value))
            .collect();
        assert_eq!(
            labels,
            [
                "base=scene",
                "spp=1",
                "spp=4",
                "spp=16",
                "depth=0",
                "depth=2",
                "area=point",
                "area=1",
                "area=4",
                "area=16",
                "model=phong",
                "model=blinn",
                "precision=f32",
                "precision=f64",
            ]
        );
        let full = plan(&base, false, false);
        assert!(!full
            .iter()
            .any(|p| p.knob == Knob::Area || p.knob == Knob::SppArea));
        assert_eq!(full.iter().filter(|p| p.knob == Knob::SppDepth).count(), 9);
        assert_eq!(full.iter().filter(|p| p.knob == Knob::Backend).count(), 3);
    }
}
