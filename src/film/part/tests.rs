//! Unit tests of `film::part`.
use super::*;

/// Every split of every grid covers every pixel once, with rectangles that are exactly
/// the pixels of its tiles, every `N`-th tile from `K`.
#[test]
fn splits_cover_the_image_once_with_their_tiles_pixels() {
    for (w, h, t) in [
        (1, 1, 16),
        (17, 5, 4),
        (64, 48, 16),
        (33, 47, 8),
        (5, 300, 7),
        (100, 70, 16),
    ] {
        let grid = TileGrid::new(w, h, t);
        for n in [1, 2, 3, 5, 7, grid.count() as u32, grid.count() as u32 + 3] {
            let mut seen = vec![0u32; (w * h) as usize];
            for k in 0..n {
                let part = Part::resolve(PartKind::Split { index: k, count: n }, grid).unwrap();
                assert!(part.tiles().iter().all(|&i| i % n as usize == k as usize));
                let tile_pixels: u64 = part.tiles().iter().map(|&i| grid.tile(i).area()).sum();
                assert_eq!(part.pixels(), tile_pixels, "{w}x{h}/{t} {k}/{n}");
                for r in part.regions() {
                    for y in r.y0..r.y1 {
                        for x in r.x0..r.x1 {
                            seen[(y * w + x) as usize] += 1;
                            let tile =
                                (y / t) as usize * grid.columns() as usize + (x / t) as usize;
                            assert!(part.tiles().contains(&tile));
                            assert!(part.contains(x, y));
                        }
                    }
                }
            }
            assert!(seen.iter().all(|&s| s == 1), "{w}x{h}/{t} in {n}");
        }
    }
}

#[test]
fn tiles_are_joined_into_few_rectangles() {
    let grid = TileGrid::new(100, 70, 16); // 7 x 5 tiles
    assert_eq!(Part::whole(grid).regions(), &[grid.image()]);
    // 8 columns, every other tile: 4 columns of the image.
    let even = TileGrid::new(128, 40, 16);
    let p = Part::resolve(PartKind::Split { index: 1, count: 2 }, even).unwrap();
    assert_eq!(p.regions().len(), 4);
    assert_eq!(p.regions()[0], PixelRect::new(16, 0, 32, 40));
    assert_eq!(p.tiles_text(), "every 2nd tile from tile 1 (12 of 24)");
    assert_eq!(ordinal(11), "11th");
    assert_eq!(ordinal(21), "21st");
    assert_eq!(ordinal(3), "3rd");
}

#[test]
fn part_sizes_differ_by_at_most_one_and_extra_parts_are_empty() {
    let grid = TileGrid::new(64, 64, 16); // 16 tiles
    let lens: Vec<usize> = (0..5).map(|k| grid.split(k, 5).len()).collect();
    assert_eq!(lens.iter().sum::<usize>(), 16);
    assert!(lens.iter().max().unwrap() - lens.iter().min().unwrap() <= 1);
    let empty = (0..20)
        .filter(|&k| {
            Part::resolve(
                PartKind::Split {
                    index: k,
                    count: 20,
                },
                grid,
            )
            .unwrap()
            .is_empty()
        })
        .count();
    assert_eq!(empty, 4);
}

#[test]
fn bad_parts_and_crops_are_refused_with_what_is_accepted() {
    let grid = TileGrid::new(64, 48, 16);
    let e = PartKind::parse_split("3/3").unwrap_err();
    assert!(e.to_string().contains("numbered 0 to 2"), "{e}");
    let e = PartKind::parse_split("0/0").unwrap_err();
    assert!(e.to_string().contains("at least 1"), "{e}");
    for s in ["3", "a/b", "-1/3", "1/3/4", ""] {
        assert!(
            matches!(PartKind::parse_split(s), Err(PartError::Syntax { .. })),
            "{s}"
        );
    }
    let crop = |s: &str| Part::resolve(PartKind::Crop(PixelRect::parse(s).unwrap()), grid);
    assert!(matches!(crop("10,10,10,20"), Err(PartError::EmptyCrop(_))));
    assert!(matches!(crop("10,10,5,20"), Err(PartError::EmptyCrop(_))));
    let e = crop("0,0,65,48").unwrap_err();
    assert!(e.to_string().contains("64x48"), "{e}");
    assert!(crop("0,0,64,48").is_ok());
    assert!(PixelRect::parse("1,2,3").is_err());
    // A crop traces the tiles it touches and delivers its own pixels.
    let p = crop("15,0,17,1").unwrap();
    assert_eq!(p.tiles(), &[0, 1]);
    assert_eq!(p.pixels(), 2);
}

#[test]
fn attributes_round_trip() {
    let id = FrameId {
        scene: 0x0123_4567_89ab_cdef,
        settings: 7,
    };
    assert_eq!(FrameId::parse(&id.to_string()), Some(id));
    assert_eq!(FrameId::parse("scene=1 settings=2"), None);
    for k in [
        PartKind::Split { index: 2, count: 9 },
        PartKind::Crop(PixelRect::new(1, 2, 3, 4)),
    ] {
        assert_eq!(PartKind::read_attribute(&k.attribute()), Ok(k));
    }
    let c = crate::integrator::RayCounts {
        camera: 1,
        camera_culled: 2,
        shadow: vec![3, 4],
        area_shadow: 5,
        reflection: 6,
        refraction: 7,
        total_internal_reflections: 8,
        cut_off: 9,
        nonfinite: 10,
    };
    assert_eq!(parse_rays(&rays_text(&c)), Some(c));
    let none = crate::integrator::RayCounts::new(0);
    assert_eq!(parse_rays(&rays_text(&none)), Some(none));
    assert_eq!(parse_rays("camera=1"), None);
}
