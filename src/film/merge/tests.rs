//! Unit tests of `film::merge`.
use super::*;

#[test]
fn ranges_are_compact() {
    assert_eq!(ranges(&[1, 3, 4, 5, 9]), "1, 3-5, 9");
    assert_eq!(ranges(&[0]), "0");
    let many: Vec<u32> = (0..40).map(|i| i * 2).collect();
    assert!(
        ranges(&many).ends_with("and 28 more runs"),
        "{}",
        ranges(&many)
    );
}

#[test]
fn coverage_marks_and_finds_overlaps_across_words() {
    let grid = TileGrid::new(130, 3, 16);
    let mut c = Coverage::new(&grid);
    assert!(c.mark(&PixelRect::new(0, 0, 70, 3)));
    assert!(!c.full(&grid.image()));
    assert!(c.mark(&PixelRect::new(70, 0, 130, 2)));
    assert!(
        !c.mark(&PixelRect::new(129, 1, 130, 2)),
        "pixel 129,1 is marked twice"
    );
    assert!(!c.full(&grid.image()));
    assert!(c.mark(&PixelRect::new(70, 2, 130, 3)));
    assert!(c.full(&grid.image()));
    assert!(c.full(&PixelRect::new(60, 0, 70, 3)));
}

#[test]
fn settings_differences_name_the_keys() {
    assert_eq!(
        settings_differences("spp=4 depth=5 seed=0", "spp=16 depth=5 seed=1"),
        "seed 0 against 1, spp 4 against 16"
    );
}
