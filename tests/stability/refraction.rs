//! Case 6: refraction.
//!
//! What goes wrong in a naive tracer: at and beyond the critical angle `1 − η²(1 − cos²θ)`
//! goes negative and `sqrt` is NaN; just below it the refracted ray is tangent to the surface
//! and re-hits it; `η = 1` bends rays by rounding; `η < 1` (a bubble) can reflect totally on
//! the way *in*, which code that assumes TIR only on the way out gets wrong; a ray that
//! starts inside a closed glass mesh meets a back face first, and the inside/outside
//! decision (and so η versus 1/η) flips; nested and touching dielectrics put two interfaces
//! at (almost) the same place, where spawned rays skip or re-hit one of them; and branching
//! into reflection and transmission can add energy if the weights are not products of
//! factors ≤ 1.
//!
//! What whitted does: `shading::refract` returns `None` on TIR (tested `sin²θt ≥ 1` before the
//! square root) and the integrator sends that energy to reflection; inside/outside comes
//! from the geometric normal; refracted rays leave from the robust offset on the far side,
//! and a refracted direction that the shading normal would send back is recomputed with the
//! geometric one; weights are products of `k_r`, `k_t` ∈ [0, 1].
//!
//! What the tests assert (every render at the origin and translated by 1e0..1e5; where
//! Embree drifts far out, also recentred): `refract` swept across the critical angle (η =
//! 1.5 and η = 4/3 for ior 0.75) is `None` exactly where `η sin θ > 1`, otherwise a unit
//! vector obeying Snell's law to 1e-6 and continuous up to tangency; renders inside a glass
//! cube reflect totally exactly beyond the critical angle, and rays just below it leave
//! without re-hitting the face; ior = 1 leaves the image unchanged; ior < 1 reflects
//! totally on entry beyond 48.6°; from inside a closed glass sphere every camera ray leaves
//! through its surface; nested and touching dielectrics give finite images; in an emitter
//! of radiance 1 no pixel ever exceeds 1 (energy never increases along a path) on any
//! backend.
//!
//! The model has no medium stack (docs/scene-format.md: every interface is between its
//! material and air): entering a sphere nested in water uses 1/1.5, not 1.33/1.5; and where
//! two dielectrics touch, the ray leaving the first is offset past the coincident face of
//! the second, so that face is skipped. Both are measured and reported here, not "fixed".

use crate::common::{camera, material, scene};
use crate::support::*;
use glam::Vec3;
use whitted::mesh::procedural::{cuboid, icosphere};
use whitted::scene::{Material, Mesh, Scene};
use whitted::shading::refract;

/// `refract` across the critical angle, at 1e-7 rad steps and at grazing incidence: `None`
/// exactly where `η sin θ > 1` (decided in f64; within 1e-6 of 1 either answer is right),
/// otherwise a unit vector through the surface obeying Snell's law.
#[test]
fn refract_is_exact_across_the_critical_angle() {
    let n = Vec3::Z;
    let mut checked = 0;
    for eta in [1.5f32, 1.0 / 0.75, 1.0, 1.0 / 1.5] {
        let crit = if eta > 1.0 {
            (1.0 / eta as f64).asin()
        } else {
            std::f64::consts::FRAC_PI_2
        };
        let mut angles: Vec<f64> = (-50..=50).map(|k| crit + k as f64 * 1e-7).collect();
        angles.extend([
            0.0,
            0.3,
            1.0,
            1.5,
            std::f64::consts::FRAC_PI_2 - 1e-6,
            crit - 1e-3,
            crit + 1e-3,
        ]);
        for theta in angles {
            if !(0.0..std::f64::consts::FRAC_PI_2).contains(&theta) {
                continue;
            }
            let d = Vec3::new(theta.sin() as f32, 0.0, -theta.cos() as f32).normalize();
            let sin_i = (d.x as f64).hypot(d.y as f64);
            let s = eta as f64 * sin_i;
            match refract(d, n, eta) {
                None => assert!(s >= 1.0 - 1e-6, "η={eta} θ={theta}: TIR at η sin θ = {s}"),
                Some(t) => {
                    assert!(
                        s <= 1.0 + 1e-6,
                        "η={eta} θ={theta}: refracted at η sin θ = {s}"
                    );
                    assert!(t.is_finite() && (t.length() - 1.0).abs() <= 1e-6, "{t}");
                    // Through the surface, and Snell: sin θt = η sin θi.
                    assert!(t.z <= 0.0, "η={eta} θ={theta}: {t} goes back");
                    let sin_t = (t.x as f64).hypot(t.y as f64);
                    assert!(
                        (sin_t - s).abs() <= 1e-6,
                        "η={eta} θ={theta}: {sin_t} vs {s}"
                    );
                    if eta == 1.0 {
                        assert!((t - d).length() <= 1e-6, "ior 1 bends {d} to {t}");
                    }
                }
            }
            checked += 1;
        }
    }
    assert!(checked > 300);
}

fn glass(ior: f32, kt: f32, kr: f32) -> Material {
    let mut m = material("glass");
    m.kt = kt;
    m.kr = kr;
    m.ior = ior;
    m
}

fn mesh(name: &str, m: &whitted::mesh::procedural::TriMesh, material: u32) -> Mesh {
    scene_mesh(name, m, material)
}

/// An emitter of radiance 1 all around (`material` 0), and `objects` inside it.
fn in_emitter(
    eye: Vec3,
    look: Vec3,
    w: u32,
    h: u32,
    fov: f32,
    materials: Vec<Material>,
    objects: Vec<Mesh>,
) -> Scene {
    let mut glow = material("emitter");
    glow.emission = Vec3::ONE;
    let mut mats = vec![glow];
    mats.extend(materials);
    let mut meshes = vec![mesh(
        "emitter",
        &cuboid(Vec3::splat(-20.0), Vec3::splat(20.0)),
        0,
    )];
    meshes.extend(objects.into_iter().map(|mut m| {
        m.material += 1;
        m
    }));
    let mut sc = scene(
        camera(eye, look, Vec3::new(0.1, 1.0, 0.2), fov, w, h),
        vec![],
        mats,
        meshes,
    );
    sc.render.max_depth = 12;
    sc
}

/// Energy: with an emitter of radiance 1 and materials with `k_r + k_t <= 1` and no local
/// light, no pixel can exceed 1 (to f32 rounding of the weight products, 1e-5).
fn assert_energy(out: &whitted::render::RenderOutput, what: &str) -> usize {
    assert_film_sane(out, what);
    let over = out
        .film
        .rgb
        .iter()
        .filter(|c| c.max_element() > 1.0 + 1e-5)
        .count();
    assert_eq!(over, 0, "{what}: {over} pixels brighter than the emitter");
    over
}

/// From inside a glass cube (η = 1.5) towards its top face at angles around the critical
/// angle: TIR exactly where the f32 ray's `1.5 sin θ > 1`; just below it the refracted ray,
/// almost tangent, leaves without re-hitting the face and sees the emitter (radiance 1). At
/// the origin and translated. The look-at point is 1e3 away along the direction, so that
/// rounding it to f32 far out (0.004 at 1e5) tilts the ray by at most 4e-6 rad; the eye's
/// own rounding only moves the ray. The f32 ray's own angle decides, where rounding still
/// moves it across the critical angle (the ±1e-5 steps at 1e5).
#[test]
fn total_internal_reflection_at_and_beyond_the_critical_angle() {
    let crit = (1.0f64 / 1.5).asin();
    let cube = cuboid(Vec3::splat(-1.0), Vec3::splat(1.0));
    // Up to 60°: from x = -0.95 steeper rays would reach the side face x = 1 first.
    let angles = [
        0.3,
        crit - 1e-3,
        crit - 1e-5,
        crit,
        crit + 1e-5,
        crit + 1e-3,
        0.9,
        1.05,
    ];
    for (place, b) in unit_places().flat_map(|p| backends().map(|b| (p, b))) {
        let (mut tir_count, mut surely, mut maybe) = (0, 0, 0);
        for theta in angles {
            let dir = Vec3::new(theta.sin() as f32, 0.0, theta.cos() as f32);
            let eye = Vec3::new(-0.95, 0.0, 0.0);
            let mut sc = translated(
                in_emitter(
                    eye,
                    eye + dir * 1e3,
                    1,
                    1,
                    1e-3,
                    vec![glass(1.5, 1.0, 0.0)],
                    vec![mesh("cube", &cube, 0)],
                ),
                place.shift,
            );
            sc.render.max_depth = 1;
            let out = render_on(&sc, &b);
            assert_energy(&out, b.label);
            let d = pixel_rays(&sc)[0].dir.normalize();
            let s = 1.5 * (d.x as f64).hypot(d.y as f64);
            let tir = out.counts.total_internal_reflections == 1;
            tir_count += usize::from(tir);
            surely += usize::from(s > 1.0 + 1e-6);
            maybe += usize::from(s > 1.0 - 1e-6);
            assert_eq!(
                out.counts.total_internal_reflections + out.counts.refraction,
                1,
                "{}",
                b.label
            );
            if (s - 1.0).abs() > 1e-6 {
                assert_eq!(
                    tir,
                    s > 1.0,
                    "{} θ={theta}{}: η sin θ = {s}",
                    b.label,
                    place.how
                );
            }
            if !tir {
                // Out through the top, however close to tangent: the emitter, weight 1.
                assert_eq!(
                    out.film.rgb[0],
                    Vec3::ONE,
                    "{} θ={theta}{}: re-hit the face?",
                    b.label,
                    place.how
                );
            }
        }
        report(
            "6 TIR",
            &format!("glass cube, θc ± 1e-5, 1e-3{}", place.how),
            b.label,
            place.magnitude,
            0,
            angles.len(),
            &format!(
                "TIR in {tir_count} (expected {surely}..={maybe}: within 1e-6 of θc either way)"
            ),
        );
        // At the origin 4 or 5.
        assert!((surely..=maybe).contains(&tir_count));
    }
}

/// A lit floor seen through a slab of ior 1 (k_t = 1): the same image as without the slab,
/// for every backend, to within what the spawned-ray offsets allow, at the origin, translated
/// (where the offsets grow with the coordinates) and translated then recentred (where they
/// are the origin's again).
#[test]
fn ior_one_does_not_bend_rays() {
    let mut floor = material("floor");
    floor.kd = 1.0;
    let slab = |z: f32, up: bool| {
        let (u, v) = if up {
            (Vec3::X * 10.0, Vec3::Y * 10.0)
        } else {
            (Vec3::Y * 10.0, Vec3::X * 10.0)
        };
        crate::common::quad("slab", Vec3::new(0.0, 0.0, z), u, v, 1)
    };
    // The light between slab and floor: shadow rays treat glass as opaque.
    let light = crate::common::point_light(
        Vec3::new(0.3, -0.2, 0.6),
        1.0,
        whitted::scene::Attenuation::INVERSE_SQUARE,
    );
    let cam = camera(
        Vec3::new(-1.0, -0.5, 3.0),
        Vec3::ZERO,
        Vec3::Z,
        60.0,
        32,
        32,
    );
    let bare = scene(
        cam,
        vec![light.clone()],
        vec![floor.clone()],
        vec![crate::common::quad(
            "floor",
            Vec3::ZERO,
            Vec3::X * 10.0,
            Vec3::Y * 10.0,
            0,
        )],
    );
    let mut through = bare.clone();
    through.materials.push(glass(1.0, 1.0, 0.0));
    through.meshes.extend([slab(1.5, true), slab(1.0, false)]);
    let views = unit_places().flat_map(|place| {
        let bare = translated(bare.clone(), place.shift);
        let through = translated(through.clone(), place.shift);
        as_built_and_recentred(&place, through)
            .into_iter()
            .map(move |v| (place, translated(bare.clone(), -v.shift), v))
    });
    for (
        place,
        bare,
        View {
            scene: through,
            how,
            ..
        },
    ) in views
    {
        let tolerance = slab_tolerance(&through.meshes[1..]);
        for b in backends() {
            let (a, c) = (render_on(&bare, &b), render_on(&through, &b));
            assert_eq!(
                c.counts.refraction as usize,
                2 * 32 * 32,
                "every pixel crosses the slab twice"
            );
            let mut worst = 0.0f32;
            for (x, y) in a.film.rgb.iter().zip(&c.film.rgb) {
                worst = worst.max((*x - *y).abs().max_element() / x.max_element().max(1e-12));
            }
            report(
                "6 ior = 1",
                &format!("slab of ior 1 over a lit floor{how}"),
                b.label,
                place.magnitude,
                usize::from(worst > tolerance),
                32 * 32,
                &format!("largest relative pixel change {worst:e} (allowed {tolerance:.1e})"),
            );
            assert!(worst <= tolerance, "{} {place:?}{how}: {worst}", b.label);
        }
    }
}

/// How much a floor pixel seen through the ior = 1 slab may change. Each interface offsets
/// the ray's origin by at most the largest `shading::offset_distance` over the slab's
/// triangles (1.3e-3 at the origin: 9 ulps of its coordinates, at most 15, plus 2^-14 of its
/// extent, 20; Σ|bᵢ||vᵢ| is largest at a vertex), and ior 1 bends nothing, so the floor point
/// moves by at most 2 · offset · tan θ (tan θ ≤ 0.82 at the corners of this 60° view), where
/// the radiance changes by at most 3/d ≈ 6 per unit length (d ≥ 0.5 from the light): 1.3e-2
/// at the origin.
fn slab_tolerance(slab: &[Mesh]) -> f32 {
    let corners = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let offset = slab
        .iter()
        .flat_map(|m| {
            m.triangles
                .iter()
                .map(|t| t.map(|i| m.positions[i as usize]))
        })
        .flat_map(|v| corners.map(|b| whitted::shading::offset_distance(v, b, Vec3::Z)))
        .fold(0.0f32, f32::max);
    2.0 * offset * 0.82 * 6.0
}

/// Air into a material of ior 0.75 (η = 4/3 on the way in): total internal reflection on
/// entry beyond asin(0.75) = 48.6°, refraction below it; at the origin and translated, where
/// the f32 ray's own angle decides. The eye is 15 from the target (inside the emitter, which
/// reaches 20), so that rounding both to f32 at 1e5 (0.004 each) tilts the ray by at most
/// 5e-4 rad, less than the ±1e-3 steps around the critical angle.
#[test]
fn ior_below_one_reflects_totally_on_entry() {
    let crit = 0.75f64.asin();
    let cube = cuboid(Vec3::splat(-1.0), Vec3::splat(1.0));
    for (place, b) in unit_places().flat_map(|p| backends().map(|b| (p, b))) {
        let mut flipped = 0;
        for (theta, tir) in [
            (0.5, false),
            (crit - 1e-3, false),
            (crit + 1e-3, true),
            (1.3, true),
        ] {
            // From above the top face, aimed at its centre.
            let dir = Vec3::new(theta.sin() as f32, 0.0, -theta.cos() as f32);
            let target = Vec3::new(0.0, 0.0, 1.0);
            let mut sc = translated(
                in_emitter(
                    target - dir * 15.0,
                    target,
                    1,
                    1,
                    1e-3,
                    vec![glass(0.75, 1.0, 0.0)],
                    vec![mesh("bubble", &cube, 0)],
                ),
                place.shift,
            );
            sc.render.max_depth = 1;
            let out = render_on(&sc, &b);
            assert_energy(&out, b.label);
            // The f32 ray's η sin θ against the top face (normal +z).
            let d = pixel_rays(&sc)[0].dir.normalize();
            let s = (d.x as f64).hypot(d.y as f64) / 0.75;
            let tir = if (s - 1.0).abs() > 1e-6 { s > 1.0 } else { tir };
            flipped += usize::from(tir != (theta > crit));
            assert_eq!(
                out.counts.total_internal_reflections,
                u64::from(tir),
                "{} θ={theta}{}",
                b.label,
                place.how
            );
            assert_eq!(
                out.counts.refraction,
                u64::from(!tir),
                "{} θ={theta}",
                b.label
            );
        }
        report(
            "6 ior < 1",
            &format!("ior 0.75 cube, TIR on entry{}", place.how),
            b.label,
            place.magnitude,
            0,
            4,
            &format!(
                "TIR exactly beyond 48.6° (for the f32 ray: {flipped} moved across by rounding)"
            ),
        );
    }
}

/// From inside a closed glass sphere every camera ray meets its back face, leaves (or
/// reflects totally and leaves later) and sees the emitter: pixels in [0, 1], most exactly 1.
#[test]
fn rays_starting_inside_a_closed_glass_mesh_leave_it() {
    let sphere = icosphere(3).transformed(1.0, Vec3::new(0.1, -0.2, 0.05));
    for (place, b) in unit_places().flat_map(|p| backends().map(|b| (p, b))) {
        let sc = translated(
            in_emitter(
                Vec3::new(0.3, 0.1, 0.2),
                Vec3::new(1.0, 0.4, -0.3),
                24,
                24,
                100.0,
                vec![glass(1.5, 1.0, 0.0)],
                vec![mesh("ball", &sphere, 0)],
            ),
            place.shift,
        );
        let out = render_on(&sc, &b);
        assert_energy(&out, b.label);
        let camera_rays = out.counts.camera;
        let ones = out.film.rgb.iter().filter(|c| **c == Vec3::ONE).count();
        report(
            "6 inside glass",
            &format!("camera inside a glass sphere{}", place.how),
            b.label,
            place.magnitude,
            out.film.rgb.len() - ones,
            out.film.rgb.len(),
            &format!(
                "pixels not exactly 1 (stuck in TIR beyond depth 12); refractions {}",
                out.counts.refraction
            ),
        );
        // Every camera ray refracts out or reflects totally first: at least one event each.
        assert!(out.counts.refraction + out.counts.total_internal_reflections >= camera_rays);
        // A ray inside a sphere that reflects totally keeps its angle: it is trapped, which
        // happens only for rays starting well off-centre at steep angles; here under 10%.
        assert!(
            ones >= out.film.rgb.len() * 9 / 10,
            "{} {place:?}: {ones}",
            b.label
        );
    }
}

/// A glass sphere (1.5) inside a water sphere (1.33), and two glass cubes touching along a
/// face, with reflection and transmission (k_r + k_t = 1), in the emitter: finite, never
/// brighter than the emitter, and backends agree on almost every pixel. Translated by 1e4
/// and 1e5, Embree's paths through the nested spheres drift from brute force's (default: 38
/// and 117 of 1024 pixels, robust: 31 and 97; the watertight backends stay identical): far
/// out its hits differ from ours by more than rounding at the origin would explain, which
/// a refraction path then amplifies (an inference: only the disagreement is measured). That
/// is counted; once the scene is recentred, as loading a scene file does, Embree is held to
/// the origin's bound again.
#[test]
fn nested_and_touching_dielectrics_stay_finite_and_never_gain_energy() {
    let water = glass(1.33, 0.8, 0.2);
    let glass_ = glass(1.5, 0.9, 0.1);
    let outer = icosphere(3).transformed(1.0, Vec3::ZERO);
    let inner = icosphere(3).transformed(0.5, Vec3::new(0.1, 0.05, 0.0));
    let left = cuboid(Vec3::new(-1.0, -0.5, -0.5), Vec3::new(0.0, 0.5, 0.5));
    let right = cuboid(Vec3::new(0.0, -0.5, -0.5), Vec3::new(1.0, 0.5, 0.5));
    let scenes = [
        (
            "nested spheres 1.33 / 1.5",
            vec![mesh("water", &outer, 0), mesh("glass", &inner, 1)],
        ),
        (
            "touching cubes 1.5 + 1.5",
            vec![mesh("left", &left, 1), mesh("right", &right, 1)],
        ),
    ];
    for (place, (what, objects)) in unit_places().flat_map(|p| scenes.clone().map(|s| (p, s))) {
        let sc = translated(
            in_emitter(
                Vec3::new(0.4, -0.6, 3.0),
                Vec3::ZERO,
                32,
                32,
                50.0,
                vec![water.clone(), glass_.clone()],
                objects,
            ),
            place.shift,
        );
        for View {
            scene: sc,
            how,
            bounded,
            ..
        } in as_built_and_recentred(&place, sc)
        {
            let what = format!("{what}{how}");
            let reference = render_on(&sc, &backends()[4]);
            for b in backends() {
                let out = render_on(&sc, &b);
                assert_energy(&out, b.label);
                let differ = out
                    .film
                    .rgb
                    .iter()
                    .zip(&reference.film.rgb)
                    .filter(|(x, y)| (**x - **y).abs().max_element() > 1e-3)
                    .count();
                let max = out
                    .film
                    .rgb
                    .iter()
                    .fold(0.0f32, |m, c| m.max(c.max_element()));
                report(
                    "6 nested/touching",
                    &what,
                    b.label,
                    place.magnitude,
                    differ,
                    out.film.rgb.len(),
                    &format!("pixels off brute force by > 1e-3; brightest {max}"),
                );
                // Nested: identical. Touching: the paths through the shared face depend on which
                // of the two coincident faces a backend reports (the tie measured below), 2.2% of
                // the pixels here; bounded at 5%.
                if bounded || b.watertight() {
                    assert!(
                        differ <= out.film.rgb.len() * 5 / 100,
                        "{} {what}: {differ}",
                        b.label
                    );
                }
            }
        }
    }
}

/// Where two equal dielectrics touch, physics says the shared face is no interface at all:
/// a ray crosses both cubes as one block and leaves parallel to how it came in (so would a
/// zero-width air gap, exit and re-entry cancelling). Whitted handles one surface per hit,
/// and the two coincident faces are a tie at the same distance: a backend that reports the
/// first cube's face bends the ray out to air, then offsets past the second cube's face
/// (skipped) and bends it at the far face as glass to air (18.6° off); one that reports the
/// second cube's face treats the crossing as entering glass from air (10.5° off). Measured
/// and reported per backend; asserted: the single block is exact (so the test can tell),
/// and the touching pair stays finite and never gains energy. Touching dielectrics need one
/// interface surface with the relative index, which the model does not have. At the origin
/// and translated (the two outcomes are then computed for the f32 ray's own direction, which
/// rounding the eye far out tilts).
#[test]
fn touching_dielectrics_are_a_tie_between_coincident_faces() {
    // Long in y, so that the ray crosses from x = -1 to x = 1 without meeting a side face.
    let block = cuboid(Vec3::new(-1.0, -2.0, -0.5), Vec3::new(1.0, 2.0, 0.5));
    let left = cuboid(Vec3::new(-1.0, -2.0, -0.5), Vec3::new(0.0, 2.0, 0.5));
    let right = cuboid(Vec3::new(0.0, -2.0, -0.5), Vec3::new(1.0, 2.0, 0.5));
    // Entering the left face (x = -1) at 30° in the xy plane, at height z = 0.
    let dir = Vec3::new(30f32.to_radians().cos(), 30f32.to_radians().sin(), 0.0);
    let eye = Vec3::new(-1.0, -0.2, 0.0) - dir;
    for (place, b) in unit_places().flat_map(|p| backends().map(|b| (p, b))) {
        let at = place.shift;
        let mut first_dir = Vec3::ZERO;
        let mut exit_angle = |objects: Vec<Mesh>| -> f64 {
            // Follow the path by hand with the backend: the integrator's rules, one
            // refraction per hit, no reflection.
            let sc = translated(
                in_emitter(
                    eye,
                    eye + dir,
                    1,
                    1,
                    1e-3,
                    vec![glass(1.5, 1.0, 0.0)],
                    objects,
                ),
                at,
            );
            let accel = b.build(&sc.geometries());
            let mut ray = pixel_rays(&sc)[0];
            first_dir = ray.dir.normalize();
            for _ in 0..8 {
                let Some(h) = accel.intersect(&ray) else {
                    break;
                };
                if h.geom_id == 0 {
                    break; // the emitter
                }
                let m = &sc.meshes[h.geom_id as usize];
                let p = hit_point(&m.positions, &m.triangles, &h);
                let d = ray.dir.normalize();
                let front = h.normal.dot(d) < 0.0;
                let ng = facing_normal(&ray, &h);
                let eta = if front { 1.0 / 1.5 } else { 1.5 };
                let Some(t) = refract(d, ng, eta) else {
                    return f64::NAN;
                };
                ray = whitted::Ray::new(
                    whitted::shading::offset_ray_origin(
                        p,
                        -ng,
                        offset_distance_of(&m.positions, &m.triangles, &h, ng),
                    ),
                    t,
                );
            }
            let out = ray.dir.as_dvec3().normalize();
            out.angle_between(first_dir.as_dvec3()).to_degrees()
        };
        let one = exit_angle(vec![mesh("block", &block, 0)]);
        let two = exit_angle(vec![mesh("left", &left, 0), mesh("right", &right, 0)]);
        // The two tie outcomes for this ray: every face is x = const and the ray goes +x,
        // so each bends it about the normal −x; the first cube's face reported at x = 0 is
        // glass to air and the second's is skipped (η: 1/1.5, 1.5, 1.5), or the second's
        // is reported as air to glass (1/1.5, 1/1.5, 1.5). 18.59° and 10.53° at 30°.
        let outcome = |etas: [f32; 3]| {
            let d = etas.iter().fold(first_dir, |d, &eta| {
                refract(d, -Vec3::X, eta).expect("no TIR at these angles")
            });
            d.as_dvec3()
                .normalize()
                .angle_between(first_dir.as_dvec3())
                .to_degrees()
        };
        let (skip, enter) = (
            outcome([1.0 / 1.5, 1.5, 1.5]),
            outcome([1.0 / 1.5, 1.0 / 1.5, 1.5]),
        );
        report(
            "6 touching faces",
            &format!("two cubes vs one block{}", place.how),
            b.label,
            place.magnitude,
            usize::from(two > 1e-3),
            1,
            &format!("exit deviation: one block {one:.2e}°, touching pair {two:.2}°"),
        );
        // One of the two tie outcomes described above, nothing else.
        assert!(
            (two - skip).abs() < 0.01 || (two - enter).abs() < 0.01,
            "{} {place:?}: {two} (ties give {skip} or {enter})",
            b.label
        );
        // One block: the exit is parallel to the entry (refraction in and out at parallel
        // faces), to f32 rounding.
        assert!(one < 1e-3, "{}: {one}", b.label);
        let sc = translated(
            in_emitter(
                eye,
                eye + dir,
                8,
                8,
                5.0,
                vec![glass(1.5, 0.9, 0.1)],
                vec![mesh("left", &left, 0), mesh("right", &right, 0)],
            ),
            at,
        );
        assert_energy(&render_on(&sc, &b), b.label);
    }
}
