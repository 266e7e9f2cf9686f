//! Resource limits end to end: a scene too big for any machine is refused
//! before anything is allocated, saying how much it would need and why.

mod common;

use common::*;

#[test]
fn a_grid_needing_terabytes_is_refused_before_allocating() {
    let dir = temp_dir("limits");
    let scene = dir.join("huge.toml");
    std::fs::write(&scene, "[cloth]\nnx = 100000\nny = 100000\n").unwrap();
    let out = dir.join("out");
    for args in [vec!["info", s(&scene)], vec!["run", s(&scene), "--out", s(&out)]] {
        let t = std::time::Instant::now();
        let o = tela(&args);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert!(e.contains("cloth.nx = 100000") && e.contains("7.0 TB") && e.contains("fix:"), "{e}");
        // Refused at once: a 10^10-point cloth was never built.
        assert!(t.elapsed().as_secs_f64() < 5.0, "took {:?}", t.elapsed());
    }
    assert!(!out.exists(), "nothing written");
    let _ = std::fs::remove_dir_all(&dir);
}
