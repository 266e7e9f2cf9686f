//! The `tela` binary end to end: outputs, bad input, blow-up.

use std::path::Path;
use std::process::{Command, Output};

fn tela(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tela")).args(args).output().expect("the tela binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn temp_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("tela-cli-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn info_reports_the_paper_preset() {
    let o = tela(&["info", "paper-static"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["particles"], 1024);
    assert_eq!(v["springs"]["structural"], 1984);
    assert_eq!(v["springs"]["shear"], 1922);
    assert_eq!(v["springs"]["total"], 3906);
    assert_eq!(v["substeps"], 400);
    assert_eq!(v["dt_s"], 5e-6);
    let o_m = v["radius_offset_m"].as_f64().unwrap();
    assert!((o_m - 8.659e-4).abs() < 1e-6, "{o_m}");
    assert!(v["stable_dt_s"].as_f64().unwrap() > 5e-6);
}

#[test]
fn info_flags_a_grid_too_fine_for_the_papers_dt() {
    let dir = temp_dir("fine");
    let path = dir.join("fine.toml");
    std::fs::write(&path, "[cloth]\nnx = 640\nny = 640\npins = [[0, 0], [-1, 0]]\n[sphere]\n").unwrap();
    let o = tela(&["info", path.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["stability"]["stable"], false);
    assert_eq!(v["stability"]["limited_by"], "damping");
    // `run` refuses it before any work, naming the fix.
    let o = tela(&["run", path.to_str().unwrap(), "--frames", "1", "--out", dir.join("out").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("solver.dt_s") && e.contains("--force"), "{e}");
    assert!(!dir.join("out").join("metrics.csv").exists());
}

#[test]
fn run_writes_metrics_mesh_and_record() {
    let dir = temp_dir("run");
    let o = tela(&[
        "run",
        "paper-moving",
        "--frames",
        "3",
        "--substeps",
        "50",
        "--method",
        "reflect",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(
        lines[0],
        "frame,time_s,max_point_depth_m,max_face_depth_m,points_inside,kinetic_j,potential_j,max_strain,\
         max_face_depth_swept_m"
    );
    assert_eq!(lines.len(), 4);
    assert!(lines[1].starts_with("1,0.000250000,"), "{}", lines[1]);
    let obj = std::fs::read_to_string(dir.join("final.obj")).unwrap();
    assert_eq!(obj.lines().filter(|l| l.starts_with("v ")).count(), 1024);
    assert_eq!(obj.lines().filter(|l| l.starts_with("vn ")).count(), 1024);
    assert_eq!(obj.lines().filter(|l| l.starts_with("f ")).count(), 2 * 31 * 31);
    let run: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("run.json")).unwrap()).unwrap();
    assert_eq!(run["solver"]["response"], "reflect");
    assert_eq!(run["frames_completed"], 3);
    assert_eq!(run["scene"]["solver"]["substeps"], 50);
    assert!(run["timings"]["steps_per_s"].as_f64().unwrap() > 0.0);
}

#[test]
fn export_obj_writes_every_kth_frame() {
    let dir = temp_dir("export");
    let objs = dir.join("objs");
    let o = tela(&[
        "run",
        "paper-static",
        "--frames",
        "4",
        "--substeps",
        "10",
        "--out",
        dir.to_str().unwrap(),
        "--export-obj",
        objs.to_str().unwrap(),
        "--every",
        "2",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut names: Vec<String> =
        std::fs::read_dir(&objs).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    names.sort();
    assert_eq!(names, ["frame_0002.obj", "frame_0004.obj"]);
}

fn assert_bad_input(args: &[&str], must_name: &[&str]) {
    let o = tela(args);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    let e = stderr(&o);
    assert!(!e.contains("panicked"), "{e}");
    for s in must_name {
        assert!(e.contains(s), "{args:?}: message lacks `{s}`: {e}");
    }
}

#[test]
fn bad_scenes_are_refused_with_key_and_fix() {
    let dir = temp_dir("bad");
    let cases: &[(&str, &str, &[&str])] = &[
        ("syntax.toml", "[cloth\nnx = 3\n", &["syntax.toml", "TOML"]),
        ("type.toml", "[cloth]\nnx = \"many\"\n", &["type.toml", "nx"]),
        ("unknown.toml", "[cloth]\nnx = 4\ncolour = 3\n", &["unknown.toml", "colour"]),
        ("zero.toml", "[cloth]\nnx = 0\n", &["zero.toml", "cloth.nx", "fix"]),
        ("mass.toml", "[cloth]\nmass_kg = -2.0\n", &["mass.toml", "cloth.mass_kg", "fix"]),
        ("pin.toml", "[cloth]\nnx = 8\nny = 8\npins = [[8, 0]]\n", &["pin.toml", "cloth.pins[0]", "fix"]),
        ("radius.toml", "[sphere]\nradius_m = -0.1\n", &["radius.toml", "sphere.radius_m", "fix"]),
        ("nan.toml", "[solver]\ndt_s = nan\n", &["nan.toml", "solver.dt_s", "fix"]),
        ("huge-dt.toml", "[solver]\ndt_s = 0.05\n", &["huge-dt.toml", "solver.dt_s", "stable"]),
    ];
    for (name, text, must) in cases {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        assert_bad_input(
            &["run", path.to_str().unwrap(), "--frames", "1", "--out", dir.join("o").to_str().unwrap()],
            must,
        );
    }
    assert_bad_input(&["info", "no-such-scene"], &["no-such-scene", "paper-static"]);
    assert_bad_input(&["run", "paper-static", "--method", "bounce", "--out", "x"], &["bounce"]);
}

#[test]
fn a_blow_up_stops_the_run_and_keeps_what_was_written() {
    let dir = temp_dir("blowup");
    let o = tela(&[
        "run",
        "paper-static",
        "--dt",
        "0.01",
        "--substeps",
        "1",
        "--frames",
        "500",
        "--force",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(e.contains("blew up at frame") && e.contains("smaller solver.dt_s"), "{e}");
    let csv = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    let rows = csv.lines().count() - 1;
    assert!(rows < 500, "stopped early ({rows} rows)");
    // The last column, max_face_depth_swept_m, is NaN where the backend does not compute it (f32).
    let kept = |row: &str| row[..row.rfind(',').unwrap()].to_string();
    assert!(csv.lines().map(kept).all(|r| !r.contains("NaN") && !r.contains("inf")), "no garbage rows");
    for row in csv.lines().skip(1).map(kept) {
        let strain: f64 = row.rsplit(',').next().unwrap().parse().unwrap();
        assert!(strain <= 10.0, "a diverged frame was written: {row}");
    }
    let run: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("run.json")).unwrap()).unwrap();
    assert_eq!(run["frames_completed"].as_u64().unwrap() as usize, rows);
    assert!(Path::new(&dir.join("final.obj")).exists());
}

#[test]
fn bench_writes_json() {
    let dir = temp_dir("bench");
    let json = dir.join("bench.json");
    let o = tela(&["bench", "--sizes", "8,16", "--runs", "3", "--seconds", "0.02", "--json", json.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let r = v["results"].as_array().unwrap();
    assert_eq!(r.len(), 2);
    assert_eq!(r[0]["nx"], 8);
    assert_eq!(r[0]["backend"], "cpu");
    for k in ["threads", "steps_per_s", "particle_steps_per_s", "spring_evals_per_s"] {
        assert!(r[0][k].as_f64().unwrap() > 0.0, "{k}");
    }
}

#[test]
fn bench_faces_cost_times_both_contacts_in_turn() {
    let dir = temp_dir("bench-faces");
    let json = dir.join("bench.json");
    let args = ["bench", "--sizes", "12", "--after-frames", "1", "--faces-cost", "--runs", "3", "--seconds", "0.02"];
    let o = tela(&[&args[..], &["--json", json.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("that of point contact"), "{}", stdout(&o));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let r = v["results"].as_array().unwrap();
    assert_eq!(r.len(), 2);
    assert_eq!((r[0]["faces"].as_bool(), r[1]["faces"].as_bool()), (Some(false), Some(true)));
    let cost = &v["faces_cost"][0];
    let ratios = cost["ratios"].as_array().unwrap();
    assert_eq!(ratios.len(), 3);
    let median = cost["ratio_median"].as_f64().unwrap();
    assert!(ratios.iter().any(|x| x.as_f64() == Some(median)) && median > 0.0, "{cost}");
    // A scene without a collider has nothing to compare.
    let bare = dir.join("bare.toml");
    let scene =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-static.toml")).unwrap();
    let cut = scene.find("[sphere]").unwrap();
    std::fs::write(&bare, &scene[..cut]).unwrap();
    let o = tela(&["bench", "--scene", bare.to_str().unwrap(), "--faces-cost", "--runs", "1", "--seconds", "0.01"]);
    assert!(!o.status.success() && stderr(&o).contains("no collider"), "{}", stderr(&o));
}

#[test]
fn every_subcommand_has_help() {
    for sub in ["info", "run", "bench", "render", "view", "paper", "gpu-info"] {
        let o = tela(&[sub, "--help"]);
        assert!(o.status.success());
        assert!(String::from_utf8_lossy(&o.stdout).contains("Usage"));
    }
}

#[test]
fn render_compare_writes_labelled_pictures_on_both_backends() {
    let dir = temp_dir("render");
    for backend in ["cpu", "gpu"] {
        let out = dir.join(backend);
        let o = tela(&[
            "render",
            "paper-static",
            "--frames",
            "0,3",
            "--substeps",
            "20",
            "--dt",
            "1e-4",
            "--size",
            "160x90",
            "--backend",
            backend,
            "--compare",
            "reflect,ray-sphere",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{backend}: {}", stderr(&o));
        for f in ["compare_0000.png", "compare_0003.png"] {
            let img = image::open(out.join(f)).unwrap().to_rgba8();
            // Two 160-wide panels side by side, with a label band above.
            assert!(img.width() >= 320 && img.height() > 90, "{backend} {f}: {}x{}", img.width(), img.height());
        }
    }
    let o = tela(&["render", "paper-static", "--size", "0x10", "--out", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn run_on_the_gpu_backend_writes_the_same_files() {
    let dir = temp_dir("gpu-run");
    let o = tela(&[
        "run",
        "paper-moving",
        "--frames",
        "2",
        "--substeps",
        "20",
        "--backend",
        "gpu",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let run: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("run.json")).unwrap()).unwrap();
    assert_eq!(run["solver"]["backend"], "gpu");
    assert_eq!(std::fs::read_to_string(dir.join("metrics.csv")).unwrap().lines().count(), 3);
    let o = tela(&["run", "paper-static", "--backend", "gpu", "--precision", "f64", "--out", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("no f64"), "{}", stderr(&o));
}

#[test]
fn gpu_info_describes_the_adapter() {
    let o = tela(&["gpu-info"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["name"].as_str().is_some_and(|n| !n.is_empty()));
    assert!(v["limits"]["max_compute_invocations_per_workgroup"].as_u64().unwrap() >= 256);
}
