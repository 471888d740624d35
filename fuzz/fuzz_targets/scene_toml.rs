//! Fuzz target: arbitrary scene-file text through the TOML loader and validation.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| whitted_tools::fuzzing::scene_toml(data));
