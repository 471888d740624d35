//! Replays the fuzz corpus (`tests/fuzz_corpus/<target>/*`: seeds, and every input a fuzzer
//! run ever found to crash, hang or misbehave, copied there by `scripts/fuzz`) through the
//! same entry points the fuzz targets use, so fixed bugs stay fixed.

use std::path::Path;

fn replay(target: &str, f: fn(&[u8])) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fuzz_corpus")
        .join(target);
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).expect("the corpus folder exists") {
        let path = entry.unwrap().path();
        let data = std::fs::read(&path).unwrap();
        // A panic here names the file through the test's output.
        eprintln!("replaying {}", path.display());
        f(&data);
        n += 1;
    }
    assert!(n > 0, "no corpus files in {}", dir.display());
}

#[test]
fn scene_toml_corpus() {
    replay("scene_toml", whitted_tools::fuzzing::scene_toml);
}

#[test]
fn obj_mtl_corpus() {
    replay("obj_mtl", whitted_tools::fuzzing::obj_mtl);
}
