//! Parts of a frame put together are the frame, bit for bit: every backend, splits `K/N` for
//! N = 1, N that does not divide the tile count, N equal to it and larger than it (empty
//! parts), crops that cut tiles, a split mixed with crops; with the AOV layers, sampled area
//! lights and f64 shading. Each part is rendered on its own, written as a part file, read back
//! by the merge, and the merged frame's EXR is compared byte for byte with the EXR of the
//! whole-frame render (and its PNG with the whole render's PNG). The merge's refusals are in
//! `crates/whitted-cli/tests/parts.rs`, through the command line.

use std::path::{Path, PathBuf};
use whitted::accel::{self, Backend, BackendKind, Intersector};
use whitted::film::{self, Part, PartHeader, PartKind, PartTimes, PixelRect};
use whitted::render::{self, RenderOptions};
use whitted::scene::Scene;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("whitted-parts-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `scenes/example.toml` (every kind of material and light, no shared meshes) at `w × h`.
fn example(w: u32, h: u32) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/example.toml");
    let mut s = whitted::scene::load(&path).expect("example scene").scene;
    s.camera.width = w;
    s.camera.height = h;
    s.render.spp = 4;
    s
}

/// Renders part `kind` and writes it to `dir`, returning the file.
fn write_part(
    scene: &Scene,
    accel: &dyn Intersector,
    opts: &RenderOptions<'_>,
    kind: PartKind,
    path: PathBuf,
) -> (PathBuf, Part) {
    let out = render::render_part(scene, accel, opts, kind).expect("part renders");
    assert!(out.output.complete());
    let fp = render::fingerprint(scene, opts);
    let header = PartHeader {
        frame: fp.frame_id(),
        settings: fp.settings_text,
        grid: out.part.grid(),
        kind,
        aovs: opts.aovs,
        exposure: scene.render.exposure,
        counts: out.output.counts.clone(),
        times: PartTimes {
            render: out.output.render_time,
            ..PartTimes::default()
        },
        host: "test".into(),
    };
    out.output
        .film
        .write_part(&path, &header, &out.part)
        .expect("part written");
    (path, out.part)
}

/// The whole frame's EXR and PNG bytes and ray counts.
fn whole(
    scene: &Scene,
    accel: &dyn Intersector,
    opts: &RenderOptions<'_>,
    dir: &Path,
) -> (Vec<u8>, Vec<u8>, whitted::integrator::RayCounts) {
    let out = render::render(scene, accel, opts).unwrap();
    let id = render::fingerprint(scene, opts).frame_id();
    let (exr, png) = (dir.join("whole.exr"), dir.join("whole.png"));
    out.film
        .write_frame(&exr, scene.render.exposure, id)
        .unwrap();
    out.film
        .write_frame(&png, scene.render.exposure, id)
        .unwrap();
    (
        std::fs::read(exr).unwrap(),
        std::fs::read(png).unwrap(),
        out.counts,
    )
}

/// Merges `parts` and writes the frame as EXR and PNG; their bytes and the merged counts.
fn merged(parts: &[PathBuf], dir: &Path) -> (Vec<u8>, Vec<u8>, whitted::integrator::RayCounts) {
    let m = film::merge(parts).unwrap_or_else(|e| panic!("merge: {e}"));
    let (exr, png) = (dir.join("merged.exr"), dir.join("merged.png"));
    m.film.write_frame(&exr, m.exposure, m.frame).unwrap();
    m.film.write_frame(&png, m.exposure, m.frame).unwrap();
    (
        std::fs::read(exr).unwrap(),
        std::fs::read(png).unwrap(),
        m.counts,
    )
}

/// Splits into `n` parts for each `n`, merged, against the whole frame.
fn check_splits(
    scene: &Scene,
    accel: &dyn Intersector,
    opts: &RenderOptions<'_>,
    ns: &[u32],
    label: &str,
) {
    let dir = tmp(label);
    let (exr, png, counts) = whole(scene, accel, opts, &dir);
    let tiles = render::grid(scene, opts).count();
    for &n in ns {
        let mut files = Vec::new();
        let mut empty = 0;
        // Written in reverse order: the merge does not depend on the order given.
        for k in (0..n).rev() {
            let (f, part) = write_part(
                scene,
                accel,
                opts,
                PartKind::Split { index: k, count: n },
                dir.join(format!("part-{k}-of-{n}.exr")),
            );
            empty += part.is_empty() as usize;
            files.push(f);
        }
        assert_eq!(
            empty,
            (n as usize).saturating_sub(tiles),
            "{label}: empty parts of {n}"
        );
        let (m_exr, m_png, m_counts) = merged(&files, &dir);
        assert!(
            m_exr == exr,
            "{label}: the EXR merged from {n} parts differs from the whole render's"
        );
        assert!(
            m_png == png,
            "{label}: the PNG merged from {n} parts differs from the whole render's"
        );
        assert_eq!(
            m_counts, counts,
            "{label}: the rays of {n} parts do not add up to the frame's"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn splits_merge_into_the_whole_frame_byte_for_byte_on_every_backend() {
    // 100 × 70 with 16-pixel tiles: 7 × 5 = 35 tiles (the last column and row narrower);
    // 3 and 6 do not divide 35, 40 leaves 5 parts empty.
    let scene = example(100, 70);
    let opts = RenderOptions::default();
    assert_eq!(render::grid(&scene, &opts).count(), 35);
    for kind in BackendKind::ALL {
        let backend = Backend::new(kind);
        let accel = accel::build(backend, &scene.geometries()).unwrap();
        check_splits(
            &scene,
            accel.as_ref(),
            &opts,
            &[1, 2, 3, 6, 35, 40],
            &backend.label(),
        );
    }
}

#[test]
fn splits_merge_exactly_with_layers_area_lights_f64_and_other_tiles() {
    let mut scene = example(90, 50);
    scene.render.area_lights = whitted::scene::AreaLightMode::Sampled;
    scene.render.area_light_samples = 4;
    scene.render.precision = whitted::scene::Precision::F64;
    scene.render.exposure = 0.5;
    let accel = accel::build(scene.render.backend, &scene.geometries()).unwrap();
    let opts = RenderOptions {
        aovs: true,
        ..RenderOptions::default()
    };
    check_splits(&scene, accel.as_ref(), &opts, &[1, 4, 7], "aovs-area-f64");
    // Another tile size is another grid: the parts follow it.
    let opts = RenderOptions {
        tile_size: 8,
        threads: Some(1),
        ..RenderOptions::default()
    };
    check_splits(&scene, accel.as_ref(), &opts, &[5, 100], "tile-8");
}

#[test]
fn crops_that_cut_tiles_and_a_split_mixed_with_crops_merge_exactly() {
    let scene = example(100, 70);
    let opts = RenderOptions::default();
    let accel = accel::build(scene.render.backend, &scene.geometries()).unwrap();
    let dir = tmp("crops");
    let (exr, png, _) = whole(&scene, accel.as_ref(), &opts, &dir);
    // Four rectangles meeting at (37, 23), inside tiles.
    let rects = [
        PixelRect::new(0, 0, 37, 23),
        PixelRect::new(37, 0, 100, 23),
        PixelRect::new(0, 23, 37, 70),
        PixelRect::new(37, 23, 100, 70),
    ];
    let files: Vec<PathBuf> = rects
        .iter()
        .enumerate()
        .map(|(i, r)| {
            write_part(
                &scene,
                accel.as_ref(),
                &opts,
                PartKind::Crop(*r),
                dir.join(format!("crop-{i}.exr")),
            )
            .0
        })
        .collect();
    let (m_exr, m_png, _) = merged(&files, &dir);
    assert!(
        m_exr == exr && m_png == png,
        "the crops' frame differs from the whole render's"
    );
    // Part 0/2, and part 1/2's pixels as crops of its rectangles.
    let half = |k| PartKind::Split { index: k, count: 2 };
    let (first, _) = write_part(
        &scene,
        accel.as_ref(),
        &opts,
        half(0),
        dir.join("half-0.exr"),
    );
    let second = Part::resolve(half(1), render::grid(&scene, &opts)).unwrap();
    let mut files = vec![first];
    for (i, r) in second.regions().iter().enumerate() {
        files.push(
            write_part(
                &scene,
                accel.as_ref(),
                &opts,
                PartKind::Crop(*r),
                dir.join(format!("rest-{i}.exr")),
            )
            .0,
        );
    }
    let (m_exr, _, _) = merged(&files, &dir);
    assert!(
        m_exr == exr,
        "part 0/2 with crops of part 1/2 differs from the whole render"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_part_file_holds_its_band_and_says_what_it_is() {
    let scene = example(100, 70);
    let opts = RenderOptions::default();
    let accel = accel::build(scene.render.backend, &scene.geometries()).unwrap();
    let dir = tmp("header");
    let kind = PartKind::Split { index: 1, count: 3 };
    let (path, part) = write_part(&scene, accel.as_ref(), &opts, kind, dir.join("p.exr"));
    let meta = exr::meta::MetaData::read_from_file(&path, true).unwrap();
    let h = &meta.headers[0];
    // The data window is the part's bounds inside the whole image's display window.
    let b = part.bounds().unwrap();
    assert_eq!(
        (
            h.own_attributes.layer_position.0,
            h.own_attributes.layer_position.1
        ),
        (b.x0 as i32, b.y0 as i32)
    );
    assert_eq!(
        (h.layer_size.0, h.layer_size.1),
        (b.width() as usize, b.height() as usize)
    );
    assert_eq!(h.shared_attributes.display_window.size.0, 100);
    assert_eq!(h.shared_attributes.display_window.size.1, 70);
    let text = |name: &str| match h.own_attributes.other.get(&exr::prelude::Text::from(name)) {
        Some(exr::meta::attribute::AttributeValue::Text(t)) => t.to_string(),
        other => panic!("{name}: {other:?}"),
    };
    let fp = render::fingerprint(&scene, &opts);
    assert_eq!(text("whitted:hash"), fp.frame_id().to_string());
    assert_eq!(text("whitted:part"), "1/3");
    assert_eq!(text("whitted:image"), "100x70");
    assert_eq!(text("whitted:pixels"), part.regions_text());
    assert!(text("whitted:rays").starts_with("camera="));
    assert!(text("whitted:settings").contains("spp=4"));
    // A whole frame carries the hash only.
    let out = render::render(&scene, accel.as_ref(), &opts).unwrap();
    out.film
        .write_frame(&dir.join("f.exr"), 0.0, fp.frame_id())
        .unwrap();
    let meta = exr::meta::MetaData::read_from_file(dir.join("f.exr"), true).unwrap();
    let names: Vec<String> = meta.headers[0]
        .own_attributes
        .other
        .keys()
        .map(|k| k.to_string())
        .collect();
    assert_eq!(names, ["whitted:hash"]);
    let _ = std::fs::remove_dir_all(&dir);
}
