//! The recommendations: the setting to use at each time budget, and the generated paragraph
//! for the scene's class (what to spend time on first, which knobs do not matter, where the
//! noise floor is).

use super::{and_list, percent, times, MEASURABLE};
use crate::tradeoff::knob::Knob;
use crate::tradeoff::sweep::{Point, SweepResult};
use whitted::scene::AreaLightMode;

/// The time budgets of the recommendations, as multiples of the base setting's time.
pub const BUDGETS: &[f64] = &[1.0, 2.0, 10.0];

/// The recommended setting at each of [`BUDGETS`]: among the points no slower than the
/// budget, the lowest FLIP, with ties (FLIP within 5% of it, or both at the noise floor)
/// going to the fastest. A pick that does not cut FLIP by 5% below the previous one (the
/// base for the first budget) gives way to it, and nothing replaces a pick at the noise
/// floor: time that buys no measurable accuracy is not spent.
pub fn budget_recommendations(r: &SweepResult) -> Vec<(f64, &Point)> {
    let Some(base) = r.points.first() else {
        return Vec::new();
    };
    let mut out = Vec::new();
    let mut prev = base;
    for &factor in BUDGETS {
        let limit = base.time() * factor;
        let within: Vec<&Point> = r.points.iter().filter(|p| p.time() <= limit).collect();
        let best = within.iter().map(|p| p.error.flip).fold(f64::MAX, f64::min);
        let tie = if best <= r.reference.noise.as_noisy.flip {
            r.reference.noise.as_noisy.flip
        } else {
            best * (1.0 + MEASURABLE)
        };
        let pick = within
            .iter()
            .copied()
            .filter(|p| p.error.flip <= tie)
            .min_by(|a, b| a.time().total_cmp(&b.time()))
            .unwrap_or(prev);
        if !r.at_floor(prev) && pick.error.flip <= prev.error.flip * (1.0 - MEASURABLE) {
            prev = pick;
        }
        out.push((factor, prev));
    }
    out
}

/// One generated paragraph for the scene's class: what to spend time on first, which knobs
/// do not matter, what each time budget buys (when `with_budgets`: the scene's section lists
/// them just above) and where the noise floor is.
pub fn class_reading(r: &SweepResult, with_budgets: bool) -> String {
    let Some(base) = r.points.first() else {
        return String::new();
    };
    let mut parts = vec![best_step(r)];
    parts.extend(sensitivities(r, base));
    parts.extend(point_light_bias(r, base));
    if with_budgets {
        parts.extend(budgets(r));
    }
    parts.push(floor(r, base));
    let mut text = parts.join("; ");
    if let Some(c) = text.get(..1) {
        text = c.to_uppercase() + &text[1..];
    }
    text + "."
}

/// The sampling knob whose step up from the base's own value buys the most FLIP per second
/// (the marginal rate at the base), among the steps that cut FLIP measurably.
fn best_step(r: &SweepResult) -> String {
    let b = &r.base;
    let step_up = |knob: Knob, at: &dyn Fn(&Point) -> bool| -> Option<(&Point, &Point)> {
        let pts = r.points_of(knob);
        let i = pts.iter().position(|p| at(p))?;
        Some((pts[i], *pts.get(i + 1)?))
    };
    let mut steps = vec![("spp", step_up(Knob::Spp, &|p| p.settings.spp == b.spp))];
    if r.has_area_lights {
        steps.push((
            "area samples",
            step_up(Knob::Area, &|p| {
                p.settings.area_lights == b.area_lights
                    && p.settings.area_light_samples == b.area_light_samples
            }),
        ));
    }
    steps.push((
        "depth",
        step_up(Knob::Depth, &|p| p.settings.max_depth == b.max_depth),
    ));
    let rate =
        |(a, c): (&Point, &Point)| (a.error.flip - c.error.flip) / (c.time() - a.time()).max(1e-9);
    let best = steps
        .iter()
        .filter_map(|(name, st)| Some((*name, (*st)?)))
        .filter(|(_, (a, c))| c.error.flip <= a.error.flip * (1.0 - MEASURABLE))
        .max_by(|x, y| rate(x.1).total_cmp(&rate(y.1)));
    match best {
        Some((name, (a, c))) => format!(
            "from the scene's settings, more {name} buys the most accuracy per second ({} → {}: FLIP {:.4} → {:.4} for {:+.3}s)",
            a.value,
            c.value,
            a.error.flip,
            c.error.flip,
            c.time() - a.time()
        ),
        None => format!(
            "from the scene's settings, no single step up in spp, area samples or depth cuts FLIP by {}",
            percent(MEASURABLE)
        ),
    }
}

/// Which knobs matter: the depth that is enough (depth is a knob with a threshold), the
/// knobs whose whole range stays within a measurable change of the base's FLIP, and those
/// that do not.
fn sensitivities(r: &SweepResult, base: &Point) -> Vec<String> {
    let mut parts = Vec::new();
    let (mut free, mut matter) = (Vec::new(), Vec::new());
    // The smallest depth from which every deeper one is within 5% of the deepest swept.
    let depths = r.points_of(Knob::Depth);
    if let (Some(first), Some(deepest)) = (depths.first(), depths.last()) {
        let close =
            |p: &Point| (p.error.flip / deepest.error.flip.max(1e-12) - 1.0).abs() < MEASURABLE;
        match (0..depths.len()).find(|&i| depths[i..].iter().all(|p| close(p))) {
            Some(0) => free.push(Knob::Depth.to_string()),
            Some(i) => parts.push(format!(
                "depth {} is enough (FLIP {:.4} at depth {}, within {} of the deepest from {} on)",
                depths[i].value,
                first.error.flip,
                first.value,
                percent(MEASURABLE),
                depths[i].value
            )),
            None => matter.push(Knob::Depth.to_string()),
        }
    }
    let spread = |knob: Knob| -> Option<f64> {
        let pts = r.points_of(knob);
        (pts.len() > 1).then(|| {
            pts.iter()
                .map(|p| (p.error.flip / base.error.flip.max(1e-12) - 1.0).abs())
                .fold(0.0, f64::max)
        })
    };
    for knob in [Knob::Precision, Knob::Robust, Knob::Quality, Knob::Backend] {
        match spread(knob) {
            Some(d) if d < MEASURABLE => free.push(knob.to_string()),
            Some(d) => matter.push(format!("{knob} (up to {:.0}%)", 100.0 * d)),
            None => {}
        }
    }
    if !free.is_empty() {
        let one = free.len() == 1;
        parts.push(format!(
            "{} {} FLIP by under {} over {} range, so choose {} for speed",
            and_list(&free),
            if one { "changes" } else { "change" },
            percent(MEASURABLE),
            if one { "its" } else { "their" },
            if one { "it" } else { "them" },
        ));
    }
    if !matter.is_empty() {
        parts.push(format!("FLIP does depend on {}", and_list(&matter)));
    }
    parts
}

/// The bias of the point approximation of the emitters, where it was measured.
fn point_light_bias(r: &SweepResult, base: &Point) -> Option<String> {
    let p = r.point(Knob::Area, AreaLightMode::Point.name())?;
    Some(format!(
        "the point approximation of the emitters has {:.1}× the base's FLIP, a bias no sample count removes",
        p.error.flip / base.error.flip.max(1e-12)
    ))
}

/// What each time budget buys.
fn budgets(r: &SweepResult) -> Option<String> {
    let recs = budget_recommendations(r);
    if recs.is_empty() {
        return None;
    }
    let list: Vec<String> = recs
        .iter()
        .map(|(f, p)| {
            format!(
                "within {} the base time `{}` (FLIP {:.4})",
                times(*f),
                p.label(),
                p.error.flip
            )
        })
        .collect();
    Some(list.join(", "))
}

/// The fastest setting at the noise floor, or how far the most accurate is from it.
fn floor(r: &SweepResult, base: &Point) -> String {
    let floor = r.reference.noise.as_noisy.flip;
    let fastest_at_floor = r
        .points
        .iter()
        .filter(|p| r.at_floor(p))
        .min_by(|a, b| a.time().total_cmp(&b.time()));
    match fastest_at_floor {
        Some(p) => format!(
            "the fastest setting at the noise floor (FLIP ≤ {floor:.4}) is `{}`, {:.3}s ({:.1}× the base time)",
            p.label(),
            p.time(),
            p.time() / base.time().max(1e-9)
        ),
        None => {
            let best = r
                .points
                .iter()
                .min_by(|a, b| a.error.flip.total_cmp(&b.error.flip))
                .unwrap_or(base);
            format!(
                "no swept setting reaches the noise floor (FLIP {floor:.4}); the most accurate, `{}`, is {:.1}× it, so the reference still ranks every setting",
                best.label(),
                best.error.flip / floor.max(1e-12)
            )
        }
    }
}
