//! The shipped binary's tile loops stay in their instruction set. The integrator compiles its
//! tile loop once per vector width (`trace_avx512`, `trace_avx2`), with all the lane code
//! inlined into each copy. A function the compiler keeps out of line is compiled for baseline
//! x86-64 instead (SSE2, four lanes), whoever calls it: a closure handed to a library helper
//! (`bool::then`, `Option::map_or`, `std::array::from_fn`, `Iterator::fold` over a range) once
//! put the reflection and refraction of every hit there, 5% of a frame, with nothing to show
//! for it but time. This test disassembles the release binary and lists every direct call out
//! of either copy; any callee that is not one of the deliberate ones fails it.
//!
//! It needs `objdump` (GNU binutils, installed with the C toolchain that links Rust programs:
//! `apt-get install binutils`) and an optimised build: `cargo test --release`, the README's
//! test command. Unoptimised builds inline little, so there it says so and checks nothing.

use std::process::Command;

/// Callees a tile loop may call out of line, by a part of their mangled name: the scalar
/// and double-precision work kept out of the lane code on purpose, the rare saturation of
/// non-finite light, and the standard library's cold paths (growing a vector, dropping a
/// wave, unwinding).
const ALLOWED: &[&str] = &[
    "15resolve_shadows",
    "21saturate_needed_lanes",
    "13direct_double",
    "13texture_lanes",
    "11record_aovs",
    "11split_parts",
    "drop_in_place",
    "do_reserve_and_handle",
    "_Unwind_Resume",
];

/// The tile loop copies, by a part of their symbols' names.
const LOOPS: &[&str] = &["trace_avx512_avx2", "trace_avx2_avx2"];

#[test]
fn the_tile_loops_call_nothing_out_of_line_but_the_deliberate_functions() {
    if cfg!(debug_assertions) {
        eprintln!(
            "lane_code: an unoptimised build inlines little; run `cargo test --release` \
             (the README's test command) to check the tile loops"
        );
        return;
    }
    let binary = env!("CARGO_BIN_EXE_whitted");
    let out = Command::new("objdump")
        .args(["-d", "--no-show-raw-insn", binary])
        .output()
        .unwrap_or_else(|e| {
            panic!("objdump could not run ({e}): install GNU binutils (apt-get install binutils)")
        });
    assert!(out.status.success(), "objdump -d {binary} failed");
    let text = String::from_utf8_lossy(&out.stdout);
    let mut current: Option<&str> = None;
    let mut seen = [false; LOOPS.len()];
    let mut strays = Vec::new();
    for line in text.lines() {
        // A function starts with `<address> <symbol>:`.
        if let Some(name) = line.strip_suffix(">:").and_then(|l| l.split_once(" <")) {
            current = LOOPS.iter().position(|l| name.1.contains(l)).map(|k| {
                seen[k] = true;
                LOOPS[k]
            });
            continue;
        }
        let Some(lp) = current else { continue };
        let Some((_, target)) = line.split_once("\tcall") else {
            continue;
        };
        let target = target.trim();
        // Indirect calls are the intersector's `dyn` calls and the C library's (through the
        // GOT): never lane code of ours.
        if target.starts_with('*') {
            continue;
        }
        if !ALLOWED.iter().any(|a| target.contains(a)) {
            strays.push(format!("{lp}: call {target}"));
        }
    }
    for (k, s) in seen.iter().enumerate() {
        assert!(
            s,
            "no function named *{}* in {binary}: the tile loop copies were renamed; update LOOPS",
            LOOPS[k]
        );
    }
    assert!(
        strays.is_empty(),
        "the tile loops call these out of line, compiled for baseline x86-64 (write the \
         lane code with `if`, `match` and `for` loops instead of closures given to library \
         helpers, or add a deliberate call to ALLOWED):\n{}",
        strays.join("\n")
    );
}
