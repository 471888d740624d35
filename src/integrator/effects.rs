//! "Simulate only the effects a scene calls for": the analysis of a scene and its settings
//! into the set of effects the integrator will simulate, each with the reason it is on or off.

use crate::scene::Scene;
use std::fmt;

/// One simulated effect.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Effect {
    /// `I_a k_a O_d`.
    Ambient,
    /// Emitted radiance of emissive materials.
    Emission,
    /// `k_d O_d (N·L)`.
    Diffuse,
    /// `k_s O_s (R·V)^n` or `(N·H)^n`.
    Specular,
    /// Distance attenuation of one light.
    Attenuation(usize),
    /// Shadow rays of one light.
    Shadows(usize),
    /// Emissive meshes lighting the scene (point approximation or Monte Carlo samples).
    AreaLights,
    /// Shadow rays of the area lights.
    AreaShadows,
    /// Mirror reflection rays.
    Reflection,
    /// Refraction rays (and total internal reflection).
    Refraction,
    /// Several jittered samples per pixel.
    Antialiasing,
}

impl fmt::Display for Effect {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Effect::Ambient => write!(f, "ambient"),
            Effect::Emission => write!(f, "emission"),
            Effect::Diffuse => write!(f, "diffuse"),
            Effect::Specular => write!(f, "specular"),
            Effect::Attenuation(i) => write!(f, "attenuation[light {i}]"),
            Effect::Shadows(i) => write!(f, "shadows[light {i}]"),
            Effect::AreaLights => write!(f, "area lights"),
            Effect::AreaShadows => write!(f, "area-light shadows"),
            Effect::Reflection => write!(f, "reflection"),
            Effect::Refraction => write!(f, "refraction"),
            Effect::Antialiasing => write!(f, "antialiasing"),
        }
    }
}

/// The decision for one effect.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Decision {
    /// Which effect.
    pub effect: Effect,
    /// Simulated or not.
    pub on: bool,
    /// Why (shown by `whitted info` and after every render).
    pub reason: String,
}

/// What the integrator simulates for one scene and its settings.
#[derive(Clone, Debug, PartialEq)]
pub struct Effects {
    /// Add `I_a k_a O_d` at hits.
    pub ambient: bool,
    /// Add emitted radiance at hits.
    pub emission: bool,
    /// Evaluate the diffuse term.
    pub diffuse: bool,
    /// Evaluate the specular term.
    pub specular: bool,
    /// Per light: evaluate attenuation (false means factor 1 without arithmetic).
    pub attenuation: Vec<bool>,
    /// Per light: trace shadow rays.
    pub shadows: Vec<bool>,
    /// Per light: the light can contribute at all (non-zero intensity, some term on).
    pub light_active: Vec<bool>,
    /// Emissive meshes light the scene.
    pub area_lights: bool,
    /// Trace shadow rays towards area-light samples.
    pub area_shadows: bool,
    /// Trace reflection rays.
    pub reflection: bool,
    /// Trace refraction rays.
    pub refraction: bool,
    /// Jitter samples within the pixel (otherwise one sample at the pixel centre).
    pub antialiasing: bool,
    /// Samples per pixel actually traced (1 without antialiasing: every sample would be the same ray).
    pub spp: u32,
    /// `false` for [`Effects::ungated`]: rays are traced even where they cannot contribute.
    pub gated: bool,
    /// Every decision with its reason, in a fixed order.
    pub decisions: Vec<Decision>,
}

/// An effect switch of `[render.effects]`: `Err` with the reason when it is off.
fn effect_switch(on: bool) -> Result<(), String> {
    if on {
        Ok(())
    } else {
        Err("switched off in [render.effects]".into())
    }
}

impl Effects {
    /// Analyses `scene`: an effect is on when its switch is on and something in the scene can
    /// produce it.
    pub fn analyse(scene: &Scene) -> Self {
        Self::build(scene, true)
    }

    /// Every effect whose switch is on, whether or not the scene can produce it: for tests
    /// that show the gating changes no pixel.
    pub fn ungated(scene: &Scene) -> Self {
        Self::build(scene, false)
    }

    fn build(scene: &Scene, gate: bool) -> Self {
        let sw = &scene.render.effects;
        let mats = &scene.materials;
        let mut decisions = Vec::new();
        // `switch`: `Err(why)` when the scene switches the effect off, with the reason.
        let mut decide =
            |effect: Effect, switch: Result<(), String>, possible: bool, why_not: String| -> bool {
                let on = switch.is_ok() && (possible || !gate);
                let reason = if let Err(off) = switch {
                    off
                } else if possible {
                    "needed".to_string()
                } else if !gate {
                    format!("forced on (gating disabled), although {why_not}")
                } else {
                    why_not
                };
                decisions.push(Decision { effect, on, reason });
                on
            };

        let nonzero = |v: glam::Vec3| v.max_element() > 0.0;
        let ambient = decide(
            Effect::Ambient,
            effect_switch(sw.ambient),
            nonzero(scene.ambient) && mats.iter().any(|m| m.ka > 0.0 && nonzero(m.diffuse_color)),
            if nonzero(scene.ambient) {
                "no material has k_a·O_d > 0".into()
            } else {
                "I_a is zero".into()
            },
        );
        let emission = decide(
            Effect::Emission,
            effect_switch(sw.emission),
            mats.iter().any(|m| nonzero(m.emission)),
            "no material emits".into(),
        );
        // Off by the scene's choice of lighting, not by an effect switch.
        let area_switch = if scene.render.area_lights == crate::scene::AreaLightMode::Off {
            Err("render.area_lights = \"off\": emitters are seen but light nothing".to_string())
        } else {
            Ok(())
        };
        let emitters = scene.emitters_light();
        let lit = scene.lights.iter().any(|l| nonzero(l.intensity)) || emitters;
        let diffuse = decide(
            Effect::Diffuse,
            effect_switch(sw.diffuse),
            lit && mats.iter().any(|m| m.kd > 0.0 && nonzero(m.diffuse_color)),
            if lit {
                "no material has k_d·O_d > 0".into()
            } else {
                "no light has non-zero intensity".into()
            },
        );
        let specular = decide(
            Effect::Specular,
            effect_switch(sw.specular),
            lit && mats.iter().any(|m| m.ks > 0.0 && nonzero(m.specular_color)),
            if lit {
                "no material has k_s·O_s > 0".into()
            } else {
                "no light has non-zero intensity".into()
            },
        );
        let mut attenuation = Vec::new();
        let mut shadows = Vec::new();
        let mut light_active = Vec::new();
        for (i, l) in scene.lights.iter().enumerate() {
            let active = nonzero(l.intensity) && (diffuse || specular);
            light_active.push(active || !gate);
            attenuation.push(decide(
                Effect::Attenuation(i),
                effect_switch(sw.attenuation),
                !l.attenuation.is_none() && active,
                if !active {
                    format!("light '{}' contributes nothing", l.name)
                } else {
                    "attenuation is (1, 0, 0)".into()
                },
            ));
            shadows.push(decide(
                Effect::Shadows(i),
                if !l.shadows && sw.shadows {
                    Err(format!("light '{}' has shadows = false", l.name))
                } else {
                    effect_switch(sw.shadows)
                },
                active,
                format!("light '{}' contributes nothing", l.name),
            ));
        }
        let area_lights = decide(
            Effect::AreaLights,
            area_switch.clone(),
            emitters && (diffuse || specular),
            if !emitters {
                "no mesh has an emissive material".into()
            } else {
                "no material has a diffuse or specular term".into()
            },
        );
        let area_shadows = decide(
            Effect::AreaShadows,
            area_switch.and(effect_switch(sw.shadows)),
            area_lights,
            "no area lights".into(),
        );

        let depth = scene.render.max_depth > 0;
        let reflection = decide(
            Effect::Reflection,
            effect_switch(sw.reflection),
            depth && mats.iter().any(|m| m.kr > 0.0),
            if depth {
                "every k_r is zero".into()
            } else {
                "max depth is 0".into()
            },
        );
        let refraction = decide(
            Effect::Refraction,
            effect_switch(sw.refraction),
            depth && mats.iter().any(|m| m.kt > 0.0),
            if depth {
                "every k_t is zero".into()
            } else {
                "max depth is 0".into()
            },
        );
        // Antialiasing is a sampling decision, not an effect that may or may not contribute:
        // it is never forced on, so one sample per pixel always means the pixel centre.
        let antialiasing = sw.antialiasing && scene.render.spp > 1;
        decisions.push(Decision {
            effect: Effect::Antialiasing,
            on: antialiasing,
            reason: if !sw.antialiasing {
                "switched off in [render.effects]: one sample at each pixel centre".into()
            } else if antialiasing {
                "needed".into()
            } else {
                "one sample per pixel".into()
            },
        });
        let spp = if antialiasing {
            scene.render.spp.max(1)
        } else {
            1
        };
        Self {
            ambient,
            emission,
            diffuse,
            specular,
            attenuation,
            shadows,
            light_active,
            area_lights,
            area_shadows,
            reflection,
            refraction,
            antialiasing,
            spp,
            gated: gate,
            decisions,
        }
    }

    /// A human-readable summary: one line per effect, "on"/"off" and why.
    pub fn report(&self) -> String {
        let mut s = String::new();
        for d in &self.decisions {
            s.push_str(&format!(
                "  {:<22} {:<4} {}\n",
                d.effect.to_string(),
                if d.on { "on" } else { "off" },
                d.reason
            ));
        }
        s
    }
}
