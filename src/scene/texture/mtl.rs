//! MTL texture statements (`map_Kd`, `map_Ks`, `map_Ke`, `map_d`): their options (`-s` and
//! `-o` scale and offset the texture coordinates, `-clamp on` clamps them; the other options
//! are warned about by name and ignored), the file relative to the MTL file, and the
//! material's maps filled from them.

use super::load::TextureCache;
use super::{AlphaCut, TextureRef, Wrap};
use crate::scene::excerpt::excerpt;
use crate::scene::Material;
use glam::Vec2;
use std::path::{Path, PathBuf};

/// The cut-off of an MTL `map_d` cut-out (MTL has none of its own: half way).
pub(crate) const MTL_ALPHA_CUTOFF: f32 = 0.5;

/// One texture statement of an MTL material.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct MapStatement {
    /// `map_Kd`, `map_Ks`, `map_Ke` or `map_d`.
    pub key: String,
    /// 1-based line in the MTL file.
    pub line: usize,
    /// The file as written.
    pub file: String,
    pub scale: Vec2,
    pub offset: Vec2,
    pub wrap: Wrap,
    /// Options that were ignored, by name.
    pub ignored: Vec<String>,
}

/// How many arguments each MTL texture option takes (`-o`, `-s`, `-t`: one to three numbers).
fn arguments(option: &str) -> Option<(usize, usize)> {
    Some(match option {
        "-blendu" | "-blendv" | "-bm" | "-boost" | "-cc" | "-clamp" | "-imfchan" | "-texres"
        | "-type" => (1, 1),
        "-mm" => (2, 2),
        "-o" | "-s" | "-t" => (1, 3),
        _ => return None,
    })
}

/// Parses the words after a texture key. `Err` says what is wrong (no file name, an option
/// without its arguments).
pub(crate) fn parse(key: &str, line: usize, words: &[&str]) -> Result<MapStatement, String> {
    let mut m = MapStatement {
        key: key.to_string(),
        line,
        file: String::new(),
        scale: Vec2::ONE,
        offset: Vec2::ZERO,
        wrap: Wrap::Repeat,
        ignored: Vec::new(),
    };
    let mut i = 0;
    while i < words.len() && words[i].starts_with('-') {
        let option = words[i];
        let Some((min, max)) = arguments(option) else {
            // Not an option MTL defines: the file name starts here (files may start with -).
            break;
        };
        let mut args = Vec::new();
        i += 1;
        while args.len() < max && i < words.len() {
            let numeric =
                min != max || option == "-mm" || option == "-boost" || option == "-texres";
            if numeric && words[i].parse::<f32>().is_err() {
                break;
            }
            args.push(words[i]);
            i += 1;
        }
        if args.len() < min {
            return Err(format!("the option {option} needs {min} argument(s)"));
        }
        let nums: Vec<f32> = args.iter().filter_map(|a| a.parse().ok()).collect();
        match option {
            "-s" | "-o" if nums.iter().any(|v| !v.is_finite()) => {
                return Err(format!(
                    "the option {option} has a value that is not finite"
                ));
            }
            "-s" => m.scale = Vec2::new(nums[0], *nums.get(1).unwrap_or(&1.0)),
            "-o" => m.offset = Vec2::new(nums[0], *nums.get(1).unwrap_or(&0.0)),
            "-clamp" => {
                m.wrap = if args[0] == "on" {
                    Wrap::ClampToEdge
                } else {
                    Wrap::Repeat
                }
            }
            _ => m.ignored.push(option.to_string()),
        }
    }
    if i >= words.len() {
        return Err("it names no file".into());
    }
    m.file = words[i..].join(" ");
    Ok(m)
}

/// Fills `material`'s maps from its statements: each file resolved against the MTL file's
/// folder (`mtl_dir`) and read through `read` (with the loader's size cap). A file that
/// cannot be used is a warning naming it and the material, and the material keeps its factor.
pub(crate) fn attach(
    material: &mut Material,
    maps: &[MapStatement],
    (mtl_label, mtl_dir): (&str, &Path),
    read: &dyn Fn(&Path) -> Result<Vec<u8>, String>,
    cache: &mut TextureCache,
    warnings: &mut Vec<String>,
) {
    for m in maps {
        let at = format!("{mtl_label}:{}", m.line);
        if !m.ignored.is_empty() {
            warnings.push(format!(
                "{at}: material '{}': {} option(s) {} ignored (only -s, -o and -clamp are read)",
                material.name,
                m.key,
                m.ignored.join(", ")
            ));
        }
        // MTL writers on Windows use backslashes.
        let path: PathBuf = mtl_dir.join(m.file.replace('\\', "/"));
        let source = path.display().to_string();
        let srgb = m.key != "map_d";
        let image = match cache.get(&source, srgb, || read(&path)) {
            Ok(t) => t,
            Err(why) => {
                warnings.push(format!(
                    "{at}: material '{}': the texture '{}' ({}) cannot be used: {why}; the material uses its factor instead",
                    material.name,
                    excerpt(&source),
                    m.key
                ));
                continue;
            }
        };
        let t = TextureRef {
            image,
            wrap: [m.wrap; 2],
            scale: m.scale,
            offset: m.offset,
        };
        let tex = &mut material.textures;
        match m.key.as_str() {
            "map_Kd" => tex.diffuse = Some(t),
            "map_Ks" => tex.specular = Some(t),
            "map_Ke" => tex.emission = Some(t),
            _ => {
                tex.alpha = Some(AlphaCut {
                    factor: 1.0,
                    texture: Some(t),
                    cutoff: MTL_ALPHA_CUTOFF,
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(s: &str) -> Result<MapStatement, String> {
        let w: Vec<&str> = s.split_whitespace().collect();
        parse("map_Kd", 3, &w)
    }

    #[test]
    fn options() {
        let m = p("-s 2 3 1 -o 0.5 -bm 0.3 -clamp on my tex.png").unwrap();
        assert_eq!(m.scale, Vec2::new(2.0, 3.0));
        assert_eq!(m.offset, Vec2::new(0.5, 0.0));
        assert_eq!(m.wrap, Wrap::ClampToEdge);
        assert_eq!(m.ignored, vec!["-bm"]);
        assert_eq!(m.file, "my tex.png");
        assert_eq!(p("plain.jpg").unwrap().file, "plain.jpg");
        assert!(p("-s 2").unwrap_err().contains("no file"));
        assert!(p("-o").unwrap_err().contains("-o"));
        assert!(p("-s nan t.png").is_err());
    }
}
