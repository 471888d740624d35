//! Fuzz target: arbitrary OBJ and MTL text (split at the first NUL) through tobj, the
//! project's checks, the backend build and a tiny render.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| whitted_tools::fuzzing::obj_mtl(data));
