//! A tile's memory is bounded whatever the depth and branching of its ray tree: waves are
//! traced in parts of at most `MAX_WAVE` rays, depth first, with a pixel's rays kept in one
//! part while they fit (so the image is the one a wave per depth gives, bit for bit), and the
//! shadow queue is traced in rounds past `MAX_SHADOW_PACKETS`. A tree too large to finish is
//! named before rendering and stays cancellable inside one tile.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::time::Duration;
use whitted::accel::{self, Backend, BackendKind, EmbreeOptions};
use whitted::integrator::{Effects, Scratch, Settings, Tile, TileIntegrator, TileOutput, MAX_WAVE};
use whitted::scene::{load_str, Scene};

/// Two nested boxes (the built-in unit block, scaled by 10 and by 20, centred on the eye)
/// of a material reflecting `kr` and transmitting `kt`, one light inside: almost every
/// reflected and refracted ray meets a wall again, so the tree grows with depth. A `w`×`h`
/// camera at `spp`.
fn block(kr: f32, kt: f32, depth: u32, min_weight: f32, w: u32, h: u32, spp: u32) -> Scene {
    let toml = format!(
        r#"
[camera]
position = [0, 0, 0]
look_at = [0.3, 0.2, -1]
width = {w}
height = {h}

[[lights]]
position = [1, 2, 1]
intensity = 30

[materials.glass]
kd = 0.2
kr = {kr}
kt = {kt}
ior = 1.5

[render]
spp = {spp}
max_depth = {depth}
min_weight = {min_weight}

[[meshes]]
file = "block.obj"
material = "glass"
transform = {{ scale = 10, translate = [0, -5, 0] }}

[[meshes]]
file = "block.obj"
material = "glass"
transform = {{ scale = 20, translate = [0, -10, 0] }}
"#
    );
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/builtin");
    load_str(&toml, &dir, "boxes.toml").unwrap().scene
}

#[test]
fn the_ray_tree_estimate_is_the_worst_case_tree() {
    let tree = |s: &Scene| Effects::analyse(s).ray_tree(s);
    // Both rays at every hit, no cutoff: a full binary tree of depth 64.
    let full = tree(&block(0.5, 0.5, 64, 0.0, 4, 4, 1));
    assert_eq!(full.rays_per_camera_ray, 2f64.powi(65) - 1.0);
    assert!(full.is_huge());
    assert_eq!(full.branching, vec!["glass".to_string()]);
    let s = block(0.5, 0.5, 64, 0.0, 4, 4, 1);
    assert!(full.warning(&s).contains("glass"), "{}", full.warning(&s));
    // k = 1 never falls below the cutoff: the same tree.
    assert_eq!(
        tree(&block(1.0, 1.0, 64, 1e-3, 4, 4, 1)).rays_per_camera_ray,
        2f64.powi(65) - 1.0
    );
    // Weight 0.5^d: a ray at depth d spawns while 0.5^(d+1) >= 1e-3, so for d <= 8: the
    // full tree of depth 9.
    let cut = tree(&block(0.5, 0.5, 64, 1e-3, 4, 4, 1));
    assert_eq!(cut.rays_per_camera_ray, 1023.0);
    assert!(!cut.is_huge());
    // A mirror alone never branches: one ray per level.
    let mirror = tree(&block(0.9, 0.0, 5, 1e-3, 4, 4, 1));
    assert_eq!(mirror.rays_per_camera_ray, 6.0);
    assert!(mirror.branching.is_empty());
}

/// Traces the whole image as one tile on `backend` with `settings`.
fn trace(s: &Scene, backend: Backend, settings: Settings) -> TileOutput {
    let a = accel::build(backend, &s.geometries()).unwrap();
    let fx = Effects::analyse(s);
    let it = TileIntegrator::new(s, a.as_ref(), &fx, settings).unwrap();
    let tile = Tile {
        x0: 0,
        y0: 0,
        w: s.camera.width,
        h: s.camera.height,
    };
    let mut out = TileOutput::default();
    assert!(it.trace_tile(tile, &mut Scratch::default(), &mut out, None));
    out
}

fn bits(out: &TileOutput) -> Vec<[u32; 3]> {
    out.radiance
        .iter()
        .map(|c| [c.x.to_bits(), c.y.to_bits(), c.z.to_bits()])
        .collect()
}

/// Settings that trace each depth as one wave and the shadow queue in one round.
fn unbounded_parts() -> Settings {
    Settings {
        max_wave: usize::MAX,
        max_shadow_packets: usize::MAX,
        ..Settings::default()
    }
}

/// Backends whose answer for a ray does not depend on the other rays of its packet: Embree's
/// default path switches between packet and single-ray traversal by how many lanes are
/// active, and its non-watertight test can then answer an edge case differently, so that
/// regrouping the rays into other parts may move a hit by an ulp there.
fn packet_independent() -> [Backend; 2] {
    [
        Backend {
            embree: EmbreeOptions {
                robust: true,
                ..Default::default()
            },
            ..Backend::default()
        },
        Backend::new(BackendKind::ObvhsBvh2),
    ]
}

#[test]
fn a_branching_tree_stays_within_its_bound_and_renders_the_same_image() {
    // Up to 2^11 - 1 rays per camera ray (each pixel's tree fits in a part), 48 pixels:
    // waves far past MAX_WAVE.
    let s = block(0.5, 0.5, 10, 0.0, 8, 6, 1);
    for backend in packet_independent() {
        let unbounded = trace(&s, backend, unbounded_parts());
        assert!(
            unbounded.peak_wave > 4 * MAX_WAVE,
            "the scene should outgrow a part: {} rays",
            unbounded.peak_wave
        );
        let bounded = trace(&s, backend, Settings::default());
        assert!(bounded.peak_wave <= MAX_WAVE, "{}", bounded.peak_wave);
        assert!(
            bounded.peak_pending <= 2 * MAX_WAVE * (s.render.max_depth as usize + 1),
            "{} rays waiting",
            bounded.peak_pending
        );
        // Every pixel's tree fits in a part: the same sums in the same order, bit for bit,
        // and the same rays.
        assert_eq!(bits(&bounded), bits(&unbounded), "{backend:?}");
        assert_eq!(bounded.counts, unbounded.counts, "{backend:?}");
    }
}

#[test]
fn parts_smaller_than_a_pixel_change_the_order_of_its_terms_only() {
    // 4 samples per pixel, depth 12: a pixel's tree outgrows a part of 37 rays, and the
    // shadow queue is traced every few packets. The same rays (every counter equal, so no
    // ray is lost or traced twice), and sums that differ by the order of their terms only:
    // a pixel's sum has up to 4 · (2^13 − 1) ≈ 3.3·10^4 terms of one sign, so reordering
    // them moves it by at most about n · 2^-24 ≈ 2e-3 of itself (1.3e-4 is what this scene
    // shows).
    let s = block(0.5, 0.5, 12, 0.0, 8, 6, 4);
    for backend in packet_independent() {
        let unbounded = trace(&s, backend, unbounded_parts());
        for settings in [
            Settings::default(),
            Settings {
                max_wave: 37,
                max_shadow_packets: 3,
                ..Settings::default()
            },
        ] {
            let parts = trace(&s, backend, settings);
            assert!(parts.peak_wave <= settings.max_wave);
            assert_eq!(parts.counts, unbounded.counts, "{backend:?}");
            for (i, (a, b)) in parts.radiance.iter().zip(&unbounded.radiance).enumerate() {
                let scale = a.abs().max(b.abs()).max_element().max(1e-30);
                assert!(
                    (*a - *b).abs().max_element() <= 2e-3 * scale,
                    "{backend:?}, pixel {i}: {a} against {b}"
                );
            }
        }
    }
}

#[test]
fn a_tree_that_never_ends_is_cancelled_inside_its_tile() {
    // 2^65 rays per camera ray: the tile would never finish.
    let s = Arc::new(block(0.5, 0.5, 64, 0.0, 2, 2, 1));
    let cancel = Arc::new(AtomicBool::new(false));
    let (tx, rx) = mpsc::channel();
    let (s2, c2) = (s.clone(), cancel.clone());
    std::thread::spawn(move || {
        let a = accel::build(Backend::default(), &s2.geometries()).unwrap();
        let fx = Effects::analyse(&s2);
        let it = TileIntegrator::new(&s2, a.as_ref(), &fx, Settings::default()).unwrap();
        let tile = Tile {
            x0: 0,
            y0: 0,
            w: 2,
            h: 2,
        };
        let mut out = TileOutput::default();
        let done = it.trace_tile(tile, &mut Scratch::default(), &mut out, Some(&c2));
        tx.send((done, out.peak_wave, out.peak_pending)).unwrap();
    });
    std::thread::sleep(Duration::from_millis(300));
    cancel.store(true, Ordering::Relaxed);
    // Not a timing assertion: a generous wait, so that a tile that ignores the flag fails
    // the test instead of hanging it.
    let (done, peak_wave, peak_pending) = rx
        .recv_timeout(Duration::from_secs(120))
        .expect("the tile did not stop after cancellation");
    assert!(
        !done,
        "a tile of 2^65 rays per camera ray cannot have finished"
    );
    assert!(peak_wave <= MAX_WAVE);
    assert!(peak_pending <= 2 * MAX_WAVE * 65);
}
