//! What the tools report about the machine they measured on.

/// The CPU's model name from `/proc/cpuinfo`, if it says.
pub fn cpu_model() -> Option<String> {
    let info = std::fs::read_to_string("/proc/cpuinfo").ok()?;
    info.lines()
        .find(|l| l.starts_with("model name"))
        .and_then(|l| l.split(':').nth(1))
        .map(|s| s.trim().to_string())
}

/// The number of threads the machine runs at once (rayon's default pool size).
pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// One CPU cache as `/sys/devices/system/cpu/cpu0/cache/` describes it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Cache {
    /// 1, 2, 3, …
    pub level: u32,
    /// "Data", "Instruction" or "Unified".
    pub kind: String,
    /// Size in bytes.
    pub bytes: u64,
    /// How many logical CPUs share one instance of it.
    pub shared_by: usize,
}

impl Cache {
    /// "L2 2 MiB (per core)", "L3 480 MiB (shared by 2 CPUs)".
    pub fn describe(&self) -> String {
        let kind = match self.kind.as_str() {
            "Data" => "d",
            "Instruction" => "i",
            _ => "",
        };
        let share = match self.shared_by {
            0 | 1 => "per CPU".to_string(),
            n => format!("shared by {n} CPUs"),
        };
        format!("L{}{kind} {} ({share})", self.level, bytes_text(self.bytes))
    }

    /// Whether it holds data (a data or unified cache).
    pub fn holds_data(&self) -> bool {
        self.kind != "Instruction"
    }
}

/// `n` bytes as "48 KiB", "2 MiB", "480 MiB", "1.5 GiB".
pub fn bytes_text(n: u64) -> String {
    const UNITS: [&str; 4] = ["B", "KiB", "MiB", "GiB"];
    let mut v = n as f64;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < UNITS.len() {
        v /= 1024.0;
        u += 1;
    }
    if (v - v.round()).abs() < 0.05 {
        format!("{v:.0} {}", UNITS[u])
    } else {
        format!("{v:.1} {}", UNITS[u])
    }
}

/// A size as `/sys` writes it ("48K", "2048K", "491520K", "32M"), in bytes.
pub fn parse_cache_size(s: &str) -> Option<u64> {
    let s = s.trim();
    let (num, mult) = match s.chars().last()? {
        'K' | 'k' => (&s[..s.len() - 1], 1024),
        'M' | 'm' => (&s[..s.len() - 1], 1024 * 1024),
        'G' | 'g' => (&s[..s.len() - 1], 1024 * 1024 * 1024),
        _ => (s, 1),
    };
    num.trim().parse::<u64>().ok().map(|n| n * mult)
}

/// How many CPUs a `/sys` list such as "0-1", "0,2,4-7" or "3" names.
pub fn count_cpu_list(s: &str) -> usize {
    s.trim()
        .split(',')
        .filter(|p| !p.is_empty())
        .map(|p| match p.split_once('-') {
            Some((a, b)) => match (a.parse::<usize>(), b.parse::<usize>()) {
                (Ok(a), Ok(b)) if b >= a => b - a + 1,
                _ => 0,
            },
            None => usize::from(p.parse::<usize>().is_ok()),
        })
        .sum()
}

/// The caches of CPU 0 from `/sys/devices/system/cpu/cpu0/cache/index*`, by level (data
/// before instruction); empty where `/sys` does not say.
pub fn caches() -> Vec<Cache> {
    let dir = std::path::Path::new("/sys/devices/system/cpu/cpu0/cache");
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let read = |p: &std::path::Path, f: &str| std::fs::read_to_string(p.join(f)).ok();
    let mut v: Vec<Cache> = entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("index"))
        })
        .filter_map(|p| {
            Some(Cache {
                level: read(&p, "level")?.trim().parse().ok()?,
                kind: read(&p, "type")?.trim().to_string(),
                bytes: parse_cache_size(&read(&p, "size")?)?,
                shared_by: read(&p, "shared_cpu_list").map_or(1, |s| count_cpu_list(&s)),
            })
        })
        .collect();
    v.sort_by(|a, b| (a.level, &a.kind).cmp(&(b.level, &b.kind)));
    v
}

/// The largest data cache of each level above 1, ascending: the sizes a structure can
/// outgrow (L2, L3).
pub fn outer_caches(all: &[Cache]) -> Vec<Cache> {
    let mut v: Vec<Cache> = all
        .iter()
        .filter(|c| c.holds_data() && c.level >= 2)
        .cloned()
        .collect();
    v.sort_by_key(|c| (c.level, std::cmp::Reverse(c.bytes)));
    v.dedup_by_key(|c| c.level);
    v
}

/// The load averages over 1, 5 and 15 minutes from `/proc/loadavg` (what `uptime` prints).
pub fn load_average() -> Option<[f64; 3]> {
    let s = std::fs::read_to_string("/proc/loadavg").ok()?;
    let mut it = s.split_whitespace().map(|x| x.parse::<f64>().ok());
    Some([it.next()??, it.next()??, it.next()??])
}

/// A value in kB from `/proc/meminfo`-style text (`key` with its colon), in bytes.
fn kb_field(text: &str, key: &str) -> Option<u64> {
    text.lines()
        .find(|l| l.starts_with(key))
        .and_then(|l| l[key.len()..].split_whitespace().next())
        .and_then(|v| v.parse::<u64>().ok())
        .map(|kb| kb * 1024)
}

/// `MemAvailable` from `/proc/meminfo`: what can still be allocated without swapping, with
/// what every other process on the machine holds already taken off.
pub fn mem_available() -> Option<u64> {
    kb_field(
        &std::fs::read_to_string("/proc/meminfo").ok()?,
        "MemAvailable:",
    )
}

/// `MemTotal` from `/proc/meminfo`.
pub fn mem_total() -> Option<u64> {
    kb_field(&std::fs::read_to_string("/proc/meminfo").ok()?, "MemTotal:")
}

/// This process's resident set and its peak since the last [`reset_peak_rss`] (`VmRSS`,
/// `VmHWM` of `/proc/self/status`), in bytes.
pub fn rss() -> Option<(u64, u64)> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    Some((kb_field(&s, "VmRSS:")?, kb_field(&s, "VmHWM:")?))
}

/// Resets this process's peak resident set to the current one (`/proc/self/clear_refs`,
/// Linux 4.0 and later); whether it could.
pub fn reset_peak_rss() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// Per thread of this process, from `/proc/self/task/*/schedstat`: nanoseconds spent running
/// and nanoseconds spent runnable but waiting for a CPU (another process had it).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SchedStats {
    /// `(thread id, run ns, wait ns)`, by thread id.
    pub threads: Vec<(u32, u64, u64)>,
}

impl SchedStats {
    /// Running and waiting nanoseconds since `before`, over the threads alive now (those that
    /// started since count from zero; those that ended are gone from both).
    pub fn since(&self, before: &SchedStats) -> (u64, u64) {
        self.threads
            .iter()
            .fold((0, 0), |(r, w), &(tid, run, wait)| {
                let (r0, w0) = before
                    .threads
                    .binary_search_by_key(&tid, |t| t.0)
                    .map_or((0, 0), |k| (before.threads[k].1, before.threads[k].2));
                (r + run.saturating_sub(r0), w + wait.saturating_sub(w0))
            })
    }
}

/// This process's threads' scheduler statistics now; `None` where the kernel does not say.
pub fn sched_totals() -> Option<SchedStats> {
    let mut threads = Vec::new();
    for task in std::fs::read_dir("/proc/self/task").ok()?.flatten() {
        let Some(tid) = task
            .file_name()
            .to_str()
            .and_then(|t| t.parse::<u32>().ok())
        else {
            continue;
        };
        let Ok(text) = std::fs::read_to_string(task.path().join("schedstat")) else {
            continue; // the thread ended meanwhile
        };
        let mut it = text.split_whitespace().map(|v| v.parse::<u64>().ok());
        if let (Some(Some(run)), Some(Some(wait))) = (it.next(), it.next()) {
            threads.push((tid, run, wait));
        }
    }
    threads.sort_unstable();
    (!threads.is_empty()).then_some(SchedStats { threads })
}

/// Nanoseconds this process's threads waited for a CPU since `before` (a reading of
/// [`sched_totals`]), as a share of `threads · wall_seconds`: 0 when nothing else wanted our
/// cores, 0.5 when our threads got half of the time they asked for (more than 1 when more of
/// our threads were runnable than `threads`).
pub fn wait_share(before: Option<SchedStats>, wall_seconds: f64, threads: usize) -> Option<f64> {
    let (b, a) = (before?, sched_totals()?);
    let wait = a.since(&b).1 as f64 * 1e-9;
    (wall_seconds > 0.0).then(|| wait / (wall_seconds * threads.max(1) as f64))
}

/// Clock ticks of CPU time (`USER_HZ`, 100 per second on Linux) used so far by the whole
/// machine (every CPU's busy time in `/proc/stat`, the hypervisor's steal included) and by
/// this process (`/proc/self/stat`, threads that have ended included).
pub fn cpu_ticks() -> Option<(u64, u64)> {
    let stat = std::fs::read_to_string("/proc/stat").ok()?;
    let cpu: Vec<u64> = stat
        .lines()
        .next()?
        .split_whitespace()
        .skip(1)
        .filter_map(|v| v.parse().ok())
        .collect();
    // user nice system idle iowait irq softirq steal (guest time is inside user).
    let busy = [0, 1, 2, 5, 6, 7]
        .iter()
        .filter_map(|&i| cpu.get(i))
        .sum::<u64>();
    let me = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest: Vec<&str> = me.rsplit_once(')')?.1.split_whitespace().collect();
    // Fields after the command: state is field 3, utime 14 and stime 15.
    let (utime, stime): (u64, u64) = (rest.get(11)?.parse().ok()?, rest.get(12)?.parse().ok()?);
    Some((busy, utime + stime))
}

/// The CPU time other processes (and the hypervisor) took since `before` (a reading of
/// [`cpu_ticks`]), as a share of `threads · wall_seconds`: about what [`wait_share`] measures,
/// for work whose threads end before it can be read (a render's own pool). Tick-grained, so
/// only meaningful over a tenth of a second or more.
pub fn others_share(before: Option<(u64, u64)>, wall_seconds: f64, threads: usize) -> Option<f64> {
    let ((b_all, b_me), (a_all, a_me)) = (before?, cpu_ticks()?);
    let others = a_all
        .saturating_sub(b_all)
        .saturating_sub(a_me.saturating_sub(b_me));
    (wall_seconds > 0.0).then(|| others as f64 / 100.0 / (wall_seconds * threads.max(1) as f64))
}

/// The latency of one dependent load from a random walk over a buffer of `bytes` (one
/// pointer per 64-byte line, visited in one random cycle so that neither the prefetchers nor
/// the order help), in nanoseconds: what a traversal whose structure is that large pays per
/// node it cannot find in a nearer cache (TLB misses included, with this machine's pages).
/// `steps` loads are timed `walks` times after one untimed lap; the fastest walk counts (the
/// walk is the same every time, so anything slower was another process's doing).
pub fn load_latency_ns(bytes: usize, steps: usize, seed: u64, walks: usize) -> f64 {
    const LINE: usize = 64 / std::mem::size_of::<u64>();
    let lines = (bytes / 64).max(2);
    let mut next = vec![0u64; lines * LINE];
    // Sattolo's algorithm: a random permutation with a single cycle through every line.
    let mut order: Vec<u64> = (0..lines as u64).collect();
    let mut x = seed | 1;
    for i in (1..lines).rev() {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        let j = (x % i as u64) as usize;
        order.swap(i, j);
    }
    for i in 0..lines {
        next[order[i] as usize * LINE] = order[(i + 1) % lines] * LINE as u64;
    }
    let walk = |n: usize| {
        let mut p = 0usize;
        for _ in 0..n {
            p = next[p] as usize;
        }
        std::hint::black_box(p)
    };
    walk(lines.min(steps));
    (0..walks.max(1))
        .map(|_| {
            let t0 = std::time::Instant::now();
            walk(steps);
            t0.elapsed().as_secs_f64() * 1e9 / steps as f64
        })
        .fold(f64::INFINITY, f64::min)
}

/// [`load_latency_ns`] over buffers from 16 KiB to `max_bytes` in doubling steps (the
/// fastest of five walks of 2 million loads each): where the latency steps up is where a
/// structure of that size stops fitting a cache (or the TLB). Sizes that would leave less
/// than [`LATENCY_RESERVE`] of memory available are left out.
pub fn latency_profile(max_bytes: u64) -> Vec<(u64, f64)> {
    let mut out = Vec::new();
    let mut bytes: u64 = 16 << 10;
    while bytes <= max_bytes {
        if mem_available().is_some_and(|a| a < bytes + LATENCY_RESERVE) {
            break;
        }
        out.push((
            bytes,
            load_latency_ns(bytes as usize, 2_000_000, 0x9e37_79b9, 5),
        ));
        bytes *= 2;
    }
    out
}

/// The buffer sizes after which the latency of a [`latency_profile`] steps up by at least
/// `factor` at the next size: the largest buffers that still fit a level of the memory
/// hierarchy as this process sees it (on a shared or virtual machine, the last level can be
/// far smaller than the cache `/sys` names).
pub fn latency_steps(profile: &[(u64, f64)], factor: f64) -> Vec<u64> {
    profile
        .windows(2)
        .filter(|w| w[0].1 > 0.0 && w[1].1 >= factor * w[0].1)
        .map(|w| w[0].0)
        .collect()
}

/// Memory [`latency_profile`] leaves available.
pub const LATENCY_RESERVE: u64 = 2 << 30;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sys_formats_parse() {
        assert_eq!(parse_cache_size("48K"), Some(48 * 1024));
        assert_eq!(parse_cache_size("491520K\n"), Some(480 * 1024 * 1024));
        assert_eq!(parse_cache_size("32M"), Some(32 << 20));
        assert_eq!(parse_cache_size("x"), None);
        assert_eq!(count_cpu_list("0-1\n"), 2);
        assert_eq!(count_cpu_list("0,2,4-7"), 6);
        assert_eq!(count_cpu_list("3"), 1);
        assert_eq!(bytes_text(2048 * 1024), "2 MiB");
        assert_eq!(bytes_text(480 << 20), "480 MiB");
        assert_eq!(bytes_text(1536 << 20), "1.5 GiB");
        let text = "MemTotal:       24683540 kB\nMemAvailable:   24068932 kB\n";
        assert_eq!(kb_field(text, "MemAvailable:"), Some(24068932 * 1024));
        assert_eq!(kb_field(text, "Swap:"), None);
        let c = Cache {
            level: 3,
            kind: "Unified".into(),
            bytes: 480 << 20,
            shared_by: 2,
        };
        assert_eq!(c.describe(), "L3 480 MiB (shared by 2 CPUs)");
        let l1 = Cache {
            level: 1,
            kind: "Data".into(),
            bytes: 48 << 10,
            shared_by: 1,
        };
        let outer = outer_caches(&[l1.clone(), c.clone()]);
        assert_eq!(outer, vec![c]);
        assert_eq!(l1.describe(), "L1d 48 KiB (per CPU)");
    }

    #[test]
    fn this_machine_reports_what_linux_has() {
        // Everything here comes from /proc and /sys; on Linux it must be there.
        if cfg!(target_os = "linux") {
            assert!(load_average().is_some());
            assert!(mem_available().unwrap() <= mem_total().unwrap());
            let (now, peak) = rss().unwrap();
            assert!(now > 0 && peak >= now);
            let before = sched_totals().unwrap();
            let t0 = std::time::Instant::now();
            std::hint::black_box((0..30_000_000u64).fold(1u64, |a, b| a.wrapping_mul(b | 1)));
            let after = sched_totals().unwrap();
            let me = std::fs::read_to_string("/proc/thread-self/stat").unwrap();
            let me: u32 = me.split_whitespace().next().unwrap().parse().unwrap();
            assert!(after.threads.iter().any(|t| t.0 == me));
            let (run, _) = after.since(&before);
            assert!(run <= after.threads.iter().map(|t| t.1).sum::<u64>());
            let w = wait_share(Some(before), t0.elapsed().as_secs_f64(), 1).unwrap();
            assert!(w >= 0.0, "{w}");
            let (all, me) = cpu_ticks().unwrap();
            assert!(all >= me && me > 0, "{all} {me}");
            let t0 = std::time::Instant::now();
            let before = cpu_ticks();
            std::hint::black_box((0..30_000_000u64).fold(1u64, |a, b| a.wrapping_mul(b | 1)));
            let o = others_share(before, t0.elapsed().as_secs_f64(), 1).unwrap();
            assert!(o >= 0.0, "{o}");
        }
    }

    #[test]
    fn latency_steps_are_where_the_latency_jumps() {
        let p = [
            (16 << 10, 1.4),
            (32 << 10, 1.4),
            (64 << 10, 4.5),
            (1 << 20, 5.9),
            (2 << 20, 22.6),
            (16 << 20, 48.6),
            (32 << 20, 169.4),
            (1 << 30, 402.8),
        ];
        assert_eq!(latency_steps(&p, 2.5), vec![32 << 10, 1 << 20, 16 << 20]);
        assert!(latency_steps(&p[..2], 2.5).is_empty());
    }

    #[test]
    fn deltas_count_threads_that_started_and_drop_those_that_ended() {
        let before = SchedStats {
            threads: vec![(1, 100, 10), (2, 50, 5)],
        };
        // Thread 2 ended, thread 3 started.
        let after = SchedStats {
            threads: vec![(1, 160, 30), (3, 40, 7)],
        };
        assert_eq!(after.since(&before), (60 + 40, 20 + 7));
    }

    #[test]
    fn a_walk_in_a_small_buffer_is_faster_than_in_a_large_one() {
        // 16 KiB sits in L1; 256 MiB is far beyond any L2 and most of what a shared L3 gives
        // one core. The walk must see the difference (a random dependent chain).
        let near = load_latency_ns(16 << 10, 1_000_000, 1, 3);
        let far = load_latency_ns(256 << 20, 1_000_000, 1, 3);
        assert!(
            near > 0.0 && far > 3.0 * near,
            "16 KiB {near} ns, 256 MiB {far} ns"
        );
    }
}
