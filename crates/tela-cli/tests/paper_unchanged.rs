//! The paper's scenes give the same `metrics.csv` and `final.obj`, bit for
//! bit, as the tela of commit 09d47de did before colliders became a list
//! (digests in tests/golden/paper_digests.txt, written by that binary).
//! metrics.csv has gained a last column since, `max_face_depth_swept_m`: it is
//! dropped before hashing, so the rest must still match bit for bit.

use std::process::Command;

/// FNV-1a, 64 bits: a digest fixed by its definition.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| (h ^ b as u64).wrapping_mul(0x100_0000_01b3))
}

/// metrics.csv without its last column, which must be `max_face_depth_swept_m`.
fn without_swept_column(bytes: &[u8]) -> Vec<u8> {
    let text = std::str::from_utf8(bytes).expect("metrics.csv is text");
    assert!(text.lines().next().unwrap_or("").ends_with(",max_face_depth_swept_m"), "the last column");
    text.lines().map(|l| format!("{}\n", &l[..l.rfind(',').expect("columns")])).collect::<String>().into_bytes()
}

#[test]
fn paper_scenes_give_the_same_files_as_before() {
    let golden = include_str!("golden/paper_digests.txt");
    let out = std::env::temp_dir().join(format!("tela-paper-unchanged-{}", std::process::id()));
    let mut checked = 0;
    let mut runs = std::collections::HashSet::new();
    for line in golden.lines().filter(|l| !l.starts_with('#') && !l.trim().is_empty()) {
        let f: Vec<&str> = line.split_whitespace().collect();
        let [preset, precision, method, file, digest] = f[..] else { panic!("bad golden line {line}") };
        let dir = out.join(format!("{preset}-{precision}-{method}"));
        if runs.insert(dir.clone()) {
            let args = ["run", preset, "--precision", precision, "--method", method, "--frames", "300", "--out"];
            let o = Command::new(env!("CARGO_BIN_EXE_tela")).args(args).arg(&dir).output().expect("tela runs");
            assert!(o.status.success(), "{line}: {}", String::from_utf8_lossy(&o.stderr));
        }
        let mut bytes = std::fs::read(dir.join(file)).expect("output file");
        if file == "metrics.csv" {
            bytes = without_swept_column(&bytes);
        }
        let got = format!("{:016x}", fnv1a(&bytes));
        assert_eq!(got, digest, "{preset} {precision} {method}: {file} differs from before");
        checked += 1;
    }
    assert_eq!(checked, 8);
    let _ = std::fs::remove_dir_all(&out);
}
