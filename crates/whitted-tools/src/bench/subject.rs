//! What the benchmark measures: [`Subject`], a backend configuration of the library
//! ([`Backend`]) or raw Embree as the wrapper's ceiling, with its label and the default sets
//! of subjects for the named scenes, the procedural series and the renders.

use whitted::accel::{Backend, BackendKind, EmbreeOptions, EmbreeQuality, ObvhsPreset};
use whitted::UnknownName;

/// One subject of the benchmark.
///
/// Its [`label`](Subject::label) names it in tables, CSV files, charts and on the command line:
/// the backend's own label (`embree-medium-robust`, `obvhs-cwbvh-fast`), or `raw-embree-` and
/// the Embree options (`raw-embree-medium`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Subject {
    /// A backend built through `accel::build` and queried through [`whitted::accel::Intersector`].
    /// Construct it with `From<Backend>` so that the options it does not read are at their
    /// defaults (equal subjects then have equal labels).
    Backend(Backend),
    /// Embree through raw `sys` calls (`whitted::embree::raw`): the ceiling for the wrapper.
    RawEmbree(EmbreeOptions),
}

impl From<Backend> for Subject {
    fn from(b: Backend) -> Self {
        Self::Backend(b.effective())
    }
}

/// Embree through the wrapper with `quality`, not robust.
fn embree(quality: EmbreeQuality) -> Subject {
    Backend::embree(EmbreeOptions {
        quality,
        robust: false,
    })
    .into()
}

/// obvhs's BVH2 or CWBVH with `preset`.
fn obvhs(wide: bool, preset: ObvhsPreset) -> Subject {
    Backend::obvhs(wide, preset).into()
}

impl Subject {
    /// Embree's default build (medium, not robust) through the wrapper.
    pub const EMBREE_MEDIUM: Subject = Subject::Backend(Backend::new(BackendKind::Embree));
    /// Embree's default build through raw calls.
    pub const RAW_EMBREE_MEDIUM: Subject =
        Subject::RawEmbree(Backend::new(BackendKind::Embree).embree);
    /// obvhs's BVH2 with the medium preset.
    pub const BVH2_MEDIUM: Subject = Subject::Backend(Backend::new(BackendKind::ObvhsBvh2));
    /// obvhs's CWBVH with the medium preset.
    pub const CWBVH_MEDIUM: Subject = Subject::Backend(Backend::new(BackendKind::ObvhsCwbvh));

    /// The label used in tables, CSV and on the command line, e.g. `embree-medium-robust`,
    /// `raw-embree-medium`, `obvhs-cwbvh-fast`.
    pub fn label(&self) -> String {
        match self {
            Self::Backend(b) => b.label(),
            Self::RawEmbree(o) => format!("raw-embree-{}", o.label()),
        }
    }

    /// Every subject the harness knows: Embree through the wrapper at every quality without
    /// and with robust, the same through raw calls, obvhs BVH2 and CWBVH at every preset.
    /// Brute force is not among them: it is the accuracy reference, and on the millions of
    /// triangles of the series it would not finish.
    pub fn every() -> Vec<Subject> {
        let options = EmbreeOptions::every();
        let mut v: Vec<Subject> = options.iter().map(|&o| Backend::embree(o).into()).collect();
        v.extend(options.into_iter().map(Self::RawEmbree));
        for wide in [false, true] {
            v.extend(ObvhsPreset::ALL.map(|p| obvhs(wide, p)));
        }
        v
    }

    /// What `whitted bench` measures on the named scenes by default: Embree at every quality
    /// with and without robust, raw Embree (medium, the default build) as the ceiling, and
    /// obvhs BVH2 and CWBVH at the fast, medium and slow presets.
    pub fn default_set() -> Vec<Subject> {
        let mut v: Vec<Subject> = EmbreeOptions::every()
            .into_iter()
            .map(|o| Backend::embree(o).into())
            .collect();
        v.push(Self::RAW_EMBREE_MEDIUM);
        for wide in [false, true] {
            v.extend(
                [ObvhsPreset::Fast, ObvhsPreset::Medium, ObvhsPreset::Slow].map(|p| obvhs(wide, p)),
            );
        }
        v
    }

    /// The default set for the procedural scaling series (fewer, to keep 4M-triangle builds
    /// affordable): Embree low / medium / high, raw Embree medium, obvhs BVH2 and CWBVH
    /// medium, CWBVH fast.
    pub fn series_set() -> Vec<Subject> {
        vec![
            embree(EmbreeQuality::Low),
            embree(EmbreeQuality::Medium),
            embree(EmbreeQuality::High),
            Self::RAW_EMBREE_MEDIUM,
            obvhs(false, ObvhsPreset::Medium),
            obvhs(true, ObvhsPreset::Fast),
            obvhs(true, ObvhsPreset::Medium),
        ]
    }

    /// The default set for the tessellation series: what the renderer can run, Embree at
    /// every quality with and without robust, obvhs BVH2 and CWBVH at the medium preset.
    pub fn tessellation_set() -> Vec<Subject> {
        let mut v: Vec<Subject> = EmbreeOptions::every()
            .into_iter()
            .map(|o| Backend::embree(o).into())
            .collect();
        v.extend([Self::BVH2_MEDIUM, Self::CWBVH_MEDIUM]);
        v
    }

    /// The default subjects that render each scene on all threads: Embree low, medium, high
    /// and medium-robust, obvhs BVH2 and CWBVH medium.
    pub fn render_set() -> Vec<Subject> {
        vec![
            embree(EmbreeQuality::Low),
            embree(EmbreeQuality::Medium),
            embree(EmbreeQuality::High),
            Backend::embree(EmbreeOptions {
                quality: EmbreeQuality::Medium,
                robust: true,
            })
            .into(),
            Self::BVH2_MEDIUM,
            Self::CWBVH_MEDIUM,
        ]
    }

    /// The default subjects that also render on one thread, for the renders' thread
    /// scaling: all of [`render_set`](Self::render_set).
    pub fn render_single_thread_set() -> Vec<Subject> {
        Self::render_set()
    }

    /// Whether this is raw Embree.
    pub fn is_raw(&self) -> bool {
        matches!(self, Self::RawEmbree(_))
    }

    /// Whether this is Embree, through the wrapper or raw.
    pub fn is_embree(&self) -> bool {
        match self {
            Self::Backend(b) => b.kind == BackendKind::Embree,
            Self::RawEmbree(_) => true,
        }
    }

    /// Whether single-ray calls are measured besides batches: Embree only, since the other
    /// backends' batch is a loop over single rays, so the two are the same code.
    pub fn has_single_mode(&self) -> bool {
        self.is_embree()
    }

    /// Whether packet calls (`intersect_packets` / `occluded_packets` over packets built
    /// beforehand) are measured besides batches: Embree through the wrapper only. The other
    /// backends' packet calls are a loop over single rays, like their batch; raw Embree's
    /// batch already reads packets built beforehand (`rtcIntersect16` / `rtcOccluded16`), so
    /// it is the counterpart of the wrapper's packets and is not measured twice.
    pub fn has_packet_mode(&self) -> bool {
        self.is_embree() && !self.is_raw()
    }

    /// For Embree through the wrapper, raw Embree with the same options: the pair whose
    /// throughput ratio is the wrapper's overhead.
    pub fn raw_counterpart(&self) -> Option<Subject> {
        match self {
            Self::Backend(b) if b.kind == BackendKind::Embree => Some(Self::RawEmbree(b.embree)),
            _ => None,
        }
    }
}

impl std::fmt::Display for Subject {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.label())
    }
}

impl std::str::FromStr for Subject {
    type Err = UnknownName;

    /// Parses a [`label`](Subject::label) of one of [`Subject::every`].
    fn from_str(s: &str) -> Result<Self, UnknownName> {
        let every = Self::every();
        every
            .iter()
            .copied()
            .find(|c| c.label() == s)
            .ok_or_else(|| UnknownName {
                what: "benchmark configuration",
                given: s.to_string(),
                accepted: every.iter().map(Subject::label).collect(),
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(v: &[Subject]) -> Vec<String> {
        v.iter().map(Subject::label).collect()
    }

    #[test]
    fn labels_round_trip_and_are_unique() {
        let all = Subject::every();
        for c in &all {
            assert_eq!(c.label().parse::<Subject>().unwrap(), *c);
        }
        let mut l = labels(&all);
        l.sort();
        l.dedup();
        assert_eq!(l.len(), all.len());
        let e = "embree-ultra".parse::<Subject>().unwrap_err().to_string();
        assert!(
            e.starts_with(
                "unknown benchmark configuration 'embree-ultra'; expected one of: embree-low, "
            ),
            "{e}"
        );
        assert!(e.ends_with(", obvhs-cwbvh-very-slow"), "{e}");
    }

    #[test]
    fn the_default_sets_are_the_documented_ones() {
        assert_eq!(
            labels(&Subject::default_set()).join(","),
            "embree-low,embree-medium,embree-high,embree-low-robust,embree-medium-robust,\
             embree-high-robust,raw-embree-medium,obvhs-bvh2-fast,obvhs-bvh2-medium,\
             obvhs-bvh2-slow,obvhs-cwbvh-fast,obvhs-cwbvh-medium,obvhs-cwbvh-slow"
        );
        assert_eq!(
            labels(&Subject::series_set()).join(","),
            "embree-low,embree-medium,embree-high,raw-embree-medium,obvhs-bvh2-medium,\
             obvhs-cwbvh-fast,obvhs-cwbvh-medium"
        );
        assert_eq!(
            labels(&Subject::render_set()).join(","),
            "embree-low,embree-medium,embree-high,embree-medium-robust,obvhs-bvh2-medium,\
             obvhs-cwbvh-medium"
        );
        assert_eq!(
            labels(&Subject::tessellation_set()).join(","),
            "embree-low,embree-medium,embree-high,embree-low-robust,embree-medium-robust,\
             embree-high-robust,obvhs-bvh2-medium,obvhs-cwbvh-medium"
        );
        assert_eq!(Subject::render_single_thread_set(), Subject::render_set());
    }

    #[test]
    fn constants_equal_the_parsed_labels() {
        for (c, l) in [
            (Subject::EMBREE_MEDIUM, "embree-medium"),
            (Subject::RAW_EMBREE_MEDIUM, "raw-embree-medium"),
            (Subject::BVH2_MEDIUM, "obvhs-bvh2-medium"),
            (Subject::CWBVH_MEDIUM, "obvhs-cwbvh-medium"),
        ] {
            assert_eq!(l.parse::<Subject>().unwrap(), c);
        }
        assert_eq!(
            Subject::EMBREE_MEDIUM.raw_counterpart(),
            Some(Subject::RAW_EMBREE_MEDIUM)
        );
        assert_eq!(Subject::CWBVH_MEDIUM.raw_counterpart(), None);
        assert!(!Subject::CWBVH_MEDIUM.has_single_mode());
        assert!(Subject::RAW_EMBREE_MEDIUM.has_single_mode());
        assert!(Subject::EMBREE_MEDIUM.has_packet_mode());
        assert!(!Subject::RAW_EMBREE_MEDIUM.has_packet_mode());
        assert!(!Subject::CWBVH_MEDIUM.has_packet_mode());
    }
}
