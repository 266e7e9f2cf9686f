//! Replays the committed fuzz corpus (fuzz/corpus/TARGET/*) through the checks
//! the fuzz targets run (fuzz/src/lib.rs, included as it is), so that a normal
//! `cargo test` keeps every seed and every past finding passing.

#[path = "../../../fuzz/src/lib.rs"]
mod checks;

use std::path::Path;

fn replay(target: &str, check: fn(&[u8])) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus").join(target);
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let path = entry.unwrap().path();
        let bytes = std::fs::read(&path).unwrap();
        let outcome = std::panic::catch_unwind(|| check(&bytes));
        assert!(outcome.is_ok(), "fuzz/corpus/{target}/{} fails its check", path.file_name().unwrap().display());
        n += 1;
    }
    assert!(n > 0, "fuzz/corpus/{target} is empty");
}

#[test]
fn the_scene_corpus_passes() {
    replay("scene", checks::scene);
}

#[test]
fn the_checkpoint_corpus_passes() {
    replay("checkpoint", checks::checkpoint);
}

#[test]
fn the_view_corpus_passes() {
    replay("view", checks::view);
}

#[test]
fn the_size_corpus_passes() {
    replay("size", checks::size);
}
