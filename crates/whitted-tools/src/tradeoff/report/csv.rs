//! The sweep's raw numbers as CSV: one row per point, then the reference's own two rows.

use crate::tradeoff::metrics::ImageError;
use crate::tradeoff::sweep::SweepResult;
use std::fmt::Write as _;

/// The knob column of the reference's rows (not a knob of the sweep).
const REFERENCE: &str = "reference";

/// One CSV row.
struct Row<'a> {
    knob: &'a str,
    value: &'a str,
    seconds: f64,
    build_seconds: f64,
    rays: u64,
    error: &'a ImageError,
    runs: usize,
    /// `true`, `false`, or empty where the question does not apply.
    at_floor: &'a str,
}

impl Row<'_> {
    fn write(&self, s: &mut String) {
        let e = self.error;
        let _ = writeln!(
            s,
            "{},{},{:.6},{:.6},{},{:.6e},{:.6e},{:.6},{},{}",
            self.knob,
            self.value,
            self.seconds,
            self.build_seconds,
            self.rays,
            e.rmse,
            e.mean_relative,
            e.flip,
            self.runs,
            self.at_floor
        );
    }
}

/// The CSV of every point, then two rows for the reference itself (knob `reference`): its
/// noise floor (`noise-floor`: what an exact image would measure) and the error of an image
/// as noisy as it (`as-noisy-as-reference`), with the reference's render time and rays.
pub fn csv(r: &SweepResult) -> String {
    let mut s = String::from(
        "knob,value,median_seconds,build_seconds,rays,rmse,mean_relative_error,flip,runs,at_noise_floor\n",
    );
    for p in &r.points {
        Row {
            knob: p.knob.name(),
            value: &p.value,
            seconds: p.time(),
            build_seconds: p.build_time,
            rays: p.rays,
            error: &p.error,
            runs: p.times.len(),
            at_floor: if r.at_floor(p) { "true" } else { "false" },
        }
        .write(&mut s);
    }
    let noise = &r.reference.noise;
    for (value, error) in [
        ("noise-floor", &noise.exact),
        ("as-noisy-as-reference", &noise.as_noisy),
    ] {
        Row {
            knob: REFERENCE,
            value,
            seconds: r.reference.render_time.as_secs_f64(),
            build_seconds: 0.0,
            rays: r.reference.rays,
            error,
            runs: 1,
            at_floor: "",
        }
        .write(&mut s);
    }
    s
}
