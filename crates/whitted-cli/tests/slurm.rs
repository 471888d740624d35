//! `scripts/slurm-render` on a real Slurm cluster: the one-node cluster of
//! `scripts/slurm-local` (its `slurm.conf` under `$WHITTED_SLURM_DIR`, default
//! `/var/tmp/whitted-slurm`).
//!
//! - Two shipped scenes, each in three parts as a job array with a dependent merge job: each
//!   merged frame is byte for byte the local `whitted render` of the same settings, and the
//!   report names every part's state, node, times and rays.
//! - One task killed on purpose (`scancel` of its index while it runs): the merge job fails,
//!   naming the missing part, and writes no frame; `--only` that part completes the frame,
//!   again byte for byte the local render.
//!
//! Without a cluster that answers, the tests skip with a note saying how to start one;
//! `WHITTED_REQUIRE_SLURM=1` (as `.ci/run` sets it, after `scripts/slurm-local up`) makes
//! that a failure. Images are small (96 × 64, 4 spp): the tests measure Slurm's scheduling,
//! not the renderer. Every wait polls with a generous time-out and, when it runs out, fails
//! with the queue, the jobs' logs and the daemons' logs.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

/// How long a batch of jobs may take before the test gives up (they take seconds).
const TIMEOUT: Duration = Duration::from_secs(300);

/// The render settings of every frame here.
const RENDER: &str = "--width 96 --height 64 --spp 4";

fn repo() -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .canonicalize()
        .unwrap()
}

/// The local cluster's folder.
fn slurm_dir() -> PathBuf {
    std::env::var_os("WHITTED_SLURM_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/var/tmp/whitted-slurm"))
}

/// The local cluster's `slurm.conf` when it takes jobs; `None` (after a note) when it does
/// not, or a panic under `WHITTED_REQUIRE_SLURM=1`.
fn cluster(test: &str) -> Option<PathBuf> {
    let status = Command::new(repo().join("scripts/slurm-local"))
        .arg("status")
        .env("WHITTED_SLURM_DIR", slurm_dir())
        .output();
    let (up, said) = match &status {
        Ok(o) => (
            o.status.success(),
            format!(
                "{}{}",
                String::from_utf8_lossy(&o.stdout),
                String::from_utf8_lossy(&o.stderr)
            ),
        ),
        Err(e) => (false, e.to_string()),
    };
    if up {
        return Some(slurm_dir().join("slurm.conf"));
    }
    let how = "start one with `scripts/slurm-local up` (as root; it installs Debian's slurm-wlm \
               and munge when missing) and stop it with `scripts/slurm-local down`";
    if std::env::var_os("WHITTED_REQUIRE_SLURM").is_some_and(|v| v == "1") {
        panic!(
            "WHITTED_REQUIRE_SLURM=1 but no Slurm cluster answers: {how}.\nscripts/slurm-local status said:\n{said}"
        );
    }
    eprintln!(
        "skipped {test}: no Slurm cluster answers ({}); {how}, or set WHITTED_REQUIRE_SLURM=1 to make this a failure",
        said.lines().filter(|l| l.contains("not running") || l.contains("no answer")).collect::<Vec<_>>().join("; ")
    );
    None
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("whitted-slurm-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs a Slurm command against the cluster.
fn slurm(conf: &Path, cmd: &str, args: &[&str]) -> Output {
    Command::new(cmd)
        .args(args)
        .env("SLURM_CONF", conf)
        .output()
        .unwrap_or_else(|e| panic!("{cmd}: {e}"))
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Jobs of a test, cancelled when it ends however it ends (a failed assertion must not leave
/// a task sleeping on the cluster).
struct Cleanup {
    conf: PathBuf,
    jobs: Vec<String>,
}

impl Drop for Cleanup {
    fn drop(&mut self) {
        if !self.jobs.is_empty() {
            let ids: Vec<&str> = self.jobs.iter().map(String::as_str).collect();
            let _ = slurm(&self.conf, "scancel", &ids);
        }
    }
}

/// `scripts/slurm-render ARGS` with `whitted` as the binary; the (array, merge) job ids of
/// each scene, in order (also recorded in `cleanup`).
fn slurm_render(
    conf: &Path,
    whitted: &Path,
    args: &[&str],
    cleanup: &mut Cleanup,
) -> Vec<(String, String)> {
    let o = Command::new(repo().join("scripts/slurm-render"))
        .args(args)
        .env("SLURM_CONF", conf)
        .env("WHITTED", whitted)
        .output()
        .unwrap();
    let out = text(&o);
    assert!(o.status.success(), "slurm-render {args:?} failed:\n{out}");
    // `<name>: array job A (parts ...), merge job M -> DIR`
    let jobs: Vec<(String, String)> = String::from_utf8_lossy(&o.stdout)
        .lines()
        .filter_map(|l| {
            let a = l.split("array job ").nth(1)?.split(' ').next()?.to_string();
            let m = l.split("merge job ").nth(1)?.split(' ').next()?.to_string();
            Some((a, m))
        })
        .collect();
    assert!(!jobs.is_empty(), "no job ids in:\n{out}");
    for (a, m) in &jobs {
        cleanup.jobs.extend([a.clone(), m.clone()]);
    }
    jobs
}

/// What to show when a wait runs out: the queue, the jobs, their logs, the daemons' logs.
fn diagnostics(conf: &Path, jobs: &[&str], dirs: &[&Path]) -> String {
    let mut s = String::new();
    s += &format!("squeue:\n{}\n", text(&slurm(conf, "squeue", &[])));
    for j in jobs {
        s += &format!(
            "scontrol show job {j}:\n{}\n",
            text(&slurm(conf, "scontrol", &["show", "job", j]))
        );
    }
    let tail = |p: &Path| {
        let t = std::fs::read_to_string(p).unwrap_or_default();
        let lines: Vec<&str> = t.lines().collect();
        lines[lines.len().saturating_sub(25)..].join("\n")
    };
    for d in dirs {
        for e in std::fs::read_dir(d.join("logs"))
            .into_iter()
            .flatten()
            .flatten()
        {
            s += &format!("== {}\n{}\n", e.path().display(), tail(&e.path()));
        }
    }
    for log in ["slurmctld.log", "slurmd.log"] {
        let p = slurm_dir().join("log").join(log);
        s += &format!("== {}\n{}\n", p.display(), tail(&p));
    }
    s
}

/// Polls until `done` holds, or fails after [`TIMEOUT`] with `what` and the diagnostics (and
/// cancels `jobs`, so that nothing is left running).
fn wait_until(
    conf: &Path,
    what: &str,
    jobs: &[&str],
    dirs: &[&Path],
    mut done: impl FnMut() -> bool,
) {
    let t0 = Instant::now();
    while !done() {
        if t0.elapsed() > TIMEOUT {
            let d = diagnostics(conf, jobs, dirs);
            let _ = slurm(conf, "scancel", jobs);
            panic!(
                "timed out after {}s waiting for {what}\n{d}",
                TIMEOUT.as_secs()
            );
        }
        std::thread::sleep(Duration::from_millis(300));
    }
}

/// Waits until none of `jobs` is pending or running.
fn wait_for_jobs(conf: &Path, jobs: &[&str], dirs: &[&Path]) {
    let ids = jobs.join(",");
    wait_until(conf, &format!("jobs {ids} to end"), jobs, dirs, || {
        let o = slurm(conf, "squeue", &["-h", "-j", &ids, "-o", "%i"]);
        o.status.success() && String::from_utf8_lossy(&o.stdout).trim().is_empty()
    });
}

/// A job's (or an array task's) state, as scontrol keeps it after the job ended.
fn job_state(conf: &Path, job: &str) -> String {
    job_field(conf, job, "JobState")
}

/// A field of `scontrol show job -o JOB` (`JobState`, `JobName`, ...).
fn job_field(conf: &Path, job: &str, field: &str) -> String {
    let o = slurm(conf, "scontrol", &["show", "job", "-o", job]);
    let key = format!("{field}=");
    text(&o)
        .split_whitespace()
        .find_map(|w| w.strip_prefix(key.as_str()))
        .unwrap_or("(unknown)")
        .to_string()
}

/// The local render of `scene` with [`RENDER`], as an EXR's bytes.
fn local_render(whitted: &Path, scene: &Path, out: &Path) -> Vec<u8> {
    let o = Command::new(whitted)
        .arg("render")
        .arg(scene)
        .args(RENDER.split(' '))
        .args(["-q", "-o"])
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    std::fs::read(out).unwrap()
}

fn whitted() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_whitted"))
}

#[test]
fn frames_rendered_as_job_arrays_are_byte_for_byte_the_local_renders() {
    let Some(conf) = cluster("frames_rendered_as_job_arrays_are_byte_for_byte_the_local_renders")
    else {
        return;
    };
    let d = tmp("frames");
    let out = d.join("out");
    let scenes = [
        repo().join("scenes/example.toml"),
        repo().join("scenes/builtin/cornell.toml"),
    ];
    let mut args = vec![
        scenes[0].to_str().unwrap(),
        scenes[1].to_str().unwrap(),
        "--parts",
        "3",
        "--out",
        out.to_str().unwrap(),
        "--render",
        RENDER,
        "--comment=whitted-test-comment",
    ];
    args.extend(["--", "--job-name=whitted-test"]);
    let mut cleanup = Cleanup {
        conf: conf.clone(),
        jobs: Vec::new(),
    };
    let jobs = slurm_render(&conf, &whitted(), &args, &mut cleanup);
    assert_eq!(jobs.len(), 2, "{jobs:?}");
    let dirs = [out.join("example"), out.join("cornell")];
    let dir_refs: Vec<&Path> = dirs.iter().map(PathBuf::as_path).collect();
    let all: Vec<&str> = jobs
        .iter()
        .flat_map(|(a, m)| [a.as_str(), m.as_str()])
        .collect();
    wait_for_jobs(&conf, &all, &dir_refs);
    for ((array, merge), (scene, dir)) in jobs.iter().zip(scenes.iter().zip(&dirs)) {
        let state = job_state(&conf, merge);
        let report = std::fs::read_to_string(dir.join("report.txt")).unwrap_or_default();
        assert_eq!(
            state,
            "COMPLETED",
            "merge job {merge} of {}:\n{report}\n{}",
            scene.display(),
            diagnostics(&conf, &[array, merge], &[dir])
        );
        // The sbatch options, `--name=value` and after `--`, reached both jobs.
        for job in [merge.clone(), format!("{array}_0")] {
            assert_eq!(job_field(&conf, &job, "JobName"), "whitted-test");
            assert_eq!(job_field(&conf, &job, "Comment"), "whitted-test-comment");
        }
        let local = local_render(&whitted(), scene, &d.join("local.exr"));
        let frame = std::fs::read(dir.join("frame.exr")).unwrap();
        assert!(
            frame == local,
            "{}: the frame merged on the cluster is not the local render",
            scene.display()
        );
        // The report: every part's task state and node, then the merge's per-part lines.
        for k in 0..3 {
            assert!(
                report.contains(&format!("part {k}/3    COMPLETED  node ")),
                "{report}"
            );
            assert!(
                report
                    .lines()
                    .any(|l| l.trim_start().starts_with(&format!("{k}/3 "))
                        && l.contains(&format!("part-{k}-of-3.exr"))),
                "{report}"
            );
        }
        assert!(
            report.contains("  rays ") && report.contains("summed over the parts"),
            "{report}"
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_killed_task_fails_the_merge_naming_its_part_and_only_completes_the_frame() {
    let Some(conf) =
        cluster("a_killed_task_fails_the_merge_naming_its_part_and_only_completes_the_frame")
    else {
        return;
    };
    let d = tmp("killed");
    let out = d.join("out");
    let dir = out.join("example");
    let scene = repo().join("scenes/example.toml");
    // Task 1 runs long enough to be killed while it runs: it says it started, then sleeps
    // (the other tasks render). Only the timing is the wrapper's; the pixels are whitted's.
    let started = d.join("task-1-started");
    let wrapper = d.join("whitted-wrapper");
    std::fs::write(
        &wrapper,
        format!(
            "#!/bin/bash\nif [ \"$1\" = render ] && [ \"${{SLURM_ARRAY_TASK_ID:-}}\" = 1 ]; then\n  touch '{}'\n  exec sleep 600\nfi\nexec '{}' \"$@\"\n",
            started.display(),
            whitted().display()
        ),
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&wrapper, std::fs::Permissions::from_mode(0o755)).unwrap();
    let args = [
        scene.to_str().unwrap(),
        "--parts",
        "3",
        "--out",
        out.to_str().unwrap(),
        "--render",
        RENDER,
    ];
    let mut cleanup = Cleanup {
        conf: conf.clone(),
        jobs: Vec::new(),
    };
    let jobs = slurm_render(&conf, &wrapper, &args, &mut cleanup);
    let (array, merge) = (&jobs[0].0, &jobs[0].1);
    let task = format!("{array}_1");
    wait_until(&conf, "task 1 to start", &[array, merge], &[&dir], || {
        started.exists()
    });
    wait_until(
        &conf,
        "task 1 to be running",
        &[array, merge],
        &[&dir],
        || job_state(&conf, &task) == "RUNNING",
    );
    let o = slurm(&conf, "scancel", &[&task]);
    assert!(o.status.success(), "scancel {task}: {}", text(&o));
    wait_for_jobs(&conf, &[array, merge], &[&dir]);
    assert_eq!(job_state(&conf, &task), "CANCELLED");
    assert_eq!(
        job_state(&conf, merge),
        "FAILED",
        "{}",
        diagnostics(&conf, &[array, merge], &[&dir])
    );
    let report = std::fs::read_to_string(dir.join("report.txt")).unwrap();
    assert!(report.contains("part 1/3    CANCELLED"), "{report}");
    assert!(
        report.contains("missing part 1 of 3") && report.contains("--part 1/3"),
        "{report}"
    );
    let merge_log =
        std::fs::read_to_string(dir.join("logs").join(format!("merge-{merge}.out"))).unwrap();
    assert!(
        merge_log.contains("error: missing part 1 of 3"),
        "{merge_log}"
    );
    assert!(
        !dir.join("frame.exr").exists(),
        "a frame was written without part 1"
    );
    assert!(!dir.join("part-1-of-3.exr").exists());

    // Part 1 again, on its own, and a new merge.
    let mut again = args.to_vec();
    again.extend(["--only", "1"]);
    let jobs = slurm_render(&conf, &whitted(), &again, &mut cleanup);
    let (array, merge) = (&jobs[0].0, &jobs[0].1);
    wait_for_jobs(&conf, &[array, merge], &[&dir]);
    assert_eq!(
        job_state(&conf, merge),
        "COMPLETED",
        "{}",
        diagnostics(&conf, &[array, merge], &[&dir])
    );
    let local = local_render(&whitted(), &scene, &d.join("local.exr"));
    assert!(
        std::fs::read(dir.join("frame.exr")).unwrap() == local,
        "the frame completed with --only is not the local render"
    );
    let report = std::fs::read_to_string(dir.join("report.txt")).unwrap();
    assert!(
        report.contains("part 1/3    COMPLETED") && report.contains("rendered parts 1"),
        "{report}"
    );
    let _ = std::fs::remove_dir_all(&d);
}
