//! `tela paper --quick --backend both` end to end: every file is there, the
//! verdicts in summary.json follow from the CSVs, and every figure in the
//! report's tables is the one in the CSV it names.

use serde_json::Value;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The tables the report must show, each with its CSV.
const TABLES: [&str; 12] = [
    "exp1_snapshots.csv",
    "exp1_whole_run.csv",
    "exp2_snapshots.csv",
    "exp2_whole_run.csv",
    "exp3_fps.csv",
    "exp4_cpu_gpu.csv",
    "exp5_dt_sweep.csv",
    "exp6_radius_offset.csv",
    "exp7_faces.csv",
    "exp7_rod_sweep.csv",
    "wall_time.csv",
    // Behind the plots, not shown as tables: checked below.
    "exp3_fps_runs.csv",
];

const FILES: [&str; 23] = [
    "report.md",
    "summary.json",
    "exp1_paper-static_reflect.csv",
    "exp1_paper-static_ray-sphere.csv",
    "exp2_paper-moving_reflect.csv",
    "exp2_paper-moving_ray-sphere.csv",
    "exp6_paper-static_ray-sphere_no-offset.csv",
    "exp4_cpu_gpu_runs.csv",
    "exp1_depth.png",
    "exp2_depth.png",
    "exp3_fps.png",
    "exp4_cpu_gpu.png",
    "exp5_dt_sweep.png",
    "exp6_offset_depth.png",
    "exp3_fps_runs.csv",
    "exp7_paper-static_faces.csv",
    "exp7_paper-moving_points.csv",
    "exp7_paper-moving_faces.csv",
    "exp7_faces_depth.png",
    "exp7_paper-static_faces.png",
    "exp7_paper-moving_faces.png",
    "rod-sweep-points.png",
    "rod-sweep-faces.png",
];

const VERDICTS: [&str; 8] = [
    "ray_sphere_keeps_points_outside",
    "reflect_lets_moving_sphere_through",
    "reflect_static_at_paper_dt",
    "reflect_static_dt_threshold",
    "radius_offset_keeps_faces_outside",
    "ray_sphere_cost",
    "gpu_vs_cpu",
    "faces_keep_faces_outside",
];

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tela-paper-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()))
}

/// Splits one CSV line, with RFC 4180 quoting.
fn csv_fields(line: &str) -> Vec<String> {
    let (mut out, mut cur, mut quoted) = (Vec::new(), String::new(), false);
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut cur)),
            _ => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// A CSV as (header, rows).
struct Csv {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Csv {
    fn load(path: &Path) -> Csv {
        let text = read(path);
        let mut lines = text.lines();
        let header = lines.next().unwrap_or_else(|| panic!("{} is empty", path.display()));
        let header = csv_fields(header);
        let rows: Vec<Vec<String>> = lines.map(csv_fields).collect();
        for (k, r) in rows.iter().enumerate() {
            assert_eq!(
                r.len(),
                header.len(),
                "{} row {} has {} cells, header {}",
                path.display(),
                k + 2,
                r.len(),
                header.len()
            );
        }
        Csv { header, rows }
    }
    fn col(&self, name: &str) -> usize {
        self.header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name} in {:?}", self.header))
    }
    fn num(&self, row: usize, name: &str) -> f64 {
        let s = &self.rows[row][self.col(name)];
        s.parse().unwrap_or_else(|_| panic!("{name} = `{s}` is not a number"))
    }
    fn text(&self, row: usize, name: &str) -> &str {
        &self.rows[row][self.col(name)]
    }
    fn column_max(&self, name: &str) -> f64 {
        (0..self.rows.len()).map(|r| self.num(r, name)).fold(0.0, f64::max)
    }
    fn rows_where<'a>(&'a self, name: &str, value: &'a str) -> impl Iterator<Item = usize> + 'a {
        let c = self.col(name);
        (0..self.rows.len()).filter(move |&r| self.rows[r][c] == value)
    }
}

/// Every `<!-- table: FILE -->` of the report with its Markdown rows.
fn report_tables(md: &str) -> HashMap<String, Vec<Vec<String>>> {
    let mut out = HashMap::new();
    let lines: Vec<&str> = md.lines().collect();
    for (k, line) in lines.iter().enumerate() {
        let Some(file) = line.strip_prefix("<!-- table: ").and_then(|r| r.strip_suffix(" -->")) else { continue };
        let cells = |l: &str| -> Vec<String> {
            l.trim().trim_start_matches('|').trim_end_matches('|').split(" | ").map(|c| c.trim().to_string()).collect()
        };
        let mut rows = vec![cells(lines[k + 1])];
        assert!(lines[k + 2].starts_with("|---"), "table {file}: no separator line");
        rows.extend(lines[k + 3..].iter().take_while(|l| l.starts_with('|')).map(|l| cells(l)));
        assert!(out.insert(file.to_string(), rows).is_none(), "table {file} appears twice");
    }
    out
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    a == b || (a - b).abs() <= rel * a.abs().max(b.abs())
}

fn check_table_matches_csv(file: &str, md_rows: &[Vec<String>], csv: &Csv) {
    assert_eq!(md_rows[0], csv.header, "{file}: the report's columns differ from the CSV's");
    assert_eq!(
        md_rows.len() - 1,
        csv.rows.len(),
        "{file}: the report shows {} rows, the CSV has {}",
        md_rows.len() - 1,
        csv.rows.len()
    );
    for (r, (md, row)) in md_rows[1..].iter().zip(&csv.rows).enumerate() {
        assert_eq!(md.len(), row.len(), "{file} row {r}: cell count");
        for (c, (m, v)) in md.iter().zip(row).enumerate() {
            let col = &csv.header[c];
            if v.is_empty() {
                assert_eq!(m, "-", "{file} row {r} {col}: the CSV is empty, the report shows `{m}`");
                continue;
            }
            match (m.parse::<f64>(), v.parse::<f64>()) {
                // The report rounds to 4 significant digits.
                (Ok(a), Ok(b)) => assert!(close(a, b, 1e-3), "{file} row {r} {col}: report {m}, CSV {v}"),
                _ => assert_eq!(m, v, "{file} row {r} {col}"),
            }
        }
    }
}

fn check_png(path: &Path) {
    let img = image::open(path).unwrap_or_else(|e| panic!("{} is not a readable PNG: {e}", path.display())).to_rgba8();
    assert!(img.width() >= 200 && img.height() >= 200, "{}: {}x{}", path.display(), img.width(), img.height());
    let first = *img.get_pixel(0, 0);
    let differing = img.pixels().filter(|p| **p != first).count();
    assert!(
        differing > (img.width() * img.height() / 50) as usize,
        "{}: nearly blank ({differing} pixels)",
        path.display()
    );
}

/// The snapshot and whole-run tables of experiments 1 and 2 against the per-frame CSVs.
fn check_comparison(dir: &Path, prefix: &str, scene: &str) {
    let snaps = Csv::load(&dir.join(format!("{prefix}_snapshots.csv")));
    let whole = Csv::load(&dir.join(format!("{prefix}_whole_run.csv")));
    for method in ["reflect", "ray-sphere"] {
        let frames = Csv::load(&dir.join(format!("{prefix}_{scene}_{method}.csv")));
        for r in snaps.rows_where("method", method) {
            let f: usize = snaps.text(r, "frame").parse().unwrap();
            let row = f - 1;
            assert_eq!(frames.text(row, "frame"), snaps.text(r, "frame"), "{prefix}: per-frame CSV out of order");
            for col in ["max_point_depth_m", "max_face_depth_m", "points_inside"] {
                assert_eq!(frames.num(row, col), snaps.num(r, col), "{prefix} {method} frame {f} {col}");
            }
        }
        let w = whole.rows_where("method", method).next().unwrap_or_else(|| panic!("{prefix}: no {method} row"));
        assert_eq!(whole.num(w, "frames") as usize, frames.rows.len(), "{prefix} {method}: frames");
        assert_eq!(whole.num(w, "max_point_depth_m"), frames.column_max("max_point_depth_m"), "{prefix} {method}");
        assert_eq!(whole.num(w, "max_face_depth_m"), frames.column_max("max_face_depth_m"), "{prefix} {method}");
        assert_eq!(whole.num(w, "max_points_inside"), frames.column_max("points_inside"), "{prefix} {method}");
        let inside = (0..frames.rows.len()).filter(|&r| frames.num(r, "points_inside") > 0.0).count();
        assert_eq!(whole.num(w, "frames_with_points_inside") as usize, inside, "{prefix} {method}");
    }
}

/// Mean over runs of each run's frames / wall time, for `solver` in a `*_runs.csv`.
fn mean_run_fps(runs: &Csv, solver: &str) -> f64 {
    let mut per_run: HashMap<String, (f64, f64)> = HashMap::new();
    for r in runs.rows_where("solver", solver) {
        let frames = runs.num(r, "last_frame") - runs.num(r, "first_frame") + 1.0;
        let e = per_run.entry(runs.text(r, "run").to_string()).or_default();
        e.0 += frames;
        e.1 += runs.num(r, "wall_s");
    }
    assert!(!per_run.is_empty(), "no runs of {solver}");
    per_run.values().map(|(f, s)| f / s).sum::<f64>() / per_run.len() as f64
}

/// A summary.json figure (full precision) against its CSV value (7 significant digits).
fn same(summary: f64, csv: f64, what: &str) {
    assert!(close(summary, csv, 1e-6), "{what}: summary.json {summary}, CSV {csv}");
}

fn num(v: &Value, what: &str) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{what} is not a number: {v}"))
}

fn check_verdicts(dir: &Path, summary: &Value, md: &str) {
    let v = &summary["verdicts"];
    for id in VERDICTS {
        let d = &v[id];
        assert!(d.is_object(), "verdict {id} is missing from summary.json");
        for field in ["claim", "statement", "paper"] {
            assert!(d[field].as_str().is_some_and(|s| !s.is_empty()), "verdict {id}: no {field}");
        }
        let outcome = d["outcome"].as_str().unwrap_or_default();
        assert!(
            ["holds", "fails", "partly", "inconclusive", "not-measured"].contains(&outcome),
            "verdict {id}: outcome `{outcome}`"
        );
        assert!(d["agrees_with_paper"].is_boolean() || d["agrees_with_paper"].is_null(), "verdict {id}");
        assert!(d["figures"].is_object(), "verdict {id}: no figures");
        let statement = d["statement"].as_str().unwrap();
        assert!(md.contains(statement), "verdict {id}: its statement is not in report.md");
        assert!(md.contains(&format!("id=\"{id}\"")), "verdict {id}: no anchor in report.md");
    }
    let outcome = |id: &str| v[id]["outcome"].as_str().unwrap().to_string();
    let fig = |id: &str, f: &str| num(&v[id]["figures"][f], &format!("{id}.figures.{f}"));

    // Ray-sphere: from the per-frame CSVs of both scenes and the sweep.
    let s = Csv::load(&dir.join("exp1_paper-static_ray-sphere.csv")).column_max("max_point_depth_m");
    let mv = Csv::load(&dir.join("exp2_paper-moving_ray-sphere.csv")).column_max("max_point_depth_m");
    let sweep = Csv::load(&dir.join("exp5_dt_sweep.csv"));
    let sweep_ray =
        sweep.rows_where("method", "ray-sphere").map(|r| sweep.num(r, "max_point_depth_m")).fold(0.0, f64::max);
    same(fig("ray_sphere_keeps_points_outside", "static_max_point_depth_m"), s, "static_max_point_depth_m");
    same(fig("ray_sphere_keeps_points_outside", "moving_max_point_depth_m"), mv, "moving_max_point_depth_m");
    let expect = match (s == 0.0 && mv == 0.0, sweep_ray == 0.0) {
        (true, true) => "holds",
        (false, _) => "fails",
        (true, false) => "partly",
    };
    assert_eq!(outcome("ray_sphere_keeps_points_outside"), expect);

    // Reflect on the moving sphere.
    let refl = Csv::load(&dir.join("exp2_paper-moving_reflect.csv"));
    let deepest = refl.column_max("max_point_depth_m");
    same(fig("reflect_lets_moving_sphere_through", "max_point_depth_m"), deepest, "max_point_depth_m");
    assert_eq!(outcome("reflect_lets_moving_sphere_through"), if deepest > 0.0 { "holds" } else { "fails" });
    if deepest > 0.0 {
        let first = (0..refl.rows.len()).find(|&r| refl.num(r, "points_inside") > 0.0).unwrap();
        assert_eq!(fig("reflect_lets_moving_sphere_through", "first_frame_inside"), refl.num(first, "frame"));
    }

    // Reflect on the static sphere at the paper's dt.
    let st = Csv::load(&dir.join("exp1_paper-static_reflect.csv")).column_max("max_point_depth_m");
    same(fig("reflect_static_at_paper_dt", "max_point_depth_m"), st, "max_point_depth_m");
    assert_eq!(outcome("reflect_static_at_paper_dt"), if st > 0.0 { "holds" } else { "fails" });

    // The reflect dt threshold, recomputed from the sweep's CSV.
    let mut pts: Vec<(f64, f64)> = sweep
        .rows_where("method", "reflect")
        .map(|r| (sweep.num(r, "dt_s"), sweep.num(r, "max_point_depth_m")))
        .collect();
    assert!(pts.len() >= 3, "the sweep has {} reflect points", pts.len());
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let first_fail = pts.iter().position(|p| p.1 > 0.0);
    let t = &v["reflect_static_dt_threshold"]["figures"];
    match first_fail {
        Some(k) => {
            assert!(close(num(&t["fails_from_dt_s"], "fails_from_dt_s"), pts[k].0, 1e-6), "{t}");
            if k > 0 {
                let x = num(&t["holds_up_to_dt_s"], "holds_up_to_dt_s");
                assert!(close(x, pts[k - 1].0, 1e-6), "{t}");
                let monotone = pts[k..].iter().all(|p| p.1 > 0.0);
                assert_eq!(outcome("reflect_static_dt_threshold"), if monotone { "holds" } else { "partly" });
                let claim = v["reflect_static_dt_threshold"]["claim"].as_str().unwrap();
                assert!(claim.contains(&format!("{x:.3e}")), "{claim}");
            } else {
                assert_eq!(outcome("reflect_static_dt_threshold"), "fails");
            }
        }
        None => assert_eq!(outcome("reflect_static_dt_threshold"), "fails"),
    }

    // The radius offset, from experiment 6's CSVs.
    let with = Csv::load(&dir.join("exp1_paper-static_ray-sphere.csv")).column_max("max_face_depth_m");
    let without = Csv::load(&dir.join("exp6_paper-static_ray-sphere_no-offset.csv")).column_max("max_face_depth_m");
    let off = Csv::load(&dir.join("exp6_radius_offset.csv"));
    assert_eq!(off.num(off.rows_where("radius_offset", "on").next().unwrap(), "max_face_depth_m"), with);
    assert_eq!(off.num(off.rows_where("radius_offset", "off").next().unwrap(), "max_face_depth_m"), without);
    same(
        fig("radius_offset_keeps_faces_outside", "max_face_depth_with_offset_m"),
        with,
        "max_face_depth_with_offset_m",
    );
    same(
        fig("radius_offset_keeps_faces_outside", "max_face_depth_without_offset_m"),
        without,
        "max_face_depth_without_offset_m",
    );
    let expect = if with == 0.0 {
        "holds"
    } else if with < without {
        "partly"
    } else {
        "fails"
    };
    assert_eq!(outcome("radius_offset_keeps_faces_outside"), expect);

    // Face contact, from experiment 7's per-frame CSVs (the faces runs) and its table.
    let tol = num(&v["faces_keep_faces_outside"]["figures"]["face_tolerance_m"], "face_tolerance_m");
    let faces = Csv::load(&dir.join("exp7_faces.csv"));
    let mut all_out = true;
    for scene in ["paper-static", "paper-moving"] {
        let per_frame = Csv::load(&dir.join(format!("exp7_{scene}_faces.csv")));
        let (face, point) = (per_frame.column_max("max_face_depth_m"), per_frame.column_max("max_point_depth_m"));
        all_out &= face <= tol && point == 0.0;
        let figures = &v["faces_keep_faces_outside"]["figures"][scene];
        same(num(&figures["faces_max_face_depth_m"], "faces_max_face_depth_m"), face, "faces_max_face_depth_m");
        let row = |contact: &str| faces.rows_where("scene", scene).find(|&r| faces.text(r, "contact") == contact);
        let r = row("faces").unwrap_or_else(|| panic!("exp7_faces.csv has no faces row for {scene}"));
        same(faces.num(r, "max_face_depth_m"), face, "exp7_faces.csv max_face_depth_m");
        let r = row("points + offset").unwrap_or_else(|| panic!("exp7_faces.csv: no points + offset row for {scene}"));
        let offset = num(&figures["offset_max_face_depth_m"], "offset_max_face_depth_m");
        same(faces.num(r, "max_face_depth_m"), offset, "offset_max_face_depth_m");
    }
    assert_eq!(outcome("faces_keep_faces_outside"), if all_out { "holds" } else { "fails" });

    // Frames per second, from the runs behind the plots.
    let runs3 = Csv::load(&dir.join("exp3_fps_runs.csv"));
    assert!(close(fig("ray_sphere_cost", "reflect_fps_mean"), mean_run_fps(&runs3, "reflect"), 1e-5));
    assert!(close(fig("ray_sphere_cost", "ray_sphere_fps_mean"), mean_run_fps(&runs3, "ray-sphere"), 1e-5));

    // GPU vs CPU: this test runs where a Vulkan device exists (lavapipe at least), so experiment 4 must run.
    let exp4 = &summary["experiments"]["4_gpu_vs_cpu"];
    assert_eq!(exp4["ran"], true, "experiment 4 did not run: {}", exp4["skipped"]);
    let runs4 = Csv::load(&dir.join("exp4_cpu_gpu_runs.csv"));
    let ratio = mean_run_fps(&runs4, "gpu") / mean_run_fps(&runs4, "cpu");
    assert!(close(fig("gpu_vs_cpu", "ratio"), ratio, 1e-5), "ratio {ratio} vs {}", v["gpu_vs_cpu"]["figures"]);
    let cpu_device = summary["adapter"]["cpu_device"].as_bool().expect("adapter.cpu_device");
    let expect = if cpu_device {
        "inconclusive"
    } else if ratio > 1.0 {
        "holds"
    } else {
        "fails"
    };
    assert_eq!(outcome("gpu_vs_cpu"), expect);
    if cpu_device {
        assert!(md.contains("**Scaled down:**"), "experiment 4 on a CPU device must say it was scaled down");
    }
}

#[test]
fn paper_quick_writes_a_report_whose_figures_are_the_csvs() {
    let root = temp_dir("quick");
    let dir = root.join("report");
    let o = Command::new(env!("CARGO_BIN_EXE_tela"))
        .args(["paper", "--quick", "--backend", "both", "--out", dir.to_str().unwrap()])
        .output()
        .expect("the tela binary runs");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "tela paper --quick failed:\n{stderr}");

    // Nothing half-written is left beside the report.
    let leftovers: Vec<String> = std::fs::read_dir(&root)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "report")
        .collect();
    assert!(leftovers.is_empty(), "left beside the report: {leftovers:?}");

    for f in FILES.iter().chain(&TABLES) {
        assert!(dir.join(f).is_file(), "{f} is missing");
    }
    let summary: Value = serde_json::from_str(&read(&dir.join("summary.json"))).expect("summary.json parses");
    let md = read(&dir.join("report.md"));
    assert_eq!(summary["tela_paper"], 1);
    assert_eq!(summary["mode"], "quick");
    for f in summary["files"].as_array().expect("files") {
        let name = f["file"].as_str().unwrap();
        assert!(dir.join(name).is_file(), "summary.json lists {name}, which is missing");
    }
    // The report stands alone: machine, adapter, quick settings, pictures.
    for needle in ["## Machine", "- CPU: ", "- GPU adapter: ", "## Quick settings", "## Verdicts", "## Experiment 5"] {
        assert!(md.contains(needle), "report.md lacks `{needle}`");
    }
    let cpu = summary["machine"]["cpu"].as_str().unwrap();
    assert!(!cpu.is_empty() && md.contains(cpu), "the CPU model is not in the report");
    for exp in ["1_static", "2_moving"] {
        let pics = &summary["experiments"][exp]["pictures"];
        assert_eq!(pics["drawn"], true, "experiment {exp}: pictures not drawn: {}", pics["reason"]);
        let files = pics["files"].as_array().unwrap();
        assert_eq!(files.len(), summary["experiments"][exp]["frames"].as_array().unwrap().len());
        for f in files {
            let name = f["file"].as_str().unwrap();
            assert!(md.contains(&format!("]({name})")), "report.md does not show {name}");
        }
    }
    // Every picture and file the report links to exists; every PNG is a real picture.
    for link in md.split("](").skip(1) {
        let target = link.split(')').next().unwrap();
        assert!(dir.join(target).is_file(), "report.md links to {target}, which is missing");
    }
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "png") {
            check_png(&p);
        }
    }

    // Every table in the report is its CSV, and summary.json holds the same rows.
    let tables = report_tables(&md);
    for f in &TABLES[..TABLES.len() - 1] {
        let md_rows = tables.get(*f).unwrap_or_else(|| panic!("report.md has no table for {f}"));
        let csv = Csv::load(&dir.join(f));
        check_table_matches_csv(f, md_rows, &csv);
        let rows = summary["tables"][*f].as_array().unwrap_or_else(|| panic!("summary.json has no table {f}"));
        assert_eq!(rows.len(), csv.rows.len(), "summary.json table {f}");
    }
    for (f, rows) in &tables {
        check_table_matches_csv(f, rows, &Csv::load(&dir.join(f)));
    }
    check_comparison(&dir, "exp1", "paper-static");
    check_comparison(&dir, "exp2", "paper-moving");
    check_verdicts(&dir, &summary, &md);
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn paper_refuses_an_unrelated_directory_and_a_bad_backend() {
    let root = temp_dir("refuse");
    let dir = root.join("mine");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("notes.txt"), "keep me").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_tela"))
        .args(["paper", "--quick", "--out", dir.to_str().unwrap()])
        .output()
        .expect("the tela binary runs");
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("not a tela paper report") && e.contains("fix"), "{e}");
    assert_eq!(read(&dir.join("notes.txt")), "keep me");

    let o = Command::new(env!("CARGO_BIN_EXE_tela"))
        .args(["paper", "--quick", "--backend", "tpu", "--out", root.join("new").to_str().unwrap()])
        .output()
        .expect("the tela binary runs");
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cpu"), "the error names the choices");
    assert!(!root.join("new").exists());
    let _ = std::fs::remove_dir_all(&root);
}
