//! The shipped binary's tile loops stay in their instruction set. The integrator compiles its
//! tile loop once per vector width (`trace_avx512`, `trace_avx2`), with all the lane code
//! inlined into each copy. A function the compiler keeps out of line is compiled for baseline
//! x86-64 instead (SSE2, four lanes), whoever calls it: closures given to library helpers
//! (`bool::then`, `Option::map_or`, `Iterator::fold` over a range) and a local closure called
//! twice once put the reflection and refraction of every hit there, 4.9% of a frame's
//! profile, computing nothing the inlined code does not. This test disassembles the release
//! binary and lists every call out of either copy, direct, through the global offset table,
//! or as a tail jump; a callee that is not one of the expected ones fails it. It also checks
//! that the path `Isa::detected` picks asks the CPU for exactly the features each copy was
//! compiled with (the copy falls back to the baseline one, silently, when one is missing).
//!
//! It needs `objdump` (GNU binutils, installed with the C toolchain that links Rust programs:
//! `apt-get install binutils`) and an optimised build: it runs under `cargo test --release`,
//! the README's test command, and is ignored (and listed so) in unoptimised builds, which
//! inline little.

use std::collections::HashMap;
use std::process::Command;
use whitted::integrator::Isa;

/// Callees a tile loop may call out of line, by a part of their symbols' names. First the
/// scalar and double-precision work kept out of the lane code: resolving shadow rays,
/// texture lookups, AOVs, the double-precision lights, splitting a wave, the rare
/// saturation of non-finite light and the intersector's timing. Then the standard library's
/// cold paths: growing and freeing vectors, dropping, panics and unwinding.
const ALLOWED: &[&str] = &[
    "15resolve_shadows",
    "13texture_lanes",
    "11record_aovs",
    "13direct_double",
    "11split_parts",
    "21saturate_needed_lanes",
    "7Instant3now",
    "7Instant7elapsed",
    "do_reserve_and_handle",
    "8grow_one",
    "12handle_error",
    "___rust_alloc",
    "___rust_dealloc",
    "___rust_no_alloc_shim",
    "drop_in_place",
    "9drop_slow",
    "4core9panicking",
    "16slice_index_fail",
    "13expect_failed",
    "_Unwind_Resume",
];

/// The tile loop copies, by the start of their symbols' names (`multiversion` names each
/// copy after the features it is compiled with: `trace_avx2_<features>_version`), and the
/// features `Isa` asks the CPU for before taking each.
fn loops() -> [(&'static str, &'static [&'static str]); 2] {
    [
        ("trace_avx512_", Isa::AVX512_FEATURES),
        ("trace_avx2_", Isa::AVX2_FEATURES),
    ]
}

fn objdump(args: &[&str], binary: &str) -> String {
    let out = Command::new("objdump")
        .args(args)
        .arg(binary)
        .output()
        .unwrap_or_else(|e| {
            panic!("objdump could not run ({e}): install GNU binutils (apt-get install binutils)")
        });
    assert!(out.status.success(), "objdump {args:?} {binary} failed");
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// A function's start, `<address> <symbol>:`.
fn function_start(line: &str) -> Option<(u64, &str)> {
    let (addr, rest) = line.split_once(" <")?;
    let name = rest.strip_suffix(">:")?;
    Some((u64::from_str_radix(addr, 16).ok()?, name))
}

/// The callee of a `call` (or `callq`, with or without `addr32`) or of a jump to another
/// function's start, as objdump prints it: `<symbol>`, `*<register or memory>` with the
/// slot's address after `#` for the global offset table, or `None` when the instruction is
/// neither.
fn callee(line: &str) -> Option<(&str, bool)> {
    let (_, insn) = line.split_once(":\t")?;
    let mut words = insn
        .split_whitespace()
        .skip_while(|w| *w == "addr32" || *w == "notrack");
    let mnemonic = words.next()?;
    let is_call = matches!(mnemonic, "call" | "callq");
    let is_jump = matches!(mnemonic, "jmp" | "jmpq");
    if !(is_call || is_jump) {
        return None;
    }
    let rest = insn[insn.find(mnemonic)? + mnemonic.len()..].trim();
    Some((rest, is_call))
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "needs an optimised build: cargo test --release (the README's test command)"
)]
fn the_tile_loops_call_nothing_out_of_line_but_the_expected_functions() {
    let binary = env!("CARGO_BIN_EXE_whitted");
    let text = objdump(&["-d", "--no-show-raw-insn"], binary);
    // The global offset table: slot → function address (for our own functions, a relative
    // relocation) or symbol (for the C library's and Embree's).
    let mut slots: HashMap<u64, Result<u64, String>> = HashMap::new();
    for line in objdump(&["-R"], binary).lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        let [slot, kind, value] = f[..] else { continue };
        let Ok(slot) = u64::from_str_radix(slot, 16) else {
            continue;
        };
        match kind {
            "R_X86_64_RELATIVE" => {
                let addend = value.rsplit('+').next().unwrap_or(value);
                if let Ok(a) = u64::from_str_radix(addend.trim_start_matches("0x"), 16) {
                    slots.insert(slot, Ok(a));
                }
            }
            "R_X86_64_GLOB_DAT" | "R_X86_64_JUMP_SLOT" => {
                slots.insert(slot, Err(value.to_string()));
            }
            _ => {}
        }
    }
    let starts: HashMap<u64, &str> = text.lines().filter_map(function_start).collect();

    let loops = loops();
    let mut seen = [false; 2];
    let mut current: Option<(usize, &str)> = None;
    let mut strays = Vec::new();
    for line in text.lines() {
        if let Some((_, name)) = function_start(line) {
            current = loops
                .iter()
                // Each also has a `default_version`, the baseline fallback: not lane code.
                .position(|(prefix, _)| {
                    name.contains(prefix)
                        && name.contains("_version")
                        && !name.contains("_default_version")
                })
                .map(|k| (k, name));
            if let Some((k, name)) = current {
                seen[k] = true;
                // The copy's features, from its name, against what `Isa` detects.
                let (prefix, wanted) = loops[k];
                let from = name.find(prefix).unwrap() + prefix.len();
                let features = &name[from..name.find("_version").unwrap()];
                assert_eq!(
                    features,
                    wanted.join("_"),
                    "{name} is compiled for other features than `Isa` asks the CPU for"
                );
            }
            continue;
        }
        let Some((k, this)) = current else { continue };
        let Some((target, is_call)) = callee(line) else {
            continue;
        };
        let name: String = if let Some(slot) = target.strip_prefix('*') {
            // Through memory: the global offset table when objdump names the slot after `#`;
            // otherwise a register or a vtable, the intersector's `dyn` calls.
            let Some((_, after)) = slot.split_once('#') else {
                continue;
            };
            let addr = after.split_whitespace().next().unwrap_or("");
            match u64::from_str_radix(addr, 16)
                .ok()
                .and_then(|a| slots.get(&a))
            {
                Some(Ok(f)) => match starts.get(f) {
                    Some(n) => n.to_string(),
                    None => format!("{f:#x}"),
                },
                // The C library and Embree: not compiled here.
                Some(Err(_)) => continue,
                None => format!("slot {addr}"),
            }
        } else {
            let Some(sym) = target.split_once('<').map(|(_, s)| s.trim_end_matches('>')) else {
                continue;
            };
            // A jump inside the function (`<symbol+offset>`) is not a call.
            if !is_call && (sym.contains('+') || sym == this) {
                continue;
            }
            if sym.contains("@plt") {
                continue;
            }
            sym.to_string()
        };
        if !ALLOWED.iter().any(|a| name.contains(a)) {
            strays.push(format!("{}: {name}", loops[k].0));
        }
    }
    for (k, s) in seen.iter().enumerate() {
        assert!(
            s,
            "no function named *{}*_version* in {binary} (renamed, or the binary stripped?)",
            loops[k].0
        );
    }
    strays.sort();
    strays.dedup();
    assert!(
        strays.is_empty(),
        "the tile loops call these out of line, where they are compiled for baseline x86-64 \
         (write lane code with `if`, `match` and `for` loops instead of closures, or add a \
         deliberate callee to ALLOWED):\n{}",
        strays.join("\n")
    );
}
