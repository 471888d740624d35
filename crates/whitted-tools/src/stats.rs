//! Summary statistics of repeated measurements.

/// The median of `v` (the mean of the two middle values for an even count); NaN when empty.
pub fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    match s.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => s[n / 2],
        n => 0.5 * (s[n / 2 - 1] + s[n / 2]),
    }
}

/// The middle value of `v`, the upper of the two middle ones for an even count: unlike
/// [`median`], always one of the measurements. `None` when empty.
pub fn upper_median(v: &[f64]) -> Option<f64> {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s.get(s.len() / 2).copied()
}

/// The first and third quartiles of `v` (linear interpolation between order statistics);
/// `None` when empty.
pub fn quartiles(v: &[f64]) -> Option<(f64, f64)> {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    if s.is_empty() {
        return None;
    }
    let at = |q: f64| {
        let x = q * (s.len() - 1) as f64;
        let (i, t) = (x.floor() as usize, x - x.floor());
        s[i] + (s[(i + 1).min(s.len() - 1)] - s[i]) * t
    };
    Some((at(0.25), at(0.75)))
}

/// A least-squares straight line `y = intercept + slope · x`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineFit {
    /// Change of `y` per unit of `x`.
    pub slope: f64,
    /// `y` at `x = 0`.
    pub intercept: f64,
    /// The share of `y`'s variance the line explains (1 for a perfect fit; 1 when `y` does
    /// not vary at all).
    pub r2: f64,
    /// How many points.
    pub points: usize,
}

impl LineFit {
    /// The line's `y` at `x`.
    pub fn at(&self, x: f64) -> f64 {
        self.intercept + self.slope * x
    }
}

/// The least-squares line through `(x, y)` points; `None` for fewer than two points with
/// distinct `x`, or non-finite values.
pub fn fit_line(points: &[(f64, f64)]) -> Option<LineFit> {
    if points.len() < 2 || points.iter().any(|(x, y)| !x.is_finite() || !y.is_finite()) {
        return None;
    }
    let n = points.len() as f64;
    let mx = points.iter().map(|p| p.0).sum::<f64>() / n;
    let my = points.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let syy: f64 = points.iter().map(|p| (p.1 - my).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let residual: f64 = points
        .iter()
        .map(|p| (p.1 - (intercept + slope * p.0)).powi(2))
        .sum();
    let r2 = if syy > 0.0 { 1.0 - residual / syy } else { 1.0 };
    Some(LineFit {
        slope,
        intercept,
        r2,
        points: points.len(),
    })
}

/// The fit of `cost = a + b · log2(n)` to `(n, cost)` points: `slope` is the cost added per
/// doubling of `n`. `None` as for [`fit_line`] or when some `n` is not positive.
pub fn fit_log2(points: &[(f64, f64)]) -> Option<LineFit> {
    if points.iter().any(|p| p.0 <= 0.0) {
        return None;
    }
    fit_line(
        &points
            .iter()
            .map(|&(n, y)| (n.log2(), y))
            .collect::<Vec<_>>(),
    )
}

/// The fit of `y = c · n^k` to `(n, y)` points (a line in log-log): `slope` is the exponent
/// `k`. `None` as for [`fit_line`] or when some value is not positive.
pub fn fit_power(points: &[(f64, f64)]) -> Option<LineFit> {
    if points.iter().any(|p| p.0 <= 0.0 || p.1 <= 0.0) {
        return None;
    }
    fit_line(
        &points
            .iter()
            .map(|&(n, y)| (n.ln(), y.ln()))
            .collect::<Vec<_>>(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median(&[]).is_nan());
        assert_eq!(upper_median(&[4.0, 1.0, 2.0, 3.0]), Some(3.0));
        assert_eq!(upper_median(&[3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(upper_median(&[]), None);
    }

    #[test]
    fn quartiles_interpolate() {
        assert_eq!(quartiles(&[1.0, 2.0, 3.0, 4.0, 5.0]), Some((2.0, 4.0)));
        assert_eq!(quartiles(&[2.0]), Some((2.0, 2.0)));
        assert_eq!(quartiles(&[4.0, 1.0, 3.0, 2.0]), Some((1.75, 3.25)));
        assert_eq!(quartiles(&[]), None);
    }

    #[test]
    fn fits_recover_known_slopes() {
        // cost = 20 + 3.5 · log2(n), n from 1e3 to 1.6e7 by fours: exact.
        let pts: Vec<(f64, f64)> = (0..8)
            .map(|k| {
                let n = 1e3 * 4f64.powi(k);
                (n, 20.0 + 3.5 * n.log2())
            })
            .collect();
        let f = fit_log2(&pts).unwrap();
        assert!((f.slope - 3.5).abs() < 1e-9 && (f.intercept - 20.0).abs() < 1e-7);
        assert!((f.r2 - 1.0).abs() < 1e-12 && f.points == 8);
        assert!((f.at(1024f64.log2()) - 55.0).abs() < 1e-9);
        // With alternating ±1 noise the slope stays within a few percent.
        let noisy: Vec<(f64, f64)> = pts
            .iter()
            .enumerate()
            .map(|(i, &(n, y))| (n, y + if i % 2 == 0 { 1.0 } else { -1.0 }))
            .collect();
        let g = fit_log2(&noisy).unwrap();
        assert!(
            (g.slope - 3.5).abs() < 0.2 && g.r2 > 0.95 && g.r2 < 1.0,
            "{g:?}"
        );
        // A power law: y = 0.002 · n^1.1.
        let p: Vec<(f64, f64)> = pts.iter().map(|&(n, _)| (n, 0.002 * n.powf(1.1))).collect();
        let k = fit_power(&p).unwrap();
        assert!((k.slope - 1.1).abs() < 1e-9, "{k:?}");
        assert!((k.intercept.exp() - 0.002).abs() < 1e-9);
        // Too few points, repeated x or bad values give no fit.
        assert!(fit_line(&[(1.0, 2.0)]).is_none());
        assert!(fit_line(&[(1.0, 2.0), (1.0, 3.0)]).is_none());
        assert!(fit_log2(&[(0.0, 1.0), (2.0, 2.0)]).is_none());
        assert!(fit_power(&[(1.0, -1.0), (2.0, 2.0)]).is_none());
        assert!(fit_line(&[(1.0, f64::NAN), (2.0, 2.0)]).is_none());
    }
}
