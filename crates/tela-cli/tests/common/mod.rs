//! What the checkpoint, determinism, limits and soak tests share: running the
//! `tela` binary, temporary directories, run.json, signals.

#![allow(dead_code)] // each test binary uses its own part

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

pub fn tela(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tela")).args(args).output().expect("the tela binary runs")
}

/// `tela` started in the background, its output discarded (a full pipe would stall it).
pub fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_tela"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the tela binary starts")
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A fresh directory for one test.
pub fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tela-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

pub fn s(p: &Path) -> &str {
    p.to_str().expect("a UTF-8 path")
}

pub fn run_json(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("run.json")).expect("run.json");
    serde_json::from_str(&text).expect("run.json is JSON")
}

pub fn digest(dir: &Path) -> String {
    run_json(dir)["state_digest"].as_str().expect("state_digest").to_string()
}

/// Asserts that two run directories hold the same metrics.csv and final.obj, byte for byte.
pub fn same_outputs(a: &Path, b: &Path, what: &str) {
    for f in ["metrics.csv", "final.obj"] {
        let (x, y) = (std::fs::read(a.join(f)).unwrap(), std::fs::read(b.join(f)).unwrap());
        assert!(x == y, "{what}: {f} differs ({} vs {} bytes)", x.len(), y.len());
    }
    assert_eq!(digest(a), digest(b), "{what}: state digests differ");
}

/// Sends `signal` (e.g. "INT") to a child.
pub fn signal(child: &Child, signal: &str) {
    let ok = Command::new("kill").arg(format!("-{signal}")).arg(child.id().to_string()).status().expect("kill runs");
    assert!(ok.success(), "kill -{signal} failed");
}

/// Rows of `dir`/metrics.csv written so far.
pub fn csv_rows(dir: &Path) -> usize {
    std::fs::read_to_string(dir.join("metrics.csv")).map_or(0, |t| t.lines().count().saturating_sub(1))
}

/// Waits until `ready()` or `timeout`; false on timeout.
pub fn wait_for(timeout: Duration, mut ready: impl FnMut() -> bool) -> bool {
    let start = Instant::now();
    while start.elapsed() < timeout {
        if ready() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    false
}

/// FNV-1a 64, as tela defines it.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| (h ^ b as u64).wrapping_mul(0x100_0000_01b3))
}
