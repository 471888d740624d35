//! Which intersector to build, and how: [`Backend`], the one backend configuration of the
//! crate. Scene files, the command line, the benchmark and the tradeoff sweep all speak it.
//!
//! It carries the options of every backend (a scene file may set them all, and the command
//! line may then switch backends); each backend reads only its own, and
//! [`effective`](Backend::effective) drops the rest. Its [`label`](Backend::label)
//! (`embree-medium-robust`, `obvhs-cwbvh-fast`, `brute`) names what it builds in reports, CSV
//! files and on the command line.

use crate::names::{named_enum, UnknownName};

/// The backends by name, without their options: what `backend = "..."` in a scene file and
/// `--backend` on the command line choose.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum BackendKind {
    /// Intel Embree 4 through the safe wrapper.
    #[default]
    Embree,
    /// obvhs's binary BVH.
    ObvhsBvh2,
    /// obvhs's compressed wide BVH (8-wide).
    ObvhsCwbvh,
    /// Every triangle against every ray: the reference.
    Brute,
}

named_enum!(BackendKind, "backend", [
    Embree => "embree",
    ObvhsBvh2 => "obvhs-bvh2",
    ObvhsCwbvh => "obvhs-cwbvh",
    Brute => "brute",
]);

/// obvhs build presets (`BvhBuildParams::*_build`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ObvhsPreset {
    /// `fastest_build`
    Fastest,
    /// `very_fast_build`
    VeryFast,
    /// `fast_build`
    Fast,
    /// `medium_build`
    #[default]
    Medium,
    /// `slow_build`
    Slow,
    /// `very_slow_build`
    VerySlow,
}

named_enum!(ObvhsPreset, "obvhs preset", [
    Fastest => "fastest",
    VeryFast => "very-fast",
    Fast => "fast",
    Medium => "medium",
    Slow => "slow",
    VerySlow => "very-slow",
]);

/// Embree's build quality, re-exported for scene files and the command line.
pub use crate::embree::BuildQuality as EmbreeQuality;

/// The options of an Embree build.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct EmbreeOptions {
    /// BVH build quality.
    pub quality: EmbreeQuality,
    /// `RTC_SCENE_FLAG_ROBUST`: a watertight-leaning triangle test (and the static builder,
    /// so `quality = high` then has no effect).
    pub robust: bool,
}

impl EmbreeOptions {
    /// `medium`, `high-robust`, ...: the part of a label after `embree-`.
    pub fn label(&self) -> String {
        format!(
            "{}{}",
            self.quality.name(),
            if self.robust { "-robust" } else { "" }
        )
    }

    /// Every quality, without and then with robust.
    pub fn every() -> Vec<EmbreeOptions> {
        [false, true]
            .into_iter()
            .flat_map(|robust| EmbreeQuality::ALL.map(|quality| EmbreeOptions { quality, robust }))
            .collect()
    }
}

/// An intersector to build, with its build options.
///
/// Each backend reads only its own options (`embree` for Embree, `obvhs_preset` for both obvhs
/// trees, none for brute force); the others are kept, so that a scene file can set the options
/// of several backends and the command line can switch between them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Backend {
    /// Which backend.
    pub kind: BackendKind,
    /// Embree's build options.
    pub embree: EmbreeOptions,
    /// obvhs's build preset.
    pub obvhs_preset: ObvhsPreset,
}

impl Backend {
    /// Brute force: every triangle against every ray.
    pub const BRUTE: Backend = Backend::new(BackendKind::Brute);

    /// The backend `kind` with default options.
    pub const fn new(kind: BackendKind) -> Self {
        Self {
            kind,
            embree: EmbreeOptions {
                quality: EmbreeQuality::Medium,
                robust: false,
            },
            obvhs_preset: ObvhsPreset::Medium,
        }
    }

    /// Embree with `options`.
    pub fn embree(options: EmbreeOptions) -> Self {
        Self {
            embree: options,
            ..Self::new(BackendKind::Embree)
        }
    }

    /// obvhs's BVH2 (`wide = false`) or CWBVH (`wide = true`) with `preset`.
    pub fn obvhs(wide: bool, preset: ObvhsPreset) -> Self {
        let kind = if wide {
            BackendKind::ObvhsCwbvh
        } else {
            BackendKind::ObvhsBvh2
        };
        Self {
            obvhs_preset: preset,
            ..Self::new(kind)
        }
    }

    /// The same backend with the options it does not read at their defaults: two
    /// configurations that build the same structure have the same `effective()`.
    pub fn effective(&self) -> Self {
        let d = Self::new(self.kind);
        match self.kind {
            BackendKind::Embree => Self::embree(self.embree),
            BackendKind::ObvhsBvh2 | BackendKind::ObvhsCwbvh => Self {
                obvhs_preset: self.obvhs_preset,
                ..d
            },
            BackendKind::Brute => d,
        }
    }

    /// Whether this is Embree with its robust flag on.
    pub fn is_robust_embree(&self) -> bool {
        self.kind == BackendKind::Embree && self.embree.robust
    }

    /// The label used in reports, CSV files and on the command line, naming the options the
    /// backend reads: `embree-medium`, `embree-high-robust`, `obvhs-bvh2-fast`,
    /// `obvhs-cwbvh-medium`, `brute`.
    pub fn label(&self) -> String {
        match self.kind {
            BackendKind::Embree => format!("embree-{}", self.embree.label()),
            BackendKind::ObvhsBvh2 | BackendKind::ObvhsCwbvh => {
                format!("{}-{}", self.kind, self.obvhs_preset)
            }
            BackendKind::Brute => self.kind.to_string(),
        }
    }

    /// Every configuration: Embree at each quality without and with robust, obvhs BVH2 and
    /// CWBVH at each preset, brute force.
    pub fn every() -> Vec<Backend> {
        let mut v: Vec<Backend> = EmbreeOptions::every()
            .into_iter()
            .map(Self::embree)
            .collect();
        for wide in [false, true] {
            v.extend(ObvhsPreset::ALL.map(|p| Self::obvhs(wide, p)));
        }
        v.push(Self::BRUTE);
        v
    }
}

impl std::fmt::Display for Backend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.label())
    }
}

impl std::str::FromStr for Backend {
    type Err = UnknownName;

    /// Parses a [`label`](Backend::label).
    fn from_str(s: &str) -> Result<Self, UnknownName> {
        Self::every()
            .into_iter()
            .find(|b| b.label() == s)
            .ok_or_else(|| UnknownName {
                what: "backend configuration",
                given: s.to_string(),
                accepted: Self::every().iter().map(Backend::label).collect(),
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_label_parses_back_to_its_backend() {
        for b in Backend::every() {
            assert_eq!(b.label().parse::<Backend>(), Ok(b));
        }
        let e = "embree-ultra".parse::<Backend>().unwrap_err();
        assert!(e.to_string().contains("embree-high-robust"), "{e}");
    }

    #[test]
    fn effective_resets_only_the_options_a_backend_does_not_read() {
        let mut b = Backend::embree(EmbreeOptions {
            quality: EmbreeQuality::High,
            robust: true,
        });
        b.obvhs_preset = ObvhsPreset::Slow;
        assert_eq!(b.effective().obvhs_preset, ObvhsPreset::Medium);
        assert_eq!(b.effective().embree, b.embree);
        assert_eq!(b.label(), "embree-high-robust");
        b.kind = BackendKind::ObvhsCwbvh;
        assert_eq!(b.label(), "obvhs-cwbvh-slow");
        assert_eq!(b.effective(), Backend::obvhs(true, ObvhsPreset::Slow));
        b.kind = BackendKind::Brute;
        assert_eq!(b.effective(), Backend::BRUTE);
        assert_eq!(Backend::default(), Backend::new(BackendKind::Embree));
    }
}
