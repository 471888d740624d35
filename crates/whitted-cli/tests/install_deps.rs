//! `scripts/install-deps --chromium` in dry runs (`WHITTED_DEPS_DRY_RUN=1`: it prints the
//! commands that would change the system instead of running them), with apt's answer for
//! `chromium` given as a file (`WHITTED_DEPS_CHROMIUM_POLICY`), the way `apt-cache policy`
//! prints it on Debian 12 with the trixie suite pinned at 100:
//!
//! - a candidate of the system's own suites (priority 500) is installed by its exact version
//!   and never with `-t trixie`;
//! - a candidate that only the trixie pin offers (priority 100), or none, stops the script
//!   with a message, installing nothing;
//! - a browser already present (`WHITTED_CHROMIUM`) is left alone; an unknown flag is refused.
//!
//! The script reads the rest of the machine as it is (toolchain, Embree, Rust), so the tests
//! need Debian's apt tools; without them they skip with a note.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo() -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .canonicalize()
        .unwrap()
}

/// Whether Debian's apt tools are here (the script's Debian branch needs them).
fn have_apt() -> bool {
    let found = |tool: &str| {
        Command::new("sh")
            .args(["-c", &format!("command -v {tool}")])
            .output()
            .is_ok_and(|o| o.status.success())
    };
    let ok = found("apt-get") && found("dpkg");
    if !ok {
        eprintln!("skipped: install-deps' Debian branch needs apt-get and dpkg");
    }
    ok
}

/// A folder with a Debian 12 os-release and an /etc/apt whose bookworm source names a
/// mirror; `None` (after a note) without apt.
fn fake_system(name: &str) -> Option<PathBuf> {
    if !have_apt() {
        return None;
    }
    let d = std::env::temp_dir().join(format!("whitted-deps-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(d.join("apt/sources.list.d")).unwrap();
    std::fs::create_dir_all(d.join("apt/preferences.d")).unwrap();
    std::fs::write(d.join("os-release"), "ID=debian\nVERSION_ID=\"12\"\n").unwrap();
    std::fs::write(
        d.join("apt/sources.list.d/debian.sources"),
        "Types: deb\nURIs: http://mirror.invalid/debian\nSuites: bookworm bookworm-updates\nComponents: main\n",
    )
    .unwrap();
    Some(d)
}

/// Runs the script in a dry run with `policy` as apt's answer for chromium.
fn dry_run(sys: &Path, policy: &str, args: &[&str], env: &[(&str, &str)]) -> Output {
    let policy_file = sys.join("policy");
    std::fs::write(&policy_file, policy).unwrap();
    let mut cmd = Command::new("bash");
    cmd.arg(repo().join("scripts/install-deps"))
        .args(args)
        .env("WHITTED_DEPS_DRY_RUN", "1")
        .env("WHITTED_DEPS_OS_RELEASE", sys.join("os-release"))
        .env("WHITTED_DEPS_APT_ETC", sys.join("apt"))
        .env("WHITTED_DEPS_CHROMIUM_POLICY", &policy_file)
        .env("WHITTED_DEPS_ASSUME_MISSING", "chromium")
        .env_remove("WHITTED_CHROMIUM");
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.output().unwrap()
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

const BOOKWORM: &str = "chromium:
  Installed: (none)
  Candidate: 156.0.8078.149-1~deb12u1
  Version table:
     156.0.8078.149-1~deb12u1 500
        500 http://deb.debian.org/debian-security bookworm-security/main amd64 Packages
     156.0.8078.79-1~deb13u1 100
        100 http://deb.debian.org/debian trixie/main amd64 Packages
     150.0.7871.100-1~deb12u1 500
        500 http://deb.debian.org/debian bookworm/main amd64 Packages
";

const TRIXIE_ONLY: &str = "chromium:
  Installed: (none)
  Candidate: 156.0.8078.79-1~deb13u1
  Version table:
     156.0.8078.79-1~deb13u1 100
        100 http://deb.debian.org/debian trixie/main amd64 Packages
";

#[test]
fn chromium_comes_from_the_systems_own_suites() {
    let Some(sys) = fake_system("own") else {
        return;
    };
    let o = dry_run(&sys, BOOKWORM, &["--chromium"], &[]);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    let install: Vec<&str> = t
        .lines()
        .filter(|l| l.contains("would run: apt-get install"))
        .collect();
    let chromium: Vec<&&str> = install.iter().filter(|l| l.contains("chromium")).collect();
    assert_eq!(
        chromium,
        [&"install-deps: dry run: would run: apt-get install -y -q --no-install-recommends chromium=156.0.8078.149-1~deb12u1"],
        "{t}"
    );
    assert!(t.contains("priority 500"), "{t}");

    // Without --chromium the same machine installs no browser.
    let o = dry_run(&sys, BOOKWORM, &[], &[]);
    assert!(
        o.status.success() && !text(&o).contains("chromium"),
        "{}",
        text(&o)
    );
    let _ = std::fs::remove_dir_all(&sys);
}

#[test]
fn chromium_never_through_the_trixie_pin() {
    let Some(sys) = fake_system("pin") else {
        return;
    };
    for (policy, says) in [
        (TRIXIE_ONLY, "has priority 100"),
        (
            "chromium:\n  Installed: (none)\n  Candidate: (none)\n  Version table:\n",
            "no candidate for chromium",
        ),
    ] {
        let o = dry_run(&sys, policy, &["--chromium"], &[]);
        let t = text(&o);
        assert_eq!(o.status.code(), Some(1), "{t}");
        assert!(t.contains(says), "{t}");
        assert!(
            !t.contains("apt-get install -y -q --no-install-recommends chromium"),
            "{t}"
        );
    }
    let _ = std::fs::remove_dir_all(&sys);
}

#[test]
fn a_present_browser_is_left_alone() {
    let Some(sys) = fake_system("present") else {
        return;
    };
    let fake = sys.join("my-chrome");
    std::fs::write(&fake, "#!/bin/sh\necho 'My Chrome 1.0'\n").unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
    let fake_s = fake.to_str().unwrap();
    let o = dry_run(
        &sys,
        TRIXIE_ONLY,
        &["--chromium"],
        &[
            ("WHITTED_CHROMIUM", fake_s),
            ("WHITTED_DEPS_ASSUME_MISSING", ""),
        ],
    );
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(t.contains(&format!("Chromium {fake_s} is present")), "{t}");
    assert!(
        !t.contains("would run: apt-get install -y -q --no-install-recommends chromium"),
        "{t}"
    );

    let o = dry_run(&sys, BOOKWORM, &["--chrome"], &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).contains("unknown argument '--chrome' (accepted: --ospray, --chromium)"));
    let _ = std::fs::remove_dir_all(&sys);
}
