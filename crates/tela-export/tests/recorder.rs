//! The recorder's own checks: the GLB's container and JSON (read back with
//! gltf-json and validated by it), the cloth's frames read back from both
//! formats against the simulation's positions, `every`, and the errors of bad
//! input. The Khronos validator and Pixar's USD run in tela-cli's tests/export.rs.

use std::path::{Path, PathBuf};

use gltf_json as json;
use json::validation::Validate;
use tela::{Precision, Scene, Simulation};
use tela_export::{record, ExportError, Format, Recorder};

fn scene() -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/every-shape.toml");
    Scene::load(path.to_str().unwrap()).unwrap()
}

fn out_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tela-export-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().unwrap())
}

/// The positions of `frames` of a fresh run, with every `every`-th recorded into `path`.
fn run(path: &Path, frames: u64, every: u64) -> Vec<(u64, Vec<[f64; 3]>)> {
    let mut sim = Simulation::cpu(&scene(), Precision::F64);
    let mut rec = Recorder::create(path, Format::from_path(path).unwrap(), &sim, every).unwrap();
    let mut seen = Vec::new();
    for _ in 0..=frames {
        if rec.frame(&mut sim).unwrap() {
            seen.push((sim.frame(), sim.positions().unwrap()));
        }
        sim.step_frame().unwrap();
    }
    let s = rec.finish().unwrap();
    assert_eq!(s.frames, seen.len() as u64);
    assert_eq!(s.bytes, std::fs::metadata(path).unwrap().len());
    seen
}

#[test]
fn glb_container_and_json_are_valid_and_hold_the_frames() {
    let dir = out_dir("glb");
    let path = dir.join("run.glb");
    let seen = run(&path, 12, 4);
    assert_eq!(seen.iter().map(|s| s.0).collect::<Vec<_>>(), vec![0, 4, 8, 12]);
    let b = std::fs::read(&path).unwrap();
    assert_eq!(&b[0..4], b"glTF");
    assert_eq!(u32_at(&b, 4), 2);
    assert_eq!(u32_at(&b, 8) as usize, b.len(), "header length");
    let json_len = u32_at(&b, 12) as usize;
    assert_eq!(&b[16..20], b"JSON");
    assert_eq!(json_len % 4, 0);
    let bin_at = 20 + json_len;
    assert_eq!(&b[bin_at + 4..bin_at + 8], b"BIN\0");
    let bin = &b[bin_at + 8..];
    assert_eq!(u32_at(&b, bin_at) as usize, bin.len());

    let root = json::Root::from_slice(&b[20..bin_at]).unwrap();
    let mut errors = Vec::new();
    root.validate(&root, json::Path::new, &mut |path, e| errors.push(format!("{}: {e}", path())));
    assert!(errors.is_empty(), "{errors:?}");
    assert!(root.buffers[0].byte_length.0 as usize <= bin.len());

    // The cloth: base + target k at frame k, against the f64 positions rounded once.
    let f32s = |acc: &json::Accessor| -> Vec<f32> {
        let view = &root.buffer_views[acc.buffer_view.unwrap().value()];
        let stride = view.byte_stride.map_or(12, |s| s.0);
        let at = view.byte_offset.unwrap().0 as usize + acc.byte_offset.unwrap().0 as usize;
        (0..acc.count.0 as usize)
            .flat_map(|i| (0..3).map(move |k| at + i * stride + 4 * k))
            .map(|o| f32::from_le_bytes(bin[o..o + 4].try_into().unwrap()))
            .collect()
    };
    let cloth = root.meshes.iter().find(|m| m.name.as_deref() == Some("cloth")).unwrap();
    let prim = &cloth.primitives[0];
    let base_acc =
        &root.accessors[prim.attributes[&json::validation::Checked::Valid(json::mesh::Semantic::Positions)].value()];
    let base = f32s(base_acc);
    let targets = prim.targets.as_ref().unwrap();
    assert_eq!(targets.len(), seen.len());
    for ((frame, pos), t) in seen.iter().zip(targets) {
        let d = f32s(&root.accessors[t.positions.unwrap().value()]);
        for (i, p) in pos.iter().enumerate() {
            for k in 0..3 {
                let disp = p[k] - base[3 * i + k] as f64;
                assert_eq!(d[3 * i + k], disp as f32, "frame {frame} point {i}");
            }
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn usda_holds_every_recorded_frame_exactly_in_f32() {
    let dir = out_dir("usd");
    let path = dir.join("run.usda");
    let seen = run(&path, 9, 3);
    let text = std::fs::read_to_string(&path).unwrap();
    let block = text.split("point3f[] points.timeSamples = {\n").nth(1).unwrap().split("        }").next().unwrap();
    let lines: Vec<&str> = block.lines().collect();
    assert_eq!(lines.len(), seen.len());
    for (line, (frame, pos)) in lines.iter().zip(&seen) {
        let (code, list) = line.trim().split_once(": ").unwrap();
        assert_eq!(code.parse::<u64>().unwrap(), *frame);
        let nums: Vec<f32> = list
            .trim_end_matches(',')
            .split(|c: char| "[](), ".contains(c))
            .filter(|t| !t.is_empty())
            .map(|t| t.parse().unwrap())
            .collect();
        let want: Vec<f32> = pos.iter().flatten().map(|&x| x as f32).collect();
        assert_eq!(nums, want, "frame {frame}");
    }
    assert!(text.contains("endTimeCode = 9\n") && text.contains("startTimeCode = 0\n"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn record_writes_the_frames_it_reaches() {
    let dir = out_dir("record");
    let mut sim = Simulation::cpu(&scene(), Precision::F32);
    let s = record(&mut sim, dir.join("r.glb"), 7, 2).unwrap();
    assert_eq!((s.frames, s.frame_range), (4, (0, 6)), "frames 0, 2, 4, 6 of 0..=7");
    assert_eq!(sim.frame(), 7);
    // Counting restarts from the simulation's frame when recording starts.
    let s = record(&mut sim, dir.join("r.usda"), 4, 3).unwrap();
    assert_eq!((s.frames, s.frame_range), (2, (7, 10)));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_input_is_refused_with_the_fix() {
    let dir = out_dir("bad");
    let mut sim = Simulation::cpu(&scene(), Precision::F32);
    let msg = |e: ExportError| e.to_string();
    let e = Recorder::create(dir.join("a.gltf"), Format::Gltf, &sim, 1).err().unwrap();
    assert!(matches!(e, ExportError::Input(_)) && msg(e).contains(".glb"));
    let e = Recorder::create(dir.join("a.glb"), Format::Usd, &sim, 1).err().unwrap();
    assert!(msg(e).contains(".usda"));
    assert!(msg(Format::from_path("a.obj").unwrap_err()).contains("fix:"));
    assert!(msg("fbx".parse::<Format>().unwrap_err()).contains("usd"));
    assert!(msg(Recorder::create(dir.join("a.glb"), Format::Gltf, &sim, 0).err().unwrap()).contains("--every"));

    let mut rec = Recorder::create(dir.join("a.usda"), Format::Usd, &sim, 1).unwrap();
    let pos = sim.positions().unwrap();
    let poses: Vec<_> = sim.colliders().iter().map(|c| c.pose()).collect();
    assert!(msg(rec.write_frame(0, &pos[1..], &poses).unwrap_err()).contains("points"));
    assert!(msg(rec.write_frame(0, &pos, &poses[1..]).unwrap_err()).contains("colliders"));
    let mut nan = pos.clone();
    nan[5][1] = f64::NAN;
    assert!(msg(rec.write_frame(0, &nan, &poses).unwrap_err()).contains("point 5"));
    rec.write_frame(3, &pos, &poses).unwrap();
    assert!(msg(rec.write_frame(3, &pos, &poses).unwrap_err()).contains("increasing"));
    assert!(msg(rec.frame(&mut sim).unwrap_err()).contains("not after frame 3"));
    rec.finish().unwrap();

    let empty = Recorder::create(dir.join("b.glb"), Format::Gltf, &sim, 1).unwrap();
    assert!(msg(empty.finish().unwrap_err()).contains("no frame"));
    assert!(!dir.join("b.glb").exists(), "a failed export leaves no file");
    std::fs::remove_dir_all(&dir).unwrap();
}
