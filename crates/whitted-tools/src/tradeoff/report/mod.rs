//! What a sweep writes: CSV ([`csv()`]), Pareto plots ([`pareto_plot`], SVG), error images
//! next to the reference ([`error_image`], PNG), a markdown section with tables, a
//! reading of the results and recommendations ([`budget_recommendations`],
//! [`class_reading`]), and for the HTML page ([`page()`]) every setting's image
//! ([`viewer`]).

mod chart;
mod csv;
mod image;
mod page;
mod readings;
mod recommend;
mod section;
pub mod viewer;

pub use self::chart::{pareto_figure, pareto_plot};
pub use self::csv::csv;
pub use self::image::error_image;
pub use self::page::{page, ScenePart};
pub use self::recommend::{budget_recommendations, class_reading, BUDGETS};
use super::sweep::SweepResult;
use super::TradeoffError;
use std::path::Path;

/// FLIP changes smaller than this fraction are not counted as a change: at the sweep's image
/// sizes, timing and sampling noise move FLIP by about that much between equal settings.
pub const MEASURABLE: f64 = 0.05;

/// Writes CSV, plots and images into `dir` and returns the markdown section for the scene
/// (image links relative to `link_prefix`).
pub fn write(
    r: &SweepResult,
    scene_name: &str,
    exposure: f32,
    dir: &Path,
    link_prefix: &str,
) -> Result<String, TradeoffError> {
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    let csv_path = dir.join("sweep.csv");
    std::fs::write(&csv_path, csv(r)).map_err(|e| io(&csv_path, e))?;
    pareto_plot(
        r,
        &format!("{scene_name}: FLIP against render time"),
        "mean FLIP error",
        &|e| e.flip,
        &dir.join("pareto-flip.svg"),
    )?;
    pareto_plot(
        r,
        &format!("{scene_name}: RMSE against render time"),
        "RMSE (linear radiance)",
        &|e| e.rmse,
        &dir.join("pareto-rmse.svg"),
    )?;
    for (p, film) in r.shown() {
        let label = p.label();
        error_image(
            r,
            &label,
            film,
            exposure,
            &dir.join(format!("{}.png", slug(&label))),
        )?;
    }
    Ok(section::markdown(r, scene_name, link_prefix))
}

/// File-name-safe form of a label.
pub fn slug(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// A fraction as a whole percentage: `5%`.
pub fn percent(f: f64) -> String {
    format!("{:.0}%", 100.0 * f)
}

fn io(path: &Path, e: impl std::fmt::Display) -> TradeoffError {
    TradeoffError::Io {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

/// `a`, `a and b`, `a, b and c`.
fn and_list(items: &[String]) -> String {
    match items {
        [] => String::new(),
        [one] => one.clone(),
        [init @ .., last] => format!("{} and {last}", init.join(", ")),
    }
}

/// `1×`, `2×`, `10×`.
fn times(f: f64) -> String {
    format!("{}×", chart::nice(f))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_lists_and_percentages() {
        assert_eq!(slug("spp×area=4×16"), "spp_area_4_16");
        assert_eq!(
            and_list(&["a".into(), "b".into(), "c".into()]),
            "a, b and c"
        );
        assert_eq!(percent(MEASURABLE), "5%");
        assert_eq!(times(10.0), "10×");
    }
}
