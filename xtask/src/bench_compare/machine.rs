//! The machine and the software a run measured: CPU, cores, memory, OS, tool versions,
//! the date, and the load average sampled during the run.

use std::path::Path;
use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use serde::{Deserialize, Serialize};

/// What the page states about the machine.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Machine {
    /// `model name` of /proc/cpuinfo.
    pub cpu: String,
    /// Logical CPUs available to the process.
    pub cores: usize,
    /// SIMD extensions of interest present in the CPU flags (`avx2`, `avx512f`, `fma`).
    pub simd: Vec<String>,
    /// MemTotal in GiB.
    pub memory_gib: f64,
    /// PRETTY_NAME of /etc/os-release and the kernel release.
    pub os: String,
}

/// One line of the peak history (`<target>/bench-compare/peak_history.json`): the best
/// one-thread peak of a run, so that a later run on the same machine can tell a busy host
/// from a slow one (a host loaded for the whole run lowers the peak before and after the
/// benchmarks alike).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PeakRecord {
    /// Date of the run (UTC).
    pub date: String,
    /// `model name` of the CPU.
    pub cpu: String,
    /// Logical CPUs.
    pub cores: usize,
    /// faer's one-thread matmul peak, GFlop/s.
    pub one_thread_gflops: f64,
}

/// The best record for this CPU model and core count in `history`, if any.
pub fn best_recorded<'h>(history: &'h [PeakRecord], m: &Machine) -> Option<&'h PeakRecord> {
    history
        .iter()
        .filter(|r| r.cpu == m.cpu && r.cores == m.cores && r.one_thread_gflops.is_finite())
        .max_by(|a, b| a.one_thread_gflops.total_cmp(&b.one_thread_gflops))
}

/// The records in `path` (none if it is missing or unreadable: the history is a hint).
pub fn read_peak_history(path: &Path) -> Vec<PeakRecord> {
    std::fs::read(path)
        .ok()
        .and_then(|b| serde_json::from_slice(&b).ok())
        .unwrap_or_default()
}

/// The first `model name` in a /proc/cpuinfo text.
pub fn cpu_model(cpuinfo: &str) -> Option<String> {
    cpuinfo
        .lines()
        .find(|l| l.starts_with("model name"))
        .and_then(|l| l.split_once(':'))
        .map(|(_, v)| v.trim().to_string())
}

/// The SIMD flags among `avx2`, `fma`, `avx512f` in the first `flags` line.
pub fn simd_flags(cpuinfo: &str) -> Vec<String> {
    let flags: Vec<&str> = cpuinfo
        .lines()
        .find(|l| l.starts_with("flags"))
        .and_then(|l| l.split_once(':'))
        .map(|(_, v)| v.split_whitespace().collect())
        .unwrap_or_default();
    ["avx2", "fma", "avx512f"]
        .iter()
        .filter(|f| flags.contains(f))
        .map(|f| f.to_string())
        .collect()
}

/// MemTotal of a /proc/meminfo text, in GiB.
pub fn mem_total_gib(meminfo: &str) -> Option<f64> {
    let kb: f64 = meminfo
        .lines()
        .find(|l| l.starts_with("MemTotal:"))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()?;
    Some(kb / (1024.0 * 1024.0))
}

/// PRETTY_NAME of an os-release text.
pub fn os_pretty_name(os_release: &str) -> Option<String> {
    os_release
        .lines()
        .find_map(|l| l.strip_prefix("PRETTY_NAME="))
        .map(|v| v.trim_matches('"').to_string())
}

/// The machine this runs on.
pub fn machine() -> Machine {
    let read = |p: &str| std::fs::read_to_string(p).unwrap_or_default();
    let cpuinfo = read("/proc/cpuinfo");
    let os = os_pretty_name(&read("/etc/os-release")).unwrap_or_else(|| "unknown OS".into());
    let kernel = read("/proc/sys/kernel/osrelease").trim().to_string();
    Machine {
        cpu: cpu_model(&cpuinfo).unwrap_or_else(|| "unknown CPU".into()),
        cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
        simd: simd_flags(&cpuinfo),
        memory_gib: mem_total_gib(&read("/proc/meminfo")).unwrap_or(0.0),
        os: if kernel.is_empty() {
            os
        } else {
            format!("{os}, Linux {kernel}")
        },
    }
}

/// The first line of `cmd args` on stdout, if it runs.
pub fn first_line(cmd: &str, args: &[&str]) -> Option<String> {
    let out = Command::new(cmd).args(args).output().ok()?;
    if !out.status.success() {
        return None;
    }
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .next()
        .map(|l| l.trim().to_string())
}

/// The version of package `name` in a Cargo.lock text.
pub fn lock_version(lock: &str, name: &str) -> Option<String> {
    let needle = format!("name = \"{name}\"");
    let mut lines = lock.lines();
    while let Some(l) = lines.next() {
        if l.trim() == needle {
            return lines
                .next()
                .and_then(|v| v.trim().strip_prefix("version = "))
                .map(|v| v.trim_matches('"').to_string());
        }
    }
    None
}

/// rustc's and faer's versions (rustc through rustup's toolchain of the workspace).
pub fn rust_versions(root: &Path) -> Vec<(String, String)> {
    let mut v = Vec::new();
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    if let Some(r) = first_line(&rustc, &["--version"]) {
        v.push(("rustc".into(), r.trim_start_matches("rustc ").to_string()));
    }
    let lock = std::fs::read_to_string(root.join("Cargo.lock")).unwrap_or_default();
    for name in ["faer", "criterion"] {
        if let Some(ver) = lock_version(&lock, name) {
            v.push((name.into(), ver));
        }
    }
    v
}

/// `YYYY-MM-DD` (UTC) of a Unix time in seconds (Howard Hinnant's `civil_from_days`).
pub fn utc_date(unix_seconds: u64) -> String {
    let z = (unix_seconds / 86_400) as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}")
}

/// Today's date, UTC.
pub fn today() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    utc_date(secs)
}

/// Min, mean and max of the 1-minute load average over the run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Load {
    /// Smallest sample.
    pub min: f64,
    /// Mean of the samples.
    pub mean: f64,
    /// Largest sample.
    pub max: f64,
    /// Number of samples.
    pub samples: usize,
}

/// Summarizes load samples.
pub fn load_summary(samples: &[f64]) -> Load {
    if samples.is_empty() {
        return Load::default();
    }
    Load {
        min: samples.iter().copied().fold(f64::INFINITY, f64::min),
        mean: samples.iter().sum::<f64>() / samples.len() as f64,
        max: samples.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        samples: samples.len(),
    }
}

/// Samples /proc/loadavg every few seconds until stopped.
#[derive(Debug)]
pub struct LoadSampler {
    stop: Arc<AtomicBool>,
    samples: Arc<Mutex<Vec<f64>>>,
    handle: Option<JoinHandle<()>>,
}

fn load1() -> Option<f64> {
    std::fs::read_to_string("/proc/loadavg")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

impl LoadSampler {
    /// Starts sampling.
    pub fn start() -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let samples = Arc::new(Mutex::new(Vec::new()));
        let (s, v) = (stop.clone(), samples.clone());
        let handle = std::thread::spawn(move || {
            let mut tick = 0u32;
            while !s.load(Ordering::Relaxed) {
                if tick.is_multiple_of(20)
                    && let (Some(l), Ok(mut v)) = (load1(), v.lock())
                {
                    v.push(l);
                }
                tick += 1;
                std::thread::sleep(Duration::from_millis(250));
            }
        });
        Self {
            stop,
            samples,
            handle: Some(handle),
        }
    }

    /// Stops and summarizes.
    pub fn finish(mut self) -> Load {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
        let mut v = self.samples.lock().map(|v| v.clone()).unwrap_or_default();
        if let Some(l) = load1() {
            v.push(l);
        }
        load_summary(&v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn best_recorded_peak_is_per_machine() {
        let m = |cpu: &str, cores| Machine {
            cpu: cpu.into(),
            cores,
            simd: vec![],
            memory_gib: 1.0,
            os: String::new(),
        };
        let rec = |cpu: &str, cores, g| PeakRecord {
            date: "2026-12-18".into(),
            cpu: cpu.into(),
            cores,
            one_thread_gflops: g,
        };
        let h = vec![
            rec("AMD EPYC", 2, 38.0),
            rec("AMD EPYC", 2, 41.3),
            rec("AMD EPYC", 2, f64::NAN),
            rec("AMD EPYC", 4, 50.0),
            rec("Intel Xeon", 2, 60.0),
        ];
        assert_eq!(
            best_recorded(&h, &m("AMD EPYC", 2))
                .unwrap()
                .one_thread_gflops,
            41.3
        );
        assert!(best_recorded(&h, &m("AMD EPYC", 8)).is_none());
        // Round trip through the file format; a missing file is an empty history.
        let dir = std::env::temp_dir().join(format!("lqg-peak-history-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("peak_history.json");
        assert!(read_peak_history(&path).is_empty());
        std::fs::write(&path, serde_json::to_vec(&h[..2]).unwrap()).unwrap();
        assert_eq!(read_peak_history(&path), h[..2].to_vec());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn cpuinfo_fields() {
        let t = "processor\t: 0\nvendor_id\t: AuthenticAMD\nmodel name\t: AMD EPYC 9R14 96-Core Processor\nflags\t\t: fpu sse2 avx2 fma avx512f avx512dq\n";
        assert_eq!(cpu_model(t).unwrap(), "AMD EPYC 9R14 96-Core Processor");
        assert_eq!(simd_flags(t), ["avx2", "fma", "avx512f"]);
        assert!(cpu_model("nothing").is_none());
        assert!(simd_flags("flags : sse2").is_empty());
    }

    #[test]
    fn meminfo_and_os_release() {
        let m = mem_total_gib("MemTotal:       24634440 kB\nMemFree: 1 kB\n").unwrap();
        assert!((m - 23.49).abs() < 0.01);
        assert_eq!(
            os_pretty_name("NAME=\"Debian\"\nPRETTY_NAME=\"Debian GNU/Linux 12 (bookworm)\"\n")
                .unwrap(),
            "Debian GNU/Linux 12 (bookworm)"
        );
    }

    #[test]
    fn cargo_lock_versions() {
        let lock = "[[package]]\nname = \"faer\"\nversion = \"0.24.4\"\nsource = \"x\"\n\n[[package]]\nname = \"faer-traits\"\nversion = \"0.24.0\"\n";
        assert_eq!(lock_version(lock, "faer").unwrap(), "0.24.4");
        assert_eq!(lock_version(lock, "faer-traits").unwrap(), "0.24.0");
        assert!(lock_version(lock, "rand").is_none());
    }

    #[test]
    fn dates() {
        assert_eq!(utc_date(0), "1970-01-01");
        assert_eq!(utc_date(951_782_400), "2000-02-29");
        assert_eq!(utc_date(1_798_243_200), "2026-12-26");
    }

    #[test]
    fn load_stats() {
        let l = load_summary(&[1.0, 2.0, 3.0]);
        assert_eq!((l.min, l.mean, l.max, l.samples), (1.0, 2.0, 3.0, 3));
        assert_eq!(load_summary(&[]).samples, 0);
    }
}
