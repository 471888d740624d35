//! Case 11: scenes far from the origin, closed meshes around the camera, coincident surfaces.
//!
//! What goes wrong: f32 spacing grows with the coordinates (1e-3 at 1e4, 0.06 at 1e6), and
//! a spawned-ray offset that grows with them (256 ulps of the largest coordinate: 0.25 at
//! 1e4, 3 at 1e5) starts shadow rays below floors, above contact shadows and through thin
//! walls; a scene translated by 1e4 then loses contact shadows and gains wrong ones, and at
//! 1e5 its shadows and its glass are gone.
//!
//! What whitted does: the loader places meshes, camera and lights in f64 and moves the scene
//! next to the origin before rounding to f32 (`scene::recentring_shift`; `Scene::recentre`
//! for scenes built in code), and spawned rays start off the surface by the hit point's
//! error bound plus the intersection tests' (`shading::offset_distance`), which does not
//! grow with the distance from the origin beyond the point's own ulps.
//!
//! What the tests assert, on every backend: scene files translated by 1e2 … 1e6 render like
//! the same files at the origin (at most 0.1% of pixels differ by more than 1%, none wrongly
//! shadowed); the same scenes built in code far from the origin and *not* recentred (what
//! the offset bound alone achieves) keep every shadow up to 1e4 and are reported beyond;
//! a closed box around the camera with the light outside lets no light in at any
//! translation, recentred or not; and coplanar surfaces show the same one for any thread
//! count.

use crate::support::*;
use glam::{DVec3, Vec3};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use whitted::mesh::procedural::{cuboid, icosphere, TriMesh};
use whitted::render::{render, RenderOptions, RenderOutput};
use whitted::scene::{Attenuation, Material, Mesh, Scene};

use crate::common::{camera, material, point_light, scene};

/// The translation direction (the one the problem was first seen with).
const DIRECTION: DVec3 = DVec3::new(1.0, 0.5, -0.75);

/// The translations every case runs at.
const OFFSETS: [f64; 5] = [1.0, 1e2, 1e4, 1e5, 1e6];

/// One object of a test scene: its mesh at the origin, smooth (with vertex normals) or flat,
/// and its material.
struct Object {
    name: &'static str,
    mesh: TriMesh,
    smooth: bool,
    material: Material,
}

/// A test scene at the origin: objects, camera (position, look-at, fov) and lights
/// (position, intensity).
struct TestScene {
    name: &'static str,
    objects: Vec<Object>,
    eye: Vec3,
    target: Vec3,
    fov: f32,
    lights: Vec<(Vec3, f32)>,
    depth: u32,
}

fn floor() -> TriMesh {
    TriMesh {
        positions: vec![
            Vec3::new(-3.0, 0.0, -3.0),
            Vec3::new(-3.0, 0.0, 3.0),
            Vec3::new(3.0, 0.0, 3.0),
            Vec3::new(3.0, 0.0, -3.0),
        ],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
    }
}

/// The white floor of both scenes.
fn floor_object() -> Object {
    Object {
        name: "floor",
        mesh: floor(),
        smooth: false,
        material: diffuse("floor", 0.8, Vec3::ONE),
    }
}

fn diffuse(name: &str, kd: f32, colour: Vec3) -> Material {
    Material {
        kd,
        diffuse_color: colour,
        ..material(name)
    }
}

/// The smallest case: a flat sphere 0.01 above a floor, one light.
fn sphere_on_floor() -> TestScene {
    TestScene {
        name: "sphere on floor",
        objects: vec![
            floor_object(),
            Object {
                name: "sphere",
                mesh: icosphere(2).transformed(0.5, Vec3::new(0.0, 0.51, 0.0)),
                smooth: false,
                material: diffuse("sphere", 0.8, Vec3::new(0.9, 0.3, 0.2)),
            },
        ],
        eye: Vec3::new(0.0, 0.75, 4.0),
        target: Vec3::new(0.0, 0.375, 0.0),
        fov: 30.0,
        lights: vec![(Vec3::new(2.5, 1.0, 1.5), 3.0)],
        depth: 1,
    }
}

/// Every effect: a floor, a smooth low-poly sphere, a cube, a mirror and a glass sphere, two
/// lights, depth 5.
fn everything() -> TestScene {
    let mirror = Material {
        kr: 0.8,
        kd: 0.1,
        ..material("mirror")
    };
    let glass = Material {
        kt: 0.9,
        ks: 0.5,
        shininess: 64.0,
        ior: 1.5,
        ..material("glass")
    };
    let shiny = Material {
        ks: 0.5,
        shininess: 32.0,
        ..diffuse("red", 0.7, Vec3::new(0.9, 0.2, 0.2))
    };
    TestScene {
        name: "every effect",
        objects: vec![
            floor_object(),
            Object {
                name: "ball",
                mesh: icosphere(1).transformed(0.5, Vec3::new(-1.2, 0.51, 0.0)),
                smooth: true,
                material: shiny,
            },
            Object {
                name: "cube",
                mesh: cuboid(Vec3::new(0.4, 0.0, -0.9), Vec3::new(1.0, 0.6, -0.3)),
                smooth: false,
                material: diffuse("cube", 0.7, Vec3::new(0.2, 0.5, 0.9)),
            },
            Object {
                name: "mirror",
                mesh: TriMesh {
                    positions: vec![
                        Vec3::new(-2.0, 0.0, -2.5),
                        Vec3::new(2.0, 0.0, -2.5),
                        Vec3::new(2.0, 2.0, -2.5),
                        Vec3::new(-2.0, 2.0, -2.5),
                    ],
                    triangles: vec![[0, 1, 2], [0, 2, 3]],
                },
                smooth: false,
                material: mirror,
            },
            Object {
                name: "glass",
                mesh: icosphere(3).transformed(0.4, Vec3::new(0.3, 0.41, 0.9)),
                smooth: true,
                material: glass,
            },
        ],
        eye: Vec3::new(0.0, 1.6, 5.0),
        target: Vec3::new(0.0, 0.4, 0.0),
        fov: 45.0,
        lights: vec![
            (Vec3::new(2.5, 3.0, 1.5), 6.0),
            (Vec3::new(-2.0, 2.5, 2.0), 3.0),
        ],
        depth: 5,
    }
}

/// A fresh folder for one case's files.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "whitted-stability-{}-{}",
        std::process::id(),
        name.replace(' ', "-")
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// `v` as a TOML array, every digit of the f64 kept.
fn toml_v3(v: DVec3) -> String {
    format!("[{:?}, {:?}, {:?}]", v.x, v.y, v.z)
}

/// Writes the scene's OBJ files (at the origin) into `dir` once, and a scene file placing
/// everything translated by `offset`; returns the scene file's path.
fn write_scene(t: &TestScene, dir: &Path, offset: DVec3) -> PathBuf {
    let mut toml = String::new();
    let (eye, target) = (t.eye.as_dvec3() + offset, t.target.as_dvec3() + offset);
    writeln!(
        toml,
        "[camera]\nposition = {}\nlook_at = {}\nfov = {}\nwidth = 160\nheight = 120\n",
        toml_v3(eye),
        toml_v3(target),
        t.fov
    )
    .unwrap();
    writeln!(
        toml,
        "[render]\nspp = 1\nmax_depth = {}\neffects = {{ antialiasing = false }}\n",
        t.depth
    )
    .unwrap();
    for (p, i) in &t.lights {
        writeln!(
            toml,
            "[[lights]]\nposition = {}\nintensity = {i}\nattenuation = {{ quadratic = 1, clamp = false }}\n",
            toml_v3(p.as_dvec3() + offset)
        )
        .unwrap();
    }
    for o in &t.objects {
        let m = &o.material;
        writeln!(
            toml,
            "[materials.{}]\nka = 0\nkd = {}\nks = {}\nshininess = {}\ndiffuse_color = {}\nkr = {}\nkt = {}\nior = {}\n",
            o.name,
            m.kd,
            m.ks,
            m.shininess,
            toml_v3(m.diffuse_color.as_dvec3()),
            m.kr,
            m.kt,
            m.ior
        )
        .unwrap();
        let obj = dir.join(format!("{}.obj", o.name));
        if !obj.exists() {
            std::fs::write(&obj, obj_text(&o.mesh, o.smooth)).expect("write OBJ");
        }
        writeln!(
            toml,
            "[[meshes]]\nfile = \"{}.obj\"\nmaterial = \"{}\"\ntransform = {{ translate = {} }}\n",
            o.name,
            o.name,
            toml_v3(offset)
        )
        .unwrap();
    }
    let path = dir.join(format!("scene-{:e}.toml", offset.x));
    std::fs::write(&path, toml).expect("write scene");
    path
}

/// An OBJ file of `m`, with vertex normals from its centre when `smooth` (the spheres).
fn obj_text(m: &TriMesh, smooth: bool) -> String {
    let mut s = String::new();
    let centre = m.positions.iter().fold(Vec3::ZERO, |a, &p| a + p) / m.positions.len() as f32;
    for p in &m.positions {
        writeln!(s, "v {} {} {}", p.x, p.y, p.z).unwrap();
        if smooth {
            let n = (*p - centre).normalize();
            writeln!(s, "vn {} {} {}", n.x, n.y, n.z).unwrap();
        }
    }
    for t in &m.triangles {
        let [a, b, c] = t.map(|i| i + 1);
        if smooth {
            writeln!(s, "f {a}//{a} {b}//{b} {c}//{c}").unwrap();
        } else {
            writeln!(s, "f {a} {b} {c}").unwrap();
        }
    }
    s
}

/// The same scene built in code, every position translated by `offset` in f32 (the
/// world-space coordinates a scene far from the origin has when nothing recentres it).
fn in_code(t: &TestScene, offset: Vec3) -> Scene {
    let mut materials = Vec::new();
    let mut meshes = Vec::new();
    for (i, o) in t.objects.iter().enumerate() {
        materials.push(o.material.clone());
        let positions: Vec<Vec3> = o.mesh.positions.iter().map(|&p| p + offset).collect();
        let centre =
            o.mesh.positions.iter().fold(Vec3::ZERO, |a, &p| a + p) / o.mesh.positions.len() as f32;
        let normals = o.smooth.then(|| {
            o.mesh
                .positions
                .iter()
                .map(|&p| (p - centre).normalize())
                .collect()
        });
        meshes.push(Mesh {
            uvs: None,
            name: o.name.into(),
            positions,
            normals,
            triangles: o.mesh.triangles.clone(),
            material: i as u32,
        });
    }
    let lights = t
        .lights
        .iter()
        .map(|&(p, i)| point_light(p + offset, i, Attenuation::INVERSE_SQUARE))
        .collect();
    let cam = camera(t.eye + offset, t.target + offset, Vec3::Y, t.fov, 160, 120);
    let mut s = scene(cam, lights, materials, meshes);
    s.render.max_depth = t.depth;
    s
}

/// Every position of `after` is that of `before` less `shift`, rounded once: within half an
/// ulp of the exact f64 difference.
fn assert_rounded_once(before: &Scene, after: &Scene, shift: DVec3) {
    let check = |b: Vec3, a: Vec3| {
        let exact = b.as_dvec3() - shift;
        for k in 0..3 {
            let ulp = (a[k].abs().max(f32::MIN_POSITIVE) * f32::EPSILON) as f64;
            assert!(
                (a[k] as f64 - exact[k]).abs() <= ulp * 0.5,
                "{b} less {shift} gave {a}, exactly {exact}"
            );
        }
    };
    for (mb, ma) in before.meshes.iter().zip(&after.meshes) {
        for (&b, &a) in mb.positions.iter().zip(&ma.positions) {
            check(b, a);
        }
    }
    check(before.camera.position, after.camera.position);
    check(before.camera.look_at, after.camera.look_at);
    for (lb, la) in before.lights.iter().zip(&after.lights) {
        check(lb.position, la.position);
    }
}

/// Pixels of `got` that differ from `want` by more than 1% of the larger (ignoring pixels
/// darker than 1e-3 in both), and pixels lit in `want` (above 0.01) that lost more than half
/// their light: wrongly shadowed.
fn compare(want: &RenderOutput, got: &RenderOutput) -> (usize, usize) {
    let (mut differ, mut shadowed) = (0, 0);
    for (a, b) in want.film.rgb.iter().zip(&got.film.rgb) {
        let (a, b) = (a.max_element(), b.max_element());
        if a.max(b) > 1e-3 && (a - b).abs() > 0.01 * a.max(b) {
            differ += 1;
        }
        if a > 0.01 && b < 0.5 * a {
            shadowed += 1;
        }
    }
    (differ, shadowed)
}

/// Renders `s` on `b`, compares it with `want` and reports the counts under `case`:
/// `(differing, wrongly shadowed, pixels)`.
fn measure(
    case: &str,
    name: &str,
    b: &Backend,
    o: f64,
    want: &RenderOutput,
    s: &Scene,
    how: &str,
) -> (usize, usize, usize) {
    let got = render_on(s, b);
    let (differ, shadowed) = compare(want, &got);
    let n = got.film.rgb.len();
    let note = format!("{shadowed} wrongly shadowed{how}");
    report(case, name, b.label, o as f32, differ, n, &note);
    (differ, shadowed, n)
}

/// At most this share of pixels may differ by more than 1% from the origin render: the
/// pixels along silhouettes whose centre moves across an edge by the rounding of the
/// translated camera (the scene itself is recentred to within rounding).
const MAX_DIFFERING: f64 = 0.001;

#[test]
fn translated_scene_files_render_like_the_same_files_at_the_origin() {
    let mut failures = Vec::new();
    for t in [sphere_on_floor(), everything()] {
        let dir = temp_dir(t.name);
        let load = |o: f64| {
            let path = write_scene(&t, &dir, DIRECTION * o);
            let loaded = whitted::scene::load(&path).expect("scene loads");
            (loaded.scene, loaded.origin)
        };
        let (origin_scene, shift) = load(0.0);
        assert_eq!(
            shift,
            DVec3::ZERO,
            "{}: the origin scene is not moved",
            t.name
        );
        for b in backends() {
            let want = render_on(&origin_scene, &b);
            for o in OFFSETS {
                let (s, shift) = load(o);
                // At 1 the origin is inside the scene's box: nothing to move.
                assert_eq!(shift == DVec3::ZERO, o < 1e2, "{} at {o:e}", t.name);
                let (differ, shadowed, n) =
                    measure("11 translated files", t.name, &b, o, &want, &s, "");
                if differ as f64 > MAX_DIFFERING * n as f64 || shadowed > 0 {
                    failures.push(format!(
                        "{} on {} at {o:e}: {differ} of {n} pixels differ by more than 1%, {shadowed} wrongly shadowed",
                        t.name, b.label
                    ));
                }
            }
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Scenes built in code far from the origin, their f32 positions rounded there (a scene
/// that is itself huge is in this state: recentring cannot help it). Without recentring,
/// what the offset bound alone keeps: up to 1e4 (f32 spacing 1e-3; the sphere floats 0.01
/// above the floor) at most 0.1% of the pixels lose their light (measured 2 of 19,200 on
/// the sphere), where the earlier offset of 256 ulps of the largest coordinate made 424 of
/// them more than 10% darker (the same scene as a file, rendered before recentring). Then
/// `Scene::recentre`: it is rounded once per coordinate (asserted: within half an ulp of
/// the exact difference), so what still differs comes from the vertices rounded at the far
/// place (1e-3 at 1e4: 0.85% of the sphere's pixels differ by more than 1%). Beyond 1e4,
/// f32 rounds the vertices by a good part of the gap (0.008 at 1e5, 0.06 at 1e6): counts
/// are reported, not asserted.
#[test]
fn scenes_built_far_from_the_origin_keep_their_shadows_and_recentre_to_within_rounding() {
    let mut failures = Vec::new();
    for t in [sphere_on_floor(), everything()] {
        let want_scene = in_code(&t, Vec3::ZERO);
        for b in backends() {
            let want = render_on(&want_scene, &b);
            for o in OFFSETS {
                let offset = (DIRECTION * o).as_vec3();
                let mut s = in_code(&t, offset);
                let case = "11 translated in code";
                let (_, shadowed, n) = measure(case, t.name, &b, o, &want, &s, ", not recentred");
                if o <= 1e4 && shadowed as f64 > MAX_DIFFERING * n as f64 {
                    failures.push(format!(
                        "{} on {} at {o:e}, not recentred: {shadowed} wrongly shadowed",
                        t.name, b.label
                    ));
                }
                let before = s.clone();
                let shift = s.recentre();
                assert_eq!(shift == DVec3::ZERO, o < 1e2, "{} at {o:e}", t.name);
                assert_rounded_once(&before, &s, shift);
                let (differ, shadowed, n) = measure(case, t.name, &b, o, &want, &s, ", recentred");
                if o <= 1e4
                    && (differ as f64 > 0.02 * n as f64
                        || shadowed as f64 > MAX_DIFFERING * n as f64)
                {
                    failures.push(format!(
                        "{} on {} at {o:e}, recentred: {differ} of {n} differ by more than 1%, {shadowed} wrongly shadowed",
                        t.name, b.label
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A closed box around the camera, the lights outside it (one above the ceiling, one a unit
/// beside a wall), a cube inside: not one pixel receives light, at any translation when
/// recentred, and up to 1e4 when not. Beyond, not recentred, a hit point's own error along
/// the surface (4 ulps: 0.03 at 1e5) can put it across the wall at a corner, outside the
/// box: those pixels are reported.
#[test]
fn a_closed_box_around_the_camera_lets_no_light_in_at_any_translation() {
    let lit = diffuse("inside", 0.9, Vec3::ONE);
    let room = cuboid(Vec3::new(-2.0, 0.0, -2.0), Vec3::new(2.0, 2.5, 2.0));
    let block = cuboid(Vec3::new(-0.5, 0.0, -1.0), Vec3::new(0.3, 0.8, -0.2));
    let mut failures = Vec::new();
    for o in OFFSETS {
        let offset = (DIRECTION * o).as_vec3();
        let meshes = vec![
            scene_mesh("room", &room.clone().transformed(1.0, offset), 0),
            scene_mesh("block", &block.clone().transformed(1.0, offset), 0),
        ];
        let cam = camera(
            Vec3::new(1.5, 1.2, 1.5) + offset,
            Vec3::new(-0.5, 0.4, -0.5) + offset,
            Vec3::Y,
            80.0,
            64,
            48,
        );
        let lights = vec![
            point_light(
                Vec3::new(0.0, 4.0, 0.0) + offset,
                50.0,
                Attenuation::INVERSE_SQUARE,
            ),
            point_light(
                Vec3::new(3.0, 1.0, 0.0) + offset,
                50.0,
                Attenuation::INVERSE_SQUARE,
            ),
        ];
        let far = scene(cam, lights, vec![lit.clone()], meshes);
        let mut near = far.clone();
        let shift = near.recentre();
        assert_eq!(shift == DVec3::ZERO, o < 1e2, "at {o:e}");
        for (how, s) in [("not recentred", &far), ("recentred", &near)] {
            for b in backends() {
                let out = render_on(s, &b);
                let leaks = out
                    .film
                    .rgb
                    .iter()
                    .filter(|c| c.max_element() > 0.0)
                    .count();
                let n = out.film.rgb.len();
                report(
                    "11 closed box",
                    &format!("camera inside, {how}"),
                    b.label,
                    o as f32,
                    leaks,
                    n,
                    "lit pixels",
                );
                if leaks > 0 && (how == "recentred" || o <= 1e4) {
                    failures.push(format!(
                        "{} at {o:e}, {how}: {leaks} of {n} pixels lit through the box",
                        b.label
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Two coplanar quads, red and blue, over each other (z-fighting): which one each backend
/// shows is reported; that it is the same for 1 and 2 threads and on a rerun is asserted, at
/// the origin and translated by 1e4.
#[test]
fn coincident_surfaces_show_the_same_one_for_any_thread_count() {
    let red = diffuse("red", 1.0, Vec3::new(1.0, 0.0, 0.0));
    let blue = diffuse("blue", 1.0, Vec3::new(0.0, 0.0, 1.0));
    for o in [0.0, 1e4] {
        let offset = (DIRECTION * o).as_vec3();
        let quad = |name: &str, m: u32| {
            let mut q = crate::common::quad(name, offset, Vec3::X, Vec3::Z, m);
            // Not the same vertex order: the two surfaces' tests round differently.
            if m == 1 {
                q.triangles = vec![[1, 2, 3], [1, 3, 0]];
            }
            q
        };
        let cam = camera(
            Vec3::new(0.3, 2.0, 1.0) + offset,
            offset,
            Vec3::Y,
            50.0,
            64,
            48,
        );
        let light = point_light(
            Vec3::new(0.0, 3.0, 0.0) + offset,
            9.0,
            Attenuation::INVERSE_SQUARE,
        );
        let s = scene(
            cam,
            vec![light],
            vec![red.clone(), blue.clone()],
            vec![quad("red", 0), quad("blue", 1)],
        );
        for b in backends() {
            let accel = b.build(&s.geometries());
            let opts = |threads| RenderOptions {
                threads: Some(threads),
                ..RenderOptions::default()
            };
            let one = render(&s, accel.as_ref(), &opts(1)).expect("render");
            let two = render(&s, accel.as_ref(), &opts(2)).expect("render");
            assert_eq!(one.film.rgb, two.film.rgb, "{} at {o:e}", b.label);
            let again = render(&s, accel.as_ref(), &opts(2)).expect("render");
            assert_eq!(two.film.rgb, again.film.rgb, "{} at {o:e}", b.label);
            let (mut r, mut bl) = (0, 0);
            for c in &one.film.rgb {
                if c.x > c.z {
                    r += 1;
                } else if c.z > c.x {
                    bl += 1;
                }
            }
            report(
                "11 coincident",
                "red and blue coplanar quads",
                b.label,
                o as f32,
                0,
                r + bl,
                &format!("{r} red, {bl} blue, deterministic"),
            );
        }
    }
}
