//! MTL files: a pre-pass that keeps tobj's MTL parser away from inputs that would make it
//! panic (a colour with fewer than three numbers) and remembers the line of every key, and
//! the mapping from MTL's Ka/Kd/Ks/Ns/Ni/d/Tr/Tf/illum/Ke to our Phong [`Material`].
//!
//! The mapping (documented with its reasons in `docs/scene-format.md`):
//!
//! | MTL | Phong |
//! |---|---|
//! | `Kd` | `k_d = max(Kd)`, `O_d = Kd / max(Kd)` (so `k_d·O_d = Kd`) |
//! | `Ka` | `k_a` = least-squares fit of `k_a·O_d` to `Ka`; `Ka > 1` is emission, not a reflectance |
//! | `Ks`, `Ns` | `k_s = max(Ks)`, `O_s = Ks / max(Ks)`, `n = Ns`; `Ns < 1` means no highlight (`k_s = 0`) |
//! | `illum` 3–7 | mirror `k_r = min(max(Ks), 1)` ("reflection: ray trace on") |
//! | `illum` 4, 6, 7, 9 or `d < 1` | `k_t = 1 − d` (or `max(Tf)`, or `1 − k_r`), `η = Ni` |
//! | `illum` 0 / 1 | no ambient and no specular / no specular |
//! | `Ke` | emission |
//!
//! The texture statements (`map_Kd`, `map_Ks`, `map_Ke`, `map_d`) are kept in the index for
//! [`super::texture::mtl`]; the other maps are noted as not read.

use super::error::Location;
use super::excerpt::excerpt;
use super::texture::mtl::{self as maps, MapStatement};
use super::validate::{fmt_vec3, NON_NEGATIVE, RGB_NON_NEGATIVE, UNIT};
use super::Material;
use glam::Vec3;
use std::collections::HashMap;

/// Where each MTL key was written, for messages.
#[derive(Clone, Debug, Default)]
pub(crate) struct MtlIndex {
    /// `(material, key)` → 1-based line.
    keys: HashMap<(String, String), usize>,
    /// material → line of its `newmtl`.
    newmtl: HashMap<String, usize>,
    /// material → its texture statements that are read (`map_Kd`, `map_Ks`, `map_Ke`,
    /// `map_d`), in file order.
    pub(crate) maps: HashMap<String, Vec<MapStatement>>,
    /// material → warnings about its other texture statements.
    map_notes: HashMap<String, Vec<String>>,
}

impl MtlIndex {
    /// Notes that `key` of `material` is written on line `line`.
    fn record(&mut self, material: &str, key: &str, line: usize) {
        self.keys
            .insert((material.to_string(), key.to_string()), line);
    }

    /// The line of `key` in `material`, else of the material's `newmtl`.
    fn line_of(&self, material: &str, key: &str) -> Option<usize> {
        self.keys
            .get(&(material.to_string(), key.to_string()))
            .or_else(|| self.newmtl.get(material))
            .copied()
    }
}

/// An MTL text that tobj can parse without panicking, and where its keys are.
pub(crate) struct CheckedMtl {
    pub text: String,
    pub index: MtlIndex,
}

const COLOUR_KEYS: [&str; 4] = ["Ka", "Kd", "Ks", "Ke"];

/// Checks an MTL file line by line. Returns the text to hand to tobj (single-number colours
/// `Ka r` expanded to `Ka r r r` as the MTL specification defines them; texture statements
/// blanked, since tobj does not read them: they are kept in the index) or a message naming the first line tobj could not
/// parse and what it would accept.
pub(crate) fn check(label: &str, text: &str) -> Result<CheckedMtl, String> {
    let mut out = String::with_capacity(text.len() + 64);
    let mut index = MtlIndex::default();
    let mut current = String::new();
    for (i, line) in text.lines().enumerate() {
        match check_line(label, i + 1, line, &mut current, &mut index)? {
            Some(replacement) => out.push_str(&replacement),
            None => {
                out.push_str(line);
                out.push('\n');
            }
        }
    }
    Ok(CheckedMtl { text: out, index })
}

/// Checks line `n` of an MTL file and records where its key is (`current` is the material
/// being defined). Returns what tobj should read instead of the line, if anything.
fn check_line(
    label: &str,
    n: usize,
    line: &str,
    current: &mut String,
    index: &mut MtlIndex,
) -> Result<Option<String>, String> {
    let at = Location::line(label, n);
    let trimmed = line.trim();
    let mut words = trimmed.split_whitespace();
    let key = words.next().unwrap_or("");
    let rest: Vec<&str> = words.collect();
    let number = |w: &str| w.parse::<f32>().is_ok();
    match key {
        "newmtl" => {
            let name = trimmed["newmtl".len()..].trim();
            if name.is_empty() {
                return Err(format!(
                    "{at}: `newmtl` without a name; expected `newmtl NAME`"
                ));
            }
            *current = name.to_string();
            index.newmtl.insert(current.clone(), n);
        }
        k if COLOUR_KEYS.contains(&k) => {
            let expanded = check_colour(&at, k, trimmed, &rest)?;
            index.record(current, k, n);
            return Ok(expanded);
        }
        k @ ("Ns" | "Ni" | "d") => {
            if !rest.first().is_some_and(|w| number(w)) {
                return Err(format!(
                    "{at}: `{}` has no number; expected `{k} VALUE`",
                    excerpt(trimmed)
                ));
            }
            index.record(current, k, n);
        }
        "illum" => {
            if rest.first().is_none_or(|w| w.parse::<u8>().is_err()) {
                return Err(format!(
                    "{at}: `{}` is not an illumination model; expected `illum N` with N from 0 to 10",
                    excerpt(trimmed)
                ));
            }
            index.record(current, "illum", n);
        }
        k @ ("Tr" | "Tf") => index.record(current, k, n),
        k if k.starts_with("map_") || matches!(k, "bump" | "disp" | "decal" | "refl" | "norm") => {
            // Texture statements are read here; blanking the line keeps the line numbers and
            // spares tobj's checks of texture statements.
            let note = |why: String| format!("{at}: material '{}': {k} {why}", excerpt(current));
            if matches!(k, "map_Kd" | "map_Ks" | "map_Ke" | "map_d") {
                match maps::parse(k, n, &rest) {
                    Ok(m) => index.maps.entry(current.clone()).or_default().push(m),
                    Err(why) => index
                        .map_notes
                        .entry(current.clone())
                        .or_default()
                        .push(note(format!("ignored: {why}"))),
                }
            } else {
                index
                    .map_notes
                    .entry(current.clone())
                    .or_default()
                    .push(note(
                        "is not read (only map_Kd, map_Ks, map_Ke and map_d are)".into(),
                    ));
            }
            return Ok(Some("\n".into()));
        }
        _ => {}
    }
    Ok(None)
}

/// Checks a colour statement `k rest…` (`trimmed` is the whole line). Returns the
/// three-number form of a one-number colour, which tobj would refuse.
fn check_colour(
    at: &Location,
    k: &str,
    trimmed: &str,
    rest: &[&str],
) -> Result<Option<String>, String> {
    if rest
        .first()
        .is_some_and(|w| *w == "spectral" || *w == "xyz")
    {
        return Err(format!(
            "{at}: `{k} {}` (spectral or CIE XYZ colour) is not supported; expected `{k} r g b` or `{k} r`",
            excerpt(rest[0])
        ));
    }
    let ok = match rest.len() {
        1 | 3.. => rest.iter().take(3).all(|w| w.parse::<f32>().is_ok()),
        _ => false,
    };
    if !ok {
        return Err(format!(
            "{at}: `{}` is not a colour; expected `{k} r g b` (or `{k} r` for grey) with numbers",
            excerpt(trimmed)
        ));
    }
    Ok(match rest {
        [v] => Some(format!("{k} {v} {v} {v}\n")),
        _ => None,
    })
}

/// MTL illumination models whose reflection is "ray trace on": a mirror term.
const MIRROR_ILLUM: [u8; 5] = [3, 4, 5, 6, 7];
/// MTL illumination models with transparency (glass or refraction).
const GLASS_ILLUM: [u8; 4] = [4, 6, 7, 9];

fn vec(c: [f32; 3]) -> Vec3 {
    Vec3::from_array(c)
}

/// Parses a three-number (or one-number) value that tobj left as text (`Tf`).
fn parse_rgb_text(s: &str) -> Option<Vec3> {
    let v: Vec<f32> = s
        .split_whitespace()
        .map(|w| w.parse::<f32>())
        .collect::<Result<_, _>>()
        .ok()?;
    match v.as_slice() {
        [g] => Some(Vec3::splat(*g)),
        [r, g, b, ..] => Some(Vec3::new(*r, *g, *b)),
        _ => None,
    }
}

/// One MTL material's name and where its keys are written, for messages.
struct Source<'a> {
    name: &'a str,
    label: &'a str,
    index: &'a MtlIndex,
}

impl Source<'_> {
    /// Where `key` is written, or the file.
    fn at(&self, key: &str) -> Location {
        match self.index.line_of(self.name, key) {
            Some(n) => Location::line(self.label, n),
            None => Location::file(self.label),
        }
    }

    /// The warning for a value of `key` that is not accepted.
    fn bad(&self, key: &str, value: String, expected: &str) -> String {
        format!(
            "{}: material '{}': `{key}` = {} is not accepted; expected {expected}; using the default material instead",
            self.at(key),
            excerpt(self.name),
            excerpt(&value)
        )
    }
}

/// The values of one MTL material that the mapping reads, each checked.
struct MtlValues {
    ka: Vec3,
    kd: Vec3,
    ks: Vec3,
    ke: Vec3,
    ns: f32,
    tf: Option<Vec3>,
    /// 1 = opaque, from `d` or else `1 − Tr`.
    dissolve: f32,
    illum: u8,
}

/// Reads and checks the values the mapping uses, in key order: the first bad one is the
/// warning.
fn read_values(m: &tobj::Material, src: &Source<'_>) -> Result<MtlValues, String> {
    let colour = |key: &str, c: Option<[f32; 3]>, default: Vec3| -> Result<Vec3, String> {
        let v = c.map(vec).unwrap_or(default);
        if v.is_finite() && v.cmpge(Vec3::ZERO).all() {
            Ok(v)
        } else {
            Err(src.bad(key, fmt_vec3(v), RGB_NON_NEGATIVE))
        }
    };
    let ka = colour("Ka", m.ambient, Vec3::ZERO)?;
    let kd = colour("Kd", m.diffuse, Vec3::splat(0.8))?;
    let ks = colour("Ks", m.specular, Vec3::ZERO)?;
    let ke = colour("Ke", m.emissive, Vec3::ZERO)?;
    let ns = m.shininess.unwrap_or(0.0);
    if !(ns.is_finite() && ns >= 0.0) {
        return Err(src.bad("Ns", ns.to_string(), NON_NEGATIVE));
    }
    let tf = match m.unknown_param.get("Tf") {
        None => None,
        Some(s) => match parse_rgb_text(s) {
            Some(v) if v.is_finite() && v.cmpge(Vec3::ZERO).all() => Some(v),
            _ => return Err(src.bad("Tf", format!("\"{s}\""), RGB_NON_NEGATIVE)),
        },
    };
    // d (dissolve, 1 = opaque) wins over Tr (= 1 − d) when both are given.
    let dissolve = match (m.dissolve, m.unknown_param.get("Tr")) {
        (Some(d), _) => {
            if !(d.is_finite() && (0.0..=1.0).contains(&d)) {
                return Err(src.bad("d", d.to_string(), UNIT));
            }
            d
        }
        (None, Some(tr)) => match tr.trim().parse::<f32>() {
            Ok(t) if t.is_finite() && (0.0..=1.0).contains(&t) => 1.0 - t,
            _ => return Err(src.bad("Tr", format!("\"{tr}\""), UNIT)),
        },
        (None, None) => 1.0,
    };
    Ok(MtlValues {
        ka,
        kd,
        ks,
        ke,
        ns,
        tf,
        dissolve,
        illum: m.illumination_model.unwrap_or(2),
    })
}

/// Maps one tobj material to ours. `Ok` carries notes (for the warnings list) about values
/// that were interpreted rather than taken literally; `Err` is a warning naming the key, its
/// line and what is accepted, after which the caller uses the default material instead.
pub(crate) fn map_material(
    m: &tobj::Material,
    label: &str,
    index: &MtlIndex,
) -> Result<(Material, Vec<String>), String> {
    let src = Source {
        name: m.name.as_str(),
        label,
        index,
    };
    let v = read_values(m, &src)?;
    let mut notes = index.map_notes.get(&m.name).cloned().unwrap_or_default();
    let mut material = Material {
        // The name is shown (by `whitted info`, in messages), never matched after this.
        name: excerpt(&m.name).into_owned(),
        ..Material::default()
    };
    diffuse_and_ambient(&mut material, &v, &src, &mut notes);
    specular_and_mirror(&mut material, &v);
    transmission(&mut material, &v, m.optical_density, &src, &mut notes);
    if v.illum > 10 {
        notes.push(format!(
            "{}: material '{}': illum {} is not an MTL illumination model (0 to 10); treated as 2",
            src.at("illum"),
            excerpt(src.name),
            v.illum
        ));
    }
    Ok((material, notes))
}

/// `k_d`, `O_d`, `k_a` and emission from `Kd`, `Ka` and `Ke`.
fn diffuse_and_ambient(
    material: &mut Material,
    v: &MtlValues,
    src: &Source<'_>,
    notes: &mut Vec<String>,
) {
    let name = excerpt(src.name);
    // Diffuse: k_d carries the strength, O_d the hue, so k_d·O_d = Kd exactly.
    let kd = v.kd.max_element();
    let ka_max = v.ka.max_element();
    material.kd = kd;
    material.diffuse_color = if kd > 0.0 {
        v.kd / kd
    } else if ka_max > 0.0 && ka_max <= 1.0 {
        v.ka / ka_max
    } else {
        Vec3::ONE
    };

    // Ambient: the best scalar k_a with k_a·O_d ≈ Ka. A Ka above 1 is no reflectance (the
    // Cornell box's light has `Ka 20`): it is the author's way of saying "this glows".
    if ka_max > 1.0 {
        material.ka = 0.0;
        if v.ke == Vec3::ZERO {
            material.emission = v.ka;
            notes.push(format!(
                "{}: material '{name}': Ka {} exceeds 1, which no reflectance can; taken as emission (Ke)",
                src.at("Ka"),
                fmt_vec3(v.ka)
            ));
        } else {
            notes.push(format!(
                "{}: material '{name}': Ka {} exceeds 1, which no reflectance can; ignored (k_a = 0), Ke gives the emission",
                src.at("Ka"),
                fmt_vec3(v.ka)
            ));
        }
    } else {
        let od = material.diffuse_color;
        material.ka = (v.ka.dot(od) / od.length_squared()).max(0.0);
    }
    if v.ke != Vec3::ZERO {
        material.emission = v.ke;
    }
}

/// `k_s`, `O_s`, `n` from `Ks` and `Ns`, what `illum` 0 and 1 switch off, and the mirror
/// term of the ray-traced `illum` models.
fn specular_and_mirror(material: &mut Material, v: &MtlValues) {
    // Exponents below 1 describe a lobe wider than the cosine (Blender writes Ns 0 for
    // roughness 1): no highlight.
    let ks = v.ks.max_element();
    material.shininess = v.ns;
    material.ks = if v.ns < 1.0 { 0.0 } else { ks };
    material.specular_color = if ks > 0.0 { v.ks / ks } else { Vec3::ONE };
    match v.illum {
        0 => {
            material.ka = 0.0;
            material.ks = 0.0;
        }
        1 => material.ks = 0.0,
        _ => {}
    }
    if MIRROR_ILLUM.contains(&v.illum) {
        material.kr = ks.min(1.0);
    }
}

/// `k_t` from `d` (or `Tr`), `Tf` and the glass `illum` models, and `η` from `Ni`. Runs after
/// [`specular_and_mirror`]: glass transmits what the mirror term leaves.
fn transmission(
    material: &mut Material,
    v: &MtlValues,
    ni: Option<f32>,
    src: &Source<'_>,
    notes: &mut Vec<String>,
) {
    let glass = GLASS_ILLUM.contains(&v.illum);
    if v.dissolve < 1.0 {
        // Dissolve blends the surface with what lies behind it: d of the local shading,
        // 1 − d of the transmitted light.
        material.kt = 1.0 - v.dissolve;
        material.ka *= v.dissolve;
        material.kd *= v.dissolve;
    } else if glass {
        material.kt = match v.tf {
            Some(tf) => tf.max_element().min(1.0),
            None => (1.0 - material.kr).max(0.0),
        };
    }
    if material.kt > 0.0 {
        match ni {
            Some(ni) if ni.is_finite() && ni > 0.0 => material.ior = ni,
            Some(ni) => notes.push(format!(
                "{}: material '{}' is transparent but Ni = {ni} is no index of refraction (expected a number > 0); using {}",
                src.at("Ni"),
                excerpt(src.name),
                material.ior
            )),
            None => {}
        }
    } else if let Some(ni) = ni.filter(|n| n.is_finite() && *n > 0.0) {
        material.ior = ni;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mtl(text: &str) -> Vec<(Material, Vec<String>)> {
        let checked = check("t.mtl", text).unwrap();
        let (mats, _) = tobj::load_mtl_buf(&mut checked.text.as_bytes()).unwrap();
        mats.iter()
            .map(|m| map_material(m, "t.mtl", &checked.index).unwrap())
            .collect()
    }

    #[test]
    fn diffuse_keeps_kd_exactly_and_ambient_fits_ka() {
        let m = &mtl("newmtl a\nKa 0.1 0.05 0\nKd 0.8 0.4 0\n")[0].0;
        assert!((m.kd * m.diffuse_color - Vec3::new(0.8, 0.4, 0.0)).length() < 1e-6);
        assert!((m.ka * m.diffuse_color - Vec3::new(0.1, 0.05, 0.0)).length() < 1e-6);
    }

    #[test]
    fn single_number_colours_expand_instead_of_panicking() {
        let m = &mtl("newmtl a\nKd 0.5\n")[0].0;
        assert_eq!(m.kd, 0.5);
        assert_eq!(m.diffuse_color, Vec3::ONE);
        let e = check("t.mtl", "newmtl a\nKd 0.5 0.5\n").err().unwrap();
        assert!(e.contains("t.mtl:2") && e.contains("Kd r g b"), "{e}");
    }

    #[test]
    fn large_ka_becomes_emission() {
        let (m, notes) = &mtl("newmtl light\nKa 20 20 20\nKd 1 1 1\n")[0];
        assert_eq!(m.emission, Vec3::splat(20.0));
        assert_eq!(m.ka, 0.0);
        assert!(notes[0].contains("t.mtl:2") && notes[0].contains("emission"));
    }

    #[test]
    fn glass_and_mirror_illum() {
        let ms = mtl("newmtl mirror\nKs 0.9 0.9 0.9\nNs 100\nillum 3\n\
             newmtl glass\nKs 0.1 0.1 0.1\nNi 1.33\nillum 7\n\
             newmtl dissolve\nKd 1 0 0\nd 0.25\nNi 1.4\n");
        assert_eq!(ms[0].0.kr, 0.9);
        assert_eq!(ms[0].0.kt, 0.0);
        assert!((ms[1].0.kr - 0.1).abs() < 1e-6 && (ms[1].0.kt - 0.9).abs() < 1e-6);
        assert_eq!(ms[1].0.ior, 1.33);
        assert_eq!(ms[2].0.kt, 0.75);
        assert_eq!(ms[2].0.kd, 0.25);
        assert_eq!(ms[2].0.ior, 1.4);
    }

    #[test]
    fn nan_values_name_key_and_line() {
        let checked = check("t.mtl", "newmtl a\nKd 0.5 0.5 0.5\nNs nan\n").unwrap();
        let (mats, _) = tobj::load_mtl_buf(&mut checked.text.as_bytes()).unwrap();
        let e = map_material(&mats[0], "t.mtl", &checked.index).unwrap_err();
        assert!(
            e.contains("t.mtl:3") && e.contains("`Ns`") && e.contains(">= 0"),
            "{e}"
        );
    }
}
