//! Where an axis puts its ticks: 1, 2 and 5 in every decade of a log axis (decades alone
//! when the range spans many), "nice" steps of 1, 2 or 5 × 10^k on a linear one.

/// An axis' ticks: the labelled values and the minor ones (grid lines only), ascending.
#[derive(Clone, Debug, PartialEq)]
pub struct Ticks {
    /// Labelled ticks with a grid line.
    pub major: Vec<f64>,
    /// Unlabelled grid lines.
    pub minor: Vec<f64>,
}

/// Above this many decades a log axis labels decades only: 1, 2, 5 in each would crowd.
pub const MAX_DECADES: f64 = 6.0;

/// At most this many labelled decades on a log axis; wider ranges label every second or
/// third decade.
const MAX_DECADE_LABELS: f64 = 10.0;

/// `m × 10^k`, dividing for negative `k`: `2 / 1000` is the double nearest 0.002, while
/// `2 × 10^-3` computed by powers is not always.
pub fn scaled(m: f64, k: i32) -> f64 {
    if k >= 0 {
        m * 10f64.powi(k)
    } else {
        m / 10f64.powi(-k)
    }
}

/// Whether `v` lies in `[lo, hi]`, allowing for the rounding of the ends.
fn inside(v: f64, lo: f64, hi: f64) -> bool {
    let slack = 1e-9 * (hi - lo).abs().max(hi.abs());
    v >= lo - slack && v <= hi + slack
}

/// Ticks of a log axis over `[lo, hi]` (both above zero, `lo < hi`).
pub fn log(lo: f64, hi: f64) -> Ticks {
    if !(lo > 0.0 && hi > lo && hi.is_finite()) {
        return linear(lo, hi);
    }
    let decades = (hi / lo).log10();
    let k0 = lo.log10().floor() as i32;
    let k1 = hi.log10().ceil() as i32;
    let all = |mantissas: &[f64]| -> Vec<(f64, i32, f64)> {
        (k0..=k1)
            .flat_map(|k| mantissas.iter().map(move |&m| (m, k, scaled(m, k))))
            .filter(|&(_, _, v)| inside(v, lo, hi))
            .collect()
    };
    let nine: Vec<f64> = (1..=9).map(f64::from).collect();
    if decades > MAX_DECADES {
        let every = (decades / MAX_DECADE_LABELS).ceil().max(1.0) as i32;
        let (major, minor): (Vec<_>, Vec<_>) = all(&[1.0])
            .into_iter()
            .partition(|&(_, k, _)| k.rem_euclid(every) == 0);
        return Ticks {
            major: major.into_iter().map(|t| t.2).collect(),
            minor: minor.into_iter().map(|t| t.2).collect(),
        };
    }
    let (major, minor): (Vec<_>, Vec<_>) = all(&nine)
        .into_iter()
        .partition(|&(m, _, _)| [1.0, 2.0, 5.0].contains(&m));
    let values = |v: Vec<(f64, i32, f64)>| v.into_iter().map(|t| t.2).collect::<Vec<_>>();
    if major.len() >= 3 {
        return Ticks {
            major: values(major),
            minor: values(minor),
        };
    }
    // Less than about a decade: label every whole mantissa, or failing that, linear steps.
    let every = values(all(&nine));
    if every.len() >= 3 {
        Ticks {
            major: every,
            minor: Vec::new(),
        }
    } else {
        linear(lo, hi)
    }
}

/// Ticks of a linear axis over `[lo, hi]` (`lo < hi`): the multiples of the step of 1, 2 or
/// 5 × 10^k that gives 5 to 10 of them (or the nearest to that).
pub fn linear(lo: f64, hi: f64) -> Ticks {
    if !(hi > lo && lo.is_finite() && hi.is_finite()) {
        // An empty or broken range: nothing to divide, a single tick at most.
        return Ticks {
            major: [lo].into_iter().filter(|v| v.is_finite()).collect(),
            minor: Vec::new(),
        };
    }
    let k = (hi - lo).log10().floor() as i32;
    let count = |m: f64, k: i32| {
        let step = scaled(m, k);
        ((hi / step + 1e-9).floor() - (lo / step - 1e-9).ceil() + 1.0).max(0.0) as usize
    };
    let steps: Vec<(f64, i32)> = (k - 2..=k + 1)
        .flat_map(|k| [1.0, 2.0, 5.0].map(|m| (m, k)))
        .collect();
    let (m, k) = steps
        .iter()
        .copied()
        .find(|&(m, k)| (5..=10).contains(&count(m, k)))
        .or_else(|| steps.iter().copied().find(|&(m, k)| count(m, k) <= 10))
        .unwrap_or((1.0, k));
    let step = scaled(m, k);
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    Ticks {
        major: (first..=last).map(|i| scaled(i as f64 * m, k)).collect(),
        minor: Vec::new(),
    }
}

/// Every other of `values`, keeping the first: for labels that would touch.
pub fn every_other(values: &[f64]) -> Vec<f64> {
    values.iter().copied().step_by(2).collect()
}

/// The decades among `values` (1, 10, 100...), when there are two or more.
pub fn decades(values: &[f64]) -> Option<Vec<f64>> {
    let d: Vec<f64> = values
        .iter()
        .copied()
        .filter(|v| {
            let m = v / scaled(1.0, v.log10().floor() as i32);
            (m - 1.0).abs() < 1e-9
        })
        .collect();
    (d.len() >= 2 && d.len() < values.len()).then_some(d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_ticks_are_one_two_five_per_decade() {
        let t = log(0.003, 0.4);
        assert_eq!(t.major, [0.005, 0.01, 0.02, 0.05, 0.1, 0.2]);
        assert_eq!(
            t.minor,
            [
                0.003, 0.004, 0.006, 0.007, 0.008, 0.009, 0.03, 0.04, 0.06, 0.07, 0.08, 0.09, 0.3,
                0.4
            ]
        );
        assert_eq!(log(700.0, 2.3e7).major.first(), Some(&1000.0));
        assert_eq!(log(700.0, 2.3e7).major.last(), Some(&2e7));
        assert_eq!(log(700.0, 2.3e7).major.len(), 14);
    }

    #[test]
    fn many_decades_are_thinned_to_decades() {
        // 8 decades: decades only.
        let t = log(1e-4, 1e4);
        assert_eq!(t.major, [1e-4, 1e-3, 0.01, 0.1, 1.0, 10.0, 100.0, 1e3, 1e4]);
        assert!(t.minor.is_empty());
        // 20 decades: every second decade labelled, the others grid lines.
        let t = log(1e-10, 1e10);
        assert_eq!(t.major.len(), 11);
        assert_eq!(t.minor.len(), 10);
        assert!(t.major.contains(&1.0) && t.minor.contains(&10.0));
    }

    #[test]
    fn narrow_log_ranges_still_have_labels() {
        // 1e3 to 2e3 has only two of 1, 2, 5: every whole mantissa instead.
        let t = log(714.0, 2800.0);
        assert_eq!(t.major, [800.0, 900.0, 1000.0, 2000.0]);
        // Inside one mantissa step: linear steps.
        let t = log(0.0111, 0.0119);
        assert!(t.major.len() >= 5, "{t:?}");
    }

    #[test]
    fn linear_ticks_are_nice_steps() {
        assert_eq!(linear(0.0, 1.1).major, [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]);
        assert_eq!(
            linear(0.0, 330.0).major,
            [0.0, 50.0, 100.0, 150.0, 200.0, 250.0, 300.0]
        );
        assert_eq!(
            linear(0.0, 9.5).major,
            [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]
        );
        assert_eq!(
            linear(0.0, 0.03).major,
            [0.0, 0.005, 0.01, 0.015, 0.02, 0.025, 0.03]
        );
        for (lo, hi) in [
            (0.0, 1.0),
            (3.0, 1234.0),
            (-5.0, 5.0),
            (0.0, 0.0007),
            (1e5, 3e5),
        ] {
            let n = linear(lo, hi).major.len();
            assert!((5..=10).contains(&n), "{lo}..{hi}: {n}");
        }
    }

    #[test]
    fn empty_or_broken_ranges_do_not_panic() {
        assert_eq!(linear(3.0, 3.0).major, [3.0]);
        assert!(linear(f64::NAN, 1.0).major.is_empty());
        assert_eq!(log(0.0, 10.0).major.len(), 6, "linear steps 0, 2, ... 10");
        assert_eq!(log(5.0, 5.0).major, [5.0]);
    }

    #[test]
    fn thinning() {
        assert_eq!(every_other(&[1.0, 2.0, 3.0]), [1.0, 3.0]);
        assert_eq!(
            decades(&[0.005, 0.01, 0.02, 0.05, 0.1, 0.2]),
            Some(vec![0.01, 0.1])
        );
        assert_eq!(decades(&[1.0, 10.0]), None);
    }
}
