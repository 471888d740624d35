//! `whitted export-direct`: a direct-lighting version of a scene that whitted, Mitsuba 3 and
//! OSPRay's SciVis can all render, for the peer benchmark (`scripts/peer-bench`).
//!
//! Mitsuba's `direct` integrator with one emitter sample and no BSDF samples computes, for a
//! diffuse surface of albedo ρ lit by one point light of intensity I, `ρ/π · I cos θ / d²`,
//! with a shadow ray. whitted computes the same with `k_d O_d = ρ/π`, attenuation `(0, 0, 1)`
//! unclamped, no ambient, no specular and maximum depth 0. So the export keeps the scene's
//! meshes (after their transforms), camera, image size and samples per pixel, keeps one light
//! (the first point light that casts shadows, or else the first emitter as an isotropic point
//! light of intensity `L_e · A` at its centroid; not the cosine lobe of `area_lights =
//! "point"`: Mitsuba's point light is isotropic, and every renderer gets the same light), and
//! turns every material into a matte one with
//! `ρ = min(π k_d O_d, 1)`. It writes one OBJ per mesh, `whitted.toml` and `mitsuba.json`.
//!
//! A flat emitter's centroid lies in its own plane, and a point light there is a degenerate
//! case the renderers settle differently: whitted and Mitsuba end shadow rays just short of
//! the light, so it lights both sides of the emitter, while SciVis ends them exactly at the
//! light and finds the emitter itself about half the time. So for a flat emitter the light
//! moves [`EMITTER_NUDGE`] scene diagonals off the emitter, towards the centre of the scene's
//! bounds, and the emitter gets albedo 0 (from a hair away the light would light it in a
//! spike that no sampling agrees on; in its own plane it received no light). The description
//! is then the same, and well posed, for every renderer.

use crate::args::load_scene;
use anyhow::Context;
use glam::Vec3;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use whitted::scene::{Camera, Light, LightKind, Mesh, Scene};

/// Export arguments.
#[derive(clap::Args, Debug)]
pub struct ExportArgs {
    /// The scene file to convert.
    pub scene: PathBuf,
    /// Output folder (created if missing).
    #[arg(short, long)]
    pub out: PathBuf,
    /// Samples per pixel (default: the scene's).
    #[arg(long, allow_negative_numbers = true, value_parser = crate::args::whole::<u32>)]
    pub spp: Option<u32>,
}

/// How far the light made from a flat emitter moves off it, in scene diagonals: far beyond
/// the renderers' rounding of a shadow ray's end, far below what the image can show.
pub const EMITTER_NUDGE: f32 = 1e-5;

/// A vector as a TOML or JSON array.
fn v3(v: Vec3) -> String {
    format!("[{}, {}, {}]", v.x, v.y, v.z)
}

/// `whitted export-direct`: writes the direct-lighting version of the scene (OBJ files,
/// `whitted.toml`, `mitsuba.json`) to the output folder.
pub fn run(args: ExportArgs) -> anyhow::Result<ExitCode> {
    let crate::args::Loaded { scene, name, .. } =
        load_scene(Some(&args.scene), &crate::args::Overrides::default())?;
    let (light, dark_emitter) = export_light(&scene, &args)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let spp = args.spp.unwrap_or(scene.render.spp).max(1);
    let cam = &scene.camera;

    let mut toml = whitted_toml_header(&args, cam, &light, spp);
    let meshes_json = write_meshes(&scene, dark_emitter, &args.out, &mut toml)?;
    let json = mitsuba_json(&name, cam, spp, &light, &meshes_json);
    let tp = args.out.join("whitted.toml");
    std::fs::write(&tp, toml).with_context(|| format!("writing {}", tp.display()))?;
    let jp = args.out.join("mitsuba.json");
    std::fs::write(&jp, json).with_context(|| format!("writing {}", jp.display()))?;
    println!(
        "export-direct: {} -> {} ({} meshes, {} triangles, {}x{} at {spp} spp, light '{}')",
        args.scene.display(),
        args.out.display(),
        scene.meshes.len(),
        scene.triangle_count(),
        cam.width,
        cam.height,
        light.name
    );
    Ok(ExitCode::SUCCESS)
}

/// The one light of the export: the first point light that casts shadows (or else the first
/// point light); else the first emissive mesh as an isotropic point light of intensity L_e·A
/// at its centroid (Mitsuba's point light is isotropic, so not the cosine lobe of
/// `area_lights = "point"`; every renderer gets this same light). A flat emitter's light
/// moves off it and the emitter's index is returned, for albedo 0 (see the module docs).
fn export_light(scene: &Scene, args: &ExportArgs) -> anyhow::Result<(Light, Option<usize>)> {
    // Spot and directional lights, and range windows, are not exported: every renderer
    // gets the same isotropic point light.
    let points = || {
        scene
            .lights
            .iter()
            .filter(|l| l.kind == LightKind::Point && l.range.is_none())
    };
    if let Some(l) = points().find(|l| l.shadows).or(points().next()) {
        return Ok((l.clone(), None));
    }
    let a = whitted::integrator::lights::AreaLight::collect(scene)
        .into_iter()
        .next()
        .with_context(|| {
            format!(
                "{}: the scene has neither a point light nor an emitter",
                args.scene.display()
            )
        })?;
    let mut light = Light {
        name: format!("{} as a point light", scene.meshes[a.mesh].name),
        position: a.centroid,
        intensity: a.emission * a.area,
        attenuation: whitted::scene::Attenuation::INVERSE_SQUARE,
        shadows: true,
        ..Default::default()
    };
    let (lo, hi) = scene.bounds().unwrap_or((a.centroid, a.centroid));
    let diagonal = (hi - lo).length();
    // Flat: one orientation, and every vertex in the plane through the centroid.
    let flat = match a.lobes.as_slice() {
        [(n, _)] => scene.meshes[a.mesh]
            .positions
            .iter()
            .all(|p| n.dot(*p - a.centroid).abs() <= 1e-6 * diagonal)
            .then_some(*n),
        _ => None,
    };
    let Some(n) = flat.filter(|_| diagonal > 0.0) else {
        return Ok((light, None));
    };
    let towards_centre = if n.dot(0.5 * (lo + hi) - a.centroid) < 0.0 {
        -n
    } else {
        n
    };
    light.position += EMITTER_NUDGE * diagonal * towards_centre;
    Ok((light, Some(a.mesh)))
}

/// `whitted.toml` up to its materials and meshes: the camera, the light with inverse-square
/// attenuation, no ambient, depth 0.
fn whitted_toml_header(args: &ExportArgs, cam: &Camera, light: &Light, spp: u32) -> String {
    format!(
        "# Direct-lighting version of {src} for the Mitsuba peer benchmark, written by\n\
         # `whitted export-direct`. Matte materials with k_d O_d = rho/pi, one light.\n\
         ambient = 0\n\n[camera]\nposition = {}\nlook_at = {}\nup = {}\nfov = {}\nwidth = {}\nheight = {}\n\n\
         [[lights]]\nname = \"{}\"\nposition = {}\nintensity = {}\n\
         attenuation = {{ constant = 0, linear = 0, quadratic = 1, clamp = false }}\nshadows = true\n\n\
         [render]\nspp = {spp}\nmax_depth = 0\n\n",
        v3(cam.position),
        v3(cam.look_at),
        v3(cam.up),
        cam.fov_y_degrees,
        cam.width,
        cam.height,
        light.name.replace('"', "'"),
        v3(light.position),
        v3(light.intensity),
        src = args.scene.display(),
    )
}

/// Writes every mesh as `mesh_<i>.obj` into `out`, appends its matte material and mesh to
/// `toml`, and returns the meshes' entries of `mitsuba.json`. Mesh `dark` gets albedo 0.
fn write_meshes(
    scene: &Scene,
    dark: Option<usize>,
    out: &Path,
    toml: &mut String,
) -> anyhow::Result<Vec<String>> {
    let mut meshes_json = Vec::new();
    for (i, m) in scene.meshes.iter().enumerate() {
        let mat = &scene.materials[m.material as usize];
        let rho = if dark == Some(i) {
            Vec3::ZERO
        } else {
            (mat.kd * mat.diffuse_color * std::f32::consts::PI).clamp(Vec3::ZERO, Vec3::ONE)
        };
        let file = format!("mesh_{i}.obj");
        let path = out.join(&file);
        std::fs::write(&path, mesh_obj(m))
            .with_context(|| format!("writing {}", path.display()))?;
        let _ = writeln!(
            toml,
            "[materials.m{i}]\nka = 0\nkd = 1\nks = 0\ndiffuse_color = {}\n\n[[meshes]]\nfile = \"{file}\"\nmaterial = \"m{i}\"\n",
            v3(rho / std::f32::consts::PI)
        );
        meshes_json.push(format!(
            "    {{\"file\": \"{file}\", \"reflectance\": {}, \"face_normals\": {}}}",
            v3(rho),
            m.normals.is_none()
        ));
    }
    Ok(meshes_json)
}

/// One mesh as OBJ text: its vertices, normals when it has them, and 1-based faces.
fn mesh_obj(m: &Mesh) -> String {
    let mut obj = String::with_capacity(m.positions.len() * 40 + m.triangles.len() * 30);
    let _ = writeln!(obj, "# {} (exported by whitted export-direct)", m.name);
    for p in &m.positions {
        let _ = writeln!(obj, "v {} {} {}", p.x, p.y, p.z);
    }
    if let Some(n) = &m.normals {
        for v in n {
            let _ = writeln!(obj, "vn {} {} {}", v.x, v.y, v.z);
        }
    }
    for t in &m.triangles {
        let [a, b, c] = t.map(|k| k + 1);
        if m.normals.is_some() {
            let _ = writeln!(obj, "f {a}//{a} {b}//{b} {c}//{c}");
        } else {
            let _ = writeln!(obj, "f {a} {b} {c}");
        }
    }
    obj
}

/// `mitsuba.json`: what `scripts/peer-bench` builds the Mitsuba scene from.
fn mitsuba_json(
    name: &str,
    cam: &Camera,
    spp: u32,
    light: &Light,
    meshes_json: &[String],
) -> String {
    format!(
        "{{\n  \"name\": \"{name}\",\n  \"width\": {},\n  \"height\": {},\n  \"spp\": {spp},\n  \
         \"camera\": {{\"origin\": {}, \"target\": {}, \"up\": {}, \"fov_y\": {}}},\n  \
         \"light\": {{\"position\": {}, \"intensity\": {}}},\n  \"meshes\": [\n{}\n  ]\n}}\n",
        cam.width,
        cam.height,
        v3(cam.position),
        v3(cam.look_at),
        v3(cam.up),
        cam.fov_y_degrees,
        v3(light.position),
        v3(light.intensity),
        meshes_json.join(",\n")
    )
}

/// Peer-worker arguments.
#[derive(clap::Args, Debug)]
pub struct WorkerArgs {
    /// The scene file (usually an `export-direct` one).
    pub scene: PathBuf,
    /// Where the first render's image goes (.exr or .png).
    #[arg(short, long)]
    pub output: PathBuf,
}

/// `whitted peer-worker`: the counterpart of `scripts/peer-bench`'s Mitsuba workers. Loads the
/// scene and builds the Embree backend once, renders once (the cold render: thread start-up,
/// first touch of the buffers) and writes that image, then renders again for every `render`
/// line on standard input (`render-all`: with every camera ray traced, no culling), answering
/// each with one JSON line of timings. Both renderers are
/// thus timed warm, in a process that has its scene loaded.
pub fn worker(args: WorkerArgs) -> anyhow::Result<ExitCode> {
    use std::io::{BufRead, Write};
    use whitted::render::{render, RenderOptions};
    let crate::args::Loaded {
        scene, load_time, ..
    } = load_scene(Some(&args.scene), &crate::args::Overrides::default())?;
    let t = std::time::Instant::now();
    let accel = whitted::accel::build(scene.render.backend, &scene.geometries())
        .context("building the acceleration structure")?;
    let build_time = t.elapsed();
    let once = |cull: bool| -> anyhow::Result<String> {
        let opts = RenderOptions {
            cull,
            ..RenderOptions::default()
        };
        let out = render(&scene, accel.as_ref(), &opts)?;
        let share = out.trace_share();
        Ok(format!(
            "\"render\": {:.6}, \"camera\": {}, \"shadow\": {}, \"share\": {:.4}",
            out.render_time.as_secs_f64(),
            out.counts.camera,
            out.counts.shadow_total(),
            share
        ))
    };
    let first = render(&scene, accel.as_ref(), &RenderOptions::default())?;
    first.film.write(&args.output, scene.render.exposure)?;
    let mut stdout = std::io::stdout().lock();
    writeln!(
        stdout,
        "{{\"load\": {:.6}, \"build\": {:.6}, \"first\": {:.6}}}",
        load_time.as_secs_f64(),
        build_time.as_secs_f64(),
        first.render_time.as_secs_f64()
    )?;
    stdout.flush()?;
    for line in std::io::stdin().lock().lines() {
        // "render": as `whitted render` does; "render-all": every camera ray traced (no
        // coverage culling), to show what the culling contributes.
        let cull = match line?.trim() {
            "render" => true,
            "render-all" => false,
            _ => break,
        };
        writeln!(stdout, "{{{}}}", once(cull)?)?;
        stdout.flush()?;
    }
    Ok(ExitCode::SUCCESS)
}
