//! The tradeoff page's image viewer of one scene: every setting's image and FLIP error map
//! and the reference, written as small JPEG files beside the scene's other files, and the
//! HTML block that shows them for the point a reader picks on the Pareto chart or in the
//! table, with its time, rays and errors.

use super::{io, slug};
use crate::html::{escape, script_json};
use crate::tradeoff::metrics::flip;
use crate::tradeoff::sweep::SweepResult;
use crate::tradeoff::TradeoffError;
use std::path::Path;
use whitted::film::Film;

/// The folder, under a scene's folder, of the viewer's images.
pub const IMAGES: &str = "points";

/// JPEG quality of the viewer's images: at the sweep's sizes no artefact of it is visible
/// next to the differences the viewer is for, at a fifth of a PNG's size. The metrics are
/// measured on the exact images, not on these.
const QUALITY: u8 = 90;

/// The image file of point `k` (and of its error map, with `flip`), under [`IMAGES`].
fn file_name(k: usize, label: &str, flip: bool) -> String {
    format!(
        "{k:02}-{}{}.jpg",
        slug(label),
        if flip { "-flip" } else { "" }
    )
}

/// Writes `rgb` (8-bit sRGB, `w`×`h`) as a JPEG, whole or not at all.
fn jpeg(rgb: Vec<u8>, w: u32, h: u32, path: &Path) -> Result<(), TradeoffError> {
    let img = image::RgbImage::from_raw(w, h, rgb)
        .ok_or_else(|| io(path, "image buffer of the wrong size"))?;
    let mut bytes = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, QUALITY)
        .encode_image(&img)
        .map_err(|e| io(path, e))?;
    whitted::film::write_file_atomically(path, &bytes).map_err(|e| io(path, e))
}

/// Writes the reference and every point's image and FLIP map into `dir`/[`IMAGES`]
/// (replacing what an earlier sweep left there).
pub fn write_images(r: &SweepResult, exposure: f32, dir: &Path) -> Result<(), TradeoffError> {
    let folder = dir.join(IMAGES);
    if folder.exists() {
        std::fs::remove_dir_all(&folder).map_err(|e| io(&folder, e))?;
    }
    std::fs::create_dir_all(&folder).map_err(|e| io(&folder, e))?;
    let reference: &Film = &r.reference.film;
    let (w, h) = (reference.width, reference.height);
    jpeg(
        reference.to_srgb8(exposure),
        w,
        h,
        &folder.join("reference.jpg"),
    )?;
    for (k, (p, film)) in r.points.iter().zip(&r.images).enumerate() {
        let label = p.label();
        jpeg(
            film.to_srgb8(exposure),
            w,
            h,
            &folder.join(file_name(k, &label, false)),
        )?;
        let (_, map) = flip(film, reference, exposure);
        jpeg(map, w, h, &folder.join(file_name(k, &label, true)))?;
    }
    Ok(())
}

/// A JSON string literal.
fn json_str(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// A JSON number (`null` when not finite, which JSON cannot write).
fn json_num(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        "null".into()
    }
}

/// The viewer of scene `name`, its images linked under `link` (the scene's folder as the
/// page sees it): the data of every point, the info line, the three panels and the slider.
/// It goes right after the scene's Pareto chart, inside the scene's `section.study`.
pub fn block(r: &SweepResult, name: &str, link: &str) -> String {
    let img = |f: &str| format!("{link}/{IMAGES}/{f}");
    let points: Vec<String> = r
        .points
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let label = p.label();
            format!(
                "{{\"key\":{},\"time\":{},\"rays\":{},\"flip\":{},\"rmse\":{},\"rel\":{},\"floor\":{},\"image\":{},\"flip_image\":{}}}",
                json_str(&label),
                json_num(p.time()),
                p.rays,
                json_num(p.error.flip),
                json_num(p.error.rmse),
                json_num(p.error.mean_relative),
                r.at_floor(p),
                json_str(&img(&file_name(k, &label, false))),
                json_str(&img(&file_name(k, &label, true))),
            )
        })
        .collect();
    let data = format!(
        "{{\"scene\":{},\"points\":[{}]}}",
        json_str(name),
        points.join(",")
    );
    let (w, h) = (r.reference.film.width, r.reference.film.height);
    // Shown at twice the sweep's size when that still fits three across, so that noise and
    // edges can be seen without zooming.
    let scale = if w * 6 + 64 <= 1300 { 2 } else { 1 };
    let (dw, dh) = (w * scale, h * scale);
    let reference = escape(&img("reference.jpg"));
    format!(
        "<div class=\"viewer\">\n\
         <div class=\"info\"></div>\n\
         <div class=\"modes\"><button type=\"button\" data-mode=\"side\" class=\"on\">side by side</button>\
         <button type=\"button\" data-mode=\"slider\">slider over the reference</button>\
         <span class=\"note\"> pick a point on the chart or a row of the table below; hover to preview</span></div>\n\
         <div class=\"panels\">\n\
         <figure><img class=\"test\" width=\"{dw}\" height=\"{dh}\" alt=\"setting\"><figcaption>the setting</figcaption></figure>\n\
         <figure><img class=\"reference\" src=\"{reference}\" width=\"{dw}\" height=\"{dh}\" alt=\"reference\"><figcaption>the reference</figcaption></figure>\n\
         <figure><img class=\"flip\" width=\"{dw}\" height=\"{dh}\" alt=\"FLIP error map\"><figcaption>FLIP error map (black: none, yellow: most)</figcaption></figure>\n\
         </div>\n\
         <div class=\"slider\" hidden><div class=\"stage\" style=\"width:{dw}px;height:{dh}px\">\
         <img src=\"{reference}\" width=\"{dw}\" height=\"{dh}\" alt=\"reference\">\
         <div class=\"over\" style=\"width:50%\"><img class=\"test\" width=\"{dw}\" height=\"{dh}\" alt=\"setting\"></div></div>\
         <input type=\"range\" min=\"0\" max=\"100\" value=\"50\" style=\"width:{dw}px\" aria-label=\"setting (left) against the reference (right)\">\
         <div class=\"note\">left of the line: the setting; right: the reference</div></div>\n\
         <script type=\"application/json\" class=\"viewer-data\">{}</script>\n\
         </div>\n",
        script_json(&data)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_literals() {
        assert_eq!(json_str("a\"b\\c\n"), "\"a\\\"b\\\\c\\u000a\"");
        assert_eq!(json_num(f64::NAN), "null");
        assert_eq!(json_num(0.5), "0.5");
        assert_eq!(
            file_name(3, "spp×area=4×16", true),
            "03-spp_area_4_16-flip.jpg"
        );
    }
}
