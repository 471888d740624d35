//! Placing point labels: greedily, each label tries boxes around its point (right, above,
//! left, below and the diagonals, then farther out on rings) and takes the first that stays
//! in the plot and overlaps no point and no label placed before it, preferring one that no
//! line crosses; a label moved off its first ring gets a leader line. Also the box geometry
//! (and the clipping of segments to a box) that the rest of the module lays out with.

use super::format::text_width;

/// An axis-aligned box in pixels, `y` down.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    /// Left.
    pub x0: f64,
    /// Top.
    pub y0: f64,
    /// Right.
    pub x1: f64,
    /// Bottom.
    pub y1: f64,
}

impl Rect {
    /// The box from `(x0, y0)` to `(x1, y1)`.
    pub const fn new(x0: f64, y0: f64, x1: f64, y1: f64) -> Rect {
        Rect { x0, y0, x1, y1 }
    }

    /// The box of a circle.
    pub fn around((x, y): (f64, f64), r: f64) -> Rect {
        Rect::new(x - r, y - r, x + r, y + r)
    }

    /// The box of a text whose baseline starts at `(x, y)`: from the ascender (0.8 of the
    /// size above) to the descender (0.25 below).
    pub fn of_text((x, y): (f64, f64), text: &str, size: f64) -> Rect {
        Rect::new(
            x,
            y - 0.8 * size,
            x + text_width(text, size),
            y + 0.25 * size,
        )
    }

    /// Whether the two boxes share any area (touching edges do not count).
    pub fn overlaps(&self, o: &Rect) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }

    /// Whether `self` lies wholly inside `o`.
    pub fn within(&self, o: &Rect) -> bool {
        self.x0 >= o.x0 && self.x1 <= o.x1 && self.y0 >= o.y0 && self.y1 <= o.y1
    }

    /// The box grown by `m` on every side.
    pub fn grown(&self, m: f64) -> Rect {
        Rect::new(self.x0 - m, self.y0 - m, self.x1 + m, self.y1 + m)
    }

    /// The part of the segment from `a` to `b` inside the box (Liang–Barsky), if any.
    pub fn clip(&self, a: (f64, f64), b: (f64, f64)) -> Option<((f64, f64), (f64, f64))> {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for (p, q) in [
            (-dx, a.0 - self.x0),
            (dx, self.x1 - a.0),
            (-dy, a.1 - self.y0),
            (dy, self.y1 - a.1),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    return None;
                }
            } else {
                let t = q / p;
                if p < 0.0 {
                    t0 = t0.max(t);
                } else {
                    t1 = t1.min(t);
                }
            }
        }
        (t0 <= t1).then_some((
            (a.0 + t0 * dx, a.1 + t0 * dy),
            (a.0 + t1 * dx, a.1 + t1 * dy),
        ))
    }
}

/// A label to place: its point (pixels), the point's radius, and its text.
pub struct Wanted<'a> {
    /// The point's centre.
    pub at: (f64, f64),
    /// The point's radius.
    pub radius: f64,
    /// The label.
    pub text: &'a str,
}

/// Where a label went: the start of its baseline, its box, and a leader line from the point
/// when it sits away from it.
#[derive(Clone, Debug, PartialEq)]
pub struct Placed {
    /// Baseline start.
    pub at: (f64, f64),
    /// The text's box.
    pub rect: Rect,
    /// From the point's rim to the label's box, when the label was moved off its point.
    pub leader: Option<((f64, f64), (f64, f64))>,
}

/// Gaps between a point and its label on each ring, pixels beyond the point's radius.
const RINGS: [f64; 5] = [3.0, 16.0, 32.0, 52.0, 76.0];

/// Directions, in order of preference: right, upper right, above, lower right, left, upper
/// left, below, lower left.
const DIRECTIONS: [(f64, f64); 8] = [
    (1.0, 0.0),
    (0.7, -0.7),
    (0.0, -1.0),
    (0.7, 0.7),
    (-1.0, 0.0),
    (-0.7, -0.7),
    (0.0, 1.0),
    (-0.7, 0.7),
];

/// The box of a `w` × `h` label on the side `(dx, dy)` of a point at distance `d`: its edge
/// (or corner, diagonally) that faces the point sits at that distance.
fn candidate((x, y): (f64, f64), (dx, dy): (f64, f64), d: f64, w: f64, h: f64) -> Rect {
    let cx = x + dx * d + dx.signum() * w / 2.0;
    let cy = y + dy * d + dy.signum() * h / 2.0;
    Rect::new(cx - w / 2.0, cy - h / 2.0, cx + w / 2.0, cy + h / 2.0)
}

/// The point of `r` nearest `p`.
fn nearest(r: &Rect, p: (f64, f64)) -> (f64, f64) {
    (p.0.clamp(r.x0, r.x1), p.1.clamp(r.y0, r.y1))
}

/// Places every label in turn (earlier ones win), at `size` pixels, inside `bounds`, clear
/// of `obstacles` (every point, other texts) and of each other, and where possible clear of
/// the `lines` (polylines drawn in the plot) and of the leader lines placed before.
pub fn place(
    wanted: &[Wanted],
    size: f64,
    bounds: &Rect,
    obstacles: &[Rect],
    lines: &[Vec<(f64, f64)>],
) -> Vec<Placed> {
    let mut taken: Vec<Rect> = obstacles.to_vec();
    // Leader lines drawn so far count as lines too.
    let mut lines: Vec<Vec<(f64, f64)>> = lines.to_vec();
    let mut out = Vec::new();
    for w in wanted {
        let (tw, th) = (text_width(w.text, size), 1.05 * size);
        let mut best: Option<(usize, usize, Rect, usize)> = None;
        for (ring, gap) in RINGS.iter().enumerate() {
            for (k, &dir) in DIRECTIONS.iter().enumerate() {
                let rect = candidate(w.at, dir, w.radius + gap, tw, th);
                let padded = rect.grown(1.0);
                // Hard: outside the plot or on a point or label; soft: crossed by a line.
                let hard = usize::from(!rect.within(bounds))
                    + taken.iter().filter(|t| t.overlaps(&padded)).count();
                let crossed = lines
                    .iter()
                    .flat_map(|l| l.windows(2))
                    .filter(|s| padded.clip(s[0], s[1]).is_some())
                    .count();
                let cost = (hard, crossed.min(1) * 100 + ring * 10 + k, rect, ring);
                if best.as_ref().is_none_or(|b| (cost.0, cost.1) < (b.0, b.1)) {
                    best = Some(cost);
                }
            }
        }
        let Some((_, _, rect, ring)) = best else {
            continue;
        };
        let at = (rect.x0, rect.y1 - 0.25 * size - 0.025 * size);
        let leader = (ring > 0).then(|| {
            let end = nearest(&rect, w.at);
            let (dx, dy) = (end.0 - w.at.0, end.1 - w.at.1);
            let len = dx.hypot(dy).max(1e-9);
            let start = (w.at.0 + dx / len * w.radius, w.at.1 + dy / len * w.radius);
            (start, end)
        });
        taken.push(rect);
        if let Some((a, b)) = leader {
            lines.push(vec![a, b]);
        }
        out.push(Placed { at, rect, leader });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_keeps_the_inside_part() {
        let r = Rect::new(0.0, 0.0, 10.0, 10.0);
        assert_eq!(
            r.clip((-5.0, 5.0), (15.0, 5.0)),
            Some(((0.0, 5.0), (10.0, 5.0)))
        );
        assert_eq!(r.clip((-5.0, -5.0), (-1.0, 20.0)), None);
        assert_eq!(
            r.clip((2.0, 2.0), (3.0, 3.0)),
            Some(((2.0, 2.0), (3.0, 3.0)))
        );
    }

    #[test]
    fn crowded_labels_overlap_neither_each_other_nor_the_points() {
        let bounds = Rect::new(0.0, 0.0, 600.0, 400.0);
        // A tight cluster of twelve points, as equal settings give.
        let pts: Vec<(f64, f64)> = (0..12)
            .map(|i| (300.0 + 4.0 * i as f64, 200.0 + 3.0 * (i % 3) as f64))
            .collect();
        let texts: Vec<String> = (0..12).map(|i| format!("precision=f{i}")).collect();
        let wanted: Vec<Wanted> = pts
            .iter()
            .zip(&texts)
            .map(|(&at, t)| Wanted {
                at,
                radius: 7.0,
                text: t,
            })
            .collect();
        let marks: Vec<Rect> = pts.iter().map(|&p| Rect::around(p, 7.0)).collect();
        let line = vec![vec![(0.0, 200.0), (600.0, 200.0)]];
        let placed = place(&wanted, 13.0, &bounds, &marks, &line);
        assert_eq!(placed.len(), 12);
        for (i, a) in placed.iter().enumerate() {
            assert!(a.rect.within(&bounds));
            for m in &marks {
                assert!(!a.rect.overlaps(m), "{i} on a point");
            }
            for b in &placed[i + 1..] {
                assert!(!a.rect.overlaps(&b.rect), "{a:?} on {b:?}");
            }
        }
        assert!(placed.iter().any(|p| p.leader.is_some()));
    }

    #[test]
    fn a_lone_label_sits_right_of_its_point() {
        let bounds = Rect::new(0.0, 0.0, 600.0, 400.0);
        let one = |at: (f64, f64)| {
            let w = Wanted {
                at,
                radius: 6.0,
                text: "spp=16",
            };
            place(&[w], 13.0, &bounds, &[Rect::around(at, 6.0)], &[]).remove(0)
        };
        let p = one((100.0, 100.0));
        assert_eq!(p.rect.x0, 109.0);
        assert!(p.leader.is_none());
        // Near the right edge it goes elsewhere, still inside.
        let p = one((590.0, 100.0));
        assert!(p.rect.within(&bounds) && p.rect.x1 < 590.0);
    }
}
