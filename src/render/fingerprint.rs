//! The identity of a frame: a stable hash of the loaded scene and one of every setting that
//! changes its pixels ([`fingerprint`]), for part files and frames to say what they are
//! images of, and for a merge to refuse parts of different frames.
//!
//! Both hashes are 64-bit FNV-1a over a defined serialisation, so they are the same on every
//! machine, in every build and with every Rust release (unlike `std`'s `DefaultHasher`,
//! whose algorithm may change): integers as little-endian bytes (`u32` 4 bytes, `u64` and
//! counts 8), `f32` as the little-endian bytes of their bit pattern (so `-0.0` and `0.0`
//! differ and NaN payloads count: the bits are what the renderer computes with), `bool` as
//! one byte 0 or 1, text as its length (8 bytes) and its UTF-8 bytes, vectors as x, y, z,
//! each list preceded by its length. Names (of meshes, materials and lights) are left out:
//! they change no pixel.
//!
//! - The scene, after the scene file's transforms, recentring and the command-line
//!   overrides: the tag `whitted scene 1`; the camera's position, look-at, up and field of
//!   view; the ambient intensity; each point light's position, intensity, attenuation
//!   (constant, linear, quadratic, clamp) and shadows switch; each material's k_a, k_d, k_s,
//!   shininess, diffuse and specular colours, k_r, k_t, index of refraction and emission;
//!   each mesh's material index, positions, normals (a 0 byte when it has none, else 1 and
//!   the list) and triangles.
//! - The settings: the tag `whitted settings 1`, then the text of
//!   [`Fingerprint::settings_text`] (image size, tile size, layers, spp, depth, seed,
//!   backend with the options it reads, shading model, precision, area-light mode and
//!   samples, path weight cutoff, the effect switches) and the cutoff's bits. Left out, since
//!   the image is the same bit for bit whatever they are (tests show it): the thread count,
//!   the instruction set, the tile schedule, the effects gating and camera-ray culling. The
//!   exposure is left out too: it changes no pixel of the film, only the 8-bit output, and a
//!   merge checks it on its own.
//!
//! Every field of the scene's types is named in the serialisation by destructuring, so a
//! field added to them later fails to compile here until it is hashed or left out on purpose.

use super::RenderOptions;
use crate::film::fnv::Fnv;
use crate::film::FrameId;
use crate::scene::{
    Attenuation, Camera, EffectSwitches, Light, LightKind, Material, Mesh, RenderSettings, Scene,
};

/// What a frame is an image of: the scene's hash, the settings' hash and the settings as
/// text. See the module docs for what each covers.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Fingerprint {
    /// Hash of the scene: geometry, materials, lights, camera.
    pub scene: u64,
    /// Hash of the settings that change pixels.
    pub settings: u64,
    /// Those settings, readable: `key=value` separated by spaces.
    pub settings_text: String,
}

impl Fingerprint {
    /// The two hashes, as part files and frames carry them.
    pub fn frame_id(&self) -> FrameId {
        FrameId {
            scene: self.scene,
            settings: self.settings,
        }
    }
}

/// The fingerprint of rendering `scene` with `opts` (see the module docs).
pub fn fingerprint(scene: &Scene, opts: &RenderOptions<'_>) -> Fingerprint {
    let settings_text = settings_text(scene, opts);
    let mut s = Fnv::new("whitted settings 1");
    s.text(&settings_text);
    s.f32(scene.render.min_weight);
    Fingerprint {
        scene: scene_hash(scene),
        settings: s.0,
        settings_text,
    }
}

/// The settings that change pixels, as `key=value` separated by spaces.
fn settings_text(scene: &Scene, opts: &RenderOptions<'_>) -> String {
    let RenderSettings {
        spp,
        max_depth,
        model,
        backend,
        seed,
        effects,
        exposure: _,
        min_weight,
        area_lights,
        area_light_samples,
        precision,
    } = &scene.render;
    let EffectSwitches {
        ambient,
        diffuse,
        specular,
        attenuation,
        shadows,
        reflection,
        refraction,
        antialiasing,
        emission,
    } = *effects;
    let on: Vec<&str> = [
        (ambient, "ambient"),
        (diffuse, "diffuse"),
        (specular, "specular"),
        (attenuation, "attenuation"),
        (shadows, "shadows"),
        (reflection, "reflection"),
        (refraction, "refraction"),
        (antialiasing, "antialiasing"),
        (emission, "emission"),
    ]
    .into_iter()
    .filter_map(|(v, n)| v.then_some(n))
    .collect();
    format!(
        "image={}x{} tile={} layers={} spp={spp} depth={max_depth} seed={seed} backend={} model={model} precision={precision} area-lights={area_lights} area-samples={area_light_samples} min-weight={min_weight:e} effects={}",
        scene.camera.width,
        scene.camera.height,
        opts.tile_size.max(1),
        if opts.aovs { "rgb+aovs" } else { "rgb" },
        backend.effective().label(),
        if on.is_empty() { "none".into() } else { on.join(",") },
    )
}

/// The hash of the scene's geometry, materials, lights and camera.
fn scene_hash(scene: &Scene) -> u64 {
    let Scene {
        camera,
        ambient,
        lights,
        materials,
        meshes,
        render: _,
    } = scene;
    let mut h = Fnv::new("whitted scene 1");
    let Camera {
        position,
        look_at,
        up,
        fov_y_degrees,
        width: _,
        height: _,
    } = *camera;
    h.vec3(position);
    h.vec3(look_at);
    h.vec3(up);
    h.f32(fov_y_degrees);
    h.vec3(*ambient);
    h.len(lights.len());
    for l in lights {
        let Light {
            name: _,
            kind,
            position,
            intensity,
            attenuation,
            range,
            shadows,
        } = l;
        let Attenuation {
            constant,
            linear,
            quadratic,
            clamp,
        } = *attenuation;
        h.vec3(*position);
        h.vec3(*intensity);
        h.f32(constant);
        h.f32(linear);
        h.f32(quadratic);
        h.bool(clamp);
        h.bool(*shadows);
        // Hashed only when they differ from a plain point light's, so that the scenes of
        // point lights keep the fingerprints they had before lights had kinds.
        match *kind {
            LightKind::Point => {}
            LightKind::Spot {
                direction,
                inner_degrees,
                outer_degrees,
            } => {
                h.u32(1);
                h.vec3(direction);
                h.f32(inner_degrees);
                h.f32(outer_degrees);
            }
            LightKind::Directional { direction } => {
                h.u32(2);
                h.vec3(direction);
            }
        }
        if let Some(r) = range {
            h.u32(3);
            h.f32(*r);
        }
    }
    h.len(materials.len());
    for m in materials {
        let Material {
            name: _,
            ka,
            kd,
            ks,
            shininess,
            diffuse_color,
            specular_color,
            kr,
            kt,
            ior,
            emission,
            ref textures,
        } = *m;
        for v in [ka, kd, ks, shininess] {
            h.f32(v);
        }
        h.vec3(diffuse_color);
        h.vec3(specular_color);
        for v in [kr, kt, ior] {
            h.f32(v);
        }
        h.vec3(emission);
        // Only for textured materials, so that the hashes of other scenes stay as they were.
        if *textures != crate::scene::MaterialTextures::default() {
            hash_textures(&mut h, textures);
        }
    }
    h.len(meshes.len());
    for m in meshes {
        let Mesh {
            name: _,
            positions,
            normals,
            uvs,
            triangles,
            material,
        } = m;
        h.u32(*material);
        h.vec3s(positions);
        match normals {
            None => h.bool(false),
            Some(n) => {
                h.bool(true);
                h.vec3s(n);
            }
        }
        if let Some(uvs) = uvs {
            h.text("uvs");
            h.len(uvs.len());
            for uv in uvs {
                h.f32(uv.x);
                h.f32(uv.y);
            }
        }
        h.len(triangles.len());
        let mut buf = Vec::with_capacity(12 * triangles.len().min(1 << 16));
        for chunk in triangles.chunks(1 << 16) {
            buf.clear();
            for t in chunk {
                for i in t {
                    buf.extend_from_slice(&i.to_le_bytes());
                }
            }
            h.bytes(&buf);
        }
    }
    h.0
}

/// A material's maps: the tag `textures`, then for each of the diffuse, specular and
/// emission maps and the alpha cut-out a presence byte and what it samples (the image's size,
/// colour space and texels, the wrap modes, scale and offset; the cut-out's factor and
/// cut-off).
fn hash_textures(h: &mut Fnv, t: &crate::scene::MaterialTextures) {
    fn map(h: &mut Fnv, t: Option<&crate::scene::TextureRef>) {
        h.bool(t.is_some());
        if let Some(t) = t {
            let i = &t.image;
            h.u32(i.width);
            h.u32(i.height);
            h.bool(i.srgb);
            h.bool(i.has_alpha);
            h.bytes(i.texel_bytes());
            for w in t.wrap {
                h.u32(w as u32);
            }
            for v in [t.scale.x, t.scale.y, t.offset.x, t.offset.y] {
                h.f32(v);
            }
        }
    }
    h.text("textures");
    map(h, t.diffuse.as_ref());
    map(h, t.specular.as_ref());
    map(h, t.emission.as_ref());
    h.bool(t.alpha.is_some());
    if let Some(a) = &t.alpha {
        h.f32(a.factor);
        h.f32(a.cutoff);
        map(h, a.texture.as_ref());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// FNV-1a's published test vectors: the hash is the standard one.
    #[test]
    fn fnv1a_matches_the_reference_values() {
        let hash = |s: &str| {
            let mut h = Fnv(Fnv::OFFSET);
            h.bytes(s.as_bytes());
            h.0
        };
        assert_eq!(hash(""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(hash("a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(hash("foobar"), 0x8594_4171_f739_67e8);
    }

    /// A change to a scene, by name.
    type Change = Box<dyn Fn(&mut Scene)>;

    #[test]
    fn every_pixel_changing_setting_changes_the_fingerprint_and_the_rest_do_not() {
        let base = crate::scene::default_scene();
        let opts = RenderOptions::default();
        let f0 = fingerprint(&base, &opts);
        let changed = |f: &dyn Fn(&mut Scene)| {
            let mut s = base.clone();
            f(&mut s);
            fingerprint(&s, &opts)
        };
        // Settings: the settings hash moves, the scene hash stays.
        let settings: Vec<(&str, Change)> = vec![
            ("spp", Box::new(|s| s.render.spp += 1)),
            ("depth", Box::new(|s| s.render.max_depth += 1)),
            ("seed", Box::new(|s| s.render.seed += 1)),
            (
                "model",
                Box::new(|s| s.render.model = crate::scene::ShadingModel::Blinn),
            ),
            (
                "precision",
                Box::new(|s| s.render.precision = crate::scene::Precision::F64),
            ),
            (
                "backend",
                Box::new(|s| s.render.backend = crate::accel::Backend::BRUTE),
            ),
            (
                "quality",
                Box::new(|s| s.render.backend.embree.quality = crate::accel::EmbreeQuality::High),
            ),
            (
                "robust",
                Box::new(|s| s.render.backend.embree.robust = true),
            ),
            (
                "area-lights",
                Box::new(|s| s.render.area_lights = crate::scene::AreaLightMode::Sampled),
            ),
            (
                "area-samples",
                Box::new(|s| s.render.area_light_samples += 1),
            ),
            ("effects", Box::new(|s| s.render.effects.shadows = false)),
            ("min-weight", Box::new(|s| s.render.min_weight *= 2.0)),
            ("size", Box::new(|s| s.camera.width += 1)),
        ];
        for (what, f) in &settings {
            let f1 = changed(f.as_ref());
            assert_ne!(f1.settings, f0.settings, "{what}");
            assert_ne!(f1.settings_text, f0.settings_text, "{what}");
            assert_eq!(f1.scene, f0.scene, "{what}");
        }
        // The scene: its hash moves.
        let scene: Vec<(&str, Change)> = vec![
            ("camera", Box::new(|s| s.camera.position.x += 1e-3)),
            ("fov", Box::new(|s| s.camera.fov_y_degrees += 1.0)),
            ("ambient", Box::new(|s| s.ambient.y += 0.5)),
            ("light", Box::new(|s| s.lights[0].intensity.z *= 2.0)),
            (
                "shadows",
                Box::new(|s| s.lights[0].shadows = !s.lights[0].shadows),
            ),
            ("material", Box::new(|s| s.materials[0].kd += 0.125)),
            (
                "vertex",
                Box::new(|s| {
                    s.meshes[0].positions[0].z =
                        f32::from_bits(s.meshes[0].positions[0].z.to_bits() ^ 1)
                }),
            ),
            (
                "triangle",
                Box::new(|s| s.meshes[0].triangles[0].swap(0, 1)),
            ),
            (
                "mesh material",
                Box::new(|s| {
                    s.meshes[0].material = (s.meshes[0].material + 1) % s.materials.len() as u32
                }),
            ),
        ];
        for (what, f) in &scene {
            assert_ne!(changed(f.as_ref()).scene, f0.scene, "{what}");
        }
        // Not pixel-changing: names, exposure, threads, instruction set, culling.
        let same = changed(&|s| {
            s.meshes[0].name = "renamed".into();
            s.materials[0].name = "renamed".into();
            s.render.exposure = 3.0;
        });
        assert_eq!(same, f0);
        let other_opts = RenderOptions {
            threads: Some(1),
            cull: false,
            gated: false,
            isa: Some(crate::integrator::Isa::Baseline),
            ..RenderOptions::default()
        };
        assert_eq!(fingerprint(&base, &other_opts), f0);
        // The layers and the tile grid are settings.
        let aovs = RenderOptions {
            aovs: true,
            ..RenderOptions::default()
        };
        assert_ne!(fingerprint(&base, &aovs).settings, f0.settings);
        let tiles = RenderOptions {
            tile_size: 8,
            ..RenderOptions::default()
        };
        assert_ne!(fingerprint(&base, &tiles).settings, f0.settings);
    }

    /// The hashes are a fixed function of the scene and settings: these values may change
    /// only together with the tags `whitted scene 1` and `whitted settings 1` (part files of
    /// the old and the new hash would otherwise be merged, or refused, wrongly). They were
    /// checked against an independent implementation of the serialisation of the module docs
    /// (a few lines of Python's `struct`, in docs/distributed.md).
    #[test]
    fn the_hashes_of_a_fixed_scene_are_stable() {
        let scene = Scene {
            camera: Camera {
                position: Vec3::new(0.0, 0.0, 5.0),
                look_at: Vec3::ZERO,
                up: Vec3::Y,
                fov_y_degrees: 40.0,
                width: 64,
                height: 48,
            },
            ambient: Vec3::splat(0.1),
            lights: vec![Light {
                name: "key".into(),
                position: Vec3::new(1.0, 4.0, 3.0),
                intensity: Vec3::splat(10.0),
                attenuation: Attenuation::INVERSE_SQUARE,
                shadows: true,
                ..Default::default()
            }],
            materials: vec![Material::default()],
            meshes: vec![Mesh {
                uvs: None,
                name: "tri".into(),
                positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
                normals: Some(vec![Vec3::Z; 3]),
                triangles: vec![[0, 1, 2]],
                material: 0,
            }],
            render: RenderSettings::default(),
        };
        let f = fingerprint(&scene, &RenderOptions::default());
        assert_eq!(
            f.settings_text,
            "image=64x48 tile=16 layers=rgb spp=4 depth=5 seed=0 backend=embree-medium model=phong precision=f32 area-lights=off area-samples=16 min-weight=1e-3 effects=ambient,diffuse,specular,attenuation,shadows,reflection,refraction,antialiasing,emission"
        );
        assert_eq!(
            format!("{}", f.frame_id()),
            "scene=d5b8c46b52cf8d44 settings=2759086f691b377e"
        );
    }
}
