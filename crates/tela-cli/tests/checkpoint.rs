//! Checkpoints and interrupts end to end: a run stopped (at a checkpoint, by
//! SIGINT, or killed after its last checkpoint) and resumed writes what one
//! uninterrupted run writes, bit for bit; a damaged checkpoint is refused.

mod common;

use common::*;
use std::path::Path;
use std::time::{Duration, Instant};

/// paper-moving (a lerping sphere: collider motion state) at 50 steps a frame.
fn run(out: &Path, extra: &[&str]) {
    let mut args = vec!["run", "paper-moving", "--substeps", "50", "--out", s(out)];
    args.extend_from_slice(extra);
    let o = tela(&args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
}

fn resume(dir: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["run", "--resume", s(dir)];
    args.extend_from_slice(extra);
    tela(&args)
}

#[test]
fn a_resumed_run_writes_what_an_uninterrupted_one_does() {
    let dir = temp_dir("resume");
    for (precision, integrator) in [("f32", "rk4"), ("f64", "verlet")] {
        let what = format!("{precision} {integrator}");
        let opts = ["--precision", precision, "--integrator", integrator];
        let whole = dir.join(format!("whole-{precision}"));
        run(&whole, &[&opts[..], &["--frames", "40"]].concat());
        let parts = dir.join(format!("parts-{precision}"));
        run(&parts, &[&opts[..], &["--frames", "17", "--checkpoint-every", "5"]].concat());
        assert_eq!(run_json(&parts)["checkpoint"], s(&parts.join("checkpoint.tela")));
        let at_17 = std::fs::read(parts.join("checkpoint.tela")).unwrap();
        // On to 23, then back to the checkpoint of frame 17: as a run killed
        // after its last checkpoint leaves it, with rows past it in metrics.csv.
        let o = resume(&parts, &["--frames", "23"]);
        assert!(o.status.success(), "{what}: {}", stderr(&o));
        assert_eq!(csv_rows(&parts), 23);
        std::fs::write(parts.join("checkpoint.tela"), at_17).unwrap();
        let o = resume(&parts, &["--frames", "40"]);
        assert!(o.status.success(), "{what}: {}", stderr(&o));
        assert!(stderr(&o).contains("resuming at frame 17 of 40"), "{}", stderr(&o));
        same_outputs(&whole, &parts, &what);
        let (a, b) = (run_json(&whole), run_json(&parts));
        assert_eq!(a["summary"], b["summary"], "{what}: the run's worst figures carry over");
        assert_eq!(a["colliders"], b["colliders"], "{what}");
        // The session that went to 23 is not in the lineage of the checkpoint of frame 17.
        assert_eq!((b["sessions"].as_u64(), b["frames_completed"].as_u64()), (Some(2), Some(40)));
        // Done: nothing more to run unless asked for.
        let o = resume(&parts, &[]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains("--frames N with N > 40"), "{}", stderr(&o));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_checkpoint_resumed_in_another_precision_says_it_is_not_bit_identical() {
    let dir = temp_dir("cross");
    run(&dir, &["--frames", "4", "--checkpoint-every", "2"]);
    let o = resume(&dir, &["--frames", "6", "--precision", "f64"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("not bit for bit"), "{}", stderr(&o));
    assert_eq!(run_json(&dir)["solver"]["precision"], "f64");
    assert_eq!(csv_rows(&dir), 6);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sigint_stops_at_a_frame_end_with_a_checkpoint_that_resumes_bit_for_bit() {
    let dir = temp_dir("sigint");
    let (whole, cut) = (dir.join("whole"), dir.join("cut"));
    let o = tela(&["run", "paper-moving", "--frames", "100", "--out", s(&whole)]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Far more frames than it will make: it is interrupted half a second in
    // (about 15 frames; metrics.csv is buffered, so its rows do not show it).
    let child = spawn(&["run", "paper-moving", "--frames", "100000", "--out", s(&cut)]);
    assert!(wait_for(Duration::from_secs(60), || cut.join("metrics.csv").exists()), "the run never started");
    std::thread::sleep(Duration::from_millis(500));
    signal(&child, "INT");
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("interrupted at frame") && e.contains("tela run --resume"), "{e}");
    let rec = run_json(&cut);
    let at = rec["frames_completed"].as_u64().unwrap();
    assert!(rec["outcome"].as_str().unwrap().starts_with("interrupted"), "{rec}");
    assert!((1..100).contains(&at), "stopped at frame {at}");
    assert_eq!(csv_rows(&cut) as u64, at, "every finished frame has its row, and only those");
    let o = resume(&cut, &["--frames", "100"]);
    assert!(o.status.success(), "{}", stderr(&o));
    same_outputs(&whole, &cut, "interrupted by SIGINT and resumed");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_second_signal_stops_at_once() {
    let dir = temp_dir("twice");
    // One frame of 2,000,000 steps takes minutes: the first signal alone would wait for it.
    let child = spawn(&["run", "paper-moving", "--frames", "2", "--substeps", "2000000", "--out", s(&dir)]);
    assert!(wait_for(Duration::from_secs(30), || dir.join("metrics.csv").exists()), "the run never started");
    std::thread::sleep(Duration::from_millis(200));
    signal(&child, "TERM");
    std::thread::sleep(Duration::from_millis(300));
    let t = Instant::now();
    signal(&child, "INT");
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    assert!(t.elapsed() < Duration::from_secs(10), "took {:?} after the second signal", t.elapsed());
    assert!(!dir.join("checkpoint.tela").exists(), "stopped at once, mid-frame: no checkpoint");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Rewrites the checksum at the end after an edit.
fn reseal(bytes: &mut [u8]) {
    let n = bytes.len() - 8;
    let sum = fnv1a(&bytes[..n]);
    bytes[n..].copy_from_slice(&sum.to_le_bytes());
}

#[test]
fn damaged_truncated_and_foreign_checkpoints_are_refused() {
    let dir = temp_dir("damaged");
    let good = dir.join("good");
    run(&good, &["--frames", "3", "--checkpoint-every", "3"]);
    let bytes = std::fs::read(good.join("checkpoint.tela")).unwrap();
    let csv = std::fs::read(good.join("metrics.csv")).unwrap();
    let mut flipped = bytes.clone();
    flipped[bytes.len() / 2] ^= 0x01;
    let mut format = bytes.clone();
    format[8..12].copy_from_slice(&7u32.to_le_bytes());
    let version = format!("\"tela_version\":\"{}\"", env!("CARGO_PKG_VERSION"));
    let text = String::from_utf8_lossy(&bytes).replacen(&version, "\"tela_version\":\"9.9.9\"", 1);
    let mut other = bytes.clone();
    let at = text.find("9.9.9").expect("version in the header");
    other[at..at + 5].copy_from_slice(b"9.9.9");
    assert_eq!(other.len(), bytes.len(), "the version must keep its length for this test");
    reseal(&mut other);
    for (name, content, words) in [
        ("truncated", bytes[..bytes.len() * 2 / 3].to_vec(), "truncated"),
        ("flipped", flipped, "checksum does not match"),
        ("format", format, "checkpoint format 7"),
        ("version", other, "tela 9.9.9"),
        ("garbage", b"not a checkpoint at all".to_vec(), "not a tela checkpoint"),
        ("empty", Vec::new(), "not a tela checkpoint"),
    ] {
        let d = dir.join(name);
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("metrics.csv"), &csv).unwrap();
        std::fs::write(d.join("checkpoint.tela"), content).unwrap();
        let o = resume(&d, &["--frames", "5"]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{name}: {e}");
        assert!(e.contains(words) && e.contains("fix:") && !e.contains("panicked"), "{name}: {e}");
        assert_eq!(std::fs::read(d.join("metrics.csv")).unwrap(), csv, "{name}: metrics.csv untouched");
    }
    let o = resume(&dir.join("nowhere"), &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("cannot read checkpoint"), "{}", stderr(&o));
    // A metrics.csv that no longer holds the checkpoint's rows cannot be continued row for row.
    std::fs::write(good.join("metrics.csv"), &csv[..csv.len() - 10]).unwrap();
    let o = resume(&good, &["--frames", "5"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("row for row"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn interrupted_paper_and_render_write_nothing_half_made() {
    let dir = temp_dir("paper-render");
    let report = dir.join("report");
    let child = spawn(&["paper", "--quick", "--out", s(&report)]);
    let pid = child.id();
    let staging = dir.join(format!(".report.partial-{pid}"));
    assert!(wait_for(Duration::from_secs(60), || staging.exists()), "paper never opened its staging directory");
    std::thread::sleep(Duration::from_millis(1500));
    signal(&child, "TERM");
    let o = child.wait_with_output().unwrap();
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(130), "{e}");
    assert!(e.contains("no report was written") && e.contains("tela paper --out"), "{e}");
    assert!(!report.exists() && !staging.exists(), "paper left {} or its staging directory", report.display());

    let pictures = dir.join("pictures");
    let args = ["render", "paper-static", "--frames", "0,5000", "--size", "32x18", "--out", s(&pictures)];
    let child = spawn(&args);
    assert!(wait_for(Duration::from_secs(60), || pictures.exists()), "render never started");
    std::thread::sleep(Duration::from_millis(1500));
    signal(&child, "INT");
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    assert!(stderr(&o).contains("render: interrupted"), "{}", stderr(&o));
    assert_eq!(std::fs::read_dir(&pictures).unwrap().count(), 0, "no picture written");
    let _ = std::fs::remove_dir_all(&dir);
}
