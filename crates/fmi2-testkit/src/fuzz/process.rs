//! The sequences in child processes: batches under a watchdog (a crash or a hang fails
//! the test with the seed), and the library loaded and unloaded many times with the
//! process's memory watched.

use super::Target;
use super::stats::Stats;
use crate::api::Api;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

impl Target {
    /// Child: runs the sequences [FIRST, FIRST + COUNT) of PREFIX_FUZZ_CHILD's library,
    /// printing each seed before it starts (the parent names the seed that hangs or
    /// crashes). Does nothing unless PREFIX_FUZZ_CHILD is set.
    pub fn fuzz_child(&self) {
        let Some(so) = std::env::var_os(self.env_name("FUZZ_CHILD")) else {
            return;
        };
        let api = Api::load(Path::new(&so));
        let first = self.env_u64("FUZZ_FIRST", 0);
        let count = self.env_u64("FUZZ_COUNT", 10);
        let mut out = std::io::stdout();
        let mut total = Stats::default();
        for seed in first..first + count {
            writeln!(out, "seed {seed}").unwrap();
            out.flush().unwrap();
            total.add(&self.run_sequence(&api, seed));
        }
        writeln!(out, "batch done {}", total.to_line()).unwrap();
    }

    /// Parent: PREFIX_FUZZ_SEQUENCES sequences (default `default_total`) from seed
    /// PREFIX_FUZZ_FIRST (default 1) of library `so`, in batches of 40 in child processes
    /// (this test binary's test `child`), each under a watchdog of PREFIX_FUZZ_TIMEOUT_S
    /// (default 180 s). Returns the number of sequences run and what they did.
    pub fn fuzz_parent(&self, so: &Path, child: &str, default_total: u64) -> (u64, Stats) {
        let mut stats = Stats::default();
        let total = self.env_u64("FUZZ_SEQUENCES", default_total);
        let first = self.env_u64("FUZZ_FIRST", 1);
        let batch = 40u64.min(total);
        let timeout = Duration::from_secs(self.env_u64("FUZZ_TIMEOUT_S", 180));
        let mut start = first;
        while start < first + total {
            let count = batch.min(first + total - start);
            let mut proc = Command::new(std::env::current_exe().unwrap())
                .args(["--exact", child, "--nocapture", "--test-threads=1"])
                .env(self.env_name("FUZZ_CHILD"), so)
                .env(self.env_name("FUZZ_FIRST"), start.to_string())
                .env(self.env_name("FUZZ_COUNT"), count.to_string())
                .env("RUST_BACKTRACE", "1")
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap();
            let stdout = proc.stdout.take().unwrap();
            let last = std::sync::Arc::new(Mutex::new(String::new()));
            let reader = {
                let last = last.clone();
                std::thread::spawn(move || {
                    for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                        // libtest prints "test fuzz_child ... " before the first line.
                        if let Some(i) = line.find("seed ").or_else(|| line.find("batch done")) {
                            *last.lock().unwrap() = line[i..].to_string();
                        }
                    }
                })
            };
            let t0 = Instant::now();
            let status = loop {
                if let Some(s) = proc.try_wait().unwrap() {
                    break s;
                }
                if t0.elapsed() > timeout {
                    let _ = proc.kill();
                    let _ = proc.wait();
                    panic!(
                        "{}: hang: batch from seed {start} did not finish in {timeout:?}; last: {}",
                        self.name,
                        last.lock().unwrap()
                    );
                }
                std::thread::sleep(Duration::from_millis(20));
            };
            reader.join().unwrap();
            let mut err = String::new();
            std::io::Read::read_to_string(&mut proc.stderr.take().unwrap(), &mut err).unwrap();
            let last = last.lock().unwrap().clone();
            assert!(
                status.success() && last.starts_with("batch done"),
                "{}: batch from seed {start}: {status}, last line {last:?}\n{err}",
                self.name
            );
            // Nothing on the host's stderr (no panic message, no print of the library).
            assert!(
                !err.contains("panicked")
                    && !err.to_lowercase().contains(&self.name.to_lowercase()),
                "{}: batch from seed {start} wrote on stderr:\n{err}",
                self.name
            );
            stats.add(&Stats::from_line(&last["batch done".len()..]));
            start += count;
        }
        (total, stats)
    }

    /// Child of `memory_over_load_unload`: PREFIX_LOAD_CYCLES times load the library, run
    /// an instance (with a state serialized and a refused call logged), unload it; prints
    /// the resident memory after each cycle. Does nothing unless PREFIX_LOAD_CHILD is set.
    pub fn load_unload_child(&self) {
        let Some(so) = std::env::var_os(self.env_name("LOAD_CHILD")) else {
            return;
        };
        let so = PathBuf::from(so);
        let cycles = self.env_u64("LOAD_CYCLES", 60);
        for k in 0..cycles {
            let api = Api::load(&so);
            self.run_sequence(&api, 1_000_000 + k % 7);
            drop(api);
            println!("cycle {k} rss_kb {} mapped {}", rss_kb(), mapped(&so));
        }
    }

    /// The library loaded and unloaded PREFIX_LOAD_CYCLES times (default 60) in a child
    /// process (this binary's test `child`, RUST_BACKTRACE=1 set) keeps the process's
    /// memory constant: the growth from cycle 10 to the last is below 2 MB; nothing of the
    /// model reaches stderr. Returns (RSS after cycle 10, after the last), kB.
    pub fn memory_over_load_unload(&self, so: &Path, child: &str) -> (u64, u64) {
        let cycles = self.env_u64("LOAD_CYCLES", 60);
        let out = Command::new(std::env::current_exe().unwrap())
            .args(["--exact", child, "--nocapture", "--test-threads=1"])
            .env(self.env_name("LOAD_CHILD"), so)
            .env(self.env_name("LOAD_CYCLES"), cycles.to_string())
            .env("RUST_BACKTRACE", "1")
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "{text}\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let rss: Vec<(u64, bool)> = text
            .lines()
            .filter_map(|l| {
                let i = l.find("cycle ")?;
                let w: Vec<&str> = l[i..].split_whitespace().collect();
                Some((w[3].parse().ok()?, w[5] == "true"))
            })
            .collect();
        assert_eq!(rss.len() as u64, cycles, "{text}");
        let (at10, last) = (rss[10].0, rss[rss.len() - 1].0);
        println!(
            "{}: RSS after cycle 10: {at10} kB, after cycle {}: {last} kB; library still mapped after unload: {}",
            self.name,
            cycles - 1,
            rss[rss.len() - 1].1
        );
        assert!(
            last < at10 + 2048,
            "{}: memory grows over load/unload: {at10} kB -> {last} kB",
            self.name
        );
        // No message from the library on stderr in all those cycles.
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            !err.to_lowercase().contains(&self.name.to_lowercase()) && !err.contains("panicked"),
            "{err}"
        );
        (at10, last)
    }
}

/// Resident memory of this process, kB.
fn rss_kb() -> u64 {
    let s = std::fs::read_to_string("/proc/self/status").unwrap();
    s.lines()
        .find(|l| l.starts_with("VmRSS:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse().ok())
        .unwrap()
}

/// Whether the library is mapped into this process.
fn mapped(so: &Path) -> bool {
    let name = so.file_name().unwrap().to_string_lossy().into_owned();
    std::fs::read_to_string("/proc/self/maps")
        .unwrap()
        .contains(&name)
}

/// The four tests of a model's fuzz_fmi.rs, by the names tests/valgrind.sh and the docs
/// use: `fuzz_child` and `fuzz_fmi_call_sequences` (the sequences, `sequences` of them by
/// default, in child processes), `load_unload_child` and
/// `memory_is_constant_over_load_unload_cycles`. `target` and `library` are expressions
/// giving the [`Target`] and the path of its shared library.
#[macro_export]
macro_rules! fuzz_tests {
    (target: $target:expr, library: $library:expr, sequences: $n:expr $(,)?) => {
        /// Child of `fuzz_fmi_call_sequences` (runs only with PREFIX_FUZZ_CHILD set).
        #[test]
        fn fuzz_child() {
            $target.fuzz_child();
        }

        /// Parent: batches of sequences in child processes, each under a watchdog.
        #[test]
        fn fuzz_fmi_call_sequences() {
            let t = $target;
            let (n, stats) = t.fuzz_parent(&$library, "fuzz_child", $n);
            println!("{}: {n} sequences as the oracle says: {stats}", t.name);
        }

        /// Child of `memory_is_constant_over_load_unload_cycles` (runs only with
        /// PREFIX_LOAD_CHILD set).
        #[test]
        fn load_unload_child() {
            $target.load_unload_child();
        }

        /// The library loaded and unloaded PREFIX_LOAD_CYCLES times (default 60;
        /// RUST_BACKTRACE=1 set) keeps the process's memory constant: the growth from cycle 10 to the last is below 2 MB,
        /// and nothing of the model reaches stderr. The figures go to docs/ROBUSTNESS.md.
        #[test]
        fn memory_is_constant_over_load_unload_cycles() {
            $target.memory_over_load_unload(&$library, "load_unload_child");
        }
    };
}
