//! The reading of a sweep, generated from its numbers: one line per knob saying what its
//! steps buy, what the combinations and the two-valued knobs cost, and the bias of the
//! point-light approximation.

use super::{percent, MEASURABLE};
use crate::tradeoff::knob::Knob;
use crate::tradeoff::sweep::{Point, SweepResult};
use std::fmt::Write as _;
use whitted::accel::{BackendKind, EmbreeQuality};
use whitted::scene::{AreaLightMode, Precision, ShadingModel};

/// Every line of the reading for the sweep's knobs, each ending in a newline.
pub(super) fn knob_lines(r: &SweepResult) -> String {
    let mut md = String::new();
    for k in [Knob::Spp, Knob::Depth, Knob::Area] {
        if let Some(line) = knob_reading(r, k) {
            let _ = writeln!(md, "{line}");
        }
    }
    for k in Knob::ALL.into_iter().filter(|k| k.is_combination()) {
        if let Some(line) = combination_reading(r, k) {
            let _ = writeln!(md, "{line}");
        }
    }
    for (k, a, b) in [
        (
            Knob::Precision,
            Precision::F32.name(),
            Precision::F64.name(),
        ),
        (
            Knob::Model,
            ShadingModel::Phong.name(),
            ShadingModel::Blinn.name(),
        ),
        (Knob::Robust, "false", "true"),
        (
            Knob::Quality,
            EmbreeQuality::Low.name(),
            EmbreeQuality::High.name(),
        ),
        (
            Knob::Backend,
            BackendKind::Embree.name(),
            BackendKind::ObvhsCwbvh.name(),
        ),
    ] {
        if let Some(line) = pair_reading(r, k, a, b) {
            let _ = writeln!(md, "{line}");
        }
    }
    if let Some(line) = point_light_reading(r) {
        let _ = writeln!(md, "{line}");
    }
    md
}

/// Per knob: how the error changes with each step and what the step costs; where returns
/// vanish (no later step from above the noise floor cuts FLIP by 5%), and where the knob
/// reaches the noise floor.
fn knob_reading(r: &SweepResult, knob: Knob) -> Option<String> {
    let pts = r.points_of(knob);
    if pts.len() < 2 {
        return None;
    }
    let (first, last) = (pts.first()?, pts.last()?);
    let mut s = format!(
        "- **{knob}** {} → {}: FLIP {:.4} → {:.4}, time {:.3}s → {:.3}s.",
        first.value,
        last.value,
        first.error.flip,
        last.error.flip,
        first.time(),
        last.time()
    );
    let steps = Steps::of(r, &pts);
    if steps.best_rate.0 > 0.0 {
        let _ = write!(
            s,
            " Most FLIP per second: {} ({:.3} per s).",
            steps.best_rate.1, steps.best_rate.0
        );
    }
    match steps.vanished {
        Some(v) => {
            let _ = write!(
                s,
                " Returns vanish after {knob} = {v} (no later step cuts FLIP by {}).",
                percent(MEASURABLE)
            );
        }
        None => s.push_str(" Every step still pays."),
    }
    s.push_str(&floor_clause(r, knob, &pts)?);
    Some(s)
}

/// What the steps between a knob's consecutive points buy.
struct Steps {
    /// The most FLIP per second of any step, and the step (`a → b`).
    best_rate: (f64, String),
    /// The value after which no step pays, or `None` when the last step still does.
    vanished: Option<String>,
}

impl Steps {
    fn of(r: &SweepResult, pts: &[&Point]) -> Self {
        let mut best_rate = (0.0f64, String::new());
        // The last step that still cut FLIP by 5% from a point above the noise floor (a
        // step between two points at the floor is the reference's noise, not a return).
        let mut last_paying: Option<usize> = None;
        for (k, w) in pts.windows(2).enumerate() {
            let (a, b) = (w[0], w[1]);
            let de = a.error.flip - b.error.flip;
            let dt = b.time() - a.time();
            if dt > 0.0 && de / dt > best_rate.0 {
                best_rate = (de / dt, format!("{} → {}", a.value, b.value));
            }
            if b.error.flip <= a.error.flip * (1.0 - MEASURABLE) && !r.at_floor(a) {
                last_paying = Some(k + 1);
            }
        }
        let vanished = match last_paying {
            Some(k) if k + 1 < pts.len() => Some(pts[k].value.clone()),
            Some(_) => None,
            None => Some(pts[0].value.clone()),
        };
        Self {
            best_rate,
            vanished,
        }
    }
}

/// From which value on every point of the knob is at the noise floor, or, for a sampling
/// knob that never gets there, how far its best is from it. `None` only when the knob has
/// no points.
fn floor_clause(r: &SweepResult, knob: Knob, pts: &[&Point]) -> Option<String> {
    let from = (0..pts.len())
        .find(|&i| pts[i..].iter().all(|p| r.at_floor(p)))
        .map(|i| pts[i]);
    Some(match from {
        Some(p) => format!(
            " At the noise floor from {knob} = {} on: this reference cannot rank them.",
            p.value
        ),
        // Only sampling knobs approach the floor; for the others the distance says nothing.
        None if matches!(knob, Knob::Spp | Knob::Area) => {
            let best = pts
                .iter()
                .min_by(|a, b| a.error.flip.total_cmp(&b.error.flip))?;
            format!(
                " Its best, {knob} = {}, is still {:.1}× the noise floor.",
                best.value,
                best.error.flip / r.reference.noise.as_noisy.flip.max(1e-12)
            )
        }
        None => String::new(),
    })
}

/// Combinations vary two knobs, so steps between them mean nothing: names the one that
/// buys the most FLIP per second over the base, and the most accurate.
fn combination_reading(r: &SweepResult, knob: Knob) -> Option<String> {
    let pts = r.points_of(knob);
    let base = &r.points[0];
    let gain = |p: &Point| (base.error.flip - p.error.flip) / p.time().max(1e-6);
    let best_rate = pts
        .iter()
        .copied()
        .filter(|p| p.error.flip < base.error.flip)
        .max_by(|a, b| gain(a).total_cmp(&gain(b)))?;
    let best = pts
        .iter()
        .copied()
        .min_by(|a, b| a.error.flip.total_cmp(&b.error.flip))?;
    Some(format!(
        "- **{knob}**: below the base FLIP, `{}` buys the most per second ({:.3}s, FLIP {:.4}); the most accurate is `{}` ({:.3}s, FLIP {:.4}).",
        best_rate.label(),
        best_rate.time(),
        best_rate.error.flip,
        best.label(),
        best.time(),
        best.error.flip
    ))
}

/// What value `b` of a two-valued knob costs and changes against value `a`.
fn pair_reading(r: &SweepResult, knob: Knob, a: &str, b: &str) -> Option<String> {
    let pa = r.point(knob, a)?;
    let pb = r.point(knob, b)?;
    Some(format!(
        "- **{knob}**: {b} costs {:+.0}% time against {a} and changes FLIP from {:.4} to {:.4} (RMSE {:.3e} → {:.3e}).",
        100.0 * (pb.time() / pa.time().max(1e-9) - 1.0),
        pa.error.flip,
        pb.error.flip,
        pa.error.rmse,
        pb.error.rmse
    ))
}

/// The error of the point approximation of the area lights, where it was measured.
fn point_light_reading(r: &SweepResult) -> Option<String> {
    let p = r.point(Knob::Area, AreaLightMode::Point.name())?;
    Some(format!(
        "- **point-light approximation** of the area light: FLIP {:.4} in {:.3}s, the error that no number of pixel samples removes (it is bias, not noise).",
        p.error.flip,
        p.time()
    ))
}
