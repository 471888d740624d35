//! Finds the installed Embree 4, checks its version, tells the linker where it is, and
//! generates (with bindgen, from the *installed* headers) every struct that Embree reads
//! or writes during a query.
//!
//! Why the structs are generated here and not taken from `embree4-sys`: that crate's
//! bindings come from Embree 4.2.0 headers bundled in the crate. Embree 4.3 appended
//! `instPrimID` to `RTCHit`, the packet hit structs and `RTCRayQueryContext`, and writes it on
//! every hit, so using the crate's 80-byte `RTCRayHit` with a 4.3 library is a buffer overflow.
//! The structs generated here have exactly the installed headers' layout; bindgen's own layout
//! assertions make the build fail if Rust's layout ever disagrees with clang's reading of
//! those headers.

use std::env;
use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

/// Where an Embree 4 installation lives.
struct Embree {
    include_dir: PathBuf,
    lib_dir: PathBuf,
    version: (u32, u32, u32),
    from_env: bool,
}

/// Stops the build with one clear message instead of a wall of linker errors.
///
/// `cargo::error` (Cargo 1.84 and later; our `rust-version` is 1.85) makes Cargo print the
/// message once and fail the build (exit status 101). The script itself then exits with 0 on
/// purpose: a panic or a non-zero exit would make Cargo also dump the script's whole stdout,
/// repeating the message, and a panic adds a backtrace under `RUST_BACKTRACE=1`.
fn fail(msg: &str) -> ! {
    // One line: Cargo reads a directive up to the end of the line.
    println!("cargo::error={}", msg.replace('\n', " "));
    std::process::exit(0);
}

fn read_version(config_h: &Path) -> Option<(u32, u32, u32)> {
    let text = fs::read_to_string(config_h).ok()?;
    let field = |name: &str| -> Option<u32> {
        text.lines().find_map(|l| {
            let rest = l.trim().strip_prefix("#define ")?.strip_prefix(name)?;
            rest.trim().parse().ok()
        })
    };
    Some((
        field("RTC_VERSION_MAJOR")?,
        field("RTC_VERSION_MINOR")?,
        field("RTC_VERSION_PATCH")?,
    ))
}

fn find_lib_dir(candidates: &[PathBuf]) -> Option<PathBuf> {
    candidates
        .iter()
        .find(|d| d.join("libembree4.so").exists() || d.join("libembree4.so.4").exists())
        .cloned()
}

fn find_embree() -> Embree {
    let arch = env::var("CARGO_CFG_TARGET_ARCH").unwrap_or_else(|_| "x86_64".into());
    let multiarch = format!("{arch}-linux-gnu");

    // EMBREE_DIR, when set and not empty, is the only place looked at: a wrong path must fail
    // loudly rather than fall back to a system Embree the user did not ask for. An empty value
    // (`EMBREE_DIR= cargo build`) counts as unset instead of meaning the package folder.
    if let Some(dir) = env::var_os("EMBREE_DIR")
        .filter(|d| !d.is_empty())
        .map(PathBuf::from)
    {
        let include_dir = dir.join("include");
        let config = include_dir.join("embree4/rtcore_config.h");
        let Some(version) = read_version(&config) else {
            fail(&format!(
                "EMBREE_DIR={} does not hold an Embree 4 installation: {} is missing or has no \
                 RTC_VERSION_* lines. Point EMBREE_DIR at a folder with include/embree4/ and \
                 lib/libembree4.so, or unset it and run scripts/install-deps.",
                dir.display(),
                config.display()
            ))
        };
        let libs = [
            dir.join("lib"),
            dir.join("lib64"),
            dir.join("lib").join(&multiarch),
        ];
        let Some(lib_dir) = find_lib_dir(&libs) else {
            fail(&format!(
                "EMBREE_DIR={} has Embree 4 headers but no libembree4.so in lib/, lib64/ or \
                 lib/{multiarch}/. Point EMBREE_DIR at a complete Embree 4 installation, or unset \
                 it and run scripts/install-deps.",
                dir.display()
            ))
        };
        return Embree {
            include_dir,
            lib_dir,
            version,
            from_env: true,
        };
    }

    for prefix in ["/usr", "/usr/local"] {
        let include_dir = Path::new(prefix).join("include");
        let Some(version) = read_version(&include_dir.join("embree4/rtcore_config.h")) else {
            continue;
        };
        let libs = [
            Path::new(prefix).join("lib").join(&multiarch),
            Path::new(prefix).join("lib64"),
            Path::new(prefix).join("lib"),
        ];
        if let Some(lib_dir) = find_lib_dir(&libs) {
            return Embree {
                include_dir,
                lib_dir,
                version,
                from_env: false,
            };
        }
    }
    fail(
        "Embree 4 was not found: EMBREE_DIR is not set, and neither /usr nor /usr/local has \
         include/embree4/rtcore_config.h and libembree4.so. Run `bash scripts/install-deps` \
         (Debian 12 or later), or set EMBREE_DIR to an Embree 4 installation (a folder with \
         include/embree4/ and lib/libembree4.so).",
    )
}

/// The structs Embree reads or writes during queries and builds: these must have the
/// installed layout. Everything else (handles, enums, functions) is taken from embree4-sys.
const LAYOUT_TYPES: &[&str] = &[
    "RTCRay",
    "RTCHit",
    "RTCRayHit",
    "RTCRay4",
    "RTCHit4",
    "RTCRayHit4",
    "RTCRay8",
    "RTCHit8",
    "RTCRayHit8",
    "RTCRay16",
    "RTCHit16",
    "RTCRayHit16",
    "RTCIntersectArguments",
    "RTCOccludedArguments",
    "RTCRayQueryContext",
    "RTCBounds",
];

fn main() {
    println!("cargo:rerun-if-env-changed=EMBREE_DIR");
    println!("cargo:rerun-if-changed=build.rs");

    let embree = find_embree();
    let (major, minor, patch) = embree.version;
    if major < 4 {
        fail(&format!(
            "Embree {major}.{minor}.{patch} found in {}, but whitted needs Embree 4.0 or later. \
             Run `bash scripts/install-deps`, or set EMBREE_DIR to an Embree 4 installation.",
            embree.include_dir.display()
        ));
    }
    let config_h = embree.include_dir.join("embree4/rtcore_config.h");
    println!("cargo:rerun-if-changed={}", config_h.display());
    println!(
        "cargo:rerun-if-changed={}",
        embree.include_dir.join("embree4/rtcore_ray.h").display()
    );
    println!(
        "cargo:rustc-link-search=native={}",
        embree.lib_dir.display()
    );
    println!("cargo:rustc-link-lib=dylib=embree4");
    if embree.from_env {
        // A private installation is not on the loader's path: record it in our binaries.
        println!(
            "cargo:rustc-link-arg=-Wl,-rpath,{}",
            embree.lib_dir.display()
        );
    }
    // `rtcGetDeviceLastErrorMessage` first appeared in Embree 4.3.
    println!("cargo::rustc-check-cfg=cfg(embree_last_error_message)");
    if (major, minor) >= (4, 3) {
        println!("cargo:rustc-cfg=embree_last_error_message");
    }
    println!("cargo:rustc-env=WHITTED_EMBREE_VERSION={major}.{minor}.{patch}");
    println!(
        "cargo:rustc-env=WHITTED_EMBREE_INCLUDE={}",
        embree.include_dir.display()
    );
    println!(
        "cargo:rustc-env=WHITTED_EMBREE_LIB={}",
        embree.lib_dir.display()
    );

    let mut builder = bindgen::Builder::default()
        .header_contents("whitted_embree.h", "#include <embree4/rtcore.h>\n")
        .clang_arg(format!("-I{}", embree.include_dir.display()))
        .allowlist_var("RTC_VERSION.*|RTC_MAX_INSTANCE_LEVEL_COUNT")
        .bitfield_enum("RTC.*Flags")
        .derive_default(true)
        .derive_debug(true)
        .layout_tests(true)
        .generate_comments(false);
    for ty in LAYOUT_TYPES {
        builder = builder.allowlist_type(ty);
    }
    let bindings = match builder.generate() {
        Ok(b) => b.to_string(),
        Err(e) => fail(&format!(
            "bindgen could not read the Embree headers in {}: {e}. bindgen needs libclang: run \
             `bash scripts/install-deps`.",
            embree.include_dir.display()
        )),
    };

    // bindgen writes `["Size of X"][size_of::<X>() - N]` and `["Offset of field: X::f"][... - N]`
    // assertions with clang's numbers for the installed headers. Collect them into a table
    // so that tests can compare against what the headers say.
    let mut sizes = Vec::new();
    let mut offsets = Vec::new();
    // rustfmt may wrap an assertion over two lines: join them first.
    let mut joined = Vec::new();
    let mut pending = String::new();
    for line in bindings.lines().map(str::trim) {
        if pending.is_empty() && !line.starts_with("[\"") {
            continue;
        }
        pending.push_str(line);
        if line.ends_with(';') {
            joined.push(std::mem::take(&mut pending));
        }
    }
    for line in &joined {
        let Some(rest) = line.strip_prefix("[\"") else {
            continue;
        };
        let Some((label, tail)) = rest.split_once("\"]") else {
            continue;
        };
        let Some(num) = tail
            .rsplit_once("- ")
            .and_then(|(_, n)| n.split("usize").next())
        else {
            continue;
        };
        let Ok(n) = num.trim().parse::<usize>() else {
            continue;
        };
        if let Some(ty) = label.strip_prefix("Size of ") {
            sizes.push((ty.to_string(), n));
        } else if let Some(field) = label.strip_prefix("Offset of field: ") {
            offsets.push((field.to_string(), n));
        }
    }
    for needed in [
        "RTCRayHit",
        "RTCRayHit16",
        "RTCHit",
        "RTCIntersectArguments",
    ] {
        if !sizes.iter().any(|(t, _)| t == needed) {
            fail(&format!(
                "bindgen produced no layout for {needed} from {}: the Embree headers are not \
                 what whitted expects",
                embree.include_dir.display()
            ));
        }
    }
    let mut table = String::from(
        "/// `(type, size in bytes)` as clang computed them from the installed Embree headers.\n\
         pub const HEADER_SIZES: &[(&str, usize)] = &[\n",
    );
    for (t, n) in &sizes {
        let _ = writeln!(table, "    ({t:?}, {n}),");
    }
    table.push_str(
        "];\n/// `(type::field, offset in bytes)` as clang computed them from the installed headers.\n\
         pub const HEADER_OFFSETS: &[(&str, usize)] = &[\n",
    );
    for (f, n) in &offsets {
        let _ = writeln!(table, "    ({f:?}, {n}),");
    }
    table.push_str("];\n");

    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    if let Err(e) = fs::write(out.join("embree_layout.rs"), bindings)
        .and_then(|()| fs::write(out.join("embree_header_layout.rs"), table))
    {
        fail(&format!(
            "could not write bindings to {}: {e}",
            out.display()
        ));
    }
}
