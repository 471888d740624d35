//! The study's HTML page: the document's opening (method, summary, recommendations) and
//! then each scene's section, its FLIP Pareto chart inline and followed by the scene's image
//! viewer (see [`super::viewer`]) and its RMSE chart, each scene in a `section.study` the
//! page's script drives (a point of either chart picks the setting).

use crate::html::{self, markdown::Converted};
use std::path::Path;

/// What the page shows of one scene.
#[derive(Clone, Debug)]
pub struct ScenePart {
    /// The scene's name (its folder's name).
    pub name: String,
    /// Its markdown section, links relative to the document's folder.
    pub markdown: String,
    /// Its viewer block ([`super::viewer::block`]), links relative to the page's folder.
    pub viewer: String,
}

/// The file name of the chart the viewer follows.
const CHART: &str = "pareto-flip.svg";
/// The scene's other chart, shown below the viewer.
const RMSE_CHART: &str = "pareto-rmse.svg";

/// The page: `head` (markdown of the document's opening) then every scene; markdown links
/// are relative to `doc_dir`, the page is for `page_dir`.
pub fn page(
    title: &str,
    head: &str,
    scenes: &[ScenePart],
    doc_dir: &Path,
    page_dir: &Path,
) -> String {
    let mut body = html::convert(head, doc_dir, page_dir, &|_, _| None, &[]);
    for s in scenes {
        let extra = |alt: &str, file: &Path| {
            if file.file_name()? != CHART {
                return None;
            }
            let chart = html::inline_svg(file, alt).unwrap_or_else(|| {
                format!(
                    "<p class=\"note\">(chart {} not found)</p>",
                    html::escape(&file.display().to_string())
                )
            });
            // The RMSE chart (a link in the markdown) below the viewer: its points pick too.
            let rmse = html::inline_svg(&file.with_file_name(RMSE_CHART), "Pareto: RMSE")
                .unwrap_or_default();
            Some(format!("{chart}\n{}{rmse}", s.viewer))
        };
        let Converted { html, headings } =
            html::convert(&s.markdown, doc_dir, page_dir, &extra, &body.headings);
        body.html.push_str(&format!(
            "<section class=\"study\" id=\"study-{}\">\n{html}</section>\n",
            html::escape(&s.name)
        ));
        body.headings.extend(headings);
    }
    html::page(title, &body)
}
