//! Determinism, checked through run.json's `state_digest` (tela::State::digest:
//! FNV-1a 64 of the exact bits of every position and velocity, high and low
//! parts): the same run twice, any thread count, the GPU twice, and golden
//! digests of paper-static at 200 frames in tests/golden/state_digests.txt.

mod common;

use common::*;

#[test]
fn the_same_scene_twice_gives_the_same_bits() {
    let dir = temp_dir("twice");
    let (a, b) = (dir.join("a"), dir.join("b"));
    for out in [&a, &b] {
        let o = tela(&["run", "paper-moving", "--frames", "20", "--substeps", "50", "--out", s(out)]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let d = digest(&a);
    assert!(d.len() == 16 && d.chars().all(|c| c.is_ascii_hexdigit()), "{d}");
    same_outputs(&a, &b, "the same run twice");
    // A different run is told apart.
    let c = dir.join("c");
    let o = tela(&["run", "paper-moving", "--frames", "21", "--substeps", "50", "--out", s(&c)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_ne!(digest(&c), d, "one more frame, the same digest");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn one_two_and_four_threads_give_the_same_bits() {
    let dir = temp_dir("threads");
    // 64 x 64 = 4096 points: the CPU backend splits it into one band per thread.
    let scene = dir.join("grid64.toml");
    std::fs::write(
        &scene,
        "name = \"grid64\"\n[cloth]\nnx = 64\nny = 64\npins = [[0, 0], [-1, 0]]\n[solver]\nsubsteps = 40\n[sphere]\n",
    )
    .unwrap();
    for threads in ["1", "2", "4"] {
        let out = dir.join(threads);
        let o = tela(&["run", s(&scene), "--frames", "4", "--threads", threads, "--out", s(&out)]);
        assert!(o.status.success(), "{}", stderr(&o));
        let rec = run_json(&out);
        assert_eq!(rec["solver"]["threads"].to_string(), threads, "the cloth is split into {threads} bands");
        assert_eq!(rec["threads_requested"].to_string(), threads);
        same_outputs(&dir.join("1"), &out, &format!("1 vs {threads} threads"));
    }
    let o = tela(&["run", "paper-moving", "--backend", "gpu", "--threads", "2", "--out", s(&dir.join("gpu"))]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("GPU backend has none"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_gpu_twice_gives_the_same_bits_and_resumes_from_its_own_checkpoint() {
    let dir = temp_dir("gpu");
    let base = ["run", "paper-moving", "--backend", "gpu", "--substeps", "20"];
    let (a, b, c) = (dir.join("a"), dir.join("b"), dir.join("c"));
    for (out, frames) in [(&a, "6"), (&b, "6"), (&c, "3")] {
        let o = tela(&[&base[..], &["--frames", frames, "--checkpoint-every", "3", "--out", s(out)]].concat());
        assert!(o.status.success(), "{}", stderr(&o));
    }
    assert_eq!(run_json(&a)["solver"]["backend"], "gpu");
    same_outputs(&a, &b, "the GPU twice");
    let o = tela(&["run", "--resume", s(&c), "--frames", "6"]);
    assert!(o.status.success(), "{}", stderr(&o));
    same_outputs(&a, &c, "the GPU resumed from its checkpoint");
    let cpu = dir.join("cpu");
    let o = tela(&[
        "run",
        "paper-moving",
        "--substeps",
        "20",
        "--frames",
        "3",
        "--checkpoint-every",
        "3",
        "--out",
        s(&cpu),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = tela(&["run", "--resume", s(&cpu), "--frames", "4", "--backend", "gpu"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("not bit for bit"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

const GOLDEN: &str = "tests/golden/state_digests.txt";
const GOLDEN_HEADER: &str = "\
# State digests (tela::State::digest, run.json's state_digest) of
# `tela run paper-static --frames 200 --precision P` on the CPU.
# Columns: preset precision frames digest. Regenerate only when a change to the
# results is meant: TELA_UPDATE_REFERENCE=1 cargo test --release -p tela-cli --test determinism
";

#[test]
fn paper_static_at_200_frames_matches_its_golden_digests() {
    let dir = temp_dir("golden");
    let mut got = Vec::new();
    for precision in ["f32", "f64"] {
        let out = dir.join(precision);
        let o = tela(&["run", "paper-static", "--frames", "200", "--precision", precision, "--out", s(&out)]);
        assert!(o.status.success(), "{}", stderr(&o));
        got.push(format!("paper-static {precision} 200 {}", digest(&out)));
    }
    // SSE2, the level the digests were first taken at, forced: the same bits at every level.
    for precision in ["f32", "f64"] {
        let out = dir.join(format!("{precision}-sse2"));
        let args = ["run", "paper-static", "--frames", "200", "--precision", precision, "--simd", "sse2"];
        let o = tela(&[&args[..], &["--out", s(&out)]].concat());
        if o.status.code() == Some(2) && stderr(&o).contains("does not run SIMD level sse2") {
            continue; // not an x86-64 CPU
        }
        assert!(o.status.success(), "{}", stderr(&o));
        let run: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
        assert_eq!(run["cpu"]["simd"], "sse2", "run.json names the level it ran");
        assert!(run["cpu"]["model"].as_str().is_some_and(|m| !m.is_empty()), "run.json names the CPU");
        let sse2 = format!("paper-static {precision} 200 {}", digest(&out));
        let default = got.iter().find(|g| g.starts_with(&format!("paper-static {precision} "))).unwrap();
        assert_eq!(&sse2, default, "--simd sse2 gives the bits of the default level");
    }
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(GOLDEN);
    if std::env::var_os("TELA_UPDATE_REFERENCE").is_some_and(|v| v == "1") {
        std::fs::write(&path, format!("{GOLDEN_HEADER}{}\n", got.join("\n"))).unwrap();
        eprintln!("wrote {}", path.display());
    }
    let text = std::fs::read_to_string(&path).expect("the golden digests");
    let want: Vec<&str> = text.lines().filter(|l| !l.starts_with('#') && !l.trim().is_empty()).collect();
    assert_eq!(want.len(), 2, "{GOLDEN}: one line per precision");
    for (w, g) in want.iter().zip(&got) {
        assert!(
            *w == g.as_str(),
            "paper-static's final state after 200 frames changed: {GOLDEN} says `{w}`, this build gives `{g}`.\n\
             The bits of some position or velocity differ: a change to the physics, the integrator, the float \
             operations' order or the scene. If that change is meant, regenerate the file with\n  \
             TELA_UPDATE_REFERENCE=1 cargo test --release -p tela-cli --test determinism\nand commit it with the \
             change; if not, find what moved the results."
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bench_takes_a_thread_count() {
    let dir = temp_dir("bench-threads");
    let json = dir.join("bench.json");
    let args = ["bench", "--sizes", "64", "--threads", "2", "--runs", "1", "--seconds", "0.02", "--json", s(&json)];
    let o = tela(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["results"][0]["threads"], 2, "64 x 64 is split into one band per thread");
    let o = tela(&["bench", "--sizes", "8", "--threads", "0"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bench_names_the_cpu_and_its_simd_level_and_refuses_a_missing_one() {
    let dir = temp_dir("bench-simd");
    let json = dir.join("bench.json");
    let (here, missing) = if cfg!(target_arch = "x86_64") { ("sse2", "neon") } else { ("neon", "sse2") };
    let args = ["bench", "--sizes", "16", "--simd", here, "--runs", "1", "--seconds", "0.02", "--json", s(&json)];
    let o = tela(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let r = &v["results"][0];
    assert_eq!(r["simd"], here, "{r}");
    assert!(r["cpu"].as_str().is_some_and(|m| !m.is_empty()), "{r}");
    if here == "sse2" {
        let f = r["fma_bound_fraction"].as_f64().expect("a fraction of the measured bound");
        assert!(f > 0.0 && f < 1.0, "the kernel's flop rate is a fraction of the bound: {f}");
    }
    let o = tela(&["bench", "--sizes", "8", "--simd", missing]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains(missing) && stderr(&o).contains("fix"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}
