//! Garbage, truncated and mutated scene files, OBJ and MTL text: the loader returns `Ok` or a
//! `SceneError`, and never panics. Deterministic (SplitMix64), so a failure reproduces.

mod scene_support;

use scene_support::{fixture, HEAD};
use std::path::Path;
use whitted::mesh::procedural::SplitMix64;
use whitted::scene;

/// Loads and, on success, validates again (a loaded scene must always be valid).
fn must_not_panic(toml: &str, dir: &Path) {
    if let Ok(l) = scene::load_str(toml, dir, "fuzz.toml") {
        l.scene
            .validate()
            .unwrap_or_else(|e| panic!("loaded but invalid: {e}\n{toml}"));
    }
}

fn pick<'a>(rng: &mut SplitMix64, items: &[&'a str]) -> &'a str {
    items[(rng.next_u64() % items.len() as u64) as usize]
}

#[test]
fn truncated_scene_files() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let text = std::fs::read_to_string(dir.join("example.toml")).unwrap();
    let cuts: Vec<usize> = (0..text.len())
        .filter(|i| text.is_char_boundary(*i))
        .collect();
    for &i in cuts.iter().step_by(5) {
        must_not_panic(&text[..i], &dir);
    }
}

#[test]
fn mutated_scene_files() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let text = std::fs::read_to_string(dir.join("example.toml")).unwrap();
    let tokens = [
        "nan",
        "inf",
        "-inf",
        "-1",
        "0",
        "1e40",
        "\"x\"",
        "[",
        "]",
        "{",
        "}",
        "=",
        ",",
        "\n",
        "[[lights]]",
        "[camera]",
        "true",
        "[]",
        "[1, 2]",
        "\"../nope.obj\"",
        "#",
        "'",
        "\"\"",
        "18446744073709551615",
        "-9223372036854775808",
        "1e-45",
        "[materials.x]",
    ];
    let mut rng = SplitMix64(1);
    let lines: Vec<String> = text.lines().map(str::to_string).collect();
    for _ in 0..400 {
        let mut out = lines.clone();
        for _ in 0..1 + rng.next_u64() % 3 {
            let l = (rng.next_u64() % out.len() as u64) as usize;
            let line = out[l].as_str();
            let new = match rng.next_u64() % 3 {
                0 => pick(&mut rng, &tokens).to_string(),
                1 => match line.split_once('=') {
                    Some((k, _)) => format!("{k}= {}", pick(&mut rng, &tokens)),
                    None => line.to_string(),
                },
                _ => format!("{line} {}", pick(&mut rng, &tokens)),
            };
            out[l] = new;
        }
        must_not_panic(&out.join("\n"), &dir);
    }
}

#[test]
fn random_text_as_a_scene_file() {
    let mut rng = SplitMix64(2);
    let alphabet = b"[]{}=\"',.#\n \t0123456789abcnfie-+_:";
    for _ in 0..300 {
        let len = rng.next_u64() % 200;
        let s: String = (0..len)
            .map(|_| alphabet[(rng.next_u64() % alphabet.len() as u64) as usize] as char)
            .collect();
        must_not_panic(&s, Path::new("."));
    }
}

const OBJ_TOKENS: [&str; 30] = [
    "v",
    "vt",
    "vn",
    "f",
    "l",
    "o",
    "g",
    "usemtl",
    "mtllib",
    "s",
    "0",
    "1",
    "-1",
    "2",
    "-2",
    "3",
    "99",
    "-99",
    "-999999999999999",
    "99999999999999999999",
    "nan",
    "1e39",
    "-inf",
    "1/1",
    "1//1",
    "1/2/3",
    "-1/-1/-1",
    "/",
    "//",
    "1/2/3/4",
];

fn mutate_lines(rng: &mut SplitMix64, text: &str, tokens: &[&str]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for _ in 0..1 + rng.next_u64() % 4 {
        let l = (rng.next_u64() % lines.len() as u64) as usize;
        let mut words: Vec<String> = lines[l].split_whitespace().map(str::to_string).collect();
        match rng.next_u64() % 4 {
            0 if !words.is_empty() => {
                let w = (rng.next_u64() % words.len() as u64) as usize;
                words[w] = pick(rng, tokens).to_string();
            }
            1 if !words.is_empty() => {
                words.pop();
            }
            2 => words.push(pick(rng, tokens).to_string()),
            _ => {
                let n = 1 + rng.next_u64() % 5;
                words = (0..n).map(|_| pick(rng, tokens).to_string()).collect();
            }
        }
        lines[l] = words.join(" ");
    }
    lines.join("\n")
}

#[test]
fn mutated_obj_and_mtl_files() {
    let box_obj = include_str!("../scenes/builtin/box.obj");
    let box_mtl = include_str!("../scenes/builtin/box.mtl");
    let normals = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvn 0 0 1\nf 1/1/1 2/2/1 3/1/1\n";
    let mtl_tokens = [
        "newmtl", "Ka", "Kd", "Ks", "Ke", "Ns", "Ni", "d", "Tr", "Tf", "illum", "map_Kd",
        "spectral", "xyz", "0.5", "-1", "nan", "inf", "20", "300", "1", "0", "x",
    ];
    let dir = fixture("fuzz", &[]);
    let toml = format!("{HEAD}\n[[meshes]]\nfile = \"m.obj\"\n");
    let mut rng = SplitMix64(3);
    for round in 0..600 {
        let (obj, mtl) = match round % 3 {
            0 => (
                mutate_lines(&mut rng, box_obj, &OBJ_TOKENS),
                box_mtl.to_string(),
            ),
            1 => (
                box_obj.to_string(),
                mutate_lines(&mut rng, box_mtl, &mtl_tokens),
            ),
            _ => (mutate_lines(&mut rng, normals, &OBJ_TOKENS), String::new()),
        };
        std::fs::write(dir.join("m.obj"), &obj).unwrap();
        std::fs::write(dir.join("box.mtl"), &mtl).unwrap();
        must_not_panic(&toml, &dir);
    }
}

#[test]
fn known_hostile_inputs() {
    let objs = [
        "",
        "f",
        "f 1 2 3",
        "v 0 0 0\nf 1 1 1",
        "v 1 2 3 0\nf 1 1 1",
        "v 1 2\n",
        "v 1 2 3 4 5\n",
        "vt\nvn\n",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/-9223372036854775807 2/1 3/1\n",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//-9223372036854775808 2//1 3//1\n",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1/1/1 2 3\n",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nusemtl\n",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl \nf 1 2 3\n",
        "mtllib\nmtllib \nmtllib ../../../../etc/passwd\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n",
        "o\ng\ns off\nv 3e38 3e38 3e38\nv -3e38 -3e38 -3e38\nv 3e38 -3e38 0\nf 1 2 3\n",
        "v 1e-45 0 0\nv 0 1e-45 0\nv 0 0 0\nf 1 2 3\n",
        "\u{feff}v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
        "v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 3\r\n",
    ];
    let mtls = [
        "",
        "Kd 1 1 1\n",
        "newmtl\n",
        "newmtl a\nKd\n",
        "newmtl a\nKd 1\n",
        "newmtl a\nKd 1 1\n",
        "newmtl a\nKa spectral x.rfl\n",
        "newmtl a\nNs\n",
        "newmtl a\nillum 300\n",
        "newmtl a\nillum 11\nd 2\n",
        "newmtl a\nTr x\nTf 1 1\n",
        "newmtl a\nd 0.5\nNi 0\n",
        "newmtl a\nmap_Kd\nbump\n",
    ];
    let toml = format!("{HEAD}\n[[meshes]]\nfile = \"m.obj\"\n");
    for obj in objs {
        for mtl in mtls {
            let dir = fixture("hostile", &[("m.obj", obj), ("m.mtl", mtl)]);
            must_not_panic(&toml, &dir);
        }
    }
}
