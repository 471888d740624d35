//! "Simulate only the effects a scene calls for": the analysis of a scene and its settings
//! into the set of effects the integrator will simulate, each with the reason it is on or off.
//!
//! Each decision is stored once, in the field the integrator reads ([`Effects::shadows`],
//! [`Effects::reflection`], ...); the report pairs it with the reason kept beside it.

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
    /// Colour texture maps looked up at hits.
    Textures,
    /// Alpha cut-outs: hit filters in the intersectors let rays pass through holes.
    AlphaCutouts,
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
            Effect::Textures => write!(f, "textures"),
            Effect::AlphaCutouts => write!(f, "alpha cut-outs"),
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
    /// Look up colour textures at hits (only for the lanes whose material has them).
    pub textures: bool,
    /// Some mesh has an alpha cut-out (its filter acts in the intersectors, whatever this
    /// plan says: it decides what is hit).
    pub alpha_cutouts: bool,
    /// Samples per pixel actually traced (1 without antialiasing: every sample would be the
    /// same ray).
    pub spp: u32,
    /// `false` for [`Effects::ungated`]: rays are traced even where they cannot contribute.
    pub gated: bool,
    /// Every decided effect with the reason for its decision, in the report's order; whether
    /// it is on is read from the fields above ([`Effects::is_on`]).
    reasons: Vec<(Effect, String)>,
}

/// An effect switch of `[render.effects]`: `Err` with the reason when it is off.
fn effect_switch(on: bool) -> Result<(), String> {
    if on {
        Ok(())
    } else {
        Err("switched off in [render.effects]".into())
    }
}

/// Whether any channel is positive.
fn nonzero(v: glam::Vec3) -> bool {
    v.max_element() > 0.0
}

/// The decisions being made for one scene, in the report's order.
struct Analysis<'s> {
    scene: &'s Scene,
    /// `false` for [`Effects::ungated`]: a switched-on effect is on even when nothing needs it.
    gate: bool,
    reasons: Vec<(Effect, String)>,
}

impl Analysis<'_> {
    /// Decides one effect and records why: `switch` is `Err(why)` when the scene switches it
    /// off, `possible` whether something in the scene can produce it, `why_not` the reason
    /// when nothing can.
    fn decide(
        &mut self,
        effect: Effect,
        switch: Result<(), String>,
        possible: bool,
        why_not: String,
    ) -> bool {
        let gate = self.gate;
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
        self.reasons.push((effect, reason));
        on
    }

    /// Ambient and emitted light, the terms that need no light: `(ambient, emission)`.
    fn unlit_terms(&mut self) -> (bool, bool) {
        let (scene, sw) = (self.scene, &self.scene.render.effects);
        let mats = &scene.materials;
        let ambient = self.decide(
            Effect::Ambient,
            effect_switch(sw.ambient),
            nonzero(scene.ambient) && mats.iter().any(|m| m.ka > 0.0 && nonzero(m.diffuse_color)),
            if nonzero(scene.ambient) {
                "no material has k_a·O_d > 0".into()
            } else {
                "I_a is zero".into()
            },
        );
        let emission = self.decide(
            Effect::Emission,
            effect_switch(sw.emission),
            mats.iter().any(|m| nonzero(m.emission)),
            "no material emits".into(),
        );
        (ambient, emission)
    }

    /// The terms of the local model that lights feed: `(diffuse, specular)`.
    fn lit_terms(&mut self) -> (bool, bool) {
        let (scene, sw) = (self.scene, &self.scene.render.effects);
        let mats = &scene.materials;
        let lit = scene.lights.iter().any(|l| nonzero(l.intensity)) || scene.emitters_light();
        let diffuse = self.decide(
            Effect::Diffuse,
            effect_switch(sw.diffuse),
            lit && mats.iter().any(|m| m.kd > 0.0 && nonzero(m.diffuse_color)),
            if lit {
                "no material has k_d·O_d > 0".into()
            } else {
                "no light has non-zero intensity".into()
            },
        );
        let specular = self.decide(
            Effect::Specular,
            effect_switch(sw.specular),
            lit && mats.iter().any(|m| m.ks > 0.0 && nonzero(m.specular_color)),
            if lit {
                "no material has k_s·O_s > 0".into()
            } else {
                "no light has non-zero intensity".into()
            },
        );
        (diffuse, specular)
    }

    /// Per light, given whether any lit term is on: `(attenuation, shadows,
    /// light_active)`. A spot light whose cone misses every mesh, or a light farther than its
    /// range from every mesh, contributes nothing (`super::lights::reach`).
    fn point_lights(&mut self, terms: bool) -> (Vec<bool>, Vec<bool>, Vec<bool>) {
        let (scene, sw) = (self.scene, &self.scene.render.effects);
        let mut attenuation = Vec::new();
        let mut shadows = Vec::new();
        let mut light_active = Vec::new();
        // The meshes' bounds, only for lights with a cone or a range.
        let shaped = |l: &crate::scene::Light| {
            l.range.is_some() || matches!(l.kind, crate::scene::LightKind::Spot { .. })
        };
        let bounds = if scene.lights.iter().any(shaped) {
            super::lights::mesh_bounds(scene)
        } else {
            Vec::new()
        };
        for (i, l) in scene.lights.iter().enumerate() {
            let reach = if shaped(l) {
                super::lights::reach(l, &bounds)
            } else {
                Ok(())
            };
            let active = nonzero(l.intensity) && terms && reach.is_ok();
            let idle = match &reach {
                Err(why) if nonzero(l.intensity) && terms => why.clone(),
                _ => format!("light '{}' contributes nothing", l.name),
            };
            light_active.push(active || !self.gate);
            let directional = matches!(l.kind, crate::scene::LightKind::Directional { .. });
            attenuation.push(self.decide(
                Effect::Attenuation(i),
                effect_switch(sw.attenuation),
                (!l.attenuation.is_none() || l.range.is_some()) && active && !directional,
                if !active {
                    idle.clone()
                } else if directional {
                    format!("light '{}' is directional: no falloff", l.name)
                } else {
                    "attenuation is (1, 0, 0)".into()
                },
            ));
            shadows.push(self.decide(
                Effect::Shadows(i),
                if !l.shadows && sw.shadows {
                    Err(format!("light '{}' has shadows = false", l.name))
                } else {
                    effect_switch(sw.shadows)
                },
                active,
                idle,
            ));
        }
        (attenuation, shadows, light_active)
    }

    /// Emissive meshes as lights, given whether any lit term is on: `(area_lights,
    /// area_shadows)`.
    fn area_lights(&mut self, terms: bool) -> (bool, bool) {
        let scene = self.scene;
        // Off by the scene's choice of lighting, not by an effect switch.
        let area_switch = if scene.render.area_lights == crate::scene::AreaLightMode::Off {
            Err("render.area_lights = \"off\": emitters are seen but light nothing".to_string())
        } else {
            Ok(())
        };
        let emitters = scene.emitters_light();
        let area_lights = self.decide(
            Effect::AreaLights,
            area_switch.clone(),
            emitters && terms,
            if !emitters {
                "no mesh has an emissive material".into()
            } else {
                "no material has a diffuse or specular term".into()
            },
        );
        let area_shadows = self.decide(
            Effect::AreaShadows,
            area_switch.and(effect_switch(scene.render.effects.shadows)),
            area_lights,
            "no area lights".into(),
        );
        (area_lights, area_shadows)
    }

    /// The rays spawned at hits: `(reflection, refraction)`.
    fn secondary_rays(&mut self) -> (bool, bool) {
        let (scene, sw) = (self.scene, &self.scene.render.effects);
        let mats = &scene.materials;
        let depth = scene.render.max_depth > 0;
        let reflection = self.decide(
            Effect::Reflection,
            effect_switch(sw.reflection),
            depth && mats.iter().any(|m| m.kr > 0.0),
            if depth {
                "every k_r is zero".into()
            } else {
                "max depth is 0".into()
            },
        );
        let refraction = self.decide(
            Effect::Refraction,
            effect_switch(sw.refraction),
            depth && mats.iter().any(|m| m.kt > 0.0),
            if depth {
                "every k_t is zero".into()
            } else {
                "max depth is 0".into()
            },
        );
        (reflection, refraction)
    }

    /// Several jittered samples per pixel. A sampling decision, not an effect that may or
    /// may not contribute: it is never forced on, so one sample per pixel always means the
    /// pixel centre.
    fn antialiasing(&mut self) -> bool {
        let sw = &self.scene.render.effects;
        let antialiasing = sw.antialiasing && self.scene.render.spp > 1;
        let reason = if !sw.antialiasing {
            "switched off in [render.effects]: one sample at each pixel centre".into()
        } else if antialiasing {
            "needed".into()
        } else {
            "one sample per pixel".into()
        };
        self.reasons.push((Effect::Antialiasing, reason));
        antialiasing
    }

    /// The surface maps: `(textures, alpha cut-outs)`. Neither has a switch: they are what
    /// the materials are. The texture step is gated like the other effects; cut-outs are
    /// geometry (which rays hit what), so they are on whenever a mesh has one.
    fn surface_maps(&mut self) -> (bool, bool) {
        let scene = self.scene;
        let textures = self.decide(
            Effect::Textures,
            Ok(()),
            scene.has_colour_textures(),
            "no material has a colour texture".into(),
        );
        let cutouts = scene.has_alpha_cutouts();
        self.reasons.push((
            Effect::AlphaCutouts,
            if cutouts {
                "needed: hit filters installed on the alpha-tested meshes".into()
            } else {
                "no mesh has an alpha cut-out".into()
            },
        ));
        (textures, cutouts)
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

    /// Makes every decision in the report's order; `gate` is `false` for [`Effects::ungated`].
    fn build(scene: &Scene, gate: bool) -> Self {
        let mut a = Analysis {
            scene,
            gate,
            reasons: Vec::new(),
        };
        let (ambient, emission) = a.unlit_terms();
        let (diffuse, specular) = a.lit_terms();
        let (attenuation, shadows, light_active) = a.point_lights(diffuse || specular);
        let (area_lights, area_shadows) = a.area_lights(diffuse || specular);
        let (reflection, refraction) = a.secondary_rays();
        let antialiasing = a.antialiasing();
        let (textures, alpha_cutouts) = a.surface_maps();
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
            textures,
            alpha_cutouts,
            spp,
            gated: gate,
            reasons: a.reasons,
        }
    }

    /// Whether `effect` is simulated (`false` for a light index the scene does not have).
    pub fn is_on(&self, effect: Effect) -> bool {
        let light = |v: &[bool], i: usize| v.get(i).copied().unwrap_or(false);
        match effect {
            Effect::Ambient => self.ambient,
            Effect::Emission => self.emission,
            Effect::Diffuse => self.diffuse,
            Effect::Specular => self.specular,
            Effect::Attenuation(i) => light(&self.attenuation, i),
            Effect::Shadows(i) => light(&self.shadows, i),
            Effect::AreaLights => self.area_lights,
            Effect::AreaShadows => self.area_shadows,
            Effect::Reflection => self.reflection,
            Effect::Refraction => self.refraction,
            Effect::Antialiasing => self.antialiasing,
            Effect::Textures => self.textures,
            Effect::AlphaCutouts => self.alpha_cutouts,
        }
    }

    /// Every decision with its reason, in a fixed order.
    pub fn decisions(&self) -> impl Iterator<Item = Decision> + '_ {
        self.reasons.iter().map(|(effect, reason)| Decision {
            effect: *effect,
            on: self.is_on(*effect),
            reason: reason.clone(),
        })
    }

    /// A human-readable summary: one line per effect, "on"/"off" and why.
    pub fn report(&self) -> String {
        let mut s = String::new();
        for (effect, reason) in &self.reasons {
            s.push_str(&format!(
                "  {:<22} {:<4} {}\n",
                effect.to_string(),
                if self.is_on(*effect) { "on" } else { "off" },
                reason
            ));
        }
        s
    }
}
