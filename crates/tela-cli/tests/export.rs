//! `tela run --export`: the .usda opens in Pixar's USD (usd-core) with the
//! run's points at two time codes and the scene's collider motion; the .glb
//! passes the Khronos glTF validator with no error and loads in pygltflib with
//! the run's vertices at two frames. The checks are the Python and node
//! scripts in crates/tela-export/tests/tools, run in the virtualenv and the
//! node_modules that scripts/setup.sh makes: a missing tool fails the test.

mod common;

use common::*;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn tools() -> PathBuf {
    root().join("crates/tela-export/tests/tools")
}

fn scene() -> String {
    root().join("crates/tela-export/tests/every-shape.toml").display().to_string()
}

/// The virtualenv's Python (TELA_VENV, else .venv at the repository root).
fn python() -> PathBuf {
    let venv = std::env::var_os("TELA_VENV").map_or_else(|| root().join(".venv"), PathBuf::from);
    let py = venv.join("bin/python");
    assert!(py.exists(), "no Python at {}: run `bash scripts/setup.sh` (it makes the virtualenv)", py.display());
    py
}

/// Runs a check script; panics with its output unless it succeeds.
fn check(program: &Path, args: &[&str]) {
    let o = Command::new(program).args(args).output().unwrap_or_else(|e| {
        panic!(
            "cannot run {}: {e}\n  fix: run `bash scripts/setup.sh` (it installs the export checks' tools)",
            program.display()
        )
    });
    let text = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "{} {args:?} failed:\n{text}", program.display());
    eprint!("{text}");
}

/// every-shape for 40 frames, recorded every 10th into `file`, with OBJs of the same frames.
fn run_export(dir: &Path, format: &str, file: &Path) {
    let (out, obj) = (dir.join("out"), dir.join("obj"));
    let args =
        ["run", &scene(), "--out", s(&out), "--export", format, s(file), "--export-obj", s(&obj), "--every", "10"];
    let o = tela(&args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    let says = format!("wrote {} ({format}: 5 frames, 0 to 40)", file.display());
    assert!(stderr(&o).contains(&says), "{}", stderr(&o));
}

#[test]
fn usda_opens_in_usd_with_the_runs_points_and_collider_motion() {
    let dir = temp_dir("export-usd");
    let file = dir.join("run.usda");
    run_export(&dir, "usd", &file);
    let script = tools().join("check_usd.py");
    check(&python(), &[s(&script), s(&file), s(&dir.join("obj")), "10", "40"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn glb_passes_the_khronos_validator_and_loads_with_the_runs_vertices() {
    let dir = temp_dir("export-glb");
    let file = dir.join("run.glb");
    run_export(&dir, "gltf", &file);
    let validator = tools().join("node_modules/gltf-validator");
    assert!(validator.exists(), "no {}: run `bash scripts/setup.sh` (npm ci there)", validator.display());
    check(Path::new("node"), &[s(&tools().join("validate-gltf.mjs")), s(&file)]);
    check(&python(), &[s(&tools().join("check_glb.py")), s(&file), s(&dir.join("obj")), "10", "40"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn exporting_changes_none_of_the_runs_outputs() {
    let dir = temp_dir("export-same");
    let (plain, exported) = (dir.join("plain"), dir.join("exported"));
    let o = tela(&["run", &scene(), "--frames", "20", "--out", s(&plain)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (usd, glb) = (dir.join("a.usda"), dir.join("a.glb"));
    let args = [
        "run",
        &scene(),
        "--frames",
        "20",
        "--out",
        s(&exported),
        "--export",
        "usd",
        s(&usd),
        "--export",
        "gltf",
        s(&glb),
    ];
    let o = tela(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    same_outputs(&plain, &exported, "with --export");
    assert!(usd.exists() && glb.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_export_arguments_are_refused_before_the_run() {
    let dir = temp_dir("export-bad");
    let out = dir.join("out");
    for (args, says) in [
        (vec!["--export", "fbx", "a.fbx"], "unknown export format `fbx`"),
        (vec!["--export", "gltf", "a.gltf"], "fix: name the file with that extension"),
        (vec!["--export", "usd", "a.glb"], ".usda"),
        (vec!["--export", "usd", "a.usda", "--every", "0"], "--every 0"),
    ] {
        let mut all = vec!["run", "paper-static", "--frames", "1", "--out", s(&out)];
        all.extend(args.iter().copied());
        let o = tela(&all);
        assert_eq!(o.status.code(), Some(2), "{all:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(says), "{all:?}: {}", stderr(&o));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
